"""The kernel path's tick inputs, games and predictions (core/kernel/stage.py) against
the generic code they replace, bit for bit: :func:`stage.kernel_inputs` against
``Beliefs.game_inputs`` (the states, the costs, the lane memory), the tick's second game
(made from the first one's parts) against ``Game.build``, the compiled zero-action
rollout and prediction against ``Game.rollout_accel`` and ``prediction_of``."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from pcpg_planner.core.beliefs import Beliefs
from pcpg_planner.core.decision import Observation, prediction_of
from pcpg_planner.core.errors import PCPGError
from pcpg_planner.core.game import Game, Model
from pcpg_planner.core.kernel import stage
from pcpg_sim import bench

from .test_kernel import random_game


def _bits(x: object) -> np.ndarray:
    return np.asarray(x, dtype=float).reshape(-1).view(np.uint64)


def _same_state(a, b) -> None:
    assert type(a) is type(b)
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if f.name == "lane":  # a polyline (the same one given to both beliefs)
            assert (x is None) == (y is None)
            if x is not None:
                assert np.array_equal(x.points, y.points) and x.offset == y.offset
        elif isinstance(x, np.ndarray) or isinstance(y, np.ndarray):
            assert np.array_equal(_bits(x), _bits(y)), f.name
            assert np.asarray(x).dtype == np.asarray(y).dtype == np.float64, f.name
        else:
            assert x == y and type(x) is type(y), f.name


def _observations(rng: np.random.Generator, n: int) -> list[Observation]:
    out = []
    for i in range(n):
        ang = rng.uniform(0.0, 2.0 * np.pi)
        vel = rng.uniform(0.0, 12.0) * np.array([np.cos(ang), np.sin(ang)])
        if rng.random() < 0.2:
            vel = np.zeros(2)  # a standing car: its lane latched north
        heading = None if rng.random() < 0.5 else rng.normal(0.0, 1.0, 2)
        pos = rng.uniform(-40.0, 40.0, 2)
        if rng.random() < 0.2:
            pos = pos.tolist()  # not an array
        out.append(Observation(f"a{i}", pos, vel, heading=heading,
                               length=float(rng.uniform(3.0, 6.0))))
    return out


@pytest.mark.parametrize("seed", range(8))
def test_kernel_inputs_are_the_beliefs_game_inputs(seed):
    """Ticks of random observations: latched and given lanes (a polyline among them),
    told settings, known costs, both models, both assumed-speed modes: the same states,
    costs and lane memory (its order included)."""
    rng = np.random.default_rng(seed)
    cfg = dataclasses.replace(bench.bench_config(), assumed_speed_mode=(
        "current" if seed % 2 else "fixed"))
    model = Model.PATH if seed % 4 >= 2 else Model.PLANAR
    generic = Beliefs(cfg, model=model, lane_memory=6)
    kernel = Beliefs(cfg, model=model, lane_memory=6)
    memo = stage.CostMemo()
    for b in (generic, kernel):
        b.set_agent("a1", theta=2.0, width=2.5)
        b.set_agent("a2", model=Model.PLANAR if model is Model.PATH else Model.PATH)
        b.set_lane("a3", [[0.0, -50.0], [0.0, 0.0], [30.0, 30.0]], offset=0.5)
        b.set_lane("a4", [5.0, 0.0], [1.0, 1.0])
        b.known_costs["a5"] = dataclasses.replace(b.self_cost, theta=0.7)
    obs = _observations(rng, 9)
    for tick in range(6):
        obs = [dataclasses.replace(o, position=np.asarray(o.position, float)  # they move
                                   + 0.1 * o.velocity) if tick else o for o in obs]
        players = [obs[0]] + [o for o in obs[1:] if rng.random() < 0.7]
        s_gen, c_gen = generic.game_inputs(players[0], players[1:])
        s_ker, c_ker = stage.kernel_inputs(kernel, players[0], players[1:], memo)
        assert isinstance(s_ker, stage.TickStates)
        assert len(s_ker) == len(s_gen)
        for a, b in zip(s_gen, s_ker):
            _same_state(a, b)
        assert c_ker == c_gen
        assert list(kernel.lanes) == list(generic.lanes)
        for k, lane in generic.lanes.items():
            if isinstance(lane, tuple):
                assert all(np.array_equal(_bits(x), _bits(y))
                           for x, y in zip(lane, kernel.lanes[k]))
    # a bad observation is refused as the generic code refuses it
    bad = Observation("a1", np.array([np.nan, 0.0]), np.zeros(2))
    with pytest.raises(PCPGError, match="not finite"):
        stage.kernel_inputs(kernel, bad, [], memo)
    with pytest.raises(PCPGError, match="2 components"):
        stage.kernel_inputs(kernel, Observation("a1", np.zeros(3), np.zeros(2)), [], memo)


@pytest.mark.parametrize("model", [Model.PLANAR, Model.PATH])
def test_second_game_of_a_tick_is_game_build(model):
    """The tick's first game (a box) and second (the full box, or another box) from
    :class:`stage.TickStates` have Game.build's fields, constants and potential."""
    rng = np.random.default_rng(3)
    cfg = bench.bench_config()
    for n in (1, 2, 5):
        g = random_game(rng, n, model, boxed=True)
        agents = stage.TickStates()
        agents.extend(g.agents)
        if n > 2:
            agents[1] = dataclasses.replace(agents[1], model=Model.PATH
                                            if model is Model.PLANAR else Model.PLANAR)
        costs = list(g.costs)
        na = sum(a.model.dim for a in agents)
        lo, hi = -rng.uniform(0.0, 3.0, na), rng.uniform(0.0, 3.0, na)
        first = stage.kernel_game(agents, costs, cfg, lower=lo, upper=hi)
        assert agents.parts is not None
        for lower, upper in ((None, None), (hi - 3.0, None)):
            second = stage.kernel_game(agents, costs, cfg, lower=lower, upper=upper)
            assert second is not first and second.params is first.params
            ref = Game.build(agents, costs, cfg, lower=lower, upper=upper)
            for game, want in ((first, Game.build(agents, costs, cfg, lower=lo, upper=hi)),
                               (second, ref)):
                for f in dataclasses.fields(Game):
                    x, y = getattr(game, f.name), getattr(want, f.name)
                    if isinstance(x, np.ndarray):
                        assert np.array_equal(_bits(x), _bits(y)) and x.dtype == y.dtype
                    else:
                        assert x == y
                assert (game.models, game.dims, game.n_actions, game.curved) == (
                    want.models, want.dims, want.n_actions, want.curved)
                assert np.array_equal(_bits(game.params), _bits(want.params))
                for a, b in zip(game._roll, want._roll):
                    assert np.array_equal(_bits(a), _bits(b)) and not a.flags.writeable
                x = rng.uniform(-3.0, 3.0, (4, na))
                assert np.array_equal(_bits(game.potential(x)), _bits(want.potential(x)))
        # another costs list is another tick's: built anew
        other = stage.kernel_game(agents, list(costs), cfg)
        assert other.params is not first.params


@pytest.mark.parametrize("seed", range(4))
def test_kernel_prediction_is_prediction_of(seed):
    """Random straight-lane games of both models and mixed, random actions with zeros
    (signed ones too) and the box's ends."""
    rng = np.random.default_rng(seed)
    cfg = bench.bench_config()
    for n in (1, 2, 3, 7):
        g = random_game(rng, n, Model.PLANAR)
        agents = [dataclasses.replace(a, model=Model.PATH) if rng.random() < 0.5 else a
                  for a in g.agents]
        game = stage.kernel_game(agents, g.costs, cfg)
        ids = tuple(a.id for a in agents)
        x = rng.uniform(-3.0, 3.0, game.n_actions)
        x[rng.random(x.size) < 0.3] = rng.choice([0.0, -0.0])
        x[rng.random(x.size) < 0.2] = 3.0 * rng.choice([-1.0, 1.0])
        actions = {a.id: x[sl].copy() for a, sl in zip(agents, game.slices())}
        want = prediction_of(Game.build(agents, g.costs, cfg), ids, actions)
        for got in (stage.kernel_prediction(game, ids, actions),
                    stage.kernel_prediction(game, ids, actions, x)):
            assert got.ids == want.ids
            assert got.actions.keys() == want.actions.keys()
            for k in ids:
                assert np.array_equal(_bits(got.actions[k]), _bits(want.actions[k]))
                assert got.actions[k] is not actions[k]
            for f in ("positions", "velocities", "accelerations"):
                a, b = getattr(got, f), getattr(want, f)
                assert a.shape == b.shape and np.array_equal(_bits(a), _bits(b)), f


@pytest.mark.parametrize("n", [1, 2, 3, 4, 5, 9])
def test_corrected_is_corrected_actions(n):
    """Eq. 18 of both branches (Python floats up to SMALL_GAME agents, one NumPy clip
    above) against the generic per-agent clip, with the box's ends, ties, signed zeros
    and NaNs among the sums."""
    from pcpg_planner.core.corrector import corrected_actions

    rng = np.random.default_rng(n)
    amax = 3.0
    special = [0.0, -0.0, 3.0, -3.0, 1.5, -1.5, np.nan, np.inf, -np.inf]
    for _ in range(40):
        g = random_game(rng, n, Model.PLANAR)
        states = [dataclasses.replace(a, model=Model.PATH) if rng.random() < 0.4 else a
                  for a in g.agents]
        a_plus, omega = {}, {}
        for s in states:
            a = rng.uniform(-amax, amax, s.model.dim)
            w = rng.normal(0.0, 2.0, s.model.dim)
            for v in (a, w):
                pick = rng.random(v.size) < 0.3
                v[pick] = rng.choice(special, pick.sum())
            a_plus[s.id], omega[s.id] = a, w
        with np.errstate(invalid="ignore"):  # inf - inf among the sums
            got = stage.corrected(states, a_plus, omega, amax)
            want_of = {s.id: corrected_actions(a_plus[s.id], omega[s.id],
                                               np.full(s.model.dim, -amax),
                                               np.full(s.model.dim, amax))
                       for s in states[1:]}
        assert list(got) == [s.id for s in states]
        assert got[states[0].id] is a_plus[states[0].id]
        for s in states[1:]:
            want = want_of[s.id]
            assert got[s.id].dtype == np.float64 and got[s.id].shape == want.shape
            assert np.array_equal(_bits(got[s.id]), _bits(want)), (a_plus[s.id], omega[s.id])


def _box_newton_steps(x0, lo, hi, g, max_iter, tol):
    """The kernel's projected Newton method with an array per step (its flow before the
    buffers), in Python around the compiled derivatives, potential and Newton step."""
    from pcpg_planner.core.kernel.potential import _clip, _newton_step, derivatives, potential_one

    x = _clip(x0, lo, hi)
    na = x.size
    _, grad, hess = derivatives(x, g)
    f = potential_one(x, g)
    scale = max([1.0, *np.abs(grad).tolist()])
    eps0 = max([0.0, *(1e-3 * (hi - lo)).tolist()])
    err = 0.0
    for it in range(max_iter + 1):
        if not (np.isfinite(f) and np.all(np.isfinite(grad))):
            return x, f, False, it
        err = max([0.0, *np.abs(x - np.minimum(np.maximum(x - grad, lo), hi)).tolist()])
        if err <= tol * scale:
            return x, f, True, it
        if it == max_iter:
            break
        eps = min(eps0, err)
        free = [k for k in range(na) if not ((x[k] <= lo[k] + eps and grad[k] > 0.0)
                                             or (x[k] >= hi[k] - eps and grad[k] < 0.0))]
        d = -grad
        if free:
            step = _newton_step(np.ascontiguousarray(hess[np.ix_(free, free)]),
                                np.ascontiguousarray(grad[free]))
            d[free] = -step
        alpha, found = 1.0, False
        for _ in range(40):
            xn = _clip(x + alpha * d, lo, hi)
            fn = potential_one(xn, g)
            slope = 0.0
            for k in range(na):
                slope += grad[k] * (xn[k] - x[k])
            if fn <= f + 1e-4 * slope:
                found = True
                break
            alpha *= 0.5
        if not found or np.array_equal(xn, x):
            return x, f, err <= 1e-6 * scale, it
        x, f = xn, fn
        _, grad, hess = derivatives(x, g)
    return x, f, err <= 1e-6 * scale, max_iter


@pytest.mark.parametrize("model", [Model.PLANAR, Model.PATH])
def test_box_newton_with_buffers_is_the_step_by_step_flow(model):
    """The compiled projected Newton method (its iterates and derivatives in buffers)
    against its flow with an array per step, on random and close games of 1-5 agents,
    boxed and not: the same point, value, verdict and iteration count, bit for bit."""
    from pcpg_planner.core.kernel.potential import arrays_of, box_newton

    from .test_kernel import close_game

    rng = np.random.default_rng(17)
    for trial in range(60):
        n = int(rng.integers(1, 6))
        g = (close_game(rng, n, model) if trial % 2
             else random_game(rng, n, model, boxed=True))
        arrays = arrays_of(g)
        lo = np.ascontiguousarray(g.lower, dtype=float)
        hi = np.ascontiguousarray(g.upper, dtype=float)
        for x0 in (rng.uniform(-3.0, 3.0, g.n_actions), np.zeros(g.n_actions)):
            for max_iter in (1, 20):
                got = box_newton(x0, lo, hi, arrays, max_iter, 1e-9)
                want = _box_newton_steps(x0, lo, hi, arrays, max_iter, 1e-9)
                assert np.array_equal(_bits(got[0]), _bits(want[0]))
                assert _bits(got[1]).tolist() == _bits(want[1]).tolist()
                assert (got[2], got[3]) == (want[2], want[3])
