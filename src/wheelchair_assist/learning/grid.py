"""An occupancy grid of a mapped environment: the walls of a scenario (or of a recording's map, or the
obstacle points a recording saw) rasterised, with the distance to the walls and the cells the chair's
centre can travel through. Cells are indexed row-major, ``flat = row * W + col``; row 0 is the lowest y.
"""

from __future__ import annotations

import base64
from dataclasses import dataclass, field

import numpy as np
from scipy import ndimage

from ..geometry import BoolArray, FloatArray, IntArray


@dataclass(frozen=True, eq=False)
class Grid:
    """``walls (H, W)``: cells a wall or an obstacle passes through; ``origin`` the lower-left corner
    (m), ``resolution`` the cell side (m). A cell is blocked for travel when its centre is closer than
    ``clearance`` (m) to a wall cell."""

    origin: tuple[float, float]
    resolution: float
    walls: BoolArray
    clearance: float = 0.3
    wall_distance: FloatArray = field(init=False)
    blocked: BoolArray = field(init=False)
    _nearest_free: IntArray = field(init=False)

    def __post_init__(self) -> None:
        w = np.asarray(self.walls, dtype=bool)
        if w.ndim != 2 or w.shape[0] < 2 or w.shape[1] < 2:
            raise ValueError(f"a grid needs a 2D wall array of at least 2 x 2 cells, got shape {w.shape}")
        if not (np.isfinite(self.resolution) and self.resolution > 0):
            raise ValueError(f"resolution must be > 0 m, got {self.resolution}")
        object.__setattr__(self, "walls", w)
        if w.any():
            dist = np.asarray(ndimage.distance_transform_edt(~w), dtype=float) * self.resolution
            dist = np.maximum(0.0, dist - 0.5 * self.resolution)
        else:
            dist = np.full(w.shape, np.inf)
        object.__setattr__(self, "wall_distance", dist)
        blocked = dist < self.clearance
        object.__setattr__(self, "blocked", blocked)
        if blocked.all():
            nearest = np.arange(w.size, dtype=np.int64)
        else:
            _, (ri, ci) = ndimage.distance_transform_edt(blocked, return_indices=True)
            nearest = (np.asarray(ri) * w.shape[1] + np.asarray(ci)).reshape(-1).astype(np.int64)
        object.__setattr__(self, "_nearest_free", nearest)

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.walls.shape[0]), int(self.walls.shape[1]))

    @property
    def size(self) -> int:
        return int(self.walls.size)

    @property
    def free(self) -> BoolArray:
        """``(N,)`` cells the chair's centre may be in."""
        return np.asarray(~self.blocked.reshape(-1))

    def centres(self) -> FloatArray:
        """``(N, 2)`` cell centres (m)."""
        h, w = self.shape
        rows, cols = np.divmod(np.arange(h * w), w)
        return np.stack(
            [self.origin[0] + (cols + 0.5) * self.resolution, self.origin[1] + (rows + 0.5) * self.resolution], axis=1
        )

    def cells(self, xy: FloatArray) -> IntArray:
        """Flat cell index ``(M,)`` of points ``(M, 2)``; -1 outside the grid."""
        p = np.asarray(xy, dtype=float).reshape(-1, 2)
        col = np.floor((p[:, 0] - self.origin[0]) / self.resolution)
        row = np.floor((p[:, 1] - self.origin[1]) / self.resolution)
        h, w = self.shape
        ok = np.isfinite(col) & np.isfinite(row) & (col >= 0) & (col < w) & (row >= 0) & (row < h)
        out = np.full(p.shape[0], -1, dtype=np.int64)
        out[ok] = row[ok].astype(np.int64) * w + col[ok].astype(np.int64)
        return out

    def snap(self, cells: IntArray) -> IntArray:
        """The nearest free cell of each cell (itself when free); -1 stays -1."""
        c = np.asarray(cells, dtype=np.int64)
        return np.where(c >= 0, self._nearest_free[np.maximum(c, 0)], -1)

    def free_cells(self, xy: FloatArray) -> IntArray:
        """:meth:`cells` snapped to free space, points outside clamped to the border first."""
        p = np.asarray(xy, dtype=float).reshape(-1, 2)
        h, w = self.shape
        eps = 1e-6 * self.resolution
        lo = np.array(self.origin) + eps
        hi = np.array(self.origin) + np.array([w, h]) * self.resolution - eps
        return self.snap(self.cells(np.clip(p, lo, hi)))

    def encode_walls(self) -> str:
        """The wall cells as base64 of their packed bits (row-major), for a profile file."""
        return base64.b64encode(np.packbits(self.walls.reshape(-1)).tobytes()).decode("ascii")

    @staticmethod
    def decode_walls(text: str, shape: tuple[int, int]) -> BoolArray:
        """The inverse of :meth:`encode_walls`; ``ValueError`` when ``text`` does not fit ``shape``."""
        try:
            raw = base64.b64decode(text.encode("ascii"), validate=True)
        except (ValueError, UnicodeEncodeError) as exc:
            raise ValueError(f"not base64: {exc}") from None
        n = int(shape[0]) * int(shape[1])
        if len(raw) != (n + 7) // 8:
            raise ValueError(f"{len(raw)} bytes do not fit a {shape[0]} x {shape[1]} grid ({(n + 7) // 8} bytes)")
        bits = np.unpackbits(np.frombuffer(raw, dtype=np.uint8))[:n]
        return np.asarray(bits.astype(bool).reshape(int(shape[0]), int(shape[1])))


def _bounds_grid(lo: FloatArray, hi: FloatArray, resolution: float) -> tuple[tuple[float, float], tuple[int, int]]:
    size = np.maximum(np.ceil((hi - lo) / resolution).astype(int), 2)
    return (float(lo[0]), float(lo[1])), (int(size[1]), int(size[0]))


def grid_from_segments(
    segments: FloatArray,
    resolution: float = 0.25,
    clearance: float = 0.3,
    margin: float = 0.5,
    bounds: tuple[float, float, float, float] | None = None,
) -> Grid:
    """Rasterise wall segments ``(M, 4)`` (``x0, y0, x1, y1``, m) onto a grid covering them (or
    ``bounds = (xmin, ymin, xmax, ymax)``) plus ``margin``."""
    seg = np.asarray(segments, dtype=float).reshape(-1, 4)
    seg = seg[np.isfinite(seg).all(axis=1)]
    if bounds is None:
        if seg.shape[0] == 0:
            raise ValueError("no wall segments to make a grid of (and no bounds given)")
        pts = seg.reshape(-1, 2)
        lo, hi = pts.min(axis=0) - margin, pts.max(axis=0) + margin
    else:
        lo, hi = np.array(bounds[:2], dtype=float) - margin, np.array(bounds[2:], dtype=float) + margin
    origin, shape = _bounds_grid(lo, hi, resolution)
    walls = np.zeros(shape, dtype=bool)
    if seg.shape[0]:
        length = np.hypot(seg[:, 2] - seg[:, 0], seg[:, 3] - seg[:, 1])
        n = np.maximum(2, np.ceil(length / (0.25 * resolution)).astype(int) + 1)
        pts_list = [np.linspace(s[:2], s[2:], k) for s, k in zip(seg, n, strict=True)]
        pts = np.concatenate(pts_list, axis=0)
        _mark(walls, pts, origin, resolution)
    return Grid(origin, resolution, walls, clearance)


def grid_from_points(
    points: FloatArray,
    resolution: float = 0.25,
    clearance: float = 0.3,
    min_hits: int = 2,
    margin: float = 0.5,
    include: FloatArray | None = None,
) -> Grid:
    """A grid whose wall cells hold at least ``min_hits`` of the obstacle ``points (N, 2)`` (a laser's
    returns in the world frame), covering them and the ``include (K, 2)`` points (trajectories)."""
    p = np.asarray(points, dtype=float).reshape(-1, 2)
    p = p[np.isfinite(p).all(axis=1)]
    extra = np.zeros((0, 2)) if include is None else np.asarray(include, dtype=float).reshape(-1, 2)
    allp = np.concatenate([p, extra[np.isfinite(extra).all(axis=1)]], axis=0)
    if allp.shape[0] == 0:
        raise ValueError("no obstacle points to make a grid of")
    lo, hi = allp.min(axis=0) - margin, allp.max(axis=0) + margin
    origin, shape = _bounds_grid(lo, hi, resolution)
    counts = np.zeros(shape, dtype=np.int64)
    col = np.floor((p[:, 0] - origin[0]) / resolution).astype(int)
    row = np.floor((p[:, 1] - origin[1]) / resolution).astype(int)
    ok = (col >= 0) & (col < shape[1]) & (row >= 0) & (row < shape[0])
    np.add.at(counts, (row[ok], col[ok]), 1)
    return Grid(origin, resolution, counts >= min_hits, clearance)


def _mark(walls: BoolArray, pts: FloatArray, origin: tuple[float, float], resolution: float) -> None:
    col = np.floor((pts[:, 0] - origin[0]) / resolution).astype(int)
    row = np.floor((pts[:, 1] - origin[1]) / resolution).astype(int)
    ok = (col >= 0) & (col < walls.shape[1]) & (row >= 0) & (row < walls.shape[0])
    walls[row[ok], col[ok]] = True


__all__ = ["Grid", "grid_from_points", "grid_from_segments"]
