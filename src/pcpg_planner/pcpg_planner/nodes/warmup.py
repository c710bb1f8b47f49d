"""The nodes' start-up warm-up: every solver problem of the capped game sizes built and
solved once before the first tick, so no tick pays a build and memory stops growing.

ROS-free: it drives a :class:`~pcpg_planner.core.planner.PCPGPlanner` through its public
API with dummy scenes, then forgets them (``reset``).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from pcpg_planner.core.planner import Observation

__all__ = ["warm_tick", "warm_up"]


def warm_up(planner: Any, max_others: int, *, correct: bool) -> None:
    """Build the solver problems of every game size up to ``max_others`` + 1 players now
    (a node with a player cap knows them all), so no tick pays a build later and memory
    stops growing after start. Nothing to do without a cap.

    Each size gets dummy ticks through every solver path a tick can take
    (``SolverOptions.for_solver_path``, on a copy of the planner that shares its problem
    cache): SQP, then every local solve by IPOPT (the path taken when SQP fails), then
    every potential local solve by the projected Newton method. Their first use pages in
    code and sizes the heap once (IPOPT and MUMPS, LAPACK's ``eigh``); left to the first
    SQP failure, that shows as RSS steps of several MB minutes into a run
    (docs/reliability.md, "Memory"; ``tools/rss_probe.py``). With ``correct`` the SQP
    and IPOPT ticks run once per count of others alongside the ego (0..n), so each of the
    corrector's constraint-subset problems is solved, not only built (a problem's first
    solve allocates its workspace).
    The answers of these ticks are dropped, so no decision depends on them, and the
    planner's ``inject`` hook is not called by them."""
    if max_others <= 0:
        return
    ego = Observation(id="ego", position=np.zeros(2), velocity=np.array([0.0, 5.0]))
    inject, planner.inject = planner.inject, None
    try:
        for path in ("sqp", "ipopt", "newton"):
            forced = planner.with_options(planner.options.for_solver_path(path))
            for n in range(max_others + 1):
                # the corrector solves the safe problem with the constraints of the
                # `near` others only when the rest cannot reach the ego (one problem
                # per subset size): one tick per count of near others builds and
                # solves each; the predictor's problem depends on n alone
                for near in range(n + 1) if correct and path != "newton" else (0,):
                    warm_tick(forced, ego, n, near, correct=correct and path != "newton")
    finally:
        planner.inject = inject


#: Where the warm-up's "near" others drive: alongside the ego, 7 m to its side, at its
#: speed, so the ego's reach touches their reachable sets (radii up to ~6 m at the first
#: tick) and their constraints are kept, while safe answers exist (at 5 m there are none
#: with two of them, and the constrained problem would never be solved)
_NEAR = ((7.0, 0.0), (-7.0, 0.0), (7.0, 10.0), (-7.0, 10.0), (7.0, -10.0), (-7.0, -10.0))


def warm_tick(planner: Any, ego: Observation, n: int, near: int, *, correct: bool) -> None:
    """One dummy tick of ``n`` others (predict, and correct if asked), forgotten: the
    first ``near`` alongside the ego (:data:`_NEAR`, another row 30 m on per six), the
    rest oncoming 40 m ahead (out of its reach)."""
    others = []
    for i in range(n):
        if i < near:
            x, y = _NEAR[i % len(_NEAR)]
            pos, vel = np.array([x, y + 30.0 * (i // len(_NEAR))]), np.array([0.0, 5.0])
        else:
            pos, vel = np.array([3.0 * i - 6.0, 40.0]), np.array([0.0, -5.0])
        others.append(Observation(id=f"warm{i}", position=pos, velocity=vel))
    result = planner.predict(0.0, ego, others, deadline=time.perf_counter() + 60.0)
    if correct:
        planner.correct(0.0, ego, others, result, deadline=time.perf_counter() + 60.0)
    planner.reset()
