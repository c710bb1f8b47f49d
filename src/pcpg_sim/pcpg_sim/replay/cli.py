"""``pcpg replay`` and ``python -m pcpg_sim.replay``: options and exit codes.

Exit codes: 0 match (or nothing to diff), 1 divergence, 2 unusable bag.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from typing import Any

from pcpg_planner.core.errors import PCPGError

from .bag import Remap
from .closed_loop import closed_loop
from .diff import parse_tolerance
from .golden import BAGS_DIR, regenerate_golden
from .open_loop import TRIGGERS, replay, update
from .timing import JUMP, TIME_SOURCES

__all__ = ["add_arguments", "main", "run_command"]


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``pcpg replay`` (shared with ``python -m pcpg_sim.replay``)."""
    parser.add_argument("bag", nargs="?", help="rosbag2 folder (or .mcap file) to replay")
    parser.add_argument("--nodes", default="predictor,corrector",
                        help="nodes to replay: predictor,corrector (default), predictor, or "
                        "corrector (fed the bag's pcpg/prediction)")
    parser.add_argument("--tolerance", action="append", default=[], metavar="PATTERN=VALUE",
                        help="per-field tolerance, PATTERN on 'topic:field' (fnmatch), VALUE "
                        "a number, 'exact' or 'ignore'; repeatable, tried before the "
                        "defaults (numbers to 1e-6, timing and iteration diagnostics ignored)")
    parser.add_argument("--out", default=None, metavar="DIR",
                        help="write the inputs, parameters and replayed outputs as a new bag")
    parser.add_argument("--update", action="store_true",
                        help="rewrite BAG with the replayed outputs, printing what changed")
    parser.add_argument("--closed-loop", action="store_true",
                        help="re-simulate from the bag's parameters and compare the trajectory "
                        "(a bags/ngsim merge episode: through the node classes, compared "
                        "with the ROS-free study's outcome)")
    parser.add_argument("--params", default=None, metavar="FILE",
                        help="replay with the planner/scenario values of this ROS parameter "
                        "file instead of the bag's (the report lists the changes)")
    parser.add_argument("--remap", action="append", default=[], metavar="FROM:=TO",
                        help="read the bag's topic FROM as the contract topic TO (ego/odom, "
                        "agents/odom, pcpg/lane_references, /clock, ...); repeatable, and "
                        "several FROMs may feed agents/odom (one topic per agent); a log of "
                        "another stack: --remap /localization/odom:=ego/odom --remap "
                        "/perception/tracks:=agents/odom")
    parser.add_argument("--trigger", choices=TRIGGERS, default="auto",
                        help="lockstep: the inputs of a tick share its stamp, answered tick "
                        "by tick (the stack's own bags); rate: asynchronous inputs fed in "
                        "log-time order, the nodes deciding every 1/RATE_HZ s on the bag's "
                        "time axis; auto (default): lockstep when the bag has /clock or "
                        "every agent odometry is stamped like an ego odometry, else rate")
    parser.add_argument("--rate-hz", type=float, default=None, metavar="HZ",
                        help="with the rate trigger: decisions at the multiples of 1/HZ s "
                        "of the bag's time, from the first ego message on (default: the "
                        "bag's run.rate_hz, else the nodes' rate_hz)")
    parser.add_argument("--time", choices=TIME_SOURCES, default="auto",
                        help="with the rate trigger, the inputs' time: their header stamps "
                        "(header), their log times, the recorder's receive times (log, the "
                        "header stamps are set to them), or auto (default): header stamps "
                        "when every input has one, else log times. A step back or forth of "
                        f"more than {JUMP:g} s is a clock jump (a note; the decisions "
                        "restart at the next ego message)")
    parser.add_argument("--regenerate-golden", action="store_true",
                        help="re-record the golden runs of bags/ (ignores BAG)")
    parser.add_argument("--only", default=None,
                        help="with --regenerate-golden: comma-separated golden names")
    parser.add_argument("--bags", default=str(BAGS_DIR),
                        help="with --regenerate-golden: the folder (default bags/)")


def run_command(args: argparse.Namespace) -> int:
    """Run ``pcpg replay`` with parsed ``args``; return the exit status (0, 1 or 2)."""
    try:
        if args.regenerate_golden:
            regenerate_golden(args.bags, args.only.split(",") if args.only else None)
            return 0
        if not args.bag:
            print("pcpg replay: error: a BAG is needed (or --regenerate-golden)", file=sys.stderr)
            return 2
        tolerances = [parse_tolerance(t) for t in args.tolerance]
        remaps = [Remap.parse(r) for r in args.remap]
        common: dict[str, Any] = {"tolerances": tolerances, "params_file": args.params}
        if args.closed_loop:
            if args.update:
                print("pcpg replay: error: --update rewrites open-loop outputs; re-record a "
                      "closed-loop golden with --regenerate-golden", file=sys.stderr)
                return 2
            if remaps or args.trigger != "auto":
                print("pcpg replay: error: --closed-loop re-simulates a bag of the stack's "
                      "own; --remap and --trigger are for open-loop replays",
                      file=sys.stderr)
                return 2
            result = closed_loop(args.bag, out=args.out, **common)
        else:
            nodes = tuple(n.strip() for n in args.nodes.split(",") if n.strip())
            common.update(nodes=nodes, remaps=remaps, trigger=args.trigger,
                          rate_hz=args.rate_hz, time=args.time)
            if args.update:
                result = update(args.bag, **common)
            else:
                result = replay(args.bag, out=args.out, **common)
    except PCPGError as exc:
        print(f"pcpg replay: error: {exc}", file=sys.stderr)
        return 2
    print(result.report())
    if args.update:
        print(f"updated {args.bag}: "
              + (f"{len(result.divergences)} field(s) changed" if result.divergences
                 else "no output changed"))
        return 0
    return result.exit_code


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m pcpg_sim.replay``: the same options as ``pcpg replay``."""
    from . import __doc__ as doc

    parser = argparse.ArgumentParser(prog="python -m pcpg_sim.replay", description=doc,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    return run_command(parser.parse_args(argv))

