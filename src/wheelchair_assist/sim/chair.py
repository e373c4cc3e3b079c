"""The chair's body: unicycle motion whose contact with walls and people blocks motion into them.

Gaps (m) are between the chair's footprint and a wall segment or a person's body disc: positive apart,
zero touching, negative overlapping. A move that would overlap is corrected: for a disc footprint the
chair is pushed back out along the contact normals (it slides along a wall, keeping the tangential part
of its motion); otherwise, or if that fails, only the largest collision-free fraction of the move is
made.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import (
    FloatArray,
    Footprint,
    integrate_arc,
    points_in_polygon,
    segment_segment_distances,
    signed_point_polygon_distances,
    to_local,
)
from .walls import WallIndex


def footprint_gaps(
    pose: FloatArray, footprint: Footprint, segments: FloatArray, discs: FloatArray
) -> tuple[FloatArray, FloatArray]:
    """Gaps of the footprint at ``pose (3,)`` to each segment ``(M, 4)`` and each disc ``(N, 3)`` ``(x, y, r)``.

    Returns ``(segment_gaps (M,), disc_gaps (N,))``; a polygon footprint reports a small negative gap
    (no depth) when a segment end or a disc centre lies inside it.
    """
    p = np.asarray(pose, dtype=float).reshape(3)
    seg = np.asarray(segments, dtype=float).reshape(-1, 4)
    dsc = np.asarray(discs, dtype=float).reshape(-1, 3)
    if footprint.is_disc:
        r = footprint.radius
        if seg.shape[0]:
            a = seg[:, :2]
            ab = seg[:, 2:] - a
            len2 = np.einsum("ij,ij->i", ab, ab)
            with np.errstate(invalid="ignore", divide="ignore"):
                t = ((p[:2] - a) * ab).sum(axis=1) / len2
            t = np.where(len2 > 0.0, np.clip(t, 0.0, 1.0), 0.0)
            c = a + t[:, None] * ab
            sg = np.hypot(c[:, 0] - p[0], c[:, 1] - p[1]) - r
        else:
            sg = np.zeros(0)
        dg = np.hypot(dsc[:, 0] - p[0], dsc[:, 1] - p[1]) - r - dsc[:, 2]
        return np.asarray(sg), np.asarray(dg)
    poly = footprint.vertices
    edges = np.concatenate([poly, np.roll(poly, -1, axis=0)], axis=1)
    if seg.shape[0]:
        a = to_local(p, seg[:, :2])
        b = to_local(p, seg[:, 2:])
        local = np.concatenate([a, b], axis=1)
        sg = segment_segment_distances(local, edges).min(axis=1)
        inside = points_in_polygon(a, poly) | points_in_polygon(b, poly)
        sg = np.where(inside, -1e-9, sg)
    else:
        sg = np.zeros(0)
    dg = signed_point_polygon_distances(to_local(p, dsc[:, :2]), poly) - dsc[:, 2] if dsc.shape[0] else np.zeros(0)
    return np.asarray(sg), np.asarray(dg)


@dataclass(frozen=True)
class MoveResult:
    """A move: the new pose ``(3,)``, the velocity actually made good ``(v, omega)`` and whether it was
    blocked (corrected) by a contact."""

    pose: FloatArray
    v: float
    omega: float
    blocked: bool


class ChairBody:
    """Moves a footprint among walls (through a :class:`WallIndex`) and people's body discs."""

    def __init__(self, footprint: Footprint, walls: WallIndex) -> None:
        self.footprint = footprint
        self.walls = walls

    def near_segments(self, pose: FloatArray) -> tuple[FloatArray, np.ndarray]:
        """Wall segments near ``pose`` ``(K, 4)`` and their rows in the index (sentinel included)."""
        rows = np.unique(self.walls.candidates(np.asarray(pose, dtype=float)[None, :2])[0])
        return self.walls.segments[rows], rows

    def gaps(self, pose: FloatArray, discs: FloatArray) -> tuple[FloatArray, np.ndarray, FloatArray]:
        """``(wall gaps (K,), their segment rows (K,), disc gaps (N,))`` at ``pose``."""
        seg, rows = self.near_segments(pose)
        sg, dg = footprint_gaps(pose, self.footprint, seg, discs)
        return sg, rows, dg

    def _min_gap(self, pose: FloatArray, segments: FloatArray, discs: FloatArray) -> float:
        sg, dg = footprint_gaps(pose, self.footprint, segments, discs)
        return float(min(sg.min(initial=np.inf), dg.min(initial=np.inf)))

    def move(self, pose: FloatArray, v: float, omega: float, dt: float, discs: FloatArray) -> MoveResult:
        """Hold ``(v, omega)`` for ``dt`` s from ``pose`` among ``discs (N, 3)``; motion into contact is removed.

        The walls near the start pose are the candidates for the whole move: the index's reach covers
        the footprint plus more than one step of travel.
        """
        p0 = np.asarray(pose, dtype=float).reshape(3)
        seg, _ = self.near_segments(p0)
        dsc = np.asarray(discs, dtype=float).reshape(-1, 3)
        if dsc.shape[0]:
            # Only bodies that one step could reach matter.
            reach = self.footprint.bounding_radius + abs(v) * dt + 0.5
            dsc = dsc[np.hypot(dsc[:, 0] - p0[0], dsc[:, 1] - p0[1]) - dsc[:, 2] < reach]
        cand = integrate_arc(p0, v, omega, dt)
        g1 = self._min_gap(cand, seg, dsc)
        if g1 >= 0.0:
            return self._result(p0, cand, dt, blocked=False)
        # Already overlapping (a person walked into the chair): any move that does not deepen it is fine.
        floor = min(0.0, self._min_gap(p0, seg, dsc))
        if g1 >= floor - 1e-12:
            return self._result(p0, cand, dt, blocked=False)
        if self.footprint.is_disc:
            pushed = self._push_out(cand, seg, dsc)
            if pushed is not None and self._min_gap(pushed, seg, dsc) >= floor - 1e-9:
                return self._result(p0, pushed, dt, blocked=True)
        lo, hi = 0.0, 1.0
        for _ in range(12):
            mid = 0.5 * (lo + hi)
            if self._min_gap(integrate_arc(p0, v * mid, omega * mid, dt), seg, dsc) >= floor:
                lo = mid
            else:
                hi = mid
        return self._result(p0, integrate_arc(p0, v * lo, omega * lo, dt), dt, blocked=True)

    def _push_out(self, pose: FloatArray, seg: FloatArray, dsc: FloatArray) -> FloatArray | None:
        """Push a disc footprint out of every overlapped wall and disc along the normals (3 passes)."""
        p = pose.copy()
        r = self.footprint.radius
        for _ in range(3):
            moved = False
            a = seg[:, :2]
            ab = seg[:, 2:] - a
            len2 = np.einsum("ij,ij->i", ab, ab)
            with np.errstate(invalid="ignore", divide="ignore"):
                t = ((p[:2] - a) * ab).sum(axis=1) / len2
            t = np.where(len2 > 0.0, np.clip(t, 0.0, 1.0), 0.0)
            c = a + t[:, None] * ab
            d = p[:2] - c
            dist = np.hypot(d[:, 0], d[:, 1])
            for k in np.nonzero(dist < r)[0]:
                if dist[k] < 1e-9:
                    return None
                p[:2] = c[k] + d[k] / dist[k] * r
                moved = True
            if dsc.shape[0]:
                dd = p[:2] - dsc[:, :2]
                dist = np.hypot(dd[:, 0], dd[:, 1])
                reach = r + dsc[:, 2]
                for k in np.nonzero(dist < reach)[0]:
                    if dist[k] < 1e-9:
                        return None
                    p[:2] = dsc[k, :2] + dd[k] / dist[k] * reach[k]
                    moved = True
            if not moved:
                return p
        return p

    @staticmethod
    def _result(p0: FloatArray, p1: FloatArray, dt: float, *, blocked: bool) -> MoveResult:
        dx, dy = p1[0] - p0[0], p1[1] - p0[1]
        v = float((dx * np.cos(p0[2]) + dy * np.sin(p0[2])) / dt)
        w = float(np.angle(np.exp(1j * (p1[2] - p0[2]))) / dt)
        return MoveResult(np.asarray(p1, dtype=float), v, w, blocked)


__all__ = ["ChairBody", "MoveResult", "footprint_gaps"]
