"""Scan segmentation into clusters and the geometric features of each cluster (vectorised).

Two ways to cluster (:class:`~.config.SegmentationConfig` ``method``):

- ``"euclidean"``: the connected components of the points under "closer than ``split_distance``"
  (single linkage), as leg_tracker's ``splitConnected`` grows its clusters; a cluster may then skip
  points of something in front of it (the far leg seen on both sides of the near one is one
  cluster). leg_tracker's labels are the centroids of such clusters: with this method the
  clusters of its training bags are its labelled ones (1,837 of its 1,852 labels within 5 mm);
- ``"runs"``: runs of consecutive valid beams whose neighbouring points are at most
  ``split_distance`` apart (the jump-distance rule).

With ``"runs"``, more than ``max_missing_beams`` beams without a return between two consecutive
points also part them (with ``"euclidean"`` the distance alone decides: leg_tracker's clusters
join across beams without a return); with either, such a gap leaves open space beside a cluster
(:func:`cluster_features`). A cluster's points are kept in scan order. Its features, after Arras
et al. (ICRA 2007) and Leigh et al. (ICRA 2015), are computed for all clusters at once with
``np.add.reduceat`` over the clusters' points; :data:`FEATURE_NAMES` lists them with their units.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..geometry import BoolArray, FloatArray, IntArray
from .config import SegmentationConfig
from .scan import LaserScan

#: The features, in column order, with units.
FEATURE_NAMES: tuple[str, ...] = (
    "n_points",  # count
    "width",  # m, first to last point
    "linearity",  # m, RMS distance to the best line
    "circularity",  # m, RMS distance to the best circle
    "radius",  # m, of the best circle (capped at RADIUS_CAP)
    "boundary_length",  # m, sum of consecutive point distances
    "boundary_regularity",  # m, std of consecutive point distances
    "mean_curvature",  # 1/m, mean curvature of point triplets
    "mean_angular_difference",  # rad, mean |turn| between consecutive point-to-point vectors
    "iav_mean",  # rad, mean inscribed angle (interior point to both ends)
    "iav_std",  # rad, std of the inscribed angle
    "distance",  # m, of the centroid from the sensor
    "std",  # m, RMS distance of the points to the centroid
    "occluded_left",  # 0/1, the next beam's point is closer (something in front on the left)
    "occluded_right",  # 0/1, the same on the right (previous beam)
    "jump_left",  # m, gap to the neighbouring cluster on the left (capped at JUMP_CAP)
    "jump_right",  # m, the same on the right
)
N_FEATURES = len(FEATURE_NAMES)
RADIUS_CAP = 5.0
JUMP_CAP = 5.0
#: The columns of the jumps to the neighbouring clusters (a model may cap them lower: ``jump_cap``).
JUMP_COLUMNS: tuple[int, ...] = (FEATURE_NAMES.index("jump_left"), FEATURE_NAMES.index("jump_right"))


@dataclass(frozen=True, eq=False)
class Clusters:
    """The clusters of one scan: cluster ``c`` is the points ``members[offsets[c]:offsets[c + 1]]``
    (indices into the scan's valid beams, in scan order).

    ``points (N, 2)`` are the scan's points (sensor frame, m), ``centroids (C, 2)`` the clusters'
    mean points (m), ``features (C, F)`` their features (:data:`FEATURE_NAMES`).
    """

    points: FloatArray
    members: IntArray
    offsets: IntArray
    centroids: FloatArray
    features: FloatArray

    @property
    def size(self) -> int:
        return int(self.offsets.size - 1)

    @property
    def sizes(self) -> IntArray:
        """``(C,)`` the number of points of each cluster."""
        return np.diff(self.offsets)

    def cluster_indices(self, c: int) -> IntArray:
        """``(n,)`` indices (into the scan's valid beams) of cluster ``c``'s points, in scan order."""
        return self.members[self.offsets[c] : self.offsets[c + 1]]

    def cluster_points(self, c: int) -> FloatArray:
        """``(n, 2)`` points of cluster ``c``, in scan order."""
        return self.points[self.cluster_indices(c)]


def split_runs(
    points: FloatArray, split_distance: float, index: IntArray | None = None, max_missing_beams: int | None = None
) -> IntArray:
    """Start index of every run of ``points (N, 2)`` whose consecutive points are <= ``split_distance`` apart.

    With the points' beam numbers ``index (N,)`` and ``max_missing_beams``, a run also ends where more
    than that many beams without a return lie between two consecutive points.
    Returns ``(R,)`` increasing starts (the first is 0); run ``r`` ends where run ``r + 1`` starts.
    """
    n = points.shape[0]
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    split = np.hypot(*np.diff(points, axis=0).T) > split_distance if n > 1 else np.zeros(0, dtype=bool)
    if index is not None and max_missing_beams is not None and n > 1:
        split |= np.diff(index) > max_missing_beams + 1
    starts: IntArray = np.concatenate([[0], np.flatnonzero(split) + 1]).astype(np.int64)
    return starts


def _segment_sums(values: FloatArray, owner: IntArray, n_groups: int, valid: BoolArray) -> FloatArray:
    """Per-group sums of ``values`` where ``valid``, groups given by ``owner``."""
    return np.bincount(owner[valid], weights=values[valid], minlength=n_groups).astype(float)


def cluster_features(
    points: FloatArray,
    members: IntArray,
    offsets: IntArray,
    ranges: FloatArray,
    index: IntArray | None = None,
    max_missing_beams: int | None = None,
) -> FloatArray:
    """``(C, F)`` features of the clusters ``members[offsets[c]:offsets[c + 1]]`` (indices into
    ``points (N, 2)``, each cluster's in scan order, 3 or more); ``ranges (N,)`` (m) of the points
    give occlusion. A cluster's neighbours are the points just before its first point and just after
    its last one along the scan.

    With the beam numbers ``index (N,)`` and ``max_missing_beams``, a neighbouring point more than
    that many beams away (the beams between gave no return) is no neighbour: what lies beside the
    cluster is open space (jump ``JUMP_CAP``, not occluded), as it is for a cluster at the end of the
    scan. Without it, a laser that sees little beyond a few metres (outdoors) would show its legs
    against whatever return happens to come next, unlike an indoor laser."""
    c_count = offsets.size - 1
    out = np.zeros((c_count, N_FEATURES))
    if c_count <= 0:
        return np.zeros((0, N_FEATURES))
    lengths = np.diff(offsets)
    n = lengths.astype(float)
    owner = np.repeat(np.arange(c_count), lengths)
    offs = offsets[:-1].astype(np.int64)
    last = offsets[1:].astype(np.int64) - 1
    p = points[members]
    cen = np.add.reduceat(p, offs, axis=0) / n[:, None]
    q = p - cen[owner]
    sxx = np.add.reduceat(q[:, 0] ** 2, offs)
    syy = np.add.reduceat(q[:, 1] ** 2, offs)
    sxy = np.add.reduceat(q[:, 0] * q[:, 1], offs)
    # linearity: smallest eigenvalue of the covariance = mean squared distance to the best line
    tr, det = (sxx + syy) / n, (sxx * syy - sxy**2) / n**2
    lam_min = np.maximum(tr / 2.0 - np.sqrt(np.maximum(tr**2 / 4.0 - det, 0.0)), 0.0)
    # circle (Kasa fit on centred points): u^2 + v^2 + D u + E v + F = 0
    z = q[:, 0] ** 2 + q[:, 1] ** 2
    m = np.zeros((c_count, 3, 3))
    m[:, 0, 0], m[:, 0, 1], m[:, 1, 1] = sxx, sxy, syy
    m[:, 1, 0] = sxy
    m[:, 2, 2] = n
    # sum of u and v over centred points is zero: the off-diagonal terms with the constant vanish
    rhs = -np.stack(
        [np.add.reduceat(z * q[:, 0], offs), np.add.reduceat(z * q[:, 1], offs), np.add.reduceat(z, offs)], axis=1
    )
    m += np.eye(3) * 1e-12
    sol = np.linalg.solve(m, rhs[..., None])[..., 0]
    cc = -sol[:, :2] / 2.0
    radius = np.sqrt(np.maximum((cc**2).sum(axis=1) - sol[:, 2], 0.0))
    # collinear points have no circle: the fit would return their spread
    collinear = lam_min <= 1e-10 * np.maximum(tr, 1e-12)
    radius = np.where(collinear, RADIUS_CAP, np.minimum(radius, RADIUS_CAP))
    resid = np.hypot(*(q - cc[owner]).T) - radius[owner]
    circ = np.sqrt(np.add.reduceat(resid**2, offs) / n)
    # consecutive-point steps within clusters
    d = np.diff(p, axis=0)
    step = np.hypot(d[:, 0], d[:, 1])
    in_c = owner[1:] == owner[:-1]
    so = owner[:-1]
    n_steps = n - 1.0
    blen = _segment_sums(step, so, c_count, in_c)
    mean_step = blen / n_steps
    breg = np.sqrt(np.maximum(_segment_sums(step**2, so, c_count, in_c) / n_steps - mean_step**2, 0.0))
    # triplets (i-1, i, i+1) within clusters
    trip = (owner[2:] == owner[:-2]) if p.shape[0] > 2 else np.zeros(0, dtype=bool)
    to = owner[1:-1]
    n_trip = n - 2.0
    a, b = d[:-1], d[1:]
    cross = a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]
    dot = (a * b).sum(axis=1)
    la, lb = step[:-1], step[1:]
    lc = np.hypot(*(p[2:] - p[:-2]).T)
    denom = la * lb * lc
    curv = np.where(denom > 1e-12, 2.0 * np.abs(cross) / np.maximum(denom, 1e-12), 0.0)
    turn = np.abs(np.arctan2(cross, dot))
    mean_curv = _segment_sums(curv, to, c_count, trip) / n_trip
    mean_turn = _segment_sums(turn, to, c_count, trip) / n_trip
    # inscribed angle at interior points between the chords to the cluster's ends
    first, lastp = p[offs][owner], p[last][owner]
    interior = np.ones(p.shape[0], dtype=bool)
    interior[offs] = False
    interior[last] = False
    v1, v2 = first - p, lastp - p
    ia = np.abs(np.arctan2(v1[:, 0] * v2[:, 1] - v1[:, 1] * v2[:, 0], (v1 * v2).sum(axis=1)))
    iav_mean = _segment_sums(ia, owner, c_count, interior) / n_trip
    iav_std = np.sqrt(np.maximum(_segment_sums(ia**2, owner, c_count, interior) / n_trip - iav_mean**2, 0.0))
    # neighbours along the scan: occlusion and jump distances
    npts = points.shape[0]
    first_i, last_i = members[offs], members[last]
    has_prev, has_next = first_i > 0, last_i < npts - 1
    prev_i, next_i = np.maximum(first_i - 1, 0), np.minimum(last_i + 1, npts - 1)
    if index is not None and max_missing_beams is not None:
        has_prev &= index[first_i] - index[prev_i] <= max_missing_beams + 1
        has_next &= index[next_i] - index[last_i] <= max_missing_beams + 1
    occ_right = has_prev & (ranges[prev_i] < ranges[first_i])
    occ_left = has_next & (ranges[next_i] < ranges[last_i])
    jump_right = np.where(has_prev, np.hypot(*(points[prev_i] - points[first_i]).T), JUMP_CAP)
    jump_left = np.where(has_next, np.hypot(*(points[next_i] - points[last_i]).T), JUMP_CAP)

    out[:, 0] = n
    out[:, 1] = np.hypot(*(p[last] - p[offs]).T)
    out[:, 2] = np.sqrt(lam_min)
    out[:, 3] = circ
    out[:, 4] = radius
    out[:, 5] = blen
    out[:, 6] = breg
    out[:, 7] = mean_curv
    out[:, 8] = mean_turn
    out[:, 9] = iav_mean
    out[:, 10] = iav_std
    out[:, 11] = np.hypot(cen[:, 0], cen[:, 1])
    out[:, 12] = np.sqrt((sxx + syy) / n)
    out[:, 13] = occ_left
    out[:, 14] = occ_right
    out[:, 15] = np.minimum(jump_left, JUMP_CAP)
    out[:, 16] = np.minimum(jump_right, JUMP_CAP)
    return out


def euclidean_clusters(points: FloatArray, distance: float) -> IntArray:
    """``(N,)`` the cluster of each of ``points (N, 2)`` (in scan order): the connected components
    of "closer than ``distance`` m" (single linkage), numbered by their first point."""
    n = points.shape[0]
    if n == 0:
        return np.zeros(0, dtype=np.int64)
    pairs = cKDTree(points).query_pairs(distance, output_type="ndarray")
    graph = coo_matrix((np.ones(pairs.shape[0]), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, label = connected_components(graph, directed=False)
    # renumber by first point, so that clusters come in scan order
    _, first = np.unique(label, return_index=True)
    rank = np.empty(first.size, dtype=np.int64)
    rank[np.argsort(first)] = np.arange(first.size)
    out: IntArray = rank[label]
    return out


def segment_scan(scan: LaserScan, cfg: SegmentationConfig | None = None, method: str | None = None) -> Clusters:
    """Split ``scan`` into clusters and compute their features.

    ``method`` (``"euclidean"`` or ``"runs"``, see the module docstring) overrides ``cfg.method``
    (``None`` there: ``"runs"``). Clusters with fewer than ``cfg.min_points`` points or whose
    centroid is farther than ``cfg.max_distance`` are dropped (they still count as neighbours for
    occlusion).
    """
    c = SegmentationConfig() if cfg is None else cfg
    how = method if method is not None else (c.method if c.method is not None else "runs")
    pts = scan.points()
    gap = c.max_missing_beams
    if how == "euclidean":
        label = euclidean_clusters(pts, c.split_distance)
        members = np.argsort(label, kind="stable").astype(np.int64)
        counts = np.bincount(label) if label.size else np.zeros(0, dtype=np.int64)
    elif how == "runs":
        starts = split_runs(pts, c.split_distance, scan.index, gap)
        members = np.arange(pts.shape[0], dtype=np.int64)
        counts = np.diff(np.append(starts, pts.shape[0]))
    else:
        raise ValueError(f"segmentation method must be euclidean or runs, got {how!r}")
    keep = counts >= c.min_points
    members = members[np.repeat(keep, counts)]
    offsets = np.concatenate([[0], np.cumsum(counts[keep])]).astype(np.int64)
    feats = cluster_features(pts, members, offsets, scan.ranges, scan.index, gap)
    near = feats[:, 11] <= c.max_distance
    members = members[np.repeat(near, np.diff(offsets))]
    offsets = np.concatenate([[0], np.cumsum(np.diff(offsets)[near])]).astype(np.int64)
    return Clusters(pts, members, offsets, cluster_means(pts, members, offsets), feats[near])


def cluster_means(points: FloatArray, members: IntArray, offsets: IntArray) -> FloatArray:
    """``(C, 2)`` mean of the points of each cluster ``members[offsets[c]:offsets[c + 1]]`` (non-empty)."""
    if offsets.size <= 1:
        return np.zeros((0, 2))
    return np.asarray(np.add.reduceat(points[members], offsets[:-1], axis=0) / np.diff(offsets)[:, None])


__all__ = [
    "FEATURE_NAMES",
    "JUMP_CAP",
    "JUMP_COLUMNS",
    "N_FEATURES",
    "RADIUS_CAP",
    "Clusters",
    "cluster_features",
    "cluster_means",
    "euclidean_clusters",
    "segment_scan",
    "split_runs",
]
