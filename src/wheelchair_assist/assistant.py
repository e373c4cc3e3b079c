"""The framework: joystick, pose and scene in, blended velocity out (paper Fig. 2), with DESIGN 11's
safety rules always on.

Two entry points, so that a robot can run them at two rates:

- :meth:`Assistant.plan` (slow, e.g. 5-10 Hz): short-term goal (intention) and the local plan;
- :meth:`Assistant.control` (fast, e.g. 20-50 Hz): ``d_A``, tracking of the newest plan, the blend and
  the limits. It never waits for the planner.

:meth:`Assistant.step` runs both, planning when the planner period has elapsed. Each step's inputs are
read and checked once (:func:`~wheelchair_assist.observation.check_inputs`); both loops take the result.

What the slow loop hands to the fast one is one immutable :class:`PlanState` (path, short-term goal
estimate, flags, stamp), swapped whole by :meth:`Assistant.plan` and :meth:`Assistant.use_plan` and read
once per control step, so that a control step never mixes two plans even when the plans come from
another thread. The fast loop never writes it: a pose jump it notices makes every plan stamped before the
jump unusable.

Safety never depends on the planner keeping up. Each control step checks the tracked path's next
stretch (the length the chair needs to stop, :attr:`Assistant.stop_length`) against the newest scan,
walls and people taken where they will be over the stopping horizon (:attr:`Assistant.prediction_horizon`;
``d_A`` takes them so too); a blocked stretch (``PATH_UNSAFE``), a plan older than
``safety.plan_max_age`` (``PLAN_STALE``; :attr:`AssistOutput.plan_age` reports the age every step), an
expired path, no goal, a failed planner whose last path is no longer clear, or a pose jump leave the
step without a plan. Without a plan a policy that plans does not steer: the user steers and the speed is
guarded, at most the speed from which the chair stops ``safety.stop_margin`` short of the first danger
on the user's own path, danger it already touches not holding it while it leaves (DESIGN 11 as the code
has it; docs/decisions.md).
"""

from __future__ import annotations

import dataclasses
import math
from collections import Counter
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from .config import AssistantConfig, ConfigError
from .control import KanayamaTracker, axes_to_command, joystick_direction
from .danger import (
    Discs,
    blocked_poses,
    free_goals,
    free_headings,
    guard_distance,
    predicted_danger_distance,
    stop_speed,
)
from .geometry import BoolArray, FloatArray, TimedPath, point_point_distances, wrap_angle
from .intention import GoalModel, IntentionEstimate, IntentionEstimator
from .monitors import AligningManoeuvre, BlindLaserMonitor, PoseJumpMonitor, ReferenceSmoother
from .observation import (
    MAX_COORDINATE,
    MAX_PERSON_SPEED,
    SCENE_FLAGS,
    STOP_FLAGS,
    STOP_ORDER,
    CheckedInputs,
    Flag,
    InputState,
    Observation,
    check_inputs,
    check_scene,
    read_pose,
)
from .planning import Planner, PlanRequest, PlanResult, PlanStatus, Scene
from .sharing import SharingContext, SharingPolicy, blend, clip_command, make_policy
from .social import SocialScene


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
    #: Age (s) of the plan read this step: the step's time less the time of the inputs it was made from
    #: (``inf`` before the first plan).
    plan_age: float = math.inf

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


@dataclass(frozen=True, eq=False)
class PlanState:
    """What the slow loop hands to the fast one: the path to track, the short-term goal estimate, the
    plan's flags and its ``stamp`` (s, the time of the inputs it was made from;
    :meth:`Assistant.plan_state`, :meth:`Assistant.use_plan`)."""

    path: TimedPath | None
    intention: IntentionEstimate
    flags: frozenset[Flag]
    stamp: float = -math.inf


class _Guarded(NamedTuple):
    """What of the people the guards keep the chair off this step: swept spaces (with their bounding
    discs) or swept bodies (capsules ``(P, 5)``); and the walkers among them, ``(W, 5)`` rows ``(x, y,
    vx, vy, radius)`` (m, m/s) of their bodies now, whose approach the guard's stop takes in."""

    contours: FloatArray
    discs: Discs | None
    capsules: FloatArray
    walkers: FloatArray = np.zeros((0, 5))


_NO_CONTOURS = np.zeros((0, 0, 2))
_NO_CAPSULES = np.zeros((0, 5))
_NO_POINTS = np.zeros((0, 2))
_NO_SEGMENTS = np.zeros((0, 4))

#: Below this speed (m/s) the guard holds the chair (the aligning manoeuvre's trigger).
HELD_SPEED = 0.05
#: The aligning manoeuvre's speed (m/s) along the free heading, and how close (rad) to it it turns.
CREEP_SPEED = 0.25
ALIGN_TOLERANCE = 0.01
#: How far (m) an aligning manoeuvre creeps at most (its heading's stretch is that plus the stop margin
#: free); a short stretch, so that a chair beside a door can work its way in by a few.
ALIGN_STRETCH = 0.3
#: Above this speed (m/s) a person walks: a hold by walkers alone is waited out, not aligned away from.
WALKING_SPEED = 0.1
#: Laser returns within this distance (m) of a walker's body are the walker's.
WALKER_RETURNS = 0.15


def _valid_result(result: object) -> bool:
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


class _FastLoop:
    """The control loop's memory between steps."""

    def __init__(self, config: AssistantConfig) -> None:
        self.last_t: float | None = None
        self.last_command = (0.0, 0.0)
        self.blind = BlindLaserMonitor(config.safety)
        self.jumps = PoseJumpMonitor(config.chair)
        self.reference = ReferenceSmoother(config.tracking.smoothing_s)
        self.align = AligningManoeuvre(config.safety.align_after)
        self.social: SocialScene | None = None  # the last checked social scene (kept while unchanged)

    def configure(self, config: AssistantConfig) -> None:
        self.blind.safety = config.safety
        self.jumps.chair = config.chair
        self.reference.tau = config.tracking.smoothing_s
        self.align.after = config.safety.align_after


@dataclass
class _SlowLoop:
    """The planning loop's memory between cycles: when it last planned, the goal model's waypoint (and
    the goal it leads to) and the last scene."""

    last_plan_t: float = -math.inf
    waypoint: FloatArray | None = None
    waypoint_goal: FloatArray | None = None
    scene: Scene = field(default_factory=Scene)


def _generator(seed: int | np.random.Generator | None) -> np.random.Generator:
    return seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)


class Assistant:
    """Semi-autonomous assistance for one chair.

    ``planner`` is any :class:`~wheelchair_assist.planning.Planner`; without one the assistant tracks
    nothing, and a policy that plans guards the speed (the module docstring). ``rng`` seeds the random
    short-term goals. ``goal_model`` (a :class:`~wheelchair_assist.intention.GoalModel`, e.g. from a
    user profile) is required by ``intention.prior = "learned"``: it gives the pre-set goals' prior and
    bearings, and when the short-term goal is a pre-set goal the planner is sent to the model's waypoint
    on the way to it (a goal in another room is not a target a local planner can reach straight).
    ``policy`` is the :class:`~wheelchair_assist.sharing.SharingPolicy` of ``config.sharing``; setting
    ``config`` sets it too.
    """

    def __init__(
        self,
        config: AssistantConfig | None = None,
        planner: Planner | None = None,
        *,
        rng: int | np.random.Generator | None = None,
        goal_model: GoalModel | None = None,
    ) -> None:
        config = config if config is not None else AssistantConfig()
        if config.intention.prior == "learned" and goal_model is None:
            raise ConfigError(
                "intention.prior: 'learned' needs a goal model: load a user profile (--profile PROFILE)",
                "intention.prior",
            )
        self.planner = planner
        self.tracker = KanayamaTracker(config.tracking)
        self._rng = _generator(rng)
        self.intention = IntentionEstimator(config.intention, self._rng, goal_model)
        self._fast = _FastLoop(config)
        self.config = config
        if self.planner is not None:
            # The planner draws from the same seed, so that an assistant built with `rng` is reproducible
            # without a reset.
            self.planner.reset(int(self._rng.integers(2**63)))
        self._fresh_state()

    @property
    def config(self) -> AssistantConfig:
        return self._config

    @config.setter
    def config(self, config: AssistantConfig) -> None:
        # Every part that keeps a section of its own takes the new one (the goal estimator and the
        # tracker used to keep the first, so a changed sector cap or gain did nothing).
        if config.intention.prior == "learned" and self.intention.model is None:
            raise ConfigError("intention.prior: 'learned' needs the goal model the assistant was built with", "prior")
        self._config = config
        self.policy: SharingPolicy = make_policy(config.sharing)
        self.intention.cfg = config.intention
        self.tracker.cfg = config.tracking
        self._fast.configure(config)

    # -- lifecycle ----------------------------------------------------------------------------------

    def _fresh_state(self) -> None:
        self._fast = _FastLoop(self._config)
        self._slow = _SlowLoop()
        self._plan = PlanState(None, self.intention.last, frozenset())
        self.rejected: Counter[str] = Counter()
        self.last_planner_error = ""

    def reset(self, seed: int | np.random.Generator | None = None) -> None:
        """Forget the goal, the plan and the last command; reseed the goal draws (and the planner)."""
        self._rng = _generator(seed)
        self.intention.reset(self._rng)
        if self.planner is not None:
            self.planner.reset(int(self._rng.integers(2**63)))
        self._fresh_state()

    @property
    def path(self) -> TimedPath | None:
        """The path the fast loop would track now."""
        return self._usable_path(self._plan)

    @property
    def scene(self) -> Scene:
        return self._slow.scene

    def plan_state(self) -> PlanState:
        """The result of the last :meth:`plan`, as :meth:`control` uses it."""
        return self._plan

    def use_plan(self, state: PlanState) -> None:
        """Track a plan made by another assistant with the same configuration, for instance one whose
        :meth:`plan` runs in another process so that the fast loop never shares an interpreter with the
        planner. :meth:`control` then behaves as if this assistant had made that plan. Safe to call from
        another thread than :meth:`control`'s: the state is swapped in one assignment."""
        self._plan = state
        self.intention.adopt(state.intention)

    def _usable_path(self, state: PlanState) -> TimedPath | None:
        """The state's path, unless it was planned before the last pose jump (in the old frame)."""
        return state.path if state.stamp > self._fast.jumps.last_jump_t else None

    # -- inputs -------------------------------------------------------------------------------------

    def check(self, obs: Observation, scene: Scene | None = None) -> CheckedInputs:
        """Read and check the inputs of ``obs`` once (:func:`~wheelchair_assist.observation.check_inputs`),
        counting what the scene's checks rejected. ``scene``: an already checked scene."""
        fast = self._fast
        checked = check_inputs(obs, self._config, InputState(fast.last_t, fast.last_command, fast.social), scene)
        fast.social = checked.scene.social
        self.rejected.update(checked.scene_rejected)
        return checked

    def _checked(self, inputs: Observation | CheckedInputs, scene: Scene | None) -> CheckedInputs:
        return inputs if isinstance(inputs, CheckedInputs) else self.check(inputs, scene)

    def build_scene(self, obs: Observation) -> tuple[Scene, set[Flag]]:
        """The checked scene of an observation; rejected inputs are counted and flagged.

        Beyond the checks of DESIGN 11, at most ``safety.max_people`` people are kept, the nearest to the
        chair (``PEOPLE_LIMITED``): the cost of a planning cycle grows with the people, and the farthest
        ones cannot matter to a short-term plan."""
        scene, flags, rejected = check_scene(obs, self._config, read_pose(obs.pose))
        self.rejected.update(rejected)
        return scene, set(flags)

    # -- the slow loop ------------------------------------------------------------------------------

    def plan(self, inputs: Observation | CheckedInputs, scene: Scene | None = None) -> PlanOutput:
        """Update the short-term goal and, with a planner and a policy that plans, the plan. ``inputs``
        is an observation (checked here, with ``scene`` if given) or inputs already checked."""
        checked = self._checked(inputs, scene)
        scene = checked.scene
        self._slow.scene = scene
        pose = checked.pose
        if pose is None or not checked.clock_valid:
            invalid = frozenset({Flag.INVALID_POSE if pose is None else Flag.INVALID_TIME})
            self._plan = PlanState(self._usable_path(self._plan), self.intention.last, invalid, self._plan.stamp)
            t = checked.t if checked.clock_valid else math.nan
            return PlanOutput(t, self.intention.last, None, invalid, scene)
        t = checked.t
        stick = checked.stick
        phi_star = None if stick.at_rest else float(pose[2] + joystick_direction(stick.jx, stick.jy))
        flags: set[Flag] = set()
        if checked.goals_rejected:
            flags.add(Flag.INVALID_GOALS)
            self.rejected["preset_goals"] += checked.goals_rejected
        fp = self._config.chair.footprint

        def is_free(goals: FloatArray) -> BoolArray:
            return free_goals(
                pose[:2],
                goals,
                fp,
                points=scene.points,
                segments=scene.segments,
                contours=scene.social.contour_array,
            )

        # A turn on the spot (the stick sideways, no speed asked) points the way deliberately (posterior).
        on_spot = checked.command[0] == 0.0 and checked.command[1] != 0.0
        estimate = self.intention.update(pose, phi_star, checked.preset_goals, is_free, on_spot)
        for key in ("cap_reached", "none_free"):  # how often the random goal's sector met its cap
            if self.intention.stats[key]:
                self.rejected[f"goal_{key}"] = self.intention.stats[key]
        self._slow.last_plan_t = t
        path = self._usable_path(self._plan)
        result: PlanResult | None = None
        if estimate.goal is None:
            # No goal (none yet, or nothing free within the sector's cap): the last plan led to a goal the
            # user has left, so it is not tracked.
            flags.add(Flag.NO_GOAL)
            path = None
        elif self.planner is not None and self.policy.plans:
            if checked.velocity_invalid:
                flags.add(Flag.INVALID_VELOCITY)
                self.rejected["velocity"] += 1
            # The policy tells the planner how much of the speed the user keeps at least.
            keep = self.policy.kept_speed(axes_to_command(stick.jx, stick.jy, self._config.chair)[0])
            request = PlanRequest(t, pose, checked.velocity, self._target(pose, estimate), scene, min_speed=keep)
            result, path = self._run_planner(self.planner, request, path, flags)
        self._plan = PlanState(path, estimate, frozenset(flags), t)
        return PlanOutput(t, estimate, result, self._plan.flags | checked.scene_flags, scene)

    def _run_planner(
        self, planner: Planner, request: PlanRequest, last_path: TimedPath | None, flags: set[Flag]
    ) -> tuple[PlanResult | None, TimedPath | None]:
        """One planning cycle: the result (None when the planner failed) and the path to track. A failed
        cycle keeps the last path while it is still safe (``KEPT_LAST_PATH``), else there is none
        (``NO_PLAN``)."""
        answer: object
        try:
            answer = planner.plan(request)
        except Exception as exc:  # the control loop must survive any planner fault
            answer = exc
        result: PlanResult | None = None
        if isinstance(answer, Exception) or not _valid_result(answer):
            # A raise, or nonsense (not a PlanResult, a non-finite path): a failed cycle.
            flags.add(Flag.PLANNER_FAILED)
            self.rejected["planner_errors"] += 1
            self.last_planner_error = repr(answer) if isinstance(answer, Exception) else f"bad result {answer!r}"
        else:
            assert isinstance(answer, PlanResult)
            result = answer
        if result is not None and result.path is not None and result.status is not PlanStatus.FAILED:
            return result, result.path
        if result is not None and result.status is PlanStatus.FAILED:
            flags.add(Flag.PLANNER_FAILED)
        if last_path is not None and self._path_safe(last_path, request.t, request.scene):
            flags.add(Flag.KEPT_LAST_PATH)
            return result, last_path
        flags.add(Flag.NO_PLAN)
        return result, None

    # -- the fast loop ------------------------------------------------------------------------------

    def control(self, inputs: Observation | CheckedInputs, scene: Scene | None = None) -> AssistOutput:
        """One fast-loop step: the blended, clipped command. ``inputs`` is an observation (checked here,
        with ``scene`` if given) or inputs already checked."""
        checked = self._checked(inputs, scene)
        plan = self._plan  # read once: one plan for the whole step, whatever another thread does
        fast = self._fast
        flags = set(plan.flags - SCENE_FLAGS) | checked.flags | checked.scene_flags
        for flag, key in (
            (Flag.INVALID_TIME, "time"),
            (Flag.INVALID_JOYSTICK, "joystick"),
            (Flag.INVALID_POSE, "pose"),
        ):
            if flag in checked.flags:
                self.rejected[key] += 1
        t, dt = checked.t, checked.dt
        fast.last_t = t
        pose = checked.pose
        if pose is not None and fast.jumps.update(pose, t, dt):
            # The localisation jumped (relocalised, or failed): the path was planned in the old frame. It is
            # dropped, and the next step plans again; the user keeps driving meanwhile.
            flags.add(Flag.POSE_JUMP)
            self.rejected["pose_jumps"] += 1
        if pose is None:
            pose = np.zeros(3)
        scene = self._watch_laser(checked, pose, flags)
        path = self._usable_path(plan)
        stop = next((f for f in STOP_ORDER if f in flags), None)
        if stop is not None:
            fast.align.reset()
            clipped = clip_command(0.0, 0.0, *fast.last_command, dt, self._config.chair)
            fast.last_command = (clipped.v, clipped.omega)
            return self._output(checked, plan, path, flags, v=clipped.v, omega=clipped.omega, stop=stop)
        return self._assisted(checked, plan, path, pose, scene, flags)

    def _watch_laser(self, checked: CheckedInputs, pose: FloatArray, flags: set[Flag]) -> Scene:
        """Judge the scan (a blind laser is a stop, ``SCAN_BLIND``) and return the scene the fast loop
        judges danger on: after a blind laser was acknowledged (``BLIND_CRAWL``), and until a scan with
        returns arrives, the points are those of the last scan that had returns."""
        blind = self._fast.blind
        before = blind.blind_scans
        obs = checked.observation
        if obs.points is not None and blind.update(obs.scan_stamp, checked.scene.points, pose, checked.stick.at_rest):
            flags.add(Flag.SCAN_BLIND)
        if blind.blind_scans > before:
            self.rejected["blind_scans"] += 1
        if not blind.crawling:
            return checked.scene
        flags.add(Flag.BLIND_CRAWL)
        return dataclasses.replace(checked.scene, points=blind.last_points)

    def _assisted(
        self,
        checked: CheckedInputs,
        plan: PlanState,
        path: TimedPath | None,
        pose: FloatArray,
        scene: Scene,
        flags: set[Flag],
    ) -> AssistOutput:
        """The command of a step that is not a stop: ``d_A``, tracking, the policy's gains, blend, limits."""
        cfg, fast, dt = self._config, self._fast, checked.dt
        v_op, omega_op = checked.command
        # People where they will be while the chair could still be stopping (DESIGN 11): d_A takes their
        # spaces, the guards keep the chair off their bodies (or their spaces, safety.guard_people).
        d_A = predicted_danger_distance(
            pose,
            cfg.chair.footprint,
            cfg.danger,
            cfg.sharing.d_Amax,
            points=scene.points,
            segments=scene.segments,
            social=scene.social,
            prediction=self.prediction_horizon,
            command=(v_op, omega_op),
        )
        guarded = self._guarded_people(scene)
        path, v_r, omega_r = self._track(pose, path, checked, plan, scene, guarded, flags)
        if path is None and self.policy.plans:
            # No plan (none, or not trusted this step): the assistance does not steer, the user does, and
            # the speed is guarded along the user's own path (the module docstring; not DESIGN 11's old
            # "v_r = 0 blended with the same A", which held the steering while the chair drove on).
            a_v, v_safe = self._guarded_share(pose, v_op, omega_op, scene, guarded)
            a_w = 0.0
            v, w = blend(v_op, omega_op, v_r, omega_r, a_v, a_w)
            manoeuvre = self._align(checked, pose, v_safe, scene, guarded)
            if manoeuvre is not None:  # held long at a door frame or a dead end: the assistance turns
                flags.add(Flag.ALIGNING)
                (v, w), a_v, a_w = manoeuvre, 1.0, 1.0
                v_r, omega_r = v, w
        else:
            fast.align.reset()
            v, w, a_v, a_w = self.policy.command(
                SharingContext(
                    checked.t, dt, pose, (v_op, omega_op), (v_r, omega_r), path is not None, fast.last_command, d_A,
                    plan.intention, scene, cfg.chair, cfg.planner.person_radius,
                )
            )  # fmt: skip
        if path is not None and self.policy.plans:
            # Tracking a plan, the user keeps most of the speed and the chair is rarely on the plan's
            # timing: the blended command's own arc is guarded as the user's is without a plan.
            v_safe = self._guarded_share(pose, v, w, scene, guarded)[1]
            if abs(v) > v_safe:
                v = math.copysign(v_safe, v)
                flags.add(Flag.SPEED_GUARDED)
        if Flag.BLIND_CRAWL in flags:  # an acknowledged blind laser: a crawl until the laser sees again
            crawl = cfg.safety.blind_crawl_speed
            v = min(crawl, max(-crawl, v))
        clipped = clip_command(v, w, *fast.last_command, dt, cfg.chair)
        if clipped.clipped:
            flags.add(Flag.OUTPUT_CLIPPED)
        fast.last_command = (clipped.v, clipped.omega)
        return self._output(
            checked, plan, path, flags, v=clipped.v, omega=clipped.omega, v_r=v_r, omega_r=omega_r,
            alpha_v=a_v, alpha_omega=a_w, d_A=d_A,
        )  # fmt: skip

    def _track(
        self,
        pose: FloatArray,
        path: TimedPath | None,
        checked: CheckedInputs,
        plan: PlanState,
        scene: Scene,
        guarded: _Guarded,
        flags: set[Flag],
    ) -> tuple[TimedPath | None, float, float]:
        """The path tracked this step and the assistance's command ``(v_r, omega_r)`` toward it. Safety does
        not depend on the planner keeping up: a path is not tracked once it expired (``PLAN_EXPIRED``), when
        its plan is older than ``safety.plan_max_age`` (``PLAN_STALE``), or when its next stretch is blocked
        by the newest scene and where people will be (``PATH_UNSAFE``: a plan made for an older scene)."""
        safety, t = self._config.safety, checked.t
        t_ref = t
        if path is not None and t > path.end_time + safety.path_timeout:
            flags.add(Flag.PLAN_EXPIRED)
            path = None
        if path is not None and t - plan.stamp > safety.plan_max_age:
            flags.add(Flag.PLAN_STALE)
            path = None
        if path is not None:
            t_ref = self.tracker.reference_time(pose, path, t)
            if not self._path_clear(pose, path, t_ref, scene, guarded):
                flags.add(Flag.PATH_UNSAFE)
                path = None
        if path is None:
            self._fast.reference.reset()
            if self.policy.plans:
                flags.add(Flag.NO_PLAN)
            return None, 0.0, 0.0
        v_r, omega_r = self._fast.reference.update(*self.tracker.command_at(pose, path, t_ref), checked.dt)
        return path, v_r, omega_r

    def _path_clear(self, pose: FloatArray, path: TimedPath, t_ref: float, scene: Scene, guarded: _Guarded) -> bool:
        """Whether the stretch of ``path`` from the chair's progress ``t_ref`` over the length the chair
        needs to stop from full speed (:attr:`stop_length`) is clear of the newest obstacles and of where
        people will be. The chair may leave danger it already touches (``blocked_poses``' escape)."""
        ref, _, _ = path.reference(t_ref)
        ahead = path.poses[int(np.searchsorted(path.t, t_ref, side="right")) :]
        stretch = np.vstack([ref[None, :], ahead])
        arc = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(stretch[:, 0]), np.diff(stretch[:, 1])))])
        keep = min(stretch.shape[0], int(np.searchsorted(arc, self.stop_length, side="right")) + 1)
        poses = np.vstack([pose[None, :], stretch[:keep]])
        blocked = blocked_poses(
            poses,
            self._config.chair.footprint,
            points=scene.points,
            segments=scene.segments,
            contours=guarded.contours,
            discs=guarded.discs,
            capsules=guarded.capsules,
            margin=self._config.safety.clearance,
            escape=True,
        )
        return not blocked.any()

    def _output(
        self,
        checked: CheckedInputs,
        plan: PlanState,
        path: TimedPath | None,
        flags: set[Flag],
        *,
        v: float,
        omega: float,
        stop: Flag | None = None,
        v_r: float = 0.0,
        omega_r: float = 0.0,
        alpha_v: float = 0.0,
        alpha_omega: float = 0.0,
        d_A: float = math.nan,
    ) -> AssistOutput:
        v_op, omega_op = checked.command
        return AssistOutput(
            t=checked.t,
            v=v,
            omega=omega,
            v_op=v_op,
            omega_op=omega_op,
            v_r=v_r,
            omega_r=omega_r,
            alpha_v=alpha_v,
            alpha_omega=alpha_omega,
            d_A=d_A,
            goal=plan.intention.goal,
            confidence=plan.intention.confidence,
            path=path,
            flags=frozenset(flags),
            stop_reason=stop,
            rejected=dict(self.rejected),
            plan_age=checked.t - plan.stamp,
        )

    def step(self, obs: Observation) -> AssistOutput:
        """Plan if the planner period has elapsed, then control: the single-threaded loop."""
        checked = self.check(obs)
        slow = self._slow
        if checked.clock_valid:
            t = checked.t
            # A clock that went backwards (a restarted source) plans at once rather than waiting for it, and
            # so does a pose jump since the last plan.
            due = t - slow.last_plan_t >= 1.0 / self._config.planner_rate_hz - 1e-9 or t < slow.last_plan_t
            if due or self._fast.jumps.last_jump_t >= slow.last_plan_t:
                self.plan(checked)
        slow.scene = checked.scene
        return self.control(checked)

    # -- helpers ------------------------------------------------------------------------------------

    def _guarded_people(self, scene: Scene) -> _Guarded:
        """What of the people the guards keep the chair off: their bodies (discs of
        ``planner.person_radius``) swept over the prediction horizon, or (``safety.guard_people =
        "spaces"``) their swept spaces."""
        if self._config.safety.guard_people == "spaces":
            return _Guarded(*scene.social.predicted_contours(self.prediction_horizon), _NO_CAPSULES)
        bodies = scene.social.predicted_bodies(self._config.planner.person_radius, self.prediction_horizon)
        # A walker's body where it is now is kept apart too: the chair inside the swept body may leave it
        # (the guard's escape), but not toward the walker (sideways out of the sweep, into the body).
        moving = (scene.social.velocities != 0.0).any(axis=1)
        now = bodies[moving]
        now[:, 2:4] = now[:, 0:2]
        walkers = np.column_stack([now[:, :2], scene.social.velocities[moving], now[:, 4]])
        return _Guarded(_NO_CONTOURS, None, np.concatenate([bodies, now]), walkers)

    @property
    def stop_length(self) -> float:
        """How far ahead (m) the guard and the path check look: the chair's stopping distance from full
        speed at ``a_brake``, the stop margin and 0.1 m."""
        chair = self._config.chair
        return max(chair.v_max, -chair.v_min) ** 2 / (2.0 * chair.a_brake) + self._config.safety.stop_margin + 0.1

    @property
    def prediction_horizon(self) -> float:
        """How far ahead (s) the fast loop takes people's motion: ``danger.prediction_horizon``, or the
        chair's stopping horizon (from full speed at ``a_brake``, plus one control period)."""
        h = self._config.danger.prediction_horizon
        if h is not None:
            return float(h)
        chair = self._config.chair
        return max(chair.v_max, -chair.v_min) / chair.a_brake + 1.0 / self._config.control_rate_hz

    def _guarded_share(
        self, pose: FloatArray, v_op: float, omega_op: float, scene: Scene, guarded: _Guarded
    ) -> tuple[float, float]:
        """The share of the speed taken without a plan: ``1 - v_safe / |v_op|`` when the user asks for more
        than ``v_safe``, the speed from which the chair (one control period later, braking at
        ``a_brake``) stops ``stop_margin`` short of the first danger on the user's own command, else 0;
        and ``v_safe`` (m/s).
        Danger the chair already touches does not hold it while the command leaves it
        (:func:`~wheelchair_assist.danger.guard_distance`). ``guarded`` is what of the people it keeps the
        chair off (:meth:`_guarded_people`) and their bounding discs."""
        if v_op == 0.0:
            return 0.0, math.inf
        chair, safety = self._config.chair, self._config.safety
        horizon = self.stop_length
        free = guard_distance(
            pose,
            chair.footprint,
            points=scene.points,
            segments=scene.segments,
            contours=guarded.contours,
            discs=guarded.discs,
            capsules=guarded.capsules,
            margin=self._config.safety.clearance,
            command=(v_op, omega_op),
            horizon=horizon,
            step=self._config.danger.user_path_step,
        )
        # Room to stop in: the free arc (a lower bound, continuous in the chair's pose) less the margin; one
        # control period is driven before the next command (v dt + v^2 / (2 a_brake) <= room).
        step, rate = self._config.danger.user_path_step, self._config.control_rate_hz
        v_safe = stop_speed(free - safety.stop_margin, chair.a_brake, rate)
        # A walker coming toward the chair closes the room to their body while the chair stops: the stop
        # is judged against where they will be (time to collision), not where they are (crowd-s1-019).
        for x, y, vx, vy, radius in guarded.walkers:
            gap = math.hypot(pose[0] - x, pose[1] - y)
            closing = (vx * (pose[0] - x) + vy * (pose[1] - y)) / max(gap, 1e-9)
            if closing <= 0.0 or gap - radius - chair.footprint.bounding_radius > horizon + safety.clearance:
                continue
            body = np.array([[x, y, x, y, radius]])
            free_j = guard_distance(
                pose, chair.footprint, points=_NO_POINTS, segments=_NO_SEGMENTS, contours=_NO_CONTOURS,
                discs=None, capsules=body, margin=safety.clearance, command=(v_op, omega_op), horizon=horizon,
                step=step,
            )  # fmt: skip
            if free_j < horizon:
                v_safe = min(v_safe, stop_speed(free_j - safety.stop_margin, chair.a_brake, rate, closing))
        return (0.0 if abs(v_op) <= v_safe else 1.0 - v_safe / abs(v_op)), v_safe

    def _align(
        self, checked: CheckedInputs, pose: FloatArray, v_safe: float, scene: Scene, guarded: _Guarded
    ) -> tuple[float, float] | None:
        """The aligning manoeuvre's command ``(v, omega)`` this step, or None (the user steers, guarded).

        When the guard has held the chair (``v_safe`` below :data:`HELD_SPEED`) for ``safety.align_after``
        s while the user pushes forward, the chair turns in place toward the heading nearest the stick
        whose straight stretch ahead (:data:`ALIGN_STRETCH` plus the stop margin) is free; once aligned, if the user's
        own path is still blocked, it drives that heading at :data:`CREEP_SPEED` while it stays free, for
        that stretch. Then the user has it back. Disc footprints only (a disc turns in place freely)."""
        align, cfg = self._fast.align, self._config
        v_op = checked.command[0]
        if v_op <= 0.0 or not cfg.chair.footprint.is_disc:
            align.reset()
            return None
        if align.target is None:
            if v_safe >= HELD_SPEED:
                align.reset()
                return None
            if self._held_by_walkers(pose, checked.command, scene):
                align.reset()  # someone walking toward the chair's path holds it: wait, they pass
                return None
            if not align.held_long(checked.t):
                return None
            stick = float(pose[2]) + joystick_direction(checked.stick.jx, checked.stick.jy)
            target = self._free_heading(pose, stick, scene, guarded)
            if target is None:  # boxed in: nothing to turn to
                align.reset()
                return None
            align.begin(target, pose, ALIGN_STRETCH)
        assert align.target is not None
        err = float(wrap_angle(align.target - float(pose[2])))
        turn = max(-0.5 * cfg.chair.omega_max, min(0.5 * cfg.chair.omega_max, 2.0 * err))
        if abs(err) > ALIGN_TOLERANCE:
            return 0.0, turn
        creep_safe = self._guarded_share(pose, CREEP_SPEED, 0.0, scene, guarded)[1]
        if v_safe >= CREEP_SPEED or creep_safe < CREEP_SPEED or align.travelled(pose) >= align.length:
            align.reset()  # the user's path is free again, or the stretch is done or no longer free
            return None
        return CREEP_SPEED, turn

    def _held_by_walkers(self, pose: FloatArray, command: tuple[float, float], scene: Scene) -> bool:
        """Whether only people walking hold the chair: without them (their bodies, and the laser's returns
        within :data:`WALKER_RETURNS` m of where they are) the user's command would not be held. They
        move on, so the chair waits for them rather than turning away (toward a wall, with a turn back to
        make once they passed). Guarded bodies only (``safety.guard_people = "bodies"``)."""
        people = scene.social
        if self._config.safety.guard_people == "spaces" or not people.people:
            return False
        moving = np.hypot(people.velocities[:, 0], people.velocities[:, 1]) > WALKING_SPEED
        if not moving.any():
            return False
        radius = self._config.planner.person_radius
        points = scene.points
        if points is not None and points.shape[0]:
            on_walkers = point_point_distances(points, people.poses[moving, :2]) < radius + WALKER_RETURNS
            points = points[~on_walkers.any(axis=1)]
        others = people.predicted_bodies(radius, self.prediction_horizon)[~moving]
        without = _Guarded(_NO_CONTOURS, None, others)
        v_safe = self._guarded_share(pose, *command, dataclasses.replace(scene, points=points), without)[1]
        return v_safe >= HELD_SPEED

    def _free_heading(self, pose: FloatArray, stick: float, scene: Scene, guarded: _Guarded) -> float | None:
        """The heading (world, rad) to turn to: among the headings every 3 degrees all round (a dead end
        turns the chair round) whose straight stretch of :data:`ALIGN_STRETCH` plus the stop margin is free, the one
        nearest ``stick``, moved into its free window by up to 9 degrees when it is not the stick's own (a
        window's edge just grazes); None when none is free."""
        step = math.radians(3.0)
        headings = np.asarray(wrap_angle(stick + step * np.arange(-60, 60, dtype=float)))  # index 60: the stick
        free = free_headings(
            pose,
            self._config.chair.footprint,
            headings,
            ALIGN_STRETCH + self._config.safety.stop_margin,
            points=scene.points,
            segments=scene.segments,
            contours=guarded.contours,
            discs=guarded.discs,
            capsules=guarded.capsules,
            margin=self._config.safety.clearance,
        )
        if not free.any():
            return None
        offsets = np.arange(-60, 60)
        k = int(np.flatnonzero(free)[np.argmin(np.abs(offsets[free]))])  # the free heading nearest the stick
        side = 1 if offsets[k] >= 0 else -1  # into the window: away from the stick
        inward = 0
        while offsets[k] != 0 and inward < 3 and free[(k + side * (inward + 1)) % free.size]:
            inward += 1
        return float(headings[(k + side * inward) % free.size])

    def _target(self, pose: FloatArray, estimate: IntentionEstimate) -> FloatArray:
        """Where the planner goes: the short-term goal, or the goal model's waypoint toward a pre-set goal."""
        assert estimate.goal is not None
        model = self.intention.model
        if model is None or estimate.is_random:
            self._slow.waypoint = self._slow.waypoint_goal = None
            return estimate.goal
        same = self._slow.waypoint_goal is not None and bool(np.allclose(self._slow.waypoint_goal, estimate.goal))
        way = model.waypoint(pose, estimate.goal, self._slow.waypoint if same else None)
        self._slow.waypoint = None if way is None else np.asarray(way, dtype=float).reshape(3)
        self._slow.waypoint_goal = np.asarray(estimate.goal, dtype=float).copy()
        if self._slow.waypoint is None or not np.isfinite(self._slow.waypoint).all():
            self._slow.waypoint = None
            return estimate.goal
        return self._slow.waypoint

    def _path_safe(self, path: TimedPath, t: float, scene: Scene) -> bool:
        """Whether the rest of ``path`` after ``t`` is still clear of the newest obstacles and spaces."""
        if t > path.end_time:
            return False
        rest = path.after(t).poses
        fp = self._config.chair.footprint
        gap = np.minimum(fp.clearance_points(rest, scene.points), fp.clearance_segments(rest, scene.segments))
        if scene.social.people or scene.social.groups:
            gap = np.minimum(gap, fp.clearance_regions(rest, scene.social.contour_array))
        return bool((gap > 0.0).all())


__all__ = [
    "MAX_COORDINATE",
    "MAX_PERSON_SPEED",
    "STOP_FLAGS",
    "AssistOutput",
    "Assistant",
    "CheckedInputs",
    "Flag",
    "Observation",
    "PlanOutput",
    "PlanState",
]
