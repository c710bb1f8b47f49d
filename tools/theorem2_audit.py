"""Why the Theorem 2 bound breaks: every broken (prediction, step) pair of a few runs,
sorted by which premise of the theorem failed (an experiment, not product code).

Eq. 19's error of the prediction made at tick t for step tau is
``e = a*(tau) - a_hat(t)`` with ``a_hat(t) = clip(a+(t) + omega(t-1))`` and, for constant
strategies, ``e = (a*(tau) - a*(t-1)) - (a+(t) - a+(t-1))`` before the clip (a projection on
the box, which cannot move a_hat away from an a* inside it). So a broken bound
``|e| > C (tau - t + 1) dt`` has one of these causes, checked in this order:

* ``no-omega``: the ego had no a+(t-1) or a*(t-1) of the agent (its first tick, or the tick
  after one without a prediction), so omega = 0 and the theorem says nothing;
* ``k1``: the driver's action changed faster than K1: ``|a*(tau) - a*(t-1)| > K1 s dt``;
  the tool says what the driver did on those steps (its planner's fallback, a first action
  without a previous one, an action cut by the world: box or speed floor);
* ``k2``: the ego's prediction moved faster than K2: ``|a+(t) - a+(t-1)| > K2 dt``;
* ``other``: neither (would contradict the triangle inequality of the proof).

It also counts agent-ticks with a negative speed along the path (reversing) and the
broken ticks the planner's own monitor reported (``monitor_broken_ticks``), which leaves
out ``no-omega`` predictions: the corrector bounds those by the action box.

    .venv/bin/python tools/theorem2_audit.py --scenario intersection --method pcpg \\
        --seed 0 --runs 40
"""

from __future__ import annotations

import argparse
import collections
import json

import numpy as np

from pcpg_planner.core.decision import is_fresh
from pcpg_planner.core.nlp import ProblemCache
from pcpg_sim.core.study import study_scenario


def audit_run(sc, sample, method, cache):  # type: ignore[no-untyped-def]
    """Broken pairs of one run: a list of dicts (made, tau, agent, error, bound, cause)."""
    cfg = sc.planner_config
    dt, steps, bound = cfg.dt, cfg.horizon_steps, cfg.k1 + cfg.k2
    world = sc.build(sample, method, cache)
    ego = world.ego.policy
    ids = [a.id for a in world.agents]
    heading = {a.id: a.heading.copy() for a in world.agents}
    n = sc.steps
    a_hat: list[dict[str, float]] = []  # per tick, ego's corrected action of each other
    a_plus: list[dict[str, float]] = []
    had_omega: list[dict[str, bool]] = []
    actual: list[dict[str, float]] = []  # a*(t) realised by the world
    commanded: list[dict[str, float]] = []  # what each driver's planner commanded
    why: list[dict[str, str]] = []  # each driver's planner fallback ("" = none)
    reversed_ticks = 0
    for _ in range(n):
        obs = world.observations()
        mem = ego.corrector.memory  # what the corrector carried over from the last tick
        fresh = is_fresh(mem.stamp, world.time, dt)
        had_omega.append({i: bool(fresh and i in mem.velocities and i in mem.predicted)
                          for i in ids[1:]})
        dec = ego.step(world.time, obs[0], obs[1:])
        a_hat.append({i: float(dec.corrected.actions[i][0]) for i in ids[1:]})
        a_plus.append({i: float(dec.prediction.actions[i][0]) for i in ids[1:]})
        cmds, fb = {}, {}
        for k, agent in enumerate(world.agents[1:], start=1):
            view = [o for j, o in enumerate(obs) if j != k]
            d = agent.policy.step(world.time, obs[k], view)
            cmds[agent.id] = d.command
            fb[agent.id] = d.diagnostics.fallback
        v0 = {a.id: a.velocity.copy() for a in world.agents}
        world.step(dec.command, cmds)
        actual.append({a.id: float((a.velocity - v0[a.id]) @ heading[a.id]) / dt
                       for a in world.agents[1:]})
        commanded.append({i: float(cmds[i] @ heading[i]) for i in ids[1:]})
        why.append(fb)
        reversed_ticks += sum(1 for a in world.agents if float(a.velocity @ a.heading) < -1e-9)
    broken = []
    for t in range(n):
        for tau in range(t, min(t + steps, n)):
            s = tau - t + 1
            for i in ids[1:]:
                err = abs(actual[tau][i] - a_hat[t][i])
                if err <= bound * s * dt + 1e-9:
                    continue
                if not had_omega[t][i] or t == 0:
                    cause = "no-omega"
                elif abs(actual[tau][i] - actual[t - 1][i]) > cfg.k1 * s * dt + 1e-9:
                    steps_seen = range(t - 1, tau + 1)
                    if any(why[m][i] for m in steps_seen):
                        cause = "k1: driver fallback (brakes)"
                    elif any(abs(commanded[m][i] - actual[m][i]) > 1e-9 for m in steps_seen):
                        cause = "k1: action cut by the world"
                    else:
                        cause = "k1: driver's own jump"
                elif abs(a_plus[t][i] - a_plus[t - 1][i]) > cfg.k2 * dt + 1e-9:
                    cause = "k2"
                else:
                    cause = "other"
                broken.append({"made": t, "tau": tau, "agent": i, "error": err,
                               "bound": bound * s * dt, "cause": cause})
    return broken, reversed_ticks, dec.diagnostics.bound_violations


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--scenario", default="intersection")
    ap.add_argument("--method", default="pcpg")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--runs", type=int, default=40)
    ap.add_argument("--first-run", type=int, default=0)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="parameter override as in `pcpg study --set`")
    ap.add_argument("--verbose", action="store_true", help="print every broken pair")
    args = ap.parse_args()
    over = {}
    for kv in args.set:
        key, _, value = kv.partition("=")
        over[key] = json.loads(value) if value[:1] in "-0123456789[{tf" else value
    sc = study_scenario(args.scenario, overrides=over)
    cache = ProblemCache(sc.planner_config.max_iter)
    causes: collections.Counter[str] = collections.Counter()
    runs_with, pairs, rev, ticks_broken, monitor = 0, 0, 0, 0, 0
    for r in range(args.first_run, args.first_run + args.runs):
        sample = sc.sample(np.random.default_rng([args.seed, r]))
        broken, reversed_ticks, violations = audit_run(sc, sample, args.method, cache)
        rev += reversed_ticks
        monitor += violations
        runs_with += bool(broken)
        pairs += len(broken)
        ticks_broken += len({b["tau"] for b in broken})
        for b in broken:
            causes[b["cause"]] += 1
            if args.verbose:
                print(f"run {r} " + json.dumps({k: (round(v, 3) if isinstance(v, float)
                                                    else v) for k, v in b.items()}))
    print(json.dumps({"scenario": args.scenario, "method": args.method, "seed": args.seed,
                      "runs": args.runs, "first_run": args.first_run, "overrides": over,
                      "runs_with_broken_pairs": runs_with, "broken_pairs": pairs,
                      "broken_steps": ticks_broken, "causes": dict(causes.most_common()),
                      "agent_ticks_reversing": rev, "monitor_broken_ticks": monitor,
                      "C": sc.planner_config.k1 + sc.planner_config.k2}, indent=1))


if __name__ == "__main__":
    main()
