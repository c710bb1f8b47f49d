"""ROS parameters from the typed schemas: one definition for nodes and ROS-free tools.

Every field of a schema dataclass (``PlannerConfig``, a scenario config) becomes a ROS
parameter ``<section>.<field>`` with a :class:`ParameterDescriptor`: its type, its range
(``FloatingPointRange``/``IntegerRange``) or choices, and a description with its unit and
the reason for its default. Values are read back through
:func:`~pcpg_planner.core.params.load_section`, so a value means the same thing in a
parameter file read by a node (``--ros-args --params-file``) and by ``pcpg study``.

Overrides are checked *before* they are declared, so a bad value is refused with the
schema's sentence (key, value, allowed range) rather than rclpy's; an unknown
``<section>.*`` override (a typo that rclpy would silently ignore) is refused too, and so
is a top-level key or section that no node of the stack knows (:data:`STACK_KEYS`, ROS's
own ``use_sim_time`` etc., sections ``planner``, ``scenario``, ``qos_overrides``): one
``/**`` parameter file serves all three nodes, so a key of the sim's is not an error in
the predictor, but ``methd`` or ``planer.dt`` is, in every node. A whole
number given for a float parameter (``dt: 1``) is accepted, as the ROS-free loader does.
The sim's schema parameters are read-only (its world is built for them at start); the
planner nodes' are not, because a managed node takes new values while unconfigured or
inactive and uses them from its next configure (:func:`read_section`); which of them it
applies while active is :mod:`~pcpg_planner.nodes.live_params`'s.
"""

from __future__ import annotations

import dataclasses
import math
import textwrap
from collections.abc import Sequence
from typing import Any, TypeVar

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, ParameterType
from rclpy.node import Node
from rclpy.parameter import Parameter

from pcpg_planner.core.errors import ConfigError
from pcpg_planner.core.game import Model
from pcpg_planner.core.method import POTENTIAL_METHODS
from pcpg_planner.core.options import PATHS, SolverOptions
from pcpg_planner.core.params import ParamInfo, describe, load_section, param, to_mapping

__all__ = [
    "AUTOSTART",
    "CORRECTOR_PARAMS",
    "INPUT_PARAMS",
    "METHOD",
    "METHODS",
    "MODEL",
    "OTHERS_MODEL",
    "PREDICTION_TIMEOUT",
    "PREDICTOR_PARAMS",
    "SOLVER_SECTION",
    "STACK_KEYS",
    "TIMING_PARAMS",
    "TRIGGERS",
    "NodeParam",
    "SolverParams",
    "declare_node_params",
    "declare_section",
    "declare_solver",
    "help_text",
    "read_node_params",
    "read_section",
    "read_solver",
]

T = TypeVar("T")

#: the corrector node's methods (pcpg first: the default)
METHODS = ("pcpg", *(m for m in POTENTIAL_METHODS if m != "pcpg"))
_TYPES = {bool: ParameterType.PARAMETER_BOOL, int: ParameterType.PARAMETER_INTEGER,
          float: ParameterType.PARAMETER_DOUBLE, str: ParameterType.PARAMETER_STRING}
_INT64 = 2**63 - 1

STACK_KEYS = frozenset({
    # predictor and corrector
    "method", "model", "others_model", "snapshot_grace", "publish_markers", "max_age",
    "fault_injection", "prediction_timeout", "max_players", "ego_timeout", "autostart",
    "trigger", "rate_hz", "track_timeout", "max_extrapolation", "jump_threshold",
    # sim
    "scenario_name", "seed", "run", "lockstep", "timeout", "speed", "subscribers",
    "collect_decisions", "drain_timeout"})
"""Top-level parameters of the stack's nodes (a test checks it against their lists)."""
_ROS_KEYS = frozenset({"use_sim_time", "start_type_description_service",
                       "start_parameter_event_publisher"})
_SECTIONS = ("planner.", "scenario.", "solver.", "qos_overrides.")


class NodeParam:
    """A node's own (non-schema) parameter: name, default, unit, range and reason."""

    def __init__(self, name: str, default: Any, doc: str, *, unit: str = "-",
                 lo: float | None = None, hi: float | None = None,
                 choices: tuple[str, ...] | None = None) -> None:
        self.info = ParamInfo(name=name, type=type(default), default=default, unit=unit,
                              lo=lo, hi=hi, choices=choices, doc=doc)


METHOD = NodeParam(
    "method", "pcpg",
    "Decision rule of the corrector: 'pcpg' (safety-conscious best response, Theorem 3), "
    "'pg' (the predictor's own ego action, no correction), 'pcpg-nominal' (best "
    "response to the corrected prediction without the reachable-set margin) or "
    "'pcpg-filtered' (pcpg with omega smoothed against observation noise).",
    choices=METHODS)
"""The ``method`` parameter of the corrector (and of ``pcpg run``)."""

MODEL = NodeParam(
    "model", "planar",
    "How the ego (and, unless others_model says otherwise, every other agent) may act, as "
    "the planner models it: 'planar' (2-D acceleration in the world frame: the oncoming "
    "and merge scenarios) or 'path' (1-D acceleration along each agent's straight path, "
    "latched from its first odometry: the intersection). The predictor and the corrector "
    "must agree.",
    choices=tuple(m.value for m in Model))
"""The ``model`` parameter of the predictor and the corrector."""

OTHERS_MODEL = NodeParam(
    "others_model", "",
    "How the other agents may act, if not as the ego ('planar' or 'path'; empty: as "
    "model): a path-following ego among planar cars is model path, others_model planar. "
    "The predictor and the corrector must agree.",
    choices=("", *(m.value for m in Model)))
"""The ``others_model`` parameter of the predictor and the corrector."""

INPUT_PARAMS = (
    NodeParam("snapshot_grace", 0.1, "trigger 'lockstep': wall time a snapshot that has its "
              "ego waits for more agents before it is planned as it is (first tick, or an "
              "agent left).",
              unit="s", lo=0.0, hi=10.0),
    NodeParam("publish_markers", True, "Publish pcpg/markers (agents, safety circles, "
              "predicted paths) for RViz/Foxglove; they are built only while someone "
              "subscribes."),
    NodeParam("max_age", 1.0, "A complete snapshot older than this on the node's clock "
              "(sim time with use_sim_time) is not planned: it is dropped as 'too_old' and "
              "the corrector answers its tick with the braking fallback. 0 disables the "
              "check. 1 s is two ticks of the paper's dt, far above lockstep's lag.",
              unit="s", lo=0.0, hi=3600.0),
    NodeParam("ego_timeout", 0.5,
              "trigger 'lockstep': wall time of idle input after which a tick whose agents "
              "came without its ego/odom is dropped as 'missing_ego'; the corrector then "
              "answers it with the braking fallback on the ego state dead-reckoned from "
              "its last tick. The ego comes milliseconds after its agents; 0.5 s is half "
              "the prediction_timeout and far below the sim's lockstep timeout (30 s), "
              "so the brake reaches the sim before it holds the last command.",
              unit="s", lo=0.01, hi=60.0),
    NodeParam("max_players", 0, "Cap on the other agents in the game: the nearest to the "
              "ego are kept (ties: smaller id), the rest are not planned for. 0: all, as "
              "in the paper. For crowded scenes: the game's cost grows with the square of "
              "its players.", lo=0, hi=1000),
    NodeParam("fault_injection", "", "TEST ONLY: solves that fail on purpose, "
              "'fault@index,...' with fault exception, nonconvergence or overrun and index "
              "this node's solve count from 0 (read once at start). Empty in production."),
)
"""The parameters of the odometry and lane-reference inputs and of the planner that the
predictor and the corrector share (both pose the same game from the same snapshots)."""

TRIGGERS = ("lockstep", "rate")
"""The ``trigger`` modes: the project's simulator's, and every other feed's (default)."""

TIMING_PARAMS = (
    NodeParam("trigger", "rate", "When a decision is made. 'rate': a timer at rate_hz on "
              "the node's clock decides with each track's newest odometry, extrapolated to "
              "the decision time (for any feed: asynchronous topics, different rates, "
              "skewed stamps). 'lockstep': one decision per complete snapshot of one "
              "stamp, as the project's simulator publishes them (exact stamps; pcpg run, "
              "the replay and the tests pass it).", choices=TRIGGERS),
    NodeParam("rate_hz", 2.0, "trigger 'rate': decisions per second of the node's clock "
              "(sim time with use_sim_time). 2 Hz is one per game step at the default "
              "planner.dt of 0.5 s; a decision's solve must fit in a period.",
              unit="Hz", lo=0.1, hi=100.0),
    NodeParam("track_timeout", 1.0, "trigger 'rate': a track (the ego's or an agent's) "
              "whose newest odometry is further than this from the decision time is "
              "dropped and counted (track_timeout, future_stamp, ego_timeout); without a "
              "current ego the corrector brakes from its dead-reckoned state. 1 s is two "
              "game steps: a tracker that loses a car for a second keeps it in the game.",
              unit="s", lo=0.01, hi=60.0),
    NodeParam("max_extrapolation", 0.5, "trigger 'rate': the cap on the constant-velocity "
              "extrapolation of a track's newest odometry to the decision time "
              "(p + v * clamp(t - stamp, -cap, cap)); it bounds the error an outdated "
              "velocity makes. One game step at the default planner.dt.",
              unit="s", lo=0.0, hi=10.0),
    NodeParam("jump_threshold", 2.0, "A jump of the node's clock backwards (any size) or "
              "forwards by more than this resets the planner's memories (latched lanes, "
              "omega, the K2 box) and the inputs, with one WARN; planning resumes within a "
              "period. 2 s is four game steps, beyond which no memory is carried anyway.",
              unit="s", lo=0.01, hi=3600.0),
)
"""When the predictor and the corrector decide, and the rules of the rate trigger."""

PREDICTION_TIMEOUT = NodeParam(
    "prediction_timeout", 1.0,
    "trigger 'lockstep': wall time a complete snapshot waits for its pcpg/prediction "
    "before its tick is answered with the braking fallback (predictor down or late). "
    "Five times the default time_budget, and below the sim's lockstep timeout (30 s), so the "
    "brake reaches the sim before it holds the last command. (trigger 'rate': the "
    "corrector brakes when no prediction came for 1.5 periods.)",
    unit="s", lo=0.01, hi=60.0)
"""The corrector's wait for the predictor."""

AUTOSTART = NodeParam(
    "autostart", True, "Configure and activate the node as it starts (hand composition, "
    "pcpg run, the sim's graph). false: it starts unconfigured and waits for a lifecycle "
    "manager's transitions on <node>/change_state (pcpg lifecycle NODE TRANSITION).")
"""The planner nodes' self-activation (they are managed lifecycle nodes)."""

PREDICTOR_PARAMS = (MODEL, OTHERS_MODEL, *INPUT_PARAMS, *TIMING_PARAMS, AUTOSTART)
"""The predictor node's own parameters."""
CORRECTOR_PARAMS = (METHOD, MODEL, OTHERS_MODEL, *INPUT_PARAMS, PREDICTION_TIMEOUT,
                    *TIMING_PARAMS, AUTOSTART)
"""The corrector node's own parameters."""


@dataclasses.dataclass(frozen=True)
class SolverParams:
    """The ``solver.*`` section of the predictor and the corrector: which implementation
    of the decision runs (:class:`~pcpg_planner.core.options.SolverOptions`)."""

    path: str = param(
        "reference", choices=PATHS,
        doc="Implementation of the decision: 'reference' (NumPy/CasADi, the oracle the "
            "studies and golden bags are recorded with) or 'kernel' (the compiled numba "
            "kernel: the same algorithms, 2-7x less CPU per decision; compiled at the "
            "node's first start, about 17 s of CPU, then loaded from the on-disk cache "
            "in about 1 s; docs/performance.md). The predictor and the corrector may "
            "differ; a kernel answer can differ from the reference's where the two local "
            "solvers stop in different local minima.")


SOLVER_SECTION: tuple[str, type] = ("solver", SolverParams)
"""The ``solver`` section (for :func:`help_text`)."""


def declare_solver(node: Node, *, read_only: bool = True) -> SolverOptions:
    """Declare the ``solver.*`` parameters and return the solver options they give
    (every other option at its default)."""
    section = declare_section(node, "solver", SolverParams, read_only=read_only)
    return SolverOptions(path=section.path)


def read_solver(node: Node) -> SolverOptions:
    """The solver options of the declared ``solver.*`` parameters' current values."""
    return SolverOptions(path=read_section(node, "solver", SolverParams).path)


def _range_text(info: ParamInfo) -> str:
    if info.choices is not None:
        return "one of " + ", ".join(info.choices)
    if info.type is bool:
        return "true or false"
    if info.lo is None and info.hi is None:
        return "any"
    lo = "-inf" if info.lo is None else f"{info.lo:g}"
    hi = "inf" if info.hi is None else f"{info.hi:g}"
    return f"[{lo}, {hi}]"


def _descriptor(key: str, info: ParamInfo, *, read_only: bool) -> ParameterDescriptor:
    desc = ParameterDescriptor(
        name=key, type=_TYPES[info.type], read_only=read_only,
        description=f"{info.doc} Unit: {info.unit}; allowed: {_range_text(info)}.")
    if info.choices is not None:
        desc.additional_constraints = "one of: " + ", ".join(info.choices)
    elif info.type is float and (info.lo is not None or info.hi is not None):
        desc.floating_point_range = [FloatingPointRange(
            from_value=-math.inf if info.lo is None else float(info.lo),
            to_value=math.inf if info.hi is None else float(info.hi), step=0.0)]
    elif info.type is int and (info.lo is not None or info.hi is not None):
        desc.integer_range = [IntegerRange(
            from_value=-_INT64 if info.lo is None else int(info.lo),
            to_value=_INT64 if info.hi is None else int(info.hi), step=1)]
    return desc


def _overrides(node: Node, prefix: str) -> dict[str, Any]:
    """The parameter-file / ``-p`` / constructor overrides whose names start with prefix.

    rclpy keeps them in ``Node._parameter_overrides`` (no public accessor exists); it is
    read here, before declaring, to refuse bad values with the schema's message.
    """
    table = getattr(node, "_parameter_overrides", {})
    return {name[len(prefix):]: p.value for name, p in table.items() if name.startswith(prefix)}


def _widen_ints(node: Node, prefix: str, infos: Sequence[ParamInfo],
                values: dict[str, Any]) -> None:
    """Turn whole-number overrides of float parameters into floats (``dt: 1`` is 1.0)."""
    table = getattr(node, "_parameter_overrides", {})
    for info in infos:
        value = values.get(info.name)
        if info.type is float and isinstance(value, int) and not isinstance(value, bool):
            key = prefix + info.name
            table[key] = Parameter(key, Parameter.Type.DOUBLE, float(value))


def _declare(node: Node, prefix: str, cls: type[T], given: dict[str, Any], *,
             read_only: bool, live: frozenset[str] = frozenset()) -> T:
    infos = describe(cls)
    where = prefix.rstrip(".")
    load_section(cls, given, where=where)  # refuse unknown keys, types, ranges first
    _widen_ints(node, prefix, infos, given)
    node.declare_parameters("", [
        (prefix + i.name, i.default,
         _descriptor(prefix + i.name, i, read_only=read_only and prefix + i.name not in live))
        for i in infos])
    values = {i.name: node.get_parameter(prefix + i.name).value for i in infos}
    return load_section(cls, values, where=where)


def declare_section(node: Node, section: str, cls: type[T], *,
                    live: frozenset[str] = frozenset(), read_only: bool = True) -> T:
    """Declare ``section.<field>`` for every field of schema ``cls``; return its value.
    With ``read_only`` they are read-only but for the keys in ``live`` (``section.field``:
    see :mod:`~pcpg_planner.nodes.live_params`).

    Raises :class:`ConfigError` naming the key for an unknown ``section.*`` key, a wrong
    type or a value out of range (checked before rclpy sees it).
    """
    prefix = f"{section}."
    return _declare(node, prefix, cls, _overrides(node, prefix), read_only=read_only,
                    live=live)


def _node_schema(params: Sequence[NodeParam]) -> type:
    """A schema dataclass of a node's own parameters (checked like schema fields)."""
    return dataclasses.make_dataclass("NodeParameters", [
        (p.info.name, p.info.type, param(p.info.default, unit=p.info.unit, lo=p.info.lo,
                                         hi=p.info.hi, choices=p.info.choices, doc=p.info.doc))
        for p in params], frozen=True)


def declare_node_params(node: Node, params: Sequence[NodeParam]) -> dict[str, Any]:
    """Declare a node's own top-level parameters (checked like schema fields)."""
    cls = _node_schema(params)
    names = {p.info.name for p in params}
    overrides = _overrides(node, "")
    for key in sorted(overrides):
        known = key.startswith(_SECTIONS) if "." in key else key in (
            names | STACK_KEYS | _ROS_KEYS)
        if not known:
            allowed = ", ".join(sorted(names))
            raise ConfigError(f"Unknown parameter {key!r} for node {node.get_name()!r}; "
                              f"its own parameters are {allowed} and the sections "
                              f"{', '.join(s.rstrip('.') for s in _SECTIONS)}.")
    given = {k: v for k, v in overrides.items() if k in names}
    return to_mapping(_declare(node, "", cls, given, read_only=False))


def read_section(node: Node, section: str, cls: type[T]) -> T:
    """The declared ``section.<field>`` parameters' current values as schema ``cls``,
    checked like a params file's (choices, cross-field checks): a value set on the node
    after it was declared is refused here, naming the key (:class:`ConfigError`)."""
    values = {i.name: node.get_parameter(f"{section}.{i.name}").value for i in describe(cls)}
    return load_section(cls, values, where=section)


def read_node_params(node: Node, params: Sequence[NodeParam]) -> dict[str, Any]:
    """The declared own parameters' current values, checked like :func:`read_section`."""
    return to_mapping(load_section(_node_schema(params),
                                   {p.info.name: node.get_parameter(p.info.name).value
                                    for p in params}))


def help_text(sections: Sequence[tuple[str, type]], params: Sequence[NodeParam]) -> str:
    """The parameter list for ``--help``: name, type, default, unit, range and reason."""
    lines = []
    rows = [(p.info.name, p.info) for p in params]
    for section, cls in sections:
        rows += [(f"{section}.{i.name}", i) for i in describe(cls)]
    for key, info in rows:
        lines.append(f"  {key} ({info.type.__name__}, default {info.default!r}, "
                     f"unit {info.unit}, {_range_text(info)})")
        lines.append(textwrap.fill(info.doc, width=88, initial_indent=" " * 6,
                                   subsequent_indent=" " * 6))
    return "\n".join(lines)


def others_model(opts: dict[str, Any]) -> Model | None:
    """The ``others_model`` of a node's checked parameters (None: as ``model``)."""
    value = opts.get("others_model") or ""
    return Model(value) if value else None
