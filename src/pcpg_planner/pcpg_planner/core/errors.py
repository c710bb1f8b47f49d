"""The core's one exception family."""

from __future__ import annotations

__all__ = ["ConfigError", "PCPGError", "SolverError"]


class PCPGError(Exception):
    """Base class of every error the PCPG core raises on purpose."""


class ConfigError(PCPGError, ValueError):
    """A parameter value or parameter file was refused; the message names key and range."""


class SolverError(PCPGError, RuntimeError):
    """A solve could not produce any answer at all (the planner catches it and falls back)."""
