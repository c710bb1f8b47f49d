"""Test-only helpers that the nodes can install but that production never needs."""

from .faults import FAULTS, FaultPlan

__all__ = ["FAULTS", "FaultPlan"]
