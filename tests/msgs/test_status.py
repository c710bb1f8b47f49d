"""The diagnostics schema: both nodes' statuses round-trip through DiagnosticArray text,
the golden bags' statuses read back and write out byte for byte, and a key the schema
does not know, a key it needs that is missing, or a value of the wrong type is an error."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from pcpg_msgs_py.bag import read_bag
from pcpg_msgs_py.diagnostics import make_diagnostics, read_diagnostics
from pcpg_msgs_py.errors import MsgsError
from pcpg_msgs_py.status import (
    CORRECTOR_STATUS,
    PREDICTOR_STATUS,
    CorrectorStatus,
    LaneReferenceStatus,
    PredictorStatus,
    drop_note,
    parse_status,
    with_drops,
)

BAGS = Path(__file__).resolve().parents[2] / "bags"

PREDICTOR = PredictorStatus(
    solve_time_s=0.0023132900005293777, players=2, iterations=7, local_solves=1,
    potential=98.68592172810914, converged=True, budget_exceeded=False,
    solver_fallback=False, fallback="", dropped={}, fallbacks=0)
CORRECTOR = CorrectorStatus(
    corrector_time_s=0.002173656999730156, players=2, iterations=4,
    omega_norm=3.7102626079706247, safe=True, margin_m=math.inf, fallback="",
    bound_held=False, bound_violations=1, bound_ticks=3, empirical_c=6.018510862976792,
    solver_fallback=True, skipped_ticks=0, dropped={}, fallbacks=0, missing_ego_ticks=0)
LANE = LaneReferenceStatus(lane_reference_stamp=3.5, lane_reference_agents=4,
                           desired_speed=27.0)


def text_of(status: PredictorStatus | CorrectorStatus) -> dict[str, str]:
    """The values as a DiagnosticArray carries them (through the real message)."""
    array = make_diagnostics(1.0, [(status.NAME, "OK", "", status.to_values())])
    return read_diagnostics(array)[status.NAME][2]


VARIANTS = [
    PREDICTOR,
    dataclasses.replace(PREDICTOR, potential=math.nan, converged=False, fallback="boom",
                        dropped={"non_finite": 2, "duplicate_id": 1}, fallbacks=3,
                        lane_references=LANE),
    CORRECTOR,
    dataclasses.replace(CORRECTOR, margin_m=-0.25, fallback="missing ego/odom",
                        dropped={"lane_reference.bad_rotation": 1}, lane_references=LANE,
                        missing_ego_ticks=2),
]


@pytest.mark.parametrize("status", VARIANTS)
def test_a_status_round_trips_through_the_message(status):
    back = type(status).from_values(text_of(status))
    assert type(back) is type(status) and text_of(back) == text_of(status)
    assert back == status or math.isnan(status.to_values().get("potential", 0.0))
    assert text_of(parse_status(status.NAME, text_of(status))) == text_of(status)


def test_the_wire_order_and_groups():
    values = dataclasses.replace(
        CORRECTOR, dropped={"too_old": 1, "empty_id": 2}, lane_references=LANE).to_values()
    assert list(values) == [
        "corrector_time_s", "players", "iterations", "omega_norm", "safe", "margin_m",
        "fallback", "bound_held", "bound_violations", "bound_ticks", "empirical_c",
        "solver_fallback", "skipped_ticks", "dropped_inputs", "dropped.empty_id",
        "dropped.too_old", "lane_reference_stamp", "lane_reference_agents",
        "desired_speed", "fallbacks", "missing_ego_ticks"]
    assert values["dropped_inputs"] == 3
    values = dataclasses.replace(PREDICTOR, lane_references=LANE).to_values()
    assert list(values)[-5:] == ["dropped_inputs", "fallbacks", "lane_reference_stamp",
                                 "lane_reference_agents", "desired_speed"]


def test_the_stage_time_is_written_after_the_solve_time_and_only_when_told():
    told = dataclasses.replace(CORRECTOR, stage_time_s=0.0031)
    values = text_of(told)
    assert list(values)[:2] == ["corrector_time_s", "stage_time_s"]
    assert values["stage_time_s"] == "0.0031"
    assert CorrectorStatus.from_values(values).stage_time_s == 0.0031
    values = text_of(dataclasses.replace(PREDICTOR, stage_time_s=np.float64(0.5)))
    assert list(values)[:2] == ["solve_time_s", "stage_time_s"] and values["stage_time_s"] == "0.5"
    # not told (a status written before the key existed): no key, and it reads as None
    assert "stage_time_s" not in text_of(PREDICTOR) and "stage_time_s" not in text_of(CORRECTOR)
    assert PredictorStatus.from_values(text_of(PREDICTOR)).stage_time_s is None
    with pytest.raises(MsgsError, match=r"'stage_time_s' = 'soon' is not a valid float"):
        PredictorStatus.from_values({**text_of(PREDICTOR), "stage_time_s": "soon"})


def test_numpy_scalars_are_written_as_plain_numbers():
    status = dataclasses.replace(PREDICTOR, potential=np.float64(1.5),
                                 iterations=np.int64(3), converged=np.bool_(True))
    assert text_of(status)["potential"] == "1.5"
    assert text_of(status)["iterations"] == "3" and text_of(status)["converged"] == "true"


def test_every_golden_status_reads_back_and_writes_the_same_text():
    seen = {PREDICTOR_STATUS: 0, CORRECTOR_STATUS: 0}
    for meta in sorted(BAGS.glob("*/metadata.yaml")):
        for m in read_bag(meta.parent):
            if not m.topic.endswith("diagnostics"):
                continue
            for name, (_, _, values) in read_diagnostics(m.msg).items():
                status = parse_status(name, values)
                assert text_of(status) == values
                seen[name] += 1
    assert min(seen.values()) >= 100, seen


@pytest.mark.parametrize(("change", "match"), [
    ({"solve_time": "0.1"}, r"unknown key\(s\) \['solve_time'\]"),
    ({"players": "2.5"}, r"'players' = '2.5' is not a valid int"),
    ({"converged": "True"}, r"'converged' = 'True' is not 'true' or 'false'"),
    ({"potential": "n/a"}, r"'potential' = 'n/a' is not a valid float"),
    ({"dropped.non_finite": "2"}, r"dropped_inputs = 0 is not the sum"),
    ({"desired_speed": "5.0"}, r"lack \['lane_reference_stamp', 'lane_reference_agents'\]"),
])
def test_a_bad_key_or_value_is_an_error_naming_it(change, match):
    values = {**text_of(PREDICTOR), **change}
    with pytest.raises(MsgsError, match=match):
        PredictorStatus.from_values(values)


@pytest.mark.parametrize("key", ["solve_time_s", "fallbacks", "dropped_inputs", "fallback"])
def test_a_missing_key_is_an_error_naming_it(key):
    values = text_of(PREDICTOR)
    del values[key]
    with pytest.raises(MsgsError, match=rf"lack the key\(s\) \['{key}'\]"):
        PredictorStatus.from_values(values)


def test_one_schema_per_node_name():
    assert isinstance(parse_status(CORRECTOR_STATUS, text_of(CORRECTOR)), CorrectorStatus)
    with pytest.raises(MsgsError, match="unknown key"):  # a predictor's values
        parse_status(CORRECTOR_STATUS, text_of(PREDICTOR))
    with pytest.raises(MsgsError, match="No diagnostics schema is named 'pcpg_sim'"):
        parse_status("pcpg_sim", {})


def test_the_drop_note_names_what_is_new_and_raises_ok_to_warn():
    note = drop_note({"non_finite": 3, "empty_id": 1}, {"non_finite": 1, "empty_id": 1})
    assert note == "dropped input: non_finite x2 (total 4)"
    assert drop_note({"empty_id": 1}, {"empty_id": 1}) == ""
    assert with_drops("OK", "a+ found", note) == ("WARN", f"a+ found; {note}")
    assert with_drops("ERROR", "boom", note)[0] == "ERROR"
    assert with_drops("OK", "a+ found", "") == ("OK", "a+ found")
