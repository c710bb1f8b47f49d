"""Lockstep's wall-clock watchdogs, shared by ``pcpg run``, the sim node and ``run_ros``.

In a lockstep run the world waits for each tick's command. Three wall-clock watchdogs can
still change a run: the sim steps a tick unanswered for ``timeout`` with the last command,
the corrector brakes a tick whose prediction is ``prediction_timeout`` late, and a tick
without its ego after ``ego_timeout``. So in the project's own lockstep runs they are
liveness checks only (a dead node), set far above any decision on a loaded machine: the
first tick of a run took over 2 s (the old default) at load 25 on the 2-core machine. The
planners' two are a half and a quarter of the sim's, the order the nodes' own defaults
keep (ego < prediction < sim), so a dead predictor is still braked before the sim holds.
"""

from __future__ import annotations

__all__ = ["LOCKSTEP_TIMEOUT", "lockstep_watchdogs"]

#: The sim's lockstep wait for a tick's command [s] in the project's own runs.
LOCKSTEP_TIMEOUT = 30.0


def lockstep_watchdogs(timeout: float) -> dict[str, float]:
    """The planner nodes' lockstep watchdog parameters [s] for a sim ``timeout`` [s]."""
    return {"prediction_timeout": min(60.0, timeout / 2), "ego_timeout": min(60.0, timeout / 4)}
