"""Per-run study numbers against a recorded fixture (``pcpg study oncoming|intersection
--seed 0`` runs them the same way: ``run_one`` is the worker entry point, and a run's
numbers depend only on (seed, run)).

Every count, flag and sample (collisions, the broken-bound and reversing counts, the
sampled scenario) must be identical; every float metric must agree to ``RTOL`` relative
(``ATOL`` absolute near zero). Not bit for bit on purpose: the fixture travels between
machines, and the same code gives other last bits on another CPU (the fixture of fb02c48,
recorded on an Intel Xeon, differs on an AMD EPYC by at most 4e-11 relative: numba and
OpenBLAS pick FMA and vector kernels per CPU). Bit-for-bit identity on one machine, under
any load and worker count, is tests/studies/test_fixed_work_under_load.py's. A
behaviour-preserving change must keep every number here; a deliberate behaviour change
re-records the fixture, in its own commit that says why:

    .venv/bin/python tests/studies/test_study_golden.py --regenerate
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import pytest

from pcpg_sim.core.study import TIMING_COLUMNS, run_one

FIXTURE = Path(__file__).with_name("study_golden.json")
SEED = 0
#: a few runs of each scenario, spread over the 100-run study (includes pg collisions)
RUNS = {"oncoming": (0, 3, 17, 42, 77), "intersection": (0, 5, 21, 28, 63)}
METHODS = ("pg", "pg-known", "pcpg", "pcpg-nominal", "pcca-clipped")
#: Float agreement across machines: 1e-8 relative is 250x the largest CPU difference seen
#: (4e-11) and far below any behaviour change (a changed decision moves a metric by >1e-4).
RTOL, ATOL = 1e-8, 1e-10


def _record(scenario: str, method: str, run: int) -> dict[str, object]:
    row = run_one(scenario, None, method, SEED, run)
    metrics = {k: v for k, v in row.metrics.items() if k not in TIMING_COLUMNS}
    return {"sample": {k: repr(float(v)) for k, v in row.sample.items()},
            "metrics": {k: repr(v) if isinstance(v, float) else v for k, v in metrics.items()}}


def _cases() -> list[tuple[str, str, int]]:
    return [(s, m, r) for s, runs in RUNS.items() for m in METHODS for r in runs]


def _same(want: object, got: object) -> bool:
    """Equal, or both floats (stored as repr strings) within RTOL/ATOL; NaN equals NaN."""
    if want == got:
        return True
    if not (isinstance(want, str) and isinstance(got, str)):
        return False
    try:
        a, b = float(want), float(got)
    except ValueError:
        return False
    return math.isclose(a, b, rel_tol=RTOL, abs_tol=ATOL) or (math.isnan(a) and math.isnan(b))


def _key(scenario: str, method: str, run: int) -> str:
    return f"{scenario}/{method}/{run}"


@pytest.mark.slow
@pytest.mark.parametrize("scenario", sorted(RUNS))
def test_study_runs_match_the_fixture(scenario: str) -> None:
    expected = json.loads(FIXTURE.read_text())
    diffs = []
    for s, m, r in _cases():
        if s != scenario:
            continue
        got = _record(s, m, r)
        want = expected[_key(s, m, r)]
        for part in ("sample", "metrics"):
            for name in sorted(set(want[part]) | set(got[part])):
                a, b = want[part].get(name), got[part].get(name)
                if not (a == b if part == "sample" else _same(a, b)):
                    diffs.append(f"{_key(s, m, r)} {part}.{name}: fixture {a}, now {b}")
    assert not diffs, "\n".join(diffs[:40])


def _regenerate() -> None:
    out = {_key(s, m, r): _record(s, m, r) for s, m, r in _cases()}
    FIXTURE.write_text(json.dumps(out, indent=1, sort_keys=True) + "\n")
    n_coll = sum(1 for v in out.values() if v["metrics"].get("collision") in (True, 1))
    print(f"wrote {FIXTURE} ({len(out)} runs, {n_coll} with a collision)")


if __name__ == "__main__":
    if sys.argv[1:] != ["--regenerate"]:
        sys.exit(__doc__)
    _regenerate()
