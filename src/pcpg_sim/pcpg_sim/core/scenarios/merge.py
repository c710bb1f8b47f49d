"""Section VI-C: merging with naturalistic traffic (NGSIM US-101 on-ramp merges, Table II).

A recorded scenario: the episodes are ``bags/ngsim/`` (imported by ``pcpg
import-commonroad``); :mod:`pcpg_sim.core.merge` drops the ego into each and judges it.
This module holds the ``scenario:`` schema of ``config/merge.yaml`` and the planner
values of merging, each with its reason.
"""

from __future__ import annotations

import dataclasses

from pcpg_planner.core.errors import ConfigError
from pcpg_planner.core.params import param

from .base import Kind, PlannerValue, ScenarioSpec

__all__ = ["MERGE_PLANNER", "SPEC", "MergeConfig"]


@dataclasses.dataclass(frozen=True)
class MergeConfig:
    """How the merge episodes are run and judged (section ``scenario`` of merge.yaml)."""

    delta_t: float = param(
        3.0, unit="s", lo=0.0, hi=60.0,
        doc="dT of the TTC rule |T_j1 - T_1j| <= dT: 3 s is about twice the 1.5 s time "
            "headway of dense freeway traffic, so the leader and follower of the gap the "
            "ego aims for are players and vehicles well ahead or behind are not.")
    max_players: int = param(
        4, lo=0, hi=10,
        doc="Cap on the surrounding players: the paper's merge study used 3, highway "
            "games up to 6; 4 covers the lane-5 leader and follower plus the lane-6 "
            "leader and one more.")
    max_range: float = param(
        80.0, unit="m", lo=1.0, hi=1000.0,
        doc="Field of view for player selection: 80 m is over 5 s at the 15 m/s speeds "
            "of these windows.")
    lateral_threshold: float = param(
        2.5, unit="m", lo=0.1, hi=10.0,
        doc="Lateral offset under which parallel paths share a lane: 2/3 of the 3.7 m "
            "lane width, so a car in the next lane is not 'in the lane' but one half-way "
            "through a lane change is.")
    speed_window: float = param(
        50.0, unit="m", lo=1.0, hi=1000.0,
        doc="The vehicles ahead of the ego within this distance, in lane 5 and in the "
            "ramp/auxiliary lane, set its desired speed (the traffic it follows and merges "
            "into): 50 m is about 3 s ahead at 15 m/s.")
    longitudinal_scale: float = param(
        2.5, lo=1.0, hi=10.0,
        doc="kappa of the lane-aligned planning frame (s / kappa, d): the planner's circles "
            "of radius r become ellipses kappa*r long and r wide on the road, so d_safe = "
            "3 m keeps 7.5 m between centres along the lane (a 4.4 m car plus 3 m) but only "
            "3 m across (lane centres are 3.7 m apart). The double integrator is linear, so "
            "the scaled frame is exact; the action box accel_max then bounds lateral "
            "acceleration by accel_max and longitudinal by kappa * accel_max.")
    desired_speed_mode: str = param(
        "max", choices=("traffic", "initial", "max"),
        doc="The ego's desired speed: 'traffic' = mean speed of the vehicles ahead (see "
            "speed_window), re-read each tick; 'initial' = the merger's own recorded speed "
            "at step 0 (the speed it chose to drive); 'max' = the larger of the two: a "
            "driver keeps its own pace unless the traffic it joins is faster (with "
            "'traffic' alone the ego fell 14-16% below the humans who drove faster than "
            "lane 5, e.g. 19_1 v452).")
    critical_gap: float = param(
        15.0, unit="m", lo=0.0, hi=1000.0,
        doc="A human merge is safety-critical when its minimum longitudinal distance is "
            "below this: 15 m is a 1 s headway at 15 m/s (the paper used 40 m on I-80).")
    min_window: float = param(
        1.5, unit="s", lo=0.0, hi=60.0,
        doc="An episode has a real merge window when the human needed at least this long "
            "from the episode start to enter lane 5: a lane change takes 1.5-4 s, so a "
            "merger already crossing at the start leaves nothing to plan.")
    distance_tie: float = param(
        0.05, unit="m", lo=0.0, hi=10.0,
        doc="Table II's safety comparison (observation 2): PCPG's minimum longitudinal "
            "distance (over the steps after its first command) within this of the "
            "human's is a tie and counts as not worse. 0.05 m (the decided criterion, "
            "DESIGN.md section 7) is about 1% of a car length, a difference no driver "
            "perceives, so it is counted neither way.")
    merge_policy: str = param(
        "gap", choices=("gap", "immediate"),
        doc="When the ego's lateral reference moves to lane 5: 'gap' = it keeps the centre "
            "of its own lane (auxiliary lane or on-ramp) until the lane-5 gap beside it "
            "passes the acceptance rule (accept_lead_headway, accept_lag_headway) or the "
            "deadline is near (lane_change_time), as a driver on a US-101 auxiliary lane "
            "may wait; 'immediate' = lane 5 from the first tick, for comparison: it merges "
            "early into the nearest gap and keeps less room than the humans "
            "(docs/results.md, merge section).")
    accept_lead_headway: float = param(
        1.0, unit="s", lo=0.0, hi=10.0,
        doc="Gap acceptance, ahead: the bumper-to-bumper gap to the lane-5 vehicle ahead "
            "must be at least this time at the ego's speed. 1 s is the safety-critical "
            "line of critical_gap (15 m at 15 m/s) and the lower end of the 1-2 s time "
            "headways of dense freeway traffic, so an accepted merge starts outside the "
            "critical range.")
    accept_lag_headway: float = param(
        1.0, unit="s", lo=0.0, hi=10.0,
        doc="Gap acceptance, behind: the gap to the lane-5 vehicle behind must be at "
            "least this time at that vehicle's speed (its time headway once the ego is "
            "in), 1 s for the same reason as accept_lead_headway.")
    lane_change_time: float = param(
        3.0, unit="s", lo=0.1, hi=20.0,
        doc="Duration of the lane change, used twice: the acceptance rule must still hold "
            "after it if everyone keeps their speed, and the ego commits to lane 5 (forced "
            "merge) once less than this is left before the deadline (the end of the "
            "recorded window or of the mapped lane 5). 3 s: to bring the centre from the "
            "auxiliary-lane centre (3.7 m off) over the lane line takes ~2.7 s at the 1.4 "
            "m/s^2 lateral bound (bang-bang, 2 sqrt(2.5 m / 1.4 m/s^2)); observed freeway "
            "lane changes last 3-6 s.")
    ego_id: str = param("ego", doc="Agent id of the PCPG ego in the game.")

    def check(self) -> None:
        if self.desired_speed_mode not in ("traffic", "initial", "max"):
            raise ConfigError(f"desired_speed_mode {self.desired_speed_mode!r} is unknown.")
        if self.merge_policy not in ("gap", "immediate"):
            raise ConfigError(f"merge_policy {self.merge_policy!r} is unknown.")


#: planner values for highway merging, with the reason for each
MERGE_PLANNER = {
    "horizon_steps": PlannerValue(3, (
        "1.5 s at dt 0.5 s: the Theorem 2 reachable-set radius grows as dt^3 C k^3 and "
        "reaches 3.4 m at the 4th step with C = 2.94, which next to a car in the next "
        "lane leaves no safe strategy at all; at 3 steps it is 1.5 m, and the 0.1 s "
        "replanning sees further anyway.")),
    "accel_max": PlannerValue(1.4, (
        "In the lane frame of merge.yaml's scenario.longitudinal_scale (kappa = 2.5): "
        "lateral acceleration within 1.4 m/s^2 (a brisk but ordinary lane change) and "
        "longitudinal within kappa * 1.4 = 3.5 m/s^2.")),
    "comfort_distance": PlannerValue(8.0, (
        "d_d of eq. 36 in the lane frame: 8 m across and 20 m along the lane (kappa = "
        "2.5), i.e. 1.3 s at 15 m/s, where a driver starts to feel the car ahead or "
        "behind.")),
    "q_lat": PlannerValue(1.0, (
        "Pull to the lateral reference (the side lane's centre while the ego waits, "
        "lane 5's once it commits, scenario.merge_policy): 3.7 m off costs ~14 per "
        "step, several times the pair cost of a car 10 m ahead, so a committed ego "
        "crosses the lane line within the 3 s of scenario.lane_change_time.")),
    "r_lon": PlannerValue(6.25, (
        "R on the speed error in the lane frame: the frame divides speeds along the "
        "lane by kappa = 2.5, so 6.25 = kappa^2 is the oncoming value 1 s^2/m^2 in real "
        "units.")),
    "k1": PlannerValue(1.47, (
        "K1 of Theorem 2: the paper's 99.9% highway jerk bound (1.47 m/s^3); its "
        "six-sigma 2.94 makes the reachable sets wider than the 3.7 m lane spacing "
        "within the horizon.")),
    "k2": PlannerValue(1.47, (
        "K2 = K1, as the paper suggests; enforced on the predictor.")),
    "safe_distance": PlannerValue(3.0, (
        "d_safe in the lane frame: an ellipse 3 m across (lane centres are 3.7 m apart, "
        "a car is 1.8 m wide) and kappa * 3 = 7.5 m along the lane (a 4.4 m car plus 3 "
        "m), before the reachable-set radii.")),
    "assumed_speed_mode": PlannerValue('current', (
        "Naturalistic traffic: each other vehicle is assumed to hold the speed it is "
        "observed at.")),
    "ego_desired_speed": PlannerValue(15.0, (
        "Not used in a merge episode (scenario.desired_speed_mode sets it every tick); "
        "15 m/s is the typical speed of these windows.")),
}


SPEC = ScenarioSpec(
    name="merge", title="Merging with naturalistic traffic: NGSIM US-101 on-ramp merges "
    "(paper section VI-C, Table II)", kind=Kind.RECORDED, config=MergeConfig,
    planner=MERGE_PLANNER, episodes="ngsim", study="pcpg_sim.commands.merge:cmd_study",
    used_by="pcpg study merge (alias pcpg merge-study) and pcpg replay "
    "bags/ngsim/EPISODE --closed-loop")
