"""Figures: the paper's Fig. 6 view of one run (trajectories, predicted paths in yellow,
corrected paths in green). Matplotlib with the Agg backend, PNG output."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from .core.world import RunTrace

__all__ = ["plot_decision_times", "plot_min_distance_histogram", "plot_prediction_error",
           "plot_run", "plot_study"]



def _save(fig, path: Path) -> Path:  # type: ignore[no-untyped-def]
    """Lay out, write the PNG (creating its folder) and free the figure."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path

def plot_run(trace: RunTrace, path: str | Path, *, title: str = "", radius: float = 2.0,
             every: int = 1, margin: float = 30.0) -> Path:
    """Draw one run: ego (blue) and others (red) with their safety circles at each sample,
    the others' predicted paths of each tick (yellow, the predictor's a+) and corrected
    paths (green, the corrector's a_hat)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    path = Path(path)
    # the view: the ego's own track and `margin` around it (the others are drawn where
    # they interact, not along their whole run)
    ego = trace.positions[:, 0]
    lo = np.maximum(ego.min(axis=0) - margin, trace.positions.reshape(-1, 2).min(axis=0))
    hi = np.minimum(ego.max(axis=0) + margin, trace.positions.reshape(-1, 2).max(axis=0))
    lo, hi = lo - radius, hi + radius
    span = hi - lo
    aspect = float(np.clip(span[0] / max(span[1], 1e-9), 0.5, 2.5))  # width / height
    size = (5.5, 7.5) if aspect < 0.75 else (min(4.5 * aspect, 11.0) + 1.0, 5.5)
    fig, ax = plt.subplots(figsize=size, dpi=90)
    colours = ["tab:blue", "tab:red", "tab:purple", "tab:orange", "tab:brown", "tab:olive"]
    for k, dec in enumerate(trace.decisions):
        if k % every:
            continue
        for name, pred, colour in (("predicted", dec.prediction, "gold"),
                                   ("corrected", dec.corrected, "limegreen")):
            for j in range(1, len(pred.ids)):
                start = trace.positions[k, j]
                line = np.vstack([start, pred.positions[:, j]])
                ax.plot(line[:, 0], line[:, 1], color=colour, lw=1.0, alpha=0.8,
                        label=name if (k == 0 and j == 1) else None, zorder=1)
    for j, aid in enumerate(trace.ids):
        col = colours[j % len(colours)]
        p = trace.positions[:, j]
        ax.plot(p[:, 0], p[:, 1], "o", color=col, ms=3, label=aid, zorder=3)
        for q in p[::every]:
            ax.add_patch(plt.Circle(q, radius, fill=False, ls=":", color=col, lw=0.6))
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    import textwrap

    ax.set_title("\n".join(textwrap.wrap(title, int(14 * size[0]))), fontsize=8)
    ax.legend(loc="best", fontsize=7)
    ax.grid(alpha=0.3)
    return _save(fig, path)


def _pyplot():  # type: ignore[no-untyped-def]
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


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
                              radius=pc.safe_distance / 2))
    return paths
