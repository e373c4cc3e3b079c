"""Train the leg classifier on labelled bags and export it for numpy (needs scikit-learn: the ``learn`` extra).

Two commands. ``cv`` chooses the model and its thresholds by leave-one-bag-out cross-validation;
``fit`` trains the chosen model on every bag and writes it. The combined model (an option),
``legs_model_combined.npz`` (``classifier: combined``: the motion model below, or a geometry-only
model at a stricter threshold), is made by :mod:`~.train_combined` by nested cross-validation of the
combination (all its commands are in that module's docstring; ``$P`` and ``$D`` as below)::

    python -m wheelchair_assist.perception.train_combined cv $P --neg $D/leg_tracker_negative_2.bag \\
        --shifts 0 0.5 --cache results/legs_combined_preds.npz --json results/legs_combined_cv.json
    python -m wheelchair_assist.perception.train_combined fit $P --neg $D/leg_tracker_negative_2.bag \\
        --from-cv results/legs_combined_cv.json --out src/wheelchair_assist/perception/data/legs_model_combined.npz

The shipped model with displacement
features (``legs_model_motion.npz``, ``classifier: motion``) was made with exactly these commands
(``D=../shared/data/legs``, ``P="--pos $D/leg_tracker_positive_1_extracted.bag ...`` for the six
positive bags); the geometry-only ``legs_model.npz`` (``classifier: model``) by the same two before
the displacement features existed (its candidate: ``gb/all/native/aug0/runs/margin``; the default
detector's)::

    python -m wheelchair_assist.perception.train_legs cv $P --neg $D/leg_tracker_negative_2.bag \\
        --model gb --features all --jobs 2 --json results/legs_cv.json
    python -m wheelchair_assist.perception.train_legs fit $P --neg $D/leg_tracker_negative_2.bag \\
        --from-cv results/legs_cv.json --out src/wheelchair_assist/perception/data/legs_model_motion.npz

**Examples.** A cluster of a positive bag whose centroid is within ``--match`` m of a label is a
leg. leg_tracker labelled every cluster within +/- 15 degrees and 5 m of its laser
(:data:`~.dataset.LABEL_ARC`); the clusters beyond +/- 20 degrees or 5.3 m and more than 0.5 m from
every label are the room's clutter and are negatives, the other unlabelled ones are not used
(``negatives: margin``); with ``negatives: background``, the negatives of a positive bag whose laser
stood still are its clusters outside the labelled arc that lie on the recording's background
(:func:`~.dataset.recording_background`), so that a passer-by outside the arc is not one.
``segmentation``: ``runs`` or ``euclidean`` (leg_tracker's own clusters, :mod:`~.features`). Every
cluster of a people-free bag is a negative. Legs are weighted so that both classes weigh the same.
With ``augment`` K, each training scan also gives K copies as a random other laser would see it
(:func:`~.dataset.random_profile`: noise, a shorter range, dropouts, half the beams).

**Motion** (``--motion lags``): each cluster also gets its displacements in the world at the lags
``--motion-lags`` (s; :mod:`~.motion`), from the earlier scans of the same bag, laser and fold only
(one history per such run, in scan order, the ego-motion by chained scan-to-scan ICP, as the
detector does at run time without odometry); the other lasers' views and the training copies get
theirs from their own earlier views and copies.

**Cross-validation (``cv``).** Fold ``k`` holds out positive bag ``k`` and the ``k``-th sixth (by
time) of the people-free bag, every laser of it; the model is trained on the rest and scores the
held-out scans, as recorded, as two other lasers would see them and in a smaller room (a wall behind
the people, :data:`~.dataset.VALIDATION_PROFILES`).
Scores are those of :mod:`~.legeval` (every false leg in a labelled scan counts, the room's clutter
included; outside the labelled arc, one in front of a still laser's background, something that moved,
is not scored, and the ``strict_*`` figures count it too). A held-out bag's leg threshold is chosen
without it: the best mean leg F1 over the other bags' held-out predictions. Every candidate of the
grid (model family x feature set x angular resampling x augmentation x segmentation x negatives x
motion) is
scored so, and the chosen one has the best mean over the views of its mean leg F1.

For the chosen candidate, three thresholds are then chosen, each on the held-out predictions
(pooled; and, for the per-bag figures, without the bag scored):

- the **person thresholds** (two legs' mean probability, a lone leg's): the most labelled people
  found (:class:`~.legeval.LegScores`) with at most ``--max-false-people`` people per people-free scan;
- the **leg threshold for tracking**: leg_tracker keeps every cluster and lets a track's evidence
  decide, so the leg threshold is chosen by running the tracker (:class:`~.tracking.PeopleTracker`,
  its defaults) over each held-out recording: the most labelled people with a confirmed track
  within 0.35 m, with at most ``--max-false-people`` confirmed tracks per people-free scan.

The report (``--json``) has each candidate's figures, each bag's figure, the precision-recall curve
of the chosen candidate (pooled held-out predictions, one point per threshold) and the thresholds.

**The model (``fit``).** Trained on every scan of every bag with the chosen candidate's options,
exported as a :class:`~.classifier.TreeEnsemble` ``.npz``; its metadata hold the sources (name,
SHA-256), the options, the thresholds chosen by ``cv`` and its summary. ``fit`` prints no score:
the figures to quote are the cross-validation's.
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import math
import sys
import zlib
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from ..geometry import FloatArray
from ..io.rosbag1 import open_bag
from .classifier import TreeEnsemble, default_model_path
from .config import LegDetectorConfig, MotionConfig, TrackerConfig
from .dataset import VALIDATION_PROFILES, LabelledScan, as_seen_by, labelled_recording, match_points, random_profile
from .features import FEATURE_NAMES, JUMP_CAP, JUMP_COLUMNS, Clusters, segment_scan
from .legeval import LegScores, labelled_people
from .legs import assemble
from .motion import MotionHistory, motion_feature_names
from .scan import LaserScan
from .tracking import PeopleTracker

#: Feature sets the cross-validation chooses between: the features each one leaves out.
#: ``invariant`` drops those that change with the laser's angular step or range noise
#: (the point count, the spacing's spread, the turn and curvature between neighbours, the spread of
#: the inscribed angle).
FEATURE_SETS: dict[str, tuple[str, ...]] = {
    "all": (),
    "invariant": ("n_points", "boundary_regularity", "mean_curvature", "mean_angular_difference", "iav_std"),
}
LEG_THRESHOLDS: tuple[float, ...] = tuple(float(t) for t in np.round(np.arange(0.05, 0.951, 0.05), 3))
PERSON_THRESHOLDS: tuple[float, ...] = (0.6, 0.7, 0.8, 0.9)
SINGLE_THRESHOLDS: tuple[float, ...] = (0.9, 0.95, 0.99, 1.01)  # 1.01: never alone
TRACK_LEG_THRESHOLDS: tuple[float, ...] = (0.2, 0.3, 0.5)
CONFIRM_CONFIDENCES: tuple[float, ...] = (0.0, 0.6, 0.7, 0.8)
#: Which clusters of the labelled bags are negatives (module docstring).
NEGATIVES: tuple[str, ...] = ("margin", "background")
HARD_NEGATIVE_BEARING = math.radians(20.0)
HARD_NEGATIVE_RANGE = 5.3
HARD_NEGATIVE_CLEARANCE = 0.5
TRACK_RADIUS = 0.35


@dataclass(frozen=True)
class Candidate:
    """One way to train the model: family (``gb`` gradient boosting, ``rf`` random forest), feature
    set (:data:`FEATURE_SETS`), angular resampling step (deg, ``None``: the laser's own) and the
    number of other-laser copies of each training scan."""

    model: str = "rf"
    features: str = "all"
    resample_deg: float | None = None
    augment: int = 0
    segmentation: str = "runs"
    negatives: str = "margin"
    motion: bool = False
    jump_cap: float | None = None

    def __post_init__(self) -> None:
        if self.jump_cap is not None and not 0.0 < self.jump_cap <= JUMP_CAP:
            raise ValueError(f"jump_cap must be in (0, {JUMP_CAP:g}] m or None, got {self.jump_cap!r}")
        if self.model not in ("gb", "rf"):
            raise ValueError(f"model must be gb or rf, got {self.model!r}")
        if self.features not in FEATURE_SETS:
            raise ValueError(f"features must be one of {sorted(FEATURE_SETS)}, got {self.features!r}")
        if self.segmentation not in ("euclidean", "runs"):
            raise ValueError(f"segmentation must be euclidean or runs, got {self.segmentation!r}")
        if self.negatives not in NEGATIVES:
            raise ValueError(f"negatives must be one of {NEGATIVES}, got {self.negatives!r}")

    @property
    def label(self) -> str:
        step = "native" if self.resample_deg is None else f"{self.resample_deg:g}deg"
        label = f"{self.model}/{self.features}/{step}/aug{self.augment}/{self.segmentation}/{self.negatives}"
        label += "/motion" if self.motion else ""
        return label + ("" if self.jump_cap is None else f"/jump{self.jump_cap:g}")

    @property
    def resample_rad(self) -> float | None:
        return None if self.resample_deg is None else math.radians(self.resample_deg)


@dataclass(frozen=True)
class Hyper:
    """Model sizes (kept small: the model ships in the package and runs in numpy)."""

    gb_trees: int = 100
    gb_depth: int = 4
    gb_learning_rate: float = 0.2
    rf_trees: int = 80
    rf_depth: int = 14
    rf_min_leaf: int = 3
    seed: int = 0


@dataclass(frozen=True, eq=False)
class Example:
    """A labelled scan with its fold and its bag's name, its training copies (other lasers) and its
    validation views (one per :data:`~.dataset.VALIDATION_PROFILES`)."""

    scan: LabelledScan
    bag: str
    fold: int
    copies: list[LabelledScan] = field(default_factory=list)
    views: list[LabelledScan] = field(default_factory=list)


def sha256(path: str | Path) -> str:
    """Hex SHA-256 of a file."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def read_examples(pos: Sequence[Path], neg: Sequence[Path], label_topic: str, augment: int, seed: int) -> list[Example]:
    """Every scan of the bags with its fold (positive bag ``k``: fold ``k``; people-free bags: their
    ``len(pos)``-ths by time), its training copies (``augment`` per scan) and its validation views;
    checks each bag's role. Copies are drawn from a generator seeded by ``seed`` and the scan."""
    out: list[Example] = []
    n_folds = len(pos)
    for i, path in enumerate([*pos, *neg]):
        want_positive = i < len(pos)
        with open_bag(path) as bag:
            scans = labelled_recording(bag, None, label_topic)
        if not scans:
            raise SystemExit(f"{path}: no scans")
        if any(s.positive != want_positive for s in scans):
            kind = "no labels" if want_positive else "labels"
            raise SystemExit(f"{path}: has {kind} on {label_topic}, against its --pos/--neg role")
        t = np.array([s.scan.stamp for s in scans])
        span = max(float(t.max() - t.min()), 1e-9)
        for s in scans:
            fold = i if want_positive else min(int(n_folds * (s.scan.stamp - t.min()) / span), n_folds - 1)
            rng = np.random.default_rng([seed, i, zlib.crc32(s.topic.encode()), s.order])
            far = float(np.hypot(*s.labels.T).max()) if s.labels.shape[0] else 0.0
            copies = [_copy(s, as_seen_by(s.scan, random_profile(rng), rng, far)) for _ in range(augment)]
            views = [_copy(s, as_seen_by(s.scan, p, rng, far)) for p in VALIDATION_PROFILES]
            out.append(Example(s, Path(path).name, fold, copies, views))
    return out


def _copy(s: LabelledScan, scan: LaserScan) -> LabelledScan:
    return replace(s, scan=scan, augmented=True)


def segment(s: LabelledScan, resample: float | None, cfg: LegDetectorConfig, method: str = "runs") -> Clusters:
    """The clusters of ``s`` by ``method`` after resampling to ``resample`` rad (``None``: none)."""
    scan = s.scan if resample is None else s.scan.resampled(resample)
    return segment_scan(scan, cfg.segmentation, method)


def example_rows(
    s: LabelledScan, cl: Clusters, match: float, negatives: str = "margin", motion: FloatArray | None = None
) -> tuple[FloatArray, np.ndarray]:
    """Training features ``(R, F)`` and labels ``(R,)`` (1 leg, 0 not) of one segmented scan (see the
    module docstring for which clusters are used); ``motion (C, L)``: the clusters' displacement
    features (:mod:`~.motion`), appended to the geometric ones."""
    feats = cl.features if motion is None else np.hstack([cl.features, motion])
    if cl.size == 0 or (s.positive and s.labels.shape[0] == 0):
        return np.zeros((0, feats.shape[1])), np.zeros(0, int)
    if not s.positive:
        return feats, np.zeros(cl.size, int)
    c = cl.centroids
    d = np.hypot(*(c[:, None, :] - s.labels[None, :, :]).transpose(2, 0, 1)).min(axis=1)
    leg = d <= match
    clear = d > HARD_NEGATIVE_CLEARANCE
    if negatives == "background" and s.background is not None:
        clutter = ~s.in_label_arc(c) & s.on_background(cl)
    else:
        far = np.abs(np.arctan2(c[:, 1], c[:, 0])) > HARD_NEGATIVE_BEARING
        clutter = far | (np.hypot(*c.T) > HARD_NEGATIVE_RANGE)
    keep = leg | (clutter & clear)
    return feats[keep], leg[keep].astype(int)


def _masked(x: FloatArray, cand: Candidate) -> FloatArray:
    """``x`` with the features the candidate's set leaves out held at 0 (no tree splits on them) and
    the jumps to the neighbouring clusters capped at its ``jump_cap`` (m)."""
    drop = [FEATURE_NAMES.index(n) for n in FEATURE_SETS[cand.features]]
    if not drop and cand.jump_cap is None:
        return x
    out = x.copy()
    out[:, drop] = 0.0
    if cand.jump_cap is not None:
        out[:, JUMP_COLUMNS] = np.minimum(out[:, JUMP_COLUMNS], cand.jump_cap)
    return out


def motion_rows(
    examples: Sequence[Example], clusters: dict[int, Clusters], variant: int, cfg: LegDetectorConfig
) -> dict[int, FloatArray]:
    """The displacement features ``(C, L)`` (:mod:`~.motion`) of each example's clusters
    (``clusters[id(example)]``) of its ``variant`` (-1: the recorded scan; ``k >= 0``: its validation
    view ``k``; ``-2 - j``: its training copy ``j``). One history per bag, laser and fold, over its
    scans in order: a scan's features come from earlier scans of the same recording only, and a fold
    never from another fold's scans."""
    runs: dict[tuple[str, str, int], list[Example]] = {}
    for e in examples:
        runs.setdefault((e.bag, e.scan.topic, e.fold), []).append(e)
    out: dict[int, FloatArray] = {}
    for run in runs.values():
        history = MotionHistory(cfg.motion)
        for e in sorted(run, key=lambda e: e.scan.order):
            out[id(e)] = history.update(_variant(e, variant).scan, clusters[id(e)])
    return out


def fit(x: FloatArray, y: np.ndarray, cand: Candidate, hyper: Hyper) -> Any:
    """A scikit-learn classifier fitted with balanced class weights on the candidate's features."""
    try:
        from sklearn.ensemble import GradientBoostingClassifier, RandomForestClassifier
    except ImportError:
        raise SystemExit("training needs scikit-learn: pip install 'wheelchair-assist[learn]'") from None
    n_pos, n_neg = int((y == 1).sum()), int((y == 0).sum())
    if n_pos == 0 or n_neg == 0:
        raise SystemExit(f"need both classes to train, got {n_pos} legs and {n_neg} others")
    w = np.where(y == 1, n_neg / n_pos, 1.0)
    if cand.model == "rf":
        clf: Any = RandomForestClassifier(
            n_estimators=hyper.rf_trees,
            max_depth=hyper.rf_depth,
            min_samples_leaf=hyper.rf_min_leaf,
            max_features="sqrt",
            random_state=hyper.seed,
        )
    else:
        clf = GradientBoostingClassifier(
            n_estimators=hyper.gb_trees,
            max_depth=hyper.gb_depth,
            learning_rate=hyper.gb_learning_rate,
            subsample=0.5,
            random_state=hyper.seed,
        )
    clf.fit(_masked(x, cand), y, sample_weight=w)
    return clf


def export(clf: Any, metadata: dict[str, Any], names: tuple[str, ...] = FEATURE_NAMES) -> TreeEnsemble:
    """A fitted random forest or gradient-boosting classifier on the features ``names`` as a :class:`TreeEnsemble`."""
    from sklearn.ensemble import GradientBoostingClassifier

    is_gb = isinstance(clf, GradientBoostingClassifier)
    ests = [e[0] for e in clf.estimators_] if is_gb else list(clf.estimators_)
    m, t = max(e.tree_.node_count for e in ests), len(ests)
    feat = np.full((t, m), -1, dtype=np.int64)
    thr = np.zeros((t, m))
    left = np.zeros((t, m), dtype=np.int64)
    right = np.zeros((t, m), dtype=np.int64)
    val = np.zeros((t, m))
    for k, e in enumerate(ests):
        tr = e.tree_
        n = tr.node_count
        leaf = tr.children_left == -1
        feat[k, :n] = np.where(leaf, -1, tr.feature)
        thr[k, :n] = tr.threshold
        left[k, :n] = np.where(leaf, 0, tr.children_left)
        right[k, :n] = np.where(leaf, 0, tr.children_right)
        if is_gb:
            val[k, :n] = tr.value[:, 0, 0]
        else:
            v = tr.value[:, 0, :]
            val[k, :n] = v[:, 1] / np.maximum(v.sum(axis=1), 1e-12)
    meta = {**metadata, "max_depth": int(max(e.tree_.max_depth for e in ests))}
    if is_gb:
        x0 = np.zeros((1, len(names)))
        lr = float(clf.learning_rate)
        bias = float(clf.decision_function(x0)[0] - lr * sum(float(e.predict(x0)[0]) for e in ests))
        return TreeEnsemble(feat, thr, left, right, val, "logit", bias, lr, names, meta)
    return TreeEnsemble(feat, thr, left, right, val, "mean", 0.0, 1.0, names, meta)


# --------------------------------------------------------------------------------------------------
# cross-validation

Held = tuple[Example, LabelledScan, Clusters, FloatArray]  # example, the view's scan, clusters, probabilities


def predict(
    examples: Sequence[Example], cand: Candidate, hyper: Hyper, cfg: LegDetectorConfig, match: float
) -> dict[str, list[Held]]:
    """Leave-one-bag-out predictions of ``cand`` per view (``"recorded"`` and each profile)."""
    step, how = cand.resample_rad, cand.segmentation
    names = ["recorded", *(p.name for p in VALIDATION_PROFILES)]
    # variant -1: the recorded scan, k >= 0: view k, -2 - j: training copy j (as in motion_rows)
    variants = [-1, *range(len(VALIDATION_PROFILES)), *(-2 - j for j in range(cand.augment))]
    seg = {v: {id(e): segment(_variant(e, v), step, cfg, how) for e in examples} for v in variants}
    motion = {v: motion_rows(examples, seg[v], v, cfg) if cand.motion else None for v in variants}

    def features(e: Example, v: int) -> FloatArray:
        m = motion[v]
        cl = seg[v][id(e)]
        return cl.features if m is None else np.hstack([cl.features, m[id(e)]])

    views: dict[str, list[Held]] = {n: [] for n in names}
    for k in sorted({e.fold for e in examples}):
        xs, ys = [], []
        for e in examples:
            if e.fold == k:
                continue
            for v in [-1, *(-2 - j for j in range(cand.augment))]:
                m = motion[v]
                x, y = example_rows(
                    _variant(e, v), seg[v][id(e)], match, cand.negatives, None if m is None else m[id(e)]
                )
                xs.append(x)
                ys.append(y)
        clf = fit(np.concatenate(xs), np.concatenate(ys), cand, hyper)
        for e in (e for e in examples if e.fold == k):
            for name, v in zip(names, variants, strict=False):
                cl = seg[v][id(e)]
                x = features(e, v)
                prob = np.asarray(clf.predict_proba(_masked(x, cand))[:, 1]) if cl.size else np.zeros(0)
                views[name].append((e, _variant(e, v), cl, prob))
    return views


def _variant(e: Example, v: int) -> LabelledScan:
    """The example's recorded scan (``v = -1``), validation view ``v >= 0`` or training copy ``-2 - v``."""
    return e.scan if v == -1 else e.views[v] if v >= 0 else e.copies[-2 - v]


def _groups(rows: Sequence[Held]) -> tuple[dict[str, list[Held]], dict[int, list[Held]]]:
    """The rows of each positive bag and of each people-free fold."""
    bags: dict[str, list[Held]] = {}
    folds: dict[int, list[Held]] = {}
    for r in rows:
        if r[1].positive:
            bags.setdefault(r[0].bag, []).append(r)
        else:
            folds.setdefault(r[0].fold, []).append(r)
    return dict(sorted(bags.items())), dict(sorted(folds.items()))


def _score(rows: Sequence[Held], cfg: LegDetectorConfig, leg: float, person: float, single: float) -> LegScores:
    sc = LegScores()
    for _, s, cl, p in rows:
        det = assemble(cl, p, leg, cfg, person, single)
        if s.positive:
            sc.add_positive(det, s, 0.15, cfg.pair_distance)
        else:
            sc.add_negative(det)
    return sc


def _pool(scores: Sequence[LegScores]) -> LegScores:
    out = LegScores()
    for s in scores:
        out.add(s)
    return out


@dataclass
class Table:
    """Scores per positive bag and per people-free fold at each setting of a threshold grid."""

    settings: list[tuple[float, ...]]
    bags: dict[str, list[LegScores]]
    folds: dict[int, list[LegScores]]
    fold_of_bag: dict[str, int]

    def best(self, objective: str, bags: Sequence[str], folds: Sequence[int], max_fp: float | None) -> int:
        """Index of the setting with the best mean ``objective`` (a :class:`LegScores` attribute) over
        ``bags``, among those with at most ``max_fp`` people per people-free scan pooled over
        ``folds`` (the fewest false people when none is within it; no bound with ``None``)."""
        best_i, best_v = -1, -math.inf
        low_i, low_fp = 0, math.inf
        for i in range(len(self.settings)):
            fp = _pool([self.folds[f][i] for f in folds]).false_people_per_scan
            v = float(np.mean([getattr(self.bags[b][i], objective) for b in bags]))
            if (max_fp is None or fp <= max_fp) and v > best_v:
                best_i, best_v = i, v
            if fp < low_fp:
                low_i, low_fp = i, fp
        return best_i if best_i >= 0 else low_i

    def leave_one_out(self, objective: str, max_fp: float | None) -> tuple[dict[str, Any], LegScores]:
        """Each bag at the setting chosen without it (and without its people-free fold), and the
        people-free folds pooled at those settings."""
        per_bag: dict[str, Any] = {}
        negs = []
        for b in self.bags:
            k = self.fold_of_bag[b]
            others = [f for f in self.folds if f != k]
            i = self.best(objective, [o for o in self.bags if o != b], others, max_fp)
            sc, neg = self.bags[b][i], self.folds.get(k, [LegScores()] * len(self.settings))[i]
            negs.append(neg)
            per_bag[b] = {"setting": list(self.settings[i]), **_brief(sc), **_brief_negative(neg)}
        return per_bag, _pool(negs)


def _brief(sc: LegScores) -> dict[str, Any]:
    return {
        "precision": sc.precision,
        "recall": sc.recall,
        "f1": sc.f1,
        "strict_precision": sc.strict_precision,
        "strict_f1": sc.strict_f1,
        "people_recall": sc.people_recall,
        "labels": sc.labels,
        "scans": sc.positive_scans,
        "unscored": sc.unscored,
    }


def _brief_negative(sc: LegScores) -> dict[str, Any]:
    return {
        "people_free_scans": sc.negative_scans,
        "false_people_per_scan": sc.false_people_per_scan,
        "false_legs_per_scan": sc.false_legs_per_scan,
    }


def table(rows: Sequence[Held], cfg: LegDetectorConfig, settings: Sequence[tuple[float, float, float]]) -> Table:
    """Scores of ``rows`` at each ``(leg, person, single)`` threshold setting."""
    bags, folds = _groups(rows)
    return Table(
        list(settings),
        {b: [_score(r, cfg, *st) for st in settings] for b, r in bags.items()},
        {f: [_score(r, cfg, *st) for st in settings] for f, r in folds.items()},
        {b: r[0][0].fold for b, r in bags.items()},
    )


def leg_view(rows: Sequence[Held], cfg: LegDetectorConfig) -> dict[str, Any]:
    """Leave-one-bag-out leg figures of one view (people from pairs only, at the leg threshold)."""
    tab = table(rows, cfg, [(t, t, 1.01) for t in LEG_THRESHOLDS])
    per_bag, neg = tab.leave_one_out("f1", None)
    # the stricter score (transient detections outside the arc count as false), its thresholds chosen by it
    strict, _ = tab.leave_one_out("strict_f1", None)
    i_all = tab.best("f1", list(tab.bags), list(tab.folds), None)
    curve = []
    for i, (t, _, _) in enumerate(tab.settings):
        pos = _pool([v[i] for v in tab.bags.values()])
        n = _pool([v[i] for v in tab.folds.values()])
        curve.append(
            {
                "threshold": t,
                "precision": pos.precision,
                "recall": pos.recall,
                "f1": pos.f1,
                "mean_bag_f1": float(np.mean([v[i].f1 for v in tab.bags.values()])),
                "false_legs_per_scan": n.false_legs_per_scan,
            }
        )
    return {
        "bags": per_bag,
        "mean_f1": float(np.mean([v["f1"] for v in per_bag.values()])),
        "min_f1": float(np.min([v["f1"] for v in per_bag.values()])),
        "strict_bags": {
            b: {k: v[k] for k in ("setting", "strict_precision", "recall", "strict_f1")} for b, v in strict.items()
        },
        "mean_strict_f1": float(np.mean([v["strict_f1"] for v in strict.values()])),
        "false_legs_per_scan": neg.false_legs_per_scan,
        "f1_threshold": tab.settings[i_all][0],
        "curve": curve,
    }


def people_view(rows: Sequence[Held], cfg: LegDetectorConfig, leg: float, max_fp: float) -> dict[str, Any]:
    """Person thresholds (module docstring) at leg threshold ``leg``, left out per bag and pooled."""
    settings = [(leg, p, s) for p in PERSON_THRESHOLDS for s in SINGLE_THRESHOLDS]
    tab = table(rows, cfg, settings)
    per_bag, neg = tab.leave_one_out("people_recall", max_fp)
    i_all = tab.best("people_recall", list(tab.bags), list(tab.folds), max_fp)
    return {
        "bags": per_bag,
        "mean_people_recall": float(np.mean([v["people_recall"] for v in per_bag.values()])),
        "mean_f1": float(np.mean([v["f1"] for v in per_bag.values()])),
        "false_people_per_scan": neg.false_people_per_scan,
        "people_free_scans": neg.negative_scans,
        "person_threshold": tab.settings[i_all][1],
        "single_leg_threshold": tab.settings[i_all][2],
    }


#: A label that moved less than this (m) from the nearest label of the scan ``STILL_LAG`` s before is still.
STILL_DISTANCE = 0.05
STILL_LAG = 0.4


def label_motion(rows: Sequence[Held]) -> dict[int, FloatArray]:
    """For each positive held-out row (by ``id`` of its scan): ``(K,)`` how far (m) each label lies
    from the nearest label of the bag's scan nearest to ``STILL_LAG`` s before it (``nan`` without
    one within half of that)."""
    out: dict[int, FloatArray] = {}
    by_bag: dict[str, list[LabelledScan]] = {}
    for _, s, _, _ in rows:
        if s.positive:
            by_bag.setdefault(s.source + s.topic, []).append(s)
    for scans in by_bag.values():
        scans.sort(key=lambda s: s.order)
        t = np.array([s.scan.stamp for s in scans])
        for k, s in enumerate(scans):
            d = np.full(s.labels.shape[0], np.nan)
            j = int(np.argmin(np.abs(t - (t[k] - STILL_LAG))))
            if j < k and abs(t[k] - t[j] - STILL_LAG) <= 0.5 * STILL_LAG and scans[j].labels.shape[0] and d.size:
                e = scans[j].labels
                d = np.hypot(*(s.labels[:, None, :] - e[None, :, :]).transpose(2, 0, 1)).min(axis=1)
            out[id(s)] = d
    return out


def still_view(rows: Sequence[Held], cfg: LegDetectorConfig, bags: dict[str, Any]) -> dict[str, Any]:
    """Leg recall of the still labels (moved less than ``STILL_DISTANCE`` m in ``STILL_LAG`` s: a
    standing person's legs, or a leg in stance) and of the moving ones, each bag at its held-out
    threshold (``bags``: :func:`leg_view`'s per-bag figures)."""
    motion = label_motion(rows)
    found = {"still": 0, "moving": 0}
    total = {"still": 0, "moving": 0}
    for e, s, cl, p in rows:
        if not s.positive or s.labels.shape[0] == 0:
            continue
        t = bags[e.bag]["setting"][0]
        det = assemble(cl, p, t, cfg, t, 1.01)
        _, ti = match_points(det.leg_xy, s.labels, 0.15)
        hit = np.zeros(s.labels.shape[0], dtype=bool)
        hit[ti] = True
        d = motion[id(s)]
        for name, m in (("still", d < STILL_DISTANCE), ("moving", d >= STILL_DISTANCE)):
            found[name] += int((hit & m).sum())
            total[name] += int(m.sum())
    return {
        "still_distance_m": STILL_DISTANCE,
        "lag_s": STILL_LAG,
        **{f"{n}_labels": total[n] for n in total},
        **{f"{n}_recall": found[n] / total[n] if total[n] else 0.0 for n in total},
    }


def tracking_view(rows: Sequence[Held], cfg: LegDetectorConfig, max_fp: float) -> dict[str, Any]:
    """The thresholds for tracking (module docstring): for each leg threshold, the person thresholds
    chosen at it; then the tracker over each held-out recording for each confirmation confidence."""
    bags, folds = _groups(rows)
    grid: list[dict[str, Any]] = []
    for leg in TRACK_LEG_THRESHOLDS:
        pv = people_view(rows, cfg, leg, max_fp)
        person, single = pv["person_threshold"], pv["single_leg_threshold"]
        for cc in CONFIRM_CONFIDENCES:
            tcfg = TrackerConfig(confirm_confidence=cc)
            per_bag = {}
            for b, r in bags.items():
                f, n = _track(r, cfg, tcfg, leg, person, single)[:2]
                per_bag[b] = f / n if n else 0.0
            false_tracks = scans = 0
            for r in folds.values():
                by_topic: dict[str, list[Held]] = {}
                for h in r:
                    by_topic.setdefault(h[1].topic, []).append(h)
                for seq in by_topic.values():
                    ft, ns = _track(seq, cfg, tcfg, leg, person, single)[2:]
                    false_tracks, scans = false_tracks + ft, scans + ns
            grid.append(
                {
                    "leg_threshold": leg,
                    "person_threshold": person,
                    "single_leg_threshold": single,
                    "confirm_confidence": cc,
                    "mean_track_recall": float(np.mean(list(per_bag.values()))),
                    "bags": per_bag,
                    "false_tracks_per_people_free_scan": false_tracks / scans if scans else 0.0,
                    "false_people_per_scan": pv["false_people_per_scan"],
                }
            )
    ok = [g for g in grid if g["false_tracks_per_people_free_scan"] <= max_fp]
    if ok:
        chosen = max(ok, key=lambda g: g["mean_track_recall"])
    else:  # none within the bound: the fewest false tracks among those finding most people
        good = [g for g in grid if g["mean_track_recall"] >= 0.9] or grid
        chosen = min(good, key=lambda g: g["false_tracks_per_people_free_scan"])
    return {"chosen": chosen, "within_bound": bool(ok), "grid": grid}


def _track(
    rows: Sequence[Held], cfg: LegDetectorConfig, tcfg: TrackerConfig, leg: float, person: float, single: float
) -> tuple[int, int, int, int]:
    """Run the tracker over ``rows`` (one recording, in order): labelled people found and labelled
    people, confirmed tracks on people-free scans and people-free scans."""
    tracker = PeopleTracker(tcfg)
    found = total = false_tracks = free = 0
    for _, s, cl, p in sorted(rows, key=lambda h: h[1].order):
        det = assemble(cl, p, leg, cfg, person, single)
        xy, conf, start = det.candidates()
        tracks = [t for t in tracker.update(s.scan.stamp, xy, conf, start, det.candidate_axes()) if t.confirmed]
        if s.positive:
            people = labelled_people(s.labels, cfg.pair_distance)
            txy = np.array([[t.x, t.y] for t in tracks]).reshape(-1, 2)
            pi, _ = match_points(txy, people, TRACK_RADIUS)
            found, total = found + int(pi.size), total + int(people.shape[0])
        else:
            false_tracks, free = false_tracks + len(tracks), free + 1
    return found, total, false_tracks, free


def evaluate_candidate(
    examples: Sequence[Example], cand: Candidate, hyper: Hyper, cfg: LegDetectorConfig, match: float
) -> tuple[dict[str, Any], dict[str, list[Held]]]:
    """Every view's leave-one-bag-out leg figures for ``cand`` and its selection score, and the
    held-out predictions."""
    preds = predict(examples, cand, hyper, cfg, match)
    views = {name: leg_view(rows, cfg) for name, rows in preds.items()}
    result = {
        "candidate": asdict(cand),
        "label": cand.label,
        "views": views,
        "score": float(np.mean([v["mean_f1"] for v in views.values()])),
    }
    return result, preds


_SHARED: list[Example] = []


def _evaluate_one(
    cand: Candidate, hyper: Hyper, cfg: LegDetectorConfig, match: float
) -> tuple[dict[str, Any], dict[str, list[FloatArray]]]:
    r, preds = evaluate_candidate(_SHARED, cand, hyper, cfg, match)
    return r, {name: [p for *_, p in rows] for name, rows in preds.items()}


def _held_rows(
    examples: Sequence[Example], cand: Candidate, cfg: LegDetectorConfig, probs: dict[str, list[FloatArray]]
) -> dict[str, list[Held]]:
    """The held-out rows of :func:`predict` rebuilt from their probabilities (the same order)."""
    names = ["recorded", *(p.name for p in VALIDATION_PROFILES)]
    out: dict[str, list[Held]] = {n: [] for n in names}
    it = {n: iter(probs[n]) for n in names}
    for k in sorted({e.fold for e in examples}):
        for e in (e for e in examples if e.fold == k):
            for name, s in zip(names, [e.scan, *e.views], strict=True):
                out[name].append((e, s, segment(s, cand.resample_rad, cfg, cand.segmentation), next(it[name])))
    return out


def _evaluate_all(
    examples: list[Example], cands: Sequence[Candidate], hyper: Hyper, cfg: LegDetectorConfig, match: float, jobs: int
) -> list[tuple[dict[str, Any], dict[str, list[Held]] | None]]:
    """Every candidate's evaluation, ``jobs`` at a time in forked processes (they share the scans);
    the held-out rows come back for the best candidate only."""
    if jobs <= 1 or len(cands) <= 1:
        return [evaluate_candidate(examples, c, hyper, cfg, match) for c in cands]
    import multiprocessing as mp
    from concurrent.futures import ProcessPoolExecutor

    _SHARED[:] = examples
    try:
        with ProcessPoolExecutor(max_workers=jobs, mp_context=mp.get_context("fork")) as pool:
            futures = [pool.submit(_evaluate_one, c, hyper, cfg, match) for c in cands]
            done = [f.result() for f in futures]
    finally:
        _SHARED.clear()
    best = max(range(len(done)), key=lambda i: done[i][0]["score"])
    return [(r, _held_rows(examples, cands[i], cfg, probs) if i == best else None) for i, (r, probs) in enumerate(done)]


def _grid(args: argparse.Namespace) -> list[Candidate]:
    steps: list[float | None] = [None if s in ("none", "native") else float(s) for s in args.resample_deg]
    motion = [{"none": False, "lags": True}[v] for v in args.motion]
    caps: list[float | None] = [None if s == "none" else float(s) for s in args.jump_cap]
    grid = itertools.product(
        args.model, args.features, steps, args.augment, args.segmentation, args.negatives, motion, caps
    )
    return [Candidate(m, f, r, a, g, n, mo, j) for m, f, r, a, g, n, mo, j in grid]


def run_cv(args: argparse.Namespace) -> dict[str, Any]:
    """The ``cv`` command: every candidate's figures, the chosen one and its thresholds."""
    cfg = LegDetectorConfig(motion=MotionConfig(lags=tuple(args.motion_lags)))
    hyper = Hyper(seed=args.seed)
    cands = _grid(args)
    examples = read_examples(args.pos, args.neg, args.label_topic, max(c.augment for c in cands), args.seed)
    results = []
    best: tuple[dict[str, Any], dict[str, list[Held]]] | None = None
    for cand, (r, preds) in zip(cands, _evaluate_all(examples, cands, hyper, cfg, args.match, args.jobs), strict=True):
        results.append(r)
        others = ", ".join(f"{n} {v['mean_f1']:.3f}" for n, v in r["views"].items() if n != "recorded")
        rec = r["views"]["recorded"]
        print(
            f"{cand.label:26s} LOBO mean leg F1 {rec['mean_f1']:.3f} (min {rec['min_f1']:.3f}; strict "
            f"{rec['mean_strict_f1']:.3f}); other lasers: {others}"
        )
        if preds is not None and (best is None or r["score"] > best[0]["score"]):
            best = (r, preds)
    assert best is not None
    chosen, preds = best
    tracking = tracking_view(preds["recorded"], cfg, args.max_false_people)
    still = still_view(preds["recorded"], cfg, chosen["views"]["recorded"]["bags"])
    tc = tracking["chosen"]
    people = {name: people_view(rows, cfg, tc["leg_threshold"], args.max_false_people) for name, rows in preds.items()}
    thresholds = {
        "leg_threshold": tc["leg_threshold"],
        "person_threshold": tc["person_threshold"],
        "single_leg_threshold": tc["single_leg_threshold"],
        "confirm_confidence": tc["confirm_confidence"],
        "f1_threshold": chosen["views"]["recorded"]["f1_threshold"],
    }
    report = {
        "command": "train_legs cv",
        "sources": bag_sources(args),
        "hyper": asdict(hyper),
        "match_m": args.match,
        "max_false_people": args.max_false_people,
        "motion": asdict(cfg.motion),
        "selection": "best mean over the views of the mean leave-one-bag-out leg F1",
        "candidates": [{k: v for k, v in r.items() if k != "views"} | {"views": _summary(r["views"])} for r in results],
        "chosen": chosen,
        "people": people,
        "tracking": tracking,
        "still_legs": still,
        "thresholds": thresholds,
    }
    _print_chosen(report)
    return report


def _summary(views: dict[str, Any]) -> dict[str, Any]:
    return {
        n: {k: v for k, v in view.items() if k not in ("curve", "bags", "strict_bags")} for n, view in views.items()
    }


def _print_chosen(report: dict[str, Any]) -> None:
    chosen = report["chosen"]
    print(f"\nchosen: {chosen['label']}")
    for name, v in chosen["views"].items():
        pv = report["people"][name]
        print(
            f"  {name}: mean leg F1 {v['mean_f1']:.3f}; people: found {pv['mean_people_recall']:.3f}, "
            f"false people per people-free scan {pv['false_people_per_scan']:.3f}"
        )
        for b, sc in v["bags"].items():
            pb, st = pv["bags"][b], v["strict_bags"][b]
            print(
                f"    {b:38s} leg thr {sc['setting'][0]:.2f}  P {sc['precision']:.3f}  R {sc['recall']:.3f}  "
                f"F1 {sc['f1']:.3f} (strict {st['strict_f1']:.3f} at {st['setting'][0]:.2f}) | "
                f"people found {pb['people_recall']:.3f}, "
                f"false people/scan {pb['false_people_per_scan']:.3f} ({pb['people_free_scans']} scans)"
            )
    t = report["thresholds"]
    tr = report["tracking"]["chosen"]
    print(
        f"  thresholds: leg (tracking) {t['leg_threshold']}, person {t['person_threshold']}, "
        f"lone leg {t['single_leg_threshold']}, track confirmation {t['confirm_confidence']} "
        f"(leg F1 {t['f1_threshold']}); held-out tracking: "
        f"{tr['mean_track_recall']:.3f} of the labelled people, "
        f"{tr['false_tracks_per_people_free_scan']:.3f} confirmed tracks per people-free scan"
    )
    st = report["still_legs"]
    print(
        f"  leg recall of the still labels (moved < {st['still_distance_m']} m in {st['lag_s']} s): "
        f"{st['still_recall']:.3f} of {st['still_labels']}; of the moving ones {st['moving_recall']:.3f} "
        f"of {st['moving_labels']}"
    )


def save_checked(model: Any, exported: FloatArray, sklearn: FloatArray, out: Path) -> None:
    """Save ``model`` to ``out`` once its probabilities ``exported`` match scikit-learn's ``sklearn``."""
    gap = float(np.abs(np.asarray(exported) - np.asarray(sklearn)).max(initial=0.0))
    if gap > 1e-6:
        raise SystemExit(f"the exported model differs from scikit-learn by {gap}")
    model.save(out)


def write_report(report: dict[str, Any], path: Path | None) -> None:
    """Write a cv report as JSON (parents created; nothing without ``path``)."""
    if path is None:
        return
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
    print(f"wrote {path}")


def dispatch(
    args: argparse.Namespace,
    min_bags: int,
    what: str,
    cv: Callable[[argparse.Namespace], dict[str, Any]],
    fit_model: Callable[[argparse.Namespace], object],
) -> int:
    """Run a training command line's sub-command: ``cv`` (its report written to ``--json``) or ``fit``,
    once there are ``min_bags`` positive bags (else exit naming ``what`` needs them)."""
    if len(args.pos) < min_bags:
        raise SystemExit(f"{what} needs {min_bags} or more positive bags")
    if args.command == "cv":
        write_report(cv(args), args.json)
    else:
        fit_model(args)
    return 0


def parsers(name: str, description: str) -> tuple[argparse.ArgumentParser, Any, argparse.ArgumentParser]:
    """The command line of ``python -m wheelchair_assist.perception.NAME``: the parser, its
    sub-command set and the options every sub-command takes (:func:`common_arguments`)."""
    ap = argparse.ArgumentParser(prog=f"python -m wheelchair_assist.perception.{name}", description=description)
    return ap, ap.add_subparsers(dest="command", required=True), common_arguments()


def common_arguments() -> argparse.ArgumentParser:
    """The options of every training command: the bags, the label topic, the match distance, the seed."""
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--pos", type=Path, action="append", required=True, help="bag with labelled scans")
    common.add_argument("--neg", type=Path, action="append", required=True, help="people-free bag")
    common.add_argument("--label-topic", default="/leg_cluster_positions")
    common.add_argument("--match", type=float, default=0.1, help="cluster-to-label distance of a leg (m)")
    common.add_argument("--seed", type=int, default=0)
    return common


def bag_sources(args: argparse.Namespace) -> list[dict[str, str]]:
    return [
        {"name": p.name, "sha256": sha256(p), "role": "pos" if k < len(args.pos) else "neg"}
        for k, p in enumerate([*args.pos, *args.neg])
    ]


_T = TypeVar("_T")


def read_cv(args: argparse.Namespace, kind: str, parse: Callable[[dict[str, Any]], _T]) -> tuple[dict[str, Any], _T]:
    """The ``fit`` command's cv report (``--from-cv``) and what ``parse`` reads from it; exits when
    there is none, when it is not a ``kind`` report, or when it cross-validated other bags than these."""
    if args.from_cv is None:
        raise SystemExit("fit needs --from-cv CV.json (the report of the cv command)")
    try:
        cv = json.loads(Path(args.from_cv).read_text(encoding="utf-8"))
        parsed = parse(cv)
        theirs = sorted(s["sha256"] for s in cv["sources"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise SystemExit(f"{args.from_cv}: not a {kind}: {exc}") from None
    if sorted(s["sha256"] for s in bag_sources(args)) != theirs:
        raise SystemExit(f"{args.from_cv}: cross-validated on other bags than these")
    return cv, parsed


def _chosen(cv: dict[str, Any]) -> tuple[Candidate, dict[str, float], LegDetectorConfig]:
    motion = cv.get("motion", {})
    return (
        Candidate(**cv["chosen"]["candidate"]),
        {k: float(v) for k, v in cv["thresholds"].items()},
        LegDetectorConfig(motion=MotionConfig(**{**motion, "lags": tuple(motion.get("lags", MotionConfig().lags))})),
    )


def run_fit(args: argparse.Namespace) -> TreeEnsemble:
    """The ``fit`` command: the chosen candidate trained on every scan."""
    hyper = Hyper(seed=args.seed)
    cv, (cand, thresholds, cfg) = read_cv(args, "cv report", _chosen)
    chosen, sources = cv["chosen"], bag_sources(args)
    examples = read_examples(args.pos, args.neg, args.label_topic, cand.augment, args.seed)
    xs, ys = [], []
    for v in [-1, *(-2 - j for j in range(cand.augment))]:
        seg = {id(e): segment(_variant(e, v), cand.resample_rad, cfg, cand.segmentation) for e in examples}
        motion = motion_rows(examples, seg, v, cfg) if cand.motion else None
        for e in examples:
            m = None if motion is None else motion[id(e)]
            x, y = example_rows(_variant(e, v), seg[id(e)], args.match, cand.negatives, m)
            xs.append(x)
            ys.append(y)
    x, y = np.concatenate(xs), np.concatenate(ys)
    clf = fit(x, y, cand, hyper)
    meta: dict[str, Any] = {
        "threshold": thresholds["leg_threshold"],
        "person_threshold": thresholds["person_threshold"],
        "single_leg_threshold": thresholds["single_leg_threshold"],
        "f1_threshold": thresholds["f1_threshold"],
        "confirm_confidence": thresholds["confirm_confidence"],
        "resample_deg": cand.resample_deg,
        "segmentation": cand.segmentation,
        "motion_lags": list(cfg.motion.lags) if cand.motion else None,
        "jump_cap_m": cand.jump_cap,
        "candidate": asdict(cand),
        "hyper": asdict(hyper),
        "match_m": args.match,
        "sources": sources,
        "cross_validated": {
            name: {
                "mean_leg_f1": v["mean_f1"],
                "bags": {b: s["f1"] for b, s in v["bags"].items()},
                "mean_strict_leg_f1": v["mean_strict_f1"],
            }
            for name, v in chosen["views"].items()
        },
    }
    names = FEATURE_NAMES + (motion_feature_names(cfg.motion.lags) if cand.motion else ())
    model = export(clf, meta, names)
    xm = _masked(x, cand)
    save_checked(model, model.leg_probability(xm), clf.predict_proba(xm)[:, 1], args.out)
    print(f"trained {cand.label} on {int((y == 1).sum())} legs and {int((y == 0).sum())} others")
    print(f"wrote {args.out}")
    return model


def main(argv: Sequence[str] | None = None) -> int:
    ap, sub, common = parsers(
        "train_legs", "Choose the leg classifier by leave-one-bag-out cross-validation (cv) and train it (fit)."
    )
    q = sub.add_parser("cv", parents=[common], help="leave-one-bag-out cross-validation of the candidates")
    q.add_argument("--model", nargs="+", choices=["gb", "rf"], default=["gb", "rf"])
    q.add_argument("--features", nargs="+", choices=sorted(FEATURE_SETS), default=sorted(FEATURE_SETS))
    q.add_argument("--resample-deg", nargs="+", default=["none"], help="angular steps (deg) or none")
    q.add_argument("--augment", nargs="+", type=int, default=[0], help="other-laser copies per training scan")
    q.add_argument("--segmentation", nargs="+", choices=["euclidean", "runs"], default=["euclidean", "runs"])
    q.add_argument("--negatives", nargs="+", choices=list(NEGATIVES), default=list(NEGATIVES))
    q.add_argument(
        "--motion", nargs="+", choices=["none", "lags"], default=["none", "lags"], help="displacement features"
    )
    q.add_argument("--motion-lags", nargs="+", type=float, default=list(MotionConfig().lags), help="their lags (s)")
    q.add_argument(
        "--jump-cap", nargs="+", default=["none"], help="caps (m) of the jumps to the neighbouring clusters, or none"
    )
    q.add_argument("--max-false-people", type=float, default=0.15, help="per people-free scan")
    q.add_argument("--jobs", type=int, default=1, help="candidates evaluated at once (processes)")
    q.add_argument("--json", type=Path, default=None, help="write the report")
    q = sub.add_parser("fit", parents=[common], help="train the chosen candidate on every bag")
    q.add_argument("--from-cv", type=Path, default=None, help="the cv report naming the chosen candidate")
    q.add_argument("--out", type=Path, default=default_model_path())
    return dispatch(ap.parse_args(argv), 2, "leave-one-bag-out", run_cv, run_fit)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
