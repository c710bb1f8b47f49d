"""Curved lanes and road edges: each agent's cost in per-step Frenet frames, the path
model along its polyline, and the corridor barrier.

A game whose agents all keep straight lanes without edges is computed by
:class:`~.game.Game` as before (one frame per agent, the closed-form rollout). A game
with a polyline lane (:class:`~.lanes.LanePath`) anywhere is computed here, for all its
agents, from :class:`Frames`, fixed per game:

* each agent's expected arc lengths ``s_k = s_0 + k dt v``, ``s_0`` its projection on
  its centreline and ``v = max(0, v_0 . t(s_0))`` its current speed along it (the
  zero-action continuation of eq. 33);
* the cost frame of step ``k``: the tangent ``u_k = t(s_k)``, the normal
  ``n_k = rot90(u_k)`` and the reference point ``p_d,k = c(s_k) + offset n_k - s_k u_k``,
  so ``(p_k - p_d,k) . n_k`` is the lateral offset from the kept line and
  ``(p_k - p_d,k) . u_k`` the arc length; ``J_self`` is eq. 35's quadratic form in that
  frame, step by step, and still a quadratic in the action (the frames do not depend on
  it);
* the path model along the polyline: with the unit chord directions
  ``m_j = (c(s_{j+1}) - c(s_j)) / |.|`` fixed per game,
  ``p_k = p_0 + dt sum_{j<k} (v_s + j dt a) m_j`` and ``v_k = (v_s + k dt a) u_k``
  (``v_s = v_0 . t(s_0)``), still linear in the scalar action ``a``; a straight lane gives
  eq. 33's ``p_0 + k dt v_0 + dt^2 k (k - 1) / 2 a u`` (up to rounding). Following the
  chords of the expected points, the model is on the polyline at ``a = 0`` and off by
  about ``ds * ds / R`` where an action changes the progress by ``ds`` on a curve of
  radius ``R`` (tests/core/test_frenet.py, a 60 m arc at 10 m/s over the default 2 s
  horizon: 6 mm at a = 0 and 0.61 m at +3 m/s^2, where the straight model is 3.3 m and
  5.0 m off; tools/frenet_arc.py). A planar agent's rollout is eq. 33's, whatever its lane.
* the corridor: with the edges ``left_k``, ``right_k`` of the lane at ``s_k`` and the
  agent's ``edge_margin``, the lateral offset ``l_k`` must stay in
  ``[-right_k + margin - offset, left_k - margin - offset]``; beyond it, ``J_self`` adds
  ``edge_weight * excess^2`` per step (zero inside: no edges, or a trajectory inside its
  corridor, costs exactly what it did). The corrector's safe best response keeps the same
  bounds as hard constraints (linear in the action: ``l_k = l0_k + (G_k a) . n_k``).

The game stays an exact potential game: the barrier, like the tracking terms, is a
function of agent ``i``'s own trajectory only, so it is part of ``J_self_i``; then
``J_i - F = -sum_{j != i} theta_j J_self_j - sum_{j<k; j,k != i} J_jk`` does not depend
on ``a_i`` (Theorem 1, eq. 10; tests/core/test_frenet.py checks it numerically).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .footprint import cover_pairs

if TYPE_CHECKING:
    from .game import Game
    from .lanes import LanePath

FloatArray = NDArray[np.float64]

__all__ = ["BIG", "FRAME_COLUMNS", "Frames", "bulge", "cas_frames", "frames_of", "lateral",
           "pair_terms", "rollout", "self_costs"]

#: Columns of :func:`cas_frames`, one row per agent and step (the CasADi parameters):
#: a path agent's zero-action position and action direction, zero-action velocity and
#: action direction; every agent's tangent, reference point, lateral bounds, edge weight
FRAME_COLUMNS = ("p0x", "p0y", "gx", "gy", "v0x", "v0y", "gvx", "gvy", "ux", "uy",
                 "pdx", "pdy", "lo", "hi", "w_edge")
N_FRAME = len(FRAME_COLUMNS)
#: a lateral bound that is never reached [m] (no edge): finite, so 0 * bound stays 0
BIG = 1e9


class Frames(NamedTuple):
    """The per-game constants of a curved game (see the module notes)."""

    pos0: FloatArray  #: (T, N, 2) zero-action positions
    vel0: FloatArray  #: (T, N, 2) zero-action velocities
    gpos: FloatArray  #: (T, n_actions, 2N) joint action -> position offsets at step k
    gvel: FloatArray  #: (T, n_actions, 2N) joint action -> velocity offsets at step k
    tan: FloatArray  #: (T, N, 2) cost-frame tangents u_k
    ref: FloatArray  #: (T, N, 2) reference points p_d,k
    lo: FloatArray  #: (T, N) lower bound of the lateral offset (-BIG: none)
    hi: FloatArray  #: (T, N) upper bound (BIG: none)
    w_edge: FloatArray  #: (N,) edge weights
    gdir: FloatArray  #: (T, N, 2) a path agent's position offset per unit action (else 0)
    gvdir: FloatArray  #: (T, N, 2) its velocity offset per unit action (else 0)
    arc: FloatArray  #: (T, N) expected arc lengths s_k on each polyline (NaN: a line)

    @property
    def nrm(self) -> FloatArray:
        t = self.tan
        return np.stack([-t[..., 1], t[..., 0]], axis=-1)


def _agent_frame(game: Game, i: int, k: FloatArray) -> tuple[FloatArray, ...]:
    """One agent's tangents, reference points, bounds and path-model chords."""
    a, c = game.agents[i], game.costs[i]
    steps = k.size
    lane = a.lane
    if lane is None:  # a straight lane, one frame
        tan = np.repeat(a.heading[None], steps, axis=0)
        ref = np.repeat(np.asarray(a.lane_point, float)[None], steps, axis=0)
        chords = np.repeat(a.heading[None], steps, axis=0)
        return tan, ref, np.full(steps, -BIG), np.full(steps, BIG), chords, np.full(
            steps, np.nan)
    s0, _ = lane.project(a.position)
    _, t0 = lane.sample([s0])
    speed = max(0.0, float(a.velocity @ t0[0]))
    s = s0 + np.concatenate([[0.0], k]) * game.dt * speed  # s_0 .. s_T
    pts, tans = lane.sample(s)
    nrm = np.stack([-tans[:, 1], tans[:, 0]], axis=1)
    ref = pts + lane.offset * nrm - s[:, None] * tans
    step = np.diff(pts, axis=0)
    length = np.hypot(step[:, 0], step[:, 1])
    chords = np.where(length[:, None] > 1e-9, step / np.maximum(length, 1e-12)[:, None],
                      tans[:-1])
    left, right = lane.edges_at(s[1:])
    margin = c.edge_margin
    hi = np.where(np.isfinite(left), left - margin - lane.offset, BIG)
    lo = np.where(np.isfinite(right), -right + margin - lane.offset, -BIG)
    mid = 0.5 * (hi + lo)
    narrow = lo > hi  # narrower than two margins: the barrier keeps the middle
    hi, lo = np.where(narrow, mid, hi), np.where(narrow, mid, lo)
    return tans[1:], ref[1:], lo, hi, chords, s[1:]


def frames_of(game: Game) -> Frames:
    """The :class:`Frames` of a game (any lanes; straight ones get a constant frame)."""
    n, na, steps, dt = game.n_agents, game.n_actions, game.horizon_steps, game.dt
    k = np.arange(1, steps + 1, dtype=float)
    pos0 = np.zeros((steps, n, 2))
    vel0 = np.zeros((steps, n, 2))
    gpos = np.zeros((steps, na, n, 2))
    gvel = np.zeros((steps, na, n, 2))
    tan = np.zeros((steps, n, 2))
    ref = np.zeros((steps, n, 2))
    gdir = np.zeros((steps, n, 2))
    gvdir = np.zeros((steps, n, 2))
    lo = np.zeros((steps, n))
    hi = np.zeros((steps, n))
    arc = np.zeros((steps, n))
    start = 0
    for i, a in enumerate(game.agents):
        tan[:, i], ref[:, i], lo[:, i], hi[:, i], chords, arc[:, i] = _agent_frame(game, i, k)
        if a.model.dim == 2:  # planar: eq. 33 in the world frame
            pos0[:, i] = a.position + (k * dt)[:, None] * a.velocity
            vel0[:, i] = a.velocity
            for d in range(2):
                gpos[:, start + d, i, d] = dt * dt * k * (k - 1) / 2
                gvel[:, start + d, i, d] = k * dt
            start += 2
            continue
        if a.lane is not None:
            _, t0 = a.lane.sample([a.lane.project(a.position)[0]])
            v_s = float(a.velocity @ t0[0])
        else:
            v_s = a.speed_along
        # p_k = p_0 + dt sum_{j<k} (v_s + j dt a) m_j
        cum_m = np.cumsum(chords, axis=0)  # sum_{j<=k-1} m_j, k = 1..T
        jm = np.arange(steps, dtype=float)[:, None] * chords
        cum_jm = np.cumsum(jm, axis=0)
        pos0[:, i] = a.position + dt * v_s * cum_m
        gdir[:, i] = dt * dt * cum_jm
        gvdir[:, i] = (k * dt)[:, None] * tan[:, i]
        gpos[:, start, i] = gdir[:, i]
        gvel[:, start, i] = gvdir[:, i]
        vel0[:, i] = v_s * tan[:, i]
        start += 1
    w = np.array([c.edge_weight for c in game.costs], dtype=float)
    out = Frames(pos0, vel0, gpos.reshape(steps, na, 2 * n), gvel.reshape(steps, na, 2 * n),
                 tan, ref, lo, hi, w, gdir, gvdir, arc)
    for arr in out:
        arr.setflags(write=False)
    return out


def bulge(lane: LanePath, s: FloatArray, half: FloatArray, samples: int = 9) -> FloatArray:
    """How far a lane strays from its tangent over ``|sigma| <= half`` around each arc
    length ``s`` [m]: the largest distance of ``c(s + sigma)`` from ``c(s) + sigma t(s)``
    (0 on a straight piece, about ``half^2 / (2 R)`` on an arc of radius ``R``), so a
    path agent's reachable segment along its tangent, inflated by it, holds the lane's
    curve (``samples`` points of each side)."""
    s = np.asarray(s, float).reshape(-1)
    half = np.asarray(half, float).reshape(-1)
    sigma = np.linspace(-1.0, 1.0, 2 * samples + 1)[None] * half[:, None]  # (K, S)
    centre, tan = lane.sample(s)
    pts, _ = lane.sample((s[:, None] + sigma).reshape(-1))
    off = pts.reshape(s.size, -1, 2) - centre[:, None] - sigma[..., None] * tan[:, None]
    out: FloatArray = np.hypot(off[..., 0], off[..., 1]).max(axis=1)
    return out


def rollout(fr: Frames, x: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Positions and velocities ``(B, T, N, 2)`` of joint actions ``(B, n_actions)``."""
    steps, n = fr.pos0.shape[0], fr.pos0.shape[1]
    b = x.shape[0]
    dp = np.einsum("ba,tam->btm", x, fr.gpos).reshape(b, steps, n, 2)
    dv = np.einsum("ba,tam->btm", x, fr.gvel).reshape(b, steps, n, 2)
    return fr.pos0[None] + dp, fr.vel0[None] + dv


def lateral(fr: Frames, pos: FloatArray) -> FloatArray:
    """Lateral offsets ``(B, T, N)`` from each agent's kept line at each step."""
    dp = pos - fr.ref[None]
    nrm = fr.nrm
    out: FloatArray = dp[..., 0] * nrm[None, ..., 0] + dp[..., 1] * nrm[None, ..., 1]
    return out


def self_costs(game: Game, fr: Frames, x: FloatArray) -> FloatArray:
    """``J_self`` ``(B, N)`` of joint actions: eq. 35 in the per-step frames plus the
    corridor barrier."""
    pos, vel = rollout(fr, x)
    par = game.params
    tan, nrm = fr.tan[None], fr.nrm[None]
    dp = pos - fr.ref[None]
    lon = dp[..., 0] * tan[..., 0] + dp[..., 1] * tan[..., 1]
    lat = dp[..., 0] * nrm[..., 0] + dp[..., 1] * nrm[..., 1]
    vlon = vel[..., 0] * tan[..., 0] + vel[..., 1] * tan[..., 1] - par[:, 8]
    vlat = vel[..., 0] * nrm[..., 0] + vel[..., 1] * nrm[..., 1]
    out = (par[:, 10] * lon * lon + par[:, 11] * lat * lat + par[:, 12] * vlon * vlon
           + par[:, 13] * vlat * vlat)
    over = np.maximum(lat - fr.hi[None], 0.0) + np.maximum(fr.lo[None] - lat, 0.0)
    out = out + fr.w_edge * over * over
    total: FloatArray = out.sum(axis=1)
    return total


def pair_terms(game: Game, fr: Frames, x: FloatArray) -> FloatArray:
    """``J_ij`` of each unordered pair ``i < j``, ``(B, P)``."""
    pc = game._pairc
    if not pc.pi.size:
        return np.zeros((x.shape[0], 0))
    pos, _ = rollout(fr, x)
    d = pos[:, :, pc.pi] - pos[:, :, pc.pj]  # (B, T, P, 2)
    if game.covered:  # (B, T, P, C, 2): the circle pairs (core/footprint.py)
        offs = game.cover[0]
        d = cover_pairs(d, offs[pc.pi], offs[pc.pj])
    d2 = d[..., 0] * d[..., 0] + d[..., 1] * d[..., 1]
    out: FloatArray = (game.comfort_distance**2 / (d2 + game.delta)).sum(axis=1)
    if game.covered:  # the mean over each pair's circle pairs
        out = out.mean(axis=2)
    return out


def cas_frames(fr: Frames) -> FloatArray:
    """``(N, T, N_FRAME)`` per-agent, per-step parameters in :data:`FRAME_COLUMNS` order
    (a path agent's action directions; a planar agent's entries there are unused)."""
    steps, n = fr.pos0.shape[0], fr.pos0.shape[1]
    out = np.zeros((n, steps, N_FRAME))
    out[:, :, 0:2] = np.transpose(fr.pos0, (1, 0, 2))
    out[:, :, 2:4] = np.transpose(fr.gdir, (1, 0, 2))
    out[:, :, 4:6] = np.transpose(fr.vel0, (1, 0, 2))
    out[:, :, 6:8] = np.transpose(fr.gvdir, (1, 0, 2))
    out[:, :, 8:10] = np.transpose(fr.tan, (1, 0, 2))
    out[:, :, 10:12] = np.transpose(fr.ref, (1, 0, 2))
    out[:, :, 12] = fr.lo.T
    out[:, :, 13] = fr.hi.T
    out[:, :, 14] = fr.w_edge[:, None]
    return out
