"""The combined leg classifier: moving legs from the motion model, standing legs from the geometry model."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from wheelchair_assist.io import DataFormatError
from wheelchair_assist.perception import FEATURE_NAMES, TreeEnsemble
from wheelchair_assist.perception.classifier import CombinedClassifier, combine_probabilities, load_classifier
from wheelchair_assist.perception.motion import UNKNOWN, motion_feature_names

NF = len(FEATURE_NAMES)
LAGS = (0.133, 0.267, 0.4)


def _logit(p: float) -> float:
    return math.log(p / (1.0 - p))


def test_combine_is_an_or_of_the_motion_model_and_a_stricter_geometry_model() -> None:
    rng = np.random.default_rng(0)
    g, m = rng.uniform(0.01, 0.99, 500), rng.uniform(0.01, 0.99, 500)
    for shift in (0.0, 1.0, 2.5):
        p = combine_probabilities(g, m, shift)
        assert (p >= m - 1e-12).all() and (p <= np.maximum(g, m) + 1e-12).all()
        for t in (0.2, 0.5, 0.8):
            stricter = 1.0 / (1.0 + math.exp(-(_logit(t) + shift)))  # the geometry model's own threshold
            assert np.array_equal(p >= t, (m >= t) | (g >= stricter - 1e-12))
    assert combine_probabilities(g, m, 0.0) == pytest.approx(np.maximum(g, m))
    assert combine_probabilities(g, m, math.inf) == pytest.approx(m)  # the motion model alone
    # a larger shift never adds a leg
    assert (combine_probabilities(g, m, 3.0) <= combine_probabilities(g, m, 1.0) + 1e-12).all()
    # the numbers: g 0.9 lowered by log-odds 2 is 1 / (1 + 9^-1 e^2)
    assert combine_probabilities(np.array([0.9]), np.array([0.1]), 2.0)[0] == pytest.approx(1 / (1 + math.exp(2) / 9))
    known = np.array([True, False])
    p = combine_probabilities(np.array([0.9, 0.9]), np.array([0.1, 0.1]), 2.0, known)
    assert p[1] == pytest.approx(0.9) and p[0] == pytest.approx(1 / (1 + math.exp(2) / 9))
    with pytest.raises(ValueError, match="shape"):
        combine_probabilities(g, m[:3], 1.0)
    with pytest.raises(ValueError, match="shift"):
        combine_probabilities(g, m, -1.0)


def _stump(feature: int, threshold: float, low: float, high: float, names: tuple[str, ...], meta: dict) -> TreeEnsemble:
    """One tree: ``low`` when ``x[feature] <= threshold``, else ``high`` (a forest's mean)."""
    return TreeEnsemble(
        np.array([[feature, -1, -1]]),
        np.array([[threshold, 0.0, 0.0]]),
        np.array([[1, 0, 0]]),
        np.array([[2, 0, 0]]),
        np.array([[0.0, low, high]]),
        "mean",
        feature_names=names,
        metadata=meta,
    )


def _combined(shift: float, known_only: bool) -> CombinedClassifier:
    width = FEATURE_NAMES.index("width")
    geo = _stump(width, 0.2, 0.9, 0.05, FEATURE_NAMES, {"segmentation": "euclidean"})  # narrow: leg-shaped
    names = FEATURE_NAMES + motion_feature_names(LAGS)
    mot = _stump(NF + 2, 0.05, 0.02, 0.95, names, {"segmentation": "euclidean", "motion_lags": list(LAGS)})
    meta = {"threshold": 0.3, "person_threshold": 0.6, "single_leg_threshold": 0.95}
    return CombinedClassifier(geo, mot, shift, known_only, meta)


def test_combined_classifier_finds_standing_and_walking_legs_and_round_trips(tmp_path: Path) -> None:
    c = _combined(1.0, known_only=True)
    x = np.zeros((4, NF + 3))
    x[:, FEATURE_NAMES.index("width")] = [0.1, 0.5, 0.5, 0.1]  # leg-shaped, wide, wide, leg-shaped
    x[:, NF:] = [[0.0, 0.0, 0.0], [0.1, 0.2, 0.3], [0.0, 0.0, 0.0], [UNKNOWN] * 3]  # still, moved, still, unknown
    p = c.leg_probability(x)
    lowered = 1 / (1 + math.exp(1.0 - _logit(0.9)))
    assert p == pytest.approx([lowered, 0.95, 0.02, 0.9])  # still clutter: the motion model's 0.02
    # a standing leg (still, leg-shaped) is a leg at the stored threshold; still clutter (wide) is not
    assert p[0] >= c.leg_threshold > p[2]
    assert c.motion_lags == LAGS and c.segmentation == "euclidean" and c.resample_step is None
    assert (c.leg_threshold, c.person_threshold, c.single_leg_threshold) == (0.3, 0.6, 0.95)
    back = load_classifier(c.save(tmp_path / "c.npz"))
    assert isinstance(back, CombinedClassifier) and back.shift == 1.0 and back.known_only
    assert back.leg_probability(x) == pytest.approx(p)
    assert back.leg_threshold == 0.3
    assert c.leg_probability(np.zeros((0, NF + 3))).shape == (0,)
    # a single model's file loads as it is
    single = load_classifier(c.geometry.save(tmp_path / "g.npz"))
    assert isinstance(single, TreeEnsemble) and single.motion_lags is None


def test_combined_classifier_checks_its_parts(tmp_path: Path) -> None:
    c = _combined(1.0, known_only=False)
    with pytest.raises(ValueError, match="geometry-only"):
        CombinedClassifier(c.motion, c.motion, 1.0)
    with pytest.raises(ValueError, match="shift"):
        CombinedClassifier(c.geometry, c.motion, -0.5)
    runs = _stump(0, 1.0, 0.1, 0.9, FEATURE_NAMES, {"segmentation": "runs"})
    with pytest.raises(ValueError, match="segment differently"):
        CombinedClassifier(runs, c.motion, 1.0)
    bad = tmp_path / "bad.npz"
    np.savez(bad, meta=np.array("{}"), geometry_meta=np.array("{}"))
    with pytest.raises(DataFormatError, match=r"bad\.npz"):
        load_classifier(bad)
    with pytest.raises(DataFormatError, match="no such"):
        load_classifier(tmp_path / "missing.npz")


def test_the_shipped_combined_model() -> None:
    """(Its standing and walking people on the simulator's laser: test_perception_eval's velocity test.)"""
    from wheelchair_assist.perception import LegDetector, combined_classifier, motion_classifier

    c = combined_classifier()
    assert isinstance(c, CombinedClassifier) and isinstance(LegDetector().classifier, CombinedClassifier)  # the default
    meta = c.metadata
    assert c.shift == 0.5 and not c.known_only and c.segmentation == "euclidean" and c.motion_lags == LAGS
    assert (c.leg_threshold, c.person_threshold, c.single_leg_threshold) == (0.2, 0.8, 0.99)
    assert c.geometry.metadata["candidate"]["augment"] == 2  # its geometry part learnt from walled copies too
    cv = meta["cross_validated"]["combined"]  # nested leave-one-bag-out (README)
    assert len(cv["bags"]) == 6 and cv["nested_mean_leg_f1"] >= 0.85 and cv["false_people_per_scan"] <= 0.2
    assert {s["role"] for s in meta["sources"]} == {"pos", "neg"} and len(meta["sources"]) == 7
    # its motion part is the shipped motion model, tree for tree
    m = motion_classifier()
    assert np.array_equal(c.motion.threshold, m.threshold) and np.array_equal(c.motion.feature, m.feature)
