"""Readers of recorded data: pedestrian trajectories (ETH/UCY) and group files.

The perception issue adds ROS 1 bags, CARMEN logs and csm JSON logs here.
"""

from .trajectories import DataFormatError, Track, TrajectorySet, read_groups, read_trajectories

__all__ = ["DataFormatError", "Track", "TrajectorySet", "read_groups", "read_trajectories"]
