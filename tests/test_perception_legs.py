"""Leg classifiers (tree ensemble in numpy, the shipped model, the hand-tuned rule), pairing and the detector."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from perception_helpers import person, synthetic_scan
from wheelchair_assist.io import DataFormatError, open_bag
from wheelchair_assist.perception import (
    FEATURE_NAMES,
    HandTunedRule,
    LegDetector,
    LegDetectorConfig,
    TreeEnsemble,
    default_classifier,
    geometry_classifier,
    motion_classifier,
    pair_legs,
)
from wheelchair_assist.perception.dataset import labelled_scans, match_points
from wheelchair_assist.perception.legeval import score_scans

NF = len(FEATURE_NAMES)


def _stump_model(combine: str = "mean") -> TreeEnsemble:
    """Two trees: tree 0 splits on width <= 0.2 (leaves 0.9 / 0.1), tree 1 on n_points <= 5 (0.2 / 0.8)."""
    w, n = FEATURE_NAMES.index("width"), FEATURE_NAMES.index("n_points")
    feature = np.array([[w, -1, -1], [n, -1, -1]])
    threshold = np.array([[0.2, 0, 0], [5.0, 0, 0]], dtype=float)
    left = np.array([[1, 0, 0], [1, 0, 0]])
    right = np.array([[2, 0, 0], [2, 0, 0]])
    value = np.array([[0.0, 0.9, 0.1], [0.0, 0.2, 0.8]])
    return TreeEnsemble(feature, threshold, left, right, value, combine, 0.5, 2.0)  # type: ignore[arg-type]


def test_tree_ensemble_golden_values_and_round_trip(tmp_path: Path) -> None:
    x = np.zeros((3, NF))
    # float32(0.2) is a little above the float64 threshold 0.2, so it goes right, as in scikit-learn
    x[:, FEATURE_NAMES.index("width")] = [0.1, 0.2, 0.3]
    x[:, FEATURE_NAMES.index("n_points")] = [10, 5, 10]  # 5 <= 5 goes left
    m = _stump_model()
    assert m.leg_probability(x) == pytest.approx([(0.9 + 0.8) / 2, (0.1 + 0.2) / 2, (0.1 + 0.8) / 2])
    g = _stump_model("logit")
    z = 0.5 + 2.0 * np.array([1.7, 0.3, 0.9])
    assert g.leg_probability(x) == pytest.approx(1 / (1 + np.exp(-z)))
    path = m.save(tmp_path / "m.npz")
    back = TreeEnsemble.load(path)
    assert back.leg_probability(x) == pytest.approx(m.leg_probability(x))
    assert m.leg_probability(np.zeros((0, NF))).shape == (0,)
    with pytest.raises(ValueError, match="shape"):
        m.leg_probability(np.zeros((2, 3)))


def test_bad_model_files_name_the_file(tmp_path: Path) -> None:
    bad = tmp_path / "bad.npz"
    bad.write_bytes(b"not a zip")
    with pytest.raises(DataFormatError, match=r"bad\.npz"):
        TreeEnsemble.load(bad)
    with pytest.raises(DataFormatError, match="no such model"):
        TreeEnsemble.load(tmp_path / "missing.npz")


def test_exported_sklearn_models_match_sklearn() -> None:
    pytest.importorskip("sklearn")
    from wheelchair_assist.perception.train_legs import Candidate, Hyper, export, fit

    rng = np.random.default_rng(0)
    x = rng.normal(size=(400, NF))
    y = (x[:, 1] + 0.5 * x[:, 4] - x[:, 9] > 0.3).astype(int)
    hyper = Hyper(gb_trees=20, gb_depth=4, rf_trees=10, rf_depth=6)
    for model in ("gb", "rf"):
        clf = fit(x, y, Candidate(model, "invariant"), hyper)
        ens = export(clf, {"threshold": 0.4, "person_threshold": 0.6})
        probe = rng.normal(size=(300, NF))
        masked = probe.copy()
        masked[:, [FEATURE_NAMES.index(n) for n in ("n_points", "iav_std")]] = 0.0
        assert ens.leg_probability(masked) == pytest.approx(clf.predict_proba(masked)[:, 1], abs=1e-9)
        assert ens.leg_threshold == 0.4 and ens.person_threshold == 0.6 and ens.single_leg_threshold == 0.8
        assert not (ens.feature == FEATURE_NAMES.index("n_points")).any()  # left out of the invariant set


def test_the_shipped_model_and_its_metadata() -> None:
    m = geometry_classifier()
    assert m.n_trees >= 50 and 0.0 < m.leg_threshold < m.person_threshold < 1.0
    meta = m.metadata
    assert {s["role"] for s in meta["sources"]} == {"pos", "neg"} and len(meta["sources"]) == 7
    assert meta["candidate"]["model"] in ("gb", "rf")
    cv = meta["cross_validated"]["recorded"]
    assert len(cv["bags"]) == 6 and 0.6 <= cv["mean_leg_f1"] <= 1.0  # leave-one-bag-out (README)
    assert m.resample_step is None and m.motion_lags is None


def test_the_motion_model_and_its_metadata() -> None:
    m = motion_classifier()
    meta = m.metadata
    assert {s["role"] for s in meta["sources"]} == {"pos", "neg"} and len(meta["sources"]) == 7
    cv = meta["cross_validated"]["recorded"]
    assert len(cv["bags"]) == 6 and 0.85 <= cv["mean_leg_f1"] <= 1.0  # leave-one-bag-out (README)
    assert 0.85 <= cv["mean_strict_leg_f1"] <= cv["mean_leg_f1"]
    # it takes the displacement features after the geometric ones (perception.motion)
    assert m.motion_lags == (0.133, 0.267, 0.4) and len(m.feature_names) == len(FEATURE_NAMES) + 3
    assert m.segmentation == "euclidean" and meta["candidate"]["motion"] is True


def test_hand_tuned_rule_separates_a_leg_from_a_wall() -> None:
    scan = synthetic_scan(np.array([[2.0, 0.0]]), np.array([0.06]), np.array([[4.0, -3.0, 4.0, 3.0]]))
    det = LegDetector(LegDetectorConfig(), HandTunedRule()).detect(scan)
    assert det.n_legs == 1
    assert np.hypot(*(det.leg_xy[0] - [1.96, 0.0])) < 0.03
    assert (det.probability <= 1.0).all() and (det.probability >= 0.0).all()


def test_pair_legs_closest_first_and_within_range() -> None:
    xy = np.array([[0.0, 0.0], [0.3, 0.0], [0.45, 0.0], [5.0, 0.0]])
    assert pair_legs(xy, 0.55).tolist() == [[1, 2]]  # 1-2 (0.15 m) before 0-1 (0.3 m); 0 is then alone
    assert pair_legs(xy[:1], 0.55).shape == (0, 2)
    rng = np.random.default_rng(1)
    pts = rng.uniform(0, 3, size=(30, 2))
    pairs = pair_legs(pts, 0.5)
    assert len(set(pairs.ravel().tolist())) == pairs.size  # each leg in at most one pair
    assert (np.hypot(*(pts[pairs[:, 0]] - pts[pairs[:, 1]]).T) < 0.5).all()


def test_detector_finds_two_people_in_a_synthetic_scan() -> None:
    a, ra = person((2.0, 0.8))
    b, rb = person((3.0, -1.0), spread=0.25)
    scan = synthetic_scan(np.vstack([a, b]), np.concatenate([ra, rb]), np.array([[6.0, -5, 6.0, 5]]))
    det = LegDetector(LegDetectorConfig(leg_threshold=0.5), HandTunedRule()).detect(scan)
    assert det.n_people == 2
    truth = np.array([[2.0, 0.8], [3.0, -1.0]])
    pi, _ti = match_points(det.people_xy, truth, 0.1)
    assert pi.size == 2  # both people within 10 cm (their legs' visible centroids sit a little closer)
    xy, conf, start = det.candidates()
    assert start.sum() == 2 and xy.shape[0] == conf.shape[0] >= 2


def test_match_points_one_to_one() -> None:
    p = np.array([[0.0, 0.0], [0.05, 0.0], [2.0, 0.0]])
    t = np.array([[0.02, 0.0], [3.0, 0.0]])
    pi, ti = match_points(p, t, 0.15)
    assert pi.tolist() == [0] and ti.tolist() == [0]


class _Scaled:
    """The hand-tuned rule's probabilities times 0.6 (legs at 0.6, for the thresholds)."""

    def leg_probability(self, features: np.ndarray) -> np.ndarray:
        return 0.6 * HandTunedRule().leg_probability(features)


def test_person_thresholds_and_weak_legs() -> None:
    a, ra = person((2.0, 0.8))
    scan = synthetic_scan(a, ra, np.array([[6.0, -5, 6.0, 5]]))
    base = {"leg_threshold": 0.3, "single_leg_threshold": 0.9}
    # a pair below the person threshold stays two weak legs: they may update a track, not start one
    det = LegDetector(LegDetectorConfig(person_threshold=0.7, **base), _Scaled()).detect(scan)
    assert det.n_people == 0 and det.n_legs == 2
    xy, _, start = det.candidates()
    assert xy.shape == (2, 2) and not start.any()
    det = LegDetector(LegDetectorConfig(person_threshold=0.5, **base), _Scaled()).detect(scan)
    assert det.n_people == 1
    axes = det.candidate_axes()
    assert axes.shape == (1, 2) and abs(abs(axes[0, 1]) - 0.3) < 0.05  # the legs are 0.3 m apart along y


def test_shipped_model_on_real_scans(shared_data: Path) -> None:
    det = LegDetector(LegDetectorConfig(), default_classifier())
    with open_bag(shared_data / "legs" / "leg_tracker_positive_2_extracted.bag") as bag:
        scans = list(labelled_scans(bag))
    assert len(scans) == 83 and sum(s.labels.shape[0] for s in scans) == 116
    sc = score_scans(det, scans)
    # trained on: a training score, high (the held-out figures are train_legs cv's, README)
    assert sc.recall >= 0.8 and sc.people_recall >= 0.5
    with open_bag(shared_data / "legs" / "leg_tracker_negative_2.bag") as bag:
        neg = [s for _, s in zip(range(150), labelled_scans(bag), strict=False)]
    nsc = score_scans(det, neg)
    assert nsc.negative_scans == 150 and nsc.false_people_per_scan < 0.3


def test_training_rows_and_scores_use_the_labelled_arc() -> None:
    from wheelchair_assist.perception.dataset import LabelledScan
    from wheelchair_assist.perception.features import segment_scan
    from wheelchair_assist.perception.legeval import LegScores
    from wheelchair_assist.perception.legs import assemble
    from wheelchair_assist.perception.train_legs import example_rows

    # a labelled leg ahead (in the arc), its partner just outside the arc, and a post far to the side
    circles = np.array([[2.0, 0.5], [2.0, 0.85], [1.0, 2.0]])
    scan = synthetic_scan(circles, np.array([0.06, 0.06, 0.06]), np.array([[6.0, -6.0, 6.0, 6.0]]))
    cl = segment_scan(scan)
    labels = cl.centroids[[int(np.argmin(np.hypot(*(cl.centroids - circles[0]).T)))]]
    s = LabelledScan(scan, labels, "t", "/scan", 0, True)
    x, y = example_rows(s, cl, 0.1)
    assert y.sum() == 1  # the labelled leg
    # the post (63 degrees off, far from the label) is clutter: a negative; the partner is not used
    assert (y == 0).sum() >= 1 and x.shape[0] == y.size < cl.size
    sc = LegScores()
    det = assemble(cl, np.where(cl.features[:, 1] < 0.2, 0.9, 0.0), 0.5, LegDetectorConfig())
    sc.add_positive(det, s, 0.15)
    # found: the labelled leg; unscored: the partner outside the arc, near the label; false: the post
    assert sc.true_positives == 1 and sc.unscored == 1 and sc.false_positives == 1


def test_a_still_lasers_background_scores_its_clutter_and_leaves_a_passer_by_unscored() -> None:
    import math
    from dataclasses import replace

    from wheelchair_assist.perception.dataset import (
        LABEL_ARC,
        LabelledScan,
        label_arc_of,
        recording_background,
    )
    from wheelchair_assist.perception.features import segment_scan
    from wheelchair_assist.perception.legeval import LegScores
    from wheelchair_assist.perception.legs import assemble
    from wheelchair_assist.perception.train_legs import example_rows

    wall = np.array([[6.0, -6.0, 6.0, 6.0]])
    leg, post, walker = [2.0, 0.0], [1.0, 2.0], [3.0, -2.0]  # the post and the walker outside the arc

    def scan_of(circles: list[list[float]], pose: np.ndarray | None = None) -> LabelledScan:
        scan = synthetic_scan(np.array(circles), np.full(len(circles), 0.06), wall, pose=pose)
        return LabelledScan(scan, np.array([leg]), "t", "/scan", 0, True)

    still = [scan_of([post]) for _ in range(12)]  # the room without the people
    bg = recording_background(still)
    assert bg is not None and bg.covers(np.array([[6.0, 1.0], [4.0, 1.0]])).tolist() == [True, False]
    # a laser that moves has no background; too few scans neither
    moving = [scan_of([leg, post], np.array([0.3 * k, 0.0, 0.05 * k])) for k in range(12)]
    assert recording_background(moving) is None and recording_background(still[:5]) is None
    s = replace(scan_of([leg, post, walker]), background=bg)
    cl = segment_scan(s.scan)
    near = [int(np.argmin(np.hypot(*(cl.centroids - np.array(p)).T))) for p in (leg, post, walker)]
    s = replace(s, labels=cl.centroids[[near[0]]])
    assert s.on_background(cl)[near].tolist() == [False, True, False]
    # training with the background's negatives: the post (and the wall) are, the walker is not used
    x, y = example_rows(s, cl, 0.1, "background")

    def used(c: int) -> bool:
        return any(np.array_equal(row, cl.features[c]) for row in x)

    assert y.sum() == 1 and used(near[1]) and not used(near[2]) and x.shape[0] < cl.size
    # scoring: the post is a false leg; the walker, in front of the background, is transient (unscored)
    sc = LegScores()
    det = assemble(cl, np.where(cl.features[:, 1] < 0.2, 0.9, 0.0), 0.5, LegDetectorConfig())
    sc.add_positive(det, s, 0.15)
    assert (sc.true_positives, sc.false_positives, sc.transient, sc.unscored) == (1, 1, 1, 1)
    assert sc.strict_precision == pytest.approx(1 / 3) and sc.precision == pytest.approx(1 / 2)
    # without a background the walker counts as false
    sc2 = LegScores()
    sc2.add_positive(det, replace(s, background=None), 0.15)
    assert (sc2.false_positives, sc2.transient) == (2, 0)
    # leg_tracker labelled positive_4 in -15..+10 degrees, the others in +/-15
    assert label_arc_of("/d/leg_tracker_positive_4_extracted.bag")[1] == pytest.approx(math.radians(10.0))
    assert label_arc_of("leg_tracker_positive_1_extracted.bag") == LABEL_ARC


def test_fit_reads_only_a_cv_report_of_the_same_bags(tmp_path: Path) -> None:
    from wheelchair_assist.perception import train_combined, train_legs

    pos = [tmp_path / f"p{k}.bag" for k in range(3)]
    for k, p in enumerate([*pos, tmp_path / "n.bag"]):
        p.write_bytes(bytes([k]) * 10)
    bags = [a for p in pos for a in ("--pos", str(p))] + ["--neg", str(tmp_path / "n.bag")]
    with pytest.raises(SystemExit, match="needs --from-cv"):
        train_legs.main(["fit", *bags])
    (tmp_path / "bad.json").write_text("{}", encoding="utf-8")
    with pytest.raises(SystemExit, match="not a cv report"):
        train_legs.main(["fit", *bags, "--from-cv", str(tmp_path / "bad.json")])
    with pytest.raises(SystemExit, match="not a train_combined cv report"):
        train_combined.main(["fit", *bags, "--from-cv", str(tmp_path / "bad.json")])
    cand = dataclasses.asdict(train_legs.Candidate("gb", "all", None, 0, "euclidean", "background", False))
    other = {"sources": [{"sha256": "0" * 64}], "chosen": {"candidate": cand}, "thresholds": {}}
    (tmp_path / "other.json").write_text(json.dumps(other), encoding="utf-8")
    with pytest.raises(SystemExit, match="other bags than these"):
        train_legs.main(["fit", *bags, "--from-cv", str(tmp_path / "other.json")])
    with pytest.raises(SystemExit, match="needs 3 or more positive bags"):
        train_combined.main(["cv", *bags[:4], "--neg", str(tmp_path / "n.bag")])


def test_a_models_jump_cap_holds_at_run_time_and_in_training() -> None:
    """A model trained with the jumps to the neighbouring clusters capped (``jump_cap``) sees them
    capped when it runs too: beyond the cap, how far the background is makes no difference."""
    j = FEATURE_NAMES.index("jump_left")
    feature = np.array([[j, -1, -1]])
    threshold = np.array([[2.0, 0, 0]])
    left, right = np.array([[1, 0, 0]]), np.array([[2, 0, 0]])
    value = np.array([[0.0, 0.9, 0.1]])
    x = np.zeros((2, NF))
    x[:, j] = [1.5, 3.0]
    plain = TreeEnsemble(feature, threshold, left, right, value)
    assert plain.jump_cap is None and plain.leg_probability(x) == pytest.approx([0.9, 0.1])
    capped = TreeEnsemble(feature, threshold, left, right, value, metadata={"jump_cap_m": 1.0})
    assert capped.jump_cap == 1.0 and capped.leg_probability(x) == pytest.approx([0.9, 0.9])
    pytest.importorskip("sklearn")
    from wheelchair_assist.perception.train_legs import Candidate, _masked

    cand = Candidate("gb", "all", jump_cap=0.5)
    assert cand.label.endswith("/jump0.5")
    m = _masked(x, cand)
    assert m[:, j] == pytest.approx([0.5, 0.5]) and x[1, j] == 3.0  # a copy
    assert _masked(x, Candidate("gb", "all")) is x
    with pytest.raises(ValueError, match="jump_cap"):
        Candidate("gb", "all", jump_cap=0.0)


def test_the_combined_models_geometry_part_also_learns_from_copies_in_smaller_rooms() -> None:
    """``train_combined --augment K``: the geometry model is trained on each scan's K training copies
    too (another laser, and in one copy of two a wall behind the legs), the motion model on the scans."""
    pytest.importorskip("sklearn")
    from wheelchair_assist.perception.dataset import LabelledScan, as_seen_by, random_profile
    from wheelchair_assist.perception.train_combined import N_GEOMETRY, _fit_pair, candidates, prepare
    from wheelchair_assist.perception.train_legs import Example, Hyper

    rng = np.random.default_rng(1)
    examples = []
    for fold in range(3):
        for k in range(4):
            legs, radii = person((2.0 + 0.3 * k, 0.2 * fold))
            clutter = np.array([[1.5, 1.5], [1.6, -1.8]])  # two poles beyond the labelled arc
            scan = synthetic_scan(
                np.vstack([legs, clutter]), np.concatenate([radii, [0.03, 0.03]]), noise=0.005, rng=rng
            )
            s = LabelledScan(scan, legs, f"bag{fold}", "/scan", k, True)
            copies = [
                dataclasses.replace(s, scan=as_seen_by(scan, random_profile(rng), rng, 2.6), augmented=True)
                for _ in range(2)
            ]
            examples.append(Example(s, f"bag{fold}", fold, copies))
    data = prepare(examples, LegDetectorConfig(), 0.1)
    for e in examples:
        assert data.copy_x[id(e)].shape[1] == N_GEOMETRY and data.copy_y[id(e)].sum() >= 2  # legs in the copies
    geo, mot = _fit_pair(data, {0}, Hyper(gb_trees=5, gb_depth=2), candidates(None, 2))
    assert geo.n_features_in_ == N_GEOMETRY and mot.n_features_in_ > N_GEOMETRY
    assert candidates(None, 2)[0].augment == 2 and candidates(None, 2)[1].augment == 0
