"""The chair's footprint: a disc (default) or a polygon in the chair frame, and its clearances.

Clearance is the gap (m) between the footprint at a pose and some geometry: positive when apart,
zero when touching, negative when overlapping (for a polygon footprint, negative inside without depth).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ._types import ArrayLike, FloatArray
from .distances import (
    point_segment_distances,
    points_in_polygon,
    points_in_polygons,
    polygon_edges,
    polygons_array,
    polygons_edges,
    segment_segment_distances,
    signed_point_polygon_distances,
)
from .se2 import to_local, transform_points


@dataclass(frozen=True)
class Footprint:
    """A disc of ``radius`` (m) centred on the chair, or a ``polygon`` ``(K, 2)`` in the chair frame."""

    radius: float = 0.45
    polygon: tuple[tuple[float, float], ...] | None = None

    def __post_init__(self) -> None:
        if not np.isfinite(self.radius) or self.radius <= 0.0:
            raise ValueError(f"footprint radius must be a positive number of metres, got {self.radius!r}")
        if self.polygon is not None:
            poly = np.asarray(self.polygon, dtype=float)
            if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 3 or not np.isfinite(poly).all():
                raise ValueError("footprint polygon must be three or more finite (x, y) vertices")

    @property
    def is_disc(self) -> bool:
        return self.polygon is None

    @property
    def vertices(self) -> FloatArray:
        """Polygon vertices ``(K, 2)`` in the chair frame (a 24-gon circumscribing the disc)."""
        if self.polygon is not None:
            return np.asarray(self.polygon, dtype=float)
        a = np.linspace(0.0, 2.0 * np.pi, 24, endpoint=False)
        r = self.radius / np.cos(np.pi / 24)
        return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)

    @property
    def bounding_radius(self) -> float:
        """Radius (m) of the smallest disc about the chair's origin that holds the footprint."""
        if self.polygon is None:
            return self.radius
        return float(np.hypot(*np.asarray(self.polygon, dtype=float).T).max())

    def outline(self, pose: ArrayLike) -> FloatArray:
        """The footprint's outline ``(K, 2)`` in the world at ``pose``."""
        return transform_points(pose, self.vertices)

    # -- clearances ---------------------------------------------------------------------------------

    def clearance_points(self, poses: ArrayLike, points: ArrayLike) -> FloatArray:
        """Gap ``(P,)`` from the footprint at each pose ``(P, 3)`` to the nearest of ``points (N, 2)``."""
        p = np.asarray(poses, dtype=float).reshape(-1, 3)
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if pts.shape[0] == 0:
            return np.full(p.shape[0], np.inf)
        if self.polygon is None:
            d = np.hypot(pts[None, :, 0] - p[:, None, 0], pts[None, :, 1] - p[:, None, 1])
            return np.asarray(d.min(axis=1) - self.radius)
        poly = self.vertices
        return np.array([signed_point_polygon_distances(to_local(q, pts), poly).min() for q in p])

    def clearance_segments(self, poses: ArrayLike, segments: ArrayLike) -> FloatArray:
        """Gap ``(P,)`` from the footprint at each pose ``(P, 3)`` to the nearest segment ``(M, 4)``."""
        p = np.asarray(poses, dtype=float).reshape(-1, 3)
        seg = np.asarray(segments, dtype=float).reshape(-1, 4)
        if seg.shape[0] == 0:
            return np.full(p.shape[0], np.inf)
        if self.polygon is None:
            return np.asarray(point_segment_distances(p[:, :2], seg).min(axis=1) - self.radius)
        out = np.empty(p.shape[0])
        poly = self.vertices
        edges = polygon_edges(poly)
        for i, q in enumerate(p):
            a, b = to_local(q, seg[:, :2]), to_local(q, seg[:, 2:])
            local = np.concatenate([a, b], axis=1)
            inside = points_in_polygon(a, poly) | points_in_polygon(b, poly)
            d = segment_segment_distances(local, edges).min()
            out[i] = -1e-9 if inside.any() else d
        return out

    def clearance_regions(self, poses: ArrayLike, polygons: FloatArray | Sequence[FloatArray]) -> FloatArray:
        """Gap ``(P,)`` from the footprint to the nearest polygonal region (e.g. a social contour).

        ``polygons`` is ``(C, K, 2)`` or a list of ``(K, 2)``. Zero or less when the footprint touches or
        enters a region.
        """
        p = np.asarray(poses, dtype=float).reshape(-1, 3)
        polys = polygons_array(polygons)
        if polys.shape[0] == 0:
            return np.full(p.shape[0], np.inf)
        edges = polygons_edges(polys)
        inside = points_in_polygons(p[:, :2], polys).any(axis=1)
        if self.polygon is None:
            d = point_segment_distances(p[:, :2], edges).min(axis=1)
            return np.asarray(np.where(inside, -self.radius, d - self.radius))
        out = self.clearance_segments(p, edges)
        return np.asarray(np.where(inside, np.minimum(out, -1e-9), out))


__all__ = ["Footprint"]
