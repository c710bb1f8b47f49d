"""Regenerate config/merge.yaml: the planner schema with the merge values (and the reason
for each merge value), plus the merge scenario schema.

    .venv/bin/python tools/render_merge_config.py > config/merge.yaml
"""


import dataclasses
import textwrap

from render_config import _range, _value  # tools/ is on sys.path when run as a script

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.params import describe
from pcpg_sim.core.merge import MergeConfig

HEADER = """\
# Merging with naturalistic traffic: NGSIM US-101 on-ramp merges (paper section VI-C,
# Table II) -- a ROS 2 parameter file read through the same typed schema as oncoming.yaml
# (pcpg_planner.core.config, pcpg_sim.core.merge.MergeConfig).
# Used by: pcpg study merge (alias pcpg merge-study) and pcpg replay bags/ngsim/EPISODE
# --closed-loop (bags/ngsim/). Values differing from the oncoming defaults
# carry the merge reason; the others keep the schema's reason.
# Regenerate with: .venv/bin/python tools/render_merge_config.py > config/merge.yaml
/**:
  ros__parameters:"""

#: planner values for highway merging, with the reason for each
MERGE_PLANNER = {
    "horizon_steps": (3, "1.5 s at dt 0.5 s: the Theorem 2 reachable-set radius grows as "
                      "dt^3 C k^3 and reaches 3.4 m at the 4th step with C = 2.94, which "
                      "next to a car in the next lane leaves no safe strategy at all; at "
                      "3 steps it is 1.5 m, and the 0.1 s replanning sees further anyway."),
    "accel_max": (1.4, "In the lane frame of merge.yaml's scenario.longitudinal_scale "
                  "(kappa = 2.5): lateral acceleration within 1.4 m/s^2 (a brisk but "
                  "ordinary lane change) and longitudinal within kappa * 1.4 = 3.5 m/s^2."),
    "comfort_distance": (8.0, "d_d of eq. 36 in the lane frame: 8 m across and 20 m "
                         "along the lane (kappa = 2.5), i.e. 1.3 s at 15 m/s, where a "
                         "driver starts to feel the car ahead or behind."),
    "q_lat": (1.0, "Pull to the lateral reference (the side lane's centre while the ego "
              "waits, lane 5's once it commits, scenario.merge_policy): 3.7 m off costs ~14 "
              "per step, several times the pair cost of a car 10 m ahead, so a committed "
              "ego crosses the lane line within the 3 s of scenario.lane_change_time."),
    "r_lon": (6.25, "R on the speed error in the lane frame: the frame divides speeds "
              "along the lane by kappa = 2.5, so 6.25 = kappa^2 is the oncoming value 1 "
              "s^2/m^2 in real units."),
    "k1": (1.47, "K1 of Theorem 2: the paper's 99.9% highway jerk bound (1.47 m/s^3); its "
           "six-sigma 2.94 makes the reachable sets wider than the 3.7 m lane spacing "
           "within the horizon."),
    "k2": (1.47, "K2 = K1, as the paper suggests; enforced on the predictor."),
    "safe_distance": (3.0, "d_safe in the lane frame: an ellipse 3 m across (lane centres "
                      "are 3.7 m apart, a car is 1.8 m wide) and kappa * 3 = 7.5 m along "
                      "the lane (a 4.4 m car plus 3 m), before the reachable-set radii."),
    "assumed_speed_mode": ("current", "Naturalistic traffic: each other vehicle is assumed "
                           "to hold the speed it is observed at."),
    "ego_desired_speed": (15.0, "Not used in a merge episode (scenario.desired_speed_mode "
                          "sets it every tick); 15 m/s is the typical speed of these "
                          "windows."),
}


def planner_section(indent: int = 4) -> str:
    out = [" " * indent + "planner:"]
    cfg = dataclasses.replace(PlannerConfig(), **{k: v for k, (v, _) in MERGE_PLANNER.items()})
    for info in describe(PlannerConfig):
        value = getattr(cfg, info.name)
        doc = MERGE_PLANNER[info.name][1] if info.name in MERGE_PLANNER else info.doc
        text = f"{doc} Unit: {info.unit}; range {_range(info)}."
        out += [" " * (indent + 2) + "# " + line for line in textwrap.wrap(text, 82 - indent)]
        out.append(" " * (indent + 2) + f"{info.name}: {_value(value)}")
    return "\n".join(out)


def scenario_section(indent: int = 4) -> str:
    out = [" " * indent + "scenario:"]
    for info in describe(MergeConfig):
        text = f"{info.doc} Unit: {info.unit}; range {_range(info)}."
        out += [" " * (indent + 2) + "# " + line for line in textwrap.wrap(text, 82 - indent)]
        out.append(" " * (indent + 2) + f"{info.name}: {_value(info.default)}")
    return "\n".join(out)


if __name__ == "__main__":
    print(HEADER)
    print(planner_section())
    print(scenario_section())
