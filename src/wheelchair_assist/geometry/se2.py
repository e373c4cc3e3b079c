"""SE(2) poses: pure kernels on arrays of shape ``(..., 3)`` = ``(x, y, theta)`` and a thin value class.

Positions in metres, headings in radians counter-clockwise from +x, wrapped to (-pi, pi].
``compose(a, b)`` is ``a * b``: the pose ``b`` expressed in frame ``a`` brought to the world.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._types import ArrayLike, FloatArray
from .angles import wrap_angle


def _as_poses(p: ArrayLike) -> FloatArray:
    arr = np.asarray(p, dtype=float)
    if arr.shape[-1:] != (3,):
        raise ValueError(f"poses must have shape (..., 3) = (x, y, theta), got {arr.shape}")
    return arr


def compose(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """``a * b`` for poses of shape ``(..., 3)`` (broadcast); result heading wrapped."""
    a_, b_ = _as_poses(a), _as_poses(b)
    c, s = np.cos(a_[..., 2]), np.sin(a_[..., 2])
    x = a_[..., 0] + c * b_[..., 0] - s * b_[..., 1]
    y = a_[..., 1] + s * b_[..., 0] + c * b_[..., 1]
    th = wrap_angle(a_[..., 2] + b_[..., 2])
    return np.stack(np.broadcast_arrays(x, y, th), axis=-1)


def inverse(p: ArrayLike) -> FloatArray:
    """Inverse pose, so that ``compose(inverse(p), p)`` is the identity; shape ``(..., 3)``."""
    p_ = _as_poses(p)
    c, s = np.cos(p_[..., 2]), np.sin(p_[..., 2])
    x = -(c * p_[..., 0] + s * p_[..., 1])
    y = s * p_[..., 0] - c * p_[..., 1]
    return np.stack([x, y, wrap_angle(-p_[..., 2])], axis=-1)


def between(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Pose of ``b`` in the frame of ``a``: ``inverse(a) * b``."""
    return compose(inverse(a), b)


def transform_points(pose: ArrayLike, points: ArrayLike) -> FloatArray:
    """Points ``(N, 2)`` given in the frame ``pose`` (shape ``(3,)``) expressed in the world; ``(N, 2)``."""
    p = _as_poses(pose)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    c, s = np.cos(p[2]), np.sin(p[2])
    rot = np.array([[c, -s], [s, c]])
    return np.asarray(pts @ rot.T + p[:2])


def to_local(pose: ArrayLike, points: ArrayLike) -> FloatArray:
    """World points ``(N, 2)`` expressed in the frame ``pose`` (shape ``(3,)``); ``(N, 2)``."""
    p = _as_poses(pose)
    pts = np.asarray(points, dtype=float).reshape(-1, 2) - p[:2]
    c, s = np.cos(p[2]), np.sin(p[2])
    rot = np.array([[c, s], [-s, c]])
    return np.asarray(pts @ rot.T)


@dataclass(frozen=True, slots=True)
class Pose:
    """A planar pose: position (m) and heading (rad, wrapped to (-pi, pi] on construction)."""

    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", float(self.x))
        object.__setattr__(self, "y", float(self.y))
        object.__setattr__(self, "theta", float(wrap_angle(float(self.theta))))

    @classmethod
    def from_array(cls, arr: ArrayLike) -> Pose:
        a = _as_poses(arr).reshape(3)
        return cls(float(a[0]), float(a[1]), float(a[2]))

    def as_array(self) -> FloatArray:
        """``(3,)`` array ``(x, y, theta)``."""
        return np.array([self.x, self.y, self.theta])

    @property
    def position(self) -> FloatArray:
        """``(2,)`` array ``(x, y)`` in metres."""
        return np.array([self.x, self.y])

    def compose(self, other: Pose) -> Pose:
        return Pose.from_array(compose(self.as_array(), other.as_array()))

    def __matmul__(self, other: Pose) -> Pose:
        return self.compose(other)

    def inverse(self) -> Pose:
        return Pose.from_array(inverse(self.as_array()))

    def transform_points(self, points: ArrayLike) -> FloatArray:
        return transform_points(self.as_array(), points)

    def to_local(self, points: ArrayLike) -> FloatArray:
        return to_local(self.as_array(), points)

    def is_finite(self) -> bool:
        return bool(np.isfinite([self.x, self.y, self.theta]).all())


__all__ = ["Pose", "between", "compose", "inverse", "to_local", "transform_points"]
