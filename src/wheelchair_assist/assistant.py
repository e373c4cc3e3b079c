"""The framework: joystick, pose and scene in, blended velocity out (paper Fig. 2), with DESIGN 11's
safety rules always on.

Two entry points, so that a robot can run them at two rates:

- :meth:`Assistant.plan` (slow, e.g. 5-10 Hz): short-term goal (intention) and the local plan;
- :meth:`Assistant.control` (fast, e.g. 20-50 Hz): input checks, ``d_A``, tracking of the newest plan,
  the blend and the limits. It never waits for the planner.

:meth:`Assistant.step` runs both, planning when the planner period has elapsed.
"""

from __future__ import annotations

import enum
import math
import numbers
from collections import Counter
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from typing import cast

import numpy as np

from .config import AssistantConfig, ConfigError
from .control import KanayamaTracker, axes_to_command, joystick_direction, read_axes
from .danger import danger_distance, danger_distance_from_config, free_goals
from .geometry import BoolArray, FloatArray, TimedPath
from .intention import GoalModel, IntentionEstimate, IntentionEstimator
from .planning import Planner, PlanRequest, PlanResult, PlanStatus, Scene
from .sharing import ALPHA_V_MAX, assistance_gains, blend, clip_command
from .social import Group, Person, SocialScene


class Flag(enum.Enum):
    """What the assistant noticed in a step. Stop flags force the command to zero (within the braking
    limits); the others are reports."""

    JOYSTICK_AT_REST = "joystick_at_rest"
    INVALID_JOYSTICK = "invalid_joystick"
    JOYSTICK_CLIPPED = "joystick_clipped"
    STALE_JOYSTICK = "stale_joystick"
    STALE_SCAN = "stale_scan"
    STALE_POSE = "stale_pose"
    INVALID_POSE = "invalid_pose"
    INVALID_POINTS = "invalid_points"
    INVALID_PEOPLE = "invalid_people"
    NO_GOAL = "no_goal"
    NO_PLAN = "no_plan"
    PLAN_EXPIRED = "plan_expired"
    PLANNER_FAILED = "planner_failed"
    KEPT_LAST_PATH = "kept_last_path"
    PATH_UNSAFE = "path_unsafe"
    OUTPUT_CLIPPED = "output_clipped"
    # Appended (recordings store flags as bits in this order).
    INVALID_TIME = "invalid_time"
    INVALID_VELOCITY = "invalid_velocity"
    PEOPLE_LIMITED = "people_limited"
    INVALID_GOALS = "invalid_goals"
    POSE_JUMP = "pose_jump"
    SCAN_BLIND = "scan_blind"


STOP_FLAGS = frozenset(
    {
        Flag.INVALID_TIME,
        Flag.JOYSTICK_AT_REST,
        Flag.INVALID_JOYSTICK,
        Flag.STALE_JOYSTICK,
        Flag.STALE_SCAN,
        Flag.SCAN_BLIND,
        Flag.STALE_POSE,
        Flag.INVALID_POSE,
    }
)
# The order in which a stop is explained when several hold.
_STOP_ORDER = (
    Flag.INVALID_TIME,
    Flag.INVALID_POSE,
    Flag.STALE_POSE,
    Flag.STALE_SCAN,
    Flag.SCAN_BLIND,
    Flag.STALE_JOYSTICK,
    Flag.INVALID_JOYSTICK,
    Flag.JOYSTICK_AT_REST,
)


@dataclass(frozen=True, eq=False)
class Observation:
    """One step's inputs, in the world frame, at time ``t`` (s).

    ``joystick = (jx, jy)`` raw axes; ``points (N, 2)`` obstacle points (a scan already in the world);
    ``segments (M, 4)`` map walls; ``preset_goals (n, 3)``. A ``*_stamp`` is when that input was
    measured (default: ``t``); inputs older than their timeout stop the chair. ``velocity`` is the
    measured ``(v, omega)``, used only by the planner (default: the last command).
    """

    t: float
    pose: FloatArray
    joystick: tuple[float, float]
    points: FloatArray | None = None
    segments: FloatArray | None = None
    people: Sequence[Person] = ()
    groups: Sequence[Group] = ()
    preset_goals: FloatArray | None = None
    velocity: tuple[float, float] | None = None
    joystick_stamp: float | None = None
    scan_stamp: float | None = None
    pose_stamp: float | None = None


@dataclass(frozen=True, eq=False)
class AssistOutput:
    """The command and why: velocities in m/s and rad/s, ``d_A`` in m."""

    t: float
    v: float
    omega: float
    v_op: float
    omega_op: float
    v_r: float
    omega_r: float
    alpha_v: float
    alpha_omega: float
    d_A: float
    goal: FloatArray | None
    confidence: float
    path: TimedPath | None
    flags: frozenset[Flag]
    stop_reason: Flag | None
    rejected: dict[str, int] = field(default_factory=dict)

    @property
    def stopped(self) -> bool:
        return self.stop_reason is not None


@dataclass(frozen=True, eq=False)
class PlanOutput:
    """What a planning cycle produced (``result`` is None when no planner ran)."""

    t: float
    intention: IntentionEstimate
    result: PlanResult | None
    flags: frozenset[Flag]
    scene: Scene


#: Largest coordinate (m) an input point may have; farther ones are rejected as out of range.
MAX_COORDINATE = 1.0e6
#: Fastest a person may be reported to move (m/s); a faster velocity is rejected (zeroed).
MAX_PERSON_SPEED = 15.0


def _number(value: object) -> float | None:
    """``value`` as a finite float, or None (non-numbers, booleans, NaN and infinities)."""
    if isinstance(value, bool | np.bool_) or not isinstance(value, numbers.Real):
        return None
    f = float(value)
    return f if math.isfinite(f) else None


def _read_pose(pose: object) -> FloatArray | None:
    """The pose as ``(3,)`` floats, or None when it is not three finite numbers within range."""
    try:
        arr = np.asarray(pose, dtype=float)
    except (TypeError, ValueError):
        return None
    if arr.size != 3:
        return None
    arr = arr.reshape(3)
    if not (np.isfinite(arr).all() and (np.abs(arr[:2]) <= MAX_COORDINATE).all()):
        return None
    return arr


def _read_stick(joystick: object) -> tuple[float, float]:
    """The two axes of ``joystick``, NaN when it is not a pair (then read as invalid, hence at rest)."""
    try:
        pair = tuple(cast(Iterable[object], joystick))
    except TypeError:
        return math.nan, math.nan
    if len(pair) != 2:
        return math.nan, math.nan
    x, y = _number(pair[0]), _number(pair[1])
    return (math.nan if x is None else x), (math.nan if y is None else y)


@dataclass(frozen=True, eq=False)
class PlanState:
    """What the slow loop hands to the fast one: the path to track, the short-term goal estimate and the
    plan's flags (:meth:`Assistant.plan_state`, :meth:`Assistant.use_plan`)."""

    path: TimedPath | None
    intention: IntentionEstimate
    flags: frozenset[Flag]


def _valid_points(points: FloatArray | None, width: int) -> tuple[FloatArray, int]:
    if points is None:
        return np.zeros((0, width)), 0
    try:
        arr = np.asarray(points, dtype=float)
    except (TypeError, ValueError):  # ragged or non-numeric: nothing of it can be trusted
        return np.zeros((0, width)), max(1, len(points) if hasattr(points, "__len__") else 1)
    if arr.size == 0:
        return np.zeros((0, width)), 0
    if arr.ndim != 2 or arr.shape[1] != width:
        try:
            arr = arr.reshape(-1, width)
        except ValueError:
            return np.zeros((0, width)), int(arr.size)
    # Finite but absurd coordinates (beyond MAX_COORDINATE m) are out of range too: they would overflow
    # the distance computations.
    ok = (np.isfinite(arr) & (np.abs(arr) <= MAX_COORDINATE)).all(axis=1)
    return arr[ok], int(arr.shape[0] - np.count_nonzero(ok))


def _valid_people(people: Sequence[object]) -> tuple[list[Person], list[int], int]:
    """The usable people, the index each had in ``people``, and how many were rejected.

    A person without a finite position within range is dropped; a non-finite heading, or a velocity that
    is not finite or faster than :data:`MAX_PERSON_SPEED`, is zeroed instead (and counted)."""
    kept: list[Person] = []
    index: list[int] = []
    bad = 0
    for i, p in enumerate(people):
        if not isinstance(p, Person):
            bad += 1
            continue
        x, y = _number(p.x), _number(p.y)
        if x is None or y is None or abs(x) > MAX_COORDINATE or abs(y) > MAX_COORDINATE:
            bad += 1
            continue
        theta, vx, vy = _number(p.theta), _number(p.vx), _number(p.vy)
        fast = vx is not None and vy is not None and math.hypot(vx, vy) > MAX_PERSON_SPEED
        if theta is None or vx is None or vy is None or fast:
            bad += 1
            moving = not fast and vx is not None and vy is not None
            p = Person(
                x,
                y,
                0.0 if theta is None else theta,
                vx if moving and vx is not None else 0.0,
                vy if moving and vy is not None else 0.0,
                p.id,
                heading_known=bool(p.heading_known) and theta is not None,
            )
        kept.append(p)
        index.append(i)
    return kept, index, bad


def _valid_group(g: object, row: dict[int, int]) -> Group | None:
    """``g`` with its members renumbered through ``row`` (input index -> kept index), or None when it is
    not a usable group (a lost member, a bad focus or radius)."""
    if not isinstance(g, Group):
        return None
    try:
        members = tuple(row[int(m)] for m in g.members)
        cx, cy = (_number(c) for c in g.center)
    except (KeyError, TypeError, ValueError, OverflowError):
        return None
    radius = _number(g.radius)
    if len(members) < 2 or len(set(members)) != len(members) or cx is None or cy is None or radius is None:
        return None
    if radius < 0.0 or radius > MAX_COORDINATE or abs(cx) > MAX_COORDINATE or abs(cy) > MAX_COORDINATE:
        return None
    return Group(members, (cx, cy), radius, bool(g.walking), g.id)


def _valid_path(result: object) -> bool:
    """Whether a planner's answer is a result whose path (if any) is finite."""
    if not isinstance(result, PlanResult):
        return False
    path = result.path
    if path is None:
        return True
    if not isinstance(path, TimedPath):  # a planner may break its type
        return False  # type: ignore[unreachable]
    rows = np.stack([path.t, path.x, path.y, path.theta, path.v, path.omega])
    return bool(np.isfinite(rows).all() and rows.shape[1] > 0)


class Assistant:
    """Semi-autonomous assistance for one chair.

    ``planner`` is any :class:`~wheelchair_assist.planning.Planner`; without one the assistant tracks
    nothing and brakes its share (``v_r = 0``). ``rng`` seeds the random short-term goals.
    ``goal_model`` (a :class:`~wheelchair_assist.intention.GoalModel`, e.g. from a user profile) is
    required by ``intention.prior = "learned"``: it gives the pre-set goals' prior and bearings, and
    when the short-term goal is a pre-set goal the planner is sent to the model's waypoint on the way
    to it (a goal in another room is not a target a local planner can reach straight).
    """

    def __init__(
        self,
        config: AssistantConfig | None = None,
        planner: Planner | None = None,
        *,
        rng: int | np.random.Generator | None = None,
        goal_model: GoalModel | None = None,
    ) -> None:
        self.config = config if config is not None else AssistantConfig()
        if self.config.intention.prior == "learned" and goal_model is None:
            raise ConfigError(
                "intention.prior: 'learned' needs a goal model: load a user profile (--profile PROFILE)",
                "intention.prior",
            )
        self.planner = planner
        self.tracker = KanayamaTracker(self.config.tracking)
        self._rng = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
        self.intention = IntentionEstimator(self.config.intention, self._rng, goal_model)
        self._waypoint: FloatArray | None = None
        self._waypoint_goal: FloatArray | None = None
        if self.planner is not None:
            # The planner draws from the same seed, so that an assistant built with `rng` is reproducible
            # without a reset.
            self.planner.reset(int(self._rng.integers(2**63)))
        self._path: TimedPath | None = None
        self._path_stamp = -math.inf
        self._last_t: float | None = None
        self._last_plan_t = -math.inf
        self._prev = (0.0, 0.0)
        self._ref = (0.0, 0.0)
        self._last_pose: FloatArray | None = None
        self._blind = False
        self._scan_key: object = None
        self._near_returns = 0
        self._scene = Scene()
        self._plan_flags: frozenset[Flag] = frozenset()
        self.rejected: Counter[str] = Counter()
        self.last_planner_error = ""

    # -- lifecycle ----------------------------------------------------------------------------------

    def reset(self, seed: int | np.random.Generator | None = None) -> None:
        """Forget the goal, the plan and the last command; reseed the goal draws (and the planner)."""
        self._rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
        self.intention.reset(self._rng)
        self._waypoint = None
        self._waypoint_goal = None
        if self.planner is not None:
            self.planner.reset(int(self._rng.integers(2**63)))
        self._path = None
        self._path_stamp = -math.inf
        self._last_t = None
        self._last_plan_t = -math.inf
        self._prev = (0.0, 0.0)
        self._ref = (0.0, 0.0)
        self._last_pose = None
        self._blind = False
        self._scan_key = None
        self._near_returns = 0
        self._scene = Scene()
        self._plan_flags = frozenset()
        self.rejected = Counter()

    @property
    def path(self) -> TimedPath | None:
        return self._path

    def plan_state(self) -> PlanState:
        """The result of the last :meth:`plan`, as :meth:`control` uses it."""
        return PlanState(self._path, self.intention.last, self._plan_flags)

    def use_plan(self, state: PlanState) -> None:
        """Track a plan made by another assistant with the same configuration, for instance one whose
        :meth:`plan` runs in another process so that the fast loop never shares an interpreter with the
        planner. :meth:`control` then behaves as if this assistant had made that plan."""
        self._path = state.path
        self._plan_flags = state.flags
        self.intention.adopt(state.intention)

    @property
    def scene(self) -> Scene:
        return self._scene

    # -- the two loops ------------------------------------------------------------------------------

    def build_scene(self, obs: Observation) -> tuple[Scene, set[Flag]]:
        """The checked scene of an observation; rejected inputs are counted and flagged.

        Beyond the checks of DESIGN 11, at most ``safety.max_people`` people are kept, the nearest to the
        chair (``PEOPLE_LIMITED``): the cost of a planning cycle grows with the people, and the farthest
        ones cannot matter to a short-term plan."""
        flags: set[Flag] = set()
        points, bad_pts = _valid_points(obs.points, 2)
        segments, bad_seg = _valid_points(obs.segments, 4)
        if bad_pts + bad_seg:
            flags.add(Flag.INVALID_POINTS)
            self.rejected["points"] += bad_pts + bad_seg
        try:
            given = list(obs.people)
        except TypeError:
            given = []
            flags.add(Flag.INVALID_PEOPLE)
            self.rejected["people"] += 1
        people, index, bad_people = _valid_people(given)
        if bad_people:
            flags.add(Flag.INVALID_PEOPLE)
            self.rejected["people"] += bad_people
        limit = self.config.safety.max_people
        if len(people) > limit:
            pose = _read_pose(obs.pose)
            centre = pose[:2] if pose is not None else np.zeros(2)
            xy = np.array([(q.x, q.y) for q in people])
            nearest = np.sort(np.argpartition(np.hypot(*(xy - centre).T), limit - 1)[:limit])
            self.rejected["people_limited"] += len(people) - limit
            people = [people[i] for i in nearest]
            index = [index[i] for i in nearest]
            flags.add(Flag.PEOPLE_LIMITED)
        # Group members are indices into the observation's people: renumber them into the kept ones, and
        # drop a group that lost a member or has a bad focus or radius.
        row = {orig: k for k, orig in enumerate(index)}
        good_groups = []
        groups: list[object]
        try:
            groups = list(obs.groups)
        except TypeError:
            groups = [None]
        for g in groups:
            valid = _valid_group(g, row)
            if valid is None:
                flags.add(Flag.INVALID_PEOPLE)
                self.rejected["groups"] += 1
            else:
                good_groups.append(valid)
        social = SocialScene(tuple(people), tuple(good_groups), self.config.social)
        t = _number(obs.t)
        return Scene(points, segments, social, 0.0 if t is None else t), flags

    def plan(self, obs: Observation, scene: Scene | None = None) -> PlanOutput:
        """Update the short-term goal and, with a planner and a policy other than ``none``, the plan."""
        flags: set[Flag] = set()
        if scene is None:
            scene, flags = self.build_scene(obs)
        self._scene = scene
        pose = _read_pose(obs.pose)
        t = _number(obs.t)
        if pose is None or t is None:
            self._plan_flags = frozenset({Flag.INVALID_POSE if pose is None else Flag.INVALID_TIME})
            return PlanOutput(math.nan if t is None else t, self.intention.last, None, self._plan_flags, scene)
        reading = read_axes(*_read_stick(obs.joystick), self.config.joystick)
        phi_star = None if reading.at_rest else float(pose[2] + joystick_direction(reading.jx, reading.jy))
        presets, bad = _valid_points(obs.preset_goals, 3)
        if bad:
            flags.add(Flag.INVALID_GOALS)
            self.rejected["preset_goals"] += bad
        fp = self.config.chair.footprint

        def is_free(goals: FloatArray) -> BoolArray:
            return free_goals(
                pose[:2],
                goals,
                fp,
                points=scene.points,
                segments=scene.segments,
                contours=scene.social.contour_array,
            )

        estimate = self.intention.update(pose, phi_star, presets, is_free)
        self._last_plan_t = t
        result: PlanResult | None = None
        if estimate.goal is None:
            flags.add(Flag.NO_GOAL)
        elif self.planner is not None and self.config.sharing.policy != "none":
            velocity = self._measured_velocity(obs, flags)
            # Under the proposed sharing the user keeps at least (1 - alpha_v) of the speed: tell the planner.
            v_op = axes_to_command(reading.jx, reading.jy, self.config.chair)[0]
            keep = 0.0 if self.config.sharing.policy == "uniform" else (1.0 - ALPHA_V_MAX) * max(0.0, v_op)
            target = self._target(pose, estimate)
            request = PlanRequest(t, pose, velocity, target, scene, min_speed=keep)
            answer: object
            try:
                answer = self.planner.plan(request)
            except Exception as exc:  # the control loop must survive any planner fault
                answer = exc
            if isinstance(answer, Exception) or not _valid_path(answer):
                # A raise, or nonsense (not a PlanResult, a non-finite path): a failed cycle.
                flags.add(Flag.PLANNER_FAILED)
                self.rejected["planner_errors"] += 1
                self.last_planner_error = repr(answer) if isinstance(answer, Exception) else f"bad result {answer!r}"
                result = None
            else:
                assert isinstance(answer, PlanResult)
                result = answer
            if result is not None and result.path is not None and result.status is not PlanStatus.FAILED:
                self._path = result.path
                self._path_stamp = t
            else:
                if result is not None and result.status is PlanStatus.FAILED:
                    flags.add(Flag.PLANNER_FAILED)
                if self._path is not None and self._path_safe(self._path, t, scene):
                    flags.add(Flag.KEPT_LAST_PATH)
                else:
                    flags.add(Flag.NO_PLAN)
                    self._path = None
        self._plan_flags = frozenset(flags)
        return PlanOutput(t, estimate, result, self._plan_flags, scene)

    def _measured_velocity(self, obs: Observation, flags: set[Flag]) -> tuple[float, float]:
        """``obs.velocity`` when it is two finite numbers within twice the chair's limits, else the last
        command (``INVALID_VELOCITY``)."""
        if obs.velocity is None:
            return self._prev
        chair = self.config.chair
        v, w = _read_stick(obs.velocity)  # NaN for anything but two finite numbers
        if abs(v) <= 2.0 * max(chair.v_max, -chair.v_min) and abs(w) <= 2.0 * chair.omega_max:
            return v, w
        flags.add(Flag.INVALID_VELOCITY)
        self.rejected["velocity"] += 1
        return self._prev

    def control(self, obs: Observation, scene: Scene | None = None) -> AssistOutput:
        """One fast-loop step: the blended, clipped command for ``obs``."""
        cfg = self.config
        flags: set[Flag] = set(self._plan_flags - {Flag.INVALID_POINTS, Flag.INVALID_PEOPLE, Flag.PEOPLE_LIMITED})
        if scene is None:
            scene, scene_flags = self.build_scene(obs)
            flags |= scene_flags
        t_read = _number(obs.t)
        if t_read is None:
            # No usable clock: no input can be shown fresh, and the braking runs at the nominal period.
            flags.add(Flag.INVALID_TIME)
            self.rejected["time"] += 1
            t = self._last_t + 1.0 / cfg.control_rate_hz if self._last_t is not None else 0.0
        else:
            t = t_read
        dt = (t - self._last_t) if self._last_t is not None else 1.0 / cfg.control_rate_hz
        if not math.isfinite(dt) or dt <= 0.0:
            dt = 1.0 / cfg.control_rate_hz
        self._last_t = t

        reading = read_axes(*_read_stick(obs.joystick), cfg.joystick)
        if not reading.valid:
            flags.add(Flag.INVALID_JOYSTICK)
            self.rejected["joystick"] += 1
        if reading.clipped:
            flags.add(Flag.JOYSTICK_CLIPPED)
        if reading.at_rest:
            flags.add(Flag.JOYSTICK_AT_REST)
        safety = cfg.safety
        for raw_stamp, timeout, flag in (
            (obs.joystick_stamp, safety.joystick_timeout, Flag.STALE_JOYSTICK),
            (obs.scan_stamp, safety.scan_timeout, Flag.STALE_SCAN),
            (obs.pose_stamp, safety.pose_timeout, Flag.STALE_POSE),
        ):
            if raw_stamp is None:
                continue
            stamp = _number(raw_stamp)
            # Older than its timeout, or from further in the future than that (a clock that cannot be
            # trusted): stale either way.
            if stamp is None or abs(t - stamp) > timeout:
                flags.add(flag)
        read_pose = _read_pose(obs.pose)
        if read_pose is None:
            flags.add(Flag.INVALID_POSE)
            self.rejected["pose"] += 1
        elif self._pose_jumped(read_pose, dt):
            # The localisation jumped (relocalised, or failed): the path was planned in the old frame.
            # Drop it and plan again at the next step; the user keeps driving meanwhile.
            flags.add(Flag.POSE_JUMP)
            self.rejected["pose_jumps"] += 1
            self._path = None
            self._last_plan_t = -math.inf
        if read_pose is not None:
            self._last_pose = read_pose
        pose = read_pose if read_pose is not None else np.zeros(3)
        if obs.points is not None and self._scan_blind(obs.scan_stamp, scene.points, pose, reading.at_rest):
            flags.add(Flag.SCAN_BLIND)

        v_op, omega_op = axes_to_command(reading.jx, reading.jy, cfg.chair)
        if Flag.STALE_JOYSTICK in flags:
            v_op, omega_op = 0.0, 0.0
        stop = next((f for f in _STOP_ORDER if f in flags), None)
        estimate = self.intention.last
        if stop is not None:
            clipped = clip_command(0.0, 0.0, *self._prev, dt, cfg.chair)
            self._prev = (clipped.v, clipped.omega)
            return AssistOutput(
                t,
                clipped.v,
                clipped.omega,
                v_op,
                omega_op,
                0.0,
                0.0,
                0.0,
                0.0,
                math.nan,
                estimate.goal,
                estimate.confidence,
                self._path,
                frozenset(flags),
                stop,
                dict(self.rejected),
            )

        d_A = danger_distance_from_config(
            pose,
            cfg.chair.footprint,
            cfg.danger,
            cfg.sharing.d_Amax,
            points=scene.points,
            segments=scene.segments,
            contours=scene.social.contour_array,
            command=(v_op, omega_op),
        )
        v_r, omega_r = 0.0, 0.0
        path = self._path
        if path is not None and t > path.end_time + cfg.safety.path_timeout:
            flags.add(Flag.PLAN_EXPIRED)
            path = None
        if path is not None:
            v_r, omega_r = self._smooth_reference(*self.tracker.command(pose, path, t), dt)
        else:
            self._ref = (0.0, 0.0)  # no plan: the assistance asks to brake at once (DESIGN 11)
            if cfg.sharing.policy != "none":
                flags.add(Flag.NO_PLAN)
        a_v, a_w = assistance_gains(
            cfg.sharing.policy, d_A, cfg.sharing.d_Amin, cfg.sharing.d_Amax, estimate.confidence
        )
        if path is None and cfg.sharing.policy != "none":
            # No plan: the assistance cannot steer, so it guards the speed (docs/decisions.md). The user
            # steers; the speed is at most the one from which the chair stops short of the first danger on
            # the user's own path. Blending v_r = 0 with the same A held the steering at alpha_omega = 1
            # while the chair drove on at (1 - alpha_v) of the user's speed.
            a_v, a_w = self._guarded_share(pose, v_op, omega_op, scene), 0.0
        v, w = blend(v_op, omega_op, v_r, omega_r, a_v, a_w)
        clipped = clip_command(v, w, *self._prev, dt, cfg.chair)
        if clipped.clipped:
            flags.add(Flag.OUTPUT_CLIPPED)
        self._prev = (clipped.v, clipped.omega)
        return AssistOutput(
            t,
            clipped.v,
            clipped.omega,
            v_op,
            omega_op,
            v_r,
            omega_r,
            a_v,
            a_w,
            d_A,
            estimate.goal,
            estimate.confidence,
            path,
            frozenset(flags),
            None,
            dict(self.rejected),
        )

    def step(self, obs: Observation) -> AssistOutput:
        """Plan if the planner period has elapsed, then control: the single-threaded loop."""
        scene, flags = self.build_scene(obs)
        t = _number(obs.t)
        # A clock that went backwards (a restarted source) plans at once rather than waiting for it.
        if t is not None and (
            t - self._last_plan_t >= 1.0 / self.config.planner_rate_hz - 1e-9 or t < self._last_plan_t
        ):
            self.plan(obs, scene)
        self._scene = scene
        out = self.control(obs, scene)
        if flags:
            out = _with_flags(out, flags)
        return out

    # -- helpers ------------------------------------------------------------------------------------

    def _guarded_share(self, pose: FloatArray, v_op: float, omega_op: float, scene: Scene) -> float:
        """The share of the speed taken without a plan: ``1 - v_safe / |v_op|`` when the user asks for more
        than ``v_safe``, the speed from which the chair (one control period later, braking at
        ``a_brake``) stops ``stop_margin`` short of the first danger on the user's own command
        (``user_path``); else 0."""
        if v_op == 0.0:
            return 0.0
        chair, safety = self.config.chair, self.config.safety
        horizon = max(chair.v_max, -chair.v_min) ** 2 / (2.0 * chair.a_brake) + safety.stop_margin + 0.1
        free = danger_distance(
            pose,
            chair.footprint,
            points=scene.points,
            segments=scene.segments,
            contours=scene.social.contour_array,
            mode="user_path",
            command=(v_op, omega_op),
            horizon=horizon,
            step=self.config.danger.user_path_step,
        )
        # Room to stop in: the free arc less the margin and the search's resolution; one control period
        # is driven before the next command (v dt + v^2 / (2 a_brake) <= room).
        room = max(0.0, free - safety.stop_margin - self.config.danger.user_path_step)
        a_dt = chair.a_brake / self.config.control_rate_hz
        v_safe = math.sqrt(a_dt * a_dt + 2.0 * chair.a_brake * room) - a_dt
        return 0.0 if abs(v_op) <= v_safe else 1.0 - v_safe / abs(v_op)

    def _scan_blind(self, stamp: float | None, points: FloatArray, pose: FloatArray, at_rest: bool) -> bool:
        """Whether the laser is blind: a scan without a single return after one with at least
        ``safety.blind_points`` returns within ``safety.blind_range`` of the chair (a near wall cannot
        vanish in one scan period), until a scan with returns arrives or the user lets go of the stick
        (which acknowledges it: the empty scans are then believed, an open space). Each new scan (a new
        stamp; every step without stamps) is judged once."""
        safety = self.config.safety
        if safety.blind_points == 0:
            return False
        if at_rest and self._blind:
            self._blind = False
            self._near_returns = 0
        key = stamp if stamp is not None else object()
        if key == self._scan_key:
            return self._blind
        self._scan_key = key
        if points.shape[0] == 0:
            if self._near_returns >= safety.blind_points:
                self._blind = True
                self.rejected["blind_scans"] += 1
            return self._blind
        near = np.hypot(points[:, 0] - pose[0], points[:, 1] - pose[1]) <= safety.blind_range
        self._near_returns = int(np.count_nonzero(near))
        self._blind = False
        return False

    def _pose_jumped(self, pose: FloatArray, dt: float) -> bool:
        """Whether ``pose`` is farther from the last one than the chair can move in ``dt`` (twice its
        limits, plus 10 cm and 0.1 rad for the noise of a localisation)."""
        last = self._last_pose
        if last is None:
            return False
        chair = self.config.chair
        step = math.hypot(pose[0] - last[0], pose[1] - last[1])
        turn = abs(math.remainder(float(pose[2] - last[2]), math.tau))
        return step > 2.0 * max(chair.v_max, -chair.v_min) * dt + 0.1 or turn > 2.0 * chair.omega_max * dt + 0.1

    def _target(self, pose: FloatArray, estimate: IntentionEstimate) -> FloatArray:
        """Where the planner goes: the short-term goal, or the goal model's waypoint toward a pre-set goal."""
        assert estimate.goal is not None
        model = self.intention.model
        if model is None or estimate.is_random:
            self._waypoint = self._waypoint_goal = None
            return estimate.goal
        same = self._waypoint_goal is not None and bool(np.allclose(self._waypoint_goal, estimate.goal))
        way = model.waypoint(pose, estimate.goal, self._waypoint if same else None)
        self._waypoint = None if way is None else np.asarray(way, dtype=float).reshape(3)
        self._waypoint_goal = np.asarray(estimate.goal, dtype=float).copy()
        if self._waypoint is None or not np.isfinite(self._waypoint).all():
            self._waypoint = None
            return estimate.goal
        return self._waypoint

    def _smooth_reference(self, v_r: float, omega_r: float, dt: float) -> tuple[float, float]:
        """First-order low-pass (time constant ``tracking.smoothing_s``) on the assistance's command: each
        new plan and each node of a plan steps the tracker's output, which the chair would feel as jerk."""
        tau = self.config.tracking.smoothing_s
        if tau <= 0.0:
            self._ref = (v_r, omega_r)
            return v_r, omega_r
        k = dt / (tau + dt)
        v = self._ref[0] + k * (v_r - self._ref[0])
        w = self._ref[1] + k * (omega_r - self._ref[1])
        self._ref = (v, w)
        return v, w

    def _path_safe(self, path: TimedPath, t: float, scene: Scene) -> bool:
        """Whether the rest of ``path`` after ``t`` is still clear of the newest obstacles and spaces."""
        if t > path.end_time:
            return False
        rest = path.after(t).poses
        fp = self.config.chair.footprint
        gap = np.minimum(fp.clearance_points(rest, scene.points), fp.clearance_segments(rest, scene.segments))
        if scene.social.people or scene.social.groups:
            gap = np.minimum(gap, fp.clearance_regions(rest, scene.social.contour_array))
        return bool((gap > 0.0).all())


def _with_flags(out: AssistOutput, flags: set[Flag]) -> AssistOutput:
    return AssistOutput(
        out.t,
        out.v,
        out.omega,
        out.v_op,
        out.omega_op,
        out.v_r,
        out.omega_r,
        out.alpha_v,
        out.alpha_omega,
        out.d_A,
        out.goal,
        out.confidence,
        out.path,
        out.flags | frozenset(flags),
        out.stop_reason,
        out.rejected,
    )


__all__ = ["STOP_FLAGS", "AssistOutput", "Assistant", "Flag", "Observation", "PlanOutput", "PlanState"]
