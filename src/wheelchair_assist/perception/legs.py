"""Leg detection in one scan and pairing of legs into people.

:class:`LegDetector` segments a :class:`~wheelchair_assist.perception.scan.LaserScan`, classifies each
cluster with a :class:`~wheelchair_assist.perception.classifier.LegClassifier` and pairs the legs:
two legs closer than ``pair_distance`` are one person at their midpoint (closest pairs first, by
:func:`pair_legs`); a leg left alone is a person only when its probability reaches
``single_leg_threshold`` (its other leg is hidden). Positions are in the sensor frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import FloatArray, IntArray
from .classifier import LegClassifier, default_classifier
from .config import LegDetectorConfig
from .features import Clusters, segment_scan
from .scan import LaserScan


@dataclass(frozen=True, eq=False)
class Detections:
    """What one scan shows: its clusters, the legs among them and the people they make.

    ``leg_xy (L, 2)`` (m, sensor frame), ``leg_prob (L,)``, ``leg_cluster (L,)`` (index into
    ``clusters``); ``people_xy (P, 2)``, ``people_conf (P,)`` (mean leg probability) and
    ``people_legs (P, 2)`` (indices into the legs, -1 for a missing second leg).
    """

    clusters: Clusters
    probability: FloatArray
    leg_xy: FloatArray
    leg_prob: FloatArray
    leg_cluster: IntArray
    people_xy: FloatArray
    people_conf: FloatArray
    people_legs: IntArray

    def candidates(self) -> tuple[FloatArray, FloatArray, np.ndarray]:
        """What a tracker takes: the people, then the legs in no person (too weak to be a person
        alone); positions ``(K, 2)``, confidences ``(K,)`` and whether each may start a track ``(K,)``."""
        in_person = np.zeros(self.n_legs, dtype=bool)
        idx = self.people_legs.ravel()
        in_person[idx[idx >= 0]] = True
        weak = np.flatnonzero(~in_person)
        xy = np.concatenate([self.people_xy, self.leg_xy[weak]])
        conf = np.concatenate([self.people_conf, self.leg_prob[weak]])
        start = np.concatenate([np.ones(self.n_people, dtype=bool), np.zeros(weak.size, dtype=bool)])
        return xy, conf, start

    @property
    def n_legs(self) -> int:
        return int(self.leg_xy.shape[0])

    @property
    def n_people(self) -> int:
        return int(self.people_xy.shape[0])


def pair_legs(xy: FloatArray, max_distance: float) -> IntArray:
    """Pairs ``(K, 2)`` (``i < j``) of the legs ``xy (L, 2)`` closer than ``max_distance`` (m).

    Greedy by distance: the closest two free legs pair first, so each leg is in at most one pair and
    mutually nearest legs always pair.
    """
    n = xy.shape[0]
    if n < 2:
        return np.zeros((0, 2), dtype=np.int64)
    ii, jj = np.triu_indices(n, k=1)
    d = np.hypot(*(xy[ii] - xy[jj]).T)
    order = np.argsort(d, kind="stable")
    used = np.zeros(n, dtype=bool)
    pairs = []
    for k in order[d[order] < max_distance]:
        i, j = int(ii[k]), int(jj[k])
        if not used[i] and not used[j]:
            used[i] = used[j] = True
            pairs.append((i, j))
    return np.array(pairs, dtype=np.int64).reshape(-1, 2)


class LegDetector:
    """Legs and people in a scan (see the module docstring)."""

    def __init__(self, cfg: LegDetectorConfig | None = None, classifier: LegClassifier | None = None) -> None:
        self.cfg = LegDetectorConfig() if cfg is None else cfg
        self.classifier: LegClassifier = default_classifier() if classifier is None else classifier

    @property
    def leg_threshold(self) -> float:
        """The configured threshold, else the classifier's own (``leg_threshold`` attribute), else 0.5."""
        if self.cfg.leg_threshold is not None:
            return self.cfg.leg_threshold
        return float(getattr(self.classifier, "leg_threshold", 0.5))

    def detect(self, scan: LaserScan) -> Detections:
        """Legs and people in ``scan`` (sensor frame)."""
        clusters = segment_scan(scan, self.cfg.segmentation)
        prob = self.classifier.leg_probability(clusters.features)
        return assemble(clusters, prob, self.leg_threshold, self.cfg)


def assemble(clusters: Clusters, prob: FloatArray, leg_threshold: float, cfg: LegDetectorConfig) -> Detections:
    """:class:`Detections` from clusters and their leg probabilities ``(C,)``: legs at or above
    ``leg_threshold``, paired into people (see the module docstring)."""
    leg_cluster = np.flatnonzero(prob >= leg_threshold).astype(np.int64)
    leg_xy, leg_prob = clusters.centroids[leg_cluster], prob[leg_cluster]
    pairs = pair_legs(leg_xy, cfg.pair_distance)
    paired = np.zeros(leg_xy.shape[0], dtype=bool)
    paired[pairs.ravel()] = True
    singles = np.flatnonzero(~paired & (leg_prob >= max(cfg.single_leg_threshold, leg_threshold)))
    people_legs = np.concatenate([pairs, np.stack([singles, np.full(singles.size, -1)], axis=1)]).astype(np.int64)
    p_xy = np.zeros((people_legs.shape[0], 2))
    p_conf = np.zeros(people_legs.shape[0])
    if pairs.size:
        p_xy[: len(pairs)] = 0.5 * (leg_xy[pairs[:, 0]] + leg_xy[pairs[:, 1]])
        p_conf[: len(pairs)] = 0.5 * (leg_prob[pairs[:, 0]] + leg_prob[pairs[:, 1]])
    if singles.size:
        p_xy[len(pairs) :] = leg_xy[singles]
        p_conf[len(pairs) :] = leg_prob[singles]
    return Detections(clusters, prob, leg_xy, leg_prob, leg_cluster, p_xy, p_conf, people_legs)


__all__ = ["Detections", "LegDetector", "assemble", "pair_legs"]
