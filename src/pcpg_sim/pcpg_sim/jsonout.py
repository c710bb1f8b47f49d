"""Strict JSON for everything the ``pcpg`` commands print or write.

Python's ``json`` writes ``NaN`` and ``Infinity`` for non-finite floats, which is not
JSON (RFC 8259): strict parsers (``jq``, JavaScript, ``json.loads`` with a
``parse_constant`` that refuses them) fail on it. The metrics have such values on purpose
(no collision: ``collision_time`` NaN; no other agent: ``min_distance`` inf), so every
document goes through :func:`strict` first: non-finite floats become ``null``, numpy
scalars and arrays become plain numbers and lists, and ``allow_nan=False`` makes any
value that slipped through an error instead of invalid output.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Mapping
from pathlib import PurePath
from typing import Any

import numpy as np

__all__ = ["dumps", "strict"]


def strict(value: Any) -> Any:
    """``value`` with every non-finite float as None and numpy values as Python ones."""
    if isinstance(value, bool | np.bool_):
        return bool(value)
    if isinstance(value, int | np.integer):
        return int(value)
    if isinstance(value, float | np.floating):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, str):
        return value
    if isinstance(value, Mapping):
        return {str(k): strict(v) for k, v in value.items()}
    if isinstance(value, list | tuple | set | frozenset | np.ndarray):
        return [strict(v) for v in value]
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return strict(dataclasses.asdict(value))
    if isinstance(value, PurePath):
        return str(value)
    if value is None:
        return None
    raise TypeError(f"Object of type {type(value).__name__} is not JSON serializable")


def dumps(value: Any, **kwargs: Any) -> str:
    """``json.dumps`` of :func:`strict` ``(value)``; never writes NaN or Infinity."""
    return json.dumps(strict(value), allow_nan=False, **kwargs)
