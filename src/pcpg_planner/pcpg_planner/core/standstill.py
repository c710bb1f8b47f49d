"""A planar ego that brakes to a standstill and does not back up, and the "stop in
lane" fallback of the corrector (``PlannerConfig.standstill``, ``stop_in_lane``).

Eq. 33 lets a planar car brake through zero and drive backwards. With ``standstill``
the corrector's :class:`~.corrector.EgoScreen` judges and costs every ego action, and
predicts every planar other, on the floored motion (:func:`floor_motion`): its speed
along its lane's direction at each step never goes below 0, its lateral speed is kept;
the world does the same (pcpg_sim ``SimAgent.standstill``). Along the lane, not along
the car's velocity: a point mass slowed to a crawl turns its velocity any way in one
step, so a floor along the velocity lets it turn round and drive back (measured,
docs/results.md). :func:`planar_self` is eq. 35 on that motion.

When no strategy of the grid keeps the Theorem 3 constraints, the paper's corrector
takes the minimum-loss strategy, which weighs leaving the road like coming too close to
a car: on a road with edges it can leave the road to gain margin. With ``stop_in_lane``
:func:`stop_in_lane` takes, of the grid actions that keep the ego inside its corridor
(steps 2..T, on its standstill motion), the one that leaves it slowest at step T, ties
by the least loss: the ego stops in its lane and the others, who see it, pass it. That
stops the ego on its own line, where an aggressive oncoming driver who swerves little
can touch it (docs/results.md, seed 101 run 25: 1.85 m between the centres of two 1.8 m
wide cars, with 2.36 m of corridor to spare on the ego's other side). With
``stop_aside`` (the others' observed lines given) it takes, of those that also keep its
rectangle on the road (:func:`road_margin`), the one with the most room from the others
on their observed lines (:func:`line_clearance`), ties by the least speed at step T,
then by the least loss: the ego moves aside and stops; and every answer of the
corrector, safe or not, keeps the rectangle on the road.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from . import frenet
from .footprint import BODY_MIN_SPEED
from .game import FloatArray, Game, Model

if TYPE_CHECKING:
    from .corrector import EgoScreen

#: the others' zero-action positions ``(M, T, 2)`` and safe distance(s) (see
#: :func:`line_clearance`)
Lines = tuple[FloatArray, "FloatArray | float"]

__all__ = ["final_speeds", "floor_motion", "line_clearance", "planar_self", "road_margin",
           "stop_in_lane"]

#: two final speeds closer than this [m/s] are tied (then the least loss decides)
SPEED_TIE = 1e-6
#: two clearances closer than this [m] are tied (then the final speed decides): 1 cm,
#: well under the grid's lateral spacing at the horizon's end (c_T * 0.25 m/s^2 = 0.5 m)
CLEAR_TIE = 0.01


def floor_motion(velocity: FloatArray, acc: FloatArray, tangents: FloatArray, dt: float
                 ) -> tuple[FloatArray, FloatArray]:
    """A planar car's standstill motion against eq. 33's rollout under the world
    accelerations ``acc`` ``(B, 2)``: its position and velocity shifts ``(B, T, 2)``.

    Its velocity at step k, ``v_k = v0 + k dt a``, keeps its component along its lane
    direction ``u_k`` (``tangents`` ``(T, 2)``, steps 1..T) only where that is positive:
    ``v'_k = v_k + max(0, -v_k . u_k) u_k`` (the lateral component kept), so the velocity
    shift is ``max(0, -v_k . u_k) u_k`` and the position at step k moves
    ``dt sum_{1<=m<k}`` of it (the first step moves ``dt v0`` whatever the action). With
    one direction ``u`` this is :func:`~.corrector.standstill_offsets` along ``u``."""
    steps = tangents.shape[0]
    k = np.arange(1, steps + 1, dtype=float)
    vel = np.asarray(velocity, float)[None, None] + (k * dt)[None, :, None] * acc[:, None]
    deficit = np.maximum(-(vel * tangents[None]).sum(axis=2), 0.0)  # (B, T)
    dv = deficit[..., None] * tangents[None]
    shift = np.zeros_like(dv)
    shift[:, 1:] = dt * np.cumsum(dv[:, :-1], axis=1)
    return shift, dv


def planar_self(solo: Game, actions: FloatArray, shift: FloatArray | float,
                dv: FloatArray | float) -> FloatArray:
    """A planar ego's ``J_self`` ``(B,)`` (agent 0 of ``solo``) with its positions and
    velocities moved by ``shift`` and ``dv`` ``(B, T, 2)`` (eq. 35 in its frames, with the
    corridor barrier in a curved game)."""
    par = solo.params[0]
    steps = solo.horizon_steps
    if solo.curved:
        fr = solo.frames
        pos, vel = frenet.rollout(fr, actions)
        pos, vel = pos[:, :, 0], vel[:, :, 0]
        tan, ref, lo, hi = fr.tan[:, 0], fr.ref[:, 0], fr.lo[:, 0], fr.hi[:, 0]
        w = float(fr.w_edge[0])
    else:
        r = solo._roll
        acc = actions @ r.amap  # (B, 2)
        pos = r.pos0[None, :, 0] + r.cpos[None, :, None] * acc[:, None]
        vel = r.vel0[None, :, 0] + r.cvel[None, :, None] * acc[:, None]
        tan, ref = np.tile(par[4:6], (steps, 1)), np.tile(par[6:8], (steps, 1))
        lo, hi, w = np.full(steps, -frenet.BIG), np.full(steps, frenet.BIG), 0.0
    pos = pos + shift
    vel = vel + dv
    nrm = np.stack([-tan[:, 1], tan[:, 0]], axis=1)
    dp = pos - ref[None]
    lon, lat = (dp * tan[None]).sum(axis=2), (dp * nrm[None]).sum(axis=2)
    vlon, vlat = (vel * tan[None]).sum(axis=2) - par[8], (vel * nrm[None]).sum(axis=2)
    over = np.maximum(lat - hi[None], 0.0) + np.maximum(lo[None] - lat, 0.0)
    out: FloatArray = (par[10] * lon * lon + par[11] * lat * lat + par[12] * vlon * vlon
                       + par[13] * vlat * vlat + w * over * over).sum(axis=1)
    return out


def final_speeds(scr: EgoScreen, actions: FloatArray) -> FloatArray:
    """The ego's speed ``(B,)`` at step T on its standstill motion."""
    acc = actions @ scr.solo._roll.amap
    t_end = scr.solo.horizon_steps * scr.solo.dt
    v = np.asarray(scr.ego.velocity, float)[None] + t_end * acc
    if scr.standstill:
        u = scr.tangents[-1]
        v = v - np.minimum(v @ u, 0.0)[:, None] * u
    out: FloatArray = np.hypot(v[:, 0], v[:, 1])
    return out


def stop_in_lane(scr: EgoScreen, actions: FloatArray, loss: FloatArray,
                 lines: Lines | None = None) -> int:
    """The grid action ``actions[k]`` an ego with no safe strategy takes: of those that
    keep it inside its corridor at steps 2..T on its standstill motion (and its
    rectangle on the road if ``scr.rectangle``, :meth:`~.corrector.EgoScreen.edge_margin`),
    the one with the most clearance from the others on their observed lines (``lines``:
    their positions ``(M, T, 2)`` at zero action and the safe distance(s), see
    :func:`line_clearance`), ties (within ``CLEAR_TIE``) by the least speed at step T
    (within ``SPEED_TIE``), then by the least ``loss``; without ``lines``, the least
    speed, then the least loss. If none keeps it inside, the one that stays deepest
    inside (least outside)."""
    edge = scr.edge_margin(actions, scr.shifts(actions))
    inside = np.flatnonzero(edge >= 0.0)
    if inside.size == 0:
        return int(np.argmax(edge))
    if lines is not None:
        clear = line_clearance(scr, lines, actions[inside])
        inside = inside[clear >= clear.max() - CLEAR_TIE]
    speed = final_speeds(scr, actions[inside])
    tied = inside[speed <= speed.min() + SPEED_TIE]
    return int(tied[np.argmin(loss[tied])])


def line_clearance(scr: EgoScreen, lines: Lines, actions: FloatArray) -> FloatArray:
    """The ego's least clearance ``(B,)`` [m] from the others over the horizon when it
    takes ``actions`` (on its standstill motion, at ``scr``'s constraint points) and they
    keep their observed lines: ``lines`` holds their zero-action rollout ``(M, T, 2)``
    (each at its speed along its lane; a cover's circle pairs as rows) and the safe
    distance(s) ``(M,)``, so the clearance is the gap between the cover circles less
    ``footprint_margin`` (the centre distance less ``safe_distance`` for point agents),
    with no reachable sets. Not the others' predicted strategies: in a head-on meeting
    the game can settle on either side (both swerve to their left, or both to their
    right), and an ego that makes room where the prediction expects the other to go
    meets it where it really goes (docs/results.md, seed 101 run 25)."""
    positions, need = lines
    m, steps = positions.shape[0], scr.solo.horizon_steps
    if m == 0:
        return np.full(actions.shape[0], np.inf)
    zeros = np.zeros((m, steps))
    screen = type(scr).build(scr.ego, scr.ego_cost, scr.solo, positions, zeros, zeros,
                             np.tile([1.0, 0.0], (m, 1)), need, scr.n_sub,
                             standstill=scr.standstill)
    _, each = screen.evaluate(actions, each=True)
    out: FloatArray = each.min(axis=1)
    return out


def road_margin(scr: EgoScreen, actions: FloatArray) -> FloatArray:
    """The least distance ``(B,)`` [m] the corners of the ego's rectangle keep inside its
    road (the corridor widened by ``edge_margin``) at steps 1..T on its standstill
    motion, the rectangle oriented by the simulator's heading rule
    (:func:`~.footprint.body_axis`): along the velocity above ``BODY_MIN_SPEED``, else
    along the lane. The motion from step k to k + 1 is oriented by ``v_k``, so step k's
    position is judged at the orientations of ``v_{k-1}`` and ``v_k`` (``v_0`` now): at
    heading ``phi`` to the lane the rectangle reaches ``L / 2 |sin phi| + W / 2 |cos
    phi|`` to either side of its centre, so a car that slides sideways at a crawl (90
    degrees, ``L / 2``) needs a wider road than one that drives along it (``W / 2``)."""
    ego, fr = scr.ego, scr.solo.frames
    pos, vel = frenet.rollout(fr, actions)
    pos, vel = pos[:, :, 0], vel[:, :, 0]  # (B, T, 2)
    shift = scr.shifts(actions)
    if shift is not None:
        pos = pos + shift
        if ego.model is not Model.PATH:
            vel = vel + scr.floored(actions)[1]
    lat = frenet.lateral(fr, pos[:, :, None, :])[:, :, 0]  # (B, T)
    tan = fr.tan[:, 0]
    nrm = np.stack([-tan[:, 1], tan[:, 0]], axis=1)
    now = np.broadcast_to(np.asarray(ego.velocity, float), (actions.shape[0], 1, 2))
    starts = np.concatenate([now, vel], axis=1)  # v_0 .. v_T
    lon = np.abs((starts[:, :, None] * tan[None, None]).sum(axis=3))  # (B, T + 1, T)
    side = np.abs((starts[:, :, None] * nrm[None, None]).sum(axis=3))
    speed = np.hypot(lon, side)
    moving = speed > BODY_MIN_SPEED
    safe = np.where(moving, speed, 1.0)
    reach = np.where(moving, 0.5 * ego.length * side / safe + 0.5 * ego.width * lon / safe,
                     0.5 * ego.width)  # (B, T + 1, T): v_j against step k's lane
    k = np.arange(tan.shape[0])
    ext = np.maximum(reach[:, k, k], reach[:, k + 1, k])  # v_{k-1} and v_k at step k
    margin = scr.ego_cost.edge_margin
    hi, lo = fr.hi[:, 0] + margin, fr.lo[:, 0] - margin
    out: FloatArray = np.minimum(hi[None] - lat - ext, lat - ext - lo[None]).min(axis=1)
    return out
