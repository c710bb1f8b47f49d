"""A planner method: which predictor runs, and which rule corrects its prediction.

A method name (``"pcpg-nominal"``, ``"pg-br"``) is parsed once, where it enters (the CLI,
a parameter file, a node parameter), into a :class:`Method`; the planner and the studies
ask the value, not the text. ``str(method)`` is the canonical name, so a parsed method
prints as it was named.
"""

from __future__ import annotations

import dataclasses
import enum
import types

from .errors import ConfigError

__all__ = ["METHODS", "POTENTIAL_METHODS", "Correction", "Method", "PredictorKind"]


class PredictorKind(str, enum.Enum):
    """How the predictor finds the others' actions ``a+(t)``."""

    POTENTIAL = "potential"  #: Algorithm 2: the minimiser of the potential
    BEST_RESPONSE = "best-response"  #: Algorithm 1: best-response dynamics from the warm start


class Correction(str, enum.Enum):
    """What the corrector does with the predictor's ``a+(t)`` (Algorithm 3)."""

    #: none: the ego executes the predictor's own ego action (the paper's PG)
    NONE = "pg"
    #: the safety-conscious best response to the corrected prediction (eq. 17, Theorem 3)
    SAFE = "pcpg"
    #: the best response to the corrected prediction without the safety constraints
    NOMINAL = "pcpg-nominal"
    #: SAFE with omega smoothed by an exponential filter of time constant
    #: ``omega_filter_tau`` (robustness to observation noise, beyond the paper)
    FILTERED = "pcpg-filtered"

    @property
    def responds(self) -> bool:
        """The ego's action is its best response to the corrected prediction."""
        return self is not Correction.NONE

    @property
    def safe(self) -> bool:
        """The best response keeps ``d_safe`` from the others' reachable sets."""
        return self in (Correction.SAFE, Correction.FILTERED)

    @property
    def filters_omega(self) -> bool:
        """The deviations omega are smoothed before they correct the prediction."""
        return self is Correction.FILTERED


_BR_SUFFIX = "-br"


@dataclasses.dataclass(frozen=True)
class Method:
    """A predictor kind and a correction rule; ``str()`` gives the method's name."""

    predictor: PredictorKind = PredictorKind.POTENTIAL
    correction: Correction = Correction.SAFE

    def __post_init__(self) -> None:
        object.__setattr__(self, "predictor", PredictorKind(self.predictor))
        object.__setattr__(self, "correction", Correction(self.correction))

    @classmethod
    def parse(cls, name: str | Method) -> Method:
        """The method of ``name`` (one of :data:`METHODS`; a :class:`Method` is returned
        as it is); an unknown name is a :class:`ConfigError` listing the known ones."""
        if isinstance(name, Method):
            return name
        method = _BY_NAME.get(name) if isinstance(name, str) else None
        if method is None:
            raise ConfigError(f"Unknown method {name!r}; use one of {', '.join(METHODS)}.")
        return method

    def __str__(self) -> str:
        suffix = _BR_SUFFIX if self.predictor is PredictorKind.BEST_RESPONSE else ""
        return self.correction.value + suffix

    @property
    def name(self) -> str:
        """The canonical name, ``str(self)``."""
        return str(self)


_KNOWN = (
    Method(PredictorKind.POTENTIAL, Correction.NONE),
    Method(PredictorKind.POTENTIAL, Correction.SAFE),
    Method(PredictorKind.POTENTIAL, Correction.NOMINAL),
    Method(PredictorKind.POTENTIAL, Correction.FILTERED),
    Method(PredictorKind.BEST_RESPONSE, Correction.NONE),
    Method(PredictorKind.BEST_RESPONSE, Correction.SAFE),
)
_BY_NAME = types.MappingProxyType({str(m): m for m in _KNOWN})

#: The names of the planner's methods. ``-br`` methods run best-response dynamics
#: (Algorithm 1) in the predictor instead of minimising the potential, so the two
#: predictors' results and costs can be set side by side.
METHODS: tuple[str, ...] = tuple(_BY_NAME)
#: The methods whose predictor minimises the potential: the ones the ROS nodes run (the
#: predictor node has no best-response mode; ``-br`` is for the studies).
POTENTIAL_METHODS: tuple[str, ...] = tuple(
    str(m) for m in _KNOWN if m.predictor is PredictorKind.POTENTIAL)
