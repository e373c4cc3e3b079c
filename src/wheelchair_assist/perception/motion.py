"""How far each cluster moved in the world: temporal features from a short history of scans.

A chair or table leg does not move in the world; a walking person's legs do. For each cluster of a
scan and each of a few earlier scans of the same laser (about ``lags`` seconds before it), the
cluster's **displacement** is the median, over its points, of the distance to the nearest point of
the earlier scan once both are in one fixed frame: about 0 for anything static, the leg's travel
for a walking leg (a swinging leg moves 5-20 cm between two scans at 7.5 Hz; a leg in stance still
turns about the ankle, so over 0.4 s both legs of a walker move). A standing person's legs look
static: these features cannot tell them from furniture.

The earlier scans are put in the current scan's frame by the sensor's motion between them: from the
sensor poses given with the scans (odometry) or, without them, by chaining point-to-line ICP of
each scan against the one before (:mod:`~.icp`; the robot's own motion, "ego-motion"). A failed
match, a gap of more than ``max_gap`` s or another laser's beam count starts the history again;
a lag without a usable earlier scan gets :data:`UNKNOWN`. Displacements are capped at
:data:`DISPLACEMENT_CAP` (something with no earlier point near it: newly seen or fast).

:func:`cluster_displacement` is the pure kernel; :class:`MotionHistory` keeps the scans of one
laser (one per ``frame_id`` in :class:`~.legs.LegDetector`).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..geometry import FloatArray, IntArray, between, compose, transform_points
from .config import IcpConfig, MotionConfig
from .features import Clusters
from .icp import Reference, match_scans
from .scan import LaserScan

#: The feature of a lag without a usable earlier scan.
UNKNOWN = -1.0
#: Displacements (m) are capped here.
DISPLACEMENT_CAP = 1.0


def motion_feature_names(lags: tuple[float, ...]) -> tuple[str, ...]:
    """The features' names, one per lag (s): ``displacement_0.13s`` and so on (m)."""
    return tuple(f"displacement_{lag:.2f}s" for lag in lags)


def cluster_displacement(
    points: FloatArray,
    members: IntArray,
    offsets: IntArray,
    earlier: FloatArray,
    relative: FloatArray,
    tree: cKDTree | None = None,
) -> FloatArray:
    """``(C,)`` each cluster's displacement (m, capped at :data:`DISPLACEMENT_CAP`): the median over
    its points ``points[members[offsets[c]:offsets[c + 1]]]`` (current sensor frame) of the distance
    to the nearest of ``earlier (M, 2)`` (the earlier scan's points, its frame), the current points
    moved by ``relative (3,)``, the current sensor's pose in the earlier sensor's frame. ``tree``: a
    ``cKDTree`` of ``earlier`` (built when not given). No earlier point: every cluster at the cap."""
    c = offsets.size - 1
    if c <= 0:
        return np.zeros(0)
    if earlier.shape[0] == 0:
        return np.full(c, DISPLACEMENT_CAP)
    kd = cKDTree(earlier) if tree is None else tree
    moved = transform_points(np.asarray(relative, dtype=float), points[members])
    d, _ = kd.query(moved, distance_upper_bound=DISPLACEMENT_CAP)
    d = np.minimum(d, DISPLACEMENT_CAP)
    # the median of each cluster's distances: sort within clusters (cluster id first, then distance)
    owner = np.repeat(np.arange(c), np.diff(offsets))
    order = np.lexsort((d, owner))
    ds = d[order]
    n = np.diff(offsets)
    lo = offsets[:-1] + (n - 1) // 2
    hi = offsets[:-1] + n // 2
    return np.asarray(0.5 * (ds[lo] + ds[hi]))


@dataclass(frozen=True, eq=False)
class _Past:
    stamp: float
    points: FloatArray
    tree: cKDTree
    pose: FloatArray  # the sensor's pose in the history's fixed frame


class MotionHistory:
    """The recent scans of one laser and the displacement features of a new scan's clusters (see
    the module docstring). ``update`` must get the laser's scans in time order."""

    def __init__(self, cfg: MotionConfig | None = None, icp: IcpConfig | None = None) -> None:
        self.cfg = MotionConfig() if cfg is None else cfg
        self.icp = IcpConfig() if icp is None else icp
        self._past: deque[_Past] = deque()
        self._ref: Reference | None = None
        self._n_beams = -1
        self._step = np.zeros(3)  # the last scan-to-scan motion: the next match's first guess
        #: Scans seen, scan matches made, and those that failed (the history started again).
        self.scans = 0
        self.matches = 0
        self.failed_matches = 0

    @property
    def names(self) -> tuple[str, ...]:
        return motion_feature_names(self.cfg.lags)

    def reset(self) -> None:
        self._past.clear()
        self._ref = None
        self._n_beams = -1
        self._step = np.zeros(3)

    def _pose_of(self, scan: LaserScan, points: FloatArray, pose: FloatArray | None) -> FloatArray | None:
        """The new scan's sensor pose in the history's frame; ``None`` when the history starts again."""
        last = self._past[-1] if self._past else None
        if last is None or scan.stamp - last.stamp > self.cfg.max_gap or scan.stamp <= last.stamp:
            return None
        if scan.n_beams != self._n_beams:
            return None
        if pose is not None:
            return np.asarray(pose, dtype=float).reshape(3)
        if self._ref is None or points.shape[0] < 3:
            return None
        self.matches += 1
        m = match_scans(self._ref, points, self._step, self.icp)
        if m.failed:
            self.failed_matches += 1
            return None
        self._step = m.pose
        return compose(last.pose, m.pose)

    def update(self, scan: LaserScan, clusters: Clusters, pose: FloatArray | None = None) -> FloatArray:
        """``(C, L)`` the displacement (m) of each of ``clusters`` (of ``scan``) at each lag (:data:`UNKNOWN`
        where no earlier scan is usable); then ``scan`` joins the history. ``pose (3,)``: the sensor's
        pose in a fixed frame (odometry); ``None``: from scan matching."""
        self.scans += 1
        points = clusters.points
        now = self._pose_of(scan, points, pose)
        out = np.full((clusters.size, len(self.cfg.lags)), UNKNOWN)
        if now is None:
            self._past.clear()
            self._step = np.zeros(3)
            now = np.asarray(pose, dtype=float).reshape(3) if pose is not None else np.zeros(3)
        elif clusters.size:
            ages = np.array([scan.stamp - p.stamp for p in self._past])
            for k, lag in enumerate(self.cfg.lags):
                err = np.abs(ages - lag)
                i = int(np.argmin(err))
                if err[i] > self.cfg.lag_tolerance * lag:
                    continue
                past = self._past[i]
                rel = between(past.pose, now)
                out[:, k] = cluster_displacement(
                    points, clusters.members, clusters.offsets, past.points, rel, past.tree
                )
        self._n_beams = scan.n_beams
        if points.shape[0] >= 2:
            self._past.append(_Past(scan.stamp, points, cKDTree(points), now))
            self._ref = Reference.from_scan_points(points, self.icp.line_max_gap) if pose is None else None
        else:
            self._past.clear()
            self._ref = None
        keep = max(self.cfg.lags) * (1.0 + self.cfg.lag_tolerance)
        while self._past and scan.stamp - self._past[0].stamp > keep:
            self._past.popleft()
        return out


__all__ = ["DISPLACEMENT_CAP", "UNKNOWN", "MotionHistory", "cluster_displacement", "motion_feature_names"]
