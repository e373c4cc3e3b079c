"""Synthetic scans with known answers for the perception tests: rays against circles and walls."""

from __future__ import annotations

import numpy as np

from wheelchair_assist.perception.scan import LaserScan
from wheelchair_assist.perception.synthetic import ray_circle_ranges, ray_segment_ranges

#: A 6 x 4 m room around the sensor, as wall segments (x0, y0, x1, y1).
ROOM = np.array(
    [
        [-2.0, -2.0, 4.0, -2.0],
        [4.0, -2.0, 4.0, 2.0],
        [4.0, 2.0, -2.0, 2.0],
        [-2.0, 2.0, -2.0, -2.0],
        [1.0, 1.2, 2.0, 0.8],  # a slanted board, so that the room is not symmetric
        [2.5, -2.0, 2.5, -1.4],  # a pillar stub on the right wall
    ]
)


def synthetic_scan(
    circles: np.ndarray | None = None,
    radii: np.ndarray | None = None,
    walls: np.ndarray | None = None,
    *,
    n_beams: int = 720,
    fov: float = 1.5 * np.pi,
    range_max: float = 10.0,
    noise: float = 0.0,
    rng: np.random.Generator | None = None,
    pose: np.ndarray | None = None,
) -> LaserScan:
    """A scan from a sensor at ``pose (3,)`` (world; origin by default) of world ``circles (K, 2)``
    with ``radii (K,)`` and ``walls (W, 4)``; misses are ``inf`` (dropped as invalid)."""
    angles = np.linspace(-fov / 2, fov / 2, n_beams)
    p = np.zeros(3) if pose is None else np.asarray(pose, dtype=float)
    c, s = np.cos(p[2]), np.sin(p[2])
    rot = np.array([[c, s], [-s, c]])  # world to sensor
    r = np.full(n_beams, np.inf)
    if circles is not None and len(circles):
        local = (np.asarray(circles, dtype=float) - p[:2]) @ rot.T
        r = np.minimum(r, ray_circle_ranges(angles, local, np.asarray(radii, dtype=float)))
    if walls is not None and len(walls):
        w = np.asarray(walls, dtype=float)
        a = (w[:, :2] - p[:2]) @ rot.T
        b = (w[:, 2:] - p[:2]) @ rot.T
        r = np.minimum(r, ray_segment_ranges(angles, np.hstack([a, b])))
    if noise > 0.0:
        g = np.random.default_rng(0) if rng is None else rng
        r = r + g.normal(0.0, noise, n_beams)
    return LaserScan.from_ranges(r, angles, 0.05, range_max)


def person(center: tuple[float, float], spread: float = 0.3, radius: float = 0.06) -> tuple[np.ndarray, np.ndarray]:
    """Two leg circles side by side (along y) around ``center``."""
    cx, cy = center
    return np.array([[cx, cy - spread / 2], [cx, cy + spread / 2]]), np.array([radius, radius])
