"""Leg detection in one scan and pairing of legs into people.

:class:`LegDetector` segments a :class:`~wheelchair_assist.perception.scan.LaserScan`, classifies each
cluster with a :class:`~wheelchair_assist.perception.classifier.LegClassifier` and pairs the legs:
two legs closer than ``pair_distance`` are one person at their midpoint (closest pairs first, by
:func:`pair_legs`) when their mean probability reaches ``person_threshold``; a leg left alone is a
person only when its probability reaches ``single_leg_threshold`` (its other leg is hidden). A leg in
no person stays a weak leg, which the tracker may use to update a track but never to start one.
Positions are in the sensor frame.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..geometry import FloatArray, IntArray
from .classifier import LegClassifier, default_classifier
from .config import LegDetectorConfig, MotionConfig
from .features import Clusters, segment_scan
from .motion import MotionHistory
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

    def candidate_axes(self) -> FloatArray:
        """``(K, 2)`` for each of :meth:`candidates`: the vector from a person's first leg to the
        second (m), ``nan`` for a person seen with one leg and for the weak legs."""
        axes = np.full((self.n_people + self.n_legs - int((self.people_legs >= 0).sum()), 2), np.nan)
        two = np.flatnonzero((self.people_legs >= 0).all(axis=1))
        if two.size:
            i, j = self.people_legs[two, 0], self.people_legs[two, 1]
            axes[two] = self.leg_xy[j] - self.leg_xy[i]
        return axes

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
        step = getattr(self.classifier, "resample_step", None)
        self.resample_step: float | None = None if step is None else float(step)
        method = self.cfg.segmentation.method
        #: How scans are split into clusters: the configured method, else the classifier's own.
        self.segmentation: str = method if method is not None else str(getattr(self.classifier, "segmentation", "runs"))
        lags = getattr(self.classifier, "motion_lags", None)
        #: The displacement features' settings when the classifier takes them (its lags), else ``None``.
        self.motion: MotionConfig | None = None if not lags else replace(self.cfg.motion, lags=tuple(lags))
        self._histories: dict[str, MotionHistory] = {}

    def _threshold(self, name: str, fallback: float) -> float:
        v = getattr(self.cfg, name)
        return float(v) if v is not None else float(getattr(self.classifier, name, fallback))

    @property
    def leg_threshold(self) -> float:
        """The configured threshold, else the classifier's own (``leg_threshold`` attribute), else 0.5."""
        return self._threshold("leg_threshold", 0.5)

    @property
    def person_threshold(self) -> float:
        """The least mean probability of two legs to be a person (configured, the classifier's, the leg threshold)."""
        return self._threshold("person_threshold", self.leg_threshold)

    @property
    def single_leg_threshold(self) -> float:
        """The least probability of a lone leg to be a person (configured, the classifier's, else 0.8)."""
        return self._threshold("single_leg_threshold", 0.8)

    def segment(self, scan: LaserScan) -> Clusters:
        """The clusters of ``scan`` as the classifier wants them (resampled to its angular step, if any)."""
        s = scan if self.resample_step is None else scan.resampled(self.resample_step)
        return segment_scan(s, self.cfg.segmentation, self.segmentation)

    def history(self, frame_id: str) -> MotionHistory | None:
        """The scan history of the laser ``frame_id`` (``None`` when the classifier takes no motion)."""
        if self.motion is None:
            return None
        if frame_id not in self._histories:
            self._histories[frame_id] = MotionHistory(self.motion)
        return self._histories[frame_id]

    def reset(self) -> None:
        """Forget every laser's scan history."""
        self._histories.clear()

    def motion_report(self) -> dict[str, int] | None:
        """The scan histories' counts summed over the lasers (scans, scan matches made and failed;
        a failed match leaves that scan's displacements unknown), ``None`` without motion features."""
        if self.motion is None:
            return None
        hs = self._histories.values()
        return {
            "scans": sum(h.scans for h in hs),
            "matches": sum(h.matches for h in hs),
            "failed_matches": sum(h.failed_matches for h in hs),
        }

    def features(self, scan: LaserScan, clusters: Clusters, sensor_pose: FloatArray | None = None) -> FloatArray:
        """``(C, F)`` what the classifier takes for ``clusters`` (of ``scan``): their geometric features,
        then, for a classifier that takes them, their displacements (:mod:`~.motion`) from the
        history of the scan's laser (by its ``frame_id``), which ``scan`` then joins. ``sensor_pose
        (3,)``: the laser's pose in a fixed frame (odometry); ``None``: scan matching."""
        hist = self.history(scan.frame_id)
        if hist is None:
            return clusters.features
        return np.hstack([clusters.features, hist.update(scan, clusters, sensor_pose)])

    def detect(self, scan: LaserScan, sensor_pose: FloatArray | None = None) -> Detections:
        """Legs and people in ``scan`` (sensor frame); ``sensor_pose``: see :meth:`features`. A
        classifier with displacement features wants every scan of a laser, in time order."""
        clusters = self.segment(scan)
        prob = self.classifier.leg_probability(self.features(scan, clusters, sensor_pose))
        return assemble(clusters, prob, self.leg_threshold, self.cfg, self.person_threshold, self.single_leg_threshold)


def assemble(
    clusters: Clusters,
    prob: FloatArray,
    leg_threshold: float,
    cfg: LegDetectorConfig,
    person_threshold: float | None = None,
    single_leg_threshold: float = 0.8,
) -> Detections:
    """:class:`Detections` from clusters and their leg probabilities ``(C,)``: legs at or above
    ``leg_threshold``, paired into people when their mean probability reaches ``person_threshold``
    (``None``: the leg threshold), alone when theirs reaches ``single_leg_threshold`` (see the
    module docstring)."""
    leg_cluster = np.flatnonzero(prob >= leg_threshold).astype(np.int64)
    leg_xy, leg_prob = clusters.centroids[leg_cluster], prob[leg_cluster]
    pairs = pair_legs(leg_xy, cfg.pair_distance)
    pt = leg_threshold if person_threshold is None else max(person_threshold, leg_threshold)
    if pairs.size:
        pairs = pairs[0.5 * (leg_prob[pairs[:, 0]] + leg_prob[pairs[:, 1]]) >= pt]
    paired = np.zeros(leg_xy.shape[0], dtype=bool)
    paired[pairs.ravel()] = True
    singles = np.flatnonzero(~paired & (leg_prob >= max(single_leg_threshold, leg_threshold)))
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
