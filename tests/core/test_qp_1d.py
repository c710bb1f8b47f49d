"""Regression: CasADi 3.8.2's qrqp aborted the process ("free(): invalid next size") on
the ego's 1-D best response in the intersection's best-response dynamics (pcpg-br, seed 0,
run 48, parameters below). 1-D problems now use DAQP (``nlp.DENSE_1D_QPSOL``); the solve runs
in a child process so that a heap corruption fails this test instead of killing pytest."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np

#: the problem's parameter vector: 5 path agents' rows, (dt, d_d^2, delta), joint action
P = [
    2.5, -15.311488457268714, 0.0, 4.310105042357993,
    0.0, 1.0, 2.5, -30.0,
    5.0, 1.0, 0.0, 0.1,
    1.0, 0.05, -4.256383322559883, -2.5,
    8.552576531153512, 0.0, 1.0, 0.0,
    -25.0, -2.5, 5.0, 1.0,
    0.0, 0.1, 1.0, 0.05,
    19.758440655914928, 2.5, -5.145366961991543, 0.0,
    -1.0, 0.0, 35.0, 2.5,
    5.0, 1.0, 0.0, 0.1,
    1.0, 0.05, -2.5, 5.121594528832484,
    0.0, -11.43648972424664, 0.0, -1.0,
    -2.5, 30.0, 5.0, 1.0,
    0.0, 0.1, 1.0, 0.05,
    -18.090944649842736, -2.5, 7.414587514731709, 0.0,
    1.0, 0.0, -37.0, -2.5,
    5.0, 1.0, 0.0, 0.1,
    1.0, 0.05, 0.5, 225.0,
    1.0, 0.002588155219982888, -1.2481076050647513, -0.12719849707454473,
    -2.5820348505103867, -1.2491556067600513,
]

CHILD = textwrap.dedent("""
    import json, sys
    import numpy as np
    from pcpg_planner.core import nlp
    from pcpg_planner.core.game import Model
    p = np.array(json.loads(sys.stdin.read()))
    prob = nlp.best_response_problem([Model.PATH] * 5, 6, 0, 40)
    x, f, ok, it, fb = prob.solve(np.zeros(1), p, np.array([-3.0]), np.array([3.0]))
    grid = np.linspace(-3.0, 3.0, 6001)
    vals = [float(prob.objective(g, p)) for g in grid]
    print(json.dumps({"x": float(x[0]), "f": f, "ok": ok, "grid_f": min(vals)}))
""")


def test_one_variable_best_response_solves_without_aborting():
    import json

    out = subprocess.run([sys.executable, "-c", CHILD], input=json.dumps(P), text=True, check=False,
                         capture_output=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    res = json.loads(out.stdout.strip().splitlines()[-1])
    assert res["ok"]
    # the answer is the global minimum of the 1-D cost on [-3, 3] (fine grid, 1 mm/s^2)
    assert res["f"] <= res["grid_f"] + 1e-6 * max(1.0, abs(res["grid_f"]))
    assert np.isfinite(res["x"]) and -3.0 <= res["x"] <= 3.0
