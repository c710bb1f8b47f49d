"""The intersection with curved turning paths: the turning polylines' geometry (tangent
continuity, radii, where they end), the conflict points between the cars' paths, the
drivable surface and the metrics on it, and the path world keeping every car on its
polyline."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from pcpg_planner.core.planner import Decision
from pcpg_sim.core.geometry import car_corners
from pcpg_sim.core.loader import load_scenario
from pcpg_sim.core.runner import simulate
from pcpg_sim.core.scenarios._turning import ARC_STEP, off_surface, turn_polyline
from pcpg_sim.core.scenarios.intersection_turns import geometries
from pcpg_sim.core.world import RunTrace


def _scenario():
    return load_scenario("intersection_turns")


def _heading_changes(points: np.ndarray) -> np.ndarray:
    seg = np.diff(points, axis=0)
    ang = np.arctan2(seg[:, 1], seg[:, 0])
    return np.abs((np.diff(ang) + math.pi) % (2 * math.pi) - math.pi)


def _crossings(a: np.ndarray, b: np.ndarray) -> list[np.ndarray]:
    """The points where polylines ``a`` and ``b`` cross (segment against segment)."""
    out = []
    for i in range(a.shape[0] - 1):
        p, r = a[i], a[i + 1] - a[i]
        for j in range(b.shape[0] - 1):
            q, s = b[j], b[j + 1] - b[j]
            den = r[0] * s[1] - r[1] * s[0]
            if abs(den) < 1e-12:
                continue
            t = ((q - p)[0] * s[1] - (q - p)[1] * s[0]) / den
            u = ((q - p)[0] * r[1] - (q - p)[1] * r[0]) / den
            if 0.0 <= t < 1.0 and 0.0 <= u < 1.0:
                out.append(p + t * r)
    return out


def test_the_turns_are_quarter_arcs_of_their_radii_joined_tangent_continuously():
    c = _scenario().config
    g = geometries(c)
    assert (g["ego"].turn, g["ego"].radius, g["v3"].turn, g["v3"].radius) == (
        "left", 12.0, "right", 10.0)
    for aid, geo in g.items():
        pts = turn_polyline(geo)
        # no kink anywhere: at most one arc step between consecutive segments, also
        # where the approach meets the arc and the arc meets the exit
        assert _heading_changes(pts).max() <= ARC_STEP + 1e-9, aid
        seg = np.diff(pts, axis=0)
        first, last = seg[0] / np.hypot(*seg[0]), seg[-1] / np.hypot(*seg[-1])
        assert np.allclose(first, geo.u) and np.allclose(last, geo.exit_direction()), aid
        if geo.turn == "straight":
            assert _heading_changes(pts).max() < 1e-9
            continue
        # the arc: every point between its ends at the radius from its centre, and the
        # radius at its start perpendicular to the approach (tangency)
        d = np.hypot(*(pts - geo.centre).T)
        on_arc = np.abs(d - geo.radius) < 1e-9
        assert on_arc.sum() == int(math.ceil(0.5 * math.pi / ARC_STEP)) + 1, aid
        start = pts[np.flatnonzero(on_arc)[0]]
        assert abs(float((start - geo.centre) @ geo.u)) < 1e-9
        # a 90 deg turn: the heading turns by pi/2 in total (left +, right -)
        total = float(np.sum(np.diff(np.unwrap(np.arctan2(seg[:, 1], seg[:, 0])))))
        assert math.isclose(total, math.pi / 2 if geo.turn == "left" else -math.pi / 2,
                            abs_tol=1e-9), aid


def test_the_turns_end_on_their_exit_lanes_and_the_ego_and_v3_share_one():
    g = geometries(_scenario().config)
    ego, v3 = turn_polyline(g["ego"]), turn_polyline(g["v3"])
    # ego: north, left onto the westbound lane (1.75 m north of the east-west road's
    # centreline); its arc (centre (-10.25, -10.25)) ends at (-10.25, 1.75)
    assert np.allclose(g["ego"].centre, [-10.25, -10.25])
    assert np.allclose(g["v3"].centre, [-11.75, 11.75])
    for pts in (ego, v3):
        tail = pts[-10:]
        assert np.allclose(tail[:, 1], 1.75) and np.all(np.diff(tail[:, 0]) < 0)
    # the arcs' ends: the ego's 1.5 m east of v3's, both on y = 1.75
    assert np.min(np.hypot(*(ego - [-10.25, 1.75]).T)) < 1e-9
    assert np.min(np.hypot(*(v3 - [-11.75, 1.75]).T)) < 1e-9


def test_the_conflict_points_are_where_the_module_claims():
    """The ego's arc crosses v2's southbound lane (x = -1.75) and v4's eastbound lane
    (y = -1.75) at (-1.75, -1.78) and (-1.78, -1.75): (x + 10.25)^2 + (y + 10.25)^2 =
    144 with the other coordinate -1.75; v3's path joins the ego's only on the common
    exit lane (no crossing), and v2 and v4 cross at (-1.75, -1.75)."""
    g = geometries(_scenario().config)
    pts = {a: turn_polyline(geo) for a, geo in g.items()}
    y = -10.25 + math.sqrt(144.0 - 8.5 ** 2)
    for other, where in (("v2", [-1.75, y]), ("v4", [y, -1.75])):
        hits = _crossings(pts["ego"], pts[other])
        assert len(hits) == 1, (other, hits)
        # the polyline's chords lie inside the arc, within 12 (1 - cos 2.5 deg) = 11 mm
        assert np.hypot(*(hits[0] - where)) < 0.02, (other, hits[0], where)
    assert _crossings(pts["ego"], pts["v3"]) == []
    (hit,) = _crossings(pts["v2"], pts["v4"])
    assert np.allclose(hit, [-1.75, -1.75])


def test_every_path_keeps_its_car_on_the_drivable_surface():
    c = _scenario().config
    for aid, geo in geometries(c).items():
        pts = turn_polyline(geo)
        seg = np.diff(pts, axis=0)
        for p, d in zip(pts[:-1], seg):
            corners = car_corners(p, d / np.hypot(*d), c.car_length, c.car_width)
            assert max(off_surface(x, c.lane_width, c.curb_radius) for x in corners) == 0.0, (
                aid, p)


def test_the_surface_is_the_roads_and_the_kerb_fillets():
    h, rc = 3.5, 8.25
    assert off_surface(np.array([0.0, 40.0]), h, rc) == 0.0  # on the north road
    assert math.isclose(off_surface(np.array([20.0, 5.0]), h, rc), 1.5)  # beside the east road
    # in the north-east fillet: the kerb circle's centre (11.75, 11.75), radius 8.25
    assert off_surface(np.array([4.0, 4.0]), h, rc) == 0.0
    r = math.hypot(11.75 - 8.0, 11.75 - 8.0)
    assert math.isclose(off_surface(np.array([8.0, 8.0]), h, rc), rc - r)


def _trace(ego_pos: np.ndarray, ego_vel: np.ndarray) -> RunTrace:
    n1 = ego_pos.shape[0]
    park = [np.tile([500.0 + 20 * j, 500.0], (n1, 1)) for j in range(3)]
    pos = np.stack([ego_pos, *park], axis=1)
    vel = np.stack([ego_vel, *[np.zeros((n1, 2))] * 3], axis=1)
    return RunTrace(ids=("ego", "v2", "v3", "v4"), dt=0.5, positions=pos, velocities=vel,
                    commands=np.zeros((n1 - 1, 2)), decisions=list[Decision](),
                    sizes=np.full((4, 2), [5.0, 2.0]), headings=np.tile([0.0, 1.0], (4, 1)))


def test_on_its_path_the_ego_is_on_the_road_and_off_it_to_the_right():
    sc = _scenario()
    lane = sc.lanes()["ego"]
    s = 5.0 * np.arange(25) * 0.5
    pts, tan = lane.sample(s)
    trace = _trace(pts, 5.0 * tan)
    m, extra = sc.run_metrics(trace), sc.extra_metrics(trace)
    assert extra["off_road_s"] == 0.0 and extra["turned"] == 1.0
    assert m.speed_dev_max < 1e-9 and m.heading_dev_max_deg < 1e-6
    assert not m.collision
    # 2.5 m right of the lane centre along +y: the right side at x = 5.25, past the
    # north-south road's edge (3.5) by 1.75 m, away from the crossing (|y| > 11.75)
    y = np.arange(25) * 2.5 - 25.0
    trace = _trace(np.stack([np.full_like(y, 4.25), y], axis=1), np.tile([0.0, 5.0], (25, 1)))
    extra = sc.extra_metrics(trace)
    assert math.isclose(extra["edge_excess_m"], 1.75, abs_tol=1e-9)
    assert 0.0 < extra["off_road_s"] < 12.0


@pytest.mark.parametrize("method", ["pcpg", "pcca-clipped"])
def test_the_path_world_keeps_every_car_on_its_polyline(method):
    sc = _scenario()
    sc = dataclasses.replace(sc, config=dataclasses.replace(sc.config, duration=4.0))
    sample = {"theta_v2": 5.0, "vd_v2": 8.0, "theta_v3": 5.0, "vd_v3": 4.0,
              "theta_v4": 5.0, "vd_v4": 8.0}
    trace, _ = simulate(sc, sample, method)
    lanes = sc.lanes()
    for j, aid in enumerate(trace.ids):
        lats = [abs(lanes[aid].project(p)[1]) for p in trace.positions[:, j]]
        assert max(lats) < 0.02, (aid, max(lats))  # on the polyline (its chords)
        speed = [float(np.hypot(*v)) for v in trace.velocities[:, j]]
        assert min(speed) >= 0.0
        arc = [lanes[aid].project(p)[0] for p in trace.positions[:, j]]
        assert np.all(np.diff(arc) >= -1e-9), aid  # never backwards
    assert sc.extra_metrics(trace)["off_road_s"] == 0.0
