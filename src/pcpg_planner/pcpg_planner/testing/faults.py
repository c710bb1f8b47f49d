"""Test-only fault injection: which of a planner's solves fail on purpose.

A node reads its ``fault_injection`` parameter once at start and, when it is not empty,
installs a :class:`FaultPlan` as its stage's ``inject`` hook
(:attr:`pcpg_planner.core.predictor.Predictor.inject`, the corrector's alike). The
reliability tests use it to make a solve raise, not converge or overrun at a chosen tick.
"""

from __future__ import annotations

from pcpg_planner.core.errors import ConfigError

__all__ = ["FAULTS", "FaultPlan"]

FAULTS = ("exception", "nonconvergence", "overrun")
"""Faults the test-only ``fault_injection`` parameter can inject into a node's solves."""


class FaultPlan:
    """Which of a node's solves fail on purpose, by the solve's index.

    Parsed from comma-separated ``fault@index`` items (``"exception@3,overrun@5"``),
    where index counts this node's calls of ``Predictor.predict`` (predictor node) or
    ``Corrector.correct`` (corrector node) from 0. Called by the stage once per solve
    with its name; returns the fault of that solve (None: none). Empty spec: no faults.
    """

    def __init__(self, spec: str, *, key: str = "fault_injection") -> None:
        self.faults: dict[int, str] = {}
        self.calls = 0
        for item in filter(None, (x.strip() for x in spec.split(","))):
            kind, _, index = item.partition("@")
            if kind not in FAULTS or not index.isdigit():
                raise ConfigError(
                    f"'{key}' = {spec!r} is not allowed: item {item!r} must be fault@index "
                    f"with fault one of {', '.join(FAULTS)} and index a whole number >= 0.")
            self.faults[int(index)] = kind

    def __call__(self, stage: str) -> str | None:
        fault = self.faults.get(self.calls)
        self.calls += 1
        return fault
