"""``pcpg study merge [--episodes ...] [--json] [--out DIR]``: Table II on NGSIM US-101.

``pcpg merge-study`` (same options, plus ``--method``) is an alias: both run
:func:`cmd_merge_study`.

Reads the episode bags of ``bags/ngsim/`` (so it runs on a fresh clone), replaces each
human merger by the PCPG ego and replays the others as recorded
(:func:`pcpg_sim.core.merge.run_episode`), and prints a table laid out like the paper's
Table II; ``--out DIR`` also writes one plot per episode (human and PCPG paths over the
recorded traffic) and ``merge.json``.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from pcpg_planner.core.errors import ConfigError

from .. import jsonout
from . import override

__all__ = ["cmd_merge_study", "cmd_study", "default_bags_dir", "load_merge_config",
           "markdown_table", "observations", "observations_text", "plot_episode", "register",
           "run_study"]


def default_bags_dir() -> Path:
    """The merge episodes' folder of the checkout (``bags/`` + the registry's
    ``episodes``, i.e. ``bags/ngsim``), or ``$PCPG_NGSIM_BAGS``."""
    from ..core.scenarios import spec

    env = os.environ.get("PCPG_NGSIM_BAGS")
    if env:
        return Path(env)
    folder = Path("bags") / str(spec("merge").episodes)
    for parent in Path(__file__).resolve().parents:
        cand = parent / folder
        if cand.is_dir():
            return cand
    return folder


def load_merge_config(path: str | Path | None = None,
                      overrides: Mapping[str, Any] | None = None) -> tuple[Any, Any]:
    """The planner and merge configs of ``config/merge.yaml`` (or ``path``), with
    ``{"planner.KEY" | "scenario.KEY": value}`` overrides checked like file values."""
    from ..core.loader import load_configs

    return load_configs("merge", path, overrides)


def run_study(bags: Path, episodes: list[str] | None, *, config: str | None = None,
              method: str = "pcpg", overrides: Mapping[str, Any] | None = None) -> list[Any]:
    """Run the chosen episodes (all in ``bags`` when None); returns their MergeRuns."""
    from pcpg_planner.core.nlp import ProblemCache

    from ..core.merge import run_episode
    from ..importer import read_episode

    planner_cfg, merge_cfg = load_merge_config(config, overrides)
    found = sorted(p for p in bags.iterdir() if (p / "metadata.yaml").exists())
    if episodes:
        by_name = {p.name: p for p in found}
        missing = [e for e in episodes if e not in by_name]
        if missing:
            raise SystemExit(f"error: no episode {missing[0]!r} in {bags}; known: "
                             f"{', '.join(sorted(by_name))}")
        found = [by_name[e] for e in episodes]
    cache = ProblemCache(planner_cfg.max_iter)
    runs = []
    for path in found:
        runs.append(run_episode(read_episode(path), planner_cfg, merge_cfg, method=method,
                                cache=cache))
    return runs


def _f(x: float | None, digits: int = 2) -> str:
    return "-" if x is None or not np.isfinite(x) else f"{x:.{digits}f}"


def markdown_table(runs: list[Any], merge_cfg: Any) -> str:
    """Table II layout: min inter-vehicle distance and average speed, human vs PCPG.

    Two minimum longitudinal distances: over the steps after the first commanded one
    (what observation 2 judges, with its outcome) and over every step."""
    from ..core.merge import judge_distance, real_window

    head = ("| episode | merge window | merged (step) human / PCPG | collision human / PCPG "
            "| min long. distance after step 0 (m) human / PCPG | obs. 2 "
            "| min long. distance all steps (m) human / PCPG | min box gap (m) human / PCPG "
            "| ave speed (m/s) human / PCPG | speed diff | PCPG to lane 5 (step, why) |")
    lines = [head, "|" + "---|" * 11]
    for r in runs:
        h, p = r.human, r.pcpg
        window = f"{r.episode.merge_step * r.episode.dt:.1f} s" + (
            "" if real_window(r.episode, merge_cfg) else " (none)")
        critical = h.min_distance < merge_cfg.critical_gap
        verdict = judge_distance(p.min_distance_judged, h.min_distance_judged,
                                 merge_cfg.distance_tie) if critical else "-"
        diff = 100.0 * (p.avg_speed - h.avg_speed) / h.avg_speed
        lines.append(
            f"| {r.episode.id}{' *' if critical else ''} | {window} | {h.merge_step} / "
            f"{p.merge_step if p.merged else 'no'} | {'yes' if h.collision else 'no'} / "
            f"{'yes' if p.collision else 'no'} "
            f"| {_f(h.min_distance_judged)} / {_f(p.min_distance_judged)} | {verdict} "
            f"| {_f(h.min_distance)} / {_f(p.min_distance)} "
            f"| {_f(h.min_box_gap)} / {_f(p.min_box_gap)} | {_f(h.avg_speed)} / "
            f"{_f(p.avg_speed)} | {diff:+.1f}% | {r.commit_step}, {r.commit_reason} |")
    return "\n".join(lines)


def observations(runs: list[Any], merge_cfg: Any) -> dict[str, Any]:
    """The paper's three observations counted over ``runs`` (the issue's done-when):

    1. merged with no collision, over all episodes and over those with a real window;
    2. in the safety-critical episodes (human min longitudinal distance over every step
       below ``critical_gap``), PCPG's minimum distance over the steps after its first
       command not worse than the human's (:func:`~pcpg_sim.core.merge.judge_distance`:
       within ``distance_tie`` is a tie, counted as not worse), over all of them and
       over those with a real merge window; the old wording (strictly larger, every
       step) is counted beside it;
    3. average speed within 10% of the human's."""
    from ..core.merge import judge_distance, real_window

    crit = [r for r in runs if r.human.min_distance < merge_cfg.critical_gap]
    window = [r for r in runs if real_window(r.episode, merge_cfg)]

    def ok(r: Any) -> bool:
        return bool(r.pcpg.merged and not r.pcpg.collision)

    def speed(r: Any) -> float:
        return 100.0 * (r.pcpg.avg_speed - r.human.avg_speed) / r.human.avg_speed

    verdict = {r.episode.id: judge_distance(r.pcpg.min_distance_judged,
                                            r.human.min_distance_judged,
                                            merge_cfg.distance_tie) for r in crit}
    crit_window = [r for r in crit if real_window(r.episode, merge_cfg)]

    def count(rs: list[Any], *kinds: str) -> int:
        return sum(verdict[r.episode.id] in kinds for r in rs)

    larger = [r for r in crit if r.pcpg.min_distance > r.human.min_distance]
    return {
        "episodes": len(runs),
        "merged_safe": sum(ok(r) for r in runs),
        "real_window": len(window), "real_window_merged_safe": sum(ok(r) for r in window),
        "critical": len(crit),
        "critical_not_worse": count(crit, "win", "tie"),
        "critical_wins": count(crit, "win"), "critical_ties": count(crit, "tie"),
        "critical_worse": [r.episode.id for r in crit if verdict[r.episode.id] == "loss"],
        "critical_window": len(crit_window),
        "critical_window_not_worse": count(crit_window, "win", "tie"),
        "critical_verdicts": verdict,
        "critical_larger_all_steps": len(larger),
        "critical_window_larger_all_steps": sum(r in larger for r in crit_window),
        "speed_within_10pct": sum(abs(speed(r)) <= 10.0 for r in runs),
        "speed_diff_pct": [round(min(map(speed, runs)), 1), round(max(map(speed, runs)), 1)]
        if runs else [],
    }


def observations_text(obs: dict[str, Any], merge_cfg: Any) -> str:
    """One line per observation, for the end of the table."""
    miss = ", ".join(obs["critical_worse"]) or "none"
    return "\n".join([
        f"observation 1: merged with no collision in {obs['merged_safe']} of "
        f"{obs['episodes']} episodes ({obs['real_window_merged_safe']} of the "
        f"{obs['real_window']} with a real merge window)",
        f"observation 2: PCPG's minimum longitudinal distance after its first command is "
        f"not worse than the human's (within {merge_cfg.distance_tie:g} m a tie) in "
        f"{obs['critical_not_worse']} of {obs['critical']} safety-critical episodes "
        f"({obs['critical_wins']} larger, {obs['critical_ties']} ties; human below "
        f"{merge_cfg.critical_gap:g} m) and in {obs['critical_window_not_worse']} of the "
        f"{obs['critical_window']} of them with a real merge window; worse: {miss}. "
        f"Old wording (strictly larger, every step): {obs['critical_larger_all_steps']} of "
        f"{obs['critical']}, {obs['critical_window_larger_all_steps']} of "
        f"{obs['critical_window']}",
        f"observation 3: average speed within 10% of the human's in "
        f"{obs['speed_within_10pct']} of {obs['episodes']} episodes (range "
        + " to ".join(f"{x:+.1f}%" for x in obs["speed_diff_pct"]) + ")"])


def _frenet(points: np.ndarray, line: np.ndarray) -> np.ndarray:
    """(s, d) of points ``(..., 2)`` along a polyline: arc length and left offset [m]."""
    pts = np.asarray(points, float).reshape(-1, 2)
    a, b = line[:-1], line[1:]
    ab = b - a
    seg = np.hypot(ab[:, 0], ab[:, 1])
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    rel = pts[:, None, :] - a[None]
    t = np.clip(np.einsum("pnd,nd->pn", rel, ab) / seg**2, 0.0, 1.0)
    near = a[None] + t[..., None] * ab[None]
    dist = np.hypot(*(pts[:, None, :] - near).transpose(2, 0, 1))
    k = np.nanargmin(np.where(np.isfinite(dist), dist, np.inf), axis=1)
    idx = np.arange(len(pts))
    u = ab[k] / seg[k, None]
    r = pts - near[idx, k]
    out = np.stack([arc[k] + t[idx, k] * seg[k], u[:, 0] * r[:, 1] - u[:, 1] * r[:, 0]], 1)
    out[~np.isfinite(pts).all(axis=1)] = np.nan
    return out.reshape(np.shape(points))


def plot_episode(run: Any, path: str | Path) -> Path:
    """Lane-aligned view (s along lane 5, d across, lateral scale stretched): lane bounds,
    the recorded traffic (grey), the human merger (orange) and the PCPG ego (purple)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    ep = run.episode
    path = Path(path)
    line = ep.target_centre
    fig, ax = plt.subplots(figsize=(10, 4.2), dpi=90)
    colours = {"main5": "tab:blue", "aux": "tab:orange", "ramp": "tab:red"}
    for lane in ep.lanes:
        for bound in (lane.left, lane.right):
            sd = _frenet(bound, line)
            ax.plot(sd[:, 0], sd[:, 1], color=colours.get(lane.role, "0.7"), lw=0.6,
                    zorder=0)
    for j in range(len(ep.other_ids)):
        sd = _frenet(ep.positions[:, j], line)
        ax.plot(sd[:, 0], sd[:, 1], color="0.55", lw=0.8, zorder=1)
    human = _frenet(ep.human_positions, line)
    pcpg = _frenet(run.positions, line)
    ax.plot(human[:, 0], human[:, 1], color="tab:orange", lw=2.2,
            label=f"human {ep.human_id}", zorder=3)
    ax.plot(pcpg[:, 0], pcpg[:, 1], color="tab:purple", lw=2, ls="--", label="PCPG",
            zorder=4)
    for k, sd in ((ep.merge_step, human), (run.pcpg.merge_step, pcpg)):
        if k is not None:
            ax.plot(*sd[k], "o", color="k", ms=4, zorder=5)
    s_all = np.concatenate([human[:, 0], pcpg[:, 0]])
    ax.set_xlim(np.nanmin(s_all) - 30, np.nanmax(s_all) + 30)
    ax.set_ylim(-9, 12)
    ax.set_xlabel("s along lane 5 [m]")
    ax.set_ylabel("d from lane-5 centre [m] (left +)")
    ax.set_title(f"{ep.id}: merged {run.pcpg.merged} (step {run.pcpg.merge_step}; human "
                 f"{ep.merge_step}), collision {run.pcpg.collision}, min long. distance "
                 f"human {_f(run.human.min_distance)} / PCPG {_f(run.pcpg.min_distance)} m; "
                 "dots: merge", fontsize=8)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def cmd_merge_study(args: argparse.Namespace) -> int:
    bags = Path(args.bags) if args.bags else default_bags_dir()
    if not bags.is_dir():
        print(f"error: no episode folder {bags}; import with pcpg import-commonroad",
              file=sys.stderr)
        return 2
    episodes = [e for chunk in (args.episodes or []) for e in chunk.split(",") if e]
    overrides = dict(getattr(args, "set", None) or [])
    try:
        _, merge_cfg = load_merge_config(args.config, overrides)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    runs = run_study(bags, episodes or None, config=args.config, method=args.method,
                     overrides=overrides)
    doc: dict[str, Any] = {"episodes": [r.as_dict() for r in runs],
                           "observations": observations(runs, merge_cfg)}
    if overrides:
        doc["overrides"] = overrides
    if args.out:
        out = Path(args.out)
        out.mkdir(parents=True, exist_ok=True)
        for r in runs:
            plot_episode(r, out / f"merge_{r.episode.id}.png")
        (out / "merge.json").write_text(jsonout.dumps(doc, indent=2) + "\n", "utf8")
    if args.json:
        print(jsonout.dumps(doc, indent=2))  # strict JSON: no NaN/inf
    else:
        print(markdown_table(runs, merge_cfg))
        print(f"\n* human minimum longitudinal distance below {merge_cfg.critical_gap:g} m "
              "(safety-critical)\n")
        print(observations_text(doc["observations"], merge_cfg))
    return 0


def cmd_study(args: argparse.Namespace) -> int:
    """``pcpg study merge [--episodes ...] [--json] [--out DIR]`` (the registry's study of
    the merge scenario): one method (default pcpg), recorded episodes, not seeded runs."""
    from pcpg_planner.core.method import POTENTIAL_METHODS

    methods = args.methods or ["pcpg"]
    bad = [m for m in methods if m not in POTENTIAL_METHODS]
    if len(methods) != 1 or bad:
        raise SystemExit(f"error: 'pcpg study merge' runs one method, one of "
                         f"{', '.join(POTENTIAL_METHODS)} (got {','.join(methods)})")
    ignored = [flag for flag, value, default in (
        ("--runs", args.runs, 100), ("--seed", args.seed, 0), ("--workers", args.workers, None),
        ("--scheduler", args.scheduler, None), ("--plot-run", args.plot_run, None))
        if value != default]
    if ignored:
        raise SystemExit(f"error: {', '.join(ignored)} do not apply to 'pcpg study merge' "
                         "(the episodes are recorded, not sampled)")
    ns = argparse.Namespace(bags=args.bags, episodes=args.episodes, config=args.config,
                            method=methods[0], json=args.json, out=args.out, set=args.set)
    return cmd_merge_study(ns)


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    from pcpg_planner.core.method import POTENTIAL_METHODS

    p = subparsers.add_parser(
        "merge-study",
        help="alias of 'pcpg study merge': NGSIM US-101 merges, PCPG vs the human merger, "
        "laid out like Table II")
    p.add_argument("--episodes", nargs="*", help="episode names (default: all in --bags)")
    p.add_argument("--bags", help="episode folder (default: the checkout's bags/ngsim)")
    p.add_argument("--config", help="parameter file (default config/merge.yaml)")
    p.add_argument("--method", default="pcpg", choices=POTENTIAL_METHODS)
    p.add_argument("--json", action="store_true", help="print the per-episode JSON")
    p.add_argument("--out", help="write one PNG per episode and merge.json here")
    p.add_argument("--set", action="append", type=override, metavar="SECTION.KEY=VALUE",
                   help="override one parameter of the file, e.g. "
                   "scenario.longitudinal_scale=3 (repeatable; checked like the file)")
    p.set_defaults(func=cmd_merge_study)
