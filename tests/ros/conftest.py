"""Fixtures of the ROS graph tests: the venv's executables, one isolated domain per worker,
and waits on conditions (never fixed sleeps)."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import time
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from types import ModuleType

import pytest

with warnings.catch_warnings():  # lark's DeprecationWarning, once, outside any test
    warnings.simplefilter("ignore", DeprecationWarning)
    import rosidl_generator_py  # noqa: F401

# the per-worker ROS_DOMAIN_ID is assigned in tests/conftest.py

ROOT = Path(__file__).resolve().parents[2]
CONFIG = ROOT / "config" / "oncoming.yaml"

#: "No period skipped" in the rate-trigger tests: the longest gap between decisions, in
#: periods, stays under two. A decision the timer runs late (a core taken by other work)
#: leaves a gap of one period plus its delay, and the next one comes on time; a skipped
#: period leaves two. 1.8 tolerates a 0.4 s delay at 2 Hz (1.5 did not: 0.755 s beside
#: two busy processes and a helper's benchmark, 03:35 UTC) and still catches the skip.
SKIP_GAP = 1.8
BIN = Path(sys.executable).parent


def load_tool(name: str) -> ModuleType:
    """The script ``tools/<name>.py`` imported as a module (tools/ is not a package)."""
    spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def executable(name: str) -> str:
    path = BIN / name
    if not path.exists():
        pytest.fail(f"{path} is not installed (make venv installs it)")
    return str(path)


@pytest.fixture
def ros_env() -> dict[str, str]:
    """The environment of a child process: this worker's own ROS domain, localhost only.

    The tests of one worker run one after another, each stopping its processes, so a
    test's processes see only each other."""
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["PYTHONWARNINGS"] = "ignore::DeprecationWarning"
    env["PYTHONUNBUFFERED"] = "1"
    return env


def wait_for(condition: Callable[[], bool], timeout: float, what: str,
             poll: float = 0.02) -> None:
    """Wait until ``condition()`` holds, failing after ``timeout`` seconds."""
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end:
            pytest.fail(f"timed out after {timeout} s waiting for {what}")
        time.sleep(poll)


@pytest.fixture
def processes() -> Iterator[list[subprocess.Popen]]:
    """Children started by a test; any still running at the end are stopped."""
    started: list[subprocess.Popen] = []
    yield started
    for proc in started:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
