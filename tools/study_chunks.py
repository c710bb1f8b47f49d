"""A sampled study that keeps each finished run, so a long one on a loaded machine can be
stopped, read part way and resumed: the runs are ``pcpg study``'s own (``run_one``, the
same seeds, overrides and rows), each written to ``OUT/rows/<method>_<run>.pkl`` when it
ends; runs already there are skipped (and ``--first`` lets a second process take a
study's tail). ``--report`` writes ``runs.csv`` and ``table.md``
(``pcpg study``'s table, Wilson intervals included) of the rows there, however many.

    .venv/bin/python tools/study_chunks.py oncoming --runs 500 --seed 0 --methods pcpg \
        --workers 2 --set scenario.road_edges=true --out out/re_oncoming
    .venv/bin/python tools/study_chunks.py oncoming --methods pcpg --out out/re_oncoming --report
"""

from __future__ import annotations

import argparse
import pickle
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from pcpg_sim.cli import markdown_table
from pcpg_sim.commands import override
from pcpg_sim.core.study import StudyRow, run_one, summarize, write_csv


def rows_in(out: Path, methods: list[str]) -> list[StudyRow]:
    """The finished rows of ``methods`` under ``out``, in study order."""
    rows = []
    for m in methods:
        for path in sorted((out / "rows").glob(f"{m}_*.pkl")):
            rows.append(pickle.loads(path.read_bytes()))
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario")
    p.add_argument("--runs", type=int, default=100)
    p.add_argument("--first", type=int, default=0,
                   help="first run index (a second process can take the study's tail)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--methods", default="pg,pcpg")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--config", default=None)
    p.add_argument("--set", type=override, action="append", default=[])
    p.add_argument("--out", required=True)
    p.add_argument("--report", action="store_true", help="only write the table of the rows")
    args = p.parse_args(argv)
    methods = args.methods.split(",")
    out = Path(args.out)
    (out / "rows").mkdir(parents=True, exist_ok=True)
    if not args.report:
        over = dict(args.set)
        jobs = [(m, r) for m in methods for r in range(args.first, args.runs)
                if not (out / "rows" / f"{m}_{r:04d}.pkl").exists()]
        with ProcessPoolExecutor(max_workers=args.workers) as pool:
            futures = [pool.submit(run_one, args.scenario, args.config, m, args.seed, r, over)
                       for m, r in jobs]
            for fut in as_completed(futures):
                row = fut.result()
                path = out / "rows" / f"{row.method}_{row.run:04d}.pkl"
                tmp = path.with_suffix(".tmp")
                tmp.write_bytes(pickle.dumps(row))
                tmp.replace(path)
    rows = rows_in(out, methods)
    if rows:
        have = [m for m in methods if any(r.method == m for r in rows)]
        write_csv(rows, out / "runs.csv")
        table = markdown_table(summarize(rows, have), have)
        counts = ", ".join(f"{m} {sum(r.method == m for r in rows)} runs" for m in have)
        (out / "table.md").write_text(f"{args.scenario}, seed {args.seed}: {counts}\n\n"
                                      f"{table}\n")
        print((out / "table.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
