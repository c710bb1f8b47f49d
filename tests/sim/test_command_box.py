"""The ego command is a box, not a disc: each component within +-accel_max (the paper's
action set, clipped per component), so its norm reaches sqrt(2) * accel_max; the nodes'
``--help`` says so."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pcpg_sim.core.runner import simulate
from pcpg_sim.core.study import study_scenario


@pytest.mark.parametrize(("method", "run", "norm"), [
    ("pcca-clipped", 2, 4.1847),  # (2.92, 3): nearly a corner of the box (d_d 16 m)
    ("pcpg", 7, 3.1309),  # (-3, -0.90): beyond a 3 m/s^2 disc (reach_set jerk, d_d 16 m)
])
def test_commands_stay_in_the_box_and_their_norm_leaves_the_disc(method, run, norm):
    sc = study_scenario("oncoming")
    amax = sc.planner_config.accel_max
    trace, _ = simulate(sc, sc.sample(np.random.default_rng([0, run])), method,
                        noise_rng=np.random.default_rng([0, run, 1]))
    assert float(np.abs(trace.commands).max()) <= amax + 1e-9
    assert float(np.linalg.norm(trace.commands, axis=1).max()) == pytest.approx(norm, abs=1e-3)


@pytest.mark.parametrize("exe", ["pcpg-corrector", "pcpg-predictor"])
def test_help_states_the_box(exe):
    out = subprocess.run([str(Path(sys.executable).parent / exe), "--help"],
                         capture_output=True, text=True, timeout=60, check=True).stdout
    flat = " ".join(out.split())
    assert "sqrt(2) * accel_max (4.24 m/s^2" in flat, out
    if exe == "pcpg-corrector":
        assert "The command is a box, not a disc" in flat
