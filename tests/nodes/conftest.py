"""Fixtures of the node tests: the reliability tests' in-process graph factory."""

from __future__ import annotations

from ..reliability.conftest import graph_factory

__all__ = ["graph_factory"]
