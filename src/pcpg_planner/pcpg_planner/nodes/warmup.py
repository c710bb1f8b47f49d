"""The nodes' start-up warm-up: every solver problem of the capped game sizes built and
solved once before the first tick, so no tick pays a build and memory stops growing.

ROS-free: it drives a :class:`~pcpg_planner.core.predictor.Predictor` or a
:class:`~pcpg_planner.core.correction.Corrector` (the stage a node runs) through dummy
scenes, on copies that share the stage's problem cache, so the stage itself keeps no
trace of them (no memory, no lanes, no counted solve).
"""

from __future__ import annotations

import time
from collections.abc import Iterable

import numpy as np

from pcpg_planner.core.correction import Corrector
from pcpg_planner.core.decision import Observation
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.predictor import Predictor

__all__ = ["kernel_note", "warm_kernel", "warm_sizes", "warm_tick", "warm_up"]

Stage = Predictor | Corrector


def warm_up(stage: Stage, max_others: int) -> None:
    """Build the solver problems of every game size up to ``max_others`` + 1 players now
    (a node with a player cap knows them all), so no tick pays a build later and memory
    stops growing after start. Nothing to do without a cap.

    Each size gets dummy ticks through every solver path a tick of the stage can take
    (``SolverOptions.for_solver_path``): SQP (for the predictor its potential solves by
    SQP first, the path a failed Newton solve takes), then every local solve by IPOPT
    (the path taken when SQP fails), and for the predictor every potential local solve
    by the projected Newton method (its operating path). Their first use pages in code
    and sizes the heap once (IPOPT and MUMPS, LAPACK's ``eigh``); left to the first SQP
    failure, that shows as RSS steps of several MB minutes into a run
    (docs/reliability.md, "Memory"; ``tools/rss_probe.py``). The corrector's ticks run
    once per count of others alongside the ego (0..n), so each of its constraint-subset
    problems is solved, not only built (a problem's first solve allocates its
    workspace); their ``a+`` comes from a scratch predictor with a problem cache of its
    own, dropped afterwards, so the corrector's cache holds only its own problems. The
    answers are dropped, so no decision depends on them."""
    if max_others <= 0:
        return
    warm_sizes(stage, range(max_others + 1))


def warm_sizes(stage: Stage, counts: Iterable[int]) -> None:
    """:func:`warm_up`'s dummy ticks for the games of each count of others in
    ``counts`` alone (every solver path, and for a corrector every count of near
    others): what a caller that knows its game sizes runs before timing or serving
    them, e.g. ``pcpg bench`` for the size it times."""
    ego = Observation(id="ego", position=np.zeros(2), velocity=np.array([0.0, 5.0]))
    correct = isinstance(stage, Corrector)
    scratch = ProblemCache(stage.config.max_iter, stage.options) if correct else None
    sizes = list(counts)
    for path in ("sqp", "ipopt") if correct else ("sqp", "ipopt", "newton"):
        options = stage.options.for_solver_path(path)
        forced = _copy(stage, options)
        source = None if scratch is None else Predictor(
            stage.config, model=stage.model, cache=scratch, options=options,
            others_model=stage.beliefs.others_model)
        for n in sizes:
            # the corrector solves the safe problem with the constraints of the `near`
            # others only when the rest cannot reach the ego (one problem per subset
            # size): one tick per count of near others builds and solves each; the
            # predictor's problem depends on n alone
            for near in range(n + 1) if correct else (0,):
                warm_tick(forced, ego, n, near, source=source)


def warm_kernel(options: SolverOptions) -> float | None:
    """Compile the decision kernel (or load it from its on-disk cache) when ``options``
    choose it, so the first tick does not; the seconds it took, None on the reference
    path. Raises :class:`~pcpg_planner.core.kernel.KernelUnavailableError` when numba is
    missing (the node refuses to start, naming the reference path)."""
    if options.path != "kernel":
        return None
    from pcpg_planner.core.kernel import warm_up as compile_kernel

    return compile_kernel()


def kernel_note(seconds: float | None) -> str:
    """The start-up log's words on the kernel's warm-up (empty on the reference path)."""
    if seconds is None:
        return ""
    return f" (kernel compiled or loaded from its cache in {seconds:.1f} s)"


def _copy(stage: Stage, options: SolverOptions) -> Stage:
    """A stage like ``stage`` (config, method, model, own cost, problem cache, constants)
    with ``options``, fresh beliefs and memory, and no fault hook."""
    common = {"model": stage.model, "self_cost": stage.beliefs.self_cost,
              "cache": stage.cache, "options": options, "constants": stage.constants,
              "others_model": stage.beliefs.others_model}
    if isinstance(stage, Predictor):
        return Predictor(stage.config, stage.method, self_rate_limit=stage.self_rate_limit,
                         **common)
    return Corrector(stage.config, stage.method, **common)


#: Where the warm-up's "near" others drive: alongside the ego, 9 m to its side, at its
#: speed, so the ego's reach touches their reachable sets and their constraints are kept,
#: while safe answers exist. A warm tick is a first tick: the others have no observed
#: deviation yet and are bounded by the action box alone, so their sets are wider than in
#: operation; at 7 m no safe answer exists with two of them on the grid and the
#: constrained problems would never be solved (tests/reliability/test_warm_up_memory.py)
_NEAR = ((9.0, 0.0), (-9.0, 0.0), (9.0, 10.0), (-9.0, 10.0), (9.0, -10.0), (-9.0, -10.0))


def warm_tick(stage: Stage, ego: Observation, n: int, near: int, *,
              source: Predictor | None = None) -> None:
    """One dummy tick of ``n`` others through ``stage``, then forgotten (its memory and
    beliefs reset): the first ``near`` alongside the ego (:data:`_NEAR`, another row 30 m
    on per six), the rest oncoming 40 m ahead (out of its reach). A corrector is given
    the ``a+`` of ``source``'s predict on the same scene (required for a corrector)."""
    others = []
    for i in range(n):
        if i < near:
            x, y = _NEAR[i % len(_NEAR)]
            pos, vel = np.array([x, y + 30.0 * (i // len(_NEAR))]), np.array([0.0, 5.0])
        else:
            pos, vel = np.array([3.0 * i - 6.0, 40.0]), np.array([0.0, -5.0])
        others.append(Observation(id=f"warm{i}", position=pos, velocity=vel))
    deadline = time.perf_counter() + 60.0
    if isinstance(stage, Predictor):
        stage.predict(0.0, ego, others, deadline=deadline)
    else:
        if source is None:
            raise ValueError("A corrector's warm tick needs a source predictor for its a+.")
        predicted = source.predict(0.0, ego, others, deadline=deadline)
        stage.correct(0.0, ego, others, predicted, deadline=deadline)
        source.reset()
        source.beliefs.reset()
    stage.reset()
    stage.beliefs.reset()
