"""Every JSON document the ``pcpg`` commands print is strict JSON (RFC 8259): no NaN or
Infinity tokens; a non-finite value (no collision: ``collision_time``; no latency
measured) is ``null``. Parsed here with a ``parse_constant`` that refuses the tokens."""

from __future__ import annotations

import json
import math
import subprocess

import numpy as np
import pytest

from pcpg_sim.jsonout import dumps, strict

from .conftest import ROOT, executable


def _refuse(token: str) -> None:
    raise ValueError(f"non-strict JSON token {token}")


def loads(text: str) -> object:
    return json.loads(text, parse_constant=_refuse)


def test_the_refusing_parser_refuses_nan():  # the check below can fail
    with pytest.raises(ValueError, match="NaN"):
        loads(json.dumps({"x": math.nan}))


def test_dumps_writes_null_for_non_finite_and_plain_numbers_for_numpy():
    doc = {"nan": math.nan, "inf": np.float64(-np.inf), "arr": np.array([1.0, np.nan]),
           "int": np.int64(3), "flag": np.bool_(False), "tuple": (0.5, math.inf)}
    assert loads(dumps(doc)) == {"nan": None, "inf": None, "arr": [1.0, None], "int": 3,
                                 "flag": False, "tuple": [0.5, None]}
    with pytest.raises(TypeError):
        strict(object())


def _run(*args: str, env: dict[str, str] | None = None, timeout: float = 300) -> object:
    out = subprocess.run([executable("pcpg"), *args], cwd=ROOT, env=env, text=True,
                         capture_output=True, timeout=timeout, check=False)
    assert out.returncode == 0, out.stderr[-2000:]
    return loads(out.stdout)


def test_pcpg_sim_json_is_strict():
    doc = _run("sim", "oncoming", "--seed", "0", "--run", "0", "--json")
    assert doc["metrics"]["collision"] is False
    assert doc["metrics"]["collision_time"] is None  # NaN in the metrics: no collision


@pytest.mark.ros
def test_pcpg_run_json_is_strict(ros_env):
    doc = _run("run", "oncoming", "--json", env=ros_env)
    assert doc["metrics"]["collision_time"] is None and doc["ticks"] > 0


@pytest.mark.ros
def test_pcpg_soak_json_is_strict(ros_env):
    # one agent, one second: figures that may be empty are null, not NaN
    doc = _run("soak", "--agents", "1", "--rate", "5", "--duration", "1", "--warmup", "1",
               "--max-players", "1", "--json", env=ros_env)
    assert doc["ticks_sent"] >= 3
    for value in doc["latency_ms"].values():
        assert value is None or math.isfinite(value)
