"""Ray casting against segments and circles (a 2D laser's kernel): ranges in metres, ``inf`` for no hit."""

from __future__ import annotations

import numpy as np

from ._types import FloatArray


def ray_segment_ranges(origin: FloatArray, angles: FloatArray, segments: FloatArray) -> FloatArray:
    """Distance ``(R,)`` along each ray from ``origin (2,)`` at world ``angles (R,)`` to the first segment
    ``(M, 4)`` hit; ``inf`` when none is hit."""
    o = np.asarray(origin, dtype=float).reshape(2)
    a = np.asarray(angles, dtype=float).reshape(-1)
    s = np.asarray(segments, dtype=float).reshape(-1, 4)
    if s.shape[0] == 0:
        return np.full(a.size, np.inf)
    dx, dy = np.cos(a)[:, None], np.sin(a)[:, None]
    px, py = s[None, :, 0] - o[0], s[None, :, 1] - o[1]
    ex, ey = s[None, :, 2] - s[None, :, 0], s[None, :, 3] - s[None, :, 1]
    denom = dx * ey - dy * ex
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (px * ey - py * ex) / denom  # along the ray
        u = (px * dy - py * dx) / denom  # along the segment
    hit = (denom != 0.0) & (t >= 0.0) & (u >= 0.0) & (u <= 1.0)
    return np.asarray(np.where(hit, t, np.inf).min(axis=1))


def ray_circle_ranges(origin: FloatArray, angles: FloatArray, centers: FloatArray, radii: FloatArray) -> FloatArray:
    """Distance ``(R,)`` along each ray from ``origin (2,)`` to the first circle ``(C, 2)``, ``(C,)`` hit
    from outside; ``inf`` when none is hit (a ray starting inside a circle does not see it)."""
    o = np.asarray(origin, dtype=float).reshape(2)
    a = np.asarray(angles, dtype=float).reshape(-1)
    c = np.asarray(centers, dtype=float).reshape(-1, 2)
    r = np.asarray(radii, dtype=float).reshape(-1)
    if c.shape[0] == 0:
        return np.full(a.size, np.inf)
    dx, dy = np.cos(a)[:, None], np.sin(a)[:, None]
    cx, cy = c[None, :, 0] - o[0], c[None, :, 1] - o[1]
    proj = cx * dx + cy * dy
    d2 = cx * cx + cy * cy - proj * proj
    inside = r[None, :] ** 2 - d2
    with np.errstate(invalid="ignore"):
        t = proj - np.sqrt(inside)
    hit = (inside >= 0.0) & (t >= 0.0)
    return np.asarray(np.where(hit, t, np.inf).min(axis=1))


__all__ = ["ray_circle_ranges", "ray_segment_ranges"]
