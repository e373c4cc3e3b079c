"""A space-time lattice: the chair's own motions searched against where people will be.

RiskRRT scores a branch by the probability that it touches anyone, with each walker's predicted
position blurred more the further ahead it lies; in a crowd every branch a few seconds long then sums
past ``risk_max`` and the planner has no path, although a chair that knows only what ours knows (each
person's position and velocity now) could get through by replanning (``oracle --predictive``). This
planner asks that chair's question with the real chair's motions: a beam search over layers of
``step`` seconds, each layer every state's motion primitives (a target speed and turn rate reached
within the chair's accelerations, in ``substeps``), kept where

- the chair's disc keeps ``margin + margin_rate * tau`` m (up to ``margin_max``) off each person's
  constant-velocity prediction at every sub-step (no blur: the plan is remade every cycle), or, where
  it is already nearer than that, gets no nearer;
- the static risk (laser points and walls, :class:`RiskModel`'s) stays at most ``static_max``, or no
  worse than where the chair is (with the defaults a gap narrower than about 1.23 m for the 0.45 m
  disc is closed to it until the chair is in it: the shipped 1.1 m doorway is);

with a cost of the time taken plus ``w_social`` times the social risk of the states passed (personal
and interaction spaces as RiskRRT's social risk, so spaces are skirted when they can be). States are
merged by cell, heading and speed, and the ``beam`` cheapest by cost plus the straight time to the goal
are kept per layer. The path is the branch to the deepest layer's state with the least cost plus
straight time to the goal among those ending at least ``_PROGRESS`` m nearer the goal than the chair is
(the first state at the goal ends the search); when no state of the deepest layer does, there is no
path (every way that lasts the horizon ends no nearer). A dead end does not win by having run fastest.

:class:`FallbackPlanner` (planner ``riskrrt+lattice``) asks the lattice only when RiskRRT has no path
and the chair is (nearly) stopped. Neither is the default: docs/decisions.md ("A planner for the real
chair's motions") has what they do over the scene families.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from ..config import ChairConfig, PlannerConfig, SocialConfig
from ..geometry import FloatArray, IntArray, TimedPath, wrap_angle
from .base import PlanDiagnostics, Planner, PlanRequest, PlanResult, PlanStatus, StopReason
from .risk import RiskModel, no_worse_than_root

# How much nearer (m) the goal a path must end than the chair is.
_PROGRESS = 0.05


@dataclass(frozen=True)
class LatticeConfig:
    """The lattice's search (times in s, distances in m, speeds in m/s): ``layers`` of ``step`` s, each in
    ``substeps``; at most ``beam`` states a layer; ``n_v`` target speeds (and 0) and ``n_omega`` turn rates;
    states merged by ``cell`` and ``headings``; the people's ``margin`` growing by ``margin_rate`` per second
    ahead up to ``margin_max``; the static risk at most ``static_max``; ``w_social`` seconds of cost per
    second at social risk 1; ``rotation_weight`` seconds per radian of heading to turn toward the goal.
    Loadable from YAML with :func:`~wheelchair_assist.config.load_config`."""

    step: float = 1.0
    substeps: int = 4
    layers: int = 8
    beam: int = 300
    n_v: int = 3
    n_omega: int = 5
    cell: float = 0.2
    headings: int = 16
    margin: float = 0.1
    margin_rate: float = 0.05
    margin_max: float = 0.3
    static_max: float = 0.1
    w_social: float = 2.0
    rotation_weight: float = 0.5

    def __post_init__(self) -> None:
        names = ("step", "cell", "margin", "margin_rate", "margin_max", "static_max", "w_social", "rotation_weight")
        for name in names:
            if not (math.isfinite(getattr(self, name)) and getattr(self, name) >= 0.0):
                raise ValueError(f"lattice.{name} must be finite and >= 0, got {getattr(self, name)!r}")
        if self.step <= 0.0 or self.cell <= 0.0:
            raise ValueError("lattice.step and lattice.cell must be > 0")
        for name in ("substeps", "layers", "beam", "n_v", "n_omega", "headings"):
            if getattr(self, name) < 1:
                raise ValueError(f"lattice.{name} must be >= 1, got {getattr(self, name)!r}")


def _clear_of_people(poses: FloatArray, at: FloatArray, gap0: FloatArray, reach: float, need: FloatArray) -> np.ndarray:
    """``(M, P)``: whether every sub-step pose of ``poses (M, P, S, 3)`` keeps ``need (S,)`` m between the
    chair's disc and each person's (``reach`` m apart centre to centre at contact) at the predicted
    positions ``at (S, N, 2)``, or no less than the gap ``gap0 (N,)`` where the chair is now nearer."""
    dx = poses[..., None, 0] - at[None, None, :, :, 0]
    dy = poses[..., None, 1] - at[None, None, :, :, 1]
    required = np.minimum(need[:, None], gap0[None, :] - 1e-3)  # (S, N)
    return np.asarray((np.hypot(dx, dy) - reach >= required).all(axis=(2, 3)))


def _merge(states: FloatArray, score: FloatArray, cell: float, headings: int) -> IntArray:
    """Indices of one state per cell, heading and speed (0.1 m/s bins) among ``states (K, 5)``: the one
    of least ``score (K,)``."""
    key = np.column_stack(
        [
            np.floor(states[:, 0] / cell),
            np.floor(states[:, 1] / cell),
            np.round(states[:, 2] / (2 * np.pi / headings)) % headings,
            np.round(states[:, 3] / 0.1),
        ]
    ).astype(np.int64)
    order = np.lexsort((score, *key.T[::-1]))
    first = np.ones(order.size, dtype=bool)
    first[1:] = (np.diff(key[order], axis=0) != 0).any(axis=1)
    return np.asarray(order[first])


def primitives(
    state: FloatArray, targets: FloatArray, dt: float, n: int, a_max: float, alpha_max: float
) -> tuple[FloatArray, FloatArray]:
    """Sub-step poses and controls of every primitive from every state.

    ``state (M, 5)`` is ``(x, y, theta, v, omega)``; ``targets (P, 2)`` the target ``(v, omega)``. Each
    sub-step of ``dt`` s moves the speed and turn rate toward the target by at most ``a_max * dt`` and
    ``alpha_max * dt`` and holds them along the exact arc. Returns poses ``(M, P, n, 3)`` at the end of
    each sub-step and the controls ``(M, P, n, 2)`` held during it.
    """
    m, p = state.shape[0], targets.shape[0]
    x = np.broadcast_to(state[:, None, 0], (m, p)).copy()
    y = np.broadcast_to(state[:, None, 1], (m, p)).copy()
    th = np.broadcast_to(state[:, None, 2], (m, p)).copy()
    v = np.broadcast_to(state[:, None, 3], (m, p)).copy()
    w = np.broadcast_to(state[:, None, 4], (m, p)).copy()
    poses = np.empty((m, p, n, 3))
    controls = np.empty((m, p, n, 2))
    for k in range(n):
        v = np.clip(targets[None, :, 0], v - a_max * dt, v + a_max * dt)
        w = np.clip(targets[None, :, 1], w - alpha_max * dt, w + alpha_max * dt)
        half = 0.5 * w * dt
        small = np.abs(half) < 1e-9
        chord = v * dt * np.where(small, 1.0, np.sin(half) / np.where(small, 1.0, half))
        x = x + chord * np.cos(th + half)
        y = y + chord * np.sin(th + half)
        th = np.asarray(wrap_angle(th + w * dt))
        poses[:, :, k, 0], poses[:, :, k, 1], poses[:, :, k, 2] = x, y, th
        controls[:, :, k, 0], controls[:, :, k, 1] = v, w
    return poses, controls


class SpaceTimeLattice:
    """The lattice planner; implements :class:`~wheelchair_assist.planning.Planner`. Deterministic."""

    def __init__(
        self,
        cfg: LatticeConfig | None = None,
        planner: PlannerConfig | None = None,
        chair: ChairConfig | None = None,
        social: SocialConfig | None = None,
    ) -> None:
        self.cfg = cfg if cfg is not None else LatticeConfig()
        self.planner = planner if planner is not None else PlannerConfig()
        self.chair = chair if chair is not None else ChairConfig()
        self.social = social if social is not None else SocialConfig()
        self.footprint = self.chair.footprint
        self.last_diagnostics = PlanDiagnostics()

    def reset(self, seed: int | np.random.Generator | None = None) -> None:
        return None

    def _targets(self, min_speed: float) -> FloatArray:
        """The target controls ``(P, 2)``: ``n_v`` speeds from the kept speed (or ``v_min``) to the planner's
        top speed, and 0 when allowed, each with ``n_omega`` turn rates over +-``omega_max``."""
        pc, ch, c = self.planner, self.chair, self.cfg
        v_high = min(ch.v_max, pc.v_max)
        v_low = max(pc.v_min, min(min_speed, v_high))
        vs = np.unique(np.concatenate([np.linspace(v_low, v_high, c.n_v), [0.0] if v_low <= 0.0 else []]))
        ws = np.linspace(-ch.omega_max, ch.omega_max, c.n_omega)
        return np.array([(v, w) for v in vs for w in ws], dtype=float)

    def plan(self, request: PlanRequest) -> PlanResult:
        start = time.perf_counter()
        c, pc, ch = self.cfg, self.planner, self.chair
        pose = np.asarray(request.pose, dtype=float).reshape(3)
        goal = np.asarray(request.goal, dtype=float).reshape(3)
        v0, w0 = float(request.velocity[0]), float(request.velocity[1])
        if not (np.isfinite(pose).all() and np.isfinite(goal).all() and math.isfinite(v0) and math.isfinite(w0)):
            return PlanResult(None, PlanStatus.FAILED, 1.0, PlanDiagnostics(stop_reason=StopReason.NOT_RUN))
        min_speed = max(0.0, float(request.min_speed)) if math.isfinite(request.min_speed) else 0.0
        scene = request.scene
        risk = RiskModel(scene, self.footprint, pc, self.social, center=pose, root=(pose[0], pose[1], request.t))
        static_root, social_root = risk.static_root, risk.social_root
        people = scene.social.poses[:, :2] if scene.social.people else np.zeros((0, 2))
        vel = scene.social.velocities if scene.social.people else np.zeros((0, 2))
        reach = self.footprint.bounding_radius + pc.person_radius
        tau0 = request.t - scene.stamp
        gap0 = np.hypot(*(people + tau0 * vel - pose[:2]).T) - reach if people.shape[0] else np.zeros(0)
        targets = self._targets(min_speed)

        def need(ahead: FloatArray) -> FloatArray:
            return np.asarray(np.minimum(c.margin + c.margin_rate * ahead, c.margin_max))

        v_fast = max(min(ch.v_max, pc.v_max), 1e-3)
        dt = c.step / c.substeps
        sub_t = dt * np.arange(1, c.substeps + 1)

        def to_go(xy: FloatArray, th: FloatArray) -> FloatArray:
            d = np.hypot(goal[0] - xy[..., 0], goal[1] - xy[..., 1])
            bearing = np.arctan2(goal[1] - xy[..., 1], goal[0] - xy[..., 0])
            turn = np.where(d > pc.goal_tolerance, np.abs(wrap_angle(bearing - th)), 0.0)
            return np.asarray(np.where(d > pc.goal_tolerance, d, 0.0) / v_fast + c.rotation_weight * turn)

        # Every state kept: (x, y, theta, v, omega), cost, parent, and the sub-steps that led to it.
        states = [np.array([[pose[0], pose[1], pose[2], v0, w0]])]
        costs = [np.zeros(1)]
        parents: list[np.ndarray] = [np.array([-1])]
        legs: list[np.ndarray] = [np.zeros((1, 0, 5))]
        best_layer, best_index = 0, 0
        # A path must bring the chair nearer the goal than it is (or reach it).
        nearer = max(float(np.hypot(*(pose[:2] - goal[:2]))) - _PROGRESS, pc.goal_tolerance)
        grown = 0
        for layer in range(1, c.layers + 1):
            frontier, g = states[-1], costs[-1]
            poses, controls = primitives(frontier, targets, dt, c.substeps, ch.a_max, ch.alpha_max)
            m, p = frontier.shape[0], targets.shape[0]
            taus = np.asarray(tau0 + (layer - 1) * c.step + sub_t, dtype=float)  # (S,) since the scene's stamp
            flat = poses.reshape(-1, 3)
            static = no_worse_than_root(risk.static_risk(flat[:, :2]), static_root)
            ok = np.asarray((static <= c.static_max).reshape(m, p, c.substeps).all(axis=2))
            if people.shape[0]:
                ok &= _clear_of_people(poses, people + taus[:, None, None] * vel, gap0, reach, need(taus - tau0))
            times = np.broadcast_to(request.t + (layer - 1) * c.step + sub_t, (m, p, c.substeps)).reshape(-1)
            social = no_worse_than_root(risk.social_risk(flat[:, :2], times), social_root)
            social = social.reshape(m, p, c.substeps).max(axis=2)
            cost = g[:, None] + c.step + c.w_social * social * c.step
            rows, cols = np.nonzero(ok)
            grown += rows.size
            if rows.size == 0:
                break
            end = poses[rows, cols, -1]
            new = np.column_stack([end, controls[rows, cols, -1]])
            cost = cost[rows, cols]
            score = cost + to_go(new[:, :2], new[:, 2])
            keep = _merge(new, score, c.cell, c.headings)
            score = score[keep]
            if keep.size > c.beam:
                top = np.argpartition(score, c.beam)[: c.beam]
                keep, score = keep[top], score[top]
            dist = np.hypot(new[keep, 0] - goal[0], new[keep, 1] - goal[1])
            # The deepest layer's best wins (a branch that lasts the horizon, not the one that ran fastest
            # into a dead end), or the first state at the goal.
            ranked = np.where(dist <= nearer, score, np.inf)
            i = int(np.argmin(ranked))
            best_layer, best_index = (layer, i) if np.isfinite(ranked[i]) else (0, 0)
            states.append(new[keep])
            costs.append(cost[keep])
            parents.append(rows[keep])
            legs.append(np.concatenate([poses[rows[keep], cols[keep]], controls[rows[keep], cols[keep]]], axis=2))
            if dist[i] <= pc.goal_tolerance:
                break
        elapsed = time.perf_counter() - start
        if best_layer == 0:
            diag = PlanDiagnostics(grown, grown, 1.0, StopReason.EXHAUSTED, elapsed, True)
            self.last_diagnostics = diag
            return PlanResult(None, PlanStatus.NO_PATH, 1.0, diag)
        path = self._path(request.t, pose, legs, parents, best_layer, best_index, dt)
        node_risk = risk.node_risk(np.column_stack([path.x, path.y]), path.t)
        path_risk = float(1.0 - np.prod(1.0 - node_risk[1:]))
        path = TimedPath(path.t, path.x, path.y, path.theta, path.v, path.omega, risk=path_risk)
        reached = float(np.hypot(path.x[-1] - goal[0], path.y[-1] - goal[1])) <= pc.goal_tolerance
        reason = StopReason.GOAL_REACHED if reached else StopReason.EXHAUSTED
        diag = PlanDiagnostics(grown, grown, path_risk, reason, elapsed, True)
        self.last_diagnostics = diag
        return PlanResult(path, PlanStatus.REACHED if reached else PlanStatus.PARTIAL, path_risk, diag)

    @staticmethod
    def _path(
        t0: float,
        pose: FloatArray,
        legs: list[np.ndarray],
        parents: list[np.ndarray],
        layer: int,
        index: int,
        dt: float,
    ) -> TimedPath:
        """The branch to state ``index`` of ``layer`` as a timed path of its sub-steps."""
        chain = []
        i = index
        for k in range(layer, 0, -1):
            chain.append(legs[k][i])
            i = int(parents[k][i])
        steps = np.concatenate(chain[::-1])  # (K, 5): pose at the end of each sub-step, its control
        k = steps.shape[0]
        t = t0 + dt * np.arange(k + 1)
        xyz = np.vstack([pose[None, :], steps[:, :3]])
        controls = np.vstack([steps[:, 3:5], steps[-1:, 3:5]])
        return TimedPath(t, xyz[:, 0], xyz[:, 1], xyz[:, 2], controls[:, 0], controls[:, 1])


class FallbackPlanner:
    """``primary``'s plan, or ``fallback``'s when the primary finds no path and the chair is (nearly)
    stopped (``|v|`` at most ``below`` m/s: held, not driving on guarded); implements
    :class:`~wheelchair_assist.planning.Planner`. ``fallbacks`` counts the cycles the fallback answered,
    ``cycles`` all of them."""

    def __init__(self, primary: Planner, fallback: Planner, below: float = 0.05) -> None:
        self.primary = primary
        self.fallback = fallback
        self.below = below
        self.fallbacks = 0
        self.cycles = 0

    def reset(self, seed: int | np.random.Generator | None = None) -> None:
        self.primary.reset(seed)
        self.fallback.reset(seed)

    def plan(self, request: PlanRequest) -> PlanResult:
        self.cycles += 1
        result = self.primary.plan(request)
        if result.status is not PlanStatus.NO_PATH or not abs(float(request.velocity[0])) <= self.below:
            return result
        other = self.fallback.plan(request)
        if other.path is None:
            return result
        self.fallbacks += 1
        return other


__all__ = ["FallbackPlanner", "LatticeConfig", "SpaceTimeLattice", "primitives"]
