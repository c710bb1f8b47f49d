"""DiagnosticArray and MarkerArray builders."""

from __future__ import annotations

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticStatus
from visualization_msgs.msg import Marker

from pcpg_msgs_py.diagnostics import Level, make_diagnostics, read_diagnostics
from pcpg_msgs_py.errors import MsgsError
from pcpg_msgs_py.markers import GREEN, YELLOW, MarkerStream, make_markers
from pcpg_msgs_py.types import PredictionData, Snapshot


def test_diagnostics_round_trip() -> None:
    array = make_diagnostics(
        2.5,
        [
            (
                "predictor",
                "OK",
                "solved",
                {"solve_time": 0.0125, "iterations": 7, "converged": True},
            ),
            ("corrector", Level.WARN, "fallback used", {"omega_norm": 1e-3}),
            ("sim", "ERROR", "command timeout", {}),
        ],
    )
    assert (array.header.stamp.sec, array.header.stamp.nanosec) == (2, 500_000_000)
    assert [s.level for s in array.status] == [
        DiagnosticStatus.OK,
        DiagnosticStatus.WARN,
        DiagnosticStatus.ERROR,
    ]
    assert array.status[0].hardware_id == "pcpg"
    parsed = read_diagnostics(array)
    level, message, values = parsed["predictor"]
    assert level is Level.OK and message == "solved"
    assert values == {"solve_time": "0.0125", "iterations": "7", "converged": "true"}
    assert float(parsed["corrector"][2]["omega_norm"]) == 1e-3
    assert parsed["sim"][0] is Level.ERROR


def test_diagnostics_bad_level() -> None:
    with pytest.raises(MsgsError, match="Diagnostic level 'FINE' of 'x' is not one of"):
        make_diagnostics(0.0, [("x", "FINE", "", {})])


def test_markers_like_fig_6(make_obs) -> None:
    ego = make_obs("ego", 1.0, position=(0.0, 0.0))
    other = make_obs("car", 1.0, position=(10.0, 1.0), yaw=None)
    snap = Snapshot(1.0, ego, (other,))
    steps = np.arange(1, 5, dtype=float)[:, None, None] * np.ones((4, 2, 2))
    pred = PredictionData(1.0, ("ego", "car"), 0.5, steps, steps, steps)
    corr = PredictionData(1.0, ("ego", "car"), 0.5, steps + 1, steps, steps)
    array = make_markers(snap, prediction=pred, corrected=corr)
    markers = array.markers
    assert {m.action for m in markers} == {Marker.ADD}  # no DELETEALL
    by_ns: dict[str, list[Marker]] = {}
    for m in markers:
        by_ns.setdefault(m.ns, []).append(m)
        assert (m.header.stamp.sec, m.header.frame_id) == (1, "map")
    assert sorted(by_ns) == ["agents", "corrected", "labels", "predicted", "safety"]
    assert [m.type for m in by_ns["agents"]] == [Marker.CYLINDER] * 2
    circle = by_ns["safety"][1]
    assert circle.type == Marker.LINE_STRIP
    radii = [np.hypot(p.x - 10.0, p.y - 1.0) for p in circle.points]
    assert np.allclose(radii, 2.0)
    path = by_ns["predicted"][1]
    assert path.type == Marker.LINE_STRIP and len(path.points) == 5  # observed + 4 steps
    assert (path.points[0].x, path.points[0].y) == (10.0, 1.0)
    assert (path.color.r, path.color.g, path.color.b) == pytest.approx(YELLOW[:3])
    green = by_ns["corrected"][0]
    assert (green.color.r, green.color.g, green.color.b) == pytest.approx(GREEN[:3])
    assert green.points[1].x == 2.0
    assert [m.text for m in by_ns["labels"]] == ["ego", "car"]
    assert (by_ns["agents"][0].color.b, by_ns["agents"][1].color.r) == (1.0, 1.0)  # blue, red


def test_a_nodes_markers_delete_only_its_own_stale_markers(make_obs) -> None:
    """Tick 1: ego + two cars; tick 2: one car left. The second message re-adds what is
    still there and DELETEs the left car's markers by ns/id, in the node's namespaces
    only; another node's stream (its own namespaces) is never touched."""
    def tick(stamp: float, ids: tuple[str, ...]) -> Snapshot:
        others = tuple(make_obs(i, stamp, position=(5.0 * k, 1.0))
                       for k, i in enumerate(ids, 1))
        return Snapshot(stamp, make_obs("ego", stamp, position=(0.0, 0.0)), others)

    corrector, predictor = MarkerStream(), MarkerStream()
    first = corrector.next(make_markers(tick(1.0, ("a", "b")), node="corrector")).markers
    assert [(m.ns, m.id, m.action) for m in first] == [
        (f"corrector/{kind}", i, Marker.ADD) for i in range(3)
        for kind in ("agents", "safety", "labels")]
    other = predictor.next(make_markers(tick(1.0, ("a", "b")), node="predictor")).markers
    assert {m.ns.split("/")[0] for m in other} == {"predictor"}
    second = corrector.next(make_markers(tick(1.5, ("a",)), node="corrector")).markers
    actions = [(m.ns, m.id, m.action) for m in second]
    assert actions == [(f"corrector/{kind}", i, Marker.ADD) for i in range(2)
                       for kind in ("agents", "safety", "labels")] + [
        ("corrector/agents", 2, Marker.DELETE), ("corrector/labels", 2, Marker.DELETE),
        ("corrector/safety", 2, Marker.DELETE)]
    assert all((m.header.stamp.sec, m.header.stamp.nanosec) == (1, 500_000_000)
               for m in second)
    third = corrector.next(make_markers(tick(2.0, ("a",)), node="corrector")).markers
    assert Marker.DELETE not in {m.action for m in third}  # deleted once
    assert Marker.DELETEALL not in {m.action for m in first + other + second + third}
