"""The merge decision of :class:`MergeSetup` on a hand-made straight road: the ego waits
in the auxiliary lane while the lane-5 gap beside it fails the acceptance rule, commits
when it passes, and commits anyway once the deadline is near."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pcpg_sim.core.merge import Episode, Lane, MergeConfig, MergeSetup

A = np.array
SPEED = 15.0  # [m/s] everyone, along +x
STEPS = 81  # 8 s at 0.1 s


def road() -> tuple[Lane, ...]:
    xs = np.linspace(0.0, 600.0, 61)

    def lane(lid, role, left, right):
        return Lane(lid, role, np.stack([xs, np.full_like(xs, left)], 1),
                    np.stack([xs, np.full_like(xs, right)], 1))

    return (lane("5", "main5", 1.85, -1.85), lane("6", "aux", -1.85, -5.55))


def episode(others_x: list[float], *, steps: int = STEPS) -> Episode:
    """The ego (human) at x = 100 in the auxiliary lane; lane-5 cars at ``others_x``
    (centre x at step 0); everyone drives at SPEED."""
    t = np.arange(steps) * 0.1
    m = len(others_x)
    pos = np.zeros((steps, m, 2))
    for j, x in enumerate(others_x):
        pos[:, j, 0] = x + SPEED * t
    vel = np.zeros((steps, m, 2))
    vel[..., 0] = SPEED
    human = np.stack([100.0 + SPEED * t, np.full(steps, -3.7)], 1)
    hv = np.tile([SPEED, 0.0], (steps, 1))
    return Episode(id="hand", dt=0.1, merge_step=40,
                   other_ids=tuple(str(j) for j in range(m)), positions=pos,
                   velocities=vel, yaws=np.zeros((steps, m)),
                   sizes=np.tile([4.4, 1.8], (m, 1)).reshape(-1, 2), human_id="h",
                   human_positions=human, human_velocities=hv, human_yaws=np.zeros(steps),
                   human_size=(4.4, 1.8), lanes=road())


def ego_state(ep: Episode, k: int):
    return ep.human_positions[k].copy(), ep.human_velocities[k].copy()


def test_a_car_beside_in_lane_5_is_refused_and_the_ego_holds_its_lane():
    ep = episode([103.0])  # a lane-5 car 3 m ahead: the ego's front is beside it
    setup = MergeSetup(ep, MergeConfig())
    plan = setup.tick(0, *ego_state(ep, 0))
    assert not plan.committed and not plan.gap.acceptable
    assert plan.gap.lead_gap == pytest.approx(3.0 - 4.4)  # bumpers overlap along the lane
    assert plan.gap.lead_needed == pytest.approx(1.0 * SPEED)
    # the lateral reference is the auxiliary-lane centre, 3.7 m right of lane 5's
    assert plan.lanes["ego"][0][1] == pytest.approx(-3.7, abs=1e-6)


def test_a_wide_gap_is_accepted_at_once_and_the_reference_moves_to_lane_5():
    # 1 s at 15 m/s = 15 m bumper to bumper needed each side: cars 25 m ahead and behind
    ep = episode([100.0 + 4.4 + 20.0, 100.0 - 4.4 - 20.0])
    setup = MergeSetup(ep, MergeConfig())
    plan = setup.tick(0, *ego_state(ep, 0))
    assert plan.gap.lead_gap == pytest.approx(20.0) and plan.gap.lag_gap == pytest.approx(20.0)
    assert plan.committed and setup.commit_reason == "gap accepted" and setup.commit_step == 0
    assert plan.lanes["ego"][0][1] == 0.0


def test_just_too_short_a_gap_waits_then_the_deadline_forces_the_merge():
    # 14 m behind < the 15 m needed: refused until 3 s (lane_change_time) before the end
    ep = episode([100.0 + 4.4 + 40.0, 100.0 - 4.4 - 14.0])
    mc = MergeConfig()
    setup = MergeSetup(ep, mc)
    committed = []
    for k in range(STEPS - 1):
        committed.append(setup.tick(k, *ego_state(ep, k)).committed)
    first = committed.index(True)
    assert setup.commit_reason == "deadline"
    assert (STEPS - 1 - first) * 0.1 == pytest.approx(mc.lane_change_time)
    assert all(committed[first:])  # latched
    # the same gap with a 0.9 s rule is accepted at once
    loose = MergeSetup(ep, dataclasses.replace(mc, accept_lag_headway=0.9))
    assert loose.tick(0, *ego_state(ep, 0)).committed


def test_a_closing_lag_car_is_refused_by_the_prediction():
    # 20 m behind but 3 m/s faster: after the 3 s lane change the gap is 11 m < 18 m
    ep = episode([100.0 - 4.4 - 20.0])
    ep.velocities[:, 0, 0] = SPEED + 3.0
    ep.positions[:, 0, 0] = 100.0 - 4.4 - 20.0 + (SPEED + 3.0) * np.arange(STEPS) * 0.1
    plan = MergeSetup(ep, MergeConfig()).tick(0, *ego_state(ep, 0))
    assert plan.gap.lag_gap == pytest.approx(20.0 - 3.0 * 3.0)
    assert plan.gap.lag_needed == pytest.approx(SPEED + 3.0)
    assert not plan.committed


def test_policy_immediate_targets_lane_5_from_the_start():
    ep = episode([103.0])
    plan = MergeSetup(ep, MergeConfig(merge_policy="immediate")).tick(0, *ego_state(ep, 0))
    assert plan.committed and plan.lanes["ego"][0][1] == 0.0
