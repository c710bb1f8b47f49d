"""A method name is parsed once into a predictor kind and a correction rule, and prints
back as its canonical name."""

from __future__ import annotations

import pytest

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.errors import ConfigError
from pcpg_planner.core.method import (
    METHODS,
    POTENTIAL_METHODS,
    Correction,
    Method,
    PredictorKind,
)
from pcpg_planner.core.planner import PCPGPlanner

POT, BR = PredictorKind.POTENTIAL, PredictorKind.BEST_RESPONSE


@pytest.mark.parametrize("name", METHODS)
def test_every_name_round_trips(name):
    method = Method.parse(name)
    assert str(method) == method.name == name
    assert Method.parse(method) is method
    assert Method.parse(str(method)) == method


def test_the_names_are_the_planners_methods_as_before():
    assert METHODS == ("pg", "pcpg", "pcpg-nominal", "pcpg-filtered", "pg-br", "pcpg-br")
    assert POTENTIAL_METHODS == ("pg", "pcpg", "pcpg-nominal", "pcpg-filtered")


@pytest.mark.parametrize("name,predictor,correction,responds,safe,filters", [
    ("pg", POT, Correction.NONE, False, False, False),
    ("pcpg", POT, Correction.SAFE, True, True, False),
    ("pcpg-nominal", POT, Correction.NOMINAL, True, False, False),
    ("pcpg-filtered", POT, Correction.FILTERED, True, True, True),
    ("pg-br", BR, Correction.NONE, False, False, False),
    ("pcpg-br", BR, Correction.SAFE, True, True, False),
])
def test_each_name_means_its_two_choices(name, predictor, correction, responds, safe,
                                         filters):
    m = Method.parse(name)
    assert (m.predictor, m.correction) == (predictor, correction)
    assert (m.correction.responds, m.correction.safe, m.correction.filters_omega) == \
        (responds, safe, filters)


@pytest.mark.parametrize("bad", ["foo", "PCPG", "pcpg-nominal-br", "", None, 3])
def test_unknown_names_are_refused_with_the_known_ones(bad):
    with pytest.raises(ConfigError, match=r"Unknown method .*use one of pg, pcpg,"):
        Method.parse(bad)


def test_the_planner_holds_the_parsed_value():
    assert PCPGPlanner(PlannerConfig(), method="pcpg-nominal").method == \
        Method(POT, Correction.NOMINAL)
    assert PCPGPlanner(PlannerConfig(), method=Method(BR, Correction.NONE)).method.name == \
        "pg-br"
    assert {Method.parse("pcpg"): 1}[Method(POT, Correction.SAFE)] == 1  # hashable
