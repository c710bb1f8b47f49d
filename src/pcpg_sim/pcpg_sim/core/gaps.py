"""The critical-gap rule of a merge (ROS-free): is the target-lane gap beside the ego
long enough ahead and behind, now and after the lane change? Used by the NGSIM merge
(:mod:`pcpg_sim.core.merge`) and by the highway merge's ego
(:mod:`pcpg_sim.core.scenarios._highway_merge_policy`)."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable

__all__ = ["GapCheck", "gap_rule"]


@dataclasses.dataclass(frozen=True)
class GapCheck:
    """The target-lane gap beside the ego at one tick, as the acceptance rule sees it
    (lane 5 in the NGSIM merge, the main lane in the highway merge)."""

    lead_gap: float  #: bumper-to-bumper gap to the nearest target-lane vehicle ahead [m] (inf)
    lag_gap: float  #: to the nearest lane-5 vehicle behind [m] (inf)
    lead_needed: float  #: what the rule asks for ahead [m]
    lag_needed: float  #: and behind [m]
    time_left: float  #: until the merge deadline [s]

    @property
    def acceptable(self) -> bool:
        return self.lead_gap >= self.lead_needed and self.lag_gap >= self.lag_needed


def gap_rule(s_e: float, v_e: float, half_e: float,
             lane: Iterable[tuple[float, float, float]], *, lead_headway: float,
             lag_headway: float, tau: float, time_left: float,
             accel: float = 0.0) -> GapCheck:
    """The critical-gap rule on a target lane: the ego at arc length ``s_e`` [m] with
    speed ``v_e`` [m/s] and half-length ``half_e``; ``lane`` the target lane's vehicles
    as (arc length, speed along the lane, half-length). The bumper-to-bumper gap to the
    nearest one ahead must be at least ``lead_headway`` times the ego's speed and to
    the nearest one behind ``lag_headway`` times that vehicle's speed, now and after
    ``tau`` [s] if everyone keeps their speed.

    ``accel`` > 0 [m/s^2]: an ego slower than the vehicle behind is taken to pull away
    at ``accel`` during the lane change, up to that vehicle's speed (a car leaving a
    stop line does not stay at rest); its travel ``x(tau)`` replaces ``v_e tau`` on
    both sides, and the lead headway is asked at the speed it reaches. 0 (the NGSIM
    merge's rule): the ego keeps its speed."""
    lead = lag = (math.inf, 0.0)
    for s_j, v_j, half_j in lane:
        if s_j >= s_e:
            gap = s_j - s_e - half_e - half_j
            if gap < lead[0]:
                lead = (gap, v_j)
        else:
            gap = s_e - s_j - half_e - half_j
            if gap < lag[0]:
                lag = (gap, v_j)
    v_end = v_e
    if accel > 0.0 and math.isfinite(lag[0]) and lag[1] > v_e:
        rise = min(tau, (lag[1] - v_e) / accel)  # time spent speeding up
        v_end = v_e + accel * rise
        travel = v_e * rise + 0.5 * accel * rise**2 + v_end * (tau - rise)
        lead_gap = min(lead[0], lead[0] + lead[1] * tau - travel)
        lag_gap = min(lag[0], lag[0] + travel - lag[1] * tau)
    else:  # the ego keeps its speed
        lead_gap = min(lead[0], lead[0] + (lead[1] - v_e) * tau)
        lag_gap = min(lag[0], lag[0] + (v_e - lag[1]) * tau)
    return GapCheck(lead_gap=lead_gap, lag_gap=lag_gap,
                    lead_needed=lead_headway * max(v_e, v_end),
                    lag_needed=lag_headway * lag[1], time_left=time_left)
