"""The planner's parameter schema (section ``planner`` of ``config/*.yaml``).

Every constant the paper leaves open is here, with its unit, range and the reason for its
default. The values in ``config/*.yaml`` are the ones studies use; these defaults match
``config/oncoming.yaml``.
"""

from __future__ import annotations

import dataclasses
import types
from collections.abc import Mapping
from pathlib import Path
from typing import Any, ClassVar

from .errors import ConfigError
from .params import load_section, load_yaml_sections, param, to_mapping

__all__ = ["PlannerConfig"]


@dataclasses.dataclass(frozen=True)
class PlannerConfig:
    """Game, cost, safety and solver parameters shared by predictor and corrector."""

    #: keys a parameter file may no longer set, and why (see core/params.py)
    RETIRED: ClassVar[Mapping[str, str]] = types.MappingProxyType({
        "safety_margin": "whether the corrector keeps d_safe from the others' reachable "
                         "sets is the method's correction rule: 'pcpg' does, "
                         "'pcpg-nominal' does not (choose the method; delete the key).",
    })

    dt: float = param(0.5, unit="s", lo=0.01, hi=2.0,
                      doc="Sampling time of eq. 33; the paper uses 0.5 s.")
    horizon_steps: int = param(4, lo=1, hi=20,
                               doc="Horizon T in steps; paper: 2 s at 0.5 s = 4 steps.")
    accel_max: float = param(3.0, unit="m/s^2", lo=0.1, hi=10.0,
                             doc="Box bound on every action component: paper's [-3, 3]. Each "
                             "component is clipped on its own, so the norm of a planar "
                             "command reaches sqrt(2) * accel_max (4.24 m/s^2).")
    comfort_distance: float = param(
        15.0, unit="m", lo=0.1, hi=100.0,
        doc="d_d of eq. 36. 15 m: 1.5 s at the 10 m/s closing speed of the oncoming "
            "scenario, so the interaction is felt early enough to swerve at 3 m/s^2.")
    delta: float = param(
        1.0, unit="m^2", lo=1e-6, hi=100.0,
        doc="delta of eq. 36; keeps J_ij finite at contact, caps it at d_d^2/delta per step.")
    q_lat: float = param(
        0.1, unit="1/m^2", lo=0.0, hi=1e3,
        doc="Q on lateral deviation from the lane reference: pulls back to the lane centre "
            "without dominating a 2 m swerve (0.4 per step against ~4 of J_ij at 6 m).")
    q_lon: float = param(0.0, unit="1/m^2", lo=0.0, hi=1e3,
                         doc="Q on longitudinal position: 0, no agent wants a fixed spot.")
    r_lon: float = param(
        1.0, unit="s^2/m^2", lo=1e-6, hi=1e3,
        doc="R on longitudinal speed error (eq. 35): drivers hold their speed and prefer to "
            "steer round an obstacle rather than stop, so r_lon > r_lat.")
    r_lat: float = param(
        0.05, unit="s^2/m^2", lo=1e-6, hi=1e3,
        doc="R on lateral speed (eq. 35): small, a 1 m/s lateral drift costs 0.05 per step.")
    edge_weight: float = param(
        20.0, unit="1/m^2", lo=0.0, hi=1e4,
        doc="Weight of the road-edge barrier of each agent's own cost, per step, on the "
            "squared excess of its lateral offset beyond its corridor (lanes with edges "
            "only): 0.5 m beyond costs 5 per step, about J_ij at 6 m, so a swerve may use "
            "the margin but not leave the road.")
    edge_margin: float = param(
        1.0, unit="m", lo=0.0, hi=10.0,
        doc="Distance the centre keeps from a road edge (the corridor is each bound minus "
            "this): half a 2 m wide car.")
    theta_ego: float = param(1.0, lo=1e-3, hi=1e3, doc="theta_1 of eq. 34: the ego is typical.")
    ego_desired_speed: float = param(5.0, unit="m/s", lo=0.0, hi=60.0,
                                     doc="The ego's desired speed along its lane (paper: 5).")
    assumed_theta: float = param(
        1.0, lo=1e-3, hi=1e3, doc="theta the ego assumes for every other agent (paper: 1).")
    assumed_speed_mode: str = param(
        "fixed", choices=("fixed", "current"),
        doc="Desired speed assumed for others: 'fixed' uses assumed_desired_speed (paper's "
            "synthetic studies), 'current' their observed speed (naturalistic traffic).")
    assumed_desired_speed: float = param(
        5.0, unit="m/s", lo=0.0, hi=60.0,
        doc="Desired speed the ego assumes for others in 'fixed' mode (paper: 5 m/s).")
    safe_distance: float = param(
        4.0, unit="m", lo=0.0, hi=50.0,
        doc="d_safe: centre distance below which two 2 m safety circles overlap.")
    k1: float = param(
        2.94, unit="m/s^3", lo=0.0, hi=100.0,
        doc="K1 of Theorem 2: 2.94 m/s^3 is the six-sigma highway jerk bound the paper cites "
            "(99.9% of jerk within 1.47).")
    k2: float = param(
        2.94, unit="m/s^3", lo=0.0, hi=100.0,
        doc="K2 of Theorem 2, chosen equal to K1 as the paper suggests; enforced in the "
            "predictor as a rate limit on the others' predicted actions.")
    reach_set: str = param(
        "ball", choices=("ball", "jerk"),
        doc="The others' reachable sets of the corrector (core/safety.py). 'ball': the "
            "paper's, every error within C (tau - t + 1) dt of the corrected prediction, C "
            "= K1 + K2 (eq. 21). 'jerk': what eq. 19 alone allows, each action within K1 "
            "(tau - t + 1) dt of the agent's last observed action a*(t-1) (the "
            "prediction's own change a+(t) - a+(t-1) is known at t, so K2 need not be "
            "bounded), clipped axis by axis by the action box.")
    reach_scale: float = param(
        1.0, lo=0.0, hi=10.0,
        doc="Factor on the bound the reachable sets rest on (C for 'ball', K1 for "
            "'jerk'). 1 is the stated premise; below 1 the ego assumes less of the others "
            "than they can do (trade-off studies only). The bound monitor checks the "
            "unscaled premise.")
    enforce_k2: bool = param(
        True, doc="Restrict each other agent's predicted action to within K2*dt of its last "
                  "prediction, so eq. 20 holds by construction.")
    safety_substeps: int = param(
        4, lo=1, hi=20,
        doc="Points per horizon step at which the corrector's safety constraints are checked "
            "(linear interpolation between the steps, as the collision metric judges the "
            "motion): between two samples the distance can dip below both (by about "
            "D^2 / (8 d_safe), D the relative motion; 1 m for a car crossing at 11 m/s "
            "past d_safe = 4 m with 0.5 s steps); with 4 points D is a quarter and the dip "
            "under 0.1 m. 1 checks the steps only (the paper).")
    seeds: int = param(24, lo=0, hi=10000,
                       doc="Random seeds screened per predictor solve besides the warm start.")
    local_solves: int = param(2, lo=1, hi=64,
                              doc="Best screened seeds refined by the local SQP solver.")
    nash_screen_points: int = param(
        7, lo=0, hi=51,
        doc="Grid points per action axis of the unilateral-deviation screen run after the "
            "local solves (0 = off): any agent that gains alone lowers F, so this catches "
            "basins the seeds missed.")
    max_iter: int = param(40, lo=1, hi=1000, doc="SQP iteration cap per local solve.")
    time_budget: float = param(
        0.2, unit="s", lo=1e-4, hi=10.0,
        doc="Wall-time watchdog of one decision. Every decision does its full fixed work, "
            "bounded by counts (seeds, local_solves, max_iter, the screens), never by the "
            "clock, so the same inputs give the same command on any machine and load; a "
            "decision that takes longer than this is reported (diagnostics "
            "budget_exceeded, a counter) and its command is used as it is.")
    omega_filter_tau: float = param(
        1.0, unit="s", lo=1e-3, hi=100.0,
        doc="Time constant of the exponential filter on omega in method 'pcpg-filtered' "
            "(gain 1 - exp(-dt/tau) per tick): 1 s (two ticks) averages white observation "
            "noise over about three samples while still following a driver's real change "
            "of action, which the K1 jerk bound lets grow by at most 2.94 m/s^2 per s.")
    pcca_l0: float = param(
        1.0, unit="1/s^2", lo=0.0, hi=100.0,
        doc="l0 of PCCA's relative-degree-two CBF (eq. 38: h'' + l1 h' + l0 h >= 0, "
            "h = |X12|^2 - d_safe^2). The paper takes it from Santillo and Jankovic without "
            "a number; l0 = 1, l1 = 2 put a double pole at -1/s: critically damped, and a "
            "1 s time constant is twice dt, so the sampled constraint still acts in time.")
    pcca_l1: float = param(2.0, unit="1/s", lo=0.0, hi=100.0,
                           doc="l1 of PCCA's CBF (see pcca_l0): 2 l0^(1/2), critically damped.")
    pcca_q_pos: float = param(
        0.1, unit="1/m^2", lo=0.0, hi=1e3,
        doc="PCCA's LQR nominal controller a10: weight on the lateral offset from the "
            "lane reference, the same as the game's q_lat so both methods want the same lane.")
    pcca_q_speed: float = param(
        1.0, unit="s^2/m^2", lo=0.0, hi=1e3,
        doc="LQR weight on the speed error, along the lane (to the desired speed) and "
            "across it (to 0): the game's r_lon, so the nominal tracks the desired speed.")
    pcca_r_accel: float = param(
        1.0, unit="s^4/m^2", lo=1e-6, hi=1e3,
        doc="LQR weight on the acceleration: equal to pcca_q_speed gives a speed-error "
            "gain of about 0.8/s at dt = 0.5 s, a driver's gentle return to speed.")
    pcca_qp_solver: str = param(
        "qrqp", choices=("qrqp", "osqp"),
        doc="CasADi conic plugin solving PCCA's QP: 'qrqp' (active set, exact at the "
            "solution, bundled) or 'osqp' (operator splitting, approximate).")

    footprint_circles: int = param(
        1, lo=1, hi=9,
        doc="Circles per car in the footprint cover (core/footprint.py): 1 is the paper's "
            "point model (J_ij of the centres, the corrector keeps the centre distance "
            "safe_distance); n > 1 covers each car's length x width rectangle with n equal "
            "circles along its body axis, J_ij is the mean over the circle pairs and the "
            "corrector keeps every circle pair r_i + r_j + footprint_margin apart. 3 covers "
            "a 5 m x 2 m car with circles of radius 1.30 m.")
    footprint_margin: float = param(
        0.5, unit="m", lo=0.0, hi=20.0,
        doc="Clearance the corrector keeps between two cars' cover circles when "
            "footprint_circles > 1 (the cover's d_safe): 0.5 m, on top of circles that "
            "already reach 0.4-0.5 m past a 5 m car's bumpers with n = 3.")
    hard_brake: float = param(
        0.0, unit="m/s^2", lo=0.0, hi=15.0,
        doc="The hardest braking the ego assumes of any other car at any instant, beyond "
            "the action box and the jerk bound of Theorem 2 (0: off, the paper's reachable "
            "sets). With b > 0 each other's reachable set also holds where braking at b "
            "from now puts it, and the ego keeps room to stop (at accel_max after one "
            "step) behind where each car ahead of it in its way would stop braking at b "
            "(core/safety.py). 6 m/s^2 is a hard emergency stop on dry asphalt.")
    standstill: bool = param(
        False,
        doc="A planar car brakes to a standstill and does not back up: in the corrector's "
            "rollout of the ego and of every planar other, the speed along the car's lane "
            "direction at each step is floored at 0, as a path car's is (the lateral speed "
            "is kept; core/standstill.py). False: eq. 33 as the paper has it, a planar car "
            "brakes through zero and reverses. Set it where the world's cars do not "
            "reverse (pcpg_sim SimAgent.standstill).")
    stop_in_lane: bool = param(
        False,
        doc="What the corrector does when no strategy keeps the Theorem 3 constraints and "
            "the ego's lane has road edges: true, it stops in its lane (of the grid "
            "actions that keep it inside its corridor, the one slowest at the horizon's "
            "end, or with stop_aside the one with the most room; core/standstill.py); "
            "false, the paper's minimum-loss strategy, which weighs leaving the road like "
            "coming too close and may leave it.")
    stop_aside: bool = param(
        False,
        doc="With stop_in_lane: of the corridor's grid actions the fallback takes the one "
            "with the most room from the others on their observed lines (their "
            "zero-action rollout), its rectangle on the road, ties by the least speed at "
            "the horizon's end, and every answer of the corrector keeps the ego's "
            "rectangle on the road (core/standstill.py). For a corridor that is the road "
            "(Table I's oncoming road with edges, docs/results.md); false: the slowest "
            "action, which stops the ego on its own line.")

    @classmethod
    def from_yaml(cls, path: str | Path,
                  overrides: Mapping[str, Any] | None = None) -> PlannerConfig:
        """The ``planner:`` section of the ROS 2 parameter file ``path`` (the nodes' and
        the studies' ``config/*.yaml``: ``node_name: ros__parameters: planner: ...``; a
        plain ``planner: {KEY: value}`` file is read too), with ``overrides``, checked as
        the nodes check their parameter files.

        ``overrides`` maps dotted keys (``"planner.k1"``, or ``"k1"`` for short) to
        values; they replace the file's. Keys the file and the overrides leave out take
        their documented defaults. A key the schema does not know, a retired key, a value
        of the wrong type or out of its range, or an override of another section raises
        :class:`~.errors.ConfigError` naming the key (``planner.KEY``) and what is
        allowed. Other sections of the file (``scenario:``) are not read.

        The planner values of ``config/merge.yaml`` and ``config/highway_merge.yaml`` are
        in the simulator's scaled lane frame ``(s / kappa, d)`` (their
        ``scenario.longitudinal_scale``): used on a real road they mean other distances,
        speeds and accelerations along the lane (README, "Library API").
        """
        sections = load_yaml_sections(path, plain=True)
        top = sorted(set(sections.get("", {})) - {"use_sim_time"})
        if top:
            raise ConfigError(f"Parameter {top[0]!r} of {str(path)!r} is outside any section; "
                              "planner parameters live under 'planner:'.")
        values = dict(sections.get("planner") or {})
        for key, value in (overrides or {}).items():
            section, dot, name = str(key).rpartition(".")
            if (dot and section != "planner") or not name:
                raise ConfigError(
                    f"Override {key!r} is not a planner parameter; use 'planner.KEY' or "
                    f"'KEY' (PlannerConfig.from_yaml reads the 'planner' section only).")
            values[name] = value
        out: PlannerConfig = load_section(cls, values, where="planner")
        return out

    def replace(self, **changes: Any) -> PlannerConfig:
        """A copy with ``changes`` (field name -> value), checked like a file's values."""
        out: PlannerConfig = load_section(type(self), {**to_mapping(self), **changes},
                                          where="planner")
        return out

    def check(self) -> None:
        """Cross-field checks."""
        if self.reach_set not in ("ball", "jerk"):
            raise ConfigError(f"reach_set {self.reach_set!r} is unknown.")
        if self.assumed_speed_mode not in ("fixed", "current"):
            raise ConfigError(f"assumed_speed_mode {self.assumed_speed_mode!r} is unknown.")

    @property
    def error_bound(self) -> float:
        """C = K1 + K2 of Theorem 2 [m/s^3]."""
        return self.k1 + self.k2

    @property
    def horizon(self) -> float:
        """Horizon length [s]."""
        return self.dt * self.horizon_steps
