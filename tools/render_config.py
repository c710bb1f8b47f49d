"""Regenerate config/<scenario>.yaml from the typed schema (reasons become comments).

    .venv/bin/python tools/render_config.py > config/oncoming.yaml
    .venv/bin/python tools/render_config.py intersection > config/intersection.yaml
"""

import sys
import textwrap

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.params import describe
from pcpg_sim.core.scenarios import SCENARIOS

TITLES = {"oncoming": "Oncoming-traffic scenario (paper section VI-A)",
          "intersection": "Intersection-crossing scenario (paper section VI-B)"}

#: Planner values that differ from the schema's defaults per scenario, with the reason.
PLANNER_OVERRIDES = {
    "intersection": {
        "horizon_steps": (6, (
            "Intersection: 3 s (6 steps), not the oncoming 2 s. The corrector's safety "
            "constraints look only as far as the horizon, so it must cover stopping plus the "
            "time a crossing car occupies the conflict zone: 5 m/s / 3 m/s^2 = 1.7 s to stop "
            "and 2 d_safe / v = 0.5-1.6 s for a crossing car at 5-15 m/s to pass: 2.2-3.3 s, "
            "so 3 s. With 2 s the ego can enter the strip between two crossing lanes before "
            "the second car is within the horizon and then find no safe strategy (measured: "
            "seed 1, run 23, four ticks without one and a collision at 3.42 m). The paper "
            "does not state its intersection horizon.")),
    },
}

HEADER = """\
# {title} -- a ROS 2 parameter file.
# Read by the nodes (--ros-args --params-file config/{name}.yaml) and by the ROS-free
# tools (pcpg study/sim) through one typed schema (pcpg_planner.core.config,
# pcpg_sim.core.scenarios); a bad value is refused with its key and allowed range.
# The reason for every value the paper leaves open is written beside it.
# Regenerate with: .venv/bin/python tools/render_config.py{arg} > config/{name}.yaml
/**:
  ros__parameters:"""


def _range(info):
    if info.type is bool:
        return "true/false"
    if info.choices:
        return "one of " + ", ".join(info.choices)
    lo = "-inf" if info.lo is None else f"{info.lo:g}"
    hi = "inf" if info.hi is None else f"{info.hi:g}"
    return f"[{lo}, {hi}]"


def _value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    return repr(v)


def section(name, cls, indent=4, overrides=None):
    out = [" " * indent + f"{name}:"]
    for info in describe(cls):
        value, doc = (overrides or {}).get(info.name, (info.default, info.doc))
        text = f"{doc} Unit: {info.unit}; range {_range(info)}."
        out += [" " * (indent + 2) + "# " + line for line in textwrap.wrap(text, 82 - indent)]
        out.append(" " * (indent + 2) + f"{info.name}: {_value(value)}")
    return "\n".join(out)


if __name__ == "__main__":
    name = sys.argv[1] if len(sys.argv) > 1 else "oncoming"
    print(HEADER.format(title=TITLES[name], name=name,
                        arg="" if name == "oncoming" else f" {name}"))
    print(section("planner", PlannerConfig, overrides=PLANNER_OVERRIDES.get(name)))
    print(section("scenario", SCENARIOS[name][1]))
