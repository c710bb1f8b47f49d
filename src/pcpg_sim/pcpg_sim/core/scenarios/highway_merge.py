"""Section VI's third scenario: an on-ramp ego merges into a main lane whose vehicles
decide for themselves; the merge lane ends.

The road is straight along +x: the main lane's centre is ``y = 0``, the merge lane's
``y = -lane_width``, and the merge lane ends ``lane_end`` after the ego's start. The
world is the lane-aligned planning frame of the NGSIM merge (:mod:`pcpg_sim.core.merge`):
``(s / kappa, d)``, ``kappa = longitudinal_scale``, in which every planner's circle of
radius ``d_safe`` is an ellipse ``kappa`` times longer along the lane on the road. The
double integrator is linear, so the scaled world is exact; the metrics are taken back
to metres (:meth:`HighwayMergeScenario.run_metrics`).

* The ego (``ego``) starts at the merge lane's centre and lines up with a main-lane gap
  (its desired speed); it holds the merge lane until the gap beside it passes the
  acceptance rule of the NGSIM merge (:func:`pcpg_sim.core.merge.gap_rule`); then its
  lateral reference is the main lane's centre. As a driver does, it abandons a gap that
  closes before it is in the main lane (back to the merge lane, a gap behind next), and
  short of an acceptable gap it slows to stop at a stop line before the lane end and
  waits there for one; there is no forced merge. Once its centre is in the main lane the
  main lane is its lane for good (:class:`MergingEgo`). Its players are chosen by the
  TTC rule, as in the NGSIM merge.
* Each main-lane vehicle ``v1..vN`` (``N ~ U{min_vehicles..max_vehicles}``, the first
  one ahead) drives along its lane (longitudinal acceleration only) and solves its own
  potential game with its *true* cost (theta and desired speed sampled), assuming
  typical costs for the rest; it attends to the ego and to the vehicles directly ahead
  of and behind it (:class:`Attending`).
"""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

import numpy as np

from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.errors import ConfigError
from pcpg_planner.core.game import CostParams, FloatArray, Model
from pcpg_planner.core.metrics import heading_deviation_deg, paper_average, speed_deviation
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.params import param
from pcpg_planner.core.planner import PCPGPlanner

from ..geometry import longitudinal_gap, rect_corners, rects_overlap
from ..world import RunMetrics, RunTrace, SimAgent, World, run_metrics
from ._highway_merge_policy import Attending, MergingEgo, to_road
from .base import Kind, PlannerValue, ScenarioSpec, ego_policy, ordered, world_accel_limit
from .merge import MERGE_PLANNER

__all__ = ["CALIBRATION", "SPEC", "Attending", "HighwayMergeConfig", "HighwayMergeScenario",
           "MergingEgo"]

#: the runs the merge-policy values were chosen on (never reported)
CALIBRATION = "seed 100, runs 0-49, method pcpg"


@dataclasses.dataclass(frozen=True)
class HighwayMergeConfig:
    """The highway merge (section ``scenario`` of highway_merge.yaml); lengths in metres
    on the road, speeds in m/s (the scenario scales them into the planning frame)."""

    duration: float = param(
        22.0, unit="s", lo=0.5, hi=600.0,
        doc="Run length: long enough for an ego that found no gap to stop at the stop "
            "line, let the platoon pass and merge behind it; on seed 100's run 35 that "
            "merge came at 21.0 s (16 s ended 2 of the 50 runs before it) "
            f"({CALIBRATION}).")
    lane_width: float = param(
        3.7, unit="m", lo=2.5, hi=6.0,
        doc="Lane width, centre to centre: 3.7 m, as the NGSIM US-101 lanes (and US "
            "freeway lanes) the merge set-up was built for.")
    lane_end: float = param(
        200.0, unit="m", lo=20.0, hi=2000.0,
        doc="Where the merge lane ends, from the ego's start: 200 m, 13 s at 15 m/s -- a "
            "short acceleration lane of a freeway on-ramp, room for two or three gaps of "
            "dense traffic to pass. With 150 m, 1 of seed 100's 50 runs did not merge: "
            "the ego slowed to let a closing pair pass and ran out of lane "
            f"({CALIBRATION}).")
    ego_speed: float = param(
        15.0, unit="m/s", lo=0.0, hi=40.0,
        doc="The ego's initial and desired speed: the middle of the main lane's speeds, "
            "an on-ramp driver already at traffic speed.")
    min_vehicles: int = param(3, lo=1, hi=10, doc="Fewest main-lane vehicles (3-6).")
    max_vehicles: int = param(6, lo=1, hi=10, doc="Most main-lane vehicles.")
    lead_min: float = param(
        -10.0, unit="m", lo=-200.0, hi=200.0,
        doc="The first main-lane vehicle's start relative to the ego, along the road, "
            "~ U[lead_min, lead_max]: from 10 m behind to 40 m ahead, so the platoon "
            "behind it comes past the merging ego.")
    lead_max: float = param(40.0, unit="m", lo=-200.0, hi=200.0,
                            doc="Upper end of the first vehicle's start.")
    gap_min: float = param(
        8.0, unit="m", lo=0.0, hi=200.0,
        doc="Bumper-to-bumper gap between consecutive main-lane vehicles ~ U[gap_min, "
            "gap_max]: 8-40 m is 0.5-2.7 s at 15 m/s, dense to free freeway traffic, so "
            "some gaps are too short to take and others take the ego with room.")
    gap_max: float = param(40.0, unit="m", lo=0.0, hi=400.0, doc="Upper end of the gaps.")
    speed_min: float = param(
        12.0, unit="m/s", lo=0.0, hi=40.0,
        doc="A main-lane vehicle's initial and desired speed ~ U[speed_min, speed_max]: "
            "12-18 m/s, the 43-65 km/h of dense freeway traffic (the US-101 windows).")
    speed_max: float = param(18.0, unit="m/s", lo=0.0, hi=40.0,
                             doc="Upper end of the main-lane speeds.")
    theta_min: float = param(1.0, lo=1e-3, hi=1e3,
                             doc="Lower end of a main-lane driver's theta ~ U[1, 10].")
    theta_max: float = param(
        10.0, lo=1e-3, hi=1e3,
        doc="Upper end of theta: 10, the oncoming scenario's range: up to ten times less "
            "weight on the pair cost than the typical driver the ego assumes (theta 1), "
            "a driver who does not make room.")
    jerk_limit: float = param(
        1.47, unit="m/s^3", lo=0.0, hi=1e3,
        doc="How fast a main-lane driver may change its action, in the planning frame: "
            "K1 of highway_merge's planner (1.47), so Theorem 2's premise holds by "
            "construction.")
    longitudinal_scale: float = param(
        2.5, lo=1.0, hi=10.0,
        doc="kappa of the planning frame (s / kappa, d), as merge.yaml's: d_safe = 3 m "
            "is then 7.5 m along the lane (a 4.4 m car plus 3 m) and 3 m across (lanes "
            "3.7 m apart, cars 1.8 m wide), and the action box bounds lateral "
            "acceleration by accel_max and longitudinal by kappa accel_max.")
    attend_range: float = param(
        60.0, unit="m", lo=1.0, hi=1000.0,
        doc="A main-lane driver attends to the ego within this distance (and always to "
            "the vehicles directly ahead and behind in its lane): 60 m is 4 s at 15 m/s, "
            "beyond the 1.5 s horizon's reach at any closing speed here.")
    delta_t: float = param(
        3.0, unit="s", lo=0.0, hi=60.0,
        doc="dT of the ego's TTC player rule, as merge.yaml's (about twice a 1.5 s "
            "headway).")
    max_players: int = param(
        4, lo=0, hi=10,
        doc="Cap on the ego's players, as merge.yaml's: the leader and follower of the "
            "gap beside it and one more each way.")
    accept_lead_headway: float = param(
        0.5, unit="s", lo=0.0, hi=10.0,
        doc="Gap acceptance ahead (gap_rule): at least this time at the ego's speed to "
            "the main-lane vehicle ahead, now and after lane_change_time. 0.5 s (7.5 m at "
            "15 m/s, over the 6.9 m the corrector needs, see line_up_gap): a gap lined "
            "up with passes at its middle. merge.yaml's 1 s asks for 34 m gaps, which "
            "the 8-40 m gaps here seldom offer, so every merge came at the deadline. "
            f"Chosen here ({CALIBRATION}), not on NGSIM.")
    accept_lag_headway: float = param(
        0.5, unit="s", lo=0.0, hi=10.0,
        doc="Gap acceptance behind: at least this time at the follower's speed, 0.5 s "
            f"for the same reason; chosen here ({CALIBRATION}).")
    lane_change_time: float = param(
        3.0, unit="s", lo=0.1, hi=20.0,
        doc="The lane change's duration: the acceptance rule must still hold after it "
            "with everyone at their present speeds. 3 s: ~2.7 s to move the 3.7 m at the "
            "1.4 m/s^2 lateral bound, as "
            f"merge.yaml's; kept here ({CALIBRATION}).")
    line_up_gap: float = param(
        24.0, unit="m", lo=0.0, hi=500.0,
        doc="Lining up: until it is in the main lane the ego aims at the middle of the "
            "main-lane gap at least this long bumper to bumper (or the open road ahead of "
            "the first vehicle or behind the last) whose middle it reaches first, at "
            "that gap's speed. 24 m leaves 9.8 m each side of a 4.4 m ego: the 7.5 m "
            "centre spacing of d_safe along the lane plus the ~3.7 m of the reachable "
            "sets at the horizon's end (1.5 m in the planning frame, times kappa) is "
            "6.9 m bumper to bumper. With 20 m, 1 of seed 100's first 20 runs did not "
            f"merge ({CALIBRATION}).")
    line_up_keep: float = param(
        18.0, unit="m", lo=0.0, hi=500.0,
        doc="Lining up: the target gap is kept (by its two vehicles) while it is at least "
            "this long bumper to bumper, so a follower closing in a little does not send "
            "the ego to another gap; below 18 m a gap no longer holds the ego with the "
            "6.9 m each side the corrector needs (see line_up_gap). With 12 m, 3 of "
            f"seed 100's first 20 runs did not merge ({CALIBRATION}).")
    line_up_time: float = param(
        4.0, unit="s", lo=0.1, hi=60.0,
        doc="Lining up: the ego's desired speed is the target gap's speed plus its "
            "distance to the gap's middle over this time: 4 s closes a 20 m offset at "
            "5 m/s, within the 10 s of the merge lane and gentle enough for the 1.5 s "
            f"horizon to follow ({CALIBRATION}).")
    line_up_speed_min: float = param(
        5.0, unit="m/s", lo=0.0, hi=40.0,
        doc="Slowest desired speed while lining up: an on-ramp driver slows to let a "
            "platoon pass but does not stop on a freeway acceleration lane.")
    line_up_speed_max: float = param(
        20.0, unit="m/s", lo=0.0, hi=60.0,
        doc="Fastest desired speed while lining up: 20 m/s, 2 m/s above the fastest "
            "main-lane vehicle, to get ahead of a slow one.")
    end_margin: float = param(
        20.0, unit="m", lo=0.0, hi=500.0,
        doc="The stop line's distance before the lane end: an ego that has not accepted "
            "a gap slows to stop here and waits. 20 m leaves a stopped ego the room to "
            "move its centre into the main lane (1.85 m across) while pulling away "
            f"behind the gap it accepts ({CALIBRATION}).")
    stop_decel: float = param(
        2.0, unit="m/s^2", lo=0.1, hi=10.0,
        doc="The deceleration the ego's speed cap before the stop line (and, once "
            "committed but not yet in the main lane, before the lane end itself) is "
            "planned with: v <= sqrt(2 b d). 2 m/s^2 is a driver's firm but comfortable "
            "braking, well inside the action box, so the planner can follow the cap "
            f"({CALIBRATION}).")
    abort_gap: float = param(
        4.0, unit="m", lo=0.0, hi=100.0,
        doc="Abandoning a closing gap: a committed ego not yet in the main lane goes back "
            "to the merge lane and takes a gap behind when the bumper gap to the main-lane "
            "car ahead of or behind it would be under this within abort_horizon at the "
            "present speeds. 4 m is under the 7.5 m the acceptance rule asks at 15 m/s, so "
            f"an accepted gap is not abandoned at once ({CALIBRATION}).")
    abort_horizon: float = param(
        1.5, unit="s", lo=0.0, hi=20.0,
        doc="How far ahead the abandoning rule looks (see abort_gap): 1.5 s, the "
            f"planner's horizon ({CALIBRATION}).")
    road_edges: bool = param(
        False, doc="Give a merged ego's planner the main lane's road edges "
        "(MergingEgo.main_lane: a barrier in its cost and a hard bound on its corrected "
        "action). Off: on seed 100's 50 runs the edges left the corrector without a safe "
        "strategy on 58-68 ticks (2 without them) and 1 run collided, and still 2-5 runs "
        f"crossed the lane end ({CALIBRATION}).")
    edge_taper: float = param(
        40.0, unit="m", lo=1.0, hi=500.0,
        doc="Road edge of a merged ego (MergingEgo.main_lane): the corridor's right edge "
            "narrows from the merge lane's outer edge to the main lane's over this "
            "length before the lane end, so the planner's 1.5 s horizon (22 m at 15 m/s) "
            "sees the edge coming; with a 1 m taper 5 of seed 100's 50 runs crossed it "
            f"past the lane end ({CALIBRATION}).")
    merge_abort_limit: int = param(
        2, lo=0, hi=100,
        doc="Most times one run's ego abandons a gap; after that a commitment holds, so "
            f"the ego does not weave between two lanes ({CALIBRATION}).")
    pull_away_accel: float = param(
        2.0, unit="m/s^2", lo=0.0, hi=10.0,
        doc="Gap acceptance of an ego slower than the car behind the gap (gap_rule's "
            "accel): it is taken to speed up at this rate during the lane change, up to "
            "that car's speed, instead of keeping its speed; from rest at the stop line "
            "a gap ahead of a 15 m/s car then needs 43.5 m, not 52 m (which the 8-40 m "
            "gaps never offer, so a stopped ego waited for the whole platoon). 2 m/s^2: "
            "the firm, comfortable rate of stop_decel, well inside the 3.5 m/s^2 of the "
            "action box along the lane; 0 keeps the speed, the NGSIM rule (seed 100, "
            "runs 0-99, method pcpg).")
    pass_margin: float = param(
        6.0, unit="s", lo=0.0, hi=60.0,
        doc="A run lasts at least duration, and longer when its platoon is slow: until "
            "the last main-lane car's rear passes the stop line at the platoon's slowest "
            "sampled speed, plus this margin, so that an ego that waits for the whole "
            "platoon can still merge behind it. The slowest speed since the last car "
            "follows the slower ones ahead (follow_range): at its own sampled speed seed "
            "0's runs 12 and 319 (looked at for the mechanism only) ended 0.5-1.5 s after "
            "the waiting ego accepted the road behind. 6 s is the 3 s lane change plus the "
            "0.5 s headway asked behind that car and room for it to have slowed on the way "
            "(HighwayMergeScenario.run_steps); 0: every run lasts duration (seed 100, runs "
            "0-99, method pcpg).")
    ahead_target: bool = param(
        True, doc="Lining up with the open road ahead of the first main-lane car: the "
        "target point is line_up_gap beyond its front (not the middle of a line_up_gap "
        "gap, 9.8 m beyond), and the ego races for a gap ahead only when, at "
        "line_up_speed_max, it gets level with it before the point from which "
        "stop_decel no longer lets it keep that gap's speed and stop at the stop line "
        "(MergingEgo.reachable); it gives the open road ahead up for a gap behind when "
        "it no longer gets level so with the point where the gap rule would accept it "
        "(MergingEgo._out_of_reach). Without it the ego raced for the open road ahead "
        "of a first car beside it, approached the 9.8 m point ever more slowly "
        "(line_up_time), gave it up when the speed cap fell below that speed (seed 101's "
        "run 47: at 110 m, 1.9 m short of the lag headway) and braked for a gap far "
        "behind: it reached the stop line slow with the platoon still passing, merged "
        "at the lane end, abandoned the gap and ran past it. Off: the policy as before "
        "(chosen on seed 101, method pcpg: on its runs 0-299 without it 299/300 merged, 1 "
        "off the road; with it 300/300 merged, none off the road, 0 collisions, 0 of "
        "14682 Theorem 2 ticks broken).")
    follow_range: float = param(
        30.0, unit="m", lo=0.0, hi=500.0,
        doc="Car following in the main lane, within this bumper-to-bumper distance: a "
            "merged ego's desired speed is ego_speed, raised to the speed of a faster car "
            "behind it (at most line_up_speed_max) and lowered to that of a slower car "
            "ahead (MergingEgo.flow_speed); a main-lane driver's is its sampled one, "
            "lowered to that of a slower car ahead in its lane, the merged ego included "
            "(Attending). 30 m is 2 s at 15 m/s, about twice a 1 s headway; 0: no "
            "following. Without it a fast main-lane driver with a high theta drove "
            "through the slower car ahead of it, and a merged ego squeezed between a "
            "slower leader and a closing follower swerved right past the lane end, "
            "where there is no road: 5 of seed 100's runs 0-49 without it, 0 of its "
            "runs 0-99 with it (method pcpg).")

    def check(self) -> None:
        ordered(self, "lead")
        ordered(self, "gap")
        ordered(self, "speed")
        ordered(self, "theta")
        ordered(self, "line_up_speed")
        if self.min_vehicles > self.max_vehicles:
            raise ConfigError(f"scenario.min_vehicles {self.min_vehicles} exceeds "
                              f"max_vehicles {self.max_vehicles}.")


@dataclasses.dataclass
class HighwayMergeScenario:
    """The on-ramp ego and N main-lane decision makers, in the planning frame."""

    config: HighwayMergeConfig
    planner_config: PlannerConfig
    name: ClassVar[str] = "highway_merge"
    model: ClassVar[Model] = Model.PLANAR

    @property
    def steps(self) -> int:
        return int(round(self.config.duration / self.planner_config.dt))

    def run_steps(self, sample: dict[str, float]) -> int:
        """The steps of the run of ``sample``: :attr:`steps`, or more when its last
        main-lane car's rear passes the stop line (``end_margin`` before the lane end)
        later than ``duration - pass_margin`` at the slowest sampled speed of the
        platoon, which the last car cannot outrun since it follows the car ahead
        (``pass_margin`` 0: always :attr:`steps`)."""
        c = self.config
        if c.pass_margin <= 0.0:
            return self.steps
        n = int(sample["vehicles"])
        # the last car follows the slower ones ahead of it (Attending): it passes at
        # the platoon's slowest sampled speed, not sooner
        s_last = sample[f"s_v{n}"]
        v_last = min(sample[f"speed_v{j}"] for j in range(1, n + 1))
        stop = c.lane_end - c.end_margin
        passed = (stop - s_last + 4.4) / max(v_last, 0.1) + c.pass_margin
        return max(self.steps, int(math.ceil(passed / self.planner_config.dt)))

    @property
    def ego_heading(self) -> FloatArray:
        return np.array([1.0, 0.0])

    def sample(self, rng: np.random.Generator) -> dict[str, float]:
        c = self.config
        n = int(rng.integers(c.min_vehicles, c.max_vehicles + 1))
        out: dict[str, float] = {"vehicles": float(n)}
        s = float(rng.uniform(c.lead_min, c.lead_max))
        for j in range(1, c.max_vehicles + 1):
            if j > 1:
                s -= 4.4 + float(rng.uniform(c.gap_min, c.gap_max))
            speed = float(rng.uniform(c.speed_min, c.speed_max))
            theta = float(rng.uniform(c.theta_min, c.theta_max))
            if j <= n:  # absent vehicles draw too: the same stream for any n
                out.update({f"s_v{j}": s, f"speed_v{j}": speed, f"theta_v{j}": theta})
        return out

    def build(self, sample: dict[str, float], method: str, cache: ProblemCache) -> World:
        c, pc = self.config, self.planner_config
        k = c.longitudinal_scale
        axis = np.array([1.0, 0.0])
        n = int(sample["vehicles"])
        true_costs = {f"v{j}": CostParams.typical(pc, theta=sample[f"theta_v{j}"],
                                                  desired_speed=sample[f"speed_v{j}"] / k)
                      for j in range(1, n + 1)}
        ego = SimAgent(id="ego", position=np.array([0.0, -c.lane_width]),
                       velocity=np.array([c.ego_speed / k, 0.0]), heading=axis.copy(),
                       policy=MergingEgo(ego_policy(pc, method, Model.PLANAR, cache,  # type: ignore[arg-type]
                                                    known=true_costs), c))
        agents = [ego]
        for j in range(1, n + 1):
            speed = sample[f"speed_v{j}"] / k
            true_cost = true_costs[f"v{j}"]
            planner = PCPGPlanner(pc, method="pg", model=Model.PATH, self_cost=true_cost,
                                  self_rate_limit=c.jerk_limit, cache=cache)
            agents.append(SimAgent(id=f"v{j}", position=np.array([sample[f"s_v{j}"] / k, 0.0]),
                                   velocity=np.array([speed, 0.0]), heading=axis.copy(),
                                   model=Model.PATH,
                                   policy=Attending(  # type: ignore[arg-type]
                                       planner, c, desired_speed=sample[f"speed_v{j}"])))
        return World(agents, pc.dt, world_accel_limit(pc, method))

    # -- metrics, in metres on the road --------------------------------------------------
    def run_metrics(self, trace: RunTrace) -> RunMetrics:
        """Table I's figures: ``collision`` when the planners' footprint cover (the d_safe
        circle of the planning frame, an ellipse kappa d_safe by d_safe on the road, which
        contains every overlap of two 4.4 m x 1.8 m rectangles) overlaps along a step's
        motion; ``min_distance`` Table II's minimum bumper-to-bumper gap along the lane
        to a vehicle sharing lateral space [m]; the speed and heading deviations of the
        ego's velocity on the road (eqs. 39-41) [m/s, deg]."""
        pc = self.planner_config
        base = run_metrics(trace, heading=self.ego_heading,
                           desired_speed=pc.ego_desired_speed,
                           safe_distance=pc.safe_distance)
        vel = to_road(trace.velocities[:, 0], self.config.longitudinal_scale)
        sv = speed_deviation(vel, self.ego_heading, self.config.ego_speed)
        hd = heading_deviation_deg(vel, self.ego_heading)
        return dataclasses.replace(
            base, min_distance=self.extra_metrics(trace)["min_gap_m"],
            speed_dev_avg=paper_average(sv), speed_dev_max=float(sv.max()),
            heading_dev_avg_deg=paper_average(hd), heading_dev_max_deg=float(hd.max()))

    def extra_metrics(self, trace: RunTrace) -> dict[str, float]:
        """``merged`` (the ego's centre inside the main lane, |d| <= lane_width / 2, at a
        step before the lane end), ``merge_time`` [s] (nan: not merged), ``min_gap_m``
        (see :meth:`run_metrics`), ``box_collision`` (two rectangles overlap at a
        sample, 5 per step, positions linear in between) and ``off_road_steps`` (steps
        with the ego's centre past the lane end and right of the main lane: no road)."""
        c = self.config
        pos = to_road(trace.positions, c.longitudinal_scale)
        vel = to_road(trace.velocities, c.longitudinal_scale)
        ego = pos[:, 0]
        inside = np.flatnonzero((np.abs(ego[:, 1]) <= 0.5 * c.lane_width)
                                & (ego[:, 0] <= c.lane_end))
        merge_time = float(inside[0] * trace.dt) if inside.size else math.nan
        off_road = int(np.sum((ego[:, 0] > c.lane_end) & (ego[:, 1] < -0.5 * c.lane_width)))
        gap, box = math.inf, False
        axis = np.array([1.0, 0.0])
        for k in range(len(pos) - 1):
            for f in np.linspace(0.0, 1.0, 5, endpoint=False):
                at = pos[k] + f * (pos[k + 1] - pos[k])
                w = vel[k] + f * (vel[k + 1] - vel[k])
                yaws = np.arctan2(w[:, 1], np.maximum(w[:, 0], 0.1))
                mine = rect_corners(at[0], float(yaws[0]), 4.4, 1.8)
                for j in range(1, len(at)):
                    theirs = rect_corners(at[j], float(yaws[j]), 4.4, 1.8)
                    if rects_overlap(mine, theirs):
                        box, gap = True, 0.0
                        continue
                    g = longitudinal_gap(mine, theirs, axis)
                    if g is not None:
                        gap = min(gap, g)
        return {"merged": bool(inside.size), "merge_time": merge_time, "min_gap_m": gap,
                "box_collision": box, "off_road_steps": off_road}


#: planner values: the NGSIM merge's (the same planning frame) but these
HIGHWAY_MERGE_PLANNER = {
    **MERGE_PLANNER,
    "q_lat": PlannerValue(4.0, (
        "Pull to the lateral reference, for the ego and every driver's typical cost: "
        "the road has no edge in the game, and with merge.yaml's 1 a merged ego pressed "
        "by a closing follower escaped sideways past the lane end in 5 of seed 100's "
        "first 20 runs (2 with 4): 2 m off costs 16 per step, above the pair cost of a "
        f"car one d_d away ({CALIBRATION}).")),
    "ego_desired_speed": PlannerValue(6.0, (
        "The ego's desired speed in the planning frame: scenario.ego_speed 15 m/s / kappa "
        "2.5 = 6 (the frame divides speeds along the lane by kappa); while it lines up "
        "with a gap the scenario sets it every tick.")),
    "assumed_speed_mode": PlannerValue("current", (
        "Each main-lane vehicle is assumed to want the speed it is observed at (the ego "
        "cannot know the sampled desired speeds); its theta is assumed typical (1).")),
}

SPEC = ScenarioSpec(
    name="highway_merge", title="Highway merge: an on-ramp ego merges into a main lane of "
    "deciding drivers before its lane ends (paper section VI's third scenario)",
    kind=Kind.SAMPLED, config=HighwayMergeConfig, scenario=HighwayMergeScenario,
    planner=HIGHWAY_MERGE_PLANNER)
