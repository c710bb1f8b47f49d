"""The geometry and the world of :mod:`.intersection_turns`: turning paths as polylines
(a straight approach, a quarter arc of a stated radius, a straight exit), the crossing's
drivable surface (two two-lane roads and their kerb fillets), and a world whose path
cars follow their polylines.

The crossing: two roads of two ``lane_width`` lanes meet at the origin, traffic keeps
right, so a car travelling along ``u`` keeps the lane centre ``lane_width / 2`` to the
right of the road's centreline (``r = (u_y, -u_x)``, the right normal). The surface is
``|x| <= h`` or ``|y| <= h`` (``h = lane_width``, the road's half width) and, at each of
the four corners, the fillet between the roads' edges cut by a kerb of radius
``curb_radius`` tangent to both (centre ``(+-(h + Rc), +-(h + Rc))``).

A turn by 90 degrees from the approach lane (direction ``u``) to the exit lane: a left
turn's arc has its centre ``R`` to the left of the approach lane and ends on the exit
lane ``{x . u = lane_width / 2}``, so it starts at ``lambda_0 = lane_width / 2 - R``
along the approach (the along-``u`` coordinate; 0 is the crossing road's centreline);
a right turn's ends on ``{x . u = -lane_width / 2}``, from ``lambda_0 = -lane_width / 2
- R``. With ``R_right = curb_radius + lane_width / 2`` the right turn is concentric with
its kerb, half a lane inside it.
"""

from __future__ import annotations

import math

import numpy as np

from pcpg_planner.core.game import FloatArray
from pcpg_planner.core.lanes import LanePath

from ..world import SimAgent, World

__all__ = ["PathWorld", "TurnGeometry", "off_surface", "turn_polyline"]

#: [rad] angle between the arc's polyline points at most (a chord of 12 m at 5 deg lies
#: within 12 (1 - cos 2.5 deg) = 11 mm of the arc)
ARC_STEP = math.radians(5.0)


def _right(u: FloatArray) -> FloatArray:
    return np.array([u[1], -u[0]])


class TurnGeometry:
    """One car's path: approach direction ``u``, ``turn`` in {"left", "straight",
    "right"}, the arc's ``radius``, ``lane_width``, the start ``distance`` before the
    crossing road's centreline (along ``u``) and the exit's straight length."""

    def __init__(self, u: tuple[float, float], turn: str, radius: float, lane_width: float,
                 distance: float, exit_length: float, spacing: float) -> None:
        self.u = np.asarray(u, float)
        self.turn = turn
        self.radius = radius
        self.lane_width = lane_width
        self.distance = distance
        self.exit_length = exit_length
        self.spacing = spacing

    @property
    def arc_start(self) -> float:
        """``lambda_0``, where the arc starts along the approach (straight: the exit
        length, no arc)."""
        half = 0.5 * self.lane_width
        if self.turn == "left":
            return half - self.radius
        if self.turn == "right":
            return -half - self.radius
        return math.inf

    @property
    def centre(self) -> FloatArray:
        """The arc's centre (nan for a straight path)."""
        u, r = self.u, _right(self.u)
        half = 0.5 * self.lane_width
        if self.turn == "left":
            return (half - self.radius) * r + self.arc_start * u
        if self.turn == "right":
            return (half + self.radius) * r + self.arc_start * u
        return np.full(2, math.nan)

    def exit_direction(self) -> FloatArray:
        u = self.u
        if self.turn == "left":
            return np.array([-u[1], u[0]])
        if self.turn == "right":
            return _right(u)
        return u.copy()


def _line(a: FloatArray, b: FloatArray, spacing: float) -> FloatArray:
    n = max(1, int(math.ceil(float(np.hypot(*(b - a))) / spacing)))
    t = np.linspace(0.0, 1.0, n + 1)[:, None]
    out: FloatArray = a + t * (b - a)
    return out


def turn_polyline(g: TurnGeometry) -> FloatArray:
    """The path's centreline ``(P, 2)`` from its start: the approach (points every
    ``spacing``), the quarter arc (every :data:`ARC_STEP` at most), the exit."""
    u, r = g.u, _right(g.u)
    half = 0.5 * g.lane_width
    start = half * r - g.distance * u
    if g.turn == "straight":
        end = half * r + (g.exit_length + g.lane_width) * u
        return _line(start, end, g.spacing)
    lam0 = g.arc_start
    a0 = half * r + lam0 * u
    approach = _line(start, a0, g.spacing)
    c = g.centre
    n_arc = int(math.ceil(0.5 * math.pi / ARC_STEP))
    sign = 1.0 if g.turn == "left" else -1.0
    phis = np.linspace(0.0, 0.5 * math.pi, n_arc + 1)[1:]
    rel0 = a0 - c  # from the centre to the arc's start
    cos, sin = np.cos(sign * phis), np.sin(sign * phis)
    arc = c + np.stack([cos * rel0[0] - sin * rel0[1], sin * rel0[0] + cos * rel0[1]],
                       axis=1)
    exit_dir = g.exit_direction()
    tail = _line(arc[-1], arc[-1] + g.exit_length * exit_dir, g.spacing)[1:]
    return np.concatenate([approach, arc, tail])


def off_surface(p: FloatArray, half_width: float, curb_radius: float) -> float:
    """How far [m] point ``p`` lies outside the crossing's drivable surface (0: on it):
    the distance to the nearer road strip, or, in a corner's fillet square, to the kerb
    circle (the surface's boundary there)."""
    ax, ay = abs(float(p[0])), abs(float(p[1]))
    h, rc = half_width, curb_radius
    if ax <= h or ay <= h:
        return 0.0
    strips = min(ax - h, ay - h)
    if ax >= h + rc or ay >= h + rc:
        return strips
    d = math.hypot(h + rc - ax, h + rc - ay)  # from the kerb circle's centre
    return 0.0 if d >= rc else min(strips, rc - d)


class PathWorld(World):
    """A :class:`World` whose path cars drive along their polylines: each keeps an arc
    length ``s`` and a speed ``v >= 0`` along its lane; a step is eq. 33 along the lane
    (``s += v dt``, ``v += a dt`` with ``a`` the command's component along the tangent,
    clipped to the box and cut at standstill), and the car is put at ``c(s)`` with its
    velocity ``v t(s)`` and heading ``t(s)``. Between two steps the recorded motion is the
    chord (the footprint metric's linear motion within a step)."""

    def __init__(self, agents: list[SimAgent], dt: float, accel_max: float,
                 paths: dict[str, LanePath]) -> None:
        super().__init__(agents, dt, accel_max)
        self.paths = paths
        self.arc = {a.id: paths[a.id].project(a.position)[0] for a in agents}

    def step(self, ego_command: FloatArray, others: dict[str, FloatArray]) -> None:
        for agent in self.agents:
            acc = np.asarray(ego_command if agent is self.ego else others[agent.id], float)
            lane = self.paths[agent.id]
            _, tan = lane.sample([self.arc[agent.id]])
            speed = max(0.0, float(agent.velocity @ tan[0]))
            along = float(np.clip(float(acc @ tan[0]), -self.accel_max, self.accel_max))
            along = max(along, -speed / self.dt)
            self.arc[agent.id] += speed * self.dt
            pts, tan = lane.sample([self.arc[agent.id]])
            agent.position = pts[0]
            agent.velocity = (speed + along * self.dt) * tan[0]
            agent.heading = tan[0]
        self.tick += 1
