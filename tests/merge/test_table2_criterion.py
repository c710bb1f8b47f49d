"""Table II's safety criterion (observation 2) on constructed trajectories: the minimum
longitudinal distance is taken over the steps after the first commanded one (step 0,
the shared recorded start, is left out), and within ``distance_tie`` is a tie."""

from __future__ import annotations

import numpy as np
import pytest

from pcpg_sim.core.merge import (
    JUDGED_FROM_STEP,
    Episode,
    Lane,
    MergeConfig,
    episode_metrics,
    judge_distance,
)

STEPS = 21  # 2 s at 0.1 s
SPEED = 15.0  # [m/s] the lead car, along +x in lane 5
LENGTH = 4.4  # [m] every car
LEAD_X0 = 100.0  # [m] the lead car's centre at step 0


def road() -> tuple[Lane, ...]:
    xs = np.linspace(0.0, 400.0, 41)
    return (Lane("5", "main5", np.stack([xs, np.full_like(xs, 1.85)], 1),
                 np.stack([xs, np.full_like(xs, -1.85)], 1)),)


def lead_x() -> np.ndarray:
    return LEAD_X0 + SPEED * np.arange(STEPS) * 0.1


def follower(gaps: np.ndarray) -> np.ndarray:
    """Positions (K, 2) in lane 5 behind the lead car, bumper-to-bumper ``gaps`` [m]."""
    return np.stack([lead_x() - LENGTH - gaps, np.zeros(STEPS)], 1)


def episode(human_gaps: np.ndarray) -> Episode:
    pos = np.stack([lead_x(), np.zeros(STEPS)], 1)[:, None, :]
    vel = np.zeros_like(pos)
    vel[..., 0] = SPEED
    human = follower(human_gaps)
    return Episode(id="hand", dt=0.1, merge_step=0, other_ids=("lead",), positions=pos,
                   velocities=vel, yaws=np.zeros((STEPS, 1)), sizes=np.array([[LENGTH, 1.8]]),
                   human_id="h", human_positions=human,
                   human_velocities=np.gradient(human, 0.1, axis=0),
                   human_yaws=np.zeros(STEPS), human_size=(LENGTH, 1.8), lanes=road())


def gaps(start: float, low: float) -> np.ndarray:
    """``start`` at step 0, then down to ``low`` at step 10 and back up."""
    g = low + 0.3 * np.abs(np.arange(STEPS) - 10)
    g[0] = start
    return g


def judge(human_gaps: np.ndarray, ego_gaps: np.ndarray) -> tuple[str, float, float]:
    ep = episode(human_gaps)
    tie = MergeConfig().distance_tie
    h = episode_metrics(ep, ep.human_positions, ep.human_velocities, ep.human_yaws,
                        ep.human_size)
    ego = follower(ego_gaps)
    p = episode_metrics(ep, ego, np.gradient(ego, 0.1, axis=0), np.zeros(STEPS),
                        ep.human_size)
    return judge_distance(p.min_distance_judged, h.min_distance_judged, tie), h, p


def test_the_decided_tie_is_five_centimetres_and_step_0_is_left_out():
    assert MergeConfig().distance_tie == 0.05
    assert JUDGED_FROM_STEP == 1


def test_step_0_the_shared_recorded_start_is_not_judged():
    # both start 5 m behind the lead (the recorded state); afterwards the human keeps
    # 8 m at the least, the ego 9 m
    verdict, h, p = judge(gaps(5.0, 8.0), gaps(5.0, 9.0))
    assert h.min_distance == pytest.approx(5.0) and p.min_distance == pytest.approx(5.0)
    assert h.min_distance_judged == pytest.approx(8.0)
    assert p.min_distance_judged == pytest.approx(9.0)
    assert (p.min_distance_step, p.min_distance_vehicle) == (10, "lead")
    assert verdict == "win"  # by every step it would be 5.0 against 5.0, no win


@pytest.mark.parametrize(("ego_low", "expected"), [
    (8.04, "tie"),  # 0.04 m more: within the tie
    (7.96, "tie"),  # 0.04 m less: a tie, not worse
    (8.06, "win"),
    (7.94, "loss"),
    (8.00, "tie"),
])
def test_win_tie_and_loss_around_the_human_minimum(ego_low, expected):
    verdict, h, p = judge(gaps(20.0, 8.0), gaps(20.0, ego_low))
    assert h.min_distance_judged == pytest.approx(8.0)
    assert p.min_distance_judged == pytest.approx(ego_low)
    assert verdict == expected


def test_nobody_in_the_way_compares_as_equal_and_larger():
    assert judge_distance(np.inf, np.inf, 0.05) == "tie"
    assert judge_distance(np.inf, 3.0, 0.05) == "win"
    assert judge_distance(3.0, np.inf, 0.05) == "loss"
