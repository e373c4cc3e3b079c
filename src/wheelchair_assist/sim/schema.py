"""The scenario file's schema: what a YAML scenario may say, as frozen dataclasses checked on construction.

A scenario names walls and obstacles (polylines and polygons), people (standing at a pose, or walking
a waypoint route at a speed, looping or not), groups (standing members facing a common focus, or
walking together), people replayed from an ETH/UCY recording (``frame ped_id x y``, resampled to the
control step), the chair (start pose, the route its simulated user follows, the goal that ends a
trial), the pre-set goals the assistant knows (for instance a group's meeting point), and the
parameters of the assistant, the user, the laser, the social-force model and the episode. A
multi-destination scenario also names ``places`` the simulated user drives between (with how often it
picks each), a ``roadmap`` of waypoints joined by edges that its routes follow, and how its ``trips``
go (one-off stops on the way); see :mod:`wheelchair_assist.sim.trips`. Every error names the key and
what was expected (the loader, :mod:`.loader`, adds the file). See ``scenarios/*.yaml`` in the package
for examples; :mod:`.world` resolves a :class:`ScenarioSpec` into a world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..config import AssistantConfig, ConfigError
from .config import LaserConfig, SimConfig, SocialForceConfig, UserConfig

#: Largest coordinate (m) of a scenario: a world of 20 km across is beyond any wheelchair scene, and
#: farther values would overflow the simulator's arithmetic.
MAX_WORLD = 1.0e4


def _finite_all(values: object) -> bool:
    """Finite numbers within :data:`MAX_WORLD` (the checks below name the key)."""
    arr = np.asarray(values, dtype=float)
    return bool(np.isfinite(arr).all() and (np.abs(arr) <= MAX_WORLD).all())


@dataclass(frozen=True)
class WallSpec:
    """A wall: a polyline through ``points`` (closed into a polygon with ``closed``)."""

    points: tuple[tuple[float, float], ...] = ()
    name: str = ""
    closed: bool = False

    def __post_init__(self) -> None:
        if len(self.points) < 2:
            raise ConfigError(f"points must list two or more [x, y] vertices, got {len(self.points)}", "points")
        if not _finite_all(self.points):
            raise ConfigError("points must be finite numbers within +/-1e4 m", "points")


@dataclass(frozen=True)
class ObstacleSpec:
    """An obstacle: a closed polygon through ``points``."""

    points: tuple[tuple[float, float], ...] = ()
    name: str = ""

    def __post_init__(self) -> None:
        if len(self.points) < 3:
            raise ConfigError(f"points must list three or more [x, y] vertices, got {len(self.points)}", "points")
        if not _finite_all(self.points):
            raise ConfigError("points must be finite numbers within +/-1e4 m", "points")


@dataclass(frozen=True)
class WorldSpec:
    walls: tuple[WallSpec, ...] = ()
    obstacles: tuple[ObstacleSpec, ...] = ()


@dataclass(frozen=True)
class PersonSpec:
    """A person: standing at ``pose`` ``[x, y, theta]``, or walking ``route`` (``[[x, y], ...]``) at
    ``speed`` m/s from ``pose`` (default: the route's first point), looping with ``loop``."""

    id: int = -1
    pose: tuple[float, float, float] | None = None
    route: tuple[tuple[float, float], ...] | None = None
    speed: float = 1.2
    loop: bool = False
    speed_jitter: float = 0.0

    def __post_init__(self) -> None:
        if self.id < 0:
            raise ConfigError(f"id must be a whole number >= 0, got {self.id}", "id")
        if self.pose is None and self.route is None:
            raise ConfigError("a person needs a pose [x, y, theta] (standing) or a route [[x, y], ...]", "pose")
        if self.pose is not None and not _finite_all(self.pose):
            raise ConfigError("pose must be finite numbers within +/-1e4 [x (m), y (m), theta (rad)]", "pose")
        if self.route is not None:
            if len(self.route) < 1 or not _finite_all(self.route):
                raise ConfigError("route must list one or more finite [x, y] waypoints within +/-1e4 m", "route")
            if not (math.isfinite(self.speed) and self.speed > 0.0):
                raise ConfigError(f"speed must be > 0 m/s, got {self.speed}", "speed")
        if not 0.0 <= self.speed_jitter < 1.0:
            raise ConfigError(f"speed_jitter must be in [0, 1), got {self.speed_jitter}", "speed_jitter")


@dataclass(frozen=True)
class GroupSpec:
    """A group of people (their ``id``s). Standing members turn to face ``focus`` ``[x, y]`` when given.
    ``walking`` defaults to whether every member has a route."""

    members: tuple[int, ...] = ()
    id: int = -1
    focus: tuple[float, float] | None = None
    walking: bool | None = None

    def __post_init__(self) -> None:
        if len(self.members) < 2:
            raise ConfigError(f"members must list two or more person ids, got {list(self.members)}", "members")
        if len(set(self.members)) != len(self.members):
            raise ConfigError(f"members lists a person twice: {list(self.members)}", "members")
        if self.focus is not None and not _finite_all(self.focus):
            raise ConfigError("focus must be finite [x, y] within +/-1e4 m", "focus")


@dataclass(frozen=True)
class ReplaySpec:
    """People replayed from a recording in the ETH/UCY ``frame ped_id x y`` format.

    ``file`` is looked up as given, next to the scenario, in the data directory (``--data-dir`` or
    ``$WHEELCHAIR_ASSIST_DATA``) and in a ``shared/data`` folder beside an ancestor of the scenario or
    of the working directory. The recording from ``start`` s on is rotated by ``rotate_deg`` about the
    origin and then shifted by ``shift``; people are kept while inside ``region``
    ``[xmin, ymin, xmax, ymax]`` (after the transform). ``groups_file`` lists walking groups by id.
    Replayed ids are offset by ``id_offset``. With ``reactive`` the recording seeds social-force people
    (they appear and leave as recorded, walk where the recording goes and react to the chair) instead of
    being replayed as is. ``walk_in`` (s): a person appears this long before their track begins (or
    begins again) in the trial, walking in at its first velocity, as one does from beyond a camera's view
    or from before an annotation starts; ``0``: out of nothing, where the recording begins them.
    ``walk_out`` (s): likewise, a person leaves this long after their track ends, walking on at its last
    velocity; ``0``: they vanish where the recording ends them.
    """

    file: str = ""
    frame_period: float = 0.04
    start: float = 0.0
    shift: tuple[float, float] = (0.0, 0.0)
    rotate_deg: float = 0.0
    region: tuple[float, float, float, float] | None = None
    groups_file: str | None = None
    id_offset: int = 1000
    reactive: bool = False
    walk_in: float = 3.0
    walk_out: float = 3.0

    def __post_init__(self) -> None:
        for key in ("walk_in", "walk_out"):
            value = getattr(self, key)
            if not (math.isfinite(value) and 0.0 <= value <= 60.0):
                raise ConfigError(f"{key} must be in [0, 60] s, got {value}", key)
        if not self.file:
            raise ConfigError("file must name a trajectory file (frame ped_id x y)", "file")
        if not (math.isfinite(self.frame_period) and self.frame_period > 0.0):
            raise ConfigError(f"frame_period must be > 0 s, got {self.frame_period}", "frame_period")
        if not _finite_all([self.start, self.rotate_deg, *self.shift]):
            raise ConfigError("start, rotate_deg and shift must be finite, within +/-1e4", "start")
        if not (isinstance(self.id_offset, int) and 0 <= self.id_offset <= 2**40):
            raise ConfigError(f"id_offset must be a whole number in [0, 2^40], got {self.id_offset!r}", "id_offset")
        if self.region is not None and not (
            _finite_all(self.region) and self.region[0] < self.region[2] and self.region[1] < self.region[3]
        ):
            raise ConfigError(f"region must be [xmin, ymin, xmax, ymax] with min < max, got {self.region}", "region")


@dataclass(frozen=True)
class GoalSpec:
    """A goal: a ``pose`` ``[x, y, theta]``, or the ``meeting_point`` of the group with that id, pulled
    back from the group by ``standoff`` m (so that a chair waiting there stays outside its space)."""

    pose: tuple[float, float, float] | None = None
    meeting_point: int | None = None
    standoff: float = 0.0

    def __post_init__(self) -> None:
        if (self.pose is None) == (self.meeting_point is None):
            raise ConfigError("a goal needs exactly one of pose [x, y, theta] or meeting_point (a group id)", "pose")
        if self.pose is not None and not _finite_all(self.pose):
            raise ConfigError("pose must be finite [x, y, theta] within +/-1e4", "pose")
        if not (math.isfinite(self.standoff) and 0.0 <= self.standoff <= MAX_WORLD):
            raise ConfigError(f"standoff must be >= 0 m, got {self.standoff}", "standoff")


@dataclass(frozen=True)
class ChairSpec:
    """The chair: ``start`` pose, the ``route`` its simulated user follows, and the ``goal`` that ends a
    trial once the chair's centre is within ``goal_tolerance`` m (default goal: the route's end; a goal
    away from the route's end is appended to the route). Footprint and limits are ``assistant.chair``."""

    start: tuple[float, float, float] | None = None
    route: tuple[tuple[float, float], ...] = ()
    goal: GoalSpec | None = None
    goal_tolerance: float = 0.4

    def __post_init__(self) -> None:
        if self.start is None or not _finite_all(self.start):
            raise ConfigError("start is required: the chair's pose [x (m), y (m), theta (rad)] within +/-1e4", "start")
        if len(self.route) < 1 and self.goal is None:
            raise ConfigError("route must list one or more [x, y] waypoints (or give a goal)", "route")
        if self.route and not _finite_all(self.route):
            raise ConfigError("route must be finite [x, y] waypoints within +/-1e4 m", "route")
        if not (math.isfinite(self.goal_tolerance) and 0.0 < self.goal_tolerance <= MAX_WORLD):
            raise ConfigError(f"goal_tolerance must be > 0 m, got {self.goal_tolerance}", "goal_tolerance")


@dataclass(frozen=True)
class PlaceSpec:
    """A place the simulated user drives to: ``pose`` ``[x, y, theta]`` (theta: the heading on arrival),
    reached from the roadmap ``node``; ``weight`` (>= 0, relative) is how often the user picks it as a
    destination (0: never)."""

    name: str = ""
    pose: tuple[float, float, float] | None = None
    node: str = ""
    weight: float = 1.0

    def __post_init__(self) -> None:
        if not self.name:
            raise ConfigError("name is required (a place's name)", "name")
        if self.pose is None or not _finite_all(self.pose):
            raise ConfigError("pose is required: finite [x (m), y (m), theta (rad)]", "pose")
        if not self.node:
            raise ConfigError("node is required: the roadmap node the place is reached from", "node")
        if not (math.isfinite(self.weight) and self.weight >= 0.0):
            raise ConfigError(f"weight must be a finite number >= 0, got {self.weight}", "weight")


@dataclass(frozen=True)
class NodeSpec:
    """A roadmap waypoint ``at`` ``[x, y]`` (m)."""

    name: str = ""
    at: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        if not self.name:
            raise ConfigError("name is required (a roadmap node's name)", "name")
        if self.at is None or not _finite_all(self.at):
            raise ConfigError("at is required: finite [x, y] (m)", "at")


@dataclass(frozen=True)
class RoadmapSpec:
    """Waypoints (``nodes``) and the straight, collision-free ``edges`` between them (pairs of names)."""

    nodes: tuple[NodeSpec, ...] = ()
    edges: tuple[tuple[str, str], ...] = ()

    def __post_init__(self) -> None:
        names = [n.name for n in self.nodes]
        seen: set[str] = set()
        for i, name in enumerate(names):
            if name in seen:
                raise ConfigError(f"node name {name!r} is used twice", f"nodes[{i}].name")
            seen.add(name)
        for i, (a, b) in enumerate(self.edges):
            for end in (a, b):
                if end not in seen:
                    raise ConfigError(
                        f"node {end!r} is not in nodes (names: {', '.join(names) or 'none'})", f"edges[{i}]"
                    )
            if a == b:
                raise ConfigError(f"an edge joins {a!r} to itself", f"edges[{i}]")


@dataclass(frozen=True)
class TripsSpec:
    """How the simulated user's trips between places go: with probability ``pause_probability`` a trip
    has one one-off stop (the stick at rest for ``pause_s`` ``[low, high]`` s) at a point drawn in the
    ``pause_span`` ``[low, high]`` fraction of the route's length."""

    pause_probability: float = 0.0
    pause_s: tuple[float, float] = (3.0, 6.0)
    pause_span: tuple[float, float] = (0.25, 0.75)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.pause_probability) and 0.0 <= self.pause_probability <= 1.0):
            raise ConfigError(f"pause_probability must be in [0, 1], got {self.pause_probability}", "pause_probability")
        lo, hi = self.pause_s
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo <= hi):
            raise ConfigError(f"pause_s must be [low, high] s with 0 < low <= high, got {[lo, hi]}", "pause_s")
        lo, hi = self.pause_span
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo <= hi <= 1.0):
            raise ConfigError(
                f"pause_span must be [low, high] with 0 <= low <= high <= 1, got {[lo, hi]}", "pause_span"
            )


@dataclass(frozen=True)
class ScenarioSpec:
    """A scenario file as read (see the module docstring). ``planner`` optionally names the planner."""

    chair: ChairSpec = field(default_factory=lambda: ChairSpec(start=(0.0, 0.0, 0.0), route=((1.0, 0.0),)))
    name: str = ""
    description: str = ""
    world: WorldSpec = field(default_factory=WorldSpec)
    people: tuple[PersonSpec, ...] = ()
    groups: tuple[GroupSpec, ...] = ()
    replay: ReplaySpec | None = None
    goals: tuple[GoalSpec, ...] = ()
    assistant: AssistantConfig = field(default_factory=AssistantConfig)
    user: UserConfig = field(default_factory=UserConfig)
    laser: LaserConfig = field(default_factory=LaserConfig)
    social_force: SocialForceConfig = field(default_factory=SocialForceConfig)
    sim: SimConfig = field(default_factory=SimConfig)
    planner: str | None = None
    places: tuple[PlaceSpec, ...] = ()
    roadmap: RoadmapSpec = field(default_factory=RoadmapSpec)
    trips: TripsSpec = field(default_factory=TripsSpec)

    def __post_init__(self) -> None:
        node_names = {n.name for n in self.roadmap.nodes}
        place_names: set[str] = set()
        for i, place in enumerate(self.places):
            if place.name in place_names:
                raise ConfigError(f"place name {place.name!r} is used twice", f"places[{i}].name")
            place_names.add(place.name)
            if place.node not in node_names:
                known = ", ".join(sorted(node_names)) or "none"
                raise ConfigError(f"node {place.node!r} is not in roadmap.nodes (names: {known})", f"places[{i}].node")
        ids = [p.id for p in self.people]
        seen: set[int] = set()
        for i, pid in enumerate(ids):
            if pid in seen:
                raise ConfigError(f"person id {pid} is used twice", f"people[{i}].id")
            seen.add(pid)
        group_ids: set[int] = set()
        for i, g in enumerate(self.groups):
            for m in g.members:
                if m not in seen:
                    known = ", ".join(map(str, ids)) or "none"
                    raise ConfigError(f"person id {m} is not in people (ids: {known})", f"groups[{i}].members")
            gid = g.id if g.id >= 0 else i
            if gid in group_ids:
                raise ConfigError(f"group id {gid} is used twice", f"groups[{i}].id")
            group_ids.add(gid)
        goals = [*self.goals, *([self.chair.goal] if self.chair.goal is not None else [])]
        for i, goal in enumerate(goals):
            if goal.meeting_point is not None and goal.meeting_point not in group_ids:
                key = f"goals[{i}].meeting_point" if i < len(self.goals) else "chair.goal.meeting_point"
                known = ", ".join(map(str, sorted(group_ids))) or "none"
                raise ConfigError(f"group id {goal.meeting_point} is not in groups (ids: {known})", key)


__all__ = [
    "MAX_WORLD",
    "ChairSpec",
    "GoalSpec",
    "GroupSpec",
    "NodeSpec",
    "ObstacleSpec",
    "PersonSpec",
    "PlaceSpec",
    "ReplaySpec",
    "RoadmapSpec",
    "ScenarioSpec",
    "TripsSpec",
    "WallSpec",
    "WorldSpec",
]
