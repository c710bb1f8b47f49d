"""How safety-conscious the ego's own cost is at the intersection (eq. 26), for any
planner parameters: on seeded sampled conflict states (tests/core/test_eq26_safety_
conscious.py), the share whose global cost minimiser is unsafe although a safe strategy
exists.

    PYTHONPATH=. .venv/bin/python tools/eq26_check.py '{"comfort_distance": 15.0}' \\
        '{"comfort_distance": 50.0}' --states 300 --seed 26 [--steps-only]

A bounded, continuous J_ij (eq. 36) cannot make eq. 26 hold exactly: J is continuous in
the action, so wherever the best trade-off between speed and distance lies just inside
d_safe, the minimiser does too; d_d only moves how often that happens. (The paper's remedy
is a barrier in J_i; the corrector of pcpg enforces the constraint instead.)
"""

from __future__ import annotations

import argparse
import dataclasses
import json

from pcpg_sim.core.loader import load_scenario
from tests.core.test_eq26_safety_conscious import eq26_failures


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("variants", nargs="+", help="JSON planner overrides, one per variant")
    ap.add_argument("--states", type=int, default=300)
    ap.add_argument("--seed", type=int, default=26)
    ap.add_argument("--steps-only", action="store_true",
                    help="judge safety at the steps only (eq. 25), not between them")
    args = ap.parse_args()
    sc = load_scenario("intersection")
    for spec in args.variants:
        cfg = dataclasses.replace(sc.planner_config, **json.loads(spec))
        conflicts, failures = eq26_failures(cfg, sc.config.lane_offset, args.states,
                                            args.seed, between=not args.steps_only)
        print(json.dumps({"variant": json.loads(spec), "conflicts": conflicts,
                          "unsafe_minimisers": len(failures),
                          "closest_m": min((c for _, c in failures), default=None)}))


if __name__ == "__main__":
    main()
