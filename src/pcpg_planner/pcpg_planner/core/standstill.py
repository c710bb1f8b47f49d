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
by the least loss: the ego stops in its lane and the others, who see it, pass it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from . import frenet
from .game import FloatArray, Game

if TYPE_CHECKING:
    from .corrector import EgoScreen

__all__ = ["final_speeds", "floor_motion", "planar_self", "stop_in_lane"]

#: two final speeds closer than this [m/s] are tied (then the least loss decides)
SPEED_TIE = 1e-6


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


def stop_in_lane(scr: EgoScreen, actions: FloatArray, loss: FloatArray) -> int:
    """The grid action ``actions[k]`` an ego with no safe strategy takes: of those that
    keep it inside its corridor at steps 2..T on its standstill motion, the one with the
    least speed at step T, ties (within ``SPEED_TIE``) by the least ``loss``; if none
    keeps it inside, the one that stays deepest inside (least outside)."""
    edge = scr.edge_margin(actions, scr.shifts(actions))
    inside = np.flatnonzero(edge >= 0.0)
    if inside.size == 0:
        return int(np.argmax(edge))
    speed = final_speeds(scr, actions[inside])
    tied = inside[speed <= speed.min() + SPEED_TIE]
    return int(tied[np.argmin(loss[tied])])
