"""Issue 16: longitudinal safety under hard braking. A 5 m x 2 m ego follows a 5 m x 2 m
leader at 20 m/s; the leader brakes at 6 m/s^2 from one tick to the next (beyond the
3 m/s^2 box and the 2.94 m/s^3 jerk bound of Theorem 2) until it stands. With
``hard_brake = 6`` (the ego assumes any car may brake that hard at any time,
core/safety.py) the ego, braking at most 3 m/s^2, keeps a gap between the rectangles."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.game import CostParams, Model
from pcpg_planner.core.planner import PCPGPlanner
from pcpg_sim.core.world import RunTrace, SimAgent, World, footprint_gaps

BASE = dataclasses.replace(PlannerConfig(), footprint_circles=3, ego_desired_speed=20.0,
                           assumed_desired_speed=20.0)


def _follow(cfg: PlannerConfig, *, gap: float, brake_at: float, seconds: float = 16.0):
    """Closed loop, ROS-free: the ego plans every tick; the leader holds 20 m/s, then
    brakes at 6 m/s^2 from ``brake_at`` on. Returns the trace and the decisions."""
    h = np.array([1.0, 0.0])
    planner = PCPGPlanner(cfg, method="pcpg", model=Model.PATH,
                          self_cost=CostParams.typical(cfg, theta=1.0, desired_speed=20.0))
    ego = SimAgent(id="ego", position=np.zeros(2), velocity=20.0 * h, heading=h,
                   model=Model.PATH, policy=planner, length=5.0, width=2.0)
    lead = SimAgent(id="lead", position=np.array([gap, 0.0]), velocity=20.0 * h, heading=h,
                    model=Model.PATH, length=5.0, width=2.0)
    world = World([ego, lead], cfg.dt, accel_max=6.0)  # the cars' physical limit
    pos, vel, decisions = [np.stack([ego.position, lead.position])], \
        [np.stack([ego.velocity, lead.velocity])], []
    for _ in range(int(seconds / cfg.dt)):
        obs = world.observations()
        dec = planner.step(world.time, obs[0], obs[1:])
        decisions.append(dec)
        lead_cmd = -6.0 * h if world.time >= brake_at else np.zeros(2)
        world.step(dec.command, {"lead": lead_cmd})
        pos.append(np.stack([ego.position, lead.position]))
        vel.append(np.stack([ego.velocity, lead.velocity]))
    trace = RunTrace(ids=("ego", "lead"), dt=cfg.dt, positions=np.stack(pos),
                     velocities=np.stack(vel), commands=np.zeros((len(decisions), 2)),
                     decisions=decisions, sizes=np.array([[5.0, 2.0], [5.0, 2.0]]),
                     headings=np.tile(h, (2, 1)))
    return trace, decisions


@pytest.mark.slow
@pytest.mark.parametrize("gap", [60.0, 30.0])
def test_the_ego_keeps_a_gap_when_the_leader_brakes_at_6(gap):
    """From 60 m between the centres the ego holds 20 m/s (the room-to-stop rule asks
    for 54.9 m at 20 m/s); from 30 m it first has no safe strategy, slows and opens the
    gap. Either way it stops behind the leader and the rectangles never touch."""
    cfg = dataclasses.replace(BASE, hard_brake=6.0)
    trace, decisions = _follow(cfg, gap=gap, brake_at=6.0)
    gaps = footprint_gaps(trace, 1)
    assert trace.velocities[-1, 1, 0] == 0.0  # the leader stopped, the ego behind it
    assert trace.velocities[-1, 0, 0] < 0.1
    assert trace.positions[-1, 0, 0] < trace.positions[-1, 1, 0] - 5.0
    assert gaps.min() > 0.5  # never touched: at least the margin apart (1.50 m measured)
    unsafe = [k for k, d in enumerate(decisions) if not d.diagnostics.safe]
    assert unsafe == ([] if gap == 60.0 else [0, 1])  # only while opening a short gap
    assert max(abs(d.command[0]) for d in decisions) <= cfg.accel_max
    if gap == 60.0:  # no slower than it must: 20 m/s until the leader brakes
        np.testing.assert_allclose(trace.velocities[:13, 0, 0], 20.0, atol=0.01)


@pytest.mark.slow
def test_without_the_assumption_the_same_ego_runs_into_the_leader():
    """The check is not vacuous: with the paper's reachable sets alone (hard_brake 0),
    the same ego from the same start follows closer and hits the braking leader."""
    trace, _ = _follow(BASE, gap=60.0, brake_at=6.0)
    assert footprint_gaps(trace, 1).min() == 0.0
