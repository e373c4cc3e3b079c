"""Learning the user's habits (issue 9; the paper's "gateway to learning", V-A and V-B 4).

- **Frequent goals** (:mod:`.places`): stops found in driving logs (:mod:`.logs`: simulated,
  interactive or ROS recordings), clustered with DBSCAN into the places the user keeps driving to,
  with how often and from where; one-off stops are ignored.
- **A learned goal prior** ``P(X_i | X_t)`` (:mod:`.irl`, :mod:`.prior`): maximum-entropy inverse
  reinforcement learning (Ziebart et al. 2008) of the user's path costs on a grid of the map
  (:mod:`.grid`), giving for each goal a probability from the current pose and the way to it;
  ``intention.prior: learned``.
- **Assistance fitted to the user** (:mod:`.assistance`): ``[d_Amin, d_Amax]`` widened after
  near-misses, narrowed when the user keeps overriding help far from danger; bounded, reported, off
  by default.
- **A profile file** (:mod:`.profile`) per user, made by :func:`learn_profile`
  (``wheelchair-assist learn LOGS... --out PROFILE``) and applied with :func:`apply_profile`
  (``--profile PROFILE``).

scikit-learn (the ``learn`` extra) is imported only when places are clustered.
"""

from .assistance import IntervalFit, IntervalFitConfig, IntervalStatistics, fit_interval, interval_statistics
from .grid import Grid, grid_from_points, grid_from_segments
from .learn import LearnConfig, LearnResult, learn_profile, map_grid
from .logs import LOG_FIELDS, DriveLog, expand_log_paths, log_from_trace, read_log, read_logs
from .places import Place, PlaceLearning, PlaceLearningConfig, Stop, find_stops, learn_places
from .prior import LearnedGoalModel, build_goal_model
from .profile import (
    PROFILE_FORMAT,
    PROFILE_VERSION,
    AppliedProfile,
    Profile,
    apply_profile,
    goal_model,
    load_profile,
    save_profile,
)

__all__ = [
    "LOG_FIELDS",
    "PROFILE_FORMAT",
    "PROFILE_VERSION",
    "AppliedProfile",
    "DriveLog",
    "Grid",
    "IntervalFit",
    "IntervalFitConfig",
    "IntervalStatistics",
    "LearnConfig",
    "LearnResult",
    "LearnedGoalModel",
    "Place",
    "PlaceLearning",
    "PlaceLearningConfig",
    "Profile",
    "Stop",
    "apply_profile",
    "build_goal_model",
    "expand_log_paths",
    "find_stops",
    "fit_interval",
    "goal_model",
    "grid_from_points",
    "grid_from_segments",
    "interval_statistics",
    "learn_places",
    "learn_profile",
    "load_profile",
    "log_from_trace",
    "map_grid",
    "read_log",
    "read_logs",
    "save_profile",
]
