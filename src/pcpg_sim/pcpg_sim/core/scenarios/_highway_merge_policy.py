"""The highway merge's policies (:mod:`pcpg_sim.core.scenarios.highway_merge`): the
on-ramp ego's merge decision around its decision maker (:class:`MergingEgo`) and a
main-lane driver's choice of whom to attend to (:class:`Attending`), in the scaled
planning frame ``(s / kappa, d)``; lengths in metres on the road."""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from pcpg_planner.core.game import FloatArray
from pcpg_planner.core.lanes import LanePath
from pcpg_planner.core.planner import Decision, Observation, PCPGPlanner
from pcpg_planner.core.players import Candidate, select_players

from ..gaps import gap_rule

if TYPE_CHECKING:
    from .highway_merge import HighwayMergeConfig

__all__ = ["Attending", "MergingEgo", "to_road"]


def to_road(x: FloatArray, kappa: float) -> FloatArray:
    """Planning-frame vectors ``(..., 2)`` in metres (or m/s) on the road."""
    out = np.array(x, float)
    out[..., 0] *= kappa
    return out


class MergingEgo:
    """The ego's merge decision around its decision maker (a planner or PCCA).

    Each tick: the players by the TTC rule (on the road, in metres); the gap rule moves
    the lateral reference from the merge lane to the main lane, and a gap that closes
    before the ego is in the main lane moves it back (:meth:`_decide`); the desired speed
    lines the ego up with a gap, capped so that it stops at the stop line without a gap
    (:meth:`speed_cap`), until its centre is in the main lane, which is then its lane for
    good; the decision maker plans with that lane reference and speed."""

    def __init__(self, inner: Any, config: HighwayMergeConfig) -> None:
        self.inner, self.config, self._gap_rule = inner, config, gap_rule
        self.committed = False
        self.commit_time = math.nan
        self.commit_reason = ""
        self.target: tuple[str, str] | None = None  #: the gap lined up with (ids)
        self.aborts = 0  #: gaps abandoned so far
        self.behind = False  #: only gaps behind the ego are targets from now on
        self.entered = False  #: the ego's centre has been inside the main lane

    @property
    def method(self) -> Any:
        return self.inner.method

    def _set_lane(self, agent_id: str, d: float, s: float, road: bool = False) -> None:
        point, axis = np.array([s, d]), np.array([1.0, 0.0])
        if road and hasattr(self.inner, "set_lane"):
            self.inner.set_lane(agent_id, self.main_lane())
        elif hasattr(self.inner, "set_lane"):
            self.inner.set_lane(agent_id, point, axis)
        else:  # PCCA keeps its lanes in a dict (and has no corridor)
            self.inner.lanes[agent_id] = (point, axis)

    def main_lane(self) -> LanePath:
        """The main lane with its road edges, in the planning frame, for an ego that has
        entered it: the left edge half a lane width from its centre; the right edge the
        merge lane's outer edge until ``edge_taper`` before the lane end (room to give
        way sideways), then narrowing linearly to half a lane width at the lane end."""
        c = self.config
        k, half = c.longitudinal_scale, 0.5 * c.lane_width
        xs = [-1e4, (c.lane_end - c.edge_taper) / k, c.lane_end / k, 1e4]
        return LanePath(np.array([[x, 0.0] for x in xs]), left=half,
                        right=[c.lane_width + half, c.lane_width + half, half, half])

    def _set_speed(self, speed: float) -> None:
        if hasattr(self.inner, "set_desired_speed"):
            self.inner.set_desired_speed(speed)
        else:  # PCCA's nominal controller reads its config's desired speed
            self.inner.config = dataclasses.replace(self.inner.config,
                                                    ego_desired_speed=speed)

    def _targets(self, cars: Sequence[tuple[str, float, float]], need: float
                 ) -> dict[tuple[str, str], tuple[float, float]]:
        """The gaps (leader id, follower id; "" for open road) at least ``need`` long
        bumper to bumper: their middle [m] and speed [m/s]."""
        c = self.config
        half = 0.5 * (c.line_up_gap + 4.4)  # open road behind: its middle to the car
        # open road ahead: no far edge to centre in, so a point line_up_gap beyond the
        # first car's front (ahead_target; 0: the middle as behind)
        front = c.line_up_gap + 4.4 if c.ahead_target else half
        out = {("", cars[0][0]): (cars[0][1] + front, cars[0][2]),
               (cars[-1][0], ""): (cars[-1][1] - half, cars[-1][2])}
        for (i_l, s_l, v_l), (i_f, s_f, v_f) in itertools.pairwise(cars):
            if s_l - s_f - 4.4 >= need:
                out[(i_l, i_f)] = (0.5 * (s_l + s_f), 0.5 * (v_l + v_f))
        return out

    def line_up(self, s_e: float, lane: Sequence[tuple[str, float, float]]) -> float:
        """The desired speed [m/s] that lines the ego up with a main-lane gap.

        ``lane``: the main-lane vehicles as (id, s, speed). The target is a gap at least
        ``line_up_gap`` long bumper to bumper (or the open road ahead of the first
        vehicle or behind the last, its middle ``line_up_gap / 2`` beyond the car), the
        one whose middle the ego reaches first within the line-up speeds; it is kept
        (by its two vehicles) while it stays longer than ``line_up_keep``. Once the ego
        has committed to the main lane, abandoned a gap or found the road ahead of the
        first car out of reach before the stop line, a new target is chosen among the
        gaps behind it only (the open road behind the last vehicle always is): slowing to let a car
        pass is sure, racing a car to get ahead of it is not. The speed is the gap's
        speed plus the offset to its middle over ``line_up_time``."""
        c = self.config
        if not lane:
            return c.ego_speed
        cars = sorted(lane, key=lambda t: -t[1])  # front first
        kept = self._targets(cars, c.line_up_keep).get(self.target) if self.target else None
        if kept is None:
            fresh = self._targets(cars, c.line_up_gap)
            if self.committed or self.aborts or self.behind:  # drop back, never race
                fresh = {k: t for k, t in fresh.items() if t[0] <= s_e} or fresh
            elif c.ahead_target:  # race only for a gap reached before the stop line
                fresh = {k: t for k, t in fresh.items()
                         if self.reachable(s_e, *t)} or fresh

            def reach(item: tuple[tuple[str, str], tuple[float, float]]) -> float:
                s_t, v_t = item[1]
                rate = c.line_up_speed_max - v_t if s_t > s_e else v_t - c.line_up_speed_min
                return abs(s_t - s_e) / max(rate, 0.1)

            self.target, kept = min(fresh.items(), key=reach)
        s_t, v_t = kept
        return float(np.clip(v_t + (s_t - s_e) / c.line_up_time, c.line_up_speed_min,
                             c.line_up_speed_max))

    def reachable(self, s_e: float, s_t: float, v_t: float) -> bool:
        """Whether an ego at ``s_e`` [m] gets level with the point ``s_t`` [m] that moves
        at ``v_t`` [m/s] before the point from which ``stop_decel`` no longer lets it go
        at ``v_t`` and still stop at the stop line: at ``line_up_speed_max`` from now
        (optimistic), it meets the point at ``s_e + v_max t``, ``t`` the gain over the
        closing rate. A point behind the ego is reachable (the ego slows)."""
        c = self.config
        gain = s_t - s_e
        if gain <= 0.0:
            return True
        rate = c.line_up_speed_max - v_t
        if rate <= 0.0:
            return False
        limit = c.lane_end - c.end_margin - v_t**2 / (2.0 * c.stop_decel)
        return s_e + c.line_up_speed_max * gain / rate <= limit

    def _decide(self, stamp: float, s_e: float, v_e: float, half_e: float,
                lane: Sequence[tuple[str, float, float]], halves: dict[str, float]) -> None:
        """The merge decision of an ego not yet in the main lane: commit when the gap
        beside it passes the acceptance rule (there is no forced merge: short of a gap
        the speed cap stops it at the stop line to wait); once committed, abandon the
        gap (back to the merge lane, a gap behind next) when the car ahead of or behind
        it would come within ``abort_gap`` in ``abort_horizon`` at the present speeds,
        at most ``merge_abort_limit`` times a run and only while it can still stop at
        the stop line (:meth:`can_stop`)."""
        c = self.config
        cars = [(s, max(0.0, w), halves[i]) for i, s, w in lane]
        if not self.committed:
            left = (c.lane_end - c.end_margin - s_e) / max(v_e, 1.0)
            gap = self._gap_rule(s_e, v_e, half_e, cars, lead_headway=c.accept_lead_headway,
                                 lag_headway=c.accept_lag_headway,
                                 tau=c.lane_change_time, time_left=left,
                                 accel=c.pull_away_accel)
            if gap.acceptable:
                self.committed, self.commit_time = True, stamp
                self.commit_reason = "gap accepted" if v_e >= 1.0 else \
                    "gap accepted after waiting"
        elif self.aborts < c.merge_abort_limit and self.can_stop(s_e, v_e):
            soon = self._gap_rule(s_e, v_e, half_e, cars, lead_headway=0.0,
                                  lag_headway=0.0, tau=c.abort_horizon, time_left=0.0)
            if min(soon.lead_gap, soon.lag_gap) < c.abort_gap:
                self.committed, self.target = False, None
                self.aborts += 1
                self.commit_reason = "gap abandoned"

    def _out_of_reach(self, s_e: float, cap: float, want: float,
                      lane: Sequence[tuple[str, float, float]]) -> bool:
        """Whether the open road ahead of the first main-lane car is out of reach before
        the stop line: with ``ahead_target``, when the ego no longer gets level with the
        point where the gap rule accepts a gap ahead of that car (``accept_lag_headway``
        at its speed, bumper to bumper; :meth:`reachable`); without, when the speed cap
        is below the line-up speed."""
        c = self.config
        if not c.ahead_target:
            return cap < want
        assert self.target is not None
        first = next((t for t in lane if t[0] == self.target[1]), None)
        if first is None:
            return False
        _, s_f, v_f = first
        accept = s_f + 4.4 + c.accept_lag_headway * max(v_f, 0.0)
        return not self.reachable(s_e, accept, max(v_f, 0.0))

    def can_stop(self, s_e: float, v_e: float) -> bool:
        """Whether ``stop_decel`` still stops the ego at the stop line (``end_margin``
        before the lane end) from ``s_e`` [m] at ``v_e`` [m/s]: only then may it abandon
        a gap, since an ego that goes back to the merge lane past that point runs
        beyond the lane end, off the road (seed 100's run 23 did)."""
        c = self.config
        return v_e**2 <= 2.0 * c.stop_decel * max(0.0, c.lane_end - c.end_margin - s_e)

    def speed_cap(self, s_e: float, half_e: float) -> float:
        """The fastest desired speed [m/s] of an ego not yet in the main lane: the speed
        from which ``stop_decel`` stops it at the stop line (``end_margin`` before the
        lane end) or, once committed, with its front at the lane end."""
        c = self.config
        stop = c.lane_end - (half_e if self.committed else c.end_margin)
        return math.sqrt(2.0 * c.stop_decel * max(0.0, stop - s_e))

    def flow_speed(self, s_e: float, half_e: float,
                   lane: Sequence[tuple[float, float, float]]) -> float:
        """A merged ego's desired speed [m/s], the main lane's flow: ``ego_speed``; or
        the speed of the nearest main-lane car behind it (``lane``: arc length, speed,
        half-length) when that one is faster and within ``follow_range`` bumper to
        bumper, at most ``line_up_speed_max``; and at most the speed of the nearest one
        ahead when that one is slower and within ``follow_range`` (a driver follows a
        slower car rather than pass it on the right, where the road ends)."""
        c = self.config
        speed = c.ego_speed
        behind = [(s_e - s - half_e - h, v) for s, v, h in lane if s < s_e]
        ahead = [(s - s_e - half_e - h, v) for s, v, h in lane if s >= s_e]
        if behind:
            gap, v = min(behind)
            if gap <= c.follow_range:
                speed = min(max(speed, v), max(speed, c.line_up_speed_max))
        if ahead:
            gap, v = min(ahead)
            if gap <= c.follow_range:
                speed = min(speed, max(v, 0.0))
        return float(speed)

    def step(self, stamp: float, ego: Observation, others: Sequence[Observation],
             **kw: Any) -> Decision:
        c = self.config
        kappa = c.longitudinal_scale
        p, v = to_road(ego.position, kappa), to_road(ego.velocity, kappa)
        road = [(o, to_road(o.position, kappa), to_road(o.velocity, kappa)) for o in others]
        lane = [(o.id, float(q[0]), float(w[0])) for o, q, w in road
                if abs(q[1]) <= 0.5 * c.lane_width]
        self.entered = self.entered or abs(p[1]) <= 0.5 * c.lane_width
        merged = self.entered  # once in the main lane, the ego's lane for good
        if not merged:
            self._decide(stamp, float(p[0]), max(0.0, float(v[0])), 0.5 * ego.length,
                         lane, {o.id: 0.5 * o.length for o in others})
        elif not self.committed:
            self.committed, self.commit_reason = True, "already in the main lane"
            self.commit_time = stamp
        d_ref = 0.0 if self.committed else -c.lane_width
        self._set_lane(ego.id, d_ref, float(ego.position[0]),
                       road=merged and c.road_edges)
        if merged:
            speed = self.flow_speed(float(p[0]), 0.5 * ego.length, [
                (float(q[0]), float(w[0]), 0.5 * o.length) for o, q, w in road
                if abs(q[1]) <= 0.5 * c.lane_width])
        else:
            want = self.line_up(float(p[0]), lane)
            cap = self.speed_cap(float(p[0]), 0.5 * ego.length)
            if self.target is not None and self.target[0] == "" and self._out_of_reach(
                    float(p[0]), cap, want, lane):
                # the open road ahead of the first car is out of reach before the stop
                # line: give it up for a gap behind
                self.behind, self.target = True, None
                want = self.line_up(float(p[0]), lane)
            speed = min(want, cap)
        self._set_speed(speed / kappa)
        near = np.array([p[0], 0.0])
        picks = select_players([(p, v), (near, np.array([v[0], 0.0]))],
                               [Candidate(o.id, q, w) for o, q, w in road],
                               delta_t=c.delta_t, max_players=c.max_players,
                               lateral_threshold=2.5)
        chosen = {pk.id for pk in picks}
        decision: Decision = self.inner.step(stamp, ego,
                                             [o for o in others if o.id in chosen], **kw)
        return decision


class Attending:
    """A main-lane driver's planner given the vehicles it attends to: the ego (within
    ``attend_range``) and the nearest ones directly ahead of and behind it in its lane.

    With ``desired_speed`` [m/s on the road] (its sampled one) the driver follows the
    car ahead in its lane, the ego too once the ego's centre is in it: within
    ``follow_range`` bumper to bumper its desired speed that tick is at most that car's
    speed, since one lane gives no room to pass (without it a fast driver with a high
    theta drove through a slower one ahead, and then through the merged ego's place)."""

    def __init__(self, inner: PCPGPlanner, config: HighwayMergeConfig,
                 ego_id: str = "ego", desired_speed: float | None = None) -> None:
        self.inner, self.config, self.ego_id = inner, config, ego_id
        self.desired_speed = desired_speed

    @property
    def method(self) -> Any:
        return self.inner.method

    def step(self, stamp: float, me: Observation, others: Sequence[Observation],
             **kw: Any) -> Decision:
        c = self.config
        kappa = c.longitudinal_scale
        x = float(me.position[0]) * kappa
        ahead: tuple[float, Observation] | None = None
        behind: tuple[float, Observation] | None = None
        lead: tuple[float, float] | None = None  # bumper gap, speed of the car ahead
        chosen = []
        for o in others:
            q = to_road(o.position, kappa)
            same_lane = abs(q[1] - me.position[1]) <= 0.5 * c.lane_width
            if same_lane and q[0] >= x:
                gap = float(q[0]) - x - 0.5 * (me.length + o.length)
                if lead is None or gap < lead[0]:
                    lead = (gap, float(o.velocity[0]) * kappa)
            if o.id == self.ego_id:
                if math.hypot(q[0] - x, q[1] - me.position[1]) <= c.attend_range:
                    chosen.append(o)
                continue
            if not same_lane:
                continue
            if q[0] >= x and (ahead is None or q[0] < ahead[0]):
                ahead = (float(q[0]), o)
            elif q[0] < x and (behind is None or q[0] > behind[0]):
                behind = (float(q[0]), o)
        chosen += [pair[1] for pair in (ahead, behind) if pair is not None]
        chosen.sort(key=lambda o: o.id)
        if self.desired_speed is not None:
            want = self.desired_speed
            if lead is not None and lead[0] <= c.follow_range:
                want = min(want, max(lead[1], 0.0))
            self.inner.set_desired_speed(want / kappa)
        return self.inner.step(stamp, me, chosen, **kw)
