"""``pcpg replay BAG``: replay a bag's inputs through fresh planner nodes and diff.

  pcpg replay BAG [--nodes predictor,corrector] [--tolerance PATTERN=VALUE ...]
                  [--out DIR] [--update] [--closed-loop] [--params FILE]
                  [--remap FROM:=TO ...] [--trigger auto|lockstep|rate] [--rate-hz HZ]
                  [--time auto|header|log]
  pcpg replay --regenerate-golden [--only NAME,...]     re-record bags/

A log of another stack: --remap its topics onto the contract's (e.g. --remap
/localization/odom:=ego/odom --remap /perception/tracks:=agents/odom). Without /clock and
with agents stamped apart from the ego it is replayed in the rate trigger: inputs fed in
log-time order, decisions at the multiples of 1/HZ s of the bag's time axis, which is the
header stamps when every input has one, else the log (receive) times; a step of the
inputs' time back or forth beyond the jump threshold is a clock jump (a note, the nodes
reset, the decisions restart at the next ego message).

Exit status: 0 match (or nothing to diff), 1 divergence, 2 unusable bag. The harness is
:mod:`pcpg_sim.replay`.
"""

from __future__ import annotations

import argparse

__all__ = ["register"]


def _run(args: argparse.Namespace) -> int:
    from ..replay import run_command

    return run_command(args)


def register(subparsers: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    from ..replay import add_arguments

    parser = subparsers.add_parser(
        "replay", help="replay a bag through fresh planner nodes and diff the outputs "
        "(exit 0 match, 1 divergence, 2 unusable bag)", description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser)
    parser.set_defaults(func=_run)
