"""The kernel path's slim set-up around its compiled calls (core/kernel/glue.py and
core/kernel/stage.py) against the generic flow it replaces: the same decisions bit for
bit (commands, actions, potentials, margins, counts, the Theorem 2 monitor's figures,
both predictions) on closed-loop ticks of planar, path and mixed games, with and without
the reachable sets, a rate-limited decision maker, the corrector's hand-off on, and the
'jerk' sets (which the slim set-up leaves to the generic flow)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from pcpg_planner.core import paths
from pcpg_planner.core.game import Game, Model
from pcpg_planner.core.kernel import glue, stage
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.planner import PCPGPlanner
from pcpg_sim import bench

from .test_kernel import random_game


def _bits(x: object) -> np.ndarray:
    return np.asarray(x, dtype=float).reshape(-1).view(np.uint64)


def _run(n: int, model: Model, ticks: int, *, method: str = "pcpg",
         others_model: Model | None = None, rate: float | None = None,
         options: SolverOptions | None = None, reach_set: str = "ball") -> list:
    cfg = dataclasses.replace(bench.bench_config(), reach_set=reach_set)
    planner = PCPGPlanner(cfg, method=method, model=model, others_model=others_model,
                          self_rate_limit=rate,
                          options=options or SolverOptions(path="kernel"))
    rng = np.random.default_rng([11, n, 0 if model is Model.PLANAR else 1])
    scene_model = others_model or model
    out, tick, agents = [], 10, []
    for _ in range(ticks):
        if tick >= 10:
            agents, tick = bench.scene(rng, n, scene_model), 0
            planner.reset()
        obs = [a.observation() for a in agents]
        dec = planner.step(tick * cfg.dt, obs[0], obs[1:])
        d = dec.diagnostics
        out.append(np.concatenate([
            _bits(dec.command), _bits(dec.ego_action),
            _bits([d.potential, d.margin, d.iterations, d.local_solves, d.safe,
                   d.converged, d.bound_held, d.bound_violations, d.bound_ticks,
                   d.empirical_c, d.players, d.omega_norm, d.solver_fallback]),
            _bits(dec.prediction.positions), _bits(dec.prediction.velocities),
            _bits(dec.prediction.accelerations), _bits(dec.corrected.positions),
            _bits(dec.corrected.velocities)]))
        bench.advance(agents, dec.command, rng, scene_model, cfg.dt, cfg.accel_max)
        tick += 1
    return out


def _generic(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(paths, "kernel_glue", lambda options, config=None: None)
    monkeypatch.setattr(paths, "kernel_stage", lambda options: None)


CASES = [
    {"n": 2, "model": Model.PLANAR}, {"n": 2, "model": Model.PATH},
    {"n": 5, "model": Model.PLANAR}, {"n": 5, "model": Model.PATH},
    {"n": 4, "model": Model.PLANAR, "others_model": Model.PATH},
    {"n": 4, "model": Model.PATH, "others_model": Model.PLANAR},
    {"n": 3, "model": Model.PLANAR, "method": "pcpg-nominal"},
    {"n": 3, "model": Model.PATH, "method": "pg"},
    {"n": 3, "model": Model.PLANAR, "rate": 4.0},
    {"n": 3, "model": Model.PATH,
         "options": SolverOptions(path="kernel", kernel_reference_polish=True)},
    {"n": 3, "model": Model.PLANAR, "reach_set": "jerk"},
]


@pytest.mark.parametrize("case", CASES, ids=lambda c: "-".join(
    str(v.value if isinstance(v, Model) else v) for k, v in c.items() if k != "options")
    + ("-handoff" if "options" in c else ""))
def test_slim_glue_decides_bit_for_bit_as_the_generic_flow(case, monkeypatch):
    slim = _run(ticks=30, **case)
    _generic(monkeypatch)
    generic = _run(ticks=30, **case)
    assert len(slim) == len(generic) == 30
    for t, (a, b) in enumerate(zip(slim, generic)):
        assert np.array_equal(a, b), f"tick {t} differs"


def test_slim_glue_runs_on_the_kernel_path_only(monkeypatch):
    calls = {"respond": 0, "predict": 0}
    respond, predict = glue.kernel_respond, stage.kernel_predict

    def counted_respond(*a, **k):
        calls["respond"] += 1
        return respond(*a, **k)

    def counted_predict(*a, **k):
        calls["predict"] += 1
        return predict(*a, **k)

    monkeypatch.setattr(glue, "kernel_respond", counted_respond)
    monkeypatch.setattr(stage, "kernel_predict", counted_predict)
    _run(2, Model.PLANAR, 12, options=SolverOptions())  # the reference: none
    assert calls == {"respond": 0, "predict": 0}
    _run(2, Model.PLANAR, 12)  # the kernel: every tick (the first has no others' a+)
    assert calls == {"respond": 12, "predict": 12}


@pytest.mark.parametrize("model", [Model.PLANAR, Model.PATH])
def test_kernel_game_has_the_generic_games_constants(model):
    rng = np.random.default_rng(5)
    for n in (1, 2, 5, 9):
        g = random_game(rng, n, model, boxed=True)
        agents = list(g.agents)
        if n > 2:  # mixed structures
            agents[1] = dataclasses.replace(agents[1], model=Model.PATH
                                            if model is Model.PLANAR else Model.PLANAR)
        ref = Game.build(agents, g.costs, bench.bench_config())
        mine = stage.kernel_game(agents, g.costs, bench.bench_config())
        assert mine.agents == ref.agents and mine.costs == ref.costs
        assert np.array_equal(mine.lower, ref.lower) and np.array_equal(mine.upper, ref.upper)
        assert (mine.models, mine.dims, mine.n_actions, mine.curved) == (
            ref.models, ref.dims, ref.n_actions, ref.curved)
        assert np.array_equal(_bits(mine.params), _bits(ref.params))
        for a, b in zip(mine._roll, ref._roll):
            assert np.array_equal(_bits(a), _bits(b))
            assert not a.flags.writeable
        x = rng.uniform(-3.0, 3.0, ref.n_actions)
        assert np.array_equal(_bits(mine.potential(x)), _bits(ref.potential(x)))


@pytest.mark.parametrize("seed", range(12))
def test_compiled_others_are_the_generic_expressions(seed):
    """glue._others against the generic flow's NumPy (rollout, standstill_offsets,
    max_box_error, reach_radii's e_m, the ego's relative positions, its box as
    kernel_respond built it, its lane vectors) on random mixed games, with stopped path
    cars, zero actions and the box's ends (signed-zero ties), sub-boxes with signed
    zeros and a NaN end, a path ego at rest, slow or at speed."""
    from pcpg_planner.core.corrector import standstill_offsets
    from pcpg_planner.core.kernel.potential import self_quad
    from pcpg_planner.core.safety import max_box_error

    rng = np.random.default_rng(seed)
    cfg = bench.bench_config()
    amax, dt, steps = cfg.accel_max, cfg.dt, cfg.horizon_steps
    for n in (2, 3, 6):
        g = random_game(rng, n, Model.PLANAR)
        agents = [dataclasses.replace(a, model=Model.PATH) if rng.random() < 0.5 else a
                  for a in g.agents]
        if rng.random() < 0.5:  # a stopped path car
            agents[-1] = dataclasses.replace(agents[-1], model=Model.PATH,
                                             velocity=np.zeros(2))
        game = stage.kernel_game(agents, g.costs, cfg)
        x = rng.uniform(-amax, amax, game.n_actions)
        x[rng.random(x.size) < 0.3] = 0.0
        x[rng.random(x.size) < 0.2] = amax * rng.choice([-1.0, 1.0])
        roll = game._roll
        acc = game.world_accel(x)[0]
        others = agents[1:]
        path = np.array([s.model is Model.PATH for s in others])
        speeds = np.array([max(s.speed_along, 0.0) if s.model is Model.PATH else 0.0
                           for s in others])
        axes = np.array([s.heading for s in others])
        bound = np.where(rng.random(n - 1) < 0.5, cfg.reach_scale * cfg.error_bound,
                         np.inf)
        first = np.array([sl.start for sl in game.slices()[1:]], dtype=np.int64)
        ego = agents[0]
        dim, path_ego = ego.model.dim, ego.model is Model.PATH
        lower, upper = game.lower.copy(), game.upper.copy()
        pick = rng.random()  # K2-like sub-boxes, signed zeros, a NaN end
        if pick < 0.5:
            lower[:dim] = rng.uniform(-amax, 0.0, dim) * (rng.random(dim) < 0.7)
            upper[:dim] = rng.uniform(0.0, amax, dim) * (rng.random(dim) < 0.7)
            lower[:dim][rng.random(dim) < 0.3] = -0.0
        elif pick < 0.6:
            lower[rng.integers(dim)] = np.nan
        v_ego = max(ego.speed_along, 0.0) * rng.choice([0.0, 0.1, 1.0])
        rows = np.column_stack([speeds, axes, bound]).reshape(n - 1, 4)
        (pos, rel0, e_m, quad, lon_d, axes_out, lo, hi, lo_polish, amap, u, nrm,
         bound_a) = glue._others(
            x, acc, roll.pos0, roll.cpos, roll.cvel, np.ascontiguousarray(game.params[:1]),
            path, rows, first, float(amax), float(dt), roll.amap, lower, upper, dim,
            path_ego, float(v_ego))
        assert np.array_equal(_bits(axes_out), _bits(axes))
        lo_w, hi_w = np.array(lower[:dim]), np.array(upper[:dim])  # kernel_respond's were
        if path_ego:
            lo_w = np.minimum(np.maximum(lo_w, -v_ego / dt), hi_w)
        lp_w = np.minimum(np.maximum(lo_w, -v_ego / (steps * dt)), hi_w) if path_ego else lo_w
        for mine, want in ((lo, lo_w), (hi, hi_w), (lo_polish, lp_w)):
            assert np.array_equal(_bits(mine), _bits(want)), (mine, want)
        b_w = max(abs(v) for v in (*lo_w.tolist(), *hi_w.tolist()))
        assert np.float64(bound_a).tobytes() == np.float64(b_w).tobytes() or (
            math.isnan(bound_a) and math.isnan(b_w))
        u_w = game.params[0, 4:6]
        assert np.array_equal(_bits(amap), _bits(roll.amap[:dim, 0:2]))
        assert np.array_equal(_bits(u), _bits(u_w))
        assert np.array_equal(_bits(nrm), _bits(np.array([-u_w[1], u_w[0]])))
        want = np.transpose(game.rollout(x)[0][0, :, 1:, :], (1, 0, 2)).copy()
        for j, (s, sl) in enumerate(zip(others, game.slices()[1:])):
            if s.model is Model.PATH:
                off = standstill_offsets(speeds[j], x[sl], dt, steps)[0]
                want[j] += off[:, None] * axes[j]
            emax = max_box_error(x[sl], np.full(s.model.dim, -amax),
                                 np.full(s.model.dim, amax))
            e_want = np.minimum(np.asarray(bound[j])[..., None] * dt
                                * np.arange(1, steps + 1), np.asarray(emax)[..., None])
            assert np.array_equal(_bits(e_m[j]), _bits(e_want))
        assert np.array_equal(_bits(pos), _bits(want))
        assert np.array_equal(_bits(rel0), _bits(roll.pos0[None, :, 0, :] - want))
        assert np.array_equal(_bits(lon_d), _bits(roll.pos0[:, 0, :] - game.params[0, 6:8]))
        assert np.array_equal(_bits(quad), _bits(self_quad(
            np.ascontiguousarray(game.params[:1]), roll.cpos, roll.cvel, roll.pos0)[:, 0]))


def test_compiled_minimum_and_maximum_are_numpys():
    """Ties of signed zeros and NaNs included (NumPy's loops give the second argument
    on a tie)."""
    vals = [-0.0, 0.0, 1.0, -1.0, 3.0, -3.0, float("nan")]
    for a in vals:
        for b in vals:
            for mine, theirs in ((glue._maximum(a, b), np.maximum(np.full(4, a), b)[0]),
                                 (glue._minimum(a, b), np.minimum(np.full(4, a), b)[0])):
                assert np.float64(mine).tobytes() == np.float64(theirs).tobytes() or (
                    np.isnan(mine) and np.isnan(theirs)), (a, b, mine, theirs)
