"""Every parameter of DESIGN.md as frozen dataclasses with the paper's defaults, and their YAML loader.

Values are SI (m, s, rad, m/s, rad/s) unless a name carries another unit (``fov_deg``). Each class
checks its values in ``__post_init__`` and raises :class:`ConfigError` naming the key. The loader
(:func:`from_mapping`, :func:`load_config`) reads YAML with ``yaml.safe_load``, rejects unknown keys
with a "did you mean", and prefixes every message with the file and the dotted key path.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
import reprlib
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, TypeVar, get_args, get_origin

import yaml

from .geometry import Footprint

T = TypeVar("T")


_REPR = reprlib.Repr()
_REPR.maxstring = 60
_REPR.maxother = 60
_REPR.maxlevel = 3
_REPR.maxlist = 4
_REPR.maxdict = 4


def shown(value: object) -> str:
    """A short ``repr`` of a value read from a file, for messages: bounded in length and depth, so that a
    huge or alias-expanded YAML value cannot make an error message cost seconds or megabytes."""
    return _REPR.repr(value)


class ConfigError(ValueError):
    """A configuration value or key is wrong. ``key`` is the dotted path of the offending key."""

    def __init__(self, message: str, key: str = "") -> None:
        super().__init__(message)
        self.key = key
        self.detail = message


# --------------------------------------------------------------------------------------------------
# checks used by __post_init__


def _finite(obj: object, name: str) -> float:
    value = getattr(obj, name)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{name} must be a finite number, got {value!r}", name)
    return float(value)


def _positive(obj: object, *names: str) -> None:
    for name in names:
        if _finite(obj, name) <= 0.0:
            raise ConfigError(f"{name} must be > 0, got {getattr(obj, name)!r}", name)


def _non_negative(obj: object, *names: str) -> None:
    for name in names:
        if _finite(obj, name) < 0.0:
            raise ConfigError(f"{name} must be >= 0, got {getattr(obj, name)!r}", name)


def _unit_interval(obj: object, name: str, *, open_low: bool = False, open_high: bool = False) -> None:
    v = _finite(obj, name)
    if (v <= 0.0 if open_low else v < 0.0) or (v >= 1.0 if open_high else v > 1.0):
        lo, hi = ("(" if open_low else "["), (")" if open_high else "]")
        raise ConfigError(f"{name} must be in {lo}0, 1{hi}, got {v!r}", name)


def _choice(obj: object, name: str, allowed: tuple[str, ...]) -> None:
    value = getattr(obj, name)
    if value not in allowed:
        hint = difflib.get_close_matches(str(value), allowed, n=1)
        extra = f" (did you mean {hint[0]!r}?)" if hint else ""
        raise ConfigError(f"{name} must be one of {', '.join(allowed)}; got {value!r}{extra}", name)


def _positive_int(obj: object, *names: str, at_most: int | None = None) -> None:
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, int) or value < 1:
            raise ConfigError(f"{name} must be a whole number >= 1, got {value!r}", name)
        # Counts size arrays: an absurd one would exhaust the memory when used, far from the file.
        if at_most is not None and value > at_most:
            raise ConfigError(f"{name} must be at most {at_most}, got {value!r}", name)


# --------------------------------------------------------------------------------------------------
# the parameters


@dataclass(frozen=True)
class ChairConfig:
    """The chair: footprint and velocity/acceleration limits.

    ``a_max``/``alpha_max`` bound how fast speed may grow; ``a_brake``/``alpha_brake`` how fast it may
    shrink (braking, including the stops of the safety rules). ``v_min`` < 0 allows reversing.
    """

    footprint_radius: float = 0.45
    footprint_polygon: tuple[tuple[float, float], ...] | None = None
    v_max: float = 1.0
    v_min: float = -0.3
    omega_max: float = 1.0
    a_max: float = 1.0
    a_brake: float = 1.5
    alpha_max: float = 1.5
    alpha_brake: float = 3.0

    def __post_init__(self) -> None:
        _positive(self, "footprint_radius", "v_max", "omega_max", "a_max", "a_brake", "alpha_max", "alpha_brake")
        if _finite(self, "v_min") > 0.0:
            raise ConfigError(f"v_min must be <= 0 (reverse speed limit), got {self.v_min!r}", "v_min")
        if self.footprint_polygon is not None:
            try:
                Footprint(self.footprint_radius, self.footprint_polygon)
            except ValueError as exc:
                raise ConfigError(str(exc), "footprint_polygon") from None

    @property
    def footprint(self) -> Footprint:
        return Footprint(self.footprint_radius, self.footprint_polygon)


@dataclass(frozen=True)
class JoystickConfig:
    """Joystick axes to velocity. ``dead_zone`` is a radius in axis units (fraction of full deflection)."""

    dead_zone: float = 0.05

    def __post_init__(self) -> None:
        v = _finite(self, "dead_zone")
        if not 0.0 <= v < 1.0:
            raise ConfigError(f"dead_zone must be in [0, 1), got {v!r}", "dead_zone")


@dataclass(frozen=True)
class SocialConfig:
    """Personal and interaction spaces (DESIGN 3)."""

    sigma_front: float = 0.9
    sigma_rear: float = 0.5
    sigma_side: float = 0.6
    stride: float = 0.6
    tau_s: float = 0.5
    contour_points: int = 72

    def __post_init__(self) -> None:
        _positive(self, "sigma_front", "sigma_rear", "sigma_side", "stride")
        _unit_interval(self, "tau_s", open_low=True, open_high=True)
        _positive_int(self, "contour_points", at_most=10_000)
        if self.contour_points < 8:
            raise ConfigError(f"contour_points must be >= 8, got {self.contour_points}", "contour_points")


DangerMode = Literal["euclidean", "forward", "user_path"]


@dataclass(frozen=True)
class DangerConfig:
    """Distance to danger ``d_A`` (DESIGN 4). ``mode`` is ``user_path`` by default (DESIGN 4 takes
    ``euclidean`` for the reproduction; measured in issue 18, ``user_path`` is as safe and progressive:
    docs/decisions.md, "d_A"). ``user_path_step`` is the arc-length resolution (m).

    People move: ``d_A`` and the no-plan guard take each person's (and walking group's) space where it
    will be over the next ``prediction_horizon`` s (constant velocity, the region it sweeps). ``None``
    is the chair's stopping horizon, ``max(v_max, -v_min) / a_brake`` plus one control period; 0 takes
    the spaces where they are now."""

    mode: DangerMode = "user_path"
    user_path_step: float = 0.05
    prediction_horizon: float | None = None

    def __post_init__(self) -> None:
        _choice(self, "mode", ("euclidean", "forward", "user_path"))
        _positive(self, "user_path_step")
        h = self.prediction_horizon
        if h is not None and (isinstance(h, bool) or not isinstance(h, int | float) or not 0.0 <= h <= 60.0):
            raise ConfigError(
                f"prediction_horizon must be null or 0-60 s, got {shown(self.prediction_horizon)}",
                "prediction_horizon",
            )


PriorKind = Literal["linear", "inverse", "learned"]
PRIORS: tuple[str, ...] = ("linear", "inverse", "learned")


@dataclass(frozen=True)
class IntentionConfig:
    """Short-term goal estimation (DESIGN 5).

    ``prior = "linear"`` is the paper's simulation prior ``max(0, 1 - d / prior_range)``; ``"inverse"``
    is eq. 6, ``1 / d``; ``"learned"`` takes ``P(X_i | X_t)`` from a goal model learned from the user's
    driving (a user profile, :mod:`wheelchair_assist.learning`), which the assistant must then be given.
    ``delta`` is the random goal's prior. A kept goal is abandoned when the
    joystick points more than ``reject_angle`` (rad) away from it; a random goal is drawn among
    ``goal_tries`` candidates so that it lies in free space, in a sector widened when blocked up to the
    half-angle ``sector_cap`` (rad) around the joystick direction and no further. A pre-set goal more
    than ``behind_angle`` (rad) from the joystick direction is no candidate: the stick drives the chair
    away from it (at pi/2 and beyond, following the stick makes the goal farther); while the user turns
    on the spot (the stick sideways, no speed asked: a deliberate direction) one more than
    ``reject_angle`` from it is none either (the abandon rule would drop it at once).
    """

    r_min: float = 1.5
    r_max: float = 3.5
    phi_r: float = 0.18
    prior: PriorKind = "linear"
    prior_range: float = 3.0
    delta: float = 0.05
    d_min: float = 0.5
    d_max: float = 3.0
    reject_angle: float = 1.0
    goal_tries: int = 16
    sector_cap: float = math.pi / 4
    behind_angle: float = math.pi / 2

    def __post_init__(self) -> None:
        _positive(self, "r_min", "r_max", "phi_r", "prior_range", "d_min", "d_max")
        _positive(self, "reject_angle", "sector_cap", "behind_angle")
        _positive_int(self, "goal_tries", at_most=10_000)
        if self.r_min >= self.r_max:
            raise ConfigError(f"r_min ({self.r_min}) must be < r_max ({self.r_max})", "r_min")
        if self.phi_r > math.pi:
            raise ConfigError(f"phi_r is a half-angle in rad, at most pi, got {self.phi_r}", "phi_r")
        if self.behind_angle > math.pi:
            raise ConfigError(f"behind_angle is an angle in rad, at most pi, got {self.behind_angle}", "behind_angle")
        if not self.phi_r <= self.sector_cap <= math.pi:
            raise ConfigError(
                f"sector_cap is a half-angle in rad, from phi_r ({self.phi_r}) to pi, got {self.sector_cap}",
                "sector_cap",
            )
        _choice(self, "prior", PRIORS)
        _unit_interval(self, "delta", open_low=True)
        if self.d_min >= self.d_max:
            raise ConfigError(f"d_min ({self.d_min}) must be < d_max ({self.d_max})", "d_min")


@dataclass(frozen=True)
class TrackingConfig:
    """Kanayama gains (DESIGN 7). ``k_theta = None`` means ``2 sqrt(k_y)`` (critical damping).

    ``reference = "progress"`` tracks the path at the chair's progress (the path time whose pose is nearest
    the chair within ``[t - progress_back, t + progress_ahead]`` s); ``"time"`` at the clock time.
    ``smoothing_s`` is the time constant (s) of a low-pass on the assistance's command (0: none).
    """

    k_x: float = 1.0
    k_y: float = 4.0
    k_theta: float | None = None
    reference: Literal["progress", "time"] = "progress"
    progress_back: float = 1.0
    progress_ahead: float = 2.0
    smoothing_s: float = 0.25

    def __post_init__(self) -> None:
        _positive(self, "k_x", "k_y")
        _non_negative(self, "progress_back", "progress_ahead", "smoothing_s")
        _choice(self, "reference", ("progress", "time"))
        if self.k_theta is not None:
            _positive(self, "k_theta")

    @property
    def gain_theta(self) -> float:
        return 2.0 * math.sqrt(self.k_y) if self.k_theta is None else float(self.k_theta)


Policy = Literal[
    "none",
    "uniform",
    "proposed",
    "confidence",
    "collision-monitor",
    "blend-timid",
    "blend-aggressive",
    "gate",
    "shared-dwa",
    "vfh-assist",
]
#: The sharing policies: the paper's (DESIGN 8) and the arbitration baselines of issue 17.
POLICIES: tuple[str, ...] = get_args(Policy)
#: The paper's policies and the confidence-scaled one (``reproduce``'s and the suite's first rows).
PAPER_POLICIES: tuple[str, ...] = ("none", "uniform", "proposed", "confidence")


def _ordered(obj: object, low: str, high: str) -> None:
    if _finite(obj, low) >= _finite(obj, high):
        raise ConfigError(f"{low} ({getattr(obj, low)}) must be < {high} ({getattr(obj, high)})", low)


@dataclass(frozen=True)
class CollisionMonitorConfig:
    """``collision-monitor``: Nav2's collision monitor's behaviour models on the chair's footprint
    (docs/decisions.md, "Arbitration baselines"). Distances in m beyond the footprint, times in s.

    A *stop zone* (the footprint grown by ``stop_margin`` all round) with ``min_points`` obstacle points
    in it (a wall or a person's body counts as that many) stops the chair; a *slowdown zone* (the
    footprint's bounding box grown by ``slowdown_ahead``, ``slowdown_side`` and ``slowdown_behind``)
    scales the whole command by ``slowdown_ratio``; the *approach* model scales it so that the time to
    the first collision along the command, simulated in steps of ``simulation_time_step``, is at least
    ``time_before_collision``. The most restrictive one applies."""

    stop_margin: float = 0.05
    slowdown_ahead: float = 0.9
    slowdown_side: float = 0.85
    slowdown_behind: float = 0.3
    slowdown_ratio: float = 0.5
    min_points: int = 4
    time_before_collision: float = 2.0
    simulation_time_step: float = 0.1
    approach: bool = True

    def __post_init__(self) -> None:
        _non_negative(self, "stop_margin", "slowdown_ahead", "slowdown_side", "slowdown_behind")
        _unit_interval(self, "slowdown_ratio")
        _positive(self, "time_before_collision", "simulation_time_step")
        _positive_int(self, "min_points", at_most=100_000)
        if self.simulation_time_step > self.time_before_collision:
            raise ConfigError(
                f"simulation_time_step ({self.simulation_time_step}) must be <= time_before_collision "
                f"({self.time_before_collision})",
                "simulation_time_step",
            )
        if not isinstance(self.approach, bool):
            raise ConfigError(f"approach must be true or false, got {shown(self.approach)}", "approach")


@dataclass(frozen=True)
class BlendConfig:
    """``blend-timid`` and ``blend-aggressive``: linear policy blending by confidence (Dragan and
    Srinivasa, IJRR 2013). The assistance's share of both velocities is ``alpha(P_g)``, 0 up to a low
    confidence, rising linearly to ``alpha_max`` at a high one: from ``timid_low`` to ``timid_high`` for the
    timid blend, from ``aggressive_low`` to ``aggressive_high`` for the aggressive one."""

    timid_low: float = 0.5
    timid_high: float = 1.0
    aggressive_low: float = 0.0
    aggressive_high: float = 0.5
    alpha_max: float = 1.0

    def __post_init__(self) -> None:
        for name in ("timid_low", "timid_high", "aggressive_low", "aggressive_high"):
            _unit_interval(self, name)
        _ordered(self, "timid_low", "timid_high")
        _ordered(self, "aggressive_low", "aggressive_high")
        _unit_interval(self, "alpha_max", open_low=True)
        if self.aggressive_low > self.timid_low or self.aggressive_high > self.timid_high:
            raise ConfigError(
                "the aggressive blend must not start or saturate later than the timid one "
                f"(aggressive {self.aggressive_low}-{self.aggressive_high}, timid {self.timid_low}-{self.timid_high})",
                "aggressive_low",
            )


@dataclass(frozen=True)
class GateConfig:
    """``gate``: predict-then-act (Javdani et al.'s blend baseline): the assistance takes ``alpha`` of
    both velocities when the short-term goal is the most likely one and leads the second by more than
    ``margin`` in probability, none otherwise."""

    margin: float = 0.4
    alpha: float = 1.0

    def __post_init__(self) -> None:
        _unit_interval(self, "margin", open_high=True)
        _unit_interval(self, "alpha", open_low=True)


@dataclass(frozen=True)
class DwaConfig:
    """``shared-dwa``: a dynamic window (Fox, Burgard and Thrun 1997) whose objective adds agreement with
    the user's command (a shared DWA of an open wheelchair stack; docs/decisions.md). The window holds the
    ``n_v x n_omega`` commands reachable from the last one within ``window_s`` s (``None``: the control
    period, the time before the next choice); each is held for
    ``horizon_s`` s, its arc sampled every ``sample_distance`` m at most. Admissible: the chair can stop
    (at ``a_brake``) before the first contact on its arc.
    The chosen command maximises ``w_goal (w_heading heading + w_velocity velocity) + w_cmd agreement +
    w_clearance clearance``, every term normalised to [0, 1] over the admissible commands; clearance is
    the free arc length, capped at ``clearance_cap`` m."""

    window_s: float | None = None
    horizon_s: float = 3.0
    sample_distance: float = 0.1
    n_v: int = 30
    n_omega: int = 30
    w_goal: float = 0.2
    w_cmd: float = 0.8
    w_heading: float = 0.7
    w_velocity: float = 0.3
    w_clearance: float = 0.1
    clearance_cap: float = 2.0

    def __post_init__(self) -> None:
        _positive(self, "horizon_s", "sample_distance", "clearance_cap")
        if self.window_s is not None:
            _positive(self, "window_s")
        _non_negative(self, "w_goal", "w_cmd", "w_heading", "w_velocity", "w_clearance")
        _positive_int(self, "n_v", "n_omega", at_most=201)
        if self.w_goal + self.w_cmd + self.w_clearance <= 0.0:
            raise ConfigError("at least one of w_goal, w_cmd and w_clearance must be > 0", "w_cmd")


@dataclass(frozen=True)
class VfhConfig:
    """``vfh-assist``: the user's direction corrected to the nearest free valley of a polar obstacle
    histogram (VFH+, Ulrich and Borenstein 1998), the speed reduced with the density ahead (VFH, Borenstein
    and Koren 1991). Each obstacle point within ``window_radius`` m has the magnitude ``a - b d^2`` (``a``
    = ``magnitude_a``, ``a - b window_radius^2 = 1``) and, enlarged by the footprint and
    ``safety_distance`` m, covers the sectors within ``asin((r + safety_distance) / d)`` of its bearing;
    a sector's density is the largest magnitude covering it (one scan: no certainty grid) and the sector
    is blocked above ``threshold``. Candidate directions (a narrow valley's centre; in a valley wider than
    ``wide_valley`` sectors, the sectors ``wide_valley / 2`` in from its edges, and the user's direction
    when inside) cost ``mu_target`` times their angle to the user's direction plus ``mu_heading`` times
    their angle to the chair's heading; sectors more than ``max_correction_deg`` from the user's direction
    are not candidates (the user asked for the other half-plane). The speed is scaled by
    ``1 - min(h, stop_density) / stop_density``, ``h`` the mean density of the sectors within
    ``ahead_deg`` degrees of the chosen direction."""

    window_radius: float = 1.6
    sectors: int = 72
    safety_distance: float = 0.1
    magnitude_a: float = 2.0
    threshold: float = 1.0
    wide_valley: int = 16
    mu_target: float = 5.0
    mu_heading: float = 2.0
    ahead_deg: float = 15.0
    stop_density: float = 2.0
    max_correction_deg: float = 90.0

    def __post_init__(self) -> None:
        for name in ("ahead_deg", "max_correction_deg"):
            if not 0.0 <= _finite(self, name) <= 180.0:
                raise ConfigError(f"{name} is a half-angle in degrees, 0-180, got {getattr(self, name)}", name)
        if _finite(self, "magnitude_a") < 1.0:
            raise ConfigError(
                f"magnitude_a must be >= 1 (the magnitude at the window's edge is 1), got {self.magnitude_a}",
                "magnitude_a",
            )
        _positive(self, "window_radius", "mu_target", "stop_density")
        _non_negative(self, "safety_distance", "mu_heading", "threshold")
        _positive_int(self, "wide_valley", "sectors", at_most=3600)
        if self.sectors < 8:
            raise ConfigError(f"sectors must be >= 8, got {self.sectors}", "sectors")


@dataclass(frozen=True)
class SharingConfig:
    """Control sharing (DESIGN 8): the policy and the danger interval ``[d_Amin, d_Amax]`` (m), and the
    parameters of the arbitration baselines (issue 17), one section each.

    ``yield_turn`` (rad/s): under the proposed and confidence policies, a user turning against the plan's
    turn by this much takes the steering back in proportion to how far the chair is from danger
    (:func:`~wheelchair_assist.sharing.yielded_alpha`; 0 turns it off, which is the paper's eq. 8)."""

    policy: Policy = "proposed"
    d_Amin: float = 0.5
    d_Amax: float = 3.0
    yield_turn: float = 0.1
    collision_monitor: CollisionMonitorConfig = field(default_factory=CollisionMonitorConfig)
    blend: BlendConfig = field(default_factory=BlendConfig)
    gate: GateConfig = field(default_factory=GateConfig)
    dwa: DwaConfig = field(default_factory=DwaConfig)
    vfh: VfhConfig = field(default_factory=VfhConfig)

    def __post_init__(self) -> None:
        _choice(self, "policy", POLICIES)
        _non_negative(self, "d_Amin", "yield_turn")
        _positive(self, "d_Amax")
        if self.d_Amin >= self.d_Amax:
            raise ConfigError(f"d_Amin ({self.d_Amin}) must be < d_Amax ({self.d_Amax})", "d_Amin")


@dataclass(frozen=True)
class PlannerConfig:
    """RiskRRT (DESIGN 6). Times in s, distances in m.

    Walking people's predicted position uncertainty grows at ``prediction_sigma_rate`` (m/s), standing
    people's at ``prediction_sigma_rate_standing``, up to ``prediction_sigma_max`` (m).
    ``node_budget`` nodes are grown per cycle; ``time_cap_s`` (optional) also stops a cycle by the wall
    clock, which makes results depend on the machine. ``batch`` samples are drawn and expanded together
    (1 gives the strictly sequential algorithm). ``social_weight`` scales the disturbance risk outside the
    social contours, and ``social_margin`` inflates the footprint for the social field (``obstacle_margin``
    for walls and laser points). At most
    ``keep_nodes`` nodes are kept from one cycle to the next (the shallowest ones), which bounds the cost
    of refreshing their risks. ``stop_at_goal`` ends a cycle as soon as a node within ``goal_tolerance``
    of the goal is grown. A goal-biased sample also grows a greedy chain of up to ``connect_steps`` nodes
    toward the goal (0: off). Plans use speeds in ``[v_min, v_max]`` (m/s, ``v_max`` also bounded by the
    chair's): 0.4 m/s, a cautious pace among people; the user may drive faster under the proposed sharing.
    """

    dt: float = 0.3
    depth: int = 50
    n_v: int = 3
    n_omega: int = 5
    w_risk: float = 2.0
    rotation_weight: float = 0.5
    w_time: float = 0.05
    w_smooth: float = 0.1
    switch_margin: float = 0.2
    window: float = 5.0
    goal_bias: float = 0.02
    connect_steps: int = 12
    node_budget: int = 500
    max_nodes: int = 20000
    keep_nodes: int = 2500
    time_cap_s: float | None = None
    batch: int = 48
    stop_at_goal: bool = False
    risk_max: float = 0.3
    goal_tolerance: float = 0.3
    off_path_tolerance: float = 0.3
    obstacle_sigma: float = 0.05
    obstacle_margin: float = 0.1
    person_radius: float = 0.25
    prediction_sigma0: float = 0.1
    prediction_sigma_rate: float = 0.2
    prediction_sigma_rate_standing: float = 0.02
    prediction_sigma_max: float = 0.8
    social_weight: float = 0.01
    social_margin: float = 0.15
    v_min: float = -0.1
    v_max: float = 0.4
    grid_resolution: float = 0.05
    grid_size: float = 12.0

    def __post_init__(self) -> None:
        _positive(
            self,
            "dt",
            "window",
            "goal_tolerance",
            "off_path_tolerance",
            "obstacle_sigma",
            "person_radius",
            "grid_resolution",
            "grid_size",
            "prediction_sigma_max",
            "v_max",
        )
        _non_negative(
            self,
            "w_risk",
            "rotation_weight",
            "w_time",
            "w_smooth",
            "switch_margin",
            "prediction_sigma0",
            "prediction_sigma_rate",
            "prediction_sigma_rate_standing",
            "social_weight",
            "social_margin",
            "obstacle_margin",
        )
        _positive_int(self, "n_v", "n_omega", at_most=101)
        _positive_int(self, "depth", "node_budget", "max_nodes", "keep_nodes", "batch", at_most=1_000_000)
        if isinstance(self.connect_steps, bool) or not isinstance(self.connect_steps, int) or self.connect_steps < 0:
            raise ConfigError(f"connect_steps must be a whole number >= 0, got {self.connect_steps!r}", "connect_steps")
        _unit_interval(self, "goal_bias")
        _unit_interval(self, "risk_max", open_low=True)
        if self.time_cap_s is not None:
            _positive(self, "time_cap_s")
        if _finite(self, "v_min") > 0.0:
            raise ConfigError(f"v_min must be <= 0, got {self.v_min}", "v_min")
        if (self.grid_size / self.grid_resolution) ** 2 > 1.0e8:
            raise ConfigError(
                f"grid_resolution ({self.grid_resolution:g} m) with grid_size ({self.grid_size:g} m) gives "
                f"{(self.grid_size / self.grid_resolution) ** 2:.3g} cells, at most 1e8",
                "grid_resolution",
            )
        if self.n_omega >= 2 and self.n_omega % 2 == 0:
            raise ConfigError(
                f"n_omega must be odd so that the control grid holds omega = 0, got {self.n_omega}", "n_omega"
            )


GuardPeople = Literal["bodies", "spaces"]


@dataclass(frozen=True)
class SafetyConfig:
    """Input timeouts (s) of DESIGN 11: older inputs (or stamped further ahead than that) bring the chair
    to a stop. At most ``max_people`` people, the nearest, are kept in a scene.

    A scan without a single return, after one with at least ``blind_points`` returns within
    ``blind_range`` (m) of the chair, is a blind laser (no near wall can vanish in one scan period): it
    stops the chair until a scan with returns arrives. Letting go of the stick acknowledges it: the
    chair may move again, at most at ``blind_crawl_speed`` (m/s), until a scan with returns arrives
    (``blind_points`` 0: no check).

    Without a plan the user steers and the speed is guarded: at most the speed from which the chair
    stops (at ``a_brake``) ``stop_margin`` (m) short of the first danger on the user's own path, passing
    nothing closer than ``clearance`` (m; the laser's noise, the scan's spacing) to the side. A plan
    made from inputs older than ``plan_max_age`` (s) is not tracked (a planner that fell behind). When
    the guard has held the chair for ``align_after`` s while the user pushes forward (a door frame, a
    dead end), the assistance turns the chair in place toward the free heading nearest the stick and, if
    the user's own path is still blocked, drives it there at a creep (``None``: never). The guards keep
    the chair off people's bodies where they will be (``guard_people = "bodies"``) or off their social
    spaces (``"spaces"``; ``d_A`` always takes the spaces)."""

    joystick_timeout: float = 0.5
    scan_timeout: float = 0.5
    pose_timeout: float = 0.5
    path_timeout: float = 1.0
    plan_max_age: float = 1.0
    max_people: int = 200
    blind_range: float = 2.0
    blind_points: int = 20
    blind_crawl_speed: float = 0.1
    stop_margin: float = 0.1
    clearance: float = 0.03
    align_after: float | None = 0.5
    guard_people: GuardPeople = "bodies"

    def __post_init__(self) -> None:
        _positive(
            self, "joystick_timeout", "scan_timeout", "pose_timeout", "path_timeout", "plan_max_age", "blind_range"
        )
        if not (
            isinstance(self.stop_margin, int | float) and math.isfinite(self.stop_margin) and self.stop_margin >= 0
        ):
            raise ConfigError(f"stop_margin must be >= 0 (m), got {shown(self.stop_margin)}", "stop_margin")
        _choice(self, "guard_people", ("bodies", "spaces"))
        clear = self.clearance
        if isinstance(clear, bool) or not (isinstance(clear, int | float) and math.isfinite(clear) and 0 <= clear <= 1):
            raise ConfigError(f"clearance must be 0-1 m, got {shown(self.clearance)}", "clearance")
        after = self.align_after
        if after is not None and (isinstance(after, bool) or not isinstance(after, int | float) or not after >= 0.0):
            raise ConfigError(f"align_after must be null or >= 0 (s), got {shown(after)}", "align_after")
        crawl = self.blind_crawl_speed
        if isinstance(crawl, bool) or not (isinstance(crawl, int | float) and math.isfinite(crawl) and crawl >= 0):
            raise ConfigError(
                f"blind_crawl_speed must be >= 0 (m/s), got {shown(self.blind_crawl_speed)}", "blind_crawl_speed"
            )
        _positive_int(self, "max_people", at_most=100_000)
        if isinstance(self.blind_points, bool) or not isinstance(self.blind_points, int) or self.blind_points < 0:
            raise ConfigError(
                f"blind_points must be a whole number >= 0, got {shown(self.blind_points)}", "blind_points"
            )


@dataclass(frozen=True)
class AssistantConfig:
    """Everything the :class:`~wheelchair_assist.assistant.Assistant` needs; rates in Hz."""

    chair: ChairConfig = field(default_factory=ChairConfig)
    joystick: JoystickConfig = field(default_factory=JoystickConfig)
    social: SocialConfig = field(default_factory=SocialConfig)
    danger: DangerConfig = field(default_factory=DangerConfig)
    intention: IntentionConfig = field(default_factory=IntentionConfig)
    tracking: TrackingConfig = field(default_factory=TrackingConfig)
    sharing: SharingConfig = field(default_factory=SharingConfig)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    safety: SafetyConfig = field(default_factory=SafetyConfig)
    control_rate_hz: float = 20.0
    planner_rate_hz: float = 5.0

    def __post_init__(self) -> None:
        _positive(self, "control_rate_hz", "planner_rate_hz")
        if self.planner_rate_hz > self.control_rate_hz:
            raise ConfigError(
                f"planner_rate_hz ({self.planner_rate_hz}) must not exceed control_rate_hz ({self.control_rate_hz})",
                "planner_rate_hz",
            )

    def with_policy(self, policy: str) -> AssistantConfig:
        """A copy with another sharing policy."""
        return dataclasses.replace(self, sharing=dataclasses.replace(self.sharing, policy=policy))  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------------
# loading


def _type_name(tp: Any) -> str:
    origin = get_origin(tp)
    if origin is Literal:
        return " | ".join(repr(a) for a in get_args(tp))
    if origin in (typing.Union, types.UnionType):
        return " or ".join(_type_name(a) for a in get_args(tp))
    if origin is tuple:
        return "a list"
    if tp is type(None):
        return "null"
    return getattr(tp, "__name__", str(tp))


def _convert(value: Any, tp: Any, key: str) -> Any:
    """Convert a YAML value to the annotated type ``tp`` or raise a ConfigError naming ``key``."""
    origin = get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = get_args(tp)
        if value is None and type(None) in args:
            return None
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(value, arg, key)
            except ConfigError as exc:
                errors.append(exc)
        raise ConfigError(f"expected {_type_name(tp)}, got {shown(value)}", key)
    if origin is Literal:
        allowed = get_args(tp)
        if value not in allowed:
            hint = difflib.get_close_matches(
                value if isinstance(value, str) else shown(value), [str(a) for a in allowed], n=1
            )
            extra = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise ConfigError(f"expected one of {', '.join(map(repr, allowed))}, got {shown(value)}{extra}", key)
        return value
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ConfigError(f"expected a list, got {shown(value)}", key)
        args = get_args(tp)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], f"{key}[{i}]") for i, v in enumerate(value))
        if len(args) != len(value):
            raise ConfigError(f"expected a list of {len(args)} values, got {len(value)}", key)
        return tuple(_convert(v, a, f"{key}[{i}]") for i, (v, a) in enumerate(zip(value, args, strict=True)))
    if dataclasses.is_dataclass(tp) and isinstance(tp, type):
        if value is None:
            value = {}
        return _from_mapping(tp, value, key)
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(f"expected a number, got {shown(value)}", key)
        return float(value)
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer():
                return int(value)
            raise ConfigError(f"expected a whole number, got {shown(value)}", key)
        return value
    if tp is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"expected true or false, got {shown(value)}", key)
        return value
    if tp is str:
        if not isinstance(value, str):
            raise ConfigError(f"expected a string, got {shown(value)}", key)
        return value
    if tp is Any:
        return value
    raise ConfigError(f"cannot read a value of type {_type_name(tp)}", key)


def unknown_key_error(key: str, allowed: list[str], where: str) -> ConfigError:
    """The error for an unknown key, with the closest allowed key as a suggestion."""
    hint = difflib.get_close_matches(key, allowed, n=1, cutoff=0.5)
    extra = f" (did you mean {hint[0]!r}?)" if hint else f" (allowed: {', '.join(sorted(allowed))})"
    full = f"{where}.{key}" if where else key
    return ConfigError(f"unknown key {full!r}{extra}", full)


def _from_mapping(cls: type[T], data: Any, where: str) -> T:
    if not isinstance(data, Mapping):
        raise ConfigError(f"expected a mapping of keys to values, got {type(data).__name__}", where)
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}  # type: ignore[arg-type]
    kwargs: dict[str, Any] = {}
    for key, value in data.items():
        if not isinstance(key, str) or key not in fields:
            raise unknown_key_error(key if isinstance(key, str) else shown(key), list(fields), where)
        kwargs[key] = _convert(value, hints[key], f"{where}.{key}" if where else key)
    try:
        return cls(**kwargs)
    except ConfigError as exc:
        full = f"{where}.{exc.key}" if where and exc.key else (exc.key or where)
        msg = exc.detail
        if exc.key and where and msg.startswith(exc.key):
            msg = full + msg[len(exc.key) :]
        raise ConfigError(msg, full) from None


def from_mapping(cls: type[T], data: Any, *, source: str = "") -> T:
    """Build the config dataclass ``cls`` from a mapping, checking keys, types and values.

    Errors are :class:`ConfigError` whose message starts with ``source`` (a file name) and names the key.
    """
    try:
        return _from_mapping(cls, data, "")
    except ConfigError as exc:
        detail = exc.detail
        if exc.key and exc.key not in detail:
            detail = f"{exc.key}: {detail}"  # a type error says what it expected, not where
        if source:
            raise ConfigError(f"{source}: {detail}", exc.key) from None
        raise ConfigError(detail, exc.key) from None


def read_yaml(path: str | Path) -> Any:
    """Read a YAML file with ``yaml.safe_load``; errors name the file (and line when YAML knows it)."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{p}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"{p}: cannot read: {exc}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"{p}: not valid YAML{where}: {problem}") from None
    except RecursionError:
        raise ConfigError(f"{p}: YAML nested too deeply") from None


def load_config(path: str | Path, cls: type[T] = AssistantConfig) -> T:  # type: ignore[assignment]
    """Load a YAML file into the config dataclass ``cls`` (default :class:`AssistantConfig`).

    An empty file gives the defaults.
    """
    data = read_yaml(path)
    return from_mapping(cls, {} if data is None else data, source=str(path))


def to_mapping(cfg: Any) -> Any:
    """A config dataclass as plain dicts, lists and scalars (the inverse of :func:`from_mapping`)."""
    if dataclasses.is_dataclass(cfg) and not isinstance(cfg, type):
        return {f.name: to_mapping(getattr(cfg, f.name)) for f in dataclasses.fields(cfg)}
    if isinstance(cfg, tuple | list):
        return [to_mapping(v) for v in cfg]
    return cfg


__all__ = [
    "PAPER_POLICIES",
    "POLICIES",
    "PRIORS",
    "AssistantConfig",
    "BlendConfig",
    "ChairConfig",
    "CollisionMonitorConfig",
    "ConfigError",
    "DangerConfig",
    "DwaConfig",
    "GateConfig",
    "IntentionConfig",
    "JoystickConfig",
    "PlannerConfig",
    "SafetyConfig",
    "SharingConfig",
    "SocialConfig",
    "TrackingConfig",
    "VfhConfig",
    "from_mapping",
    "load_config",
    "read_yaml",
    "shown",
    "to_mapping",
    "unknown_key_error",
]
