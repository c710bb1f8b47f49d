"""The 'jerk' reachable sets (``planner.reach_set: jerk``, core/safety.py): every action
sequence eq. 19 allows (within K1 (m + 1) dt of the last observed action, in the action
box) puts the agent inside them; they are reached where the box does not bind; they are
inside the paper's ball when the prediction moved by at most K2 dt; and the monitor
counts a break of eq. 19 itself.
"""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.planner import Observation, PCPGPlanner
from pcpg_planner.core.safety import BoundMonitor, jerk_reach, max_box_error, reach_radii

DT, T, K1, K2, A = 0.5, 4, 2.94, 2.94, 3.0
WEIGHTS = np.array([[max(k - 1 - m, 0) for m in range(T)] for k in range(1, T + 1)], float)


def _offsets(actions: np.ndarray, corrected: np.ndarray) -> np.ndarray:
    """Position offsets ``(T, dim)`` from the corrected rollout (eq. 33)."""
    return DT * DT * WEIGHTS @ (actions - corrected[None, :])


@pytest.mark.parametrize("dim", [1, 2])
def test_every_sequence_eq19_allows_stays_inside(dim):
    rng = np.random.default_rng(7)
    worst = 0.0
    for _ in range(400):
        last = rng.uniform(-A, A, dim)
        corrected = np.clip(last + rng.uniform(-2.0, 2.0, dim), -A, A)
        r = jerk_reach(last, corrected, -np.full(dim, A), np.full(dim, A), K1, DT, T)
        for _ in range(20):
            # a step m action: within K1 (m + 1) dt of `last` (radially extreme half the
            # time), then clipped to the box (clipping towards `last` keeps eq. 19)
            acts = []
            for m in range(T):
                u = rng.normal(size=dim)
                u /= np.linalg.norm(u)
                rad = K1 * (m + 1) * DT * (1.0 if rng.random() < 0.5 else rng.random())
                acts.append(np.clip(last + rad * u, -A, A))
            off = np.linalg.norm(_offsets(np.array(acts), corrected), axis=1)
            assert np.all(off <= r + 1e-9)
            worst = max(worst, float(np.max(off / np.maximum(r, 1e-12))))
    assert worst > 0.9  # the sets are not loose where the box does not bind


def test_reached_where_the_box_does_not_bind_and_half_the_ball():
    last = np.zeros(2)
    r = jerk_reach(last, last, -np.full(2, A), np.full(2, A), K1, DT, T)
    acts = np.array([[K1 * (m + 1) * DT, 0.0] for m in range(T)])
    acts = np.minimum(acts, A)
    off = np.linalg.norm(_offsets(acts, last), axis=1)
    np.testing.assert_allclose(off[:3], r[:3])  # e_0, e_1 = K1 dt, 2 K1 dt: reached
    ball = reach_radii(K1 + K2, DT, T, max_box_error(last, -np.full(2, A), np.full(2, A)))
    # e_m = 1.47, 2.94, 4.24 (the box's corner) against the ball's 2.94, 4.24, 4.24
    np.testing.assert_allclose(r, [0.0, 0.3675, 1.47, 0.25 * (4.41 + 5.88 + 3 * 2**0.5)])
    assert off[3] == pytest.approx(0.25 * (4.41 + 5.88 + 3.0))  # along x the box binds
    assert r[3] < 0.7 * ball[3]  # 3.63 m against 5.39


def test_inside_the_paper_ball_when_the_prediction_moved_by_at_most_k2_dt():
    rng = np.random.default_rng(3)
    for _ in range(500):
        last = rng.uniform(-A, A, 2)
        move = rng.normal(size=2)
        move *= rng.uniform(0.0, K2 * DT) / np.linalg.norm(move)
        corrected = np.clip(last + move, -A, A)  # a+(t) + omega(t-1), |a+ change| <= K2 dt
        r = jerk_reach(last, corrected, -np.full(2, A), np.full(2, A), K1, DT, T)
        ball = reach_radii(K1 + K2, DT, T, max_box_error(corrected, -np.full(2, A),
                                                         np.full(2, A)))
        assert np.all(r <= ball + 1e-9)


def test_monitor_counts_a_break_of_eq19_the_c_check_misses():
    mon = BoundMonitor(K1 + K2, DT, T, jerk=K1)
    # the prediction follows the action, so |a* - a_hat| stays small (C holds), while
    # the action itself moves 2.5 m/s^2 in one step: more than K1 dt = 1.47
    mon.record(0, {"v": np.array([0.0, 0.0])}, {"v": np.array([0.0, 0.0])})
    assert mon.check(1, {"v": np.array([1.0, 0.0])})
    mon.record(1, {"v": np.array([2.0, 0.0])}, {"v": np.array([1.0, 0.0])})
    assert not mon.check(2, {"v": np.array([2.5, 0.0])})  # 2.5 from a*(-1) = 0 in 2 steps
    assert mon.violations == 1 and mon.max_ratio <= K1 + K2
    plain = BoundMonitor(K1 + K2, DT, T)  # the paper's monitor: C alone
    plain.record(0, {"v": np.array([0.0, 0.0])})
    plain.record(1, {"v": np.array([2.0, 0.0])})
    assert plain.check(2, {"v": np.array([2.5, 0.0])})


def _obs(aid, x, y, vx, vy=0.0):
    return Observation(id=aid, position=np.array([x, y]), velocity=np.array([vx, vy]),
                       heading=np.array([1.0 if vx >= 0 else -1.0, 0.0]))


def test_planner_with_jerk_sets_swerves_less_for_the_same_oncoming_car():
    """The same approach (the other car drives straight at the ego's lane, 0.5 m off,
    36 m away), two corrector set shapes: both find a safe strategy on every tick, and
    with the 'jerk' sets the ego's swerve on the third tick is smaller (-2.58 against
    the ball's -3 m/s^2 across the lane)."""
    lateral = {}
    for shape in ("ball", "jerk"):
        planner = PCPGPlanner(PlannerConfig().replace(reach_set=shape), method="pcpg")
        for k in range(3):
            t = 0.5 * k
            d = planner.step(t, _obs("ego", 5.0 * t, 0.0, 5.0),
                             [_obs("v2", 36.0 - 5.0 * t, 0.5, -5.0)])
            assert d.diagnostics.safe and d.diagnostics.bound_violations == 0
        lateral[shape] = abs(float(d.command[1]))
    assert lateral["ball"] == pytest.approx(3.0)
    assert lateral["jerk"] < lateral["ball"] - 0.2
