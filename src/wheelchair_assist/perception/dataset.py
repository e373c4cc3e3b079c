"""Labelled scans for training and evaluating the leg detector, and the held-out split.

A bag of positive examples (leg_tracker's ``*_extracted.bag``) has a scan topic and a label topic
(``geometry_msgs/PoseArray`` of leg centres, in the scan's frame) written just before each scan: a
scan takes the latest labels. A bag without the label topic is people-free: every cluster in it
is a negative.

The split is by contiguous blocks of scans, per topic: scan ``k`` (0-based, in recording order) is
held out when ``(k // block) % period == period - 1`` (the defaults, blocks of 8 scans and one block
in 3, hold out about a third). Neighbouring scans are nearly identical, so a random split would put
near copies of test scans into training.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..geometry import FloatArray, IntArray
from ..io.rosbag1 import LASER_SCAN, Bag, positions_from_msg, scan_from_msg
from .scan import LaserScan

SPLIT_BLOCK = 8
SPLIT_PERIOD = 3


@dataclass(frozen=True, eq=False)
class LabelledScan:
    """A scan, its leg labels ``(K, 2)`` (m, sensor frame; empty for a people-free scan), where it
    came from, its 0-based order on its topic, and whether it is a synthetic (augmented) copy."""

    scan: LaserScan
    labels: FloatArray
    source: str
    topic: str
    order: int
    positive: bool
    augmented: bool = False


def held_out(order: int, block: int = SPLIT_BLOCK, period: int = SPLIT_PERIOD) -> bool:
    """Whether scan number ``order`` (0-based, per topic) is in the held-out (test) part of the split."""
    return (order // block) % period == period - 1


def labelled_scans(
    bag: Bag, scan_topics: Sequence[str] | None = None, label_topic: str = "/leg_cluster_positions"
) -> Iterator[LabelledScan]:
    """The scans of ``bag`` with their labels; ``scan_topics=None`` takes every LaserScan topic.

    With ``label_topic`` in the bag, scans are positive examples (a scan before the first label
    message has no labels and is skipped); without it, every scan is people-free.
    """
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
        yield LabelledScan(scan, lab, bag.source, topic, k, positive)


def match_points(pred: FloatArray, truth: FloatArray, radius: float) -> tuple[IntArray, IntArray]:
    """One-to-one matches ``(pred_idx, truth_idx)`` within ``radius`` (m), minimising the summed distance."""
    if pred.shape[0] == 0 or truth.shape[0] == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    d = np.hypot(*(pred[:, None, :] - truth[None, :, :]).transpose(2, 0, 1))
    big = 1e9
    rows, cols = linear_sum_assignment(np.where(d <= radius, d, big))
    ok = d[rows, cols] <= radius
    return rows[ok].astype(np.int64), cols[ok].astype(np.int64)


__all__ = ["SPLIT_BLOCK", "SPLIT_PERIOD", "LabelledScan", "held_out", "labelled_scans", "match_points"]
