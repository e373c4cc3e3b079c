"""The perception parameters as frozen dataclasses, checked in ``__post_init__`` (SI units).

:class:`PerceptionConfig` gathers them; load a YAML file into it with
``wheelchair_assist.config.load_config(path, PerceptionConfig)`` (unknown keys get a "did you mean").
The defaults fit the recorded data of ``../shared/data`` and are discussed in ``docs/decisions.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..config import ConfigError


def _num(obj: object, name: str) -> float:
    v = getattr(obj, name)
    if isinstance(v, bool) or not isinstance(v, int | float) or math.isnan(v):
        raise ConfigError(f"{name} must be a number, got {v!r}", name)
    return float(v)


def _pos(obj: object, *names: str, allow_inf: bool = False) -> None:
    for n in names:
        v = _num(obj, n)
        if not v > 0.0 or (math.isinf(v) and not allow_inf):
            raise ConfigError(f"{n} must be > 0{'' if allow_inf else ' and finite'}, got {getattr(obj, n)!r}", n)


def _nonneg(obj: object, *names: str) -> None:
    for n in names:
        v = _num(obj, n)
        if not (v >= 0.0 and math.isfinite(v)):
            raise ConfigError(f"{n} must be >= 0 and finite, got {getattr(obj, n)!r}", n)


def _unit(obj: object, *names: str) -> None:
    for n in names:
        v = _num(obj, n)
        if not 0.0 <= v <= 1.0:
            raise ConfigError(f"{n} must be in [0, 1], got {v!r}", n)


def _count(obj: object, *names: str, low: int = 1) -> None:
    for n in names:
        v = getattr(obj, n)
        if isinstance(v, bool) or not isinstance(v, int) or v < low:
            raise ConfigError(f"{n} must be a whole number >= {low}, got {v!r}", n)


@dataclass(frozen=True)
class SegmentationConfig:
    """Splitting a scan into clusters of points closer than ``split_distance`` (m); clusters with
    fewer than ``min_points`` points are dropped. More than ``max_missing_beams`` beams without a
    return beside a cluster leave open space there (``None``: the next return is its neighbour,
    see :func:`~.features.cluster_features`); with ``"runs"`` they also start a new cluster.
    ``method``: ``"euclidean"`` (the connected components of the points closer than
    ``split_distance``, leg_tracker's clusters) or ``"runs"`` (consecutive beams only); ``None``:
    the leg classifier's own (a trained model stores the one it was trained with; ``"runs"`` for one
    that does not), see :mod:`~.features`."""

    split_distance: float = 0.13
    min_points: int = 3
    max_distance: float = 10.0
    max_missing_beams: int | None = 2
    method: str | None = None

    def __post_init__(self) -> None:
        if self.method not in (None, "euclidean", "runs"):
            raise ConfigError(f"method must be euclidean or runs, got {self.method!r}", "method")
        _pos(self, "split_distance", "max_distance")
        _count(self, "min_points", low=3)
        if self.max_missing_beams is not None:
            _count(self, "max_missing_beams", low=0)


@dataclass(frozen=True)
class MotionConfig:
    """The displacement features (:mod:`~.motion`): for each lag of ``lags`` (s), the earlier scan
    of the same laser whose age is nearest to it, used when within ``lag_tolerance`` times the lag
    of it; a gap of more than ``max_gap`` s between two scans starts the history again. ``ego_motion``:
    how the sensor's motion between scans is known in :class:`~.pipeline.PeoplePerception`:
    ``"scan_matching"`` (ICP of each scan against the one before; needs nothing else) or
    ``"pose"`` (the chair pose given with each scan, from odometry or localisation)."""

    lags: tuple[float, ...] = (0.133, 0.267, 0.4)
    lag_tolerance: float = 0.5
    max_gap: float = 0.6
    ego_motion: str = "scan_matching"

    def __post_init__(self) -> None:
        if not self.lags or not all(
            isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v) and v > 0 for v in self.lags
        ):
            raise ConfigError(f"lags must list one or more times > 0 s, got {self.lags!r}", "lags")
        _pos(self, "max_gap")
        _unit(self, "lag_tolerance")
        if self.ego_motion not in ("scan_matching", "pose"):
            raise ConfigError(f"ego_motion must be scan_matching or pose, got {self.ego_motion!r}", "ego_motion")


@dataclass(frozen=True)
class LegDetectorConfig:
    """Classifying clusters as legs and pairing legs into people.

    ``leg_threshold``: minimum leg probability of a cluster to be a leg (a leg the tracker may use).
    ``pair_distance`` (m): two legs closer than this may be one person; they are one when their mean
    probability reaches ``person_threshold`` (else they stay legs). A lone leg is a person only when
    its probability reaches ``single_leg_threshold`` (the other leg is hidden). ``None`` takes the
    classifier's own value (the trained model stores those chosen by cross-validation, see
    ``train_legs``; the hand-tuned rule has 0.5, 0.5 and 0.8); a person threshold below the leg
    threshold acts as the leg threshold.
    ``motion``: the displacement features, used when the classifier names them (:mod:`~.motion`).
    """

    segmentation: SegmentationConfig = field(default_factory=SegmentationConfig)
    motion: MotionConfig = field(default_factory=MotionConfig)
    leg_threshold: float | None = None
    pair_distance: float = 0.55
    person_threshold: float | None = None
    single_leg_threshold: float | None = None

    def __post_init__(self) -> None:
        for name in ("leg_threshold", "person_threshold", "single_leg_threshold"):
            if getattr(self, name) is not None:
                _unit(self, name)
        _pos(self, "pair_distance")


@dataclass(frozen=True)
class TrackerConfig:
    """The people tracker: constant-velocity Kalman filter and global nearest-neighbour assignment.

    ``accel_noise`` (m/s^2): white-acceleration process noise; ``meas_noise`` (m): detection noise
    (standard deviation); ``gate`` (m): largest distance from a track's predicted position to a
    detection it may take; ``confirm_hits`` updates confirm a track; a tentative track dies after
    ``tentative_timeout`` s without update and a confirmed one after ``confirmed_timeout`` s.
    ``birth_confidence``: the least confidence of a detection that starts a track; a track is
    confirmed once it also has a confidence (the average of its detections' with weight
    ``confidence_weight`` for the newest) of ``confirm_confidence`` or more. Two tracks closer
    than ``merge_distance`` (m) are one person: the one with fewer updates is dropped. The heading is
    known once the speed reaches ``heading_speed`` (m/s), and is kept ``heading_hold`` s after the
    person stops (then it is unknown again). ``max_speed`` (m/s) caps the estimated velocity.
    A standing person's heading comes from the line between their legs (see
    :mod:`~wheelchair_assist.perception.tracking`): legs at least ``leg_axis_min_separation`` m apart,
    averaged with weight ``leg_axis_weight`` per update, used once the average's length reaches
    ``leg_axis_consistency`` (1: every line the same). A track unseen in a scan whose speed is below
    ``heading_speed`` (a standing person, its velocity the measurement noise's) coasts with its velocity
    decaying with time constant ``coast_decay`` s (``inf``: constant velocity, the filter's own
    prediction): a standing person the detector misses for a while stays where they stood.
    """

    accel_noise: float = 2.0
    meas_noise: float = 0.08
    init_speed_sigma: float = 1.0
    gate: float = 0.6
    confirm_hits: int = 3
    tentative_timeout: float = 0.4
    confirmed_timeout: float = 3.0
    birth_confidence: float = 0.5
    confirm_confidence: float = 0.8
    confidence_weight: float = 0.3
    merge_distance: float = 0.3
    heading_speed: float = 0.3
    heading_hold: float = 3.0
    max_speed: float = 3.0
    leg_axis_min_separation: float = 0.1
    leg_axis_weight: float = 0.3
    leg_axis_consistency: float = 0.6
    coast_decay: float = 0.3

    def __post_init__(self) -> None:
        _pos(self, "accel_noise", "meas_noise", "init_speed_sigma", "gate", "tentative_timeout", "max_speed")
        _nonneg(self, "leg_axis_min_separation")
        _unit(self, "leg_axis_weight", "leg_axis_consistency")
        _pos(self, "confirmed_timeout", "heading_hold", "coast_decay", allow_inf=True)
        _nonneg(self, "heading_speed", "merge_distance")
        _unit(self, "birth_confidence", "confirm_confidence", "confidence_weight")
        _count(self, "confirm_hits")


@dataclass(frozen=True)
class GroupConfig:
    """Groups from tracked people (F-formation style), see :mod:`wheelchair_assist.perception.groups`.

    Two moving people (speed >= ``walking_speed`` m/s) walk together when closer than
    ``walking_distance`` m, with speeds differing by less than ``speed_ratio`` (relative) and headings
    by less than ``heading_tolerance`` rad. Two standing people with known headings form an
    F-formation when closer than ``standing_distance`` m and their transactional points (``stride`` m
    ahead of each) are closer than ``ospace_distance`` m; with an unknown heading, proximity within
    ``unknown_heading_distance`` m is enough. ``memory`` (s) smooths pairs over time: a pair is
    reported while its affinity, an exponential average with this time constant, stays >= 0.5.
    """

    walking_speed: float = 0.3
    walking_distance: float = 2.0
    speed_ratio: float = 0.3
    heading_tolerance: float = 0.5
    standing_distance: float = 2.0
    stride: float = 0.6
    ospace_distance: float = 0.8
    unknown_heading_distance: float = 1.0
    memory: float = 0.0

    def __post_init__(self) -> None:
        _pos(self, "walking_speed", "walking_distance", "speed_ratio", "heading_tolerance", "standing_distance")
        _pos(self, "stride", "ospace_distance", "unknown_heading_distance")
        _nonneg(self, "memory")


@dataclass(frozen=True)
class IcpConfig:
    """Point-to-line ICP (Censi 2008 style), see :mod:`wheelchair_assist.perception.icp`.

    ``max_correspondence`` (m): correspondences farther than this are never used; the working
    threshold shrinks from it to ``min_correspondence`` as the match converges. ``trim`` keeps that
    fraction of the best correspondences each iteration. ``line_max_gap`` (m): two consecutive
    reference points farther apart do not form a line. Before iterating, the guess's heading is
    moved by the offset of ``heading_search_deg`` that puts the most points within ``search_radius``
    (m) of a reference point (a cheap widening of the basin of convergence). Convergence: a step smaller than
    ``eps_translation`` (m) and ``eps_rotation`` (rad), or ``max_iterations``. The match is flagged
    as failed when fewer than ``min_inlier_ratio`` of the points end as inliers or the inliers' RMS
    residual exceeds ``max_rms`` (m). Cost: the matched points are every ``subsample``-th, then one
    per ``voxel`` m square (0: all); the first ``tree_iterations`` iterations find correspondences
    with the reference's kd-tree, the later ones (for a reference in scan order) among the
    ``local_window`` scan neighbours either side of the previous correspondence. ``line``: the
    residual is the distance to the line through the correspondence and its closer scan neighbour
    (``"closer"``, Censi's) or along the correspondence's own normal, across the chord of its two
    neighbours (``"normal"``, the default: as accurate on the shared logs and cheaper).
    """

    max_correspondence: float = 0.7
    min_correspondence: float = 0.15
    trim: float = 1.0
    line_max_gap: float = 0.5
    max_iterations: int = 40
    eps_translation: float = 4e-3
    eps_rotation: float = 4e-4
    min_inlier_ratio: float = 0.3
    max_rms: float = 0.1
    subsample: int = 1
    heading_search_deg: tuple[float, ...] = (-6.0, -4.0, -2.0, 0.0, 2.0, 4.0, 6.0)
    search_radius: float = 0.15
    voxel: float = 0.1
    tree_iterations: int = 2
    local_window: int = 4
    line: str = "normal"

    def __post_init__(self) -> None:
        _pos(self, "max_correspondence", "min_correspondence", "line_max_gap", "eps_translation", "eps_rotation")
        _pos(self, "max_rms", "search_radius")
        if not self.heading_search_deg or not all(
            isinstance(a, int | float) and math.isfinite(a) and abs(a) <= 180.0 for a in self.heading_search_deg
        ):
            raise ConfigError(
                f"heading_search_deg must list one or more angles in [-180, 180], got {self.heading_search_deg!r}",
                "heading_search_deg",
            )
        _unit(self, "trim", "min_inlier_ratio")
        if self.trim <= 0.0:
            raise ConfigError(f"trim must be in (0, 1], got {self.trim!r}", "trim")
        _count(self, "max_iterations", "subsample", "tree_iterations", "local_window")
        if self.line not in ("closer", "normal"):
            raise ConfigError(f"line must be closer or normal, got {self.line!r}", "line")
        _nonneg(self, "voxel")
        if self.min_correspondence > self.max_correspondence:
            raise ConfigError(
                f"min_correspondence ({self.min_correspondence}) must not exceed max_correspondence "
                f"({self.max_correspondence})",
                "min_correspondence",
            )


@dataclass(frozen=True)
class GridConfig:
    """Occupancy grid: cell ``resolution`` (m), log-odds added per hit / pass, clamped to ``clamp``;
    a cell is occupied at probability >= ``occupied_threshold``."""

    resolution: float = 0.05
    log_odds_hit: float = 0.9
    log_odds_miss: float = 0.4
    clamp: float = 5.0
    occupied_threshold: float = 0.65

    def __post_init__(self) -> None:
        _pos(self, "resolution", "log_odds_hit", "log_odds_miss", "clamp")
        _unit(self, "occupied_threshold")


@dataclass(frozen=True)
class PerceptionConfig:
    """Everything perception needs."""

    legs: LegDetectorConfig = field(default_factory=LegDetectorConfig)
    tracker: TrackerConfig = field(default_factory=TrackerConfig)
    groups: GroupConfig = field(default_factory=GroupConfig)
    icp: IcpConfig = field(default_factory=IcpConfig)
    grid: GridConfig = field(default_factory=GridConfig)


__all__ = [
    "GridConfig",
    "GroupConfig",
    "IcpConfig",
    "LegDetectorConfig",
    "MotionConfig",
    "PerceptionConfig",
    "SegmentationConfig",
    "TrackerConfig",
]
