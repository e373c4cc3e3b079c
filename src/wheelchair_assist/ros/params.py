"""The node's parameters: the core's :class:`~wheelchair_assist.config.AssistantConfig` (the same names and
checks as ``check-config`` files) plus the node's own section ``node:``, and their ROS 2 parameter form.

A parameter file is a core configuration file with one more top-level key::

    chair: {v_max: 0.8}
    sharing: {policy: proposed}
    control_rate_hz: 50          # the node's two loops (defaults 50 and 10 Hz for the node)
    planner_rate_hz: 10
    node:
      topics: {joy: /joy}
      joy: {deadman_button: 4}
      laser_mount: [0.3, 0.0, 0.0]

Every leaf is also a ROS 2 parameter named by its dotted path (``chair.v_max``,
``node.topics.joy``, ``node.perception.legs.pair_distance``), so ``ros2 param get`` and
``--ros-args -p chair.v_max:=0.8`` work. Whichever way a value comes, it passes through the same
:func:`~wheelchair_assist.config.from_mapping` checks. This module does not import rclpy.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import types
import typing
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, get_args, get_origin

from ..config import AssistantConfig, ConfigError, from_mapping, read_yaml, to_mapping, unknown_key_error
from ..intention import GoalModel
from ..perception.config import PerceptionConfig
from ..perception.localization import LocalizerConfig
from ..planning import planner_names
from ..sim import World

#: The node runs its loops faster than the simulator's defaults unless the file says otherwise.
NODE_RATES = {"control_rate_hz": 50.0, "planner_rate_hz": 10.0}


def _name_ok(value: object, key: str) -> None:
    if not isinstance(value, str) or not value or any(c.isspace() for c in value):
        raise ConfigError(f"{key} must be a non-empty topic or frame name without spaces, got {value!r}", key)


def _rate(obj: object, *names: str) -> None:
    for name in names:
        v = getattr(obj, name)
        if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v > 0.0):
            raise ConfigError(f"{name} must be a rate > 0 (Hz), got {v!r}", name)


@dataclass(frozen=True)
class TopicsConfig:
    """Topic names, relative to the node's namespace unless they start with ``/``."""

    joy: str = "joy"
    cmd_vel_in: str = "cmd_vel_in"
    scan: str = "scan"
    odom: str = "odom"
    people: str = "people"
    goals: str = "preset_goals"
    e_stop: str = "e_stop"
    cmd_vel: str = "cmd_vel"
    state: str = "assistance/state"
    stop_reason: str = "assistance/stop_reason"
    markers: str = "assistance/markers"
    footprint: str = "assistance/footprint"
    path: str = "assistance/path"
    enable: str = "assistance/enable"
    diagnostics: str = "/diagnostics"
    map_to_odom: str = "localization/map_to_odom"
    localized_pose: str = "localization/pose"

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            _name_ok(getattr(self, f.name), f.name)


@dataclass(frozen=True)
class JoyConfig:
    """``sensor_msgs/Joy`` to the core's axes. ROS joysticks report ``axes[axis_x]`` positive to the
    *left* and ``axes[axis_y]`` positive forward (REP 103 style); the core's ``jx`` is positive to the right,
    so ``jx = -axes[axis_x]`` (``invert_x`` flips it, ``invert_y`` flips ``jy``). Defaults fit a Logitech
    F310 (X mode) with the ROS ``joy`` driver: the left stick, axes 0 and 1. ``deadman_button`` >= 0 makes
    that button a dead man's switch (F310: 4, the left bumper): released, the stick reads as at rest."""

    axis_x: int = 0
    axis_y: int = 1
    invert_x: bool = False
    invert_y: bool = False
    deadman_button: int = -1

    def __post_init__(self) -> None:
        for name in ("axis_x", "axis_y", "deadman_button"):
            v = getattr(self, name)
            low = -1 if name == "deadman_button" else 0
            if isinstance(v, bool) or not isinstance(v, int) or v < low:
                raise ConfigError(f"{name} must be a whole number >= {low}, got {v!r}", name)
        if self.axis_x == self.axis_y:
            raise ConfigError(f"axis_x and axis_y must differ, both are {self.axis_x}", "axis_y")


PeopleSource = Literal["perception", "topic"]
Localization = Literal["odom", "icp"]
PeopleType = Literal["pose_array", "people", "person_array"]
InputMode = Literal["joy", "twist"]
#: The parameters that may change while the node is configured (a parameter callback applies them after
#: the same checks); every other one is read at configure.
RUNTIME_PREFIXES = ("sharing.",)


@dataclass(frozen=True)
class NodeConfig:
    """The node's own parameters (times in s, rates in Hz, poses ``[x (m), y (m), theta (rad)]``).

    - ``input``: ``joy`` takes the stick (``sensor_msgs/Joy`` on ``topics.joy``); ``twist`` is the filter
      mode of a Nav2 chain: a teleop or controller command on ``topics.cmd_vel_in`` (``TwistStamped``, or
      ``Twist`` with ``cmd_vel_in_stamped: false``) is the user's command, read as the stick that gives it
      (``jy = v / v_max``, ``jx = -omega / omega_max``, clipped), and the same safety rules apply.
    - ``world_frame``: the odometry frame (REP 105 ``odom``), in which the core works and the markers are
      drawn; ``base_frame``: the chair's frame (``base_link``, REP 103 axes). Every input's ``frame_id`` is
      checked: odometry in ``world_frame`` (child ``base_frame`` or empty), a stamped command in
      ``base_frame`` (or empty), people and goals in any frame that the transforms reach.
    - ``tf``: take ``/tf`` and ``/tf_static`` (when ``tf2_msgs`` is there: ``wheelchair-assist ros-setup``)
      and place each scan by the transform from its ``frame_id`` to ``base_frame``; ``laser_mount`` is the
      pose of ``laser_frame`` in ``base_frame`` used when no transform is known (reported in the
      diagnostics).
    - ``people_source``: ``perception`` runs the project's leg detector and tracker on the scan;
      ``topic`` takes an external tracker's people on ``topics.people``, of ``people_type``:
      ``pose_array`` (``geometry_msgs/PoseArray``: their velocities come from the project's tracker run
      over the messages), ``people`` (``people_msgs/People``, with velocities) or ``person_array``
      (leg_tracker's ``PersonArray``, with ids; velocities from the tracker); in any frame the transforms
      reach; people older than ``people_timeout`` are forgotten.
    - ``classifier``: the leg classifier of ``perception``: ``model`` (the shipped geometry-only tree
      model with its thresholds, the default: the same detector as ``eval`` and ``ros-sim``),
      ``combined`` (a moving leg found by its motion in the world over the scan history, a standing one
      by its shape at a stricter threshold: far less clutter taken for legs, fewer standing people
      seen), ``motion`` (the model with the displacement features alone: people standing still are
      not seen), ``rule`` (the hand-tuned rule) or a path to an ``.npz`` model.
    - ``localization``: ``odom`` (the core works in ``world_frame``, the odometry's) or ``icp``: the chair
      is localised in the map ``map`` (a map_server YAML file) by scan-to-map ICP correcting the
      odometry (in the slow loop), and the core, the people and the markers work in ``map_frame``; the
      correction is published (``localization/map_to_odom``, ``localization/pose``) and its fitness goes
      to ``/diagnostics``; a poor match keeps the odometry with the last good correction, reported
      there. ``localizer``: when a match is trusted
      (:class:`~wheelchair_assist.perception.localization.LocalizerConfig`).
    - ``planner``: a planner name of the planner table; ``seed`` seeds the short-term goals and the planner.
    - ``control_on_joy``: each joystick message runs a control step at once (the lowest latency); the
      control timer then only runs the steps that no joystick message triggered within its period.
    - ``cmd_vel_stamped``: publish ``geometry_msgs/TwistStamped`` (the default, as Nav2 kilted), else
      ``Twist``.
    - ``preset_goals``: pre-set goals as a flat list ``[x, y, theta, x, y, theta, ...]`` in ``world_frame``
      (more can come on ``topics.goals``).
    - ``markers_rate_hz`` / ``tree_rate_hz``: RViz markers and the (throttled) planner tree, at most
      ``tree_max_edges`` edges.
    - ``planner_process``: run the slow loop (perception, goal, RiskRRT, markers) in a process of its own,
      so that it never holds the control loop's interpreter (true, the default); false: in a thread of the
      node. ``planner_nice``: how much lower the slow loop's scheduling priority is (Linux nice value).
    - ``switch_interval_s``: the interpreter's thread switch interval in the node's process: another thread
      holds the interpreter for at most this long before the control loop may run.
    - ``profile``: a user profile (``wheelchair-assist learn``; empty: none): its learned goals join
      ``preset_goals``, its learned goal prior and (when enabled in it) its fitted interval apply.
    """

    topics: TopicsConfig = field(default_factory=TopicsConfig)
    joy: JoyConfig = field(default_factory=JoyConfig)
    input: InputMode = "joy"
    cmd_vel_in_stamped: bool = True
    world_frame: str = "odom"
    base_frame: str = "base_link"
    laser_frame: str = "laser"
    laser_mount: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tf: bool = True
    people_source: PeopleSource = "perception"
    people_type: PeopleType = "pose_array"
    people_timeout: float = 1.0
    classifier: str = "combined"
    planner: str = "riskrrt"
    seed: int = 0
    control_on_joy: bool = True
    cmd_vel_stamped: bool = True
    preset_goals: tuple[float, ...] = ()
    markers_rate_hz: float = 5.0
    tree_rate_hz: float = 1.0
    tree_max_edges: int = 1500
    diagnostics_rate_hz: float = 1.0
    planner_process: bool = True
    planner_nice: int = 5
    switch_interval_s: float = 0.0005
    profile: str = ""
    localization: Localization = "odom"
    map: str = ""
    map_frame: str = "map"
    localizer: LocalizerConfig = field(default_factory=LocalizerConfig)
    perception: PerceptionConfig = field(default_factory=PerceptionConfig)

    def __post_init__(self) -> None:
        _name_ok(self.world_frame, "world_frame")
        _name_ok(self.base_frame, "base_frame")
        _name_ok(self.laser_frame, "laser_frame")
        if self.world_frame == self.base_frame:
            raise ConfigError(f"world_frame and base_frame must differ, both are {self.world_frame!r}", "base_frame")
        if self.input not in ("joy", "twist"):
            raise ConfigError(f"input must be joy or twist, got {self.input!r}", "input")
        if self.people_type not in ("pose_array", "people", "person_array"):
            raise ConfigError(
                f"people_type must be pose_array, people or person_array, got {self.people_type!r}", "people_type"
            )
        _name_ok(self.map_frame, "map_frame")
        if self.localization not in ("odom", "icp"):
            raise ConfigError(f"localization must be odom or icp, got {self.localization!r}", "localization")
        if self.localization == "icp" and not self.map:
            raise ConfigError("localization icp needs a map (node.map: a map_server YAML file)", "map")
        if not all(math.isfinite(v) for v in self.laser_mount):
            raise ConfigError(f"laser_mount must be finite [x, y, theta], got {list(self.laser_mount)}", "laser_mount")
        if self.people_source not in ("perception", "topic"):
            raise ConfigError(f"people_source must be perception or topic, got {self.people_source!r}", "people_source")
        if self.classifier not in ("rule", "model", "motion", "combined") and not self.classifier.endswith(".npz"):
            raise ConfigError(
                f"classifier must be model, combined, motion, rule or a path to an .npz model, got {self.classifier!r}",
                "classifier",
            )
        names = planner_names()
        if self.planner not in names:
            hint = difflib.get_close_matches(str(self.planner), names, n=1)
            extra = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise ConfigError(f"planner must be one of {', '.join(names)}; got {self.planner!r}{extra}", "planner")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ConfigError(f"seed must be a whole number >= 0, got {self.seed!r}", "seed")
        if len(self.preset_goals) % 3 != 0 or not all(math.isfinite(v) for v in self.preset_goals):
            raise ConfigError(
                f"preset_goals must be finite [x, y, theta] triples, got {len(self.preset_goals)} values",
                "preset_goals",
            )
        _rate(self, "markers_rate_hz", "tree_rate_hz", "diagnostics_rate_hz")
        nice = self.planner_nice
        if isinstance(nice, bool) or not isinstance(nice, int) or not 0 <= nice <= 19:
            raise ConfigError(f"planner_nice must be a whole number in [0, 19], got {nice!r}", "planner_nice")
        for name in ("people_timeout", "switch_interval_s"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not (math.isfinite(v) and v > 0.0):
                raise ConfigError(f"{name} must be > 0 (s), got {v!r}", name)
        if isinstance(self.tree_max_edges, bool) or not isinstance(self.tree_max_edges, int) or self.tree_max_edges < 0:
            raise ConfigError(
                f"tree_max_edges must be a whole number >= 0, got {self.tree_max_edges!r}", "tree_max_edges"
            )


@dataclass(frozen=True)
class NodeParams:
    """Everything the node needs: the core's configuration and the node's own."""

    assistant: AssistantConfig = field(default_factory=lambda: params_from_mapping({}).assistant)
    node: NodeConfig = field(default_factory=NodeConfig)


def with_profile(params: NodeParams) -> tuple[NodeParams, GoalModel | None, tuple[str, ...]]:
    """``params`` with the user profile that ``node.profile`` names applied (the configuration, the
    pre-set goals; ``node.profile`` then empty), the profile's goal model and notes of what changed;
    ``params`` itself, ``None`` and no notes without a profile."""
    if not params.node.profile:
        return params, None, ()
    import numpy as np

    from ..learning import apply_profile, load_profile

    goals = np.asarray(params.node.preset_goals, dtype=float).reshape(-1, 3)
    applied = apply_profile(params.assistant, goals, load_profile(params.node.profile))
    node_config = dataclasses.replace(
        params.node, preset_goals=tuple(float(v) for v in applied.preset_goals.ravel()), profile=""
    )
    notes = (f"profile {params.node.profile}", *applied.notes)
    return NodeParams(applied.config, node_config), applied.goal_model, notes


def params_from_mapping(data: Any, source: str = "") -> NodeParams:
    """Check a parameter mapping (the file's layout, see the module docstring) into :class:`NodeParams`.

    Unknown keys are rejected with a "did you mean"; every error names ``source`` and the dotted key.
    """
    prefix = f"{source}: " if source else ""
    if data is None:
        data = {}
    if not isinstance(data, Mapping):
        raise ConfigError(f"{prefix}expected a mapping of keys to values, got {type(data).__name__}")
    allowed = [f.name for f in dataclasses.fields(AssistantConfig)] + ["node"]
    core: dict[str, Any] = dict(NODE_RATES)
    node: Any = {}
    for key, value in data.items():
        if key == "node":
            node = {} if value is None else value
        elif isinstance(key, str) and key in allowed:
            core[key] = value
        else:
            exc = unknown_key_error(str(key), allowed, "")
            raise ConfigError(prefix + exc.detail, exc.key) from None
    assistant_config = from_mapping(AssistantConfig, core, source=source)
    try:
        node_config = from_mapping(NodeConfig, node)
    except ConfigError as exc:
        key = f"node.{exc.key}" if exc.key else "node"
        detail = exc.detail.replace(repr(exc.key), repr(key)) if exc.key else exc.detail
        if exc.key and detail.startswith(exc.key):
            detail = key + detail[len(exc.key) :]
        raise ConfigError(prefix + detail, key) from None
    return NodeParams(assistant_config, node_config)


def load_params(path: str | Path | None) -> NodeParams:
    """Read a parameter file (``None``: the defaults)."""
    if path is None:
        return params_from_mapping({})
    return params_from_mapping(read_yaml(path), source=str(path))


def params_to_mapping(params: NodeParams) -> dict[str, Any]:
    """The file layout of ``params`` (core keys at the top, the node's under ``node``)."""
    out: dict[str, Any] = to_mapping(params.assistant)
    out["node"] = to_mapping(params.node)
    return out


def scenario_params(world: World, policy: str | None = None, people_topic: bool = False) -> dict[str, Any]:
    """The node's parameter file (mapping) for a simulated scenario: its assistant configuration (and
    sharing policy), its laser mount, the people source and the planner. The pre-set goals are not in it:
    ``ros-sim`` publishes them on ``preset_goals``."""
    assistant_config = world.assistant_config if policy is None else world.assistant_config.with_policy(policy)
    out: dict[str, Any] = to_mapping(assistant_config)
    out["node"] = {
        "laser_mount": [float(v) for v in world.laser.mount],
        "people_source": "topic" if people_topic else "perception",
        "planner": world.planner_name if world.planner_name is not None else "riskrrt",
    }
    return out


# --------------------------------------------------------------------------------------------------
# ROS 2 parameters: one per leaf, named by its dotted path


def _is_optional(tp: Any) -> tuple[bool, Any]:
    if get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in get_args(tp) if a is not type(None)]
        if len(args) == 1 and len(get_args(tp)) == 2:
            return True, args[0]
    return False, tp


def _is_pairs(tp: Any) -> bool:
    """``tuple[tuple[float, float], ...]``: stored as a flat list in a ROS parameter."""
    if get_origin(tp) is not tuple:
        return False
    args = get_args(tp)
    return len(args) == 2 and args[1] is Ellipsis and get_origin(args[0]) is tuple


def _leaves(cls: type, prefix: str) -> Iterator[tuple[str, Any]]:
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        tp = hints[f.name]
        name = f"{prefix}{f.name}"
        if dataclasses.is_dataclass(tp) and isinstance(tp, type):
            yield from _leaves(tp, name + ".")
        else:
            yield name, tp


def parameter_types() -> dict[str, Any]:
    """Every ROS parameter name of the node and the type of its value in the file layout."""
    out = dict(_leaves(AssistantConfig, ""))
    out.update(_leaves(NodeConfig, "node."))
    return out


def _get(mapping: Mapping[str, Any], dotted: str) -> Any:
    value: Any = mapping
    for part in dotted.split("."):
        value = value[part]
    return value


def _set(mapping: dict[str, Any], dotted: str, value: Any) -> None:
    parts = dotted.split(".")
    for part in parts[:-1]:
        mapping = mapping.setdefault(part, {})
    mapping[parts[-1]] = value


def to_ros_value(value: Any, tp: Any) -> Any:
    """A file-layout value as a ROS parameter value: lists for tuples, a flat list for point lists, ``None``
    kept (declared with dynamic typing)."""
    _, inner = _is_optional(tp)
    if value is None:
        return [] if _is_pairs(inner) else None
    if _is_pairs(inner):
        return [float(c) for pair in value for c in pair]
    if isinstance(value, list | tuple):
        return [float(v) for v in value] if value and all(isinstance(v, int | float) for v in value) else list(value)
    return value


def from_ros_value(value: Any, tp: Any) -> Any:
    """The inverse of :func:`to_ros_value` (types are checked afterwards by ``from_mapping``)."""
    optional, inner = _is_optional(tp)
    if _is_pairs(inner):
        flat = list(value) if value is not None else []
        if not flat and optional:
            return None
        if len(flat) % 2:
            return flat  # an odd count: from_mapping names the key and what it expected
        return [[flat[i], flat[i + 1]] for i in range(0, len(flat), 2)]
    if isinstance(value, list | tuple):
        return list(value)
    return value


def ros_parameters(params: NodeParams) -> dict[str, Any]:
    """Every ROS parameter of the node with its value (dotted names, see the module docstring)."""
    mapping = params_to_mapping(params)
    return {name: to_ros_value(_get(mapping, name), tp) for name, tp in parameter_types().items()}


def params_from_ros(values: Mapping[str, Any], source: str = "ROS parameters") -> NodeParams:
    """Rebuild and check :class:`NodeParams` from ROS parameter values (every name of
    :func:`parameter_types`; others are rejected with a "did you mean")."""
    types_ = parameter_types()
    mapping: dict[str, Any] = {}
    for name, value in values.items():
        if name not in types_:
            exc = unknown_key_error(name, list(types_), "")
            raise ConfigError(f"{source}: {exc.detail}", exc.key)
        _set(mapping, name, from_ros_value(value, types_[name]))
    return params_from_mapping(mapping, source=source)


__all__ = [
    "NODE_RATES",
    "RUNTIME_PREFIXES",
    "InputMode",
    "JoyConfig",
    "NodeConfig",
    "NodeParams",
    "PeopleSource",
    "PeopleType",
    "TopicsConfig",
    "from_ros_value",
    "load_params",
    "parameter_types",
    "params_from_mapping",
    "params_from_ros",
    "params_to_mapping",
    "ros_parameters",
    "scenario_params",
    "to_ros_value",
]
