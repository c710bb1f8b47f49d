"""The nodes' start-up ``warm_up`` leaves nothing for the soak's traffic to build or to use
for the first time (docs/reliability.md, "Memory"): every solver problem of the capped
game sizes built, each solved by SQP and by IPOPT (the fallback) once, the solver
statistics' keys kept interned; and it changes no decision."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from pcpg_planner.core import nlp
from pcpg_planner.core.config import PlannerConfig
from pcpg_planner.core.correction import Corrector
from pcpg_planner.core.game import Model
from pcpg_planner.core.options import SolverOptions
from pcpg_planner.core.planner import Observation, PCPGPlanner, Prediction, nearest_players
from pcpg_planner.core.predictor import Predictor
from pcpg_planner.nodes.warmup import warm_up
from pcpg_sim.soak import Traffic

MAX_OTHERS = 4  # the soak's max_players
RATE = 10.0


def _scene(traffic: Traffic, t: float) -> tuple[Observation, list[Observation]]:
    ego, others = traffic.observations(t)
    return ego, nearest_players(ego, others, MAX_OTHERS)


class _Used:
    """Which problems ran SQP (buffered) and IPOPT, by id."""

    def __init__(self, monkeypatch: pytest.MonkeyPatch) -> None:
        self.sqp: set[int] = set()
        self.ipopt: set[int] = set()
        sqp, ipopt = nlp.LocalProblem._buffered, nlp.LocalProblem._ipopt

        def buffered(prob, *args, **kwargs):
            self.sqp.add(id(prob))
            return sqp(prob, *args, **kwargs)

        def fallback(prob, *args, **kwargs):
            self.ipopt.add(id(prob))
            return ipopt(prob, *args, **kwargs)

        monkeypatch.setattr(nlp.LocalProblem, "_buffered", buffered)
        monkeypatch.setattr(nlp.LocalProblem, "_ipopt", fallback)


@pytest.mark.parametrize("role", ["predictor", "corrector"])
def test_soak_traffic_after_warm_up_builds_and_first_uses_nothing(monkeypatch, role):
    """Each node warms the stage it runs: the predictor its potential problems (one per
    game size, 1-5 players), the corrector only its safe best responses' problems. The
    predictor's potential solves go to the Newton method, which converges on every tick
    of this traffic; its SQP and IPOPT paths (taken when a Newton solve fails) are
    exercised by running it SQP first, as before ``newton_min_vars`` became 0."""
    used = _Used(monkeypatch)
    if role == "predictor":
        stage: Predictor | Corrector = Predictor(
            PlannerConfig(), model=Model.PLANAR,
            options=SolverOptions().for_solver_path("sqp"))
    else:
        stage = Corrector(PlannerConfig(), model=Model.PLANAR)
    warm_up(stage, MAX_OTHERS)
    built = set(stage.cache._items)
    problems = {id(p) for p in stage.cache._items.values()}
    assert len(built) == (5 if role == "predictor" else 9)
    assert used.sqp >= problems and used.ipopt >= problems  # each solved both ways
    warm_sqp, warm_ipopt = set(used.sqp), set(used.ipopt)
    used.sqp.clear()
    used.ipopt.clear()
    source = Predictor(PlannerConfig(), model=Model.PLANAR)  # the corrector's a+
    traffic = Traffic(50)
    for k in range(1, 301):  # 30 s of the soak; SQP fails (IPOPT runs) in it
        t = k / RATE
        ego, others = _scene(traffic, t)
        if role == "predictor":
            stage.predict(1e6 + t, ego, others)
        else:
            p = source.predict(1e6 + t, ego, others).prediction
            stage.correct(1e6 + t, ego, others, None if p is None else Prediction(
                ids=p.ids, actions={}, positions=p.positions, velocities=p.velocities,
                accelerations=p.accelerations))
    mine = {i for i in used.ipopt if i in problems}
    assert mine, "the run never fell back to IPOPT: it checks nothing"
    assert set(stage.cache._items) == built  # no new problem
    assert {i for i in used.sqp if i in problems} <= warm_sqp
    assert mine <= warm_ipopt  # no first IPOPT call after the warm-up


def test_warm_up_changes_no_decision():
    """A planner whose stages were warmed and a cold one decide the same, bit for bit, on
    the soak's traffic, and the warmed stages kept no memory, lanes or counted solve."""
    warm = PCPGPlanner(PlannerConfig(), model=Model.PLANAR)
    calls = []
    warm.inject = calls.append  # returns None: no fault
    warm_up(warm.predictor, MAX_OTHERS)
    warm_up(warm.corrector, MAX_OTHERS)
    assert not warm.lanes and warm.predictor.memory.stamp is None and not calls
    assert warm.corrector.memory.stamp is None and warm.monitor.ticks == 0
    warm.inject = None
    cold = PCPGPlanner(PlannerConfig(), model=Model.PLANAR)
    traffic = Traffic(50)
    for k in range(1, 41):
        ego, others = _scene(traffic, k / RATE)
        a = warm.step(1e6 + k / RATE, ego, others)
        b = cold.step(1e6 + k / RATE, ego, others)
        assert a.command.tobytes() == b.command.tobytes(), k
        assert a.prediction.positions.tobytes() == b.prediction.positions.tobytes(), k
    assert warm.options == SolverOptions()  # the warm-up forced its paths on copies


def test_solver_paths_are_options_of_a_copy():
    base = SolverOptions()
    sqp = base.for_solver_path("sqp")  # potential solves up to 12 variables by SQP first
    assert sqp.newton_min_vars == base.sqp_max_vars and sqp.sqp_max_vars == base.sqp_max_vars
    assert sqp.for_solver_path("sqp") is sqp
    ipopt = base.for_solver_path("ipopt")
    assert ipopt.sqp_max_vars == 0 and ipopt.newton_min_vars == base.sqp_max_vars
    newton = base.for_solver_path("newton")
    assert newton.newton_min_vars == 0 and newton.sqp_max_vars == base.sqp_max_vars
    assert base.sqp_max_vars == 12 and base.newton_min_vars == 0  # unchanged
    with pytest.raises(ValueError, match="'bfgs'"):
        base.for_solver_path("bfgs")
    planner = PCPGPlanner(PlannerConfig())
    forced = planner.with_options(base.for_solver_path("ipopt"))
    assert forced.cache is planner.cache and forced.solver.options.sqp_max_vars == 0
    assert planner.options is base or planner.options == base


def test_solver_stats_keys_stay_interned():
    """A problem keeps its last statistics (``nlp.LocalProblem``), so another solver's
    statistics reuse those key objects: CasADi's binding found them interned instead of
    interning (and later freeing) new ones."""
    x = ca.SX.sym("x")
    opts = SolverOptions()
    kept = nlp._build(x, ca.SX.sym("p", 0), (x - 1.0) ** 2, None, 20, opts)
    box = np.array([-5.0]), np.array([5.0])
    assert kept.solve(np.zeros(1), np.zeros(0), *box)[2]  # by SQP
    assert kept.solve(np.zeros(1), np.zeros(0), *box,
                      options=opts.for_solver_path("ipopt"))[2]  # by IPOPT
    assert set(kept._stats) == {"sqp", "ipopt"}
    other = nlp._build(x, ca.SX.sym("p", 0), (x - 2.0) ** 2, None, 20, opts)
    for kind, solve in (("sqp", other.sqp), ("ipopt", other.ipopt)):
        solve(x0=0.0, lbx=-5.0, ubx=5.0)
        fresh, keep = solve.stats(), kept._stats[kind]
        assert set(fresh) == set(keep), kind
        same = {k: next(p for p in keep if p == k) for k in fresh}
        assert all(k is same[k] for k in fresh), kind
