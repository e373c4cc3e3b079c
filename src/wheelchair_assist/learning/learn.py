"""From driving logs to a user profile (``wheelchair-assist learn``): the map as a grid, the frequent
goals, the max-ent IRL costs of the user's paths to them, and the fitted assistance interval."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..config import ConfigError
from ..geometry import FloatArray
from . import _checks as check
from .assistance import IntervalFit, IntervalFitConfig, fit_interval
from .grid import Grid, grid_from_points, grid_from_segments
from .irl import FEATURES, GoalTask, MaxEntFit, build_mdp, cell_path, fit_maxent, path_features
from .logs import DriveLog
from .places import PlaceLearning, PlaceLearningConfig, learn_places
from .prior import goal_cells
from .profile import AssistanceEntry, GoalEntry, GridEntry, OriginEntry, PriorEntry, Profile


@dataclass(frozen=True)
class LearnConfig:
    """Everything ``learn`` uses: the place learning, the grid (``resolution``, ``clearance`` in m), the
    IRL (``iterations``, ``learning_rate``; goal regions of at least ``goal_radius`` m, twice a place's
    spread when wider), the waypoints' ``lookahead`` (m) and the interval fit."""

    places: PlaceLearningConfig = field(default_factory=PlaceLearningConfig)
    resolution: float = 0.25
    clearance: float = 0.3
    goal_radius: float = 0.5
    iterations: int = 40
    learning_rate: float = 0.15
    lookahead: float = 3.0
    interval: IntervalFitConfig = field(default_factory=IntervalFitConfig)

    def __post_init__(self) -> None:
        check.positive(self, "resolution", "goal_radius", "learning_rate", "lookahead")
        check.non_negative(self, "clearance")
        check.whole(self, "iterations", 0)


def map_grid(
    logs: Sequence[DriveLog], cfg: LearnConfig | None = None, segments: FloatArray | None = None
) -> tuple[Grid, str]:
    """The grid to learn on and where it came from: the given wall ``segments (M, 4)``, else the map
    segments a log recorded, else the obstacle points the logs saw (cells hit at least twice)."""
    cfg = cfg if cfg is not None else LearnConfig()
    traj = np.concatenate([log.xy for log in logs], axis=0) if logs else np.zeros((0, 2))
    if segments is not None and np.asarray(segments).size:
        return grid_from_segments(segments, cfg.resolution, cfg.clearance), "walls"
    recorded = [log.segments for log in logs if log.segments.shape[0]]
    if recorded:
        return grid_from_segments(recorded[-1], cfg.resolution, cfg.clearance), "recorded map"
    points = np.concatenate([log.points for log in logs], axis=0) if logs else np.zeros((0, 2))
    if points.shape[0] == 0:
        raise ConfigError("no map: the logs hold neither map walls nor obstacle points; pass --map SCENARIO")
    return grid_from_points(points, cfg.resolution, cfg.clearance, include=traj), "recorded obstacle points"


def irl_tasks(learning: PlaceLearning, grid: Grid, cfg: LearnConfig) -> tuple[list[GoalTask], list[int]]:
    """One :class:`~.irl.GoalTask` per place from the legs that ended there, and how many legs each
    contributed (legs that never enter the goal region on the grid are left out)."""
    mdp = build_mdp(grid)
    tasks, used = [], []
    for gi, place in enumerate(learning.places):
        radius = max(cfg.goal_radius, 2.0 * place.spread)
        mask = goal_cells(grid, np.asarray(place.pose[:2]), radius)
        start = np.zeros(grid.size)
        feats = np.zeros(len(FEATURES))
        n = 0
        for leg, g in zip(learning.legs, learning.leg_goals, strict=True):
            if g != gi:
                continue
            path = cell_path(grid, leg.xy, mask)
            if path.size < 2 or not mask[path[-1]] or mask[path[0]]:
                continue
            start[path[0]] += 1.0
            feats += path_features(mdp, path)
            n += 1
        tasks.append(GoalTask(mask, start, feats, n))
        used.append(n)
    return tasks, used


@dataclass(frozen=True, eq=False)
class LearnResult:
    """The profile and how it was made: the places, the IRL fit (``None`` without a map or demos), the
    interval fit, the grid, and a text report."""

    profile: Profile
    places: PlaceLearning
    irl: MaxEntFit | None
    interval: IntervalFit
    grid: Grid | None
    report: tuple[str, ...]


def learn_profile(
    logs: Sequence[DriveLog],
    *,
    grid: Grid | None = None,
    grid_source: str = "",
    cfg: LearnConfig | None = None,
    user: str = "",
    fit_assistance: bool = False,
    sources: Sequence[str] = (),
) -> LearnResult:
    """Learn a :class:`~.profile.Profile` from ``logs`` (see the package docstring). Without ``grid`` no
    prior is learned (the goals are still pre-set goals). ``fit_assistance`` enables the fitted interval
    in the profile (it is always computed and reported)."""
    cfg = cfg if cfg is not None else LearnConfig()
    if not logs:
        raise ConfigError("no logs to learn from")
    learning = learn_places(logs, cfg.places)
    lines = [
        f"{len(logs)} logs, {sum(len(log) for log in logs)} steps, {sum(log.distance for log in logs):.0f} m; "
        f"{len(learning.stops)} stops, {len(learning.legs)} trips, {len(learning.places)} frequent goals, "
        f"{learning.ignored} one-off stops ignored",
    ]
    goals = []
    for p in learning.places:
        origins = tuple(OriginEntry((o.position[0], o.position[1]), o.count, o.place) for o in p.origins)
        goals.append(GoalEntry(p.name, p.pose, p.visits, p.spread, origins))
        where = ", ".join(
            f"{o.count} from {o.place or f'({o.position[0]:.1f}, {o.position[1]:.1f})'}" for o in p.origins
        )
        lines.append(
            f"  {p.name}: ({p.pose[0]:.2f}, {p.pose[1]:.2f}) m, heading {p.pose[2]:.2f} rad, {p.visits} visits, "
            f"spread {p.spread:.2f} m; {where}"
        )
    mean_trip = float(np.mean([leg.length for leg in learning.legs])) if learning.legs else 0.0
    prior = PriorEntry(goal_radius=cfg.goal_radius, lookahead=cfg.lookahead)
    fit: MaxEntFit | None = None
    if grid is not None and learning.places:
        tasks, used = irl_tasks(learning, grid, cfg)
        if sum(used) > 0:
            fit = fit_maxent(build_mdp(grid), tasks, iterations=cfg.iterations, learning_rate=cfg.learning_rate)
            entry = GridEntry(
                grid.origin, grid.resolution, grid.shape, grid.clearance, grid.encode_walls(), grid_source
            )
            prior = PriorEntry(
                FEATURES,
                tuple(float(v) for v in fit.theta),
                entry,
                cfg.goal_radius,
                cfg.lookahead,
                tuple(float(v) for v in fit.log_likelihood),
            )
            theta = ", ".join(f"{n} {v:.2f}" for n, v in zip(FEATURES, fit.theta, strict=True))
            ll = fit.log_likelihood
            lines.append(
                f"goal prior (max-ent IRL on a {grid.shape[0]} x {grid.shape[1]} grid of {grid.resolution:g} m from "
                f"the {grid_source or 'map'}, {sum(used)} trips): costs per m {theta}; log-likelihood per trip "
                f"{ll[0]:.1f} -> {ll[-1]:.1f}"
            )
        else:
            lines.append("goal prior: no trip reaches a goal on the grid; none learned")
    elif grid is None:
        lines.append("goal prior: no map given; none learned (the goals are pre-set goals with the distance prior)")
    interval = fit_interval(logs, cfg.interval)
    assistance = AssistanceEntry(
        fit_assistance, True, interval.d_Amin, interval.d_Amax, interval.base, interval.rule, interval.report
    )
    lines.append(
        "assistance interval " + ("(enabled)" if fit_assistance else "(reported, off: --fit-assistance enables it)")
    )
    lines += [f"  {line}" for line in interval.report]
    profile = Profile(
        user=user,
        logs=tuple(str(s) for s in sources),
        trips=len(learning.legs),
        mean_trip=mean_trip,
        ignored_stops=learning.ignored,
        goals=tuple(goals),
        prior=prior,
        assistance=assistance,
    )
    return LearnResult(profile, learning, fit, interval, grid, tuple(lines))


__all__ = ["LearnConfig", "LearnResult", "irl_tasks", "learn_profile", "map_grid"]
