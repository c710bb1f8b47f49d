"""``pg-known``: the PG ego told the others' true costs (J-hat = J), the premise under
which the paper's PG does well (section VI-B), beside ``pg`` with the assumed costs."""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_planner.core.errors import ConfigError
from pcpg_planner.core.game import Model
from pcpg_planner.core.nlp import ProblemCache
from pcpg_sim.core.runner import simulate
from pcpg_sim.core.scenarios.base import ego_policy
from pcpg_sim.core.study import study_scenario


def test_pg_known_needs_the_true_costs():
    sc = study_scenario("intersection")
    with pytest.raises(ConfigError, match="pg-known"):
        ego_policy(sc.planner_config, "pg-known", Model.PATH, ProblemCache(40))


@pytest.mark.parametrize("name", ["intersection", "oncoming"])
def test_pg_known_ego_is_pg_with_every_others_true_cost(name):
    sc = study_scenario(name)
    sample = sc.sample(np.random.default_rng([104, 0]))
    world = sc.build(sample, "pg-known", ProblemCache(40))
    ego = world.ego.policy
    assert str(ego.method) == "pg"
    for agent in world.agents[1:]:
        assert ego.known_costs[agent.id] == agent.policy.self_cost  # what it really wants
    assert sc.build(sample, "pg", ProblemCache(40)).ego.policy.known_costs == {}


def test_intersection_pg_known_is_safe_where_pg_collides():
    """Seed 104 (not a calibration seed, not reported), runs 0-11: told the costs, PG keeps
    d_safe; with the assumed costs it does not always (measured: pg-known 0/12, min
    5.0 m; pg 1/12, min 1.76 m)."""
    sc = study_scenario("intersection")
    cache = ProblemCache(sc.planner_config.max_iter)
    known, assumed = [], []
    for r in range(12):
        sample = sc.sample(np.random.default_rng([104, r]))
        known.append(simulate(sc, sample, "pg-known", cache)[1])
        assumed.append(simulate(sc, sample, "pg", cache)[1])
    assert not any(m.collision for m in known)
    assert min(m.min_distance for m in known) >= 4.0
    assert all(m.heading_dev_max_deg == 0.0 for m in known)  # nobody reverses
    assert any(m.collision for m in assumed)
