"""Figures: one run (the paper's Fig. 6 view of the trajectories, predicted paths in
yellow, corrected paths in green, beside the ego-to-agent distance and the ego's commands
over time) and a study's summaries. Matplotlib with the Agg backend, PNG output."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["plot_decision_times", "plot_min_distance_histogram", "plot_prediction_error",
           "plot_run", "plot_study", "run_figure"]


def _pyplot():  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: Path) -> Path:  # type: ignore[no-untyped-def]
    """Lay out, write the PNG (creating its folder) and free the figure."""
    import matplotlib.pyplot as plt

    if fig.get_layout_engine() is None:
        fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


#: colours of the ego (first) and the others, the same in every panel of a run
COLOURS = ("tab:blue", "tab:red", "tab:purple", "tab:orange", "tab:brown", "tab:olive",
           "tab:cyan", "tab:pink", "tab:gray")
#: a view whose height exceeds its width by this factor is drawn turned a quarter, so the
#: road runs across the page instead of down a thin strip
TURN_ABOVE = 1.6
#: time marks along every track [s]: positions at the same mark are simultaneous
MARK_EVERY_S = 5.0
#: agents named in the legends (the ones that come closest to the ego); the rest are grey
LABELLED = 6
OTHERS_COLOUR = "0.65"


def _view(positions: np.ndarray, radius: float, margin: float) -> tuple[np.ndarray, np.ndarray]:
    """The drawn box: the ego's track and ``margin`` around it, cut to where the others
    are (they are drawn where they interact, not along their whole run)."""
    ego = positions[:, 0]
    every = positions.reshape(-1, 2)
    lo = np.maximum(np.nanmin(ego, axis=0) - margin, np.nanmin(every, axis=0)) - radius
    hi = np.minimum(np.nanmax(ego, axis=0) + margin, np.nanmax(every, axis=0)) + radius
    return lo, hi


def _labelled(positions: np.ndarray) -> dict[int, str]:
    """The colour of the ego (index 0) and of the :data:`LABELLED` others that come
    closest to it, in index order (an agent out of view at a sample has NaN there)."""
    gaps = np.linalg.norm(positions[:, 1:] - positions[:, :1], axis=2)
    closest = [np.nanmin(g) if np.isfinite(g).any() else np.inf for g in gaps.T]
    chosen = sorted(1 + int(j) for j in np.argsort(closest, kind="stable")[:LABELLED])
    return {j: COLOURS[k % len(COLOURS)] for k, j in enumerate([0, *chosen])}


def _style(j: int, labelled: dict[int, str], aid: str,
           first_grey: bool) -> tuple[str, str | None]:
    """Colour and legend label of agent ``j``: its own for a labelled one, one shared
    grey entry for the rest."""
    if j in labelled:
        return labelled[j], (f"{aid} (ego)" if j == 0 and aid != "ego" else aid)
    return OTHERS_COLOUR, "other agents" if first_grey else None


def _time_axes(trace: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Sample times of the positions, the ego commands (one per tick, held for a tick)
    and their times. A trace may carry ``times`` (a bag's stamps); else ``dt`` spacing."""
    n = len(trace.positions)
    times = getattr(trace, "times", None)
    times = np.asarray(times, float) if times is not None else trace.dt * np.arange(n)
    cmds = np.asarray(getattr(trace, "commands", np.empty((0, 2))), float).reshape(-1, 2)
    ctimes = getattr(trace, "command_times", None)
    ctimes = (np.asarray(ctimes, float) if ctimes is not None
              else trace.dt * np.arange(len(cmds)))
    return times, cmds, ctimes


def _draw_trajectories(ax: Any, trace: Any, times: np.ndarray, *, radius: float,
                       every: int, margin: float) -> bool:
    """The Fig. 6 panel, equal aspect; returns whether the view was turned a quarter
    (then +y runs to the right and +x down: a rotation, not a mirror image)."""
    import matplotlib.pyplot as plt

    lo, hi = _view(trace.positions, radius, margin)
    span = hi - lo
    turned = bool(span[1] > TURN_ABOVE * span[0])

    def show(p: np.ndarray) -> np.ndarray:
        return np.asarray(p)[..., ::-1] if turned else np.asarray(p)

    for k, dec in enumerate(trace.decisions):
        if k % every:
            continue
        for name, pred, colour in (("predicted (a+)", dec.prediction, "gold"),
                                   ("corrected", dec.corrected, "limegreen")):
            for j in range(1, len(pred.ids)):
                line = show(np.vstack([trace.positions[k, j], pred.positions[:, j]]))
                ax.plot(line[:, 0], line[:, 1], color=colour, lw=1.0, alpha=0.8,
                        label=name if (k == 0 and j == 1) else None, zorder=1)
    marks = [int(k) for k in np.flatnonzero(np.isclose(np.mod(times - times[0] + 1e-9,
                                                              MARK_EVERY_S), 0, atol=1e-6))]
    labelled, grey = _labelled(trace.positions), True
    for j, aid in enumerate(trace.ids):
        col, label = _style(j, labelled, aid, grey)
        grey = grey and j in labelled
        p = show(trace.positions[:, j])
        ax.plot(p[:, 0], p[:, 1], "o-", color=col, ms=2.5, lw=0.6, label=label,
                zorder=3 if j in labelled else 2)
        for q in p[::every]:
            if np.isfinite(q).all():
                ax.add_patch(plt.Circle(tuple(q), radius, fill=False, ls=":", color=col,
                                        lw=0.5, alpha=0.7))
        ax.plot(p[marks, 0], p[marks, 1], "o", ms=5, mfc=col, mec="k", mew=0.8,
                zorder=4 if j in labelled else 2)
        if j == 0:
            for k in marks:
                ax.annotate(f"{times[k] - times[0]:g} s", p[k], textcoords="offset points",
                            xytext=(3, 4), fontsize=6.5, zorder=5)
    ax.plot([], [], "o", ms=5, mfc="w", mec="k", mew=0.8,
            label=f"every {MARK_EVERY_S:g} s (same time)")
    ax.add_patch(plt.Circle((np.nan, np.nan), radius, fill=False, ls=":", color="0.3",
                            label=f"safety circle (r = {radius:g} m)"))
    d_lo, d_hi = show(lo), show(hi)
    ax.set_xlim(min(d_lo[0], d_hi[0]), max(d_lo[0], d_hi[0]))
    ax.set_ylim(min(d_lo[1], d_hi[1]), max(d_lo[1], d_hi[1]))
    if turned:
        ax.invert_yaxis()
    ax.set_aspect("equal")
    ax.set_xlabel("y [m]  (view turned: +y to the right)" if turned else "x [m]")
    ax.set_ylabel("x [m]" if turned else "y [m]")
    ax.set_title("trajectories", fontsize=9)
    ax.grid(alpha=0.3)
    return turned


def _draw_distances(ax: Any, trace: Any, times: np.ndarray, safe_distance: float) -> None:
    """Centre distance of the ego to every other agent at each sample, against d_safe;
    the exact minimum between samples (the study's metric) in the panel's note."""
    from pcpg_planner.core.metrics import pairwise_min_distance

    ego = trace.positions[:, 0]
    best, when = np.inf, (np.nan, np.nan)
    labelled, grey = _labelled(trace.positions), True
    for j in range(1, len(trace.ids)):
        col, label = _style(j, labelled, trace.ids[j], grey)
        grey = grey and j in labelled
        d = np.linalg.norm(trace.positions[:, j] - ego, axis=1)
        ax.plot(times - times[0], d, ".-", color=col, lw=1.2 if j in labelled else 0.7,
                ms=3, label=label, zorder=3 if j in labelled else 2)
        exact = pairwise_min_distance(ego, trace.positions[:, j])
        if np.isfinite(exact).any() and float(np.nanmin(exact)) < best:
            k = int(np.nanargmin(exact))
            best, when = float(exact[k]), (times[k] - times[0], times[k + 1] - times[0])
    ax.axhspan(0.0, safe_distance, color="tab:red", alpha=0.08, lw=0)
    ax.axhline(safe_distance, color="tab:red", ls="--", lw=1.0,
               label=f"d_safe = {safe_distance:g} m")
    if np.isfinite(best):
        ax.text(0.99, 0.97, f"minimum {best:.2f} m (t {when[0]:g}-{when[1]:g} s)",
                transform=ax.transAxes, ha="right", va="top", fontsize=7.5,
                bbox={"fc": "w", "ec": "0.7", "alpha": 0.9})
        ax.set_ylim(0.0, max(5.0 * safe_distance, 2.0 * best))
    ax.set_xlim(0.0, times[-1] - times[0])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("centre distance [m]")
    ax.set_title("ego-to-agent distance", fontsize=9)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0)
    ax.grid(alpha=0.3)


def _draw_commands(ax: Any, cmds: np.ndarray, ctimes: np.ndarray, t0: float, t_end: float,
                   accel_max: float) -> None:
    """The ego's commanded accelerations (held over each tick) inside the action box."""
    ax.axhspan(-accel_max, accel_max, color="tab:green", alpha=0.07, lw=0)
    for s in (-1.0, 1.0):
        ax.axhline(s * accel_max, color="tab:green", ls="--", lw=1.0,
                   label=f"box ±{accel_max:g} m/s² (each axis)" if s > 0 else None)
    if len(cmds):
        dt = float(np.median(np.diff(ctimes))) if len(ctimes) > 1 else 0.0
        t = np.append(ctimes - t0, ctimes[-1] - t0 + dt)
        for c, name, col in ((0, "a_x", "tab:blue"), (1, "a_y", "tab:orange")):
            ax.step(t, np.append(cmds[:, c], cmds[-1, c]), where="post", color=col, lw=1.3,
                    label=name)
        norm = np.linalg.norm(cmds, axis=1)
        ax.step(t, np.append(norm, norm[-1]), where="post", color="0.45", lw=0.8, ls=":",
                label="|a|")
    else:
        ax.text(0.5, 0.5, "no ego commands recorded", transform=ax.transAxes, ha="center")
    lim = 1.1 * max(np.sqrt(2.0) * accel_max, float(np.abs(cmds).max()) if len(cmds) else 0)
    ax.set_ylim(-lim, lim)
    ax.set_xlim(0.0, t_end - t0)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("acceleration [m/s²]")
    ax.set_title("ego command", fontsize=9)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0)
    ax.grid(alpha=0.3)


def run_figure(trace: Any, *, title: str = "", safe_distance: float = 4.0,
               accel_max: float = 3.0, every: int = 1, margin: float = 30.0) -> Any:
    """The figure of one run: the trajectories (Fig. 6 view, equal aspect: ego blue, the
    others' predicted paths of each tick yellow, corrected green, safety circles of
    radius d_safe / 2), the ego-to-agent distance over time against ``safe_distance``,
    and the ego's commanded accelerations against the +-``accel_max`` box.

    ``trace`` needs ``ids``, ``positions`` (samples x agents x 2), ``decisions`` (each
    with ``prediction`` and ``corrected``) and ``dt`` or ``times``; ``commands`` (ticks x
    2) and ``command_times`` are optional. The legends sit outside the data. A long view
    lies across the top of the figure (turned a quarter if it is tall) with the two time
    panels below it; a compact one sits left of them."""
    plt = _pyplot()
    times, cmds, ctimes = _time_axes(trace)
    radius = safe_distance / 2.0
    lo, hi = _view(trace.positions, radius, margin)
    span = hi - lo
    ratio = span[1] / span[0] if span[1] > TURN_ABOVE * span[0] else span[0] / span[1]
    long_view = ratio >= 1.8
    if long_view:  # across the top, its legend to the right
        strip = float(np.clip(9.6 / ratio, 1.8, 4.5))
        fig = plt.figure(figsize=(12.0, strip + 3.6), dpi=90, layout="constrained")
        grid = fig.add_gridspec(2, 2, height_ratios=[strip, 3.0])
        ax_t = fig.add_subplot(grid[0, :])
        ax_d, ax_a = fig.add_subplot(grid[1, 0]), fig.add_subplot(grid[1, 1])
    else:  # left of the time panels, its legend below
        side = float(np.clip(6.6 * span[0] / span[1], 4.6, 7.5))
        fig = plt.figure(figsize=(side + 5.4, 7.6), dpi=90, layout="constrained")
        grid = fig.add_gridspec(2, 2, width_ratios=[side, 5.4])
        ax_t = fig.add_subplot(grid[:, 0])
        ax_d, ax_a = fig.add_subplot(grid[0, 1]), fig.add_subplot(grid[1, 1])
    _draw_trajectories(ax_t, trace, times, radius=radius, every=every, margin=margin)
    if long_view:
        ax_t.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, borderaxespad=0)
    else:
        ax_t.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), fontsize=7, ncol=3)
    _draw_distances(ax_d, trace, times, safe_distance)
    _draw_commands(ax_a, cmds, ctimes, times[0], times[-1], accel_max)
    if title:
        import textwrap

        fig.suptitle("\n".join(textwrap.wrap(title, int(13 * fig.get_figwidth()))),
                     fontsize=9)
    return fig


def plot_run(trace: Any, path: str | Path, *, title: str = "", safe_distance: float = 4.0,
             accel_max: float = 3.0, every: int = 1, margin: float = 30.0) -> Path:
    """Write :func:`run_figure` of ``trace`` as a PNG at ``path``."""
    return _save(run_figure(trace, title=title, safe_distance=safe_distance,
                            accel_max=accel_max, every=every, margin=margin), Path(path))


def plot_min_distance_histogram(rows, methods, path: str | Path, *,  # type: ignore[no-untyped-def]
                                safe_distance: float = 4.0, title: str = "") -> Path:
    """Per-method histogram of the ego's minimum distance to any other vehicle per run."""
    plt = _pyplot()
    path = Path(path)
    fig, axes = plt.subplots(len(methods), 1, figsize=(6.0, 1.8 * len(methods) + 0.6),
                             dpi=90, sharex=True, squeeze=False)
    values = {m: np.array([r.metrics["min_distance"] for r in rows if r.method == m])
              for m in methods}
    hi = max((float(v.max()) for v in values.values() if v.size), default=10.0)
    bins = np.linspace(0.0, max(hi, safe_distance) * 1.02, 41)
    for ax, m in zip(axes[:, 0], methods):
        v = values[m]
        hits = int(np.sum(v < safe_distance))
        ax.hist(v, bins=bins, color="tab:blue", alpha=0.8)
        ax.axvline(safe_distance, color="tab:red", ls="--", lw=1.0)
        ax.set_ylabel("runs")
        ax.set_title(f"{m}: {hits}/{v.size} runs below d_safe = {safe_distance:g} m",
                     fontsize=8)
        ax.grid(alpha=0.3)
    axes[-1, 0].set_xlabel("minimum ego distance over the run [m]")
    fig.suptitle(title, fontsize=9)
    return _save(fig, path)


def plot_decision_times(summary, methods, path: str | Path, *, dt: float = 0.5,  # type: ignore[no-untyped-def]
                        title: str = "") -> Path:
    """Decision time per tick (mean over runs solid, max dashed) for every method."""
    plt = _pyplot()
    path = Path(path)
    fig, ax = plt.subplots(figsize=(6.5, 3.6), dpi=90)
    for j, m in enumerate(methods):
        s = summary.get(m, {})
        avg = s.get("decision_time_per_tick_avg_s")
        mx = s.get("decision_time_per_tick_max_s")
        if not avg:
            continue
        t = dt * np.arange(len(avg))
        col = f"C{j}"
        ax.plot(t, 1e3 * np.asarray(avg), color=col, label=f"{m} mean")
        ax.plot(t, 1e3 * np.asarray(mx), color=col, ls="--", lw=0.8, label=f"{m} max")
    ax.axhline(1e3 * dt, color="grey", ls=":", lw=0.8, label=f"dt = {dt:g} s")
    ax.set_yscale("log")
    ax.set_xlabel("tick time [s]")
    ax.set_ylabel("decision time [ms]")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3, which="both")
    return _save(fig, path)


def plot_prediction_error(summary, methods, path: str | Path, *, dt: float = 0.5,  # type: ignore[no-untyped-def]
                          title: str = "") -> Path:
    """Mean error of the others' predicted positions per horizon step: the predictor's
    a+ (yellow in Fig. 6, solid) and the corrected prediction (green, dashed)."""
    plt = _pyplot()
    path = Path(path)
    fig, ax = plt.subplots(figsize=(6.0, 3.6), dpi=90)
    for j, m in enumerate(methods):
        s = summary.get(m, {})
        pred = s.get("prediction_error_m")
        corr = s.get("corrected_prediction_error_m")
        if not pred:
            continue
        k = dt * np.arange(1, len(pred) + 1)
        col = f"C{j}"
        ax.plot(k, pred, "o-", color=col, label=f"{m}: predicted a+")
        if corr is not None and m != "pg":
            ax.plot(k, corr, "s--", color=col, label=f"{m}: corrected")
    ax.set_xlabel("look-ahead [s] (horizon step x dt)")
    ax.set_ylabel("mean position error [m]")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def plot_study(scenario_name: str, rows, summary, methods, out: str | Path, *,  # type: ignore[no-untyped-def]
               seed: int, config_path: str | None = None, run: int | None = None,
               overrides=None) -> list[Path]:
    """All study plots into ``out``: min-distance histogram, decision time per tick,
    prediction error per horizon step, and the Fig. 6 view of one run per method."""
    from .core.runner import simulate
    from .core.study import study_scenario

    out = Path(out)
    scenario = study_scenario(scenario_name, config_path, overrides)
    pc = scenario.planner_config
    head = f"{scenario_name}, {len({r.run for r in rows})} runs per method, seed {seed}"
    paths = [
        plot_min_distance_histogram(rows, methods, out / "min_distance.png",
                                    safe_distance=pc.safe_distance, title=head),
        plot_decision_times(summary, methods, out / "decision_time.png", dt=pc.dt,
                            title=head),
        plot_prediction_error(summary, [m for m in methods if not m.startswith("pcca")],
                              out / "prediction_error.png", dt=pc.dt, title=head),
    ]
    if run is None:
        hits = sorted(r.run for r in rows if r.method == "pg" and r.metrics["collision"])
        run = hits[0] if hits else 0
    sample = scenario.sample(np.random.default_rng([seed, run]))
    for m in methods:
        trace, metrics = simulate(scenario, sample, m,
                                  noise_rng=np.random.default_rng([seed, run, 1]))
        title = (f"{scenario_name} {m} seed {seed} run {run}: min distance "
                 f"{metrics.min_distance:.2f} m" + (" (collision)" if metrics.collision
                                                    else ""))
        paths.append(plot_run(trace, out / f"run_{run}_{m}.png", title=title,
                              safe_distance=pc.safe_distance, accel_max=pc.accel_max))
    return paths
