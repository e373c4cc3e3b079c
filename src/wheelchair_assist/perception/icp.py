"""Point-to-line ICP scan matching (after Censi, ICRA 2008), vectorised with ``scipy.spatial.cKDTree``.

The reference is a scan's points in scan order (or a map's points, with no order: then every point
carries a normal from its neighbours, see :meth:`Reference.from_unordered`). First the guess's
heading is moved by the offset (of a few, ``heading_search_deg``) that puts the most points near a
reference point, which widens the basin of convergence cheaply. Then each iteration:

1. moves the current points by the estimate and finds each one's nearest reference point ``q_j``;
2. takes the line through ``q_j`` and its neighbour along the scan (``j - 1`` or ``j + 1``, whichever
   is closer to the point, when that neighbour is within ``line_max_gap``): the residual is the
   signed distance to that line, ``n . (R p + t - q_j)``;
3. drops correspondences farther than the working threshold, which starts at ``max_correspondence``
   and shrinks to 3 times the median residual (not below ``min_correspondence``), and keeps the best
   ``trim`` fraction;
4. solves the linearised least squares for ``(dx, dy, dtheta)`` (Gauss-Newton, rotation about the
   reference origin) and composes it onto the estimate, until the step is below ``eps_translation``
   and ``eps_rotation``.

The result carries the pose of the matched scan in the reference frame, a covariance ``s^2 (J^T
J)^-1`` (``s^2`` the residual variance, ``J`` the Jacobian at the end), the inliers' RMS residual and
share, and a failure flag (too few inliers, a large residual, no convergence, or a degenerate
geometry such as a featureless corridor, seen as an ill-conditioned ``J^T J``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..geometry import BoolArray, FloatArray, wrap_angle
from .config import IcpConfig

#: ``J^T J`` condition numbers above this mean the match is not constrained in some direction.
MAX_CONDITION = 1e6


def _perp(v: FloatArray) -> FloatArray:
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


@dataclass(frozen=True, eq=False)
class Reference:
    """Reference points ``(M, 2)`` with a kd-tree and, for each point, the unit normals of the lines
    to its previous and next neighbours ``(M, 2)`` each, and whether those lines exist ``(M,)``."""

    points: FloatArray
    tree: cKDTree
    normal_prev: FloatArray
    normal_next: FloatArray
    has_prev: BoolArray
    has_next: BoolArray

    @classmethod
    def from_scan_points(cls, points: FloatArray, line_max_gap: float) -> Reference:
        """A reference from points in scan order (consecutive points may form lines)."""
        q = np.asarray(points, dtype=float).reshape(-1, 2)
        m = q.shape[0]
        if m < 2:
            raise ValueError(f"a reference needs at least 2 points, got {m}")
        seg = np.diff(q, axis=0)
        length = np.hypot(seg[:, 0], seg[:, 1])
        ok = (length > 1e-9) & (length <= line_max_gap)
        n = _perp(seg) / np.maximum(length, 1e-12)[:, None]
        normal_next = np.concatenate([n, np.zeros((1, 2))])
        normal_prev = np.concatenate([np.zeros((1, 2)), n])
        has_next = np.concatenate([ok, [False]])
        has_prev = np.concatenate([[False], ok])
        return cls(q, cKDTree(q), normal_prev, normal_next, has_prev, has_next)

    @classmethod
    def from_unordered(cls, points: FloatArray, radius: float, min_neighbours: int = 3) -> Reference:
        """A reference from unordered points (a map): each point's normal is the minor axis of its
        neighbours within ``radius`` (m); points with fewer than ``min_neighbours`` get none."""
        q = np.asarray(points, dtype=float).reshape(-1, 2)
        if q.shape[0] < 2:
            raise ValueError(f"a reference needs at least 2 points, got {q.shape[0]}")
        tree = cKDTree(q)
        nbrs = tree.query_ball_point(q, radius)
        normals = np.zeros_like(q)
        ok = np.zeros(q.shape[0], dtype=bool)
        for i, idx in enumerate(nbrs):
            if len(idx) >= min_neighbours:
                d = q[idx] - q[idx].mean(axis=0)
                w, v = np.linalg.eigh(d.T @ d)
                if w[1] > 1e-12 and w[0] < 0.1 * w[1]:  # line-like neighbourhood
                    normals[i], ok[i] = v[:, 0], True
        return cls(q, tree, normals, normals, ok, ok)


@dataclass(frozen=True, eq=False)
class MatchResult:
    """A scan match: ``pose (3,)`` of the matched scan in the reference frame, ``covariance (3, 3)``
    (m^2, rad^2), inliers' ``rms`` residual (m), ``inlier_ratio`` of the matched points,
    ``iterations``, ``converged``, ``failed`` and the ``reason`` of a failure ("" when fine)."""

    pose: FloatArray
    covariance: FloatArray
    rms: float
    inlier_ratio: float
    n_inliers: int
    iterations: int
    converged: bool
    failed: bool
    reason: str = ""


def _correspond(ref: Reference, moved: FloatArray, max_dist: float) -> tuple[np.ndarray, FloatArray, FloatArray]:
    """For points ``moved (N, 2)``: the indices of those with a usable line within ``max_dist`` of
    their nearest reference point, the lines' unit normals and the signed residuals."""
    dist, j = ref.tree.query(moved, k=1, distance_upper_bound=max_dist)
    i = np.flatnonzero(dist <= max_dist)
    j = j[i]
    off = moved[i] - ref.points[j]
    npv, nnx = ref.normal_prev[j], ref.normal_next[j]
    rp = np.where(ref.has_prev[j], np.abs(npv[:, 0] * off[:, 0] + npv[:, 1] * off[:, 1]), np.inf)
    rn = np.where(ref.has_next[j], np.abs(nnx[:, 0] * off[:, 0] + nnx[:, 1] * off[:, 1]), np.inf)
    use_next = rn <= rp
    usable = np.minimum(rp, rn) < np.inf
    normal = np.where(use_next[:, None], nnx, npv)[usable]
    off = off[usable]
    return i[usable], normal, normal[:, 0] * off[:, 0] + normal[:, 1] * off[:, 1]


def _best_heading_offset(ref: Reference, p: FloatArray, guess: FloatArray, c: IcpConfig) -> float:
    """The offset of ``c.heading_search_deg`` (rad) putting the most points near the reference."""
    best, best_off = -1, 0.0
    for off_deg in c.heading_search_deg:
        th = float(guess[2]) + math.radians(off_deg)
        cth, sth = math.cos(th), math.sin(th)
        d, _ = ref.tree.query(p @ np.array([[cth, sth], [-sth, cth]]) + guess[:2], distance_upper_bound=c.search_radius)
        score = int(np.count_nonzero(np.isfinite(d)))
        if score > best or (score == best and abs(off_deg) < abs(math.degrees(best_off))):
            best, best_off = score, math.radians(off_deg)
    return best_off


def match_scans(ref: Reference, points: FloatArray, initial: FloatArray, cfg: IcpConfig | None = None) -> MatchResult:
    """Align ``points (N, 2)`` (in their own frame) to ``ref`` starting from ``initial (3,)``, the
    guess of their frame's pose in the reference frame (see the module docstring)."""
    c = IcpConfig() if cfg is None else cfg
    p = np.asarray(points, dtype=float).reshape(-1, 2)[:: c.subsample]
    est = np.asarray(initial, dtype=float).reshape(3).copy()
    n_pts = p.shape[0]
    if n_pts < 3:
        return MatchResult(est, np.full((3, 3), np.inf), math.inf, 0.0, 0, 0, False, True, "fewer than 3 points")
    est[2] += _best_heading_offset(ref, p, est, c)
    threshold = c.max_correspondence
    converged = False
    it = 0
    jac = np.zeros((0, 3))
    res = np.zeros(0)
    x, y, th = float(est[0]), float(est[1]), float(est[2])
    for _ in range(c.max_iterations):
        it += 1
        cth, sth = math.cos(th), math.sin(th)
        moved = p @ np.array([[cth, sth], [-sth, cth]]) + (x, y)
        i, normal, r = _correspond(ref, moved, threshold)
        if r.size < 3:
            break
        a = np.abs(r)
        if c.trim < 1.0 and r.size > 10:
            k = int(c.trim * (r.size - 1))
            keep = a <= np.partition(a, k)[k]
            i, normal, r, a = i[keep], normal[keep], r[keep], a[keep]
        mi = moved[i]
        jac = np.column_stack([normal, normal[:, 1] * mi[:, 0] - normal[:, 0] * mi[:, 1]])
        res = r
        h = jac.T @ jac
        h[0, 0] += 1e-9
        h[1, 1] += 1e-9
        h[2, 2] += 1e-9
        try:
            dx, dy, dth = -np.linalg.solve(h, jac.T @ r)
        except np.linalg.LinAlgError:
            break
        # compose the step onto the estimate: rotate about the reference origin, then translate
        cd, sd = math.cos(dth), math.sin(dth)
        x, y, th = dx + cd * x - sd * y, dy + sd * x + cd * y, th + dth
        half = a.size // 2
        threshold = float(np.clip(3.0 * np.partition(a, half)[half], c.min_correspondence, c.max_correspondence))
        if math.hypot(dx, dy) < c.eps_translation and abs(dth) < c.eps_rotation:
            converged = True
            break
    est = np.array([x, y, wrap_angle(th)])
    n_in = int(res.size)
    rms = float(np.sqrt(np.mean(res**2))) if n_in else math.inf
    ratio = n_in / n_pts
    cond, cov = math.inf, np.full((3, 3), np.inf)
    if n_in >= 4:
        h = jac.T @ jac
        s2 = float((res**2).sum() / max(n_in - 3, 1))
        cond = float(np.linalg.cond(h))
        if np.isfinite(cond):
            cov = np.asarray(s2 * np.linalg.pinv(h), dtype=float)
    reason = ""
    if n_in < 4 or ratio < c.min_inlier_ratio:
        reason = f"only {n_in} of {n_pts} points matched"
    elif rms > c.max_rms:
        reason = f"RMS residual {rms:.3f} m above {c.max_rms} m"
    elif cond > MAX_CONDITION:
        reason = "degenerate geometry (ill-conditioned)"
    elif not converged:
        reason = f"no convergence in {it} iterations"
    return MatchResult(est, cov, rms, ratio, n_in, it, converged, bool(reason), reason)


__all__ = ["MAX_CONDITION", "MatchResult", "Reference", "match_scans"]
