"""Issue 16: the simulator's collision metric between the cars' oriented rectangles, exact
over each step's straight-line motion, next to the point model's centre distance."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pcpg_sim.core.geometry import car_corners, convex_gap, rect_distance, swept_gap
from pcpg_sim.core.world import RunTrace, footprint_gaps, run_metrics


def test_the_gap_of_two_cars_one_behind_the_other_is_bumper_to_bumper():
    u = np.array([1.0, 0.0])
    a = car_corners([0.0, 0.0], u, 5.0, 2.0)
    for centre, gap in ((4.9, 0.0), (5.0, 0.0), (7.5, 2.5), (30.0, 25.0)):
        b = car_corners([centre, 0.0], u, 5.0, 2.0)
        assert math.isclose(convex_gap(a, b), gap, abs_tol=1e-12)
        assert math.isclose(rect_distance(a, b), gap, abs_tol=1e-12)  # the older routine


def test_the_gap_of_rotated_cars_matches_a_dense_sampling():
    rng = np.random.default_rng(3)
    for _ in range(12):
        ua = rng.normal(size=2)
        ub = rng.normal(size=2)
        a = car_corners(rng.uniform(-8, 8, 2), ua / np.linalg.norm(ua), 5.0, 2.0)
        b = car_corners(rng.uniform(-8, 8, 2), ub / np.linalg.norm(ub), 4.4, 1.8)
        assert math.isclose(convex_gap(a, b), rect_distance(a, b), abs_tol=1e-9)
        shift = rng.uniform(-10, 10, 2)
        s = np.linspace(0.0, 1.0, 401)
        sampled = min(rect_distance(a + si * shift, b) for si in s)
        exact = swept_gap(a, shift, b)
        assert exact <= sampled + 1e-9  # the exact least gap is never above a sample
        assert sampled - exact <= 0.5 * np.linalg.norm(shift) / 400 + 1e-9


def _trace(ego_x, other_x, v_ego, v_other, sizes):
    n = len(ego_x)
    pos = np.zeros((n, 2, 2))
    pos[:, 0, 0], pos[:, 1, 0] = ego_x, other_x
    vel = np.zeros((n, 2, 2))
    vel[:, 0, 0], vel[:, 1, 0] = v_ego, v_other
    return RunTrace(ids=("ego", "o"), dt=0.5, positions=pos, velocities=vel,
                    commands=np.zeros((n - 1, 2)), decisions=[],
                    sizes=np.asarray(sizes, float), headings=np.tile([1.0, 0.0], (2, 1)))


def test_run_metrics_report_the_rectangles_gap_and_overlap():
    """A 5 m ego closing on a 5 m car from 20 m to 4.9 m between centres: the point model
    (d_safe = 4) sees no collision, the rectangles overlap; the old figures are kept."""
    ego_x = np.array([0.0, 5.0, 10.0, 15.1])
    other_x = np.array([20.0, 20.0, 20.0, 20.0])
    tr = _trace(ego_x, other_x, np.append(np.diff(ego_x) / 0.5, 0.0), 0.0,
                [[5.0, 2.0], [5.0, 2.0]])
    kw = {"heading": np.array([1.0, 0.0]), "desired_speed": 10.0, "safe_distance": 4.0}
    point = run_metrics(tr, **kw)
    cover = run_metrics(tr, footprint=True, **kw)
    assert not point.collision and math.isclose(point.min_distance, 4.9)
    assert point.footprint_collision and point.min_gap == 0.0
    assert cover.collision and cover.collision_time == 1.0  # the step from 1.0 s to 1.5 s
    assert cover.min_distance == point.min_distance
    gaps = footprint_gaps(tr, 1)
    np.testing.assert_allclose(gaps, [10.0, 5.0, 0.0], atol=1e-12)


def test_run_metrics_min_gap_of_cars_passing_side_by_side():
    """Two cars 2.5 m apart laterally passing each other: gap 0.5 m (widths 2 m), the
    centre distance 2.5 m (a point-model collision at d_safe = 4)."""
    n = 9
    ego = np.stack([np.linspace(0, 40, n), np.zeros(n)], axis=1)
    oth = np.stack([np.linspace(40, 0, n), np.full(n, 2.5)], axis=1)
    pos = np.stack([ego, oth], axis=1)
    vel = np.zeros_like(pos)
    vel[:, 0, 0], vel[:, 1, 0] = 10.0, -10.0
    tr = RunTrace(ids=("ego", "o"), dt=0.5, positions=pos, velocities=vel,
                  commands=np.zeros((n - 1, 2)), decisions=[],
                  sizes=np.array([[5.0, 2.0], [5.0, 2.0]]),
                  headings=np.array([[1.0, 0.0], [-1.0, 0.0]]))
    m = run_metrics(tr, heading=np.array([1.0, 0.0]), desired_speed=10.0,
                    safe_distance=4.0, footprint=True)
    assert math.isclose(m.min_gap, 0.5, abs_tol=1e-12)
    assert not m.collision and not m.footprint_collision
    assert math.isclose(m.min_distance, 2.5, abs_tol=1e-12)


def test_a_standing_car_is_drawn_along_its_lane_where_it_stands():
    # two 5 m x 2 m cars at rest, centres 2.6 m apart across, both parked along a lane
    # that has turned 30 deg since the start: drawn along the lane where they stand
    # (RunTrace.orientations) they are side by side, 0.6 m apart; drawn along the start
    # heading (north), skewed 30 deg to the line between them, 0.25 m
    u = np.array([-math.sin(math.pi / 6), math.cos(math.pi / 6)])
    n = np.array([-u[1], u[0]])
    pos = np.tile(np.stack([np.zeros(2), 2.6 * n]), (2, 1, 1))  # (2 samples, 2 cars, 2)
    base = {"ids": ("ego", "v2"), "dt": 0.5, "positions": pos, "velocities": np.zeros_like(pos),
                "commands": np.zeros((1, 2)), "decisions": [], "sizes": np.array([[5.0, 2.0]] * 2),
                "headings": np.array([[0.0, 1.0], [0.0, 1.0]])}
    start = footprint_gaps(RunTrace(**base), 1)
    here = footprint_gaps(RunTrace(**base, orientations=np.tile(u, (2, 2, 1))), 1)
    assert float(here[0]) == pytest.approx(0.6, abs=1e-9)
    assert float(start[0]) == pytest.approx(0.2517, abs=1e-4)
