"""Shared test set-up: an isolated ROS domain per pytest-xdist worker, localhost only."""

from __future__ import annotations

import os

_worker = os.environ.get("PYTEST_XDIST_WORKER", "gw0")
_index = int(_worker[2:]) if _worker.startswith("gw") and _worker[2:].isdigit() else 0
# 0..101 are valid domain ids on Linux with the default port mapping; keep clear of 0
os.environ.setdefault("ROS_DOMAIN_ID", str(40 + (os.getpid() % 7) * 8 + _index % 8))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
