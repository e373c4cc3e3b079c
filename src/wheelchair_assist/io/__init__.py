"""Readers of recorded data: pedestrian trajectories (ETH/UCY) and group files, ROS 1 bags, CARMEN
logs and csm JSON logs. Laser scans come out as :class:`RawScan` values, unvalidated."""

from .laserlogs import read_carmen, read_csm_log
from .rosbag1 import Bag, open_bag, pose2d_from_msg, positions_from_msg, read_odometry, scan_from_msg
from .scans import RawScan
from .trajectories import DataFormatError, Track, TrajectorySet, read_groups, read_trajectories

__all__ = [
    "Bag",
    "DataFormatError",
    "RawScan",
    "Track",
    "TrajectorySet",
    "open_bag",
    "pose2d_from_msg",
    "positions_from_msg",
    "read_carmen",
    "read_csm_log",
    "read_groups",
    "read_odometry",
    "read_trajectories",
    "scan_from_msg",
]
