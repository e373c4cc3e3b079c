"""Progressive control sharing (DESIGN 8, paper V-B, eqs. 7-9).

``v = (I - A) v_op + A v_r`` with ``A = diag(alpha_v, alpha_omega)``; ``alpha_omega`` rises smoothly
from 0 at ``d_Amax`` to 1 at ``d_Amin`` as danger nears, and ``alpha_v = (1 - exp(-alpha_omega)) / 2``
leaves most of the speed to the user. The blended command is clipped to the chair's limits.

Every policy answers one question per control step, :meth:`SharingPolicy.command`: given the step's
:class:`SharingContext` (the user's command, the plan's reference, ``d_A``, the goal estimate, the
checked scene, the pose and the chair), the command and the shares ``(alpha_v, alpha_omega)`` it amounts
to. The paper's policies and the confidence blends answer with their gains and eq. 7; the arbitration
baselines of issue 17 that do not blend with a plan (the collision monitor, the shared DWA, VFH+)
compute the command from the scene (their kernels: :mod:`wheelchair_assist.baselines`). DESIGN 11's
rules (stops, stale inputs, the no-plan guard, the limits) stay in the assistant, around the policy.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import NamedTuple, Protocol, overload

import numpy as np

from .baselines import distance_field, dwa_choose, monitor_scale, segment_points, vfh_direction, vfh_histogram
from .config import (
    ChairConfig,
    CollisionMonitorConfig,
    DwaConfig,
    SharingConfig,
    VfhConfig,
)
from .geometry import FloatArray, to_local
from .intention import IntentionEstimate
from .planning import Scene

#: The largest ``alpha_v`` of the proposed policy, ``(1 - e^-1) / 2`` (about 0.316).
ALPHA_V_MAX = (1.0 - math.exp(-1.0)) / 2.0


@overload
def alpha_omega(d_A: float, d_Amin: float, d_Amax: float) -> float: ...
@overload
def alpha_omega(d_A: FloatArray, d_Amin: float, d_Amax: float) -> FloatArray: ...
def alpha_omega(d_A: float | FloatArray, d_Amin: float, d_Amax: float) -> float | FloatArray:
    """Angular assistance (eq. 8, corrected) for the distance to danger ``d_A`` (m), floats or arrays.

    1 below ``d_Amin``, 0 above ``d_Amax``, ``(1 + cos(pi s)) / 2`` between, with
    ``s = (d_A - d_Amin) / (d_Amax - d_Amin)``: 0.5 at the midpoint, C1 at both ends. An unknown
    (NaN) distance counts as danger (1).
    """
    if not d_Amin < d_Amax:
        raise ValueError(f"d_Amin ({d_Amin}) must be < d_Amax ({d_Amax})")
    if type(d_A) is float:  # the control loop's case, in plain floats (numpy's cosine: the same bits)
        if math.isnan(d_A):
            return 1.0
        s_ = min(1.0, max(0.0, (d_A - d_Amin) / (d_Amax - d_Amin)))
        return 0.5 * (1.0 + float(np.cos(np.pi * s_)))
    d = np.asarray(d_A, dtype=float)
    s = np.clip((d - d_Amin) / (d_Amax - d_Amin), 0.0, 1.0)
    out = 0.5 * (1.0 + np.cos(np.pi * s))
    out = np.where(np.isnan(d), 1.0, out)
    if np.ndim(out) == 0 and not isinstance(d_A, np.ndarray):
        return float(out)
    return np.asarray(out)


@overload
def alpha_v(alpha_omega: float) -> float: ...
@overload
def alpha_v(alpha_omega: FloatArray) -> FloatArray: ...
def alpha_v(alpha_omega: float | FloatArray) -> float | FloatArray:
    """Linear assistance (eq. 9): ``(1 - exp(-alpha_omega)) / 2``, at most :data:`ALPHA_V_MAX`."""
    if type(alpha_omega) is float and not math.isnan(alpha_omega):  # plain floats, numpy's exponential
        return 0.5 * (1.0 - float(np.exp(-min(1.0, max(0.0, alpha_omega)))))
    a = np.clip(np.asarray(alpha_omega, dtype=float), 0.0, 1.0)
    out = 0.5 * (1.0 - np.exp(-a))
    if np.ndim(out) == 0 and not isinstance(alpha_omega, np.ndarray):
        return float(out)
    return np.asarray(out)


def yielded_alpha(
    a_w: float, omega_op: float, omega_r: float, d_A: float, d_Amin: float, d_Amax: float, yield_turn: float
) -> float:
    """The angular share ``a_w`` once the user's turn against the plan's is heard (issue 19).

    When the user turns one way (``omega_op``, rad/s) and the plan the other (``omega_r``), the correction
    is not in the direction of the user's intention, which is the paper's reason for sharing the turn at
    all; so the share falls to ``a_w (1 - f s)``, with ``f = min(1, |omega_op| / yield_turn)`` how firmly
    the user turns and ``s = (d_A - d_Amin) / (d_Amax - d_Amin)`` (clipped to [0, 1]) how far the chair
    is from danger: below ``d_Amin`` the plan keeps all of its share, and the guard of DESIGN 11 stays on
    whatever the share. Agreeing turns, a straight stick, an unknown ``d_A`` or ``yield_turn = 0`` leave
    ``a_w`` as it is. Result in ``[0, a_w]``.
    """
    if yield_turn <= 0.0 or not omega_op * omega_r < 0.0 or not math.isfinite(d_A):
        return a_w
    f = min(1.0, abs(omega_op) / yield_turn)
    s = min(1.0, max(0.0, (d_A - d_Amin) / (d_Amax - d_Amin)))
    return a_w * (1.0 - f * s)


class SharedCommand(NamedTuple):
    """A policy's command before the limits: ``(v, omega)`` (m/s, rad/s), and the shares ``alpha_v`` and
    ``alpha_omega`` (in [0, 1]) of it that are the assistance's."""

    v: float
    omega: float
    alpha_v: float
    alpha_omega: float


@dataclass(frozen=True, slots=True, eq=False)
class SharingContext:
    """What a policy sees in one control step (after DESIGN 11's checks; never a stop step).

    ``t`` and ``dt`` (s) the step's time and period; ``pose (3,)`` the chair's; ``command`` the user's
    ``(v_op, omega_op)``; ``reference`` the plan's ``(v_r, omega_r)`` and ``tracking`` whether a plan is
    tracked this step (without one the reference is zero); ``last_command`` the previous output; ``d_A``
    (m) the distance to danger; ``intention`` the short-term goal estimate (goal, confidence ``P_g``,
    candidates and their posterior); ``scene`` the checked scene (world frame); ``chair`` its footprint
    and limits; ``body_radius`` (m) a person's body, for the policies that avoid bodies."""

    t: float
    dt: float
    pose: FloatArray
    command: tuple[float, float]
    reference: tuple[float, float]
    tracking: bool
    last_command: tuple[float, float]
    d_A: float
    intention: IntentionEstimate
    scene: Scene
    chair: ChairConfig
    body_radius: float = 0.25


class SharingPolicy(Protocol):
    """How the assistance shares control (DESIGN 8): the seam between the assistant and a policy.

    ``command`` gives the step's command and the shares it amounts to (:class:`SharedCommand`) from the
    step's :class:`SharingContext`; ``plans`` says whether the policy tracks a plan at all (without one
    it guards the speed, DESIGN 11; a policy that does not plan never gets RiskRRT's plans);
    ``kept_speed`` is the least speed (m/s) the user keeps of a forward command ``v_op``, which the
    planner takes as a bound."""

    @property
    def name(self) -> str: ...

    @property
    def plans(self) -> bool: ...

    def command(self, ctx: SharingContext) -> SharedCommand: ...

    def kept_speed(self, v_op: float) -> float: ...


class _Blending(ABC):
    """A policy that blends the user's command with the plan's reference by its ``shares`` of the step
    ``(alpha_v, alpha_omega)`` (eq. 7)."""

    @abstractmethod
    def shares(self, ctx: SharingContext) -> tuple[float, float]:
        """The step's shares ``(alpha_v, alpha_omega)``."""

    def command(self, ctx: SharingContext) -> SharedCommand:
        a_v, a_w = self.shares(ctx)
        v_op, omega_op = ctx.command
        v_r, omega_r = ctx.reference
        v, w = blend(v_op, omega_op, v_r, omega_r, a_v, a_w)
        return SharedCommand(v, w, a_v, a_w)


class _GainBlending(_Blending):
    """A blending policy whose shares are its ``gains`` at ``d_A`` and ``P_g``."""

    @abstractmethod
    def gains(self, d_A: float, confidence: float) -> tuple[float, float]:
        """The shares ``(alpha_v, alpha_omega)`` at ``d_A`` (m) and the goal's confidence ``P_g``."""

    def shares(self, ctx: SharingContext) -> tuple[float, float]:
        return self.gains(ctx.d_A, ctx.intention.confidence)


@dataclass(frozen=True)
class _DangerInterval(_GainBlending):
    """A policy on the danger interval ``[d_Amin, d_Amax]`` (m) of eq. 8."""

    d_Amin: float = 0.5
    d_Amax: float = 3.0

    def _alpha_omega(self, d_A: float) -> float:
        return float(alpha_omega(float(d_A), self.d_Amin, self.d_Amax))


@dataclass(frozen=True)
class NoAssistance(_DangerInterval):
    """``none``: the user alone (A = 0)."""

    name: str = "none"
    plans: bool = False

    def gains(self, d_A: float, confidence: float) -> tuple[float, float]:
        return 0.0, 0.0

    def kept_speed(self, v_op: float) -> float:
        return max(0.0, v_op)


@dataclass(frozen=True)
class UniformSharing(_DangerInterval):
    """``uniform``: ``alpha_v = alpha_omega`` (eq. 8 for both): the planner may take the whole speed."""

    name: str = "uniform"
    plans: bool = True

    def gains(self, d_A: float, confidence: float) -> tuple[float, float]:
        a_w = self._alpha_omega(d_A)
        return a_w, a_w

    def kept_speed(self, v_op: float) -> float:
        return 0.0


@dataclass(frozen=True)
class ProposedSharing(_DangerInterval):
    """``proposed``: eqs. 8-9, the user keeps at least ``1 - ALPHA_V_MAX`` of the speed. With
    ``yield_turn`` > 0 a user turning against the plan's turn takes back part of the steering
    (:func:`yielded_alpha`); the speed's share stays that of eq. 9."""

    name: str = "proposed"
    plans: bool = True
    yield_turn: float = 0.0

    def gains(self, d_A: float, confidence: float) -> tuple[float, float]:
        a_w = self._alpha_omega(d_A)
        return float(alpha_v(a_w)), a_w

    def turn_shares(self, d_A: float, confidence: float, omega_op: float, omega_r: float) -> tuple[float, float]:
        """The shares at ``d_A`` and ``P_g`` with the turn yielded to a user turning ``omega_op`` against
        the plan's ``omega_r`` (rad/s)."""
        a_v, a_w = self.gains(d_A, confidence)
        return a_v, yielded_alpha(a_w, omega_op, omega_r, d_A, self.d_Amin, self.d_Amax, self.yield_turn)

    def shares(self, ctx: SharingContext) -> tuple[float, float]:
        return self.turn_shares(ctx.d_A, ctx.intention.confidence, ctx.command[1], ctx.reference[1])

    def kept_speed(self, v_op: float) -> float:
        return (1.0 - ALPHA_V_MAX) * max(0.0, v_op)


@dataclass(frozen=True)
class ConfidenceSharing(ProposedSharing):
    """``confidence``: the proposed gains scaled by the goal confidence ``P_g`` (clipped to [0, 1]; NaN
    counts as 0)."""

    name: str = "confidence"

    def gains(self, d_A: float, confidence: float) -> tuple[float, float]:
        a_v, a_w = super().gains(d_A, confidence)
        c = float(confidence) if math.isfinite(confidence) else 0.0
        c = min(1.0, max(0.0, c))
        return c * a_v, c * a_w


# -- the arbitration baselines (issue 17; docs/decisions.md, "Arbitration baselines") ------------------

#: Below this fraction of the chair's limit a user's velocity counts as this much when the share of a
#: command that is not a blend is read (a turn added to a straight command is the assistance's share 1).
SHARE_FLOOR = 0.1


def implied_shares(v: float, omega: float, v_op: float, omega_op: float, chair: ChairConfig) -> tuple[float, float]:
    """The shares ``(alpha_v, alpha_omega)`` a command ``(v, omega)`` that is not a blend amounts to: the
    change from the user's command over the user's own magnitude (at least :data:`SHARE_FLOOR` of the
    chair's limit), at most 1. A stop is 1, the user's command 0, a command scaled by ``k`` ``1 - k``."""
    a_v = abs(v - v_op) / max(abs(v_op), SHARE_FLOOR * chair.v_max)
    a_w = abs(omega - omega_op) / max(abs(omega_op), SHARE_FLOOR * chair.omega_max)
    return min(1.0, a_v), min(1.0, a_w)


def linear_arbitration(confidence: float, low: float, high: float, alpha_max: float = 1.0) -> float:
    """Dragan and Srinivasa's linear arbitration: 0 up to the confidence ``low``, ``alpha_max`` from
    ``high``, linear between (NaN confidence: 0)."""
    c = float(confidence) if math.isfinite(confidence) else 0.0
    return alpha_max * min(1.0, max(0.0, (c - low) / (high - low)))


def goal_lead(estimate: IntentionEstimate) -> float:
    """How far the short-term goal's posterior leads the most likely other candidate (``-1`` without a
    goal; negative when another candidate is more likely; its own posterior when it is the only one)."""
    if estimate.goal is None:
        return -1.0
    post = np.asarray(estimate.posterior, dtype=float).reshape(-1)
    c = float(estimate.confidence) if math.isfinite(estimate.confidence) else 0.0
    if post.size <= 1:
        return c
    own = int(np.argmin(np.abs(post - c)))  # the goal's own entry
    return c - float(np.delete(post, own).max())


@dataclass(frozen=True)
class ConfidenceBlend(_GainBlending):
    """``blend-timid`` and ``blend-aggressive``: linear policy blending by confidence (Dragan and
    Srinivasa 2013): both shares are :func:`linear_arbitration` of ``P_g`` between ``low`` and ``high``,
    whatever ``d_A``."""

    name: str = "blend-timid"
    low: float = 0.5
    high: float = 1.0
    alpha_max: float = 1.0
    plans: bool = True

    def gains(self, d_A: float, confidence: float) -> tuple[float, float]:
        a = linear_arbitration(confidence, self.low, self.high, self.alpha_max)
        return a, a

    def kept_speed(self, v_op: float) -> float:
        return (1.0 - self.alpha_max) * max(0.0, v_op)


@dataclass(frozen=True)
class PredictThenAct(_Blending):
    """``gate``: predict-then-act (Javdani et al.'s blend baseline): both shares are ``alpha`` when the
    short-term goal leads every other candidate by more than ``margin`` in probability
    (:func:`goal_lead`), 0 otherwise, whatever ``d_A``."""

    margin: float = 0.4
    alpha: float = 1.0
    name: str = "gate"
    plans: bool = True

    def shares(self, ctx: SharingContext) -> tuple[float, float]:
        a = self.alpha if goal_lead(ctx.intention) > self.margin else 0.0
        return a, a

    def kept_speed(self, v_op: float) -> float:
        return (1.0 - self.alpha) * max(0.0, v_op)


@dataclass(frozen=True, eq=False)
class LocalObstacles:
    """The scene near the chair in its frame: laser ``points (N, 2)``, and circles ``(K, 2)`` with
    ``radii (K,)`` (people's bodies, and map walls sampled into points); ``r`` the chair's (bounding)
    radius."""

    points: FloatArray
    circles: FloatArray
    radii: FloatArray
    r: float

    def all_circles(self) -> tuple[FloatArray, FloatArray]:
        """Points and circles together, as circles ``(N + K, 2)`` with their radii."""
        return np.vstack([self.points, self.circles]), np.concatenate([np.zeros(self.points.shape[0]), self.radii])


def local_obstacles(ctx: SharingContext, reach: float) -> LocalObstacles:
    """The obstacles of ``ctx.scene`` within ``reach`` m of the chair (plus a body's radius), in its frame."""
    pose = ctx.pose
    r = ctx.chair.footprint.bounding_radius
    scene = ctx.scene
    pts = np.asarray(scene.points, dtype=float).reshape(-1, 2)
    if pts.shape[0]:
        near = np.hypot(pts[:, 0] - pose[0], pts[:, 1] - pose[1]) <= reach
        pts = to_local(pose, pts[near]) if near.any() else np.zeros((0, 2))
    segs = np.asarray(scene.segments, dtype=float).reshape(-1, 4)
    if segs.shape[0]:
        ends = to_local(pose, segs.reshape(-1, 2)).reshape(-1, 4)
        wall_pts, wall_r = segment_points(ends, reach)
    else:
        wall_pts, wall_r = np.zeros((0, 2)), 0.0
    bodies = scene.social.poses[:, :2]
    if bodies.shape[0]:
        near = np.hypot(bodies[:, 0] - pose[0], bodies[:, 1] - pose[1]) <= reach + ctx.body_radius
        bodies = to_local(pose, bodies[near]) if near.any() else np.zeros((0, 2))
    circles = np.vstack([wall_pts, bodies])
    radii = np.concatenate([np.full(wall_pts.shape[0], wall_r), np.full(bodies.shape[0], ctx.body_radius)])
    return LocalObstacles(pts, circles, radii, r)


def _footprint_box(chair: ChairConfig) -> tuple[float, float, float, float]:
    """The footprint's bounding box ``(x_lo, x_hi, y_lo, y_hi)`` in the chair frame."""
    fp = chair.footprint
    if fp.is_disc:
        return -fp.radius, fp.radius, -fp.radius, fp.radius
    v = fp.vertices
    return float(v[:, 0].min()), float(v[:, 0].max()), float(v[:, 1].min()), float(v[:, 1].max())


class _FromScene:
    """A policy that computes the command from the scene without a plan (no RiskRRT): the user may keep
    none of the speed."""

    plans = False

    def kept_speed(self, v_op: float) -> float:
        return 0.0


@dataclass(frozen=True)
class CollisionMonitor(_FromScene):
    """``collision-monitor``: Nav2's collision monitor between the user and the chair: the user's command
    passes unchanged, scaled (slowdown zone, approach model) or zeroed (stop zone)
    (:func:`~wheelchair_assist.baselines.monitor_scale`); its shares are ``1 - scale``."""

    config: CollisionMonitorConfig = field(default_factory=CollisionMonitorConfig)
    name: str = "collision-monitor"

    def command(self, ctx: SharingContext) -> SharedCommand:
        cfg, chair = self.config, ctx.chair
        box = _footprint_box(chair)
        r = chair.footprint.bounding_radius
        reach = r + max(
            cfg.stop_margin,
            cfg.slowdown_ahead + (box[1] - box[0]),
            cfg.slowdown_side + (box[3] - box[2]),
            cfg.slowdown_behind + (box[1] - box[0]),
            max(chair.v_max, -chair.v_min) * cfg.time_before_collision,
        )
        obs = local_obstacles(ctx, reach)
        v_op, omega_op = ctx.command
        k = monitor_scale(ctx.command, obs.points, obs.circles, obs.radii, r, box, cfg).scale
        if k >= 1.0:
            return SharedCommand(v_op, omega_op, 0.0, 0.0)
        return SharedCommand(k * v_op, k * omega_op, 1.0 - k, 1.0 - k)


@dataclass(frozen=True)
class SharedDwa(_FromScene):
    """``shared-dwa``: the dynamic window's best command under heading to the short-term goal, speed,
    agreement with the user and clearance (:func:`~wheelchair_assist.baselines.dwa_choose`); no RiskRRT.
    Its shares are :func:`implied_shares`."""

    config: DwaConfig = field(default_factory=DwaConfig)
    name: str = "shared-dwa"

    def command(self, ctx: SharingContext) -> SharedCommand:
        cfg, chair = self.config, ctx.chair
        r = chair.footprint.bounding_radius
        half = r + max(chair.v_max, -chair.v_min) * cfg.horizon_s + 0.2
        obs = local_obstacles(ctx, half * math.sqrt(2.0))
        field = distance_field(*obs.all_circles(), half, r)
        goal = ctx.intention.goal
        local_goal = None if goal is None else to_local(ctx.pose, np.asarray(goal, dtype=float)[:2])[0]
        res = dwa_choose(ctx.command, ctx.last_command, local_goal, field, r, chair, cfg, ctx.dt)
        return SharedCommand(res.v, res.omega, *implied_shares(res.v, res.omega, *ctx.command, chair))


@dataclass(frozen=True)
class VfhAssist(_FromScene):
    """``vfh-assist``: the user's direction (``psi``, DESIGN 2) corrected to the nearest free valley of
    the VFH+ histogram, with the user's deflection; the speed scaled down with the density ahead
    (:func:`~wheelchair_assist.baselines.vfh_direction`). No free valley: no speed (a disc may still turn
    in place as the user asks). Its shares are :func:`implied_shares`."""

    config: VfhConfig = field(default_factory=VfhConfig)
    name: str = "vfh-assist"

    def command(self, ctx: SharingContext) -> SharedCommand:
        cfg, chair = self.config, ctx.chair
        r = chair.footprint.bounding_radius
        obs = local_obstacles(ctx, cfg.window_radius)
        centres, radii = obs.all_circles()
        v_op, omega_op = ctx.command
        jy, turn = v_op / chair.v_max, omega_op / chair.omega_max
        psi = math.atan2(turn, jy)
        res = vfh_direction(psi, vfh_histogram(centres, radii, r, cfg), cfg)
        scale = 1.0 - min(res.ahead, cfg.stop_density) / cfg.stop_density
        if res.direction is None:
            v, w = 0.0, (omega_op if chair.footprint.is_disc else 0.0)
        elif res.direction == psi:
            v, w = scale * v_op, omega_op
        else:
            deflection = math.hypot(jy, turn)
            v = scale * chair.v_max * deflection * math.cos(res.direction)
            w = chair.omega_max * deflection * math.sin(res.direction)
        return SharedCommand(v, w, *implied_shares(v, w, v_op, omega_op, chair))


#: The sharing policies by name (the names ``sharing.policy`` accepts, config.POLICIES, in its order),
#: each built from a :class:`~wheelchair_assist.config.SharingConfig`.
SHARING_POLICIES: dict[str, Callable[[SharingConfig], SharingPolicy]] = {
    "none": lambda c: NoAssistance(c.d_Amin, c.d_Amax),
    "uniform": lambda c: UniformSharing(c.d_Amin, c.d_Amax),
    "proposed": lambda c: ProposedSharing(c.d_Amin, c.d_Amax, yield_turn=c.yield_turn),
    "confidence": lambda c: ConfidenceSharing(c.d_Amin, c.d_Amax, yield_turn=c.yield_turn),
    "collision-monitor": lambda c: CollisionMonitor(c.collision_monitor),
    "blend-timid": lambda c: ConfidenceBlend("blend-timid", c.blend.timid_low, c.blend.timid_high, c.blend.alpha_max),
    "blend-aggressive": lambda c: ConfidenceBlend(
        "blend-aggressive", c.blend.aggressive_low, c.blend.aggressive_high, c.blend.alpha_max
    ),
    "gate": lambda c: PredictThenAct(c.gate.margin, c.gate.alpha),
    "shared-dwa": lambda c: SharedDwa(c.dwa),
    "vfh-assist": lambda c: VfhAssist(c.vfh),
}

#: What each policy is called in tables and in the window.
POLICY_TITLES = {
    "none": "No assistance",
    "uniform": "Uniform control sharing",
    "proposed": "Proposed control sharing",
    "confidence": "Confidence-scaled sharing",
    "collision-monitor": "Collision monitor (Nav2)",
    "blend-timid": "Linear blending, timid",
    "blend-aggressive": "Linear blending, aggressive",
    "gate": "Predict-then-act gate",
    "shared-dwa": "Shared DWA",
    "vfh-assist": "VFH+ assistance",
}


def make_policy(cfg: SharingConfig) -> SharingPolicy:
    """The policy ``cfg.policy`` with the parameters of ``cfg``."""
    return SHARING_POLICIES[cfg.policy](cfg)


def policy_by_name(name: str, d_Amin: float = 0.5, d_Amax: float = 3.0) -> SharingPolicy:
    """The policy called ``name`` (a key of :data:`SHARING_POLICIES`) on ``[d_Amin, d_Amax]`` (m), the
    baselines with their default parameters."""
    if not isinstance(name, str) or name not in SHARING_POLICIES:
        raise ValueError(f"unknown policy {name!r}; expected {', '.join(SHARING_POLICIES)}")
    if not d_Amin < d_Amax:
        raise ValueError(f"d_Amin ({d_Amin}) must be < d_Amax ({d_Amax})")
    return make_policy(SharingConfig(policy=name, d_Amin=d_Amin, d_Amax=d_Amax))  # type: ignore[arg-type]


def assistance_gains(
    policy: str, d_A: float, d_Amin: float, d_Amax: float, confidence: float = 1.0
) -> tuple[float, float]:
    """``(alpha_v, alpha_omega)`` of the policy called ``policy`` at distance ``d_A`` (see the policy
    classes: ``none`` (0, 0); ``uniform`` both ``alpha_omega(d_A)``; ``proposed`` eqs. 8-9;
    ``confidence`` the proposed gains scaled by ``P_g``; the blends their arbitration of ``P_g``). The
    policies whose shares depend on more than ``d_A`` and ``P_g`` have none: a ``ValueError``."""
    p = policy_by_name(policy, d_Amin, d_Amax)
    if not isinstance(p, _DangerInterval | ConfidenceBlend):
        raise ValueError(f"policy {policy!r} has no gains of d_A and P_g alone: ask it for a command")
    return p.gains(d_A, confidence)


def blend(v_op: float, omega_op: float, v_r: float, omega_r: float, a_v: float, a_w: float) -> tuple[float, float]:
    """``v = (1 - alpha_v) v_op + alpha_v v_r`` and the same for ``omega`` (eq. 7)."""
    return (1.0 - a_v) * v_op + a_v * v_r, (1.0 - a_w) * omega_op + a_w * omega_r


def rate_limit(prev: FloatArray | float, target: FloatArray | float, up: float, down: float, dt: float) -> FloatArray:
    """Move from ``prev`` toward ``target`` within ``dt`` s: speeds grow at most at ``up`` and shrink
    toward zero at most at ``down`` (units/s^2), crossing zero included. Arrays broadcast."""
    p = np.asarray(prev, dtype=float)
    t = np.asarray(target, dtype=float)
    mag = np.abs(p)
    sgn = np.where(p >= 0.0, 1.0, -1.0)
    away = mag + up * dt
    toward = mag - down * dt
    # Past zero, the remaining time accelerates the other way at `up`.
    with np.errstate(divide="ignore", invalid="ignore"):
        rest = np.where(toward < 0.0, (dt - mag / down) * up, 0.0)
    near = np.where(toward >= 0.0, toward, -rest)
    lo = np.where(sgn > 0, sgn * near, -away)
    hi = np.where(sgn > 0, away, sgn * near)
    return np.asarray(np.clip(t, lo, hi))


def _rate_limit_scalar(prev: float, target: float, up: float, down: float, dt: float) -> float:
    """Scalar :func:`rate_limit` (the control loop's hot path)."""
    mag = abs(prev)
    toward = mag - down * dt
    near = toward if toward >= 0.0 else -(dt - mag / down) * up
    if prev >= 0.0:
        lo, hi = near, mag + up * dt
    else:
        lo, hi = -(mag + up * dt), -near
    return min(hi, max(lo, target))


@dataclass(frozen=True)
class ClippedCommand:
    v: float
    omega: float
    clipped: bool


def clip_command(
    v: float, omega: float, prev_v: float, prev_omega: float, dt: float, chair: ChairConfig
) -> ClippedCommand:
    """Clip ``(v, omega)`` to the chair's velocity limits, then to its acceleration limits from the
    previous output over ``dt`` s. A non-finite request becomes a stop request (target zero)."""
    if not (math.isfinite(v) and math.isfinite(omega)):
        v, omega = 0.0, 0.0
    pv = prev_v if math.isfinite(prev_v) else 0.0
    pw = prev_omega if math.isfinite(prev_omega) else 0.0
    tv = min(chair.v_max, max(chair.v_min, v))
    tw = min(chair.omega_max, max(-chair.omega_max, omega))
    if dt > 0.0 and math.isfinite(dt):
        tv = _rate_limit_scalar(pv, tv, chair.a_max, chair.a_brake, dt)
        tw = _rate_limit_scalar(pw, tw, chair.alpha_max, chair.alpha_brake, dt)
    # A previous output outside the limits (never produced by us) is pulled back inside at once.
    tv = min(chair.v_max, max(chair.v_min, tv))
    tw = min(chair.omega_max, max(-chair.omega_max, tw))
    return ClippedCommand(tv, tw, clipped=(tv != v or tw != omega))


def shared_command(
    cfg: SharingConfig,
    d_A: float,
    v_op: float,
    omega_op: float,
    v_r: float,
    omega_r: float,
    confidence: float = 1.0,
) -> tuple[float, float, float, float]:
    """Gains and blend in one call: returns ``(v, omega, alpha_v, alpha_omega)`` before clipping. Under
    ``proposed`` and ``confidence`` the turn is yielded to a user turning against the plan, as the
    policies do (:meth:`ProposedSharing.turn_shares`, ``cfg.yield_turn``)."""
    policy = make_policy(cfg)
    if isinstance(policy, ProposedSharing):
        a_v, a_w = policy.turn_shares(d_A, confidence, omega_op, omega_r)
    else:
        a_v, a_w = assistance_gains(cfg.policy, d_A, cfg.d_Amin, cfg.d_Amax, confidence)
    v, w = blend(v_op, omega_op, v_r, omega_r, a_v, a_w)
    return v, w, a_v, a_w


__all__ = [
    "ALPHA_V_MAX",
    "POLICY_TITLES",
    "SHARE_FLOOR",
    "SHARING_POLICIES",
    "ClippedCommand",
    "CollisionMonitor",
    "ConfidenceBlend",
    "ConfidenceSharing",
    "LocalObstacles",
    "NoAssistance",
    "PredictThenAct",
    "ProposedSharing",
    "SharedCommand",
    "SharedDwa",
    "SharingContext",
    "SharingPolicy",
    "UniformSharing",
    "VfhAssist",
    "alpha_omega",
    "alpha_v",
    "assistance_gains",
    "blend",
    "clip_command",
    "goal_lead",
    "implied_shares",
    "linear_arbitration",
    "local_obstacles",
    "make_policy",
    "policy_by_name",
    "rate_limit",
    "shared_command",
    "yielded_alpha",
]
