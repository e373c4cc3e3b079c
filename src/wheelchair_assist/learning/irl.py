"""Maximum-entropy inverse reinforcement learning on an occupancy grid (Ziebart et al. 2008).

The user's trips are paths of grid cells; a path ``zeta`` to a goal has the probability
``P(zeta) ∝ exp(-theta . F(zeta))``, where ``F(zeta) = sum over moves of length * phi(cell entered)``
sums per-cell features ``phi`` (the first is 1, so ``F_0`` is the path length in m) and ``theta >= 0``
are the learned costs per metre. The model is solved per goal by soft value iteration (backward) and
its expected state visitation (forward), both vectorised over the grid; ``theta`` follows the gradient
of the demonstrations' log-likelihood, ``E_model[F] - F_demo`` per trip. Moves are the 8 neighbours
(no corner cutting past a blocked cell).

Soft values sum over every path, loops included, so they are finite only when each move costs more
than ``ln 8`` (there are 8 moves per cell): ``theta_0`` is kept above ``1.1 ln 8 / resolution``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..geometry import BoolArray, FloatArray, IntArray
from .grid import Grid

#: The 8 moves ``(d_row, d_col)`` in counter-clockwise order from +x (row = +y).
MOVES = np.array([[0, 1], [1, 1], [1, 0], [1, -1], [0, -1], [-1, -1], [-1, 0], [-1, 1]], dtype=np.int64)
#: World direction (rad) of each move.
MOVE_ANGLES = np.arctan2(MOVES[:, 0], MOVES[:, 1]).astype(float)
#: A finite stand-in for log(0) (no RuntimeWarning from inf - inf).
NEG = -1.0e12
#: Feature names of :func:`cell_features`: the constant (path length), and nearness to walls at two scales.
FEATURES = ("length", "near_wall_0.4m", "near_wall_1.2m")


def cell_features(grid: Grid) -> FloatArray:
    """``(K, N)`` per-cell features (:data:`FEATURES`): 1, ``exp(-d / 0.4)``, ``exp(-d / 1.2)`` of the
    distance ``d`` (m) to the nearest wall."""
    d = np.minimum(grid.wall_distance.reshape(-1), 1e3)
    return np.stack([np.ones_like(d), np.exp(-d / 0.4), np.exp(-d / 1.2)])


@dataclass(frozen=True, eq=False)
class GridMDP:
    """The deterministic grid world: ``target (8, N)`` is the cell each move reaches (-1: not allowed),
    ``length (8,)`` its length (m), ``features (K, N)`` the features of the cell entered."""

    grid: Grid
    target: IntArray
    length: FloatArray
    features: FloatArray
    names: tuple[str, ...] = FEATURES
    valid: BoolArray = field(init=False)
    _safe: IntArray = field(init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "valid", self.target >= 0)
        object.__setattr__(self, "_safe", np.maximum(self.target, 0))

    @property
    def n(self) -> int:
        return int(self.target.shape[1])

    @property
    def min_theta0(self) -> float:
        """The smallest cost per metre of the constant feature for which soft values are finite."""
        return 1.1 * math.log(8.0) / float(self.length.min())


def build_mdp(grid: Grid) -> GridMDP:
    """The 8-neighbour moves between free cells of ``grid`` and :func:`cell_features`."""
    h, w = grid.shape
    free = ~grid.blocked
    rows, cols = np.divmod(np.arange(h * w), w)
    target = np.full((8, h * w), -1, dtype=np.int64)
    for a, (dr, dc) in enumerate(MOVES):
        r2, c2 = rows + dr, cols + dc
        inside = (r2 >= 0) & (r2 < h) & (c2 >= 0) & (c2 < w)
        r2c, c2c = np.clip(r2, 0, h - 1), np.clip(c2, 0, w - 1)
        ok = inside & free.reshape(-1) & free[r2c, c2c]
        if dr != 0 and dc != 0:  # no corner cutting
            ok &= free[np.clip(rows + dr, 0, h - 1), cols] & free[rows, np.clip(cols + dc, 0, w - 1)]
        target[a] = np.where(ok, r2c * w + c2c, -1)
    length = grid.resolution * np.hypot(MOVES[:, 0], MOVES[:, 1]).astype(float)
    return GridMDP(grid, target, length, cell_features(grid))


def move_rewards(mdp: GridMDP, theta: FloatArray) -> FloatArray:
    """``(8, N)`` reward ``-length * theta . phi(entered cell)`` of each move (``NEG`` where not allowed)."""
    cost = np.asarray(theta, dtype=float) @ mdp.features
    return np.where(mdp.valid, -mdp.length[:, None] * cost[mdp._safe], NEG)


def _logsumexp0(q: FloatArray) -> FloatArray:
    m = q.max(axis=0)
    out = m + np.log(np.exp(q - m).sum(axis=0))
    return np.where(m <= 0.5 * NEG, NEG, out)


def soft_values(
    mdp: GridMDP,
    rewards: FloatArray,
    goal: BoolArray,
    *,
    init: FloatArray | None = None,
    tol: float = 1e-6,
    max_iter: int = 5000,
) -> tuple[FloatArray, FloatArray, int]:
    """Soft value iteration toward the absorbing ``goal (N,)`` cells: ``V(goal) = 0``,
    ``V(s) = log sum_a exp(r(s, a) + V(s'))``. Returns ``V (N,)`` (``NEG`` where the goal cannot be
    reached), ``Q (8, N)`` and the iterations used. ``init`` warm-starts ``V``."""
    g = np.asarray(goal, dtype=bool)
    v = np.full(mdp.n, NEG) if init is None else np.asarray(init, dtype=float).copy()
    v[g] = 0.0
    free = mdp.grid.free
    v[~free & ~g] = NEG
    q = rewards
    it = 0
    for it in range(1, max_iter + 1):  # noqa: B007 - the count is returned
        q = rewards + np.where(mdp.valid, v[mdp._safe], NEG)
        vn = _logsumexp0(q)
        vn[g] = 0.0
        vn[~free & ~g] = NEG
        live = vn > 0.5 * NEG
        delta = float(np.max(np.abs(vn[live] - v[live]))) if live.any() else 0.0
        v = vn
        if delta < tol:
            break
    return v, q, it


def soft_policy(q: FloatArray, v: FloatArray, goal: BoolArray) -> FloatArray:
    """``(8, N)`` move probabilities ``exp(Q(s, a) - V(s))``; zero at the goal and where it is unreachable."""
    live = (v > 0.5 * NEG) & ~np.asarray(goal, dtype=bool)
    pi = np.where(live[None, :], np.exp(np.minimum(q - v[None, :], 0.0)), 0.0)
    total = pi.sum(axis=0)
    return np.where(total > 0, pi / np.where(total > 0, total, 1.0), 0.0)


@dataclass(frozen=True, eq=False)
class Visitation:
    """The forward pass from a start distribution: expected ``visits (N,)`` of each cell (before reaching
    the goal), expected departures ``flows (8, N)`` by move, expected feature sums ``features (K,)``, the
    mass that reached the goal (``absorbed``, of 1) and the steps taken."""

    visits: FloatArray
    flows: FloatArray
    features: FloatArray
    absorbed: float
    steps: int


def visitation(
    mdp: GridMDP, pi: FloatArray, start: FloatArray, goal: BoolArray, *, max_steps: int = 2000, tol: float = 1e-5
) -> Visitation:
    """Propagate the normalised ``start (N,)`` distribution under the policy ``pi (8, N)`` until it is
    absorbed by ``goal (N,)`` (or ``max_steps``)."""
    g = np.asarray(goal, dtype=bool)
    d = np.asarray(start, dtype=float).copy()
    total0 = float(d.sum())
    if total0 <= 0.0:
        raise ValueError("the start distribution is empty")
    d /= total0
    absorbed = float(d[g].sum())
    d[g] = 0.0
    n = mdp.n
    visits = np.zeros(n)
    flows = np.zeros((8, n))
    entered = np.zeros(n)
    tgt = mdp.target[mdp.valid]
    lengths = np.broadcast_to(mdp.length[:, None], mdp.target.shape)[mdp.valid]
    steps = 0
    for steps in range(1, max_steps + 1):  # noqa: B007 - the count is returned
        visits += d
        f = pi * d[None, :]
        flows += f
        fv = f[mdp.valid]
        dn = np.bincount(tgt, weights=fv, minlength=n)
        entered += np.bincount(tgt, weights=fv * lengths, minlength=n)
        absorbed += float(dn[g].sum())
        dn[g] = 0.0
        d = dn
        if d.sum() < tol:
            break
    return Visitation(visits, flows, mdp.features @ entered, absorbed, steps)


def cell_path(grid: Grid, xy: FloatArray, goal: BoolArray | None = None) -> IntArray:
    """A trajectory ``(K, 2)`` (m) as a path of free cells in which each step is one of the 8 moves,
    cut at its first cell in ``goal`` when given."""
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    p = p[np.isfinite(p).all(axis=1)]
    if p.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    # Densify to a third of a cell so that consecutive cells are neighbours.
    step = grid.resolution / 3.0
    seg = np.hypot(*np.diff(p, axis=0).T) if p.shape[0] > 1 else np.zeros(0)
    dense = [p[:1]]
    for k, length in enumerate(seg):
        m = max(1, math.ceil(length / step))
        dense.append(p[k] + np.outer(np.arange(1, m + 1) / m, p[k + 1] - p[k]))
    cells = grid.free_cells(np.concatenate(dense, axis=0))
    keep = np.concatenate([[True], cells[1:] != cells[:-1]])
    cells = cells[keep]
    w = grid.shape[1]
    out = [int(cells[0])]
    for c in cells[1:]:
        # Fill gaps (a snap to free space can jump) by stepping cell by cell toward c.
        guard = 0
        while out[-1] != int(c) and guard < 10_000:
            r0, c0 = divmod(out[-1], w)
            r1, c1 = divmod(int(c), w)
            dr, dc = int(np.sign(r1 - r0)), int(np.sign(c1 - c0))
            nxt = grid.snap(np.array([(r0 + dr) * w + (c0 + dc)]))[0]
            if nxt == out[-1]:
                break
            out.append(int(nxt))
            guard += 1
    path = np.asarray(out, dtype=np.int64)
    if goal is not None and path.size:
        hit = np.flatnonzero(np.asarray(goal, dtype=bool)[path])
        if hit.size:
            path = path[: hit[0] + 1]
    return path


def path_features(mdp: GridMDP, path: IntArray) -> FloatArray:
    """``F (K,)``: the sum over the path's steps of the step's length (m) times the entered cell's features."""
    p = np.asarray(path, dtype=np.int64)
    if p.size < 2:
        return np.zeros(mdp.features.shape[0])
    w = mdp.grid.shape[1]
    r, c = np.divmod(p, w)
    step = mdp.grid.resolution * np.hypot(np.diff(r), np.diff(c))
    return np.asarray(mdp.features[:, p[1:]] @ step)


@dataclass(frozen=True, eq=False)
class GoalTask:
    """The demonstrations of one goal: its cells ``goal (N,)``, the start counts ``start (N,)``, the
    summed features of its demonstrations ``demo_features (K,)`` and how many there are."""

    goal: BoolArray
    start: FloatArray
    demo_features: FloatArray
    demos: int


@dataclass(frozen=True, eq=False)
class MaxEntFit:
    """The learned costs ``theta (K,)`` (per metre, for :data:`FEATURES`) and the mean log-likelihood
    per demonstration after each iteration."""

    theta: FloatArray
    log_likelihood: tuple[float, ...]
    iterations: int
    values: tuple[FloatArray, ...] = ()


def fit_maxent(
    mdp: GridMDP,
    tasks: Sequence[GoalTask],
    *,
    iterations: int = 40,
    learning_rate: float = 0.15,
    theta0: FloatArray | None = None,
) -> MaxEntFit:
    """Fit ``theta`` by gradient ascent (Adam, on ``log theta``) of the demonstrations' log-likelihood
    ``sum_d (-theta . F_d - V_goal(start_d))``; the gradient is ``E_model[F] - F_demo``."""
    tasks = [t for t in tasks if t.demos > 0 and t.start.sum() > 0 and t.goal.any()]
    if not tasks:
        raise ValueError("no demonstrations to learn from")
    k = mdp.features.shape[0]
    floor = np.zeros(k)
    floor[0] = mdp.min_theta0
    theta = (
        np.asarray(theta0, dtype=float).copy()
        if theta0 is not None
        else np.concatenate([[2.0 * floor[0]], np.ones(k - 1)])
    )
    w = np.log(np.maximum(theta - floor, 1e-6))
    m1, m2 = np.zeros(k), np.zeros(k)
    total = sum(t.demos for t in tasks)
    lls: list[float] = []
    warm: list[FloatArray | None] = [None] * len(tasks)
    it = 0
    for it in range(1, iterations + 1):
        theta = floor + np.exp(w)
        rewards = move_rewards(mdp, theta)
        grad = np.zeros(k)
        ll = 0.0
        for i, t in enumerate(tasks):
            v, q, _ = soft_values(mdp, rewards, t.goal, init=warm[i])
            warm[i] = v
            vis = visitation(mdp, soft_policy(q, v, t.goal), t.start, t.goal)
            grad += t.demos * vis.features - t.demo_features
            start = t.start / t.start.sum()
            ll += float(-theta @ t.demo_features - t.demos * (start @ v))
        lls.append(ll / total)
        g = grad / total * (theta - floor)  # chain rule through theta = floor + exp(w)
        m1 = 0.9 * m1 + 0.1 * g
        m2 = 0.999 * m2 + 0.001 * g * g
        step = learning_rate * (m1 / (1 - 0.9**it)) / (np.sqrt(m2 / (1 - 0.999**it)) + 1e-12)
        w = w + step
    theta = floor + np.exp(w)
    return MaxEntFit(theta, tuple(lls), it, tuple(v for v in warm if v is not None))


__all__ = [
    "FEATURES",
    "MOVES",
    "MOVE_ANGLES",
    "NEG",
    "GoalTask",
    "GridMDP",
    "MaxEntFit",
    "Visitation",
    "build_mdp",
    "cell_features",
    "cell_path",
    "fit_maxent",
    "move_rewards",
    "path_features",
    "soft_policy",
    "soft_values",
    "visitation",
]
