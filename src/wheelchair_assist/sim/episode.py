"""The episode runner: the world, the people, the laser, the simulated user and the ``Assistant`` in
the loop, as ``reset(seed)`` / ``step()``.

One step is one control period ``dt = 1 / assistant.control_rate_hz`` (20 Hz by default): the user
acts on the chair's true pose, the assistant gets an :class:`~wheelchair_assist.Observation` (the last
laser scan as world points, the people in line of sight within ``sim.perception_range`` and their
groups, the pre-set goals, the measured velocity; never the full state), the chair moves with contact
blocking, the people move, and events are detected. The assistant plans at ``planner_rate_hz`` (its
own ``step`` decides), the laser scans at ``laser.rate_hz``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from ..assistant import Assistant, AssistOutput, Observation
from ..geometry import FloatArray, Footprint, IntArray, point_segment_distances, points_in_polygons, segments_intersect
from ..intention import GoalModel
from ..planning import make_planner, planner_names
from ..social import Group, Person, SocialScene, group_focus, group_sigma, walking_group_focus
from .chair import ChairBody, MoveResult
from .events import (
    CAUSED_SPEED,
    Collision,
    ContactKey,
    ContactTracker,
    Encroachment,
    Event,
    GoalReached,
    Outcome,
    Timeout,
    approach_speed,
)
from .laser import Laser, beam_angles, point_segment_gap
from .people import ChairAgent, Crowd, HumanMotion, PeopleSnapshot
from .sink import EpisodeSink
from .user import RouteDriver, UserModel
from .walls import WallIndex
from .world import World


@dataclass(frozen=True, slots=True)
class TraceRow:
    """One step's quantities kept for the metrics and the plots, in m, rad, s, m/s and rad/s: the time
    and the chair's pose after the step, its velocity made good, the assistant's command (``v_cmd``,
    ``omega_cmd``) and the rest of its output (the user's command ``v_op``, ``omega_op``, the reference
    ``v_r``, ``omega_r``, the weights, ``d_A``, the intention's confidence), the simulated user's
    intended command and effort, and the gap from the chair to the nearest present person (inf: nobody)."""

    t: float
    x: float
    y: float
    theta: float
    v: float
    omega: float
    v_cmd: float
    omega_cmd: float
    v_op: float
    omega_op: float
    v_int: float
    omega_int: float
    v_r: float
    omega_r: float
    alpha_v: float
    alpha_omega: float
    d_A: float
    confidence: float
    effort: float
    people_gap: float


#: The columns of a :class:`Trace`, in the order of :class:`TraceRow`'s fields.
TRACE_FIELDS = tuple(f.name for f in fields(TraceRow))


def default_planner() -> str:
    """``riskrrt`` when the planner table has it, else ``direct``."""
    return "riskrrt" if "riskrrt" in planner_names() else "direct"


def region_gaps(footprint: Footprint, pose: FloatArray, polygons: FloatArray) -> FloatArray:
    """Gap ``(C,)`` (m) from the footprint at ``pose (3,)`` to each polygonal region ``(C, K, 2)``; <= 0 inside."""
    polys = np.asarray(polygons, dtype=float)
    if polys.shape[0] == 0:
        return np.zeros(0)
    p = np.asarray(pose, dtype=float).reshape(1, 3)
    if footprint.is_disc:
        c, k = polys.shape[0], polys.shape[1]
        edges = np.concatenate([polys, np.roll(polys, -1, axis=1)], axis=2).reshape(-1, 4)
        d = point_segment_distances(p[:, :2], edges).reshape(c, k).min(axis=1)
        inside = points_in_polygons(p[:, :2], polys)[0]
        return np.asarray(np.where(inside, -footprint.radius, d - footprint.radius))
    return np.array([float(footprint.clearance_regions(p, polys[i : i + 1])[0]) for i in range(polys.shape[0])])


@dataclass(frozen=True, eq=False)
class SimState:
    """The full state at time ``t`` (s): the chair's pose and velocity made good, and the people."""

    t: float
    pose: FloatArray
    v: float
    omega: float
    people: PeopleSnapshot


@dataclass(frozen=True, eq=False)
class StepResult:
    """What one step produced: the new state, the assistant's output, the events, and whether it ended."""

    state: SimState
    output: AssistOutput
    events: tuple[Event, ...]
    done: bool
    outcome: Outcome | None


@dataclass(eq=False)
class Trace:
    """Per-step arrays (columns named by :data:`TRACE_FIELDS`, one row per :class:`TraceRow`); with
    ``frames`` the people and scans for animations."""

    columns: dict[str, FloatArray]
    people_xy: list[FloatArray] = field(default_factory=list)
    people_heading: list[FloatArray] = field(default_factory=list)
    people_present: list[FloatArray] = field(default_factory=list)
    scan_points: list[FloatArray] = field(default_factory=list)
    goals: list[FloatArray | None] = field(default_factory=list)
    people_ids: FloatArray | None = None

    def __getitem__(self, name: str) -> FloatArray:
        return self.columns[name]


@dataclass(eq=False)
class TrialResult:
    """One trial: its seed, how it ended, its events and its trace."""

    seed: int
    outcome: Outcome
    events: list[Event]
    trace: Trace
    duration: float
    flags: dict[str, int] = field(default_factory=dict)


class Episode:
    """A world with a sharing ``policy``, a ``planner`` by name and the world's simulated user.

    ``impairment`` overrides the user's impairment; ``human_motion`` and ``user`` replace the default
    people model and driver (any :class:`HumanMotion`, :class:`UserModel`). ``frames`` keeps the
    people and scans of every step in the trace (for animations). ``goal_model`` goes to the
    :class:`~wheelchair_assist.Assistant` (a learned goal prior, needed by ``intention.prior: learned``).
    """

    def __init__(
        self,
        world: World,
        policy: str = "proposed",
        planner: str | None = None,
        *,
        impairment: str | None = None,
        human_motion: HumanMotion | None = None,
        user: UserModel | None = None,
        frames: bool = False,
        goal_model: GoalModel | None = None,
    ) -> None:
        if impairment is not None:
            world = world.with_user(impairment)
        self.world = world
        self.policy = policy
        self.config = world.assistant_config.with_policy(policy)
        if planner is None:
            planner = world.planner_name if world.planner_name is not None else default_planner()
        self.planner_name = planner
        self.assistant = Assistant(self.config, make_planner(planner, self.config), rng=0, goal_model=goal_model)
        self.footprint = self.config.chair.footprint
        sf = world.social_force
        self.people_walls = WallIndex(world.walls.segments, sf.wall_cutoff, sf.cell_size) if len(world.walls) else None
        reach = self.footprint.bounding_radius + max(0.5, self.config.chair.v_max / self.config.control_rate_hz * 4.0)
        self.chair_walls = WallIndex(world.walls.segments, reach, sf.cell_size)
        self.body = ChairBody(self.footprint, self.chair_walls)
        self.laser = Laser(world.laser)
        self.scan_every = max(1, round(self.config.control_rate_hz / world.laser.rate_hz))
        self.people: HumanMotion = (
            human_motion
            if human_motion is not None
            else Crowd(world.people, world.replay, world.groups, self.people_walls, sf)
        )
        self.user: UserModel = (
            user
            if user is not None
            else RouteDriver(world.chair_route, world.user, self.config.chair, self.config.joystick, world.chair_goal)
        )
        self.frames = frames
        self.dt = world.dt
        self._contacts = ContactTracker(world.sim.contact_release)
        self._spaces = ContactTracker(world.sim.encroachment_release)
        self._owner_rows = np.append(world.walls.owner, -1)  # the index's sentinel row has no owner
        self.seed = 0
        self.assistant_seed = 0
        #: Set a sink (e.g. a :class:`~wheelchair_assist.recording.Recorder`) before ``reset`` to record the trial.
        self.recorder: EpisodeSink | None = None
        self._started = False

    # -- lifecycle ----------------------------------------------------------------------------------

    def reset(self, seed: int) -> Observation:
        """Start a trial: every random stream (user, laser, people, assistant) derives from ``seed``."""
        self.seed = int(seed)
        user_ss, laser_ss, people_ss, assist_ss = np.random.SeedSequence(self.seed).spawn(4)
        self.user.reset(np.random.default_rng(user_ss))
        self._laser_rng = np.random.default_rng(laser_ss)
        self.people.reset(np.random.default_rng(people_ss))
        # An integer seed, so that a recording can name it and a re-run start from it.
        self.assistant_seed = int(assist_ss.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))
        self.assistant.reset(self.assistant_seed)
        self.k = 0
        self.t = 0.0
        self.pose = self.world.chair_start.astype(float).copy()
        self.v, self.omega = 0.0, 0.0
        self._held_command = (0.0, 0.0)
        self._contacts.reset()
        self._spaces.reset()
        self._present_before: set[int] = set()
        self.events: list[Event] = []
        self.outcome: Outcome | None = None
        self._rows: list[TraceRow] = []
        self._frames_xy: list[FloatArray] = []
        self._frames_heading: list[FloatArray] = []
        self._frames_present: list[FloatArray] = []
        self._frames_scan: list[FloatArray] = []
        self._frames_goal: list[FloatArray | None] = []
        self._scan_points = np.zeros((0, 2))
        self._scan_stamp = 0.0
        self._snap = self.people.snapshot()
        self._take_scan(self._snap)
        self._started = True
        return self.observation(0.0, 0.0)

    @property
    def state(self) -> SimState:
        """The full state (what the assistant does not see)."""
        return SimState(self.t, self.pose.copy(), self.v, self.omega, self.people.snapshot())

    @property
    def scan_points(self) -> FloatArray:
        """The last scan's returns ``(K, 2)`` in the world (what the assistant sees of the obstacles)."""
        return self._scan_points

    @property
    def done(self) -> bool:
        return self.outcome is not None

    # -- what the assistant observes ------------------------------------------------------------------

    def _take_scan(self, snap: PeopleSnapshot) -> None:
        xy = snap.xy[snap.present]
        heading = snap.heading[snap.present]
        ranges = self.laser.scan(self.pose, self.world.walls.segments, xy, heading, self._laser_rng)
        self._scan_points = self.laser.points(self.pose, ranges)
        self._scan_stamp = self.t
        if self.recorder is not None:
            lc = self.world.laser
            angles = beam_angles(lc.fov_deg, lc.beams)
            self.recorder.write_scan(
                self.t,
                ranges,
                float(angles[0]),
                float(angles[1] - angles[0]),
                lc.min_range,
                lc.max_range,
                1.0 / lc.rate_hz,
            )

    def visible_people(self, snap: PeopleSnapshot) -> tuple[list[Person], list[Group]]:
        """The people in line of sight within ``perception_range`` and the groups all of whose members are."""
        rng_max = self.world.sim.perception_range
        d = np.hypot(snap.xy[:, 0] - self.pose[0], snap.xy[:, 1] - self.pose[1])
        cand = np.nonzero(snap.present & (d <= rng_max))[0]
        if cand.size and len(self.world.walls):
            seg = self.world.walls.segments
            seg = seg[point_segment_gap(self.pose[:2], seg) <= rng_max]
            if seg.shape[0]:
                rays = np.concatenate([np.broadcast_to(self.pose[:2], (cand.size, 2)), snap.xy[cand]], axis=1)
                blocked = segments_intersect(rays, seg).any(axis=1)
                cand = cand[~blocked]
        return self._people_and_groups(snap, cand)

    def _people_and_groups(self, snap: PeopleSnapshot, idx: IntArray) -> tuple[list[Person], list[Group]]:
        """The people ``idx`` of a snapshot and the groups all of whose members are among them."""
        row = {int(i): k for k, i in enumerate(idx)}
        people = [
            Person(
                float(snap.xy[i, 0]),
                float(snap.xy[i, 1]),
                float(snap.heading[i]),
                float(snap.vel[i, 0]),
                float(snap.vel[i, 1]),
                int(snap.ids[i]),
            )
            for i in idx
        ]
        groups = []
        stride = self.config.social.stride
        for g in snap.groups:
            if all(m in row for m in g.members):
                groups.append(
                    Group.from_members(people, [row[m] for m in g.members], stride, walking=g.walking, id=g.id)
                )
        return people, groups

    def observation(self, jx: float, jy: float) -> Observation:
        snap = self.people.snapshot()
        people, groups = self.visible_people(snap)
        return Observation(
            t=self.t,
            pose=self.pose.copy(),
            joystick=(jx, jy),
            points=self._scan_points,
            segments=self.world.walls.segments if self.world.sim.give_map else None,
            people=people,
            groups=groups,
            preset_goals=self.world.preset_goals if self.world.preset_goals.shape[0] else None,
            velocity=(self.v, self.omega),
            scan_stamp=self._scan_stamp,
        )

    # -- the true social scene ----------------------------------------------------------------------

    def true_scene(self, snap: PeopleSnapshot, near: float | None = None) -> tuple[SocialScene, list[int], list[int]]:
        """The present people (within ``near`` m of the chair if given) and their complete groups, with
        their spaces; their ids and group ids."""
        keep = snap.present.copy()
        if near is not None:
            d = np.hypot(snap.xy[:, 0] - self.pose[0], snap.xy[:, 1] - self.pose[1])
            in_reach = keep & (d <= near)
            # A group counts when its space comes within reach (a wide group's space reaches farther from
            # its members than a person's): keep all its members for its focus.
            for g in snap.groups:
                members = list(g.members)
                if keep[members].all() and self._group_gap(snap, members, g.walking) <= near:
                    in_reach[members] = True
            keep = keep & in_reach
        idx = np.nonzero(keep)[0]
        people, groups = self._people_and_groups(snap, idx)
        scene = SocialScene(tuple(people), tuple(groups), self.config.social)
        return scene, [p.id for p in people], [g.id for g in groups]

    def _group_gap(self, snap: PeopleSnapshot, members: list[int], walking: bool) -> float:
        """The distance (m) from the chair's centre to the edge of a group's space (its ``tau_s`` contour:
        a circle about its focus, see :func:`~wheelchair_assist.social.group_contours`); negative inside."""
        c = self.config.social
        if walking:
            center, radius = walking_group_focus(snap.xy[members])
        else:
            center, radius = group_focus(np.column_stack([snap.xy[members], snap.heading[members]]), c.stride)
        extent = float(group_sigma(radius)) * math.sqrt(-2.0 * math.log(c.tau_s))
        return math.hypot(float(center[0]) - self.pose[0], float(center[1]) - self.pose[1]) - extent

    # -- one step -----------------------------------------------------------------------------------

    def step(self) -> StepResult:
        """Advance one control period; returns the events of the step."""
        if not self._started:
            raise RuntimeError("Episode.step before reset(seed)")
        if self.done:
            raise RuntimeError("Episode.step after the trial ended; call reset(seed)")
        cmd = self.user.act(self.pose, self.dt)
        obs = self.observation(cmd.jx, cmd.jy)
        out = self.assistant.step(obs)
        if self.recorder is not None:
            self.recorder.write_step(obs, out)
        events = self.advance(out.v, out.omega)
        self._record(cmd.v_int, cmd.omega_int, cmd.effort, out, self._snap)
        state = SimState(self.t, self.pose.copy(), self.v, self.omega, self._snap)
        return StepResult(state, out, tuple(events), self.done, self.outcome)

    def advance(self, v: float, omega: float) -> list[Event]:
        """The world's part of a step: the chair holds ``(v, omega)`` (m/s, rad/s) for ``dt`` with contact
        blocking, the people move, the laser scans when due, and the events and outcome are updated."""
        if self.done:
            raise RuntimeError("Episode.advance after the trial ended; call reset(seed)")
        dt = self.dt
        snap = self._snap
        radius = self.world.social_force.person_radius
        discs = np.concatenate([snap.xy[snap.present], np.full((int(snap.present.sum()), 1), radius)], axis=1)
        move: MoveResult = self.body.move(self.pose, v, omega, dt, discs)
        # The velocity the chair held this step (before contact blocking): what says who caused a contact.
        self._held_command = (float(v), float(omega))
        self.pose = move.pose
        self.v, self.omega = move.v, move.omega
        chair_vel = np.array([self.v * math.cos(self.pose[2]), self.v * math.sin(self.pose[2])])
        self.people.step(dt, ChairAgent(self.pose[:2].copy(), chair_vel, self.footprint.bounding_radius))
        self.k += 1
        self.t = self.k * dt
        snap = self.people.snapshot()
        self._snap = snap
        if self.k % self.scan_every == 0:
            self._take_scan(snap)
        events = self._detect(snap)
        goal_d = math.hypot(self.pose[0] - self.world.chair_goal[0], self.pose[1] - self.world.chair_goal[1])
        if goal_d <= self.world.goal_tolerance:
            events.append(GoalReached(self.t))
            self.outcome = Outcome.SUCCESS
        elif self.world.sim.end_on_collision and any(isinstance(e, Collision) for e in events):
            self.outcome = Outcome.COLLISION
        elif self.k >= self.world.steps:
            events.append(Timeout(self.t))
            self.outcome = Outcome.TIMEOUT
        self.events.extend(events)
        return events

    def _detect(self, snap: PeopleSnapshot) -> list[Event]:
        events: list[Event] = []
        radius = self.world.social_force.person_radius
        present = np.nonzero(snap.present)[0]
        discs = np.concatenate([snap.xy[present], np.full((present.size, 1), radius)], axis=1)
        wall_gaps, rows, person_gaps = self.body.gaps(self.pose, discs)
        gaps: dict[ContactKey, float] = {}
        owners = self._owner_rows[rows]
        for owner in np.unique(owners[owners >= 0]):
            gaps[("wall", int(owner))] = float(wall_gaps[owners == owner].min())
        for k, i in enumerate(present):
            gaps[("person", int(snap.ids[i]))] = float(person_gaps[k])
        row_of_id = {int(snap.ids[i]): int(i) for i in present}
        for kind, ident in self._contacts.update(gaps):
            if kind == "wall":
                events.append(Collision(self.t, "wall", self.world.walls.names[ident], caused=True))
            elif ident not in self._present_before:
                # Someone who appears already touching the chair (a replay's track beginning there) could be
                # seen by no sensor and avoided by no chair: the contact is suffered (DESIGN 12).
                events.append(Collision(self.t, "person", str(ident), caused=False))
            else:
                xy = snap.xy[row_of_id[ident]]
                closing = approach_speed(self.pose, self._held_command[0], self._held_command[1], self.footprint, xy)
                events.append(Collision(self.t, "person", str(ident), caused=closing > CAUSED_SPEED))
        self._present_before = set(row_of_id)
        # Spaces reach at most a few metres: people farther away cannot be entered this step.
        c = self.config.social
        widest = max(c.sigma_front, c.sigma_rear, c.sigma_side) * math.sqrt(-2.0 * math.log(c.tau_s))
        reach = self.footprint.bounding_radius + widest + self.world.sim.encroachment_release + 0.25
        scene, ids, group_ids = self.true_scene(snap, near=reach)
        space_gaps: dict[ContactKey, float] = {}
        if ids or group_ids:
            g = region_gaps(self.footprint, self.pose, scene.contour_array)
            for k, pid in enumerate(ids):
                space_gaps[("personal", pid)] = float(g[k])
            for k, gid in enumerate(group_ids):
                space_gaps[("group", gid)] = float(g[len(ids) + k])
        for space, owner in self._spaces.update(space_gaps):
            events.append(Encroachment(self.t, "group" if space == "group" else "personal", int(owner)))
        return events

    def _record(self, v_int: float, w_int: float, effort: float, out: AssistOutput, snap: PeopleSnapshot) -> None:
        xy = snap.xy[snap.present]
        if xy.shape[0]:
            people_gap = float(np.hypot(xy[:, 0] - self.pose[0], xy[:, 1] - self.pose[1]).min())
            people_gap -= self.footprint.bounding_radius if not self.footprint.is_disc else self.footprint.radius
        else:
            people_gap = math.inf
        self._rows.append(
            TraceRow(
                t=self.t,
                x=float(self.pose[0]),
                y=float(self.pose[1]),
                theta=float(self.pose[2]),
                v=self.v,
                omega=self.omega,
                v_cmd=out.v,
                omega_cmd=out.omega,
                v_op=out.v_op,
                omega_op=out.omega_op,
                v_int=v_int,
                omega_int=w_int,
                v_r=out.v_r,
                omega_r=out.omega_r,
                alpha_v=out.alpha_v,
                alpha_omega=out.alpha_omega,
                d_A=out.d_A,
                confidence=out.confidence,
                effort=effort,
                people_gap=people_gap,
            )
        )
        if self.frames:
            self._frames_xy.append(snap.xy.copy())
            self._frames_heading.append(snap.heading.copy())
            self._frames_present.append(snap.present.copy())
            self._frames_scan.append(self._scan_points.copy())
            self._frames_goal.append(None if out.goal is None else np.asarray(out.goal, dtype=float).copy())

    def trace(self) -> Trace:
        table = [[getattr(row, name) for name in TRACE_FIELDS] for row in self._rows]
        arr = np.asarray(table, dtype=float).reshape(-1, len(TRACE_FIELDS))
        cols = {name: arr[:, i].copy() for i, name in enumerate(TRACE_FIELDS)}
        return Trace(
            cols,
            self._frames_xy,
            self._frames_heading,
            self._frames_present,
            self._frames_scan,
            self._frames_goal,
            self.people.snapshot().ids.astype(float),
        )

    def run(self, seed: int) -> TrialResult:
        """A whole trial from ``reset(seed)`` to its end."""
        self.reset(seed)
        while not self.done:
            self.step()
        assert self.outcome is not None
        return TrialResult(
            self.seed, self.outcome, list(self.events), self.trace(), self.t, dict(self.assistant.rejected)
        )


__all__ = [
    "TRACE_FIELDS",
    "Episode",
    "SimState",
    "StepResult",
    "Trace",
    "TraceRow",
    "TrialResult",
    "default_planner",
    "region_gaps",
]
