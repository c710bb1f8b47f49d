"""The golden runs of ``bags/``: what each shows, and how they are re-recorded.

``python -m pcpg_sim.replay --regenerate-golden`` (``make bags``) records each with
``run_ros`` (the function behind ``pcpg run``), checks that it replays to itself, and
says what changed against the bag it replaces.
"""

from __future__ import annotations

import dataclasses
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from pcpg_msgs_py import CORRECTOR_STATUS, DIAGNOSTICS, CorrectorStatus
from pcpg_planner.core.params import load_yaml_sections

from .bag import RecordedBag, ReplayError, load_bag, replace_bag
from .contract import ORDER
from .diff import diff_messages
from .open_loop import replay

__all__ = ["BAGS_DIR", "GOLDEN", "GOLDEN_BUDGET", "Golden", "golden_config",
           "regenerate_golden"]


def _repo_dir(name: str) -> Path:
    here = Path(__file__).resolve()
    for parent in here.parents:
        if (parent / "config").is_dir() and (parent / name).is_dir():
            return parent / name
    return Path.cwd() / name


BAGS_DIR = _repo_dir("bags")
"""The checkout's ``bags/`` folder (golden runs)."""
GOLDEN_BUDGET = 10.0
"""[s] planner.time_budget of the golden runs: the schema's maximum. The budget is a
watchdog only (no decision depends on it); the large value keeps the recorded overrun
flags quiet on a busy machine."""


@dataclasses.dataclass(frozen=True)
class Golden:
    """One golden run of ``bags/``: how it is made and what it shows."""

    name: str
    scenario: str
    seed: int
    run: int
    method: str
    shows: str
    duration: float | None = None  #: [s] scenario.duration of the run (None: the file's)


GOLDEN = (
    Golden("oncoming_pcpg", "oncoming", 0, 0, "pcpg",
           "PCPG on the default oncoming encounter: swerves, no collision"),
    Golden("oncoming_pg", "oncoming", 3, 0, "pg",
           "the predictor alone (PG) on a near head-on sample (offset 0.35 m): collides"),
    Golden("oncoming_pcpg_margin", "oncoming", 3, 0, "pcpg",
           "PCPG on that same sample: the Theorem 3 margin is the active constraint on "
           "several ticks (margin_m = 0), no collision"),
    Golden("intersection_pcpg", "intersection", 0, 1, "pcpg",
           "PCPG at the five-vehicle intersection (path agents, 3 s horizon): slows for the "
           "crossing cars, no collision"),
    Golden("oncoming_arc_pcpg", "oncoming_arc", 0, 0, "pcpg",
           "PCPG on the oncoming road on a 60 m arc (5 m x 2 m cars, the cover, road edges, "
           "the lanes as polylines on pcpg/lane_references): the first 6 ticks, steering "
           "round the curve", duration=3.0),
    Golden("intersection_turns_pcpg", "intersection_turns", 0, 0, "pcpg",
           "PCPG turning left on a 12 m arc across an oncoming car, with an oncoming right "
           "turner into its exit lane and a crossing car (path cars on polylines with road "
           "edges, 5 m x 2 m cars, the cover): the whole 12 s run"),
    Golden("highway4_pcpg", "highway4", 0, 17, "pcpg",
           "PCPG on the four-lane highway (6 IDM drivers, 5 m x 2 m cars, the cover, road "
           "edges): its leader is slow, the lane choice sends it to the free lane on its "
           "right, the sim publishing its lane and desired speed on pcpg/lane_references "
           "every tick; the first 5 s", duration=5.0),
)
"""The golden runs (each recorded by ``run_ros``, the function behind ``pcpg run``)."""


def golden_config(scenario: str, directory: Path = BAGS_DIR,
                  duration: float | None = None) -> Path:
    """``bags/<scenario>_golden.yaml``: ``config/<scenario>.yaml`` with the golden budget
    (and ``scenario.duration``, if given: a golden run cut to its first ticks)."""
    from ..core.loader import default_config_path

    sections = load_yaml_sections(default_config_path(scenario))
    sections.setdefault("planner", {})["time_budget"] = GOLDEN_BUDGET
    if duration is not None:
        sections.setdefault("scenario", {})["duration"] = float(duration)
    path = directory / f"{scenario}_golden.yaml"
    doc = {"/**": {"ros__parameters": {k: v for k, v in sections.items() if k}}}
    cut = "" if duration is None else f" and scenario.duration {float(duration)} s"
    path.write_text(f"# Written by python -m pcpg_sim.replay --regenerate-golden: "
                    f"config/{scenario}.yaml with planner.time_budget {GOLDEN_BUDGET} s"
                    f"{cut}.\n"
                    + yaml.safe_dump(doc, sort_keys=False))
    return path


def _shown(path: Path) -> Path:
    """``path`` relative to the working directory if it is below it (as recorded)."""
    return path.relative_to(Path.cwd()) if path.is_relative_to(Path.cwd()) else path


def _margin_ticks(bag: RecordedBag) -> list[int]:
    """Ticks whose corrector says safe with ``|margin_m| < 1e-6`` (the margin binds)."""
    ticks = bag.ticks
    out = []
    for m in bag.topic(DIAGNOSTICS):
        for s in m.msg.status:
            if s.name != CORRECTOR_STATUS or m.stamp_ns not in ticks:
                continue
            status = CorrectorStatus.from_values({kv.key: kv.value for kv in s.values})
            if status.safe and abs(status.margin_m) < 1e-6:
                out.append(ticks.index(m.stamp_ns))
    return sorted(out)


def regenerate_golden(directory: str | Path = BAGS_DIR, names: Sequence[str] | None = None,
                      *, log: Any = print) -> list[dict[str, Any]]:
    """Re-record the golden runs into ``directory`` (replacing them); return their facts."""
    from ..ros_run import run_ros

    directory = Path(directory)
    chosen = [g for g in GOLDEN if names is None or g.name in names]
    if names is not None and len(chosen) != len(set(names)):
        raise ReplayError(f"Unknown golden run among {list(names)}; known: "
                          f"{', '.join(g.name for g in GOLDEN)}.")
    facts = []
    for g in chosen:
        config = golden_config(g.scenario, directory, g.duration)
        target = directory / g.name
        with tempfile.TemporaryDirectory(prefix=f".{g.name}.", dir=directory) as tmp:
            new = Path(tmp) / g.name  # the .mcap inside is named after its folder
            ran = run_ros(g.scenario, seed=g.seed, run=g.run, method=g.method,
                          config=_shown(config), record=new, markers=False, timeout=60.0,
                          prediction_timeout=60.0)
            if ran.summary["unanswered_ticks"]:
                raise ReplayError(f"{g.name}: {ran.summary['unanswered_ticks']} tick(s) went "
                                  "unanswered; not a golden run.")
            check = replay(new)
            if check.divergences:  # a golden must replay to itself
                raise ReplayError(f"{g.name}: the new recording does not replay to itself:\n"
                                  + check.report())
            change = "new"
            if (target / "metadata.yaml").exists():
                old, fresh = load_bag(target), load_bag(new)
                found = diff_messages([m for m in old.messages if m.topic in ORDER],
                                      [m for m in fresh.messages if m.topic in ORDER],
                                      old.ticks)
                change = (f"changed: first at {found[0].describe()}" if found
                          else "unchanged (within the replay tolerances)")
            replace_bag(target, new)
        size = sum(f.stat().st_size for f in target.iterdir())
        margin = _margin_ticks(load_bag(target))
        fact = {"name": g.name, "scenario": g.scenario, "seed": g.seed, "run": g.run,
                "method": g.method, "ticks": ran.summary["ticks"],
                "collision": ran.metrics.collision, "min_distance_m": ran.metrics.min_distance,
                "margin_constrained_ticks": margin, "bytes": size,
                "change": change}
        sample = ", ".join(f"{k} {v:.2f}" for k, v in ran.summary["sample"].items())
        hit = f"at {ran.metrics.collision_time:.1f} s" if ran.metrics.collision else "none"
        fact.update(sample=ran.summary["sample"], collision_time=ran.metrics.collision_time)
        log(f"{g.name}: {g.method} seed {g.seed} run {g.run} ({sample}), {fact['ticks']} "
            f"ticks, collision {hit}, min distance {fact['min_distance_m']:.2f} m, "
            f"margin-constrained ticks {margin or 'none'}, {size} bytes; "
            f"{change}")
        facts.append(fact)
    return facts

