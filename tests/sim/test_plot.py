"""The run figure (``pcpg demo``, ``pcpg run/sim --plot``, ``pcpg plot``): equal-aspect
trajectories with the legend outside the data, the ego-to-agent distance against d_safe,
and the ego's commands against the action box; a landscape picture, never a tall strip."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pcpg_sim.cli import main as pcpg_main
from pcpg_sim.commands.plot import trace_from_bag
from pcpg_sim.core.runner import simulate
from pcpg_sim.core.study import study_scenario
from pcpg_sim.plot import run_figure

BAGS = Path(__file__).resolve().parents[2] / "bags"
TITLES = ("trajectories", "ego-to-agent distance", "ego command")


def _panels(fig):  # type: ignore[no-untyped-def]
    by_title = {ax.get_title(): ax for ax in fig.axes}
    assert set(by_title) == set(TITLES)
    return [by_title[t] for t in TITLES]


def _horizontal_levels(ax):  # type: ignore[no-untyped-def]
    """The y of every horizontal line (axhline) of ``ax``."""
    out = []
    for line in ax.get_lines():
        x, y = line.get_xdata(), np.asarray(line.get_ydata(), float)
        if len(y) == 2 and y[0] == y[1] and tuple(x) == (0, 1):
            out.append(float(y[0]))
    return sorted(out)


def _png_size(path: Path) -> tuple[int, int]:
    from PIL import Image

    with Image.open(path) as im:
        return im.size


@pytest.fixture(scope="module")
def oncoming_run():  # type: ignore[no-untyped-def]
    sc = study_scenario("oncoming")
    trace, metrics = simulate(sc, sc.sample(np.random.default_rng([0, 0])), "pcpg")
    return trace, metrics


def test_run_figure_has_the_three_panels_with_the_run_data(oncoming_run):
    import matplotlib.pyplot as plt

    trace, metrics = oncoming_run
    fig = run_figure(trace, title="t", safe_distance=4.0, accel_max=3.0)
    try:
        traj, dist, cmd = _panels(fig)
        assert traj.get_aspect() == 1.0  # equal aspect: metres are metres both ways
        # the legends sit outside the data area of their panels
        fig.canvas.draw()
        for ax in (traj, dist, cmd):
            assert not ax.get_legend().get_window_extent().overlaps(ax.get_window_extent())
        labels = [t.get_text() for t in traj.get_legend().get_texts()]
        assert {"ego", "v2", "predicted (a+)", "corrected"} <= set(labels)
        # distance: the sampled centre distance to v2, against the 4 m line
        d = np.linalg.norm(trace.positions[:, 1] - trace.positions[:, 0], axis=1)
        (line,) = [ln for ln in dist.get_lines() if ln.get_label() == "v2"]
        np.testing.assert_allclose(line.get_ydata(), d)
        np.testing.assert_allclose(line.get_xdata(), trace.dt * np.arange(len(d)))
        assert _horizontal_levels(dist) == [4.0]
        note = " ".join(t.get_text() for t in dist.texts)
        assert f"minimum {metrics.min_distance:.2f} m" in note
        # commands: a_x, a_y held over each tick, inside the +-3 box; |a| may leave it
        for k, name in enumerate(("a_x", "a_y")):
            (line,) = [ln for ln in cmd.get_lines() if ln.get_label() == name]
            np.testing.assert_allclose(line.get_ydata()[:-1], trace.commands[:, k])
        assert _horizontal_levels(cmd) == [-3.0, 3.0]
        assert cmd.get_ylim()[1] >= 3.0 * np.sqrt(2.0)
    finally:
        plt.close(fig)


@pytest.mark.parametrize("bag", ["oncoming_pcpg", "intersection_pcpg"])
def test_pcpg_plot_of_a_bag_draws_the_panels_landscape(bag, tmp_path, capsys):
    out = tmp_path / "fig.png"
    assert pcpg_main(["plot", str(BAGS / bag), "--out", str(out)]) == 0
    width, height = _png_size(out)
    assert 1.1 <= width / height <= 2.6, (width, height)  # not a tall (or thin) strip
    trace = trace_from_bag(BAGS / bag)
    # the bag's own commands and limits: one command per tick, d_safe and the box recorded
    assert len(trace.commands) == len(trace.decisions) == len(trace.positions)
    assert trace.planner["safe_distance"] == 4.0 and trace.planner["accel_max"] == 3.0
    import matplotlib.pyplot as plt

    fig = run_figure(trace)
    try:
        traj, dist, cmd = _panels(fig)
        assert traj.get_aspect() == 1.0
        assert {ln.get_label() for ln in dist.get_lines()} >= set(trace.ids[1:])
        assert {"a_x", "a_y"} <= {ln.get_label() for ln in cmd.get_lines()}
    finally:
        plt.close(fig)


def test_a_tall_view_is_turned_not_squeezed(oncoming_run, tmp_path):
    """The oncoming road runs along y (80 m by 10 m): drawn across the page, y to the
    right, so the image is wide; a mirror image would flip left and right of the road."""
    import matplotlib.pyplot as plt

    trace, _ = oncoming_run
    fig = run_figure(trace)
    try:
        traj = _panels(fig)[0]
        assert traj.get_xlabel().startswith("y [m]") and traj.get_ylabel() == "x [m]"
        assert traj.yaxis_inverted()  # (x, y) -> (y, -x): a rotation
        (ego,) = [ln for ln in traj.get_lines() if ln.get_label() == "ego"]
        np.testing.assert_allclose(ego.get_xdata(), trace.positions[:, 0, 1])
        np.testing.assert_allclose(ego.get_ydata(), trace.positions[:, 0, 0])
    finally:
        plt.close(fig)


def test_a_bag_of_agents_coming_and_going_draws_the_closest_named(tmp_path):
    """An odometry-only bag (as the NGSIM episodes): ego and 10 agents, agent i in view
    from sample i on. Every sample of the ego is drawn (NaN where an agent is not yet in
    view), the 6 agents that come closest are named in the legends, the rest are one
    grey entry, and the distance note is the true minimum over the agents in view."""
    import matplotlib.pyplot as plt

    from pcpg_msgs_py.bag import BagWriter
    from pcpg_msgs_py.convert import to_odometry
    from pcpg_msgs_py.topics import AGENTS_ODOM, EGO_ODOM
    from pcpg_msgs_py.types import Observation

    bag, dt, n = tmp_path / "bag", 0.1, 20
    with BagWriter(bag) as writer:
        for k in range(n):
            t = k * dt
            writer.write(EGO_ODOM, to_odometry(Observation("ego", t, (10.0 * t, 0.0),
                                                           (10.0, 0.0))), round(t * 1e9))
            for i in range(min(k + 1, 10)):  # a{i} joins at sample i, 5 + 2 i m to the left
                obs = Observation(f"a{i}", t, (10.0 * t, 5.0 + 2.0 * i), (10.0, 0.0))
                writer.write(AGENTS_ODOM, to_odometry(obs), round(t * 1e9))
    trace = trace_from_bag(bag)
    assert trace.ids[0] == "ego" and len(trace.ids) == 11 and trace.positions.shape == (n, 11, 2)
    assert np.isnan(trace.positions[:9, 10]).all() and np.isfinite(trace.positions[9:]).all()
    assert trace.commands.shape == (0, 2) and trace.planner == {}
    fig = run_figure(trace)
    try:
        traj, dist, cmd = _panels(fig)
        names = {t.get_text() for t in traj.get_legend().get_texts()}
        assert {"ego", "a0", "a1", "a2", "a3", "a4", "a5", "other agents"} <= names
        assert not names & {"a6", "a7", "a8", "a9"}
        assert "minimum 5.00 m" in " ".join(t.get_text() for t in dist.texts)
        assert "no ego commands recorded" in " ".join(t.get_text() for t in cmd.texts)
    finally:
        plt.close(fig)
