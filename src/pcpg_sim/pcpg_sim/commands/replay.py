"""``pcpg replay BAG``: replay a bag's inputs through fresh planner nodes and diff.

  pcpg replay BAG [--nodes predictor,corrector] [--tolerance PATTERN=VALUE ...]
                  [--out DIR] [--update] [--closed-loop] [--params FILE]
  pcpg replay --regenerate-golden [--only NAME,...]     re-record bags/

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
