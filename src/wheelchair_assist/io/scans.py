"""A laser scan as a file records it, before any validation: :class:`RawScan`.

The readers of this package (ROS 1 bags, CARMEN logs, csm JSON logs) all give ``RawScan`` values;
``wheelchair_assist.perception.LaserScan.from_raw`` validates them (drops NaN, inf and out-of-range
ranges, with a count). Keeping the raw value here lets the readers stay below the perception layer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry import FloatArray


@dataclass(frozen=True, eq=False)
class RawScan:
    """One scan as recorded.

    ``ranges (N,)`` in metres, in beam order, possibly NaN, inf or outside ``[range_min, range_max]``.
    Beam ``i`` points at ``angle_min + i * angle_increment`` (rad, counter-clockwise from the sensor's
    +x) unless ``angles (N,)`` gives every beam's angle (csm logs do). ``stamp`` is the sensor time
    (s), ``t_record`` the time the container recorded it (bag time, s; NaN when unknown).
    ``pose (3,)`` is a pose the file stores with the scan (CARMEN's corrected pose, csm's true pose),
    ``odometry (3,)`` the odometry pose stored with it; NaN when absent.
    """

    ranges: FloatArray
    angle_min: float
    angle_increment: float
    range_min: float
    range_max: float
    stamp: float
    frame_id: str = ""
    t_record: float = math.nan
    angles: FloatArray | None = None
    pose: FloatArray | None = None
    odometry: FloatArray | None = None

    def beam_angles(self) -> FloatArray:
        """``(N,)`` angle of every beam (rad)."""
        if self.angles is not None:
            return np.asarray(self.angles, dtype=float)
        return self.angle_min + self.angle_increment * np.arange(np.asarray(self.ranges).size, dtype=float)


__all__ = ["RawScan"]
