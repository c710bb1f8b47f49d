"""Fixtures of the node tests: the reliability tests' in-process graph factory, and a
ROS context of its own per test (for nodes built directly)."""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from rclpy.context import Context

from ..reliability.conftest import graph_factory

__all__ = ["context", "graph_factory"]


@pytest.fixture
def context() -> Iterator[Context]:
    ctx = Context()
    ctx.init(args=[])
    yield ctx
    ctx.try_shutdown()
