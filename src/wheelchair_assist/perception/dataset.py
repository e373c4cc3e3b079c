"""Labelled scans for training and evaluating the leg detector, and the held-out split.

A bag of positive examples (leg_tracker's ``*_extracted.bag``) has a scan topic and a label topic
(``geometry_msgs/PoseArray`` of leg centres, in the scan's frame) written just before each scan: a
scan takes the latest labels. A bag without the label topic is people-free: every cluster in it
is a negative.

**What the labels say.** leg_tracker's ``extract_positive_training_clusters`` labelled every one of
its clusters (points joined within 0.13 m, 3 or more: :func:`~.features.euclidean_clusters`) whose
centroid lies within an arc of the laser, +/- 15 degrees and 5 m (:data:`LABEL_ARC`; -15 to +10
degrees for ``positive_4``, :data:`LABEL_ARCS`, from its launch file), and kept only the scans with
at least one. Outside the arc nothing is labelled: what is there may be furniture, the labelled
person's other leg, or somebody else walking by (``positive_6`` shows a second person walking
beside the arc). The laser did not move during these recordings (the returns outside the arc stay
within 10 cm of their beam's median in 97-99.8% of the scans' beams), so each recording has a
**background**: each beam's median return (:func:`recording_background`). A cluster outside the arc
lying on the background is still there in most scans: the room (walls, furniture, the chair and
table legs the detector must reject); one in front of it is something that moved, unlabelled
(see :mod:`~wheelchair_assist.perception.legeval` for how each is scored).

Models are validated leaving one recording out at a time (``train_legs``): neighbouring scans of a
recording are nearly identical, so a split within a recording would put near copies of the test
scans into training.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial import cKDTree

from ..geometry import FloatArray, IntArray
from ..io.rosbag1 import LASER_SCAN, Bag, positions_from_msg, scan_from_msg
from .features import Clusters
from .scan import LaserScan, polar_to_points

#: The arc (least and greatest bearing rad, range m) in which leg_tracker's positive bags label every cluster.
LABEL_ARC: tuple[float, float, float] = (math.radians(-15.0), math.radians(15.0), 5.0)
#: Bags labelled in another arc (leg_tracker's ``extract_positive_training_clusters_res=0.33.launch``),
#: by the name leg_tracker gives them (found in the bag's file name).
LABEL_ARCS: dict[str, tuple[float, float, float]] = {
    "positive_4_extracted": (math.radians(-15.0), math.radians(10.0), 5.0),
}
#: A point within this distance (m) of a background point lies on the background.
BACKGROUND_TOLERANCE = 0.1
#: A recording has a background when at least this share of its returns lie on it (a still laser).
STILL_SHARE = 0.9


def label_arc_of(source: str) -> tuple[float, float, float]:
    """The arc in which the bag ``source`` (its path or name) labels every cluster."""
    name = Path(source).name
    for key, arc in LABEL_ARCS.items():
        if key in name:
            return arc
    return LABEL_ARC


@dataclass(frozen=True, eq=False)
class LabelledScan:
    """A scan, its leg labels ``(K, 2)`` (m, sensor frame; empty for a people-free scan), where it
    came from, its 0-based order on its topic, whether it is a synthetic (augmented) copy, the arc
    in which every cluster is labelled (``None``: the whole scan) and its recording's ``background``
    (``None``: none known, see the module docstring)."""

    scan: LaserScan
    labels: FloatArray
    source: str
    topic: str
    order: int
    positive: bool
    augmented: bool = False
    label_arc: tuple[float, float, float] | None = LABEL_ARC
    background: Background | None = None

    def in_label_arc(self, xy: FloatArray) -> np.ndarray:
        """``(N,)`` whether points ``xy (N, 2)`` (sensor frame) lie where every cluster is labelled
        (everywhere when the arc is unknown)."""
        if self.label_arc is None:
            return np.ones(xy.shape[0], dtype=bool)
        lo, hi, reach = self.label_arc
        bearing = np.arctan2(xy[:, 1], xy[:, 0])
        return (bearing > lo) & (bearing < hi) & (np.hypot(xy[:, 0], xy[:, 1]) < reach)

    def on_background(self, clusters: Clusters) -> np.ndarray:
        """``(C,)`` whether each cluster (of this scan) lies on the recording's background: at least
        half of its points within :data:`BACKGROUND_TOLERANCE` of it. All False without a background."""
        if self.background is None or clusters.size == 0:
            return np.zeros(clusters.size, dtype=bool)
        near = self.background.covers(clusters.points[clusters.members]).astype(float)
        return np.asarray(np.add.reduceat(near, clusters.offsets[:-1]) / clusters.sizes >= 0.5)


def labelled_scans(
    bag: Bag,
    scan_topics: Sequence[str] | None = None,
    label_topic: str = "/leg_cluster_positions",
    label_arc: tuple[float, float, float] | str | None = "bag",
) -> Iterator[LabelledScan]:
    """The scans of ``bag`` with their labels; ``scan_topics=None`` takes every LaserScan topic.

    With ``label_topic`` in the bag, scans are positive examples (a scan before the first label
    message has no labels and is skipped); without it, every scan is people-free. ``label_arc``:
    where the labels are complete (``"bag"``: :func:`label_arc_of` the bag; ``None``: the whole
    scan). No background (see :func:`labelled_recording`).
    """
    if label_arc == "bag":
        label_arc = label_arc_of(bag.source)
    assert not isinstance(label_arc, str)
    topics = list(scan_topics) if scan_topics else bag.topics_of_type(LASER_SCAN)
    positive = label_topic in bag.topics
    wanted = [*topics, label_topic] if positive else topics
    labels: FloatArray | None = None
    counts = dict.fromkeys(topics, 0)
    for topic, t, msg in bag.messages(wanted):
        if topic == label_topic:
            labels = positions_from_msg(msg)[2]
            continue
        if positive and labels is None:
            continue
        scan = LaserScan.from_raw(scan_from_msg(msg, t))
        k = counts[topic]
        counts[topic] = k + 1
        lab = labels if positive and labels is not None else np.zeros((0, 2))
        yield LabelledScan(scan, lab, bag.source, topic, k, positive, label_arc=label_arc)


@dataclass(frozen=True, eq=False)
class Background:
    """What a still laser saw in most scans of a recording: ``points (M, 2)`` (sensor frame, m),
    each beam's median return (see :func:`recording_background`)."""

    points: FloatArray

    @cached_property
    def tree(self) -> cKDTree:
        return cKDTree(self.points)

    def covers(self, xy: FloatArray) -> np.ndarray:
        """``(N,)`` whether points ``xy (N, 2)`` lie within :data:`BACKGROUND_TOLERANCE` of the background."""
        if xy.shape[0] == 0 or self.points.shape[0] == 0:
            return np.zeros(xy.shape[0], dtype=bool)
        d, _ = self.tree.query(xy, distance_upper_bound=BACKGROUND_TOLERANCE)
        return np.asarray(np.isfinite(d))


def recording_background(scans: Sequence[LabelledScan]) -> Background | None:
    """The background of ``scans`` (one laser's recording): each beam's median range over them, as
    points; ``None`` when fewer than :data:`STILL_SHARE` of the returns lie within
    :data:`BACKGROUND_TOLERANCE` of their beam's median (the laser moved), or with fewer than 10 scans."""
    if len(scans) < 10 or len({s.scan.n_beams for s in scans}) != 1:
        return None
    n = scans[0].scan.n_beams
    r = np.full((len(scans), n), np.nan)
    angle = np.full(n, np.nan)
    for k, s in enumerate(scans):
        r[k, s.scan.index] = s.scan.ranges
        angle[s.scan.index] = s.scan.angles
    seen = np.isfinite(r).any(axis=0)
    med = np.full(n, np.nan)
    med[seen] = np.nanmedian(r[:, seen], axis=0)
    valid = np.isfinite(r)
    with np.errstate(invalid="ignore"):
        on = np.abs(r - med) <= BACKGROUND_TOLERANCE
    if not valid.any() or on[valid].mean() < STILL_SHARE:
        return None
    return Background(polar_to_points(med[seen], angle[seen]))


def labelled_recording(
    bag: Bag, scan_topics: Sequence[str] | None = None, label_topic: str = "/leg_cluster_positions"
) -> list[LabelledScan]:
    """Every scan of ``bag`` (:func:`labelled_scans`), positive scans with their recording's
    background (per topic, :func:`recording_background`) when the laser stood still."""
    scans = list(labelled_scans(bag, scan_topics, label_topic))
    bgs: dict[str, Background | None] = {}
    for topic in dict.fromkeys(s.topic for s in scans):
        mine = [s for s in scans if s.topic == topic]
        bgs[topic] = recording_background(mine) if mine[0].positive else None
    return [replace(s, background=bgs[s.topic]) for s in scans]


@dataclass(frozen=True)
class LaserProfile:
    """How another laser would see a scan: Gaussian range noise of standard deviation ``noise`` (m),
    no return beyond ``range_max`` (m), a share ``dropout`` of the beams without return, and only
    every ``decimate``-th beam (a coarser angular step). With ``wall_gap`` ``(lo, hi)`` (m) the scan is
    also seen in a smaller room: a wall all round the laser at the farthest labelled leg's range (at
    least 1 m) plus a gap drawn in ``[lo, hi]``, which every beam that went farther (or returned
    nothing) now hits, as in a corridor, where people stand in front of walls rather than of open space."""

    name: str
    noise: float = 0.0
    range_max: float = math.inf
    dropout: float = 0.0
    decimate: int = 1
    wall_gap: tuple[float, float] | None = None


#: The other views the cross-validation also scores the held-out bags through (see ``train_legs``):
#: a short-range noisy laser like the outdoor bag's (5.6 m, 1.5 cm, 2% dropouts), one with half the
#: angular resolution, and the recording's laser in a smaller room (a wall 0.3-2 m behind the people:
#: the bags' people walk in open space, with no return or a far one beside their legs).
VALIDATION_PROFILES: tuple[LaserProfile, ...] = (
    LaserProfile("short-noisy", noise=0.015, range_max=5.6, dropout=0.02),
    LaserProfile("coarse", noise=0.01, decimate=2),
    LaserProfile("walled", noise=0.01, wall_gap=(0.3, 2.0)),
)


def walled(scan: LaserScan, wall: float, noise: float, rng: np.random.Generator) -> LaserScan:
    """``scan`` in a round room of radius ``wall`` (m): every beam's range at most ``wall`` (the wall's
    surface rough by Gaussian ``noise`` m, before any laser noise), the beams that returned nothing on
    the wall too."""
    wall = min(wall, scan.range_max)
    if scan.size == 0:
        return scan
    inc = scan.angle_increment
    angle0 = float(scan.angles[0]) - int(scan.index[0]) * inc
    ranges = wall + rng.normal(0.0, 1.0, scan.n_beams) * noise
    ranges[scan.index] = np.minimum(scan.ranges, ranges[scan.index])
    return replace(
        scan,
        ranges=ranges,
        angles=np.asarray(angle0 + inc * np.arange(scan.n_beams), dtype=np.float64),
        index=np.arange(scan.n_beams, dtype=np.int64),
        n_dropped=0,
    )


def as_seen_by(scan: LaserScan, profile: LaserProfile, rng: np.random.Generator, farthest: float = 0.0) -> LaserScan:
    """A copy of ``scan`` as the laser ``profile`` would give it (see :class:`LaserProfile`);
    ``farthest``: the range (m) of the scan's farthest labelled leg, which a wall stays behind."""
    if profile.wall_gap is not None:
        scan = walled(scan, max(farthest, 1.0) + float(rng.uniform(*profile.wall_gap)), profile.noise, rng)
    keep = scan.index % profile.decimate == 0
    r = scan.ranges[keep] + rng.normal(0.0, 1.0, int(keep.sum())) * profile.noise
    ok = (r <= profile.range_max) & (rng.random(r.size) >= profile.dropout) & (r > scan.range_min)
    index = scan.index[keep][ok] // profile.decimate
    n_beams = (scan.n_beams + profile.decimate - 1) // profile.decimate
    return LaserScan(
        ranges=r[ok],
        angles=scan.angles[keep][ok],
        index=index.astype(np.int64),
        n_beams=n_beams,
        n_dropped=n_beams - int(index.size),
        angle_increment=scan.angle_increment * profile.decimate,
        range_min=scan.range_min,
        range_max=min(scan.range_max, profile.range_max),
        stamp=scan.stamp,
        frame_id=scan.frame_id,
        sensor_pose=scan.sensor_pose,
    )


def random_profile(rng: np.random.Generator, max_noise: float = 0.02) -> LaserProfile:
    """A laser drawn at random for training copies: noise in ``[0, max_noise]`` m, a range limit in
    [4, 11] m, up to 5% dropouts, every beam (2 in 3) or every second beam (1 in 3), and in one copy
    of two a wall 0.3-3 m behind the farthest labelled leg (:class:`LaserProfile`)."""
    return LaserProfile(
        "random",
        noise=float(rng.uniform(0.0, max_noise)),
        range_max=float(rng.uniform(4.0, 11.0)),
        dropout=float(rng.uniform(0.0, 0.05)),
        decimate=int(rng.choice([1, 1, 2])),
        wall_gap=(0.3, 3.0) if rng.random() < 0.5 else None,
    )


def match_points(pred: FloatArray, truth: FloatArray, radius: float) -> tuple[IntArray, IntArray]:
    """One-to-one matches ``(pred_idx, truth_idx)`` within ``radius`` (m), minimising the summed distance."""
    if pred.shape[0] == 0 or truth.shape[0] == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    d = np.hypot(*(pred[:, None, :] - truth[None, :, :]).transpose(2, 0, 1))
    big = 1e9
    rows, cols = linear_sum_assignment(np.where(d <= radius, d, big))
    ok = d[rows, cols] <= radius
    return rows[ok].astype(np.int64), cols[ok].astype(np.int64)


__all__ = [
    "BACKGROUND_TOLERANCE",
    "LABEL_ARC",
    "LABEL_ARCS",
    "STILL_SHARE",
    "VALIDATION_PROFILES",
    "Background",
    "LabelledScan",
    "LaserProfile",
    "as_seen_by",
    "label_arc_of",
    "labelled_recording",
    "labelled_scans",
    "match_points",
    "random_profile",
    "recording_background",
]
