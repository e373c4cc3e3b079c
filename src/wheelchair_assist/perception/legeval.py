"""Scoring the leg detector on labelled scans: precision, recall, F1, false legs and people per scan.

A detected leg is found (a true positive) when it is within ``radius`` (0.15 m) of a label, one
detection per label (:func:`~wheelchair_assist.perception.dataset.match_points`); every other
detection in a labelled scan is a false positive, wherever it is. On people-free scans every leg and
every person reported is false.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from ..geometry import FloatArray
from .config import LegDetectorConfig
from .dataset import LabelledScan, match_points
from .features import Clusters
from .legs import Detections, LegDetector, assemble


@dataclass
class LegScores:
    """Counts over scans, and the rates derived from them."""

    positive_scans: int = 0
    negative_scans: int = 0
    labels: int = 0
    true_positives: int = 0
    false_positives: int = 0
    negative_legs: int = 0
    negative_people: int = 0

    def add_positive(self, det: Detections, scan: LabelledScan, radius: float) -> None:
        pi, _ = match_points(det.leg_xy, scan.labels, radius)
        self.positive_scans += 1
        self.labels += int(scan.labels.shape[0])
        self.true_positives += int(pi.size)
        self.false_positives += det.n_legs - int(pi.size)

    def add_negative(self, det: Detections) -> None:
        self.negative_scans += 1
        self.negative_legs += det.n_legs
        self.negative_people += det.n_people

    @property
    def precision(self) -> float:
        d = self.true_positives + self.false_positives
        return self.true_positives / d if d else 0.0

    @property
    def recall(self) -> float:
        return self.true_positives / self.labels if self.labels else 0.0

    @property
    def f1(self) -> float:
        p, r = self.precision, self.recall
        return 2.0 * p * r / (p + r) if p + r > 0.0 else 0.0

    @property
    def false_legs_per_scan(self) -> float:
        return self.negative_legs / self.negative_scans if self.negative_scans else 0.0

    @property
    def false_people_per_scan(self) -> float:
        return self.negative_people / self.negative_scans if self.negative_scans else 0.0

    def as_dict(self) -> dict[str, float | int]:
        return {
            "precision": self.precision,
            "recall": self.recall,
            "f1": self.f1,
            "false_legs_per_scan": self.false_legs_per_scan,
            "false_people_per_scan": self.false_people_per_scan,
            "positive_scans": self.positive_scans,
            "negative_scans": self.negative_scans,
            "labels": self.labels,
            "true_positives": self.true_positives,
            "false_positives": self.false_positives,
            "negative_legs": self.negative_legs,
            "negative_people": self.negative_people,
        }


def score_scans(detector: LegDetector, scans: Iterable[LabelledScan], radius: float = 0.15) -> LegScores:
    """Run ``detector`` on every scan and accumulate the scores."""
    scores = LegScores()
    for s in scans:
        det = detector.detect(s.scan)
        if s.positive:
            scores.add_positive(det, s, radius)
        else:
            scores.add_negative(det)
    return scores


def score_probabilities(
    scans: Sequence[tuple[LabelledScan, Clusters, FloatArray]],
    leg_threshold: float,
    cfg: LegDetectorConfig,
    radius: float = 0.15,
) -> LegScores:
    """The scores of already segmented and classified scans ``(scan, clusters, probabilities)`` at
    ``leg_threshold`` (lets a threshold sweep reuse one classification)."""
    scores = LegScores()
    for s, clusters, prob in scans:
        det = assemble(clusters, prob, leg_threshold, cfg)
        if s.positive:
            scores.add_positive(det, s, radius)
        else:
            scores.add_negative(det)
    return scores


__all__ = ["LegScores", "score_probabilities", "score_scans"]
