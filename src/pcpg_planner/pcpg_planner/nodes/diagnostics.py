"""The figures each planner node publishes on ``diagnostics``, and how they read back.

ROS-free: values are built from the core's results and read back into the core's
:class:`~pcpg_planner.core.planner.Diagnostics` (the sim loop and the replay do that).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from pcpg_planner.core.planner import Decision, Diagnostics, PredictorResult

__all__ = [
    "CORRECTOR_STATUS",
    "PREDICTOR_STATUS",
    "corrector_values",
    "decision_diagnostics",
    "drop_note",
    "predictor_values",
    "with_drops",
]

PREDICTOR_STATUS = "pcpg_predictor"
"""DiagnosticStatus name of the predictor's figures."""
CORRECTOR_STATUS = "pcpg_corrector"
"""DiagnosticStatus name of the corrector's figures."""


def _drops(counts: Mapping[str, int]) -> dict[str, object]:
    return {"dropped_inputs": sum(counts.values()),
            **{f"dropped.{k}": v for k, v in counts.items()}}


def drop_note(counts: Mapping[str, int], before: Mapping[str, int]) -> str:
    """Text naming the inputs dropped since ``before`` (empty if none), e.g.
    ``"dropped input: non_finite x2 (total 5)"``."""
    new = {k: v - before.get(k, 0) for k, v in counts.items() if v > before.get(k, 0)}
    if not new:
        return ""
    what = ", ".join(f"{k} x{v}" for k, v in sorted(new.items()))
    return f"dropped input: {what} (total {sum(counts.values())})"


def with_drops(level: str, text: str, note: str) -> tuple[str, str]:
    """(level, message) of a tick that also dropped inputs: at least WARN, reason named."""
    if not note:
        return level, text
    return ("WARN" if level == "OK" else level), f"{text}; {note}"


def predictor_values(result: PredictorResult, drops: Mapping[str, int]) -> tuple[str, str, dict]:
    """(level, message, values) of one predictor tick."""
    s = result.solve
    values: dict[str, object] = {
        "solve_time_s": result.time, "players": 0 if result.prediction is None
        else len(result.prediction.ids), "iterations": s.iterations if s else 0,
        "local_solves": s.local_solves if s else 0, "potential": s.value if s else math.nan,
        "converged": bool(s and s.success), "budget_exceeded": bool(s and s.budget_exceeded),
        "solver_fallback": bool(s and s.fallback_used), "fallback": result.fallback,
        **_drops(drops)}
    if result.fallback:
        return "ERROR", result.fallback, values
    if s is not None and (not s.success or s.budget_exceeded):
        return "WARN", "not converged" if not s.success else "time budget spent", values
    return "OK", "a+ found", values


def corrector_values(decision: Decision, drops: Mapping[str, int],
                     skipped: int) -> tuple[str, str, dict]:
    """(level, message, values) of one corrector tick."""
    d = decision.diagnostics
    values: dict[str, object] = {
        "corrector_time_s": d.corrector_time, "players": d.players,
        "iterations": d.iterations, "omega_norm": d.omega_norm, "safe": d.safe,
        "margin_m": d.margin, "fallback": d.fallback, "bound_held": d.bound_held,
        "bound_violations": d.bound_violations, "bound_ticks": d.bound_ticks,
        "empirical_c": d.empirical_c, "solver_fallback": d.solver_fallback,
        "skipped_ticks": skipped, **_drops(drops)}
    if d.fallback:
        return "ERROR", d.fallback, values
    if not d.safe:
        return "WARN", "no safe strategy: minimum-loss command", values
    if not d.bound_held:
        return "WARN", "Theorem 2 bound broken", values
    return "OK", "command sent", values


def decision_diagnostics(pred: Mapping[str, str], corr: Mapping[str, str]) -> Diagnostics:
    """The core's Diagnostics of one tick from the two nodes' status values (text)."""

    def num(table: Mapping[str, str], key: str, default: float = 0.0) -> float:
        return float(table[key]) if key in table else default

    def flag(table: Mapping[str, str], key: str, default: bool) -> bool:
        return table[key] == "true" if key in table else default

    return Diagnostics(
        predictor_time=num(pred, "solve_time_s"), corrector_time=num(corr, "corrector_time_s"),
        iterations=int(num(pred, "iterations") + num(corr, "iterations")),
        local_solves=int(num(pred, "local_solves")),
        potential=num(pred, "potential", math.nan), converged=flag(pred, "converged", False),
        players=int(num(corr, "players", num(pred, "players"))),
        omega_norm=num(corr, "omega_norm"), safe=flag(corr, "safe", True),
        margin=num(corr, "margin_m", math.inf),
        fallback=corr.get("fallback", "") or pred.get("fallback", ""),
        solver_fallback=flag(pred, "solver_fallback", False)
        or flag(corr, "solver_fallback", False),
        budget_exceeded=flag(pred, "budget_exceeded", False),
        bound_held=flag(corr, "bound_held", True),
        bound_violations=int(num(corr, "bound_violations")),
        bound_ticks=int(num(corr, "bound_ticks")), empirical_c=num(corr, "empirical_c"))
