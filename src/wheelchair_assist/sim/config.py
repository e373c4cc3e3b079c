"""Parameters of the simulator as frozen dataclasses validated in ``__post_init__`` (SI units).

They are read from a scenario file's ``laser``, ``social_force``, ``user`` and ``sim`` sections with
:func:`wheelchair_assist.config.from_mapping`, so a wrong value names the file and the key.
"""

from __future__ import annotations

import difflib
import math
from dataclasses import dataclass

from ..config import ConfigError
from ..control import IMPAIRMENTS

#: Longest trial (s): about 116 days of simulated time (the benchmarks run "endless" trials of 1e6 s).
MAX_TIMEOUT = 1.0e7


def _check_positive(obj: object, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) or value <= 0:
            raise ConfigError(f"{name} must be a finite number > 0, got {value!r}", name)


def _check_non_negative(obj: object, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) or value < 0:
            raise ConfigError(f"{name} must be a finite number >= 0, got {value!r}", name)


def _check_range(obj: object, name: str, *, low: float = 0.0) -> None:
    lo, hi = getattr(obj, name)
    if not (math.isfinite(lo) and math.isfinite(hi) and low <= lo <= hi):
        raise ConfigError(f"{name} must be [low, high] with {low} <= low <= high, got {[lo, hi]!r}", name)


@dataclass(frozen=True)
class LaserConfig:
    """A 2D laser; defaults of a Hokuyo URG-04LX (240 degrees, 683 beams, 5.6 m, 10 Hz).

    ``noise_sigma`` (m) is Gaussian range noise, ``dropout`` the probability that a beam returns nothing
    (``inf``). People are seen as two legs: discs of ``leg_radius`` whose centres are ``leg_spacing``
    apart across the person's heading. ``mount`` is the sensor's pose in the chair frame.
    """

    fov_deg: float = 240.0
    beams: int = 683
    max_range: float = 5.6
    min_range: float = 0.02
    rate_hz: float = 10.0
    noise_sigma: float = 0.01
    dropout: float = 0.005
    leg_radius: float = 0.06
    leg_spacing: float = 0.22
    mount: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        _check_positive(self, "fov_deg", "max_range", "min_range", "rate_hz", "leg_radius", "leg_spacing")
        _check_non_negative(self, "noise_sigma")
        if isinstance(self.beams, bool) or not isinstance(self.beams, int) or not 2 <= self.beams <= 100_000:
            raise ConfigError(f"beams must be a whole number in [2, 100000], got {self.beams!r}", "beams")
        if self.fov_deg > 360.0:
            raise ConfigError(f"fov_deg must be at most 360, got {self.fov_deg}", "fov_deg")
        if self.min_range >= self.max_range:
            raise ConfigError(f"min_range ({self.min_range}) must be < max_range ({self.max_range})", "min_range")
        if not 0.0 <= self.dropout < 1.0:
            raise ConfigError(f"dropout must be in [0, 1), got {self.dropout}", "dropout")


@dataclass(frozen=True)
class SocialForceConfig:
    """The social-force model of the simulated people (Helbing and Molnar 1995, circular form).

    Accelerations in m/s^2 (unit mass): a person is driven toward its target at its desired speed with
    relaxation time ``tau`` (s), pushed by others with ``a_people exp((r_i + r_j - d) / b_people)``
    weighted by the anisotropy ``lambda_ + (1 - lambda_) (1 + cos phi) / 2`` (what lies ahead counts
    more), by the chair with ``a_chair``/``b_chair``, and by wall segments within ``wall_cutoff`` m with
    ``a_wall exp((r_i - d) / b_wall)``. Members of a walking group are pulled toward their centroid with
    ``group_cohesion`` (1/s^2) once farther than ``(n - 1) / 2 * group_spacing`` m from it.
    """

    tau: float = 0.5
    person_radius: float = 0.25
    a_people: float = 2.0
    b_people: float = 0.5
    lambda_: float = 0.35
    people_cutoff: float = 4.0
    a_chair: float = 3.0
    b_chair: float = 0.8
    a_wall: float = 4.0
    b_wall: float = 0.15
    wall_cutoff: float = 1.5
    group_cohesion: float = 1.5
    group_spacing: float = 1.0
    max_speed_factor: float = 1.3
    waypoint_radius: float = 0.5
    arrival_radius: float = 0.6
    standing_speed: float = 0.5
    cell_size: float = 1.0

    def __post_init__(self) -> None:
        _check_positive(
            self,
            "tau",
            "person_radius",
            "b_people",
            "people_cutoff",
            "b_chair",
            "b_wall",
            "wall_cutoff",
            "group_spacing",
            "max_speed_factor",
            "waypoint_radius",
            "arrival_radius",
            "standing_speed",
            "cell_size",
        )
        _check_non_negative(self, "a_people", "a_chair", "a_wall", "group_cohesion")
        if not 0.0 <= self.lambda_ <= 1.0:
            raise ConfigError(f"lambda_ must be in [0, 1], got {self.lambda_}", "lambda_")


@dataclass(frozen=True)
class UserConfig:
    """The simulated driver (DESIGN 9): pure pursuit along the route, unaware of social spaces.

    Each trial draws its cruise ``speed`` (m/s), ``lookahead`` (m) and reaction ``noise`` (rad/s, the
    standard deviation of an AR(1) disturbance of the intended omega with time constant ``noise_tau`` s)
    uniformly from the given ``[low, high]`` ranges. ``impairment`` names a joystick filter
    (``right-weak``, ``left-weak``, ``tremor``, ``lag``, ``oversteer``, ``understeer``, ``none``, or several
    joined with ``+``);
    ``omega_th`` (rad/s) is the weak signal's threshold (DESIGN 9: -0.1 in the paper's simulation; its
    sign is flipped for ``left-weak``). Turns sharper than ``turn_in_place_deg`` are made on the spot at
    ``turn_rate`` rad/s; the speed falls with ``cos`` of the heading error, never below
    ``min_speed_fraction`` of the cruise speed, and within ``slow_down_distance`` m of the route's end.
    """

    impairment: str = "right-weak"
    omega_th: float = -0.1
    speed: tuple[float, float] = (0.5, 0.7)
    lookahead: tuple[float, float] = (0.9, 1.1)
    noise: tuple[float, float] = (0.0, 0.05)
    noise_tau: float = 0.5
    turn_in_place_deg: float = 100.0
    turn_rate: float = 0.6
    min_speed_fraction: float = 0.25
    slow_down_distance: float = 1.0

    def __post_init__(self) -> None:
        if not isinstance(self.impairment, str) or not self.impairment.strip():
            raise ConfigError(f"impairment must be a name, got {self.impairment!r}", "impairment")
        for name in (n.strip() for n in self.impairment.split("+") if n.strip()):
            if name not in IMPAIRMENTS:
                hint = difflib.get_close_matches(name, list(IMPAIRMENTS), n=1)
                extra = f" (did you mean {hint[0]!r}?)" if hint else ""
                raise ConfigError(
                    f"impairment {name!r} is unknown{extra}; known: {', '.join(IMPAIRMENTS)} (joined with +)",
                    "impairment",
                )
        if not math.isfinite(self.omega_th):
            raise ConfigError(f"omega_th must be finite, got {self.omega_th}", "omega_th")
        _check_range(self, "speed")
        _check_range(self, "noise")
        _check_range(self, "lookahead")
        if self.speed[1] <= 0.0:
            raise ConfigError("speed must allow moving: high > 0", "speed")
        if self.lookahead[0] <= 0.0:
            raise ConfigError("lookahead must be > 0 m", "lookahead")
        _check_positive(self, "noise_tau", "turn_in_place_deg", "turn_rate", "min_speed_fraction", "slow_down_distance")
        if self.min_speed_fraction > 1.0:
            raise ConfigError(f"min_speed_fraction must be <= 1, got {self.min_speed_fraction}", "min_speed_fraction")


@dataclass(frozen=True)
class SimConfig:
    """The episode: ``timeout`` (s), contact and encroachment hysteresis (m), what the assistant sees.

    A contact (collision) starts when the footprint touches a wall or a person's body and ends once the
    gap exceeds ``contact_release``; an encroachment likewise with ``encroachment_release``. With
    ``end_on_collision`` the first collision ends the trial. The assistant is told of the people within
    ``perception_range`` m in line of sight; ``give_map`` also hands it the walls as map segments (by
    default it sees only the laser). ``moving_threshold`` (m/s) defines "not moving".
    """

    timeout: float = 90.0
    end_on_collision: bool = False
    contact_release: float = 0.05
    encroachment_release: float = 0.05
    perception_range: float = 5.6
    give_map: bool = False
    moving_threshold: float = 0.02

    def __post_init__(self) -> None:
        _check_positive(self, "timeout", "contact_release", "encroachment_release", "perception_range")
        if self.timeout > MAX_TIMEOUT:
            raise ConfigError(f"timeout must be at most {MAX_TIMEOUT:g} s, got {self.timeout!r}", "timeout")
        _check_non_negative(self, "moving_threshold")


__all__ = ["LaserConfig", "SimConfig", "SocialForceConfig", "UserConfig"]
