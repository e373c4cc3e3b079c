"""Short-term user intention (DESIGN 5, paper V-A, eqs. 1-6).

Candidates are a random goal ``X_r`` drawn in the annular sector the joystick points into, and the
pre-set (or learned) goals ``X_1..X_n``. Their posterior is ``P_i ∝ L_i * prior_i`` with the likelihood
``L_i = max(0, 1 - |phi_i| / pi)`` of the joystick direction; the short-term goal ``X_g`` is the most
probable candidate and its posterior ``P_g`` the confidence.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from .config import IntentionConfig
from .geometry import BoolArray, FloatArray, wrap_angle

FreeSpace = Callable[[FloatArray], BoolArray]
"""A predicate on candidate goal positions ``(M, 2)``: which can the chair reach (``(M,)`` bool)."""


@runtime_checkable
class GoalModel(Protocol):
    """What a model of the user's goals learned from their driving (``intention.prior = "learned"``)
    tells the estimator and the assistant about the pre-set goals ``(G, 3)`` for the chair at
    ``pose (3,)``. Goals the model does not know get the distance prior, the straight bearing and no
    waypoint."""

    def prior(self, pose: FloatArray, goals: FloatArray) -> FloatArray:
        """``(G,)`` non-negative prior ``P(X_i | X_t)`` of each goal."""
        ...

    def bearings(self, pose: FloatArray, goals: FloatArray) -> FloatArray:
        """``(G,)`` world bearing (rad) of the way to each goal from ``pose`` (around walls, along the
        user's habitual path); NaN where the model has none (the straight bearing is used)."""
        ...

    def waypoint(self, pose: FloatArray, goal: FloatArray, previous: FloatArray | None) -> FloatArray | None:
        """A local target ``(3,)`` on the way to ``goal`` within the planner's reach (``previous`` is the
        last one returned for the same goal, for hysteresis), or ``None`` to plan to the goal itself."""
        ...


def sample_sector(
    pose: FloatArray, phi_star: float, half_angle: float, cfg: IntentionConfig, rng: np.random.Generator, n: int
) -> FloatArray:
    """``n`` goals ``(n, 3)`` uniform by area in the annular sector ``[r_min, r_max]`` x
    ``phi_star +/- half_angle`` around the chair; each heading is its bearing from the chair."""
    p = np.asarray(pose, dtype=float).reshape(3)
    u = rng.random((n, 2))
    r = np.sqrt(cfg.r_min**2 + u[:, 0] * (cfg.r_max**2 - cfg.r_min**2))
    bearing = wrap_angle(phi_star + (2.0 * u[:, 1] - 1.0) * half_angle)
    return np.stack([p[0] + r * np.cos(bearing), p[1] + r * np.sin(bearing), bearing], axis=1)


@dataclass(frozen=True)
class GoalDraw:
    """A random goal's draw: the goal ``(3,)`` (None when nothing in the sector was free) and the
    sector's final half-angle (rad): ``phi_r`` when the first draw was free, wider when it was widened
    (at most the cap)."""

    goal: FloatArray | None
    half_angle: float


def draw_random_goal(
    pose: FloatArray,
    phi_star: float,
    cfg: IntentionConfig,
    rng: np.random.Generator,
    is_free: FreeSpace | None = None,
) -> GoalDraw:
    """The random goal ``X_r = (x, y, theta)``: uniform (by area) in the annular sector around the chair,
    radius in ``[r_min, r_max]``, bearing in ``phi_star +/- phi_r`` (world frame, rad); its heading is the
    bearing from the chair to it.

    With ``is_free``, the goal must be reachable: ``goal_tries`` candidates are drawn and the first free
    one is kept; when the sector is blocked (a wall ahead), the sector is widened (doubling the half-angle)
    toward the free space nearest the joystick direction, up to ``sector_cap``: the assistance must not
    steer the chair far from where the stick points. When nothing is free within the cap there is no
    random goal (``goal`` None).
    """
    first = sample_sector(pose, phi_star, cfg.phi_r, cfg, rng, 1 if is_free is None else cfg.goal_tries)
    if is_free is None:
        return GoalDraw(np.asarray(first[0]), cfg.phi_r)
    half = cfg.phi_r
    cand = first
    while True:
        ok = np.asarray(is_free(cand[:, :2]), dtype=bool)
        if ok.any():
            return GoalDraw(np.asarray(cand[int(np.argmax(ok))]), half)
        if half >= cfg.sector_cap:
            return GoalDraw(None, half)
        half = min(cfg.sector_cap, 2.0 * half)
        cand = sample_sector(pose, phi_star, half, cfg, rng, cfg.goal_tries)


def sample_random_goal(
    pose: FloatArray,
    phi_star: float,
    cfg: IntentionConfig,
    rng: np.random.Generator,
    is_free: FreeSpace | None = None,
) -> FloatArray | None:
    """The goal of :func:`draw_random_goal` (None when ``is_free`` found nothing free within the cap)."""
    return draw_random_goal(pose, phi_star, cfg, rng, is_free).goal


def likelihood(pose: FloatArray, phi_star: float, goals: FloatArray, bearings: FloatArray | None = None) -> FloatArray:
    """Normalised joystick-direction likelihood ``(G,)`` of goals ``(G, 2+)`` (eq. 4, corrected).

    ``L_i = max(0, 1 - |phi_i| / pi)`` with ``phi_i`` the wrapped angle between the joystick direction
    ``phi_star`` and the bearing to goal ``i``; normalised to sum to 1 (uniform if all are 0).
    ``bearings (G,)`` (rad, optional) replace the straight bearings where finite (a goal model's way
    around walls).
    """
    return _likelihood_of(off_angles(pose, phi_star, goals, bearings))


def off_angles(pose: FloatArray, phi_star: float, goals: FloatArray, bearings: FloatArray | None = None) -> FloatArray:
    """``|phi_i|`` ``(G,)`` (rad, in ``[0, pi]``): the wrapped angle between the joystick direction
    ``phi_star`` and the bearing from ``pose (3,)`` to each of ``goals (G, 2+)``, or ``bearings (G,)``
    where finite (as in :func:`likelihood`)."""
    p = np.asarray(pose, dtype=float).reshape(3)
    g = np.asarray(goals, dtype=float).reshape(len(goals), -1)
    bearing = np.arctan2(g[:, 1] - p[1], g[:, 0] - p[0])
    if bearings is not None:
        b = np.asarray(bearings, dtype=float).reshape(-1)
        bearing = np.where(np.isfinite(b), b, bearing)
    return np.asarray(np.abs(wrap_angle(bearing - phi_star)))


def _likelihood_of(off: FloatArray) -> FloatArray:
    raw = np.maximum(0.0, 1.0 - off / math.pi)
    total = raw.sum()
    return raw / total if total > 0.0 else np.full(raw.shape, 1.0 / max(1, raw.size))


def preset_prior(distances: FloatArray, kind: str, prior_range: float) -> FloatArray:
    """Unnormalised prior ``(G,)`` of pre-set goals at ``distances`` (m) from the chair.

    ``linear``: ``max(0, 1 - d / prior_range)`` (the paper's simulation); ``inverse``: ``1 / d`` (eq. 6,
    with ``d`` floored at 1 cm). (``learned`` priors come from a :class:`GoalModel`, not from distances.)
    """
    d = np.asarray(distances, dtype=float)
    if kind == "linear":
        return np.asarray(np.maximum(0.0, 1.0 - d / prior_range))
    if kind == "inverse":
        return np.asarray(1.0 / np.maximum(d, 0.01))
    raise ValueError(f"unknown prior {kind!r}; expected linear or inverse")


def posterior(
    pose: FloatArray,
    phi_star: float,
    random_goal: FloatArray | None,
    preset_goals: FloatArray,
    cfg: IntentionConfig,
    model: GoalModel | None = None,
    on_spot: bool = False,
) -> FloatArray:
    """Posterior ``(G,)`` over ``[X_r, X_1..X_n]`` (the random goal first when given), summing to 1.

    The random goal's prior is ``delta``; the pre-set goals' prior follows ``cfg.prior``: with
    ``learned`` it is ``model.prior``, the likelihood takes the model's bearings, and a pre-set goal
    whose bearing is more than ``reject_angle`` from the joystick direction gets 0; with the other
    priors a pre-set goal more than ``behind_angle`` from it gets 0 (the stick drives away from it), or
    more than ``reject_angle`` while the user turns on the spot (``on_spot``: the stick sideways, no
    speed asked, points the way deliberately; a goal the abandon rule would drop at once is none).
    When every product is 0 the random goal (or a uniform choice among the pre-set goals not excluded;
    all zeros when every one is) takes it all.
    """
    p = np.asarray(pose, dtype=float).reshape(3)
    presets = np.asarray(preset_goals, dtype=float).reshape(-1, 3)
    goals = presets if random_goal is None else np.vstack([np.asarray(random_goal).reshape(1, 3), presets])
    if goals.shape[0] == 0:
        return np.zeros(0)
    bearings = None
    if cfg.prior == "learned":
        if model is None:
            raise ValueError("intention.prior 'learned' needs a goal model (a user profile)")
        prior = np.maximum(np.asarray(model.prior(p, presets), dtype=float).reshape(presets.shape[0]), 0.0)
        prior = np.where(np.isfinite(prior), prior, 0.0)
        if presets.shape[0]:
            b = np.asarray(model.bearings(p, presets), dtype=float).reshape(presets.shape[0])
            bearings = b if random_goal is None else np.concatenate([[np.nan], b])
    else:
        d = np.hypot(presets[:, 0] - p[0], presets[:, 1] - p[1])
        prior = preset_prior(d, cfg.prior, cfg.prior_range)
    off = off_angles(p, phi_star, goals, bearings)
    if bearings is not None:
        # With a learned prior a pre-set goal the abandon rule would reject at once (the model's way round
        # known) is no candidate: its strong prior would otherwise win, be abandoned at the next update
        # and win again.
        excluded = np.isfinite(bearings) & (off > cfg.reject_angle)
    else:
        # A pre-set goal behind the stick is no candidate: eq. 4's likelihood falls only linearly to 0 at
        # pi, so against the random goal's small delta a near one would win at 120 degrees off, be
        # abandoned at the next update and win again, holding a user who turned from it to it.
        excluded = off > (min(cfg.reject_angle, cfg.behind_angle) if on_spot else cfg.behind_angle)
        if random_goal is not None:
            excluded[0] = False
    lik = np.where(excluded, 0.0, _likelihood_of(off))
    if random_goal is not None:
        prior = np.concatenate([[cfg.delta], prior])
    post = lik * prior
    total = post.sum()
    if total <= 0.0 or not np.isfinite(total):
        out = np.zeros(goals.shape[0])
        if random_goal is not None:
            out[0] = 1.0
        elif not excluded.all():
            out[~excluded] = 1.0 / np.count_nonzero(~excluded)
        return out
    return np.asarray(post / total)


def needs_new_goal(
    distance: float | None, distance_at_choice: float, cfg: IntentionConfig, off_angle: float = 0.0
) -> bool:
    """The re-prediction rule: no goal yet, goal reached (``d < d_min``), out of reach
    (``d >= max(d_max, d_0)``), or abandoned: the joystick points more than ``reject_angle`` away from the
    bearing to the goal (``off_angle``, rad)."""
    if distance is None:
        return True
    return distance < cfg.d_min or distance >= max(cfg.d_max, distance_at_choice) or off_angle > cfg.reject_angle


@dataclass(frozen=True)
class IntentionState:
    """The estimator's memory between steps: the chosen goal and its distance when chosen (``d_0``)."""

    goal: FloatArray | None = None
    d0: float = 0.0
    is_random: bool = True
    preset_index: int = -1


@dataclass(frozen=True)
class IntentionEstimate:
    """One step's estimate: the short-term goal ``X_g``, its confidence ``P_g``, the candidates
    ``(G, 3)`` (random goal first when one was drawn) with their posterior, and whether it was re-chosen."""

    goal: FloatArray | None
    confidence: float
    candidates: FloatArray = field(default_factory=lambda: np.zeros((0, 3)))
    posterior: FloatArray = field(default_factory=lambda: np.zeros(0))
    is_random: bool = True
    renewed: bool = False


class IntentionEstimator:
    """Keeps the short-term goal between steps and re-predicts it by the rule of DESIGN 5.

    Each :meth:`update` with a joystick away from rest recomputes the confidence of the kept goal; a new
    goal is drawn (random goal + posterior over all candidates) only when the rule asks for one. With the
    joystick at rest the goal is kept and the confidence left as it was. ``model`` (a
    :class:`GoalModel`) is required by ``cfg.prior = "learned"`` and used only then: its bearings also
    decide when a kept pre-set goal is abandoned.
    """

    def __init__(self, cfg: IntentionConfig, rng: np.random.Generator, model: GoalModel | None = None) -> None:
        if cfg.prior == "learned" and model is None:
            raise ValueError("intention.prior 'learned' needs a goal model (a user profile)")
        self.cfg = cfg
        self.rng = rng
        self.model = model if cfg.prior == "learned" else None
        self.state = IntentionState()
        self._last = IntentionEstimate(goal=None, confidence=0.0)
        #: Random goals drawn (``draws``), widened (``widened``), widened up to the sector's cap
        #: (``cap_reached``) and, of those, with nothing free within it (``none_free``).
        self.stats: Counter[str] = Counter()

    def reset(self, rng: np.random.Generator | None = None) -> None:
        if rng is not None:
            self.rng = rng
        self.state = IntentionState()
        self._last = IntentionEstimate(goal=None, confidence=0.0)
        self.stats = Counter()

    @property
    def last(self) -> IntentionEstimate:
        return self._last

    def adopt(self, estimate: IntentionEstimate) -> None:
        """Report ``estimate`` as the last one: the goal estimated by another estimator (for an assistant
        whose slow loop runs elsewhere, see ``Assistant.use_plan``)."""
        self._last = estimate

    def update(
        self,
        pose: FloatArray,
        phi_star: float | None,
        preset_goals: FloatArray | None = None,
        is_free: FreeSpace | None = None,
        on_spot: bool = False,
    ) -> IntentionEstimate:
        """Estimate for the chair at ``pose (3,)`` with joystick direction ``phi_star`` (world, rad) or
        ``None`` when the stick is at rest. ``preset_goals`` is ``(n, 3)``; ``is_free`` (optional) keeps
        random goals out of obstacles (see :func:`sample_random_goal`); ``on_spot``: the user turns on the
        spot (:func:`posterior`)."""
        presets = np.zeros((0, 3)) if preset_goals is None else np.asarray(preset_goals, float).reshape(-1, 3)
        p = np.asarray(pose, dtype=float).reshape(3)
        if phi_star is None or not math.isfinite(phi_star):
            self._last = IntentionEstimate(
                self.state.goal,
                self._last.confidence,
                self._last.candidates,
                self._last.posterior,
                self.state.is_random,
                renewed=False,
            )
            return self._last
        st = self.state
        dist = None if st.goal is None else math.hypot(st.goal[0] - p[0], st.goal[1] - p[1])
        off = 0.0
        if st.goal is not None and dist is not None and dist > 1e-9:
            bearing = math.atan2(st.goal[1] - p[1], st.goal[0] - p[0])
            if self.model is not None and not st.is_random:
                way = float(np.asarray(self.model.bearings(p, st.goal.reshape(1, 3)), dtype=float).reshape(-1)[0])
                bearing = way if math.isfinite(way) else bearing
            off = abs(float(wrap_angle(bearing - phi_star)))
        if needs_new_goal(dist, st.d0, self.cfg, off):
            return self._renew(p, phi_star, presets, is_free, on_spot)
        return self._kept(p, phi_star, presets, on_spot)

    def _renew(
        self, p: FloatArray, phi_star: float, presets: FloatArray, is_free: FreeSpace | None, on_spot: bool = False
    ) -> IntentionEstimate:
        """A new goal: a random goal drawn in the sector, and the posterior over it and the pre-set goals.
        Without a free random goal the pre-set goals compete alone (no goal when there is none)."""
        draw = draw_random_goal(p, phi_star, self.cfg, self.rng, is_free)
        self._count(draw)
        x_r = draw.goal
        post = posterior(p, phi_star, x_r, presets, self.cfg, self.model, on_spot)
        candidates = presets if x_r is None else np.vstack([x_r[None, :], presets])
        if candidates.shape[0] == 0:
            self.state = IntentionState()
            self._last = IntentionEstimate(None, 0.0, candidates, post, True, renewed=True)
            return self._last
        k = int(np.argmax(post))
        if post[k] <= 0.0:
            # no free random goal and every pre-set goal behind the stick: no goal (the user steers)
            self.state = IntentionState()
            self._last = IntentionEstimate(None, 0.0, candidates, post, True, renewed=True)
            return self._last
        goal = candidates[k].copy()
        is_random = x_r is not None and k == 0
        index = k - 1 if x_r is not None else k
        self.state = IntentionState(
            goal, math.hypot(goal[0] - p[0], goal[1] - p[1]), is_random=is_random, preset_index=index
        )
        self._last = IntentionEstimate(goal, float(post[k]), candidates, post, is_random, renewed=True)
        return self._last

    def _count(self, draw: GoalDraw) -> None:
        self.stats["draws"] += 1
        if draw.half_angle > self.cfg.phi_r:
            self.stats["widened"] += 1
        if draw.half_angle >= self.cfg.sector_cap > self.cfg.phi_r:
            self.stats["cap_reached"] += 1
            if draw.goal is None:
                self.stats["none_free"] += 1

    def _kept(self, p: FloatArray, phi_star: float, presets: FloatArray, on_spot: bool = False) -> IntentionEstimate:
        # Kept goal: its confidence against the other candidates under the current joystick. A kept
        # pre-set goal competes with a virtual random goal at the sector's mid radius (no RNG draw).
        st = self.state
        assert st.goal is not None
        if st.is_random:
            rival = st.goal
            k = 0
        else:
            r_mid = 0.5 * (self.cfg.r_min + self.cfg.r_max)
            rival = np.array([p[0] + r_mid * math.cos(phi_star), p[1] + r_mid * math.sin(phi_star), phi_star])
            k = st.preset_index + 1 if 0 <= st.preset_index < presets.shape[0] else -1
        candidates = np.vstack([rival[None, :], presets])
        post = posterior(p, phi_star, rival, presets, self.cfg, self.model, on_spot)
        conf = float(post[k]) if k >= 0 and post.size else 0.0
        self._last = IntentionEstimate(st.goal, conf, candidates, post, st.is_random, renewed=False)
        return self._last


__all__ = [
    "FreeSpace",
    "GoalDraw",
    "GoalModel",
    "IntentionEstimate",
    "IntentionEstimator",
    "IntentionState",
    "draw_random_goal",
    "likelihood",
    "needs_new_goal",
    "off_angles",
    "posterior",
    "preset_prior",
    "sample_random_goal",
    "sample_sector",
]
