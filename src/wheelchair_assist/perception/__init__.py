"""Perception from one 2D laser: scans, legs, people tracks, groups, scan matching and maps.

- :class:`LaserScan`: the valid beams of a scan (invalid ranges dropped and counted);
- :class:`LegDetector`: clusters, features (each scan's geometry and, for a model that takes them,
  each cluster's motion in the world from the laser's recent scans: :mod:`.motion`), a leg classifier
  (the shipped tree model, the one with motion features, or :class:`HandTunedRule`) and legs paired
  into people;
- :class:`PeopleTracker`: constant-velocity Kalman tracks with global nearest-neighbour assignment;
- :func:`detect_groups` / :class:`GroupDetector`: walking groups and F-formations;
- :func:`match_scans`: point-to-line ICP; :func:`build_grid`: a coarse occupancy grid;
- :class:`MapLocalizer`: odometry corrected by scan-to-map ICP (``LocalizerConfig``);
- :class:`PeoplePerception`: all of it per scan, giving the social model's scene.
"""

from .classifier import (
    CombinedClassifier,
    HandTunedRule,
    LegClassifier,
    TreeEnsemble,
    combined_classifier,
    default_classifier,
    geometry_classifier,
    load_classifier,
    motion_classifier,
)
from .config import (
    GridConfig,
    GroupConfig,
    IcpConfig,
    LegDetectorConfig,
    PerceptionConfig,
    SegmentationConfig,
    TrackerConfig,
)
from .features import FEATURE_NAMES, Clusters, segment_scan
from .groups import GroupDetector, detect_groups
from .icp import MatchResult, Reference, match_scans
from .legs import Detections, LegDetector, pair_legs
from .localization import Localization, LocalizerConfig, MapLocalizer
from .mapping import OccupancyGrid, build_grid, map_reference, match_to_map
from .pipeline import PeoplePerception
from .scan import LaserScan
from .tracking import PeopleTracker, Track

__all__ = [
    "FEATURE_NAMES",
    "Clusters",
    "CombinedClassifier",
    "Detections",
    "GridConfig",
    "GroupConfig",
    "GroupDetector",
    "HandTunedRule",
    "IcpConfig",
    "LaserScan",
    "LegClassifier",
    "LegDetector",
    "LegDetectorConfig",
    "Localization",
    "LocalizerConfig",
    "MapLocalizer",
    "MatchResult",
    "OccupancyGrid",
    "PeoplePerception",
    "PeopleTracker",
    "PerceptionConfig",
    "Reference",
    "SegmentationConfig",
    "Track",
    "TrackerConfig",
    "TreeEnsemble",
    "build_grid",
    "combined_classifier",
    "default_classifier",
    "detect_groups",
    "geometry_classifier",
    "load_classifier",
    "map_reference",
    "match_scans",
    "match_to_map",
    "motion_classifier",
    "pair_legs",
    "segment_scan",
]
