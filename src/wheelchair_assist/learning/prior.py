"""The learned goal prior ``P(X_i | X_t)`` and the way to each goal, from maximum-entropy IRL.

For each learned goal ``g``, the IRL model (:mod:`.irl`) with the learned costs gives the soft-optimal
policy toward ``g`` and, from where the user's trips to ``g`` started, the expected number of times a
trip to ``g`` leaves each cell in each of the 8 directions, ``F_g(s, a)``. For the chair at cell ``s``
with heading ``theta``,

    P(g | s, theta) = p_g S_g / (sum_h p_h S_h + p_other u),   S_g = sum_a w_a(theta) F_g(s, a),

with ``p_g`` the share of trips that went to ``g`` (``p_other`` the share that went elsewhere, one
pseudo-trip added), ``w_a ∝ max(0, cos(theta - a))^2`` the heading's weights over the directions, and
``u`` the density of a trip spread uniformly over the free cells: where the user's trips to a goal do
not pass, the prior falls back to "elsewhere" (the random goal). Goals within ``exclude_radius`` of the
chair get 0 (the user is leaving them).

The model also gives, for each cell and goal, a *waypoint*: the farthest cell of the most likely path
to the goal within ``lookahead`` m that the chair sees in a straight line (the goal itself once it is
in sight). Its bearing replaces the straight bearing in the likelihood (a goal in the next room is
reached through the door) and the assistant plans to it.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..geometry import BoolArray, FloatArray, IntArray
from .grid import Grid
from .irl import MOVE_ANGLES, NEG, build_mdp, move_rewards, soft_policy, soft_values, visitation


@dataclass(frozen=True)
class GoalOrigins:
    """Where the trips to one goal started: ``positions (M, 2)`` (m) and ``counts (M,)``."""

    positions: FloatArray
    counts: FloatArray


def goal_cells(grid: Grid, xy: FloatArray, radius: float) -> BoolArray:
    """``(N,)`` free cells whose centre is within ``radius`` m of ``xy`` (at least the nearest free one)."""
    centres = grid.centres()
    mask = (np.hypot(centres[:, 0] - xy[0], centres[:, 1] - xy[1]) <= radius) & grid.free
    mask[grid.free_cells(np.asarray(xy, dtype=float)[:2])[0]] = True
    return np.asarray(mask, dtype=bool)


def carrot_table(
    grid: Grid, nxt: IntArray, goal: BoolArray, goal_pose: FloatArray, lookahead: float, min_reach: float = 1.0
) -> FloatArray:
    """``(N, 3)`` waypoints: from each cell, follow ``nxt`` (the most likely next cell) and keep the
    farthest cell within ``lookahead`` m such that it and every cell before it are in straight sight
    (no wall cell on the way); at least the first cell ``min_reach`` m away (a waypoint the planner
    would count as reached at once is no use); the goal pose once the path reaches ``goal``. The heading
    is the path's."""
    n = grid.size
    centres = grid.centres()
    walls = grid.walls.reshape(-1)
    steps = math.ceil(1.6 * lookahead / grid.resolution) + 1
    samples = max(2, math.ceil(lookahead / (0.4 * grid.resolution)))
    frac = np.linspace(0.0, 1.0, samples)
    here = np.arange(n)
    cur = here.copy()
    best = here.copy()
    far = np.full(n, -1, dtype=np.int64)
    ok = np.ones(n, dtype=bool)
    for _ in range(steps):
        cur = nxt[cur]
        d = centres[cur] - centres[here]
        dist = np.hypot(d[:, 0], d[:, 1])
        pts = centres[here][:, None, :] + frac[None, :, None] * d[:, None, :]
        cells = grid.cells(pts.reshape(-1, 2)).reshape(n, samples)
        sight = ((cells >= 0) & ~walls[np.maximum(cells, 0)]).all(axis=1)
        ok &= sight & (dist <= lookahead)
        best = np.where(ok, cur, best)
        far = np.where((far < 0) & ((dist >= min_reach) | goal[cur]), cur, far)
    near = np.hypot(*(centres[best] - centres[here]).T) < min_reach
    best = np.where(near & (far >= 0) & ~goal[best], far, best)
    out = np.empty((n, 3))
    out[:, :2] = centres[best]
    ahead = centres[nxt[best]] - centres[best]
    moving = np.hypot(ahead[:, 0], ahead[:, 1]) > 1e-9
    back = centres[best] - centres[here]
    out[:, 2] = np.where(moving, np.arctan2(ahead[:, 1], ahead[:, 0]), np.arctan2(back[:, 1], back[:, 0]))
    at_goal = goal[best]
    out[at_goal] = np.asarray(goal_pose, dtype=float)[:3]
    return out


@dataclass(frozen=True, eq=False)
class LearnedGoalModel:
    """A :class:`~wheelchair_assist.intention.GoalModel` learned from a user's trips (see the module).

    ``goals (G, 3)`` and their ``names``; ``p_goal (G,)`` and ``p_other`` the trip shares; ``flows
    (G, 8, N)`` expected departures per trip; ``carrots (G, N, 3)`` the waypoints; ``other_density`` the
    uniform floor ``u``. A query goal is the model's goal when within ``match_radius`` m of it; others get
    the linear distance prior over ``fallback_range`` m, the straight bearing and no waypoint. A waypoint
    is kept (hysteresis) while the chair is more than ``hold`` m from it and the new one is within
    ``jump`` m of it.
    """

    grid: Grid
    goals: FloatArray
    names: tuple[str, ...]
    p_goal: FloatArray
    p_other: float
    flows: FloatArray
    carrots: FloatArray
    other_density: float
    goal_radius: float = 0.5
    match_radius: float = 0.5
    exclude_radius: float = 0.6
    hold: float = 1.2
    jump: float = 1.5
    fallback_range: float = 3.0

    def _cell(self, pose: FloatArray) -> int:
        return int(self.grid.free_cells(np.asarray(pose, dtype=float).reshape(-1)[:2])[0])

    def match(self, goals: FloatArray) -> IntArray:
        """Index of the model's goal for each query goal ``(M, 2+)``; -1 when none is within ``match_radius``."""
        q = np.atleast_2d(np.asarray(goals, dtype=float))
        if q.shape[0] == 0 or self.goals.shape[0] == 0:
            return np.full(q.shape[0], -1, dtype=np.int64)
        d = np.hypot(q[:, None, 0] - self.goals[None, :, 0], q[:, None, 1] - self.goals[None, :, 1])
        k = np.argmin(d, axis=1)
        return np.where(d[np.arange(q.shape[0]), k] <= self.match_radius, k, -1).astype(np.int64)

    def table(self, pose: FloatArray) -> FloatArray:
        """``(G,)`` ``P(g | pose)`` for the model's goals (the rest, ``1 - sum``, is "elsewhere")."""
        p = np.asarray(pose, dtype=float).reshape(3)
        c = self._cell(p)
        w = np.maximum(0.0, np.cos(p[2] - MOVE_ANGLES)) ** 2
        w /= w.sum()
        score = self.p_goal * (self.flows[:, :, c] @ w)
        near = np.hypot(self.goals[:, 0] - p[0], self.goals[:, 1] - p[1]) < self.exclude_radius
        score = np.where(near, 0.0, score)
        return np.asarray(score / (score.sum() + self.p_other * self.other_density))

    def prior(self, pose: FloatArray, goals: FloatArray) -> FloatArray:
        p = np.asarray(pose, dtype=float).reshape(3)
        g = np.asarray(goals, dtype=float).reshape(-1, 3)
        m = self.match(g)
        d = np.hypot(g[:, 0] - p[0], g[:, 1] - p[1])
        fallback = np.maximum(0.0, 1.0 - d / self.fallback_range)
        return np.asarray(np.where(m >= 0, self.table(p)[np.maximum(m, 0)], fallback)) if g.shape[0] else np.zeros(0)

    def carrot(self, pose: FloatArray, index: int) -> FloatArray:
        """The waypoint ``(3,)`` toward the model's goal ``index`` from ``pose``."""
        return np.asarray(self.carrots[index, self._cell(pose)].copy())

    def bearings(self, pose: FloatArray, goals: FloatArray) -> FloatArray:
        p = np.asarray(pose, dtype=float).reshape(3)
        g = np.asarray(goals, dtype=float).reshape(-1, 3)
        m = self.match(g)
        out = np.full(g.shape[0], np.nan)
        for i, k in enumerate(m):
            if k < 0:
                continue
            c = self.carrot(p, int(k))
            dx, dy = c[0] - p[0], c[1] - p[1]
            out[i] = math.atan2(dy, dx) if math.hypot(dx, dy) > 0.5 * self.grid.resolution else c[2]
        return out

    def waypoint(self, pose: FloatArray, goal: FloatArray, previous: FloatArray | None) -> FloatArray | None:
        k = int(self.match(np.asarray(goal, dtype=float).reshape(1, -1))[0])
        if k < 0:
            return None
        p = np.asarray(pose, dtype=float).reshape(3)
        new = self.carrot(p, k)
        if np.allclose(new[:2], self.goals[k, :2]):
            return np.asarray(goal, dtype=float).reshape(3).copy()
        if previous is not None:
            prev = np.asarray(previous, dtype=float).reshape(3)
            far = math.hypot(prev[0] - p[0], prev[1] - p[1]) > self.hold
            if far and math.hypot(new[0] - prev[0], new[1] - prev[1]) < self.jump:
                return prev.copy()
        return new


def build_goal_model(
    grid: Grid,
    goals: FloatArray,
    names: Sequence[str],
    visits: Sequence[int],
    origins: Sequence[GoalOrigins],
    theta: FloatArray,
    *,
    trips: int,
    mean_leg: float,
    goal_radius: float = 0.5,
    lookahead: float = 3.0,
    match_radius: float = 0.5,
    exclude_radius: float = 0.6,
) -> LearnedGoalModel:
    """The :class:`LearnedGoalModel` of learned costs ``theta`` on ``grid``: for each goal ``(G, 3)``
    the soft policy, the directional visitation from its trips' ``origins`` and the waypoint table.
    ``trips`` is the number of trips in the logs (to any place), ``mean_leg`` their mean length (m)."""
    mdp = build_mdp(grid)
    rewards = move_rewards(mdp, np.asarray(theta, dtype=float))
    g = np.asarray(goals, dtype=float).reshape(-1, 3)
    n = grid.size
    flows = np.zeros((g.shape[0], 8, n))
    carrots = np.zeros((g.shape[0], n, 3))
    for i in range(g.shape[0]):
        mask = goal_cells(grid, g[i, :2], goal_radius)
        v, q, _ = soft_values(mdp, rewards, mask)
        pi = soft_policy(q, v, mask)
        start = np.zeros(n)
        o = origins[i]
        if o.positions.shape[0]:
            np.add.at(start, grid.free_cells(o.positions), o.counts)
        if start.sum() > 0:
            flows[i] = visitation(mdp, pi, start, mask).flows
        best = np.argmax(np.where(mdp.valid, q, 2.0 * NEG), axis=0)
        nxt = mdp.target[best, np.arange(n)]
        nxt = np.where((nxt >= 0) & (v > 0.5 * NEG) & ~mask, nxt, np.arange(n))
        carrots[i] = carrot_table(grid, nxt, mask, g[i], lookahead)
    total = max(0, int(trips))
    vis = np.asarray(visits, dtype=float)
    p_goal = vis / (total + 1.0)
    p_other = max(0.0, total - float(vis.sum()) + 1.0) / (total + 1.0)
    free = max(1, int(grid.free.sum()))
    density = (max(mean_leg, grid.resolution) / grid.resolution) / (8.0 * free)
    return LearnedGoalModel(
        grid, g, tuple(names), p_goal, p_other, flows, carrots, density, goal_radius, match_radius, exclude_radius
    )


__all__ = ["GoalOrigins", "LearnedGoalModel", "build_goal_model", "carrot_table", "goal_cells"]
