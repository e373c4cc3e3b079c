"""Train the leg classifier on labelled bags and export it for numpy (needs scikit-learn: the ``learn`` extra).

Usage (the shipped model was made with exactly this command, the other options at their defaults)::

    python -m wheelchair_assist.perception.train_legs \\
        --pos ../shared/data/legs/leg_tracker_positive_2_extracted.bag \\
        --neg ../shared/data/legs/leg_tracker_negative_2.bag \\
        --out src/wheelchair_assist/perception/data/legs_model.npz

Examples come from the training part of the block split (:func:`~.dataset.held_out` false). A
cluster of a positive bag whose centroid is within ``--match`` m of a label is a leg; the other
clusters of a positive bag are not used (people outside the labelled area would be mislabelled),
except those at a bearing beyond +/- ``--arc-deg`` (20) degrees, outside the labelled arc, and
more than 0.5 m from every label: the clutter of the labelled room, used as hard negatives
(``--no-hard-negatives`` leaves them out; cross-validated F1 0.58 without them, 0.65 with).
Every cluster of a people-free bag is a negative. Negatives outnumber legs by about 300 to 1:
legs are weighted so that both classes weigh the same.

The model is gradient-boosted trees (``--model gb``, the default) or a random forest (``rf``),
exported as a :class:`~.classifier.TreeEnsemble` ``.npz`` with, in its metadata, the training
sources (name, SHA-256), the split, the options and the scores on the held-out part. The decision
threshold is chosen on the training part only, by cross-validation over its blocks of scans: the
threshold with the best F1 on the positive scans among those giving at most ``--max-false-people``
people per people-free scan.
"""

from __future__ import annotations

import argparse
import hashlib
import sys
import zlib
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..geometry import FloatArray
from ..io.rosbag1 import open_bag
from .classifier import TreeEnsemble, default_model_path
from .config import LegDetectorConfig
from .dataset import SPLIT_BLOCK, SPLIT_PERIOD, LabelledScan, held_out, labelled_scans
from .features import FEATURE_NAMES, Clusters, segment_scan
from .legeval import LegScores, score_probabilities, score_scans
from .legs import LegDetector
from .scan import LaserScan

Segmented = tuple[LabelledScan, Clusters, int]  # scan, its clusters, its block id


def sha256(path: str | Path) -> str:
    """Hex SHA-256 of a file."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def block_id(source_index: int, topic: str, order: int) -> int:
    """A stable id of the block of scans that scan ``order`` of ``topic`` in source ``source_index`` is in."""
    return (source_index * 4096 + zlib.crc32(topic.encode()) % 4096) * 100_000 + order // SPLIT_BLOCK


def degrade(scan: LaserScan, rng: np.random.Generator, max_noise: float) -> LaserScan:
    """A copy of ``scan`` as a coarser, noisier laser would see it: every ``k``-th range held for ``k``
    beams (``k`` drawn in 1..3; several lasers repeat ranges so) plus Gaussian range noise of a
    standard deviation drawn in ``[0, max_noise]`` m."""
    r = scan.ranges.copy()
    k = int(rng.integers(1, 4))
    if k > 1:
        r = r[(np.arange(r.size) // k) * k]
    r = r + rng.normal(0.0, rng.uniform(0.0, max_noise), r.size)
    return LaserScan.from_ranges(r, scan.angles, scan.range_min, scan.range_max, stamp=scan.stamp)


def read_sources(
    pos: Sequence[Path],
    neg: Sequence[Path],
    label_topic: str,
    cfg: LegDetectorConfig,
    augment: int = 0,
    max_noise: float = 0.03,
    rng: np.random.Generator | None = None,
) -> list[Segmented]:
    """Every scan of the bags, segmented, with its block id; checks each bag's role. With
    ``augment`` K, each scan of the training part also gives K degraded copies (:func:`degrade`),
    which share its block (so they never leak across cross-validation folds) and are never scored."""
    gen = np.random.default_rng(0) if rng is None else rng
    out: list[Segmented] = []
    for i, path in enumerate([*pos, *neg]):
        want_positive = i < len(pos)
        with open_bag(path) as bag:
            for s in labelled_scans(bag, None, label_topic):
                if s.positive != want_positive:
                    kind = "labels" if s.positive else "no labels"
                    raise SystemExit(f"{path}: has {kind} on {label_topic}, against its --pos/--neg role")
                block = block_id(i, s.topic, s.order)
                out.append((s, segment_scan(s.scan, cfg.segmentation), block))
                if held_out(s.order):
                    continue
                for _ in range(augment):
                    copy = replace(s, scan=degrade(s.scan, gen, max_noise), augmented=True)
                    out.append((copy, segment_scan(copy.scan, cfg.segmentation), block))
    return out


def training_rows(
    scans: Sequence[Segmented], match: float, arc_deg: float | None = None
) -> tuple[FloatArray, np.ndarray, np.ndarray]:
    """Features ``(R, F)``, labels ``(R,)`` (1 leg, 0 not) and block ids ``(R,)`` of the training rows.

    With ``arc_deg``, the clusters of positive scans at a bearing beyond +/- ``arc_deg`` degrees and
    more than 0.5 m from every label are negatives too.
    """
    xs, ys, bs = [np.zeros((0, len(FEATURE_NAMES)))], [np.zeros(0, int)], [np.zeros(0, int)]
    for s, cl, block in scans:
        if cl.size == 0:
            continue
        if s.positive:
            if s.labels.shape[0] == 0:
                continue
            d = np.hypot(*(cl.centroids[:, None, :] - s.labels[None, :, :]).transpose(2, 0, 1)).min(axis=1)
            leg = d <= match
            keep = leg.copy()
            if arc_deg is not None:
                bearing = np.degrees(np.abs(np.arctan2(cl.centroids[:, 1], cl.centroids[:, 0])))
                keep |= (bearing > arc_deg) & (d > 0.5)
            xs.append(cl.features[keep])
            ys.append(leg[keep].astype(int))
            bs.append(np.full(int(keep.sum()), block))
        else:
            xs.append(cl.features)
            ys.append(np.zeros(cl.size, int))
            bs.append(np.full(cl.size, block))
    return np.concatenate(xs), np.concatenate(ys), np.concatenate(bs)


def fit(x: FloatArray, y: np.ndarray, args: argparse.Namespace) -> Any:
    """A scikit-learn classifier fitted with balanced class weights; the features of
    ``args.drop_features`` are held constant, so that no tree splits on them."""
    x = x.copy()
    for name in args.drop_features:
        x[:, FEATURE_NAMES.index(name)] = 0.0
    try:
        from sklearn.ensemble import GradientBoostingClassifier, RandomForestClassifier
    except ImportError:
        raise SystemExit("training needs scikit-learn: pip install 'wheelchair-assist[learn]'") from None
    n_pos, n_neg = int((y == 1).sum()), int((y == 0).sum())
    if n_pos == 0 or n_neg == 0:
        raise SystemExit(f"need both classes to train, got {n_pos} legs and {n_neg} others")
    w = np.where(y == 1, n_neg / n_pos, 1.0)
    if args.model == "rf":
        clf: Any = RandomForestClassifier(
            n_estimators=args.trees, max_depth=args.depth, min_samples_leaf=2, random_state=args.seed
        )
    else:
        clf = GradientBoostingClassifier(
            n_estimators=args.trees,
            max_depth=args.depth,
            learning_rate=args.learning_rate,
            subsample=0.8,
            random_state=args.seed,
        )
    clf.fit(x, y, sample_weight=w)
    return clf


def export(clf: Any, metadata: dict[str, Any]) -> TreeEnsemble:
    """A fitted random forest or gradient-boosting classifier as a :class:`TreeEnsemble`."""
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
        x0 = np.zeros((1, len(FEATURE_NAMES)))
        lr = float(clf.learning_rate)
        bias = float(clf.decision_function(x0)[0] - lr * sum(float(e.predict(x0)[0]) for e in ests))
        return TreeEnsemble(feat, thr, left, right, val, "logit", bias, lr, FEATURE_NAMES, meta)
    return TreeEnsemble(feat, thr, left, right, val, "mean", 0.0, 1.0, FEATURE_NAMES, meta)


def choose_threshold(
    train: Sequence[Segmented], args: argparse.Namespace, cfg: LegDetectorConfig
) -> tuple[float, LegScores]:
    """Cross-validated threshold (see the module docstring) and the cross-validated scores at it."""
    blocks = np.unique([b for _, _, b in train])
    perm = np.random.default_rng(args.seed).permutation(blocks)
    fold_of = {int(b): i % args.folds for i, b in enumerate(perm)}
    scored: list[tuple[LabelledScan, Clusters, FloatArray]] = []
    for f in range(args.folds):
        inner = [s for s in train if fold_of[s[2]] != f]
        outer = [s for s in train if fold_of[s[2]] == f]
        x, y, _ = training_rows(inner, args.match, args.arc_deg)
        clf = fit(x, y, args)
        for s, cl, _ in outer:
            if s.augmented:
                continue
            prob = clf.predict_proba(cl.features)[:, 1] if cl.size else np.zeros(0)
            scored.append((s, cl, prob))
    best: tuple[float, float, LegScores] | None = None
    for thr in np.round(np.arange(0.05, 0.96, 0.05), 2):
        sc = score_probabilities(scored, float(thr), cfg)
        ok = sc.false_people_per_scan <= args.max_false_people
        if ok and (best is None or sc.f1 > best[1]):
            best = (float(thr), sc.f1, sc)
    if best is None:
        raise SystemExit(f"no threshold gives <= {args.max_false_people} false people per scan in cross-validation")
    return best[0], best[2]


def _fmt(d: dict[str, float | int]) -> str:
    return ", ".join(f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}" for k, v in d.items())


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m wheelchair_assist.perception.train_legs",
        description="Train the leg classifier (see the module docstring).",
    )
    ap.add_argument("--pos", type=Path, action="append", required=True, help="bag with labelled scans")
    ap.add_argument("--neg", type=Path, action="append", required=True, help="people-free bag")
    ap.add_argument("--out", type=Path, default=default_model_path())
    ap.add_argument("--label-topic", default="/leg_cluster_positions")
    ap.add_argument("--model", choices=["gb", "rf"], default="gb")
    ap.add_argument("--trees", type=int, default=300)
    ap.add_argument("--depth", type=int, default=3)
    ap.add_argument("--learning-rate", type=float, default=0.05)
    ap.add_argument("--match", type=float, default=0.1, help="cluster-to-label distance of a leg (m)")
    ap.add_argument("--arc-deg", type=float, default=20.0, help="hard negatives beyond this bearing (deg)")
    ap.add_argument("--no-hard-negatives", action="store_true", help="do not use the positive bags' clutter")
    ap.add_argument("--augment", type=int, default=0, help="degraded copies of each training scan")
    ap.add_argument("--max-noise", type=float, default=0.03, help="largest range noise of a copy (m)")
    ap.add_argument("--drop-features", default="", help="comma-separated features the trees may not use")
    ap.add_argument("--folds", type=int, default=5)
    ap.add_argument("--max-false-people", type=float, default=0.15)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    if args.no_hard_negatives:
        args.arc_deg = None
    args.drop_features = [f for f in args.drop_features.split(",") if f]
    unknown = [f for f in args.drop_features if f not in FEATURE_NAMES]
    if unknown:
        raise SystemExit(f"--drop-features: unknown {unknown}; the features are {', '.join(FEATURE_NAMES)}")

    cfg = LegDetectorConfig()
    rng = np.random.default_rng(args.seed)
    sources = read_sources(args.pos, args.neg, args.label_topic, cfg, args.augment, args.max_noise, rng)
    train = [s for s in sources if not held_out(s[0].order)]
    test = [s[0] for s in sources if held_out(s[0].order) and not s[0].augmented]
    x, y, _ = training_rows(train, args.match, args.arc_deg)
    print(f"training rows: {int((y == 1).sum())} legs, {int((y == 0).sum())} others; held out: {len(test)} scans")
    thr, cv = choose_threshold(train, args, cfg)
    print(f"threshold {thr:.2f}; cross-validated on the training part: {_fmt(cv.as_dict())}")
    clf = fit(x, y, args)
    meta: dict[str, Any] = {
        "threshold": thr,
        "options": {
            k: (str(v) if isinstance(v, Path) else v) for k, v in vars(args).items() if k not in ("pos", "neg")
        },
        "split": {"block": SPLIT_BLOCK, "period": SPLIT_PERIOD},
        "sources": [
            {"name": p.name, "sha256": sha256(p), "role": "pos" if k < len(args.pos) else "neg"}
            for k, p in enumerate([*args.pos, *args.neg])
        ],
        "cross_validated": cv.as_dict(),
    }
    model = export(clf, meta)
    gap = float(np.abs(model.leg_probability(x) - clf.predict_proba(x)[:, 1]).max())
    if gap > 1e-6:
        raise SystemExit(f"the exported model differs from scikit-learn by {gap}")
    scores = score_scans(LegDetector(cfg, model), test)
    model.metadata["held_out"] = scores.as_dict()
    model.save(args.out)
    print(f"held out: {_fmt(scores.as_dict())}")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
