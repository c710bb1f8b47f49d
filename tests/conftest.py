"""Shared test set-up: an isolated ROS domain per pytest-xdist worker, localhost only.

The xdist controller imports this file first and its workers inherit its environment, so
the domain is *assigned* (never ``setdefault``) from the session (the controller's pid,
which is a worker's parent) plus the worker index: workers of one session differ, and two
sessions on one machine most likely do too. Twelve session slots of eight domains cover
domains 2-97 (all within ROS's portable 0-101); ``PCPG_TEST_SLOT`` (0-11) pins the slot,
so several checkouts testing on one machine at once can be kept apart for certain.
"""

from __future__ import annotations

import os


def worker_domain() -> int:
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")
    index = int(worker[2:]) if worker.startswith("gw") and worker[2:].isdigit() else -1
    session = os.getppid() if index >= 0 else os.getpid()
    pinned = os.environ.get("PCPG_TEST_SLOT", "")
    slot = int(pinned) % 12 if pinned.isdigit() else session % 12
    return 2 + slot * 8 + (index + 1) % 8


os.environ["ROS_DOMAIN_ID"] = str(worker_domain())
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

# No property test may depend on how fast the machine is: hypothesis's per-example
# deadline (200 ms by default) fails examples on a loaded machine, so it is off.
from hypothesis import settings  # noqa: E402

settings.register_profile("pcpg", deadline=None)
settings.load_profile("pcpg")
