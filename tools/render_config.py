"""Render config/<scenario>.yaml from the scenario registry (reasons become comments).

    .venv/bin/python tools/render_config.py oncoming > config/oncoming.yaml
    .venv/bin/python tools/render_config.py --all        # rewrite every registered one

The planner section is :class:`PlannerConfig` with the scenario's own values
(``ScenarioSpec.planner``, each with its reason, in ``pcpg_sim.core.scenarios.<name>``);
the scenario section is the scenario's schema (``ScenarioSpec.config``) at its defaults.
"""

from __future__ import annotations

import sys
import textwrap
from pathlib import Path

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.params import describe
from pcpg_sim.core.scenarios import SCENARIOS, ScenarioSpec

CONFIG_DIR = Path(__file__).resolve().parents[1] / "config"

HEADER = (
    "{title} -- a ROS 2 parameter file.",
    "Read by {used_by} and by the nodes (--ros-args --params-file config/{name}.yaml) "
    "through one typed schema (pcpg_planner.core.config, pcpg_sim.core.scenarios.{name}); "
    "a bad value is refused with its key and allowed range. The reason for every value the "
    "paper leaves open is written beside it: the planner values this scenario sets carry "
    "its own reason.",
    "Regenerate with: .venv/bin/python tools/render_config.py {name} > config/{name}.yaml",
)
"""The file's heading, one paragraph per item."""

SCALED = (
    "The planner values below are in a scaled lane frame: the simulator plans in a "
    "straight frame along the lane, (s / kappa, d) with kappa = "
    "scenario.longitudinal_scale = {kappa:g} (s the distance along the lane, d across it): "
    "positions and speeds along the lane are divided by kappa before the planner sees "
    "them, and its commands along the lane multiplied by kappa. Along the lane every "
    "planner length, speed "
    "and acceleration is kappa times larger on the road: the circles of safe_distance "
    "{d_safe:g} m are ellipses {d_lon:g} m long and {d_safe:g} m wide, comfort_distance "
    "{d_d:g} m is {d_d_lon:g} m along the lane, accel_max {amax:g} m/s^2 is {amax_lon:g} "
    "m/s^2 along it, and r_lon {r_lon:g} (per scaled (m/s)^2) is {r_lon_real:g} per real "
    "(m/s)^2. Across the lane the values are as written. PlannerConfig.from_yaml(this "
    "file) in a world-frame planner (the library API) takes them as written in every "
    "direction: it gets circles, not ellipses; rescale them or start from "
    "config/oncoming.yaml (README, \"Use as a library\")."
)
"""The heading's extra paragraph of a scenario planning in the scaled lane frame (one with
a ``longitudinal_scale`` other than 1)."""


def _range(info) -> str:
    if info.type is bool:
        return "true/false"
    if info.choices:
        return "one of " + ", ".join(info.choices)
    lo = "-inf" if info.lo is None else f"{info.lo:g}"
    hi = "inf" if info.hi is None else f"{info.hi:g}"
    return f"[{lo}, {hi}]"


def _value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    return repr(v)


def section(name: str, cls: type, values: dict | None = None, indent: int = 4) -> str:
    """One ``name:`` section of ``cls``'s fields: ``values`` maps a field to (value, reason)
    where they differ from the schema's default and doc."""
    out = [" " * indent + f"{name}:"]
    for info in describe(cls):
        value, doc = (values or {}).get(info.name, (info.default, info.doc))
        text = f"{doc} Unit: {info.unit}; range {_range(info)}."
        out += [" " * (indent + 2) + "# " + line for line in textwrap.wrap(text, 82 - indent)]
        out.append(" " * (indent + 2) + f"{info.name}: {_value(value)}")
    return "\n".join(out)


def render(entry: ScenarioSpec) -> str:
    """The text of ``config/<entry.name>.yaml``."""
    *paragraphs, command = (p.format(title=entry.title, used_by=entry.used_by,
                                     name=entry.name) for p in HEADER)
    planner = {k: (v.value, v.reason) for k, v in entry.planner.items()}
    kappa = float(getattr(entry.config(), "longitudinal_scale", 1.0))
    if kappa != 1.0:
        cfg = PlannerConfig(**{k: v for k, (v, _) in planner.items()})
        paragraphs.append(SCALED.format(
            kappa=kappa, d_safe=cfg.safe_distance, d_lon=kappa * cfg.safe_distance,
            d_d=cfg.comfort_distance, d_d_lon=kappa * cfg.comfort_distance,
            amax=cfg.accel_max, amax_lon=kappa * cfg.accel_max, r_lon=cfg.r_lon,
            r_lon_real=cfg.r_lon / kappa**2))
    lines = [f"# {line}" for para in paragraphs
             for line in textwrap.wrap(para, 88, break_on_hyphens=False)] + [f"# {command}"]
    return "\n".join([*lines, "/**:", "  ros__parameters:",
                      section("planner", PlannerConfig, planner),
                      section("scenario", entry.config)]) + "\n"


if __name__ == "__main__":
    names = sys.argv[1:] or ["oncoming"]
    if names == ["--all"]:
        for entry in SCENARIOS.values():
            (CONFIG_DIR / f"{entry.name}.yaml").write_text(render(entry))
    else:
        for name in names:
            sys.stdout.write(render(SCENARIOS[name]))
