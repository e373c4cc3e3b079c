"""Synthetic laser returns with known answers: rays against circles (legs, poles) and segments (walls).

Used by the tests (scans whose legs, people and poses are known exactly) and by the leg-model
training, which inserts synthetic leg pairs into real people-free scans to widen the few real
positive examples (see ``train_legs``). Kernels are vectorised over beams and shapes; ``inf``
means no hit.
"""

from __future__ import annotations

import numpy as np

from ..geometry import FloatArray


def ray_circle_ranges(angles: FloatArray, centers: FloatArray, radii: FloatArray) -> FloatArray:
    """``(N,)`` range (m) along each ray from the origin at ``angles (N,)`` (rad) to the nearest of the
    circles ``centers (K, 2)``, ``radii (K,)`` (m); ``inf`` where a ray hits none (or starts inside)."""
    a = np.asarray(angles, dtype=float)
    c = np.asarray(centers, dtype=float).reshape(-1, 2)
    r = np.asarray(radii, dtype=float).reshape(-1)
    if c.shape[0] == 0:
        return np.full(a.shape, np.inf)
    d = np.stack([np.cos(a), np.sin(a)], axis=-1)  # (N, 2)
    b = d @ c.T  # (N, K) projection of each centre on each ray
    cc = (c**2).sum(axis=1) - r**2  # (K,)
    disc = b**2 - cc
    with np.errstate(invalid="ignore"):
        t = b - np.sqrt(disc)
    hit = (disc >= 0.0) & (t > 0.0) & (cc > 0.0)
    return np.asarray(np.where(hit, t, np.inf).min(axis=1))


def ray_segment_ranges(angles: FloatArray, segments: FloatArray) -> FloatArray:
    """``(N,)`` range (m) along rays from the origin at ``angles (N,)`` to the nearest of ``segments
    (K, 4)`` = ``(x0, y0, x1, y1)``; ``inf`` where none is hit."""
    a = np.asarray(angles, dtype=float)
    s = np.asarray(segments, dtype=float).reshape(-1, 4)
    if s.shape[0] == 0:
        return np.full(a.shape, np.inf)
    dx, dy = np.cos(a)[:, None], np.sin(a)[:, None]
    p0, e = s[:, :2], s[:, 2:] - s[:, :2]
    den = dx * e[:, 1] - dy * e[:, 0]  # cross(d, e)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (p0[:, 0] * e[:, 1] - p0[:, 1] * e[:, 0]) / den  # distance along the ray
        u = (p0[:, 0] * dy - p0[:, 1] * dx) / den  # position along the segment
    hit = (np.abs(den) > 1e-12) & (t > 0.0) & (u >= 0.0) & (u <= 1.0)
    return np.asarray(np.where(hit, t, np.inf).min(axis=1))


def leg_pair(
    rng: np.random.Generator,
    distance: tuple[float, float] = (0.5, 5.0),
    bearing: tuple[float, float] = (-np.pi, np.pi),
    radius: tuple[float, float] = (0.045, 0.09),
    spread: tuple[float, float] = (0.1, 0.45),
) -> tuple[FloatArray, FloatArray]:
    """A random person as two leg circles: ``centers (2, 2)`` (m) and ``radii (2,)`` (m).

    The person stands at a distance and bearing drawn uniformly from the ranges given; the legs are
    ``spread`` apart (centre to centre) along a random direction, never overlapping.
    """
    rho = rng.uniform(*distance)
    phi = rng.uniform(*bearing)
    mid = rho * np.array([np.cos(phi), np.sin(phi)])
    radii = rng.uniform(*radius, size=2)
    gap = max(rng.uniform(*spread), float(radii.sum()) + 0.01)
    psi = rng.uniform(-np.pi, np.pi)
    half = 0.5 * gap * np.array([np.cos(psi), np.sin(psi)])
    return np.stack([mid - half, mid + half]), radii


__all__ = ["leg_pair", "ray_circle_ranges", "ray_segment_ranges"]
