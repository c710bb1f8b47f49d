"""What the two stages of a decision (:class:`~.predictor.Predictor`,
:class:`~.correction.Corrector`) have in common: the configuration, the method, the
solver options, the beliefs, the solver problems and the games' constants.

A stage built alone makes its own of each; :class:`~.planner.PCPGPlanner` builds the
predictor first and hands its parts to the corrector, so both read one set of beliefs.
"""

from __future__ import annotations

from collections.abc import Callable

from .beliefs import Beliefs
from .config import PlannerConfig
from .game import ConstantsCache, CostParams, Model
from .method import Method
from .nlp import ProblemCache
from .options import SolverOptions

__all__ = ["FaultHook", "Stage"]

#: A test-only fault hook: called with the stage ("predict" or "correct") once per call;
#: returns None or the fault to simulate: "exception" (the solve raises),
#: "nonconvergence" (predictor: no local solve converged) or "overrun" (the tick takes
#: longer than its budget). Never set in production.
FaultHook = Callable[[str], str | None]


class Stage:
    """The parts of a stage. ``options`` default to those ``cache`` was built with (a
    study hands every planner of a run one cache, and so one solver path), else to
    :class:`SolverOptions`; ``cache`` to a new one built with them; ``beliefs`` to the
    stage's own, built from ``model`` (the decision maker's), ``others_model`` (the
    others', default ``model``) and ``self_cost``."""

    def __init__(self, config: PlannerConfig, method: str | Method = "pcpg", *,
                 model: Model = Model.PLANAR, self_cost: CostParams | None = None,
                 cache: ProblemCache | None = None, options: SolverOptions | None = None,
                 beliefs: Beliefs | None = None,
                 constants: ConstantsCache | None = None,
                 others_model: Model | None = None) -> None:
        self.config = config
        #: the predictor kind and the correction rule (a name is parsed: Method.parse)
        self.method = Method.parse(method)
        self.options = options if options is not None else (
            cache.options if cache is not None else SolverOptions())
        self.cache = cache if cache is not None else ProblemCache(config.max_iter,
                                                                   self.options)
        #: lanes and costs (possibly shared with the other stage)
        self.beliefs = beliefs if beliefs is not None else Beliefs(
            config, model=model, self_cost=self_cost, lane_memory=self.options.lane_memory,
            others_model=others_model)
        #: the constants shared by the games of one instant
        self.constants = constants if constants is not None else ConstantsCache()
        #: test-only fault injection (see :data:`FaultHook`)
        self.inject: FaultHook | None = None
        #: ticks that took longer than ``time_budget`` (reported; their answers are used)
        self.overruns = 0

    @property
    def model(self) -> Model:
        """The decision maker's default model (the beliefs')."""
        return self.beliefs.model
