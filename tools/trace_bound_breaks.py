"""Which premise of Theorem 2 a run breaks: one sampled run of a study, with every tick
on which the ego's Theorem 2 check fails split into its two terms, and every simulated
driver's fallback command and failed potential solve.

    .venv/bin/python tools/trace_bound_breaks.py intersection --seed 100 --run 16 \\
        --set scenario.road_edges=true --set planner.footprint_circles=3

For a broken check of other ``j`` (error ``|a*(t-1) - pred|`` above ``C s dt``, the
prediction made ``s`` ticks earlier) it prints ``K1 term``, the other's own change
``|a*(t-1) - a*(made-1)| / (s dt)`` (eq. 19 asks at most K1), and ``K2 term``,
``|pred - a*(made-1)| / dt``, the prediction's change (eq. 20 asks at most K2). A failed
solve prints the best screened start's potential and each local solve's (ok, F,
iterations): the solver reports failure when no local solve ends at or below that start.
"""

from __future__ import annotations

import argparse
import math
from typing import Any

import numpy as np

from pcpg_planner.core import safety, solver
from pcpg_planner.core.nlp import ProblemCache
from pcpg_sim.commands import override
from pcpg_sim.core import world
from pcpg_sim.core.runner import simulate
from pcpg_sim.core.study import study_scenario


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("scenario")
    p.add_argument("--seed", type=int, default=100)
    p.add_argument("--run", type=int, default=0)
    p.add_argument("--method", default="pcpg")
    p.add_argument("--set", type=override, action="append", default=[])
    args = p.parse_args(argv)
    seen: dict[int, dict[str, Any]] = {}  # the ego monitor's a*(t-1), by tick
    check, record = safety.BoundMonitor.check, solver.PotentialSolver.solve
    local = solver.PotentialSolver._local
    solves: list[tuple[bool, float, int]] = []
    now = {"t": 0.0, "agent": ""}

    def traced_check(self: safety.BoundMonitor, tick: int, actual: dict[str, Any]) -> bool:
        if "ego" in actual:  # a simulated driver's monitor (it checks the ego too)
            return check(self, tick, actual)
        seen[tick] = {k: np.asarray(v, float) for k, v in actual.items()}
        for made, preds in self._history:
            s = tick - made
            prev = seen.get(made)
            for aid, act in actual.items():
                if not 1 <= s <= self.steps or aid not in preds or prev is None \
                        or aid not in prev or preds[aid].shape != np.shape(act):
                    continue
                err = float(np.linalg.norm(act - preds[aid]))
                if err > self.bound * s * self.dt + 1e-9:
                    k1 = float(np.linalg.norm(act - prev[aid])) / (s * self.dt)
                    k2 = float(np.linalg.norm(preds[aid] - prev[aid])) / self.dt
                    print(f"tick {tick}: {aid} s={s} error {err:.3f} > C s dt "
                          f"{self.bound * s * self.dt:.3f}; K1 term {k1:.2f}, K2 term "
                          f"{k2:.2f} m/s^3; a* {np.round(act, 3)}, a*(made-1) "
                          f"{np.round(prev[aid], 3)}, prediction {np.round(preds[aid], 3)}")
        return check(self, tick, actual)

    def traced_local(self: Any, prob: Any, game: Any, x0: Any, pv: Any) -> Any:
        out = local(self, prob, game, x0, pv)
        solves.append((bool(out[2]), float(game.potential(game.clip(out[0]))[0]), int(out[3])))
        return out

    def traced_solve(self: Any, game: Any, warm_start: Any = None,
                     deadline: float | None = None) -> Any:
        solves.clear()
        res = record(self, game, warm_start, deadline=deadline)
        if not res.success:
            print(f"t={now['t']:.1f} {now['agent'] or 'ego'}: failed solve (curved "
                  f"{game.curved}, {game.n_agents} agents): best screened start F "
                  f"{res.value:.1f}, local solves (ok, F, iterations) "
                  f"{[(a, round(b, 1), c) for a, b, c in solves]}")
        return res

    def traced_others(self: world.World) -> dict[str, Any]:
        obs = self.observations()
        cmds = {}
        for i, agent in enumerate(self.agents[1:], start=1):
            if agent.policy is None:
                cmds[agent.id] = np.zeros(2)
                continue
            now["t"], now["agent"] = self.time, agent.id
            dec = agent.policy.step(self.time, obs[i], [o for j, o in enumerate(obs) if j != i])
            now["agent"] = ""
            cmds[agent.id] = dec.command
            if dec.diagnostics.fallback:
                print(f"t={self.time:.1f} {agent.id}: fallback command {np.round(dec.command, 2)}"
                      f" ({dec.diagnostics.fallback})")
        return cmds

    safety.BoundMonitor.check = traced_check  # type: ignore[method-assign]
    solver.PotentialSolver.solve = traced_solve  # type: ignore[method-assign]
    solver.PotentialSolver._local = traced_local  # type: ignore[method-assign,assignment]
    world.World.others_commands = traced_others  # type: ignore[method-assign]
    scenario = study_scenario(args.scenario, None, dict(args.set))
    sample = scenario.sample(np.random.default_rng([args.seed, args.run]))
    trace, metrics = simulate(scenario, sample, args.method,
                              ProblemCache(scenario.planner_config.max_iter),
                              noise_rng=np.random.default_rng([args.seed, args.run, 1]))
    acc = np.diff(trace.velocities, axis=0) / trace.dt
    jerk = np.linalg.norm(np.diff(acc, axis=0), axis=2) / trace.dt
    print(f"broken Theorem 2 ticks {metrics.bound_violations}/{metrics.bound_ticks}, "
          f"ticks without a safe strategy {metrics.unsafe_ticks}; largest change of each "
          "car's world acceleration (m/s^3): "
          + ", ".join(f"{i} {j:.2f}" for i, j in zip(trace.ids, jerk.max(axis=0))))
    return 0 if math.isfinite(metrics.empirical_c) else 1


if __name__ == "__main__":
    raise SystemExit(main())
