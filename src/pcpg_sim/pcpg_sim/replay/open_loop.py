"""Open loop: a bag's recorded inputs through fresh planner nodes, diffed.

The bag's ``/clock``, ``pcpg/lane_references`` (if it has any), ``ego/odom`` and
``agents/odom`` (and ``pcpg/prediction`` when only the corrector is replayed) go through
fresh instances of the real node classes (:mod:`.bus`); what they publish is diffed topic
by topic against what the bag recorded (:mod:`.diff`). Parameters come from the bag
(``pcpg/parameters``); other values only through ``params_file`` / ``overrides``, and
the report says which were changed. A bag of another stack names its topics with
``remaps`` (:class:`~.bag.Remap`).

Two triggers, as the nodes have (:func:`choose_trigger`): ``lockstep``, the stack's own
records (the inputs of a tick share its stamp and are answered tick by tick), and
``rate``, a log of asynchronous inputs (:mod:`.rate_loop`: fed in log-time order, the
nodes deciding every ``1 / rate_hz`` s on the bag's time axis, :mod:`.timing`).
"""

from __future__ import annotations

import collections
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from pcpg_msgs_py import (
    AGENTS_ODOM,
    CLOCK,
    DIAGNOSTICS,
    EGO_ODOM,
    MARKERS,
    PREDICTION,
    PREDICTOR_STATUS,
    BagMessage,
    PredictorStatus,
)

from .bag import (
    RecordedBag,
    Remap,
    ReplayError,
    effective_parameters,
    load_bag,
    merge_streams,
    replace_bag,
    write_bag,
)
from .bus import TICK_LIMIT, NodeGraph, node_parameters
from .contract import INPUTS, NODES, ORDER, producer
from .diff import Tolerance, diff_messages
from .rate_loop import RATE_INPUTS, at_decision, replay_rate, track
from .result import ReplayResult
from .timing import unstamped

__all__ = ["TRIGGERS", "choose_trigger", "lockstep_ticks", "replay", "run_nodes", "update"]

TRIGGERS = ("auto", "lockstep", "rate")


def lockstep_ticks(bag: RecordedBag, feed: Sequence[str]) -> list[tuple[int, list[BagMessage]]]:
    """The bag's messages on the ``feed`` topics as ticks: grouped by header stamp [ns] in
    stamp order, each group in ``feed``'s topic order (then the bag's). Each tick is fed
    whole and answered before the next (lockstep, as the stack's own runs are recorded)."""
    groups: dict[int, list[BagMessage]] = collections.defaultdict(list)
    for m in bag.messages:
        if m.topic in feed:
            groups[m.stamp_ns].append(m)
    rank = {t: i for i, t in enumerate(feed)}
    return [(stamp, sorted(groups[stamp], key=lambda m: rank[m.topic]))  # stable
            for stamp in sorted(groups)]


def choose_trigger(bag: RecordedBag, trigger: str = "auto") -> tuple[str, str]:
    """The trigger a replay of ``bag`` runs in, and why: with ``"auto"``, the one its
    ``run`` parameters name (a rate replay's ``--out`` bag), else ``lockstep`` when the
    bag has ``/clock`` or every agent odometry is stamped like some ego odometry (the
    stack's own records, a synchronous log), else ``rate`` (also for inputs that are not
    stamped, :func:`~.timing.unstamped`)."""
    if trigger not in TRIGGERS:
        raise ReplayError(f"Unknown trigger {trigger!r}; use one of {', '.join(TRIGGERS)}.")
    if trigger != "auto":
        return trigger, "as asked"
    recorded = (bag.parameters or {}).get("run", {}).get("trigger")
    if recorded in ("lockstep", "rate"):
        return recorded, "as the bag's run parameters say"
    if bag.topic(CLOCK):
        return "lockstep", f"the bag has {CLOCK}"
    egos = {m.stamp_ns for m in bag.topic(EGO_ODOM)}
    agents = bag.topic(AGENTS_ODOM)
    bare = unstamped((track(m), m.stamp_ns) for m in bag.messages if m.topic in RATE_INPUTS)
    if bare:
        return "rate", f"no {CLOCK}, and {', '.join(bare)} not stamped"
    apart = sum(1 for m in agents if m.stamp_ns not in egos)
    if not apart:
        return "lockstep", "every agent odometry is stamped like an ego odometry"
    return "rate", (f"no {CLOCK}, and {apart} of {len(agents)} agent odometry messages are "
                    "stamped apart from every ego odometry")


def _overrides(nodes: Sequence[str], params: Mapping[str, Any],
               markers: bool) -> tuple[list[Any] | None, list[Any] | None]:
    """The predictor's and the corrector's parameter overrides (None: not replayed)."""
    from rclpy.parameter import Parameter

    overrides = node_parameters(params, markers)
    method = Parameter("method", value=str(params["run"]["method"]))
    return (overrides if "predictor" in nodes else None,
            [*overrides, method] if "corrector" in nodes else None)


def run_nodes(bag: RecordedBag, nodes: Sequence[str], params: Mapping[str, Any],
              markers: bool, notes: list[str]) -> list[BagMessage]:
    """Feed the bag's inputs through fresh nodes tick by tick; return what they published."""
    feed = [*INPUTS, *((PREDICTION,) if "predictor" not in nodes else ())]
    with NodeGraph(*_overrides(nodes, params, markers)) as graph:
        for stamp, messages in lockstep_ticks(bag, feed):
            for m in messages:
                graph.send(m.topic, m.msg)
            answered = graph.spin_until(lambda: not graph.bus.queue and all(
                n.input.assembler.waiting() is None for n in graph.nodes))
            if not answered:
                notes.append(f"The tick at {stamp * 1e-9:.3f} s was still waiting after "
                             f"{TICK_LIMIT:.0f} s of wall time; moved on.")
        return graph.outputs()


def replay(bag: str | Path, *, nodes: Sequence[str] = NODES,
           tolerances: Sequence[tuple[str, Tolerance]] = (),
           params_file: str | Path | None = None, overrides: Mapping[str, Any] | None = None,
           out: str | Path | None = None, markers: bool | None = None,
           remaps: Sequence[Remap] = (), trigger: str = "auto",
           rate_hz: float | None = None, time: str = "auto") -> ReplayResult:
    """Open-loop replay of ``bag`` through fresh ``nodes``; diff against the bag.

    ``out`` writes the bag's inputs, the effective parameters and the replayed outputs as
    a new bag. ``markers`` (default: as the bag has them, or on when it has no outputs)
    builds pcpg/markers. ``remaps`` read a bag's topics as contract topics. ``trigger``
    (:func:`choose_trigger`); in ``rate``, ``rate_hz`` (default: the bag's, else the nodes')
    and ``time`` (the inputs' time axis: ``auto``, ``header`` or ``log``, :mod:`.timing`).
    Raises :class:`ReplayError` for an unusable bag."""
    unknown = [n for n in nodes if n not in NODES]
    if unknown or not nodes:
        raise ReplayError(f"Unknown node {unknown[0] if unknown else '(none)'!r} to replay; "
                          f"use some of {', '.join(NODES)}.")
    nodes = tuple(n for n in NODES if n in nodes)
    loaded = load_bag(bag, remaps)
    params, notes = effective_parameters(loaded.parameters, params_file, overrides)
    notes = [*loaded.notes, *notes]
    trigger, why = choose_trigger(loaded, trigger)
    if trigger == "rate" and "predictor" not in nodes:
        raise ReplayError("The corrector alone replays only in lockstep (fed the bag's "
                          f"{PREDICTION} tick by tick); replay the predictor too.")
    reference = [m for m in loaded.messages if m.topic in ORDER
                 and producer(m) in nodes and not (m.topic == PREDICTION
                                                    and "predictor" not in nodes)]
    if "predictor" not in nodes and not loaded.topic(PREDICTION):
        raise ReplayError(f"The bag {loaded.path} holds no {PREDICTION}: the corrector "
                          "alone cannot be replayed from it; replay the predictor too.")
    if markers is None:
        markers = bool(loaded.topic(MARKERS)) or not reference
    ticks = loaded.ticks
    inputs = [m for m in loaded.messages if m.topic in INPUTS
              or (m.topic == PREDICTION and "predictor" not in nodes)]
    logs = None
    if trigger == "lockstep":
        produced = run_nodes(loaded, nodes, params, markers, notes)
    else:
        notes.append(f"Trigger rate ({why}).")
        run = replay_rate(loaded, params, *_overrides(nodes, params, markers),
                          rate_hz=rate_hz, time=time, notes=notes)
        produced, ticks = run.outputs, run.schedule.decisions
        inputs, logs = run.logged()
        reference = [at_decision(m, run.schedule) for m in reference]
    if not markers:
        reference = [m for m in reference if m.topic != MARKERS]
    last = max((m.stamp_ns for m in reference), default=None) if loaded.truncated else None
    if last is not None:
        notes.append(f"The bag is truncated: outputs are compared up to its last complete "
                     f"message (t = {last * 1e-9:.3f} s); later replayed ones are not.")
    present = {producer(m) for m in reference}
    unrecorded = [n for n in nodes if n not in present]
    if reference and unrecorded:
        notes.append(f"The bag records no output of the {', '.join(unrecorded)}: its "
                     "outputs are produced but not compared.")
    divergences = diff_messages(reference, [m for m in produced if producer(m) in present],
                                ticks, tolerances=tolerances, compare_extra_after=last)
    compared = dict(collections.Counter(m.topic for m in reference))
    budget = [m for m in produced if m.topic == DIAGNOSTICS and any(
        PredictorStatus.from_values({kv.key: kv.value for kv in s.values}).budget_exceeded
        for s in m.msg.status if s.name == PREDICTOR_STATUS)]
    if budget:
        notes.append(f"The replay hit the planner's time budget "
                     f"({params['planner'].get('time_budget')} s) in {len(budget)} tick(s), "
                     f"first at t = {budget[0].stamp_ns * 1e-9:.3f} s: outputs from there "
                     "on depend on machine load.")
    mode = f"open loop ({','.join(nodes)}{', rate' if trigger == 'rate' else ''})"
    result = ReplayResult(loaded.path, mode, ticks, produced,
                          compared, divergences, notes, params,
                          out=None if out is None else Path(out))
    if out is not None:
        if logs is None:
            inputs, logs = merge_streams(inputs, produced), None
        write_bag(out, inputs, parameters=params, namespace=loaded.namespace, log_ns=logs)
        notes.append(f"Replayed outputs written to {out}.")
    return result


def update(bag: str | Path, **kwargs: Any) -> ReplayResult:
    """Replay ``bag`` and rewrite it with the replayed outputs (on purpose); the result's
    divergences are what changed."""
    path = Path(bag)
    with tempfile.TemporaryDirectory(prefix=f".{path.name}.", dir=path.parent) as tmp:
        new = Path(tmp) / path.name  # the .mcap inside is named after its folder
        result = replay(path, out=new, **kwargs)
        replace_bag(path, new)
    result.out = path
    result.notes[-1] = f"Golden bag {path} rewritten with the replayed outputs."
    return result
