"""Angle wrapping. Angles are in radians; the wrapped range is (-pi, pi]."""

from __future__ import annotations

from typing import overload

import numpy as np

from ._types import ArrayLike, FloatArray

_TWO_PI = 2.0 * np.pi


@overload
def wrap_angle(angle: float) -> float: ...
@overload
def wrap_angle(angle: FloatArray) -> FloatArray: ...
def wrap_angle(angle: float | FloatArray) -> float | FloatArray:
    """Wrap ``angle`` (rad, any shape) to (-pi, pi].

    ``pi`` stays ``pi`` and ``-pi`` becomes ``pi``, so the result is unique for every direction.
    """
    wrapped = np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), _TWO_PI)
    if np.ndim(wrapped) == 0:
        return float(wrapped)
    return wrapped


def angle_diff(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Signed smallest rotation from ``b`` to ``a``: ``wrap(a - b)`` (rad), broadcast."""
    return np.asarray(wrap_angle(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)))


__all__ = ["angle_diff", "wrap_angle"]
