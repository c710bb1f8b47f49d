"""``pcpg import-commonroad XML... --out bags/ngsim/``: one episode bag per merger."""

from __future__ import annotations

import argparse
from pathlib import Path

from .. import jsonout

__all__ = ["register"]


def cmd_import(args: argparse.Namespace) -> int:
    from ..importer import import_files

    missing = [p for p in args.xml if not Path(p).is_file()]
    if missing:
        print(f"error: no such CommonRoad file: {missing[0]}")
        return 2
    done = import_files(args.xml, args.out)
    rows = []
    for merger, path in done:
        size = sum(f.stat().st_size for f in path.iterdir())
        rows.append({"id": merger.episode_id, "source": Path(merger.source).name,
                     "merger": merger.id, "steps": merger.last - merger.first + 1,
                     "merge_step": merger.merge_step - merger.first,
                     "starts_in": merger.start_role, "into_lanelet": merger.into,
                     "bytes": size, "path": str(path)})
    if args.json:
        print(jsonout.dumps({"episodes": rows}, indent=2))
    else:
        for r in rows:
            print(f"{r['id']}: merger {r['merger']} from {r['starts_in']}, "
                  f"{r['steps']} steps, merges at step {r['merge_step']} into lanelet "
                  f"{r['into_lanelet']}; {r['bytes'] / 1024:.0f} KiB -> {r['path']}")
    return 0


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = subparsers.add_parser(
        "import-commonroad",
        help="CommonRoad NGSIM XML -> one rosbag2 MCAP per merge episode")
    p.add_argument("xml", nargs="+", help="CommonRoad scenario files")
    p.add_argument("--out", default="bags/ngsim", help="output folder (default bags/ngsim)")
    p.add_argument("--json", action="store_true", help="print the episodes as JSON")
    p.set_defaults(func=cmd_import)
