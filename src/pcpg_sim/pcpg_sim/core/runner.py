"""Run one scenario sample with one method, ROS-free."""

from __future__ import annotations

import dataclasses

import numpy as np

from pcpg_planner.core.game import FloatArray
from pcpg_planner.core.nlp import ProblemCache
from pcpg_planner.core.planner import Observation

from .scenarios import Scenario
from .world import RunMetrics, RunTrace, run_metrics, stacked

__all__ = ["noisy", "prediction_errors", "simulate"]


def noisy(obs: Observation, rng: np.random.Generator | None, pos_std: float,
          vel_std: float) -> Observation:
    """``obs`` with Gaussian noise of the given standard deviations on position/velocity."""
    if rng is None or (pos_std <= 0.0 and vel_std <= 0.0):
        return obs
    return dataclasses.replace(
        obs, position=obs.position + pos_std * rng.standard_normal(2),
        velocity=obs.velocity + vel_std * rng.standard_normal(2))


def simulate(scenario: Scenario, sample: dict[str, float], method: str,
             cache: ProblemCache | None = None,
             noise_rng: np.random.Generator | None = None) -> tuple[RunTrace, RunMetrics]:
    """Lockstep closed loop: every tick the ego decides, the others decide, all step.

    With the scenario's ``obs_noise_pos`` / ``obs_noise_vel`` above zero, what the ego
    observes of the others carries Gaussian noise drawn from ``noise_rng`` (default: a
    generator seeded with 0; studies seed it per run). The others observe
    exactly: the noise models the ego's perception.
    """
    cache = cache if cache is not None else ProblemCache(scenario.planner_config.max_iter)
    world = scenario.build(sample, method, cache)
    cfg = getattr(scenario, "config", None)
    pos_std = float(getattr(cfg, "obs_noise_pos", 0.0))
    vel_std = float(getattr(cfg, "obs_noise_vel", 0.0))
    if noise_rng is None and (pos_std > 0.0 or vel_std > 0.0):
        noise_rng = np.random.default_rng(0)
    ids = tuple(a.id for a in world.agents)
    pos = [np.stack([a.position for a in world.agents])]
    vel = [np.stack([a.velocity for a in world.agents])]
    # each car's lane direction where it is, where a lane curves (its body axis at rest)
    rest = [world.orientations()]
    cmds, decisions = [], []
    ego_policy = world.ego.policy
    assert ego_policy is not None
    # a scenario may give a run the length its sample needs (highway_merge)
    run_steps = getattr(scenario, "run_steps", None)
    for _ in range(run_steps(sample) if run_steps is not None else scenario.steps):
        obs = world.observations()
        seen = [noisy(o, noise_rng, pos_std, vel_std) for o in obs[1:]]
        decision = ego_policy.step(world.time, obs[0], seen)
        others = world.others_commands()
        world.step(decision.command, others)
        cmds.append(decision.command)
        decisions.append(decision)
        pos.append(np.stack([a.position for a in world.agents]))
        vel.append(np.stack([a.velocity for a in world.agents]))
        rest.append(world.orientations())
    trace = RunTrace(ids=ids, dt=world.dt, positions=np.stack(pos), velocities=np.stack(vel),
                     commands=np.stack(cmds), decisions=decisions,
                     sizes=np.array([[a.length, a.width] for a in world.agents]),
                     headings=np.stack([a.heading for a in world.agents]),
                     orientations=stacked(rest))
    pc = scenario.planner_config
    own = getattr(scenario, "run_metrics", None)  # a scenario that judges in its own units
    metrics = own(trace) if own is not None else run_metrics(
        trace, heading=scenario.ego_heading, desired_speed=pc.ego_desired_speed,
        safe_distance=pc.safe_distance, footprint=pc.footprint_circles > 1)
    return trace, metrics


def prediction_errors(trace: RunTrace) -> dict[str, FloatArray]:
    """Mean error between the others' predicted and actual positions, per horizon step.

    ``predicted[k-1]`` is the mean over ticks t (with t + k inside the run) and over the
    other agents of ``|p_hat_j(t + k | t) - p_j(t + k)|`` for the predictor's ``a+(t)``
    (the paper's yellow paths); ``corrected`` the same for the corrected prediction (green).
    The others are those in each prediction (matched by id), the players of that tick.
    """
    n_ticks = len(trace.decisions)
    if not n_ticks:
        return {"predicted": np.zeros(0), "corrected": np.zeros(0)}
    steps = trace.decisions[0].prediction.positions.shape[0]
    out = {}
    for name in ("predicted", "corrected"):
        err = np.zeros(steps)
        for k in range(1, steps + 1):
            vals = []
            for t, dec in enumerate(trace.decisions):
                if t + k >= trace.positions.shape[0]:
                    break
                pred = getattr(dec, "prediction" if name == "predicted" else "corrected")
                if len(pred.ids) < 2:
                    continue
                # the prediction's others by id (an ego may play with a subset of them)
                cols = [trace.ids.index(i) for i in pred.ids[1:]]
                diff = pred.positions[k - 1, 1:] - trace.positions[t + k, cols]
                vals.append(np.linalg.norm(diff, axis=-1))
            err[k - 1] = float(np.mean(np.concatenate(vals))) if vals else float("nan")
        out[name] = err
    return out
