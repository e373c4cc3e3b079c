"""The node's slow loop: the people (the project's perception on every new scan, or the people of the
``people`` topic grouped by the core's group detector), the core's :meth:`Assistant.plan`, and the RViz
markers, serialised. It runs in a process of its own (``node.planner_process``, the default) or in a
thread of the node; either way it owns its :class:`~wheelchair_assist.assistant.Assistant`, and the node's
control loop tracks its plans through :meth:`Assistant.use_plan`.

Everything here is plain data in and out (picklable), so the same :class:`PlannerLoop` serves both ways
(:mod:`.planner_ipc` runs it in its process or in the node's thread). The process imports the message
packages (for the markers) but never starts ROS.
"""

from __future__ import annotations

import dataclasses
import itertools
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..assistant import Assistant, Flag, Observation, PlanState
from ..config import AssistantConfig, ConfigError
from ..geometry import FloatArray, between, compose
from ..intention import GoalModel
from ..io.maps import MapImage, read_map
from ..io.trajectories import DataFormatError
from ..perception import (
    GroupDetector,
    HandTunedRule,
    LegClassifier,
    PeoplePerception,
    PeopleTracker,
    combined_classifier,
    geometry_classifier,
    load_classifier,
    map_reference,
    motion_classifier,
)
from ..perception import LaserScan as CoreScan
from ..perception.localization import MapLocalizer
from ..planning import RiskRRT, Scene, make_planner
from ..social import Group, Person, SocialScene
from .convert import seconds_to_stamp
from .params import NodeConfig, NodeParams

#: The odometry's pose may be carried forward by its velocity this far (s) to a scan's time; a scan
#: farther from any odometry is not localised (its pose is too uncertain for a match to correct).
MAX_EXTRAPOLATION_S = 0.1

#: One odometry message as the node keeps it: header stamp (s), pose ``(3,)``, ``(v, omega)``.
OdomSample = tuple[float, FloatArray, tuple[float, float]]


def odometry_at(history: Sequence[OdomSample], stamp: float) -> tuple[FloatArray, float]:
    """The odometry pose at header time ``stamp`` (s) and how far (s) it was carried forward to get it.

    Between two messages of ``history`` (oldest first): interpolated (0). After the newest by at most
    :data:`MAX_EXTRAPOLATION_S`: the newest carried forward by its velocity (``stamp`` minus its stamp);
    farther after it: the newest as it is, with that gap (never a long extrapolation). Before the oldest:
    the newest as it is, with ``inf``; no stamp (``stamp <= 0``): the newest as it is, with 0. No
    history: zeros and ``inf``.
    A scan often arrives before the odometry of its own time (two topics, one executor), so its pose is
    looked up again when the slow loop takes it (see the node)."""
    if not history:
        return np.zeros(3), math.inf
    t_new, p_new, (v, w) = history[-1]
    if stamp <= 0.0:
        return np.asarray(p_new, dtype=float).copy(), 0.0
    if stamp >= t_new:
        dt = stamp - t_new
        if dt > MAX_EXTRAPOLATION_S:
            return np.asarray(p_new, dtype=float).copy(), dt
        return compose(np.asarray(p_new, dtype=float), np.array([v * dt, 0.0, w * dt])), dt
    if stamp < history[0][0]:
        return np.asarray(p_new, dtype=float).copy(), math.inf
    for (t0, p0, _), (t1, p1, _) in itertools.pairwise(history):
        if t0 <= stamp <= t1:
            f = 0.0 if t1 <= t0 else (stamp - t0) / (t1 - t0)
            return compose(p0, f * between(p0, p1)), 0.0
    return np.asarray(p_new, dtype=float).copy(), math.inf  # a history out of order


@dataclass(frozen=True, eq=False)
class ScanInput:
    """A checked scan, its arrival time ``t`` (s, node clock), the chair's odometry pose at the scan's
    header ``stamp`` (s) and its points in the world (``None`` before the first odometry), and how far
    (s) the odometry was carried forward to that time (:func:`odometry_at`)."""

    scan: CoreScan
    t: float
    pose: FloatArray | None
    points: FloatArray | None
    stamp: float = 0.0
    odometry_gap: float = 0.0


@dataclass(frozen=True, eq=False)
class SocialInput:
    """The people and groups the slow loop perceived (or received), at time ``t`` (s), and the core's
    checked scene of them (``scene``, without obstacle points) whose social contours are already computed:
    the control loop only adds the newest scan's points."""

    people: tuple[Person, ...] = ()
    groups: tuple[Group, ...] = ()
    t: float = -math.inf
    scene: Scene = field(default_factory=Scene)


@dataclass(frozen=True, eq=False)
class CycleRequest:
    """One cycle's inputs: the newest observation (without people), the scans that arrived since the last
    cycle, the people of the topic (already past their timeout: empty) and whether their velocities are
    known (else the loop's tracker estimates them), whether markers are due, and a new configuration
    (the sharing policy switched at run time; ``None``: as before)."""

    obs: Observation
    scans: tuple[ScanInput, ...] = ()
    people: tuple[Person, ...] = ()
    people_t: float = -math.inf
    people_velocity: bool = True
    markers: bool = False
    tree: bool = False
    config: AssistantConfig | None = None


@dataclass(frozen=True, eq=False)
class LocalizationReport:
    """The slow loop's localisation after a cycle's scans (``node.localization: icp``): the correction
    (``correction (3,)``, the odometry frame's pose in the map), the chair's pose in the map at the last
    scan, that scan's time, its match's fitness, RMS residual (m) and covariance, whether it was
    accepted and why not, the counts of accepted matches and fallbacks so far, the scan's header
    ``stamp`` (s)."""

    correction: FloatArray
    pose: FloatArray
    t: float
    fitness: float
    rms: float
    covariance: FloatArray
    accepted: bool
    reason: str
    matches: int
    fallbacks: int
    stamp: float = 0.0


@dataclass(frozen=True, eq=False)
class CycleReply:
    """What a cycle produced: the plan for the control loop, the people when they changed (``None``: as
    before), a report, and serialised ``MarkerArray`` messages to publish, and the plan's serialised
    ``nav_msgs/Path`` when it changed (built here, so that the node's process never spends its interpreter
    on it)."""

    plan: PlanState
    social: SocialInput | None
    status: str
    flags: tuple[str, ...]
    elapsed_s: float
    tree_size: int
    failed: bool
    error: str
    core_rejected: dict[str, int]
    markers: tuple[bytes, ...] = ()
    path: bytes | None = None
    localization: LocalizationReport | None = None


def make_classifier(name: str) -> LegClassifier:
    """The leg classifier named by ``node.classifier``."""
    if name == "rule":
        return HandTunedRule()
    if name == "model":
        return geometry_classifier()
    if name == "motion":
        return motion_classifier()
    if name == "combined":
        return combined_classifier()
    try:
        return load_classifier(name)
    except (OSError, ValueError) as exc:
        raise ConfigError(f"node.classifier: cannot load the leg model {name!r}: {exc}", "node.classifier") from None


def core_frame(node_config: NodeConfig) -> str:
    """The frame the core works in: the map's with ``localization: icp``, else the odometry's."""
    return node_config.map_frame if node_config.localization == "icp" else node_config.world_frame


def check_map(node_config: NodeConfig) -> MapImage:
    """The map of ``node.localization: icp``, read; a missing or bad map fails with the file's name."""
    try:
        grid = read_map(node_config.map)
    except DataFormatError as exc:
        raise ConfigError(f"node.map: {exc}", "node.map") from None
    if not grid.occupied.any():
        raise ConfigError(f"node.map: {node_config.map} has no occupied cell to match against", "node.map")
    return grid


def make_localizer(node_config: NodeConfig) -> MapLocalizer:
    """The map localiser of ``node.localization: icp``: the map read and its ICP reference built once."""
    return MapLocalizer(map_reference(check_map(node_config)), node_config.localizer, node_config.perception.icp)


class PlannerLoop:
    """The slow loop's state: its assistant (and planner), the people tracker or group detector, and the
    marker builder. :meth:`cycle` runs one cycle."""

    def __init__(self, params: NodeParams, goal_model: GoalModel | None = None) -> None:
        assistant_config = params.assistant
        node_config = params.node
        self.params = params
        planner = make_planner(node_config.planner, assistant_config)
        self.assistant = Assistant(assistant_config, planner, rng=node_config.seed, goal_model=goal_model)
        self.assistant.reset(node_config.seed)
        self.perception: PeoplePerception | None = None
        self.groups: GroupDetector | None = None
        self.tracker = PeopleTracker(node_config.perception.tracker)
        if node_config.people_source == "perception":
            classifier = make_classifier(node_config.classifier)
            self.perception = PeoplePerception(node_config.perception, classifier, assistant_config.social)
        else:
            self.groups = GroupDetector(node_config.perception.groups)
        self.social = SocialInput(scene=Scene(social=SocialScene(cfg=assistant_config.social)))
        self.localizer: MapLocalizer | None = None
        if node_config.localization == "icp":
            self.localizer = make_localizer(node_config)
        self._people_seen: tuple[float, int] = (-math.inf, 0)
        self._markers: Any = None
        self._last_path: Any = None

    def _checked(self, now: float, people: Sequence[Person], groups: Sequence[Group], t: float) -> SocialInput:
        obs = Observation(t=now, pose=np.zeros(3), joystick=(0.0, 0.0), people=tuple(people), groups=tuple(groups))
        scene, _ = self.assistant.build_scene(obs)
        _ = scene.social.contour_array  # computed once here, not in the control loop
        return SocialInput(scene.social.people, scene.social.groups, t, scene)

    def _localize(self, req: CycleRequest) -> tuple[list[FloatArray], LocalizationReport | None]:
        """Each scan's chair pose in the core's frame: the odometry's, or (``icp``) the localiser's."""
        poses = [entry.pose if entry.pose is not None else req.obs.pose for entry in req.scans]
        loc = self.localizer
        if loc is None:
            return poses, None
        report = None
        out = []
        for entry, odom in zip(req.scans, poses, strict=True):
            if entry.pose is None:  # before the first odometry: nothing to correct
                out.append(odom)
                continue
            if entry.odometry_gap > MAX_EXTRAPOLATION_S:
                r = loc.skip(entry.pose, f"no odometry within {MAX_EXTRAPOLATION_S:g} s of the scan")
            else:
                r = loc.update(entry.scan, entry.pose)
            out.append(r.pose)
            report = LocalizationReport(
                r.correction, r.pose, entry.t, r.fitness, r.rms, r.covariance, r.accepted, r.reason,
                loc.matches, loc.fallbacks, entry.stamp,
            )  # fmt: skip
        return out, report

    def _update_social(self, req: CycleRequest, poses: Sequence[FloatArray]) -> bool:
        now = req.obs.t
        if self.perception is not None:
            perceived = None
            t = now
            for entry, pose in zip(req.scans, poses, strict=True):
                perceived = self.perception.update(entry.scan, pose, entry.t)
                t = entry.t
            if perceived is None:
                return False
            self.social = self._checked(now, perceived.people, perceived.groups, t)
            return True
        assert self.groups is not None
        seen = (req.people_t, len(req.people))
        if seen == self._people_seen:
            return False
        self._people_seen = seen
        people = req.people if req.people_velocity else self._with_velocities(req.people, req.people_t)
        groups = tuple(self.groups.update(now, list(people))) if people else ()
        self.social = self._checked(now, people, groups, req.people_t)
        return True

    def _with_velocities(self, people: tuple[Person, ...], t: float) -> tuple[Person, ...]:
        """``people`` with the velocities of the loop's tracker, which follows them over the messages
        (association by position): each person takes the velocity of the nearest track within the gate."""
        if not math.isfinite(t):
            return people
        if self.tracker.time is not None and t < self.tracker.time:
            self.tracker.reset()  # the clock went back (a simulation restarted)
        xy = np.array([[p.x, p.y] for p in people], dtype=float).reshape(-1, 2)
        tracks = self.tracker.update(t, xy)
        if not tracks or not people:
            return people
        txy = np.array([[tr.x, tr.y] for tr in tracks])
        d = np.hypot(xy[:, None, 0] - txy[None, :, 0], xy[:, None, 1] - txy[None, :, 1])
        nearest = np.argmin(d, axis=1)
        gate = self.tracker.cfg.gate
        out = []
        for i, p in enumerate(people):
            k = int(nearest[i])
            if d[i, k] <= gate:
                tr = tracks[k]
                out.append(dataclasses.replace(p, vx=tr.vx, vy=tr.vy))
            else:
                out.append(p)
        return tuple(out)

    def cycle(self, req: CycleRequest) -> CycleReply:
        start = time.perf_counter()
        if req.config is not None:
            self.assistant.config = req.config
        poses, localization = self._localize(req)
        changed = self._update_social(req, poses)
        social = self.social
        obs = req.obs
        obs = Observation(
            t=obs.t, pose=obs.pose, joystick=obs.joystick, points=obs.points, segments=obs.segments,
            people=social.people, groups=social.groups, preset_goals=obs.preset_goals, velocity=obs.velocity,
            joystick_stamp=obs.joystick_stamp, scan_stamp=obs.scan_stamp, pose_stamp=obs.pose_stamp,
        )  # fmt: skip
        points = obs.points if obs.points is not None else np.zeros((0, 2))
        scene = Scene(points, social.scene.segments, social.scene.social, obs.t)
        out = self.assistant.plan(obs, scene)
        elapsed = time.perf_counter() - start
        if out.result is not None:
            status = out.result.status.value
        else:
            status = "no goal" if out.intention.goal is None else "not planned"
        planner = self.assistant.planner
        markers: list[bytes] = []
        if req.markers:
            markers.append(self._scene_markers(obs.t, scene, out.intention.goal))
        if req.tree and isinstance(planner, RiskRRT) and self.params.node.tree_max_edges > 0:
            markers.append(self._tree_markers(obs.t, planner.edges()))
        path = self.assistant.path
        path_bytes = None
        if path is not None and path is not self._last_path:
            self._last_path = path
            path_bytes = self._path_message(path)
        return CycleReply(
            plan=self.assistant.plan_state(),
            social=social if changed else None,
            status=status,
            flags=tuple(sorted(f.value for f in out.flags)),
            elapsed_s=elapsed,
            tree_size=planner.size if isinstance(planner, RiskRRT) else 0,
            failed=Flag.PLANNER_FAILED in out.flags,
            error=self.assistant.last_planner_error,
            core_rejected=dict(self.assistant.rejected),
            markers=tuple(markers),
            path=path_bytes,
            localization=localization,
        )

    # -- markers (message classes only: no ROS context is needed to build and serialise them) -------------

    def _builder(self) -> Any:
        if self._markers is None:
            from .markers import MarkerBuilder

            node_config = self.params.node
            self._markers = MarkerBuilder(
                core_frame(node_config), 3.0 / node_config.markers_rate_hz, 3.0 / node_config.tree_rate_hz
            )
        return self._markers

    @staticmethod
    def _stamp(t: float) -> Any:
        from builtin_interfaces.msg import Time

        sec, nsec = seconds_to_stamp(max(t, 0.0))
        return Time(sec=sec, nanosec=nsec)

    def _scene_markers(self, t: float, scene: Scene, goal: FloatArray | None) -> bytes:
        from rclpy.serialization import serialize_message

        return bytes(serialize_message(self._builder().scene(scene, self.assistant.path, goal, self._stamp(t))))

    def _path_message(self, path: Any) -> bytes:
        from rclpy.serialization import serialize_message

        from .markers import path_message

        return bytes(serialize_message(path_message(path, self.params.node.world_frame)))

    def _tree_markers(self, t: float, edges: FloatArray) -> bytes:
        from rclpy.serialization import serialize_message

        msg = self._builder().tree(edges, self.params.node.tree_max_edges, self._stamp(t))
        return bytes(serialize_message(msg))


__all__ = [
    "MAX_EXTRAPOLATION_S",
    "CycleReply",
    "CycleRequest",
    "LocalizationReport",
    "OdomSample",
    "PlannerLoop",
    "ScanInput",
    "SocialInput",
    "check_map",
    "core_frame",
    "make_classifier",
    "make_localizer",
    "odometry_at",
]
