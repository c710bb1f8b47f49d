"""Oriented-rectangle collision check and the merge distance metrics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pcpg_sim.core.geometry import (
    longitudinal_gap,
    point_in_polygon,
    project,
    rect_corners,
    rect_distance,
    rects_overlap,
)


def car(x, y, yaw=0.0, length=4.4, width=1.8):
    return rect_corners(np.array([x, y]), yaw, length, width)


def test_rectangles_overlap_only_when_they_touch():
    assert rects_overlap(car(0, 0), car(4.3, 0))  # 4.4 m cars, centres 4.3 m apart
    assert not rects_overlap(car(0, 0), car(4.5, 0))
    assert rects_overlap(car(0, 0), car(0, 1.7))  # side by side, 1.8 m wide
    assert not rects_overlap(car(0, 0), car(0, 1.9))


def test_rotation_matters_where_circles_would_not_tell():
    # centres 3.2 m apart diagonally: aligned cars do not touch, a car rotated 45 deg does
    assert not rects_overlap(car(0, 0), car(2.3, 2.2))
    assert rects_overlap(car(0, 0), car(2.3, 2.2, yaw=math.pi / 4))
    # and a centre-distance 4 m circle test would call the aligned pair a collision
    assert math.hypot(2.3, 2.2) < 4.0


def test_rect_distance():
    assert rect_distance(car(0, 0), car(10.0, 0)) == pytest.approx(5.6)
    assert rect_distance(car(0, 0), car(0, 5.0)) == pytest.approx(3.2)
    assert rect_distance(car(0, 0), car(3.0, 0)) == 0.0
    # corner to corner
    assert rect_distance(car(0, 0), car(7.4, 5.8)) == pytest.approx(5.0)


def test_longitudinal_gap_counts_only_vehicles_in_the_way():
    u = np.array([1.0, 0.0])
    assert longitudinal_gap(car(0, 0), car(14.4, 0.5), u) == pytest.approx(10.0)
    assert longitudinal_gap(car(0, 0), car(-9.4, -1.0), u) == pytest.approx(5.0)
    assert longitudinal_gap(car(0, 0), car(2.0, 3.7), u) is None  # next lane
    assert longitudinal_gap(car(0, 0), car(2.0, 1.0), u) == 0.0  # overlapping


def test_point_in_polygon_and_projection():
    square = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 4.0], [0.0, 4.0]])
    assert point_in_polygon(np.array([5.0, 2.0]), square)
    assert not point_in_polygon(np.array([5.0, 4.5]), square)
    line = np.array([[0.0, 0.0], [10.0, 0.0], [20.0, 10.0]])
    near, tangent, lateral = project(np.array([5.0, 2.0]), line)
    assert near == pytest.approx([5.0, 0.0])
    assert tangent == pytest.approx([1.0, 0.0])
    assert lateral == pytest.approx(2.0)  # left of the driving direction is positive
    _, _, lateral = project(np.array([5.0, -1.0]), line)
    assert lateral == pytest.approx(-1.0)
