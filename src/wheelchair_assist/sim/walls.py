"""Walls as segments and a uniform-grid index of the segments near any point.

The index lets the social-force model and the chair's contact check look only at nearby walls: a
query costs the same whatever the total wall length. Segments are rows ``(x0, y0, x1, y1)`` in metres.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..geometry import FloatArray, IntArray, point_segment_distances

# A degenerate segment far away pads the candidate table, so queries need no mask.
_FAR = 1.0e9


@dataclass(frozen=True, eq=False)
class Walls:
    """Wall segments ``(M, 4)``, the object each belongs to ``owner (M,)`` and the objects' names."""

    segments: FloatArray = field(default_factory=lambda: np.zeros((0, 4)))
    owner: IntArray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    names: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        seg = np.asarray(self.segments, dtype=float).reshape(-1, 4)
        own = np.asarray(self.owner, dtype=np.int64).reshape(-1)
        if own.size != seg.shape[0]:
            raise ValueError(f"walls: {seg.shape[0]} segments but {own.size} owners")
        if own.size and (own.min() < 0 or own.max() >= len(self.names)):
            raise ValueError("walls: an owner index has no name")
        object.__setattr__(self, "segments", seg)
        object.__setattr__(self, "owner", own)

    def __len__(self) -> int:
        return int(self.segments.shape[0])

    @property
    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, ymin, xmax, ymax)`` of the segments (a unit box at the origin when empty)."""
        if len(self) == 0:
            return (-1.0, -1.0, 1.0, 1.0)
        xs = self.segments[:, [0, 2]]
        ys = self.segments[:, [1, 3]]
        return float(xs.min()), float(ys.min()), float(xs.max()), float(ys.max())


def polyline_segments(points: FloatArray, closed: bool = False) -> FloatArray:
    """Segments ``(K - 1, 4)`` (or ``(K, 4)`` when ``closed``) joining the vertices ``(K, 2)`` in order."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    if closed:
        q = np.roll(p, -1, axis=0)
        return np.concatenate([p, q], axis=1)
    return np.concatenate([p[:-1], p[1:]], axis=1)


class WallIndex:
    """Candidate wall segments within ``cutoff`` m of a point, from a uniform grid of ``cell`` m.

    Each cell stores the segments within ``cutoff`` of any point of the cell (a superset test by the
    cell's circumscribed disc), padded to the fullest cell with a far-away sentinel. A query of ``N``
    points is one table look-up: ``(N, K)`` segment rows, ``K`` the densest cell's count.
    """

    def __init__(self, segments: FloatArray, cutoff: float, cell: float = 1.0) -> None:
        if not (cutoff > 0 and cell > 0):
            raise ValueError("WallIndex: cutoff and cell must be > 0 m")
        seg = np.asarray(segments, dtype=float).reshape(-1, 4)
        self.cutoff = float(cutoff)
        self.cell = float(cell)
        self.segments = np.concatenate([seg, np.full((1, 4), _FAR)], axis=0)
        self.sentinel = seg.shape[0]
        if seg.shape[0]:
            lo = np.minimum(seg[:, :2], seg[:, 2:]).min(axis=0)
            hi = np.maximum(seg[:, :2], seg[:, 2:]).max(axis=0)
        else:
            lo, hi = np.zeros(2), np.zeros(2)
        margin = self.cutoff + self.cell
        self.origin = lo - margin
        self.shape = tuple(int(n) for n in np.ceil((hi + margin - self.origin) / self.cell).astype(int) + 1)
        nx, ny = self.shape
        ix, iy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
        centres = self.origin + (np.stack([ix.ravel(), iy.ravel()], axis=1) + 0.5) * self.cell
        reach = self.cutoff + self.cell * math.sqrt(0.5)
        if seg.shape[0]:
            near = np.zeros((centres.shape[0], seg.shape[0]), dtype=bool)
            for start in range(0, centres.shape[0], 4096):  # bounded memory at build time
                block = centres[start : start + 4096]
                near[start : start + 4096] = point_segment_distances(block, seg) <= reach
            counts = near.sum(axis=1)
        else:
            near = np.zeros((centres.shape[0], 0), dtype=bool)
            counts = np.zeros(centres.shape[0], dtype=int)
        k = max(1, int(counts.max()) if counts.size else 1)
        table = np.full((centres.shape[0], k), self.sentinel, dtype=np.int64)
        rows, cols = np.nonzero(near)
        # Position of each hit within its row: rank among the row's hits.
        rank = np.arange(rows.size) - np.searchsorted(rows, rows)
        table[rows, rank] = cols
        self.table = table

    @property
    def width(self) -> int:
        """Candidates per query point (the densest cell's count)."""
        return int(self.table.shape[1])

    def candidates(self, points: FloatArray) -> IntArray:
        """Segment rows ``(N, K)`` near each point ``(N, 2)``; padding rows point to the sentinel."""
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        idx = np.floor((p - self.origin) / self.cell).astype(np.int64)
        ix = np.minimum(np.maximum(idx[:, 0], 0), self.shape[0] - 1)
        iy = np.minimum(np.maximum(idx[:, 1], 0), self.shape[1] - 1)
        return np.asarray(self.table[ix * self.shape[1] + iy])

    def nearest(self, points: FloatArray) -> tuple[FloatArray, FloatArray, IntArray]:
        """Closest points ``(N, K, 2)``, distances ``(N, K)`` (m) and rows ``(N, K)`` of the candidates.

        Padding candidates are ~1e9 m away. Distances beyond ``cutoff`` may appear (the cell test is a
        superset); callers weight them by distance anyway.
        """
        p = np.asarray(points, dtype=float).reshape(-1, 2)
        rows = self.candidates(p)
        s = self.segments[rows]  # (N, K, 4)
        a = s[..., :2]
        ab = s[..., 2:] - a
        len2 = np.einsum("nkj,nkj->nk", ab, ab)
        ap = p[:, None, :] - a
        with np.errstate(invalid="ignore", divide="ignore"):
            t = np.einsum("nkj,nkj->nk", ap, ab) / len2
        t = np.where(len2 > 0.0, np.clip(t, 0.0, 1.0), 0.0)
        closest = a + t[..., None] * ab
        d = p[:, None, :] - closest
        return closest, np.hypot(d[..., 0], d[..., 1]), rows


__all__ = ["WallIndex", "Walls", "polyline_segments"]
