"""From scans to the social model's scene: legs, people tracks in the world, groups.

:class:`PeoplePerception` is what a robot loop (or the ROS node) calls once per scan: it detects
legs and people in the scan, puts them in the world with the chair's pose, tracks them, finds the
groups among the confirmed tracks and returns a :class:`~wheelchair_assist.social.SocialScene`.
"""

from __future__ import annotations

import numpy as np

from ..config import SocialConfig
from ..geometry import FloatArray, compose, transform_points
from ..social import SocialScene
from .classifier import LegClassifier
from .config import PerceptionConfig
from .groups import GroupDetector
from .legs import Detections, LegDetector
from .scan import LaserScan
from .tracking import PeopleTracker


def rotate_vectors(theta: float, v: FloatArray) -> FloatArray:
    """``(N, 2)`` vectors ``v`` rotated by ``theta`` (rad)."""
    c, s = np.cos(theta), np.sin(theta)
    return np.stack([c * v[:, 0] - s * v[:, 1], s * v[:, 0] + c * v[:, 1]], axis=1)


class PeoplePerception:
    """Legs, tracks and groups from a stream of scans (see the module docstring)."""

    def __init__(
        self,
        cfg: PerceptionConfig | None = None,
        classifier: LegClassifier | None = None,
        social: SocialConfig | None = None,
    ) -> None:
        self.cfg = PerceptionConfig() if cfg is None else cfg
        self.social = SocialConfig() if social is None else social
        self.detector = LegDetector(self.cfg.legs, classifier)
        self.tracker = PeopleTracker(self.cfg.tracker)
        self.groups = GroupDetector(self.cfg.groups)
        self.last: Detections | None = None

    def update(self, scan: LaserScan, chair_pose: FloatArray, t: float | None = None) -> SocialScene:
        """The scene after ``scan`` taken with the chair at ``chair_pose (3,)`` (world) at time ``t``
        (s; the scan's stamp by default). The detector's displacement features take the sensor's
        motion between scans from this pose with ``legs.motion.ego_motion: pose``, else from scan
        matching (:mod:`~.motion`)."""
        sensor = compose(np.asarray(chair_pose, dtype=float), scan.sensor_pose)
        det = self.detector.detect(scan, sensor if self.cfg.legs.motion.ego_motion == "pose" else None)
        self.last = det
        xy, conf, start = det.candidates()
        world_xy = transform_points(sensor, xy)
        axes = rotate_vectors(sensor[2], det.candidate_axes())
        time = scan.stamp if t is None else t
        self.tracker.update(time, world_xy, conf, start, axes, sensor[:2])
        people = self.tracker.people()
        groups = self.groups.update(time, people)
        return SocialScene(tuple(people), tuple(groups), self.social)

    def reset(self) -> None:
        self.tracker.reset()
        self.detector.reset()
        self.groups = GroupDetector(self.cfg.groups)
        self.last = None


__all__ = ["PeoplePerception", "rotate_vectors"]
