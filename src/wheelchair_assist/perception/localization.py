"""Localisation against a map, as on the paper's chair: odometry corrected by scan-to-map ICP.

:class:`MapLocalizer` keeps the correction from the odometry frame to the map frame (ROS's
``map -> odom`` transform). For each scan it predicts the chair's pose in the map from the odometry
pose and the last correction, matches the scan against the map from there (point-to-line ICP with
the map's reference, built once: :func:`~wheelchair_assist.perception.mapping.map_reference`) and,
when the match is good, takes the matched pose and updates the correction. A match is poor when the
ICP flags it (too few inliers, a large residual, a degenerate geometry, no convergence), when fewer
than ``min_fitness`` of the scan's points end as inliers, when fewer than ``min_constraint`` of them
pin the position in its weakest direction (a corridor whose end is barely in view: the match may
slide along it; see :class:`~wheelchair_assist.perception.icp.MatchResult`), or when it moves the
pose by more than ``max_jump`` m or ``max_turn`` rad from the prediction; an accepted match moves
the position only along the directions that at least ``weak_direction`` of its inliers pin (the
eigenvectors of their normals' scatter): along a corridor the prediction is kept, across it the
match is taken; then the prediction is kept (the odometry
with the last good correction) and the result says why: the fallback is never silent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry import FloatArray, between, compose, inverse, wrap_angle
from .config import IcpConfig, _nonneg, _unit
from .icp import Reference
from .mapping import match_to_map
from .scan import LaserScan


@dataclass(frozen=True)
class LocalizerConfig:
    """When a scan-to-map match is trusted (see the module docstring)."""

    min_fitness: float = 0.4
    min_constraint: float = 0.05
    weak_direction: float = 0.15
    max_jump: float = 0.25
    max_turn: float = 0.35

    def __post_init__(self) -> None:
        _nonneg(self, "max_jump", "max_turn")
        _unit(self, "min_fitness", "min_constraint", "weak_direction")


@dataclass(frozen=True, eq=False)
class Localization:
    """The outcome for one scan: the chair's ``pose (3,)`` in the map, the ``correction (3,)`` (the
    odometry frame's pose in the map), the match's ``fitness`` (share of inlier points), ``rms``
    residual (m) and ``covariance (3, 3)``, whether it was ``accepted`` and, if not, ``reason``."""

    pose: FloatArray
    correction: FloatArray
    fitness: float
    rms: float
    covariance: FloatArray
    accepted: bool
    reason: str = ""


class MapLocalizer:
    """Odometry corrected by scan-to-map ICP (see the module docstring)."""

    def __init__(
        self,
        reference: Reference,
        cfg: LocalizerConfig | None = None,
        icp: IcpConfig | None = None,
        correction: FloatArray | None = None,
    ) -> None:
        self.reference = reference
        self.cfg = LocalizerConfig() if cfg is None else cfg
        self.icp = IcpConfig() if icp is None else icp
        self.correction = np.zeros(3) if correction is None else np.asarray(correction, dtype=float).reshape(3)
        self.matches = 0
        self.fallbacks = 0

    def predict(self, odom_pose: FloatArray) -> FloatArray:
        """The chair's pose in the map for ``odom_pose (3,)`` with the current correction."""
        return compose(self.correction, np.asarray(odom_pose, dtype=float).reshape(3))

    def skip(self, odom_pose: FloatArray, reason: str) -> Localization:
        """No match for this scan (``reason``, e.g. its odometry pose is too uncertain): the prediction,
        counted as a fallback."""
        self.fallbacks += 1
        guess = self.predict(odom_pose)
        return Localization(guess, self.correction.copy(), 0.0, math.inf, np.full((3, 3), np.inf), False, reason)

    def update(self, scan: LaserScan, odom_pose: FloatArray) -> Localization:
        """Match ``scan``, taken at ``odom_pose (3,)`` (the odometry frame), against the map."""
        c = self.cfg
        odom = np.asarray(odom_pose, dtype=float).reshape(3)
        guess = self.predict(odom)
        res = match_to_map(self.reference, scan, guess, self.icp)
        step = between(guess, res.pose)
        reason = res.reason if res.failed else ""
        if not reason and res.inlier_ratio < c.min_fitness:
            reason = f"fitness {res.inlier_ratio:.2f} below {c.min_fitness}"
        if not reason and res.constraint < c.min_constraint:
            reason = f"weakly constrained: {res.constraint:.3f} below {c.min_constraint} (a corridor)"
        if not reason and math.hypot(step[0], step[1]) > c.max_jump:
            reason = f"the match moves the pose {math.hypot(step[0], step[1]):.2f} m (more than {c.max_jump} m)"
        if not reason and abs(wrap_angle(float(step[2]))) > c.max_turn:
            reason = f"the match turns the pose {abs(float(step[2])):.2f} rad (more than {c.max_turn} rad)"
        if reason:
            self.fallbacks += 1
            return Localization(guess, self.correction.copy(), res.inlier_ratio, res.rms, res.covariance, False, reason)
        self.matches += 1
        pose = res.pose.copy()
        w, v = np.linalg.eigh(res.normal_scatter)
        shift = pose[:2] - guess[:2]
        for k in range(2):
            if w[k] < c.weak_direction:  # barely observed that way: keep the prediction along it
                shift -= float(shift @ v[:, k]) * v[:, k]
        pose[:2] = guess[:2] + shift
        self.correction = compose(pose, inverse(odom))
        return Localization(pose, self.correction.copy(), res.inlier_ratio, res.rms, res.covariance, True)


__all__ = ["Localization", "LocalizerConfig", "MapLocalizer"]
