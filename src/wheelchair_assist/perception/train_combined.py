"""Choose and train the combined leg classifier by nested leave-one-bag-out cross-validation (the ``learn`` extra).

The combined classifier (:class:`~.classifier.CombinedClassifier`) takes a cluster for a leg when
the motion model (geometry and displacements, :mod:`~.motion`) says so, or the geometry-only model
says so at a stricter threshold (its log-odds lowered by ``shift``; :func:`~.classifier.combine_probabilities`):
walking legs are found by their motion, standing legs by their shape. Both models are gradient
boosting on leg_tracker's clusters (``euclidean``) with background negatives (the candidates
``gb/all/native/aug0/euclidean/background`` with and without ``/motion`` of :mod:`~.train_legs`);
``rule`` ``always`` applies the shift to every cluster, ``known`` only to those whose displacements
are all known (the others get the larger of the two probabilities).

**Nested cross-validation (``cv``).** The outer folds are :mod:`~.train_legs`'s: fold ``k`` holds
out positive bag ``k`` and the ``k``-th sixth of the people-free bag. For each outer fold, the rule,
the shift and the leg threshold are chosen on the *training* bags only: each of the five is held out
in turn (an inner fold), both models are trained on the other four (and their people-free sixths)
and score it; the setting with the best mean inner leg F1 (the strict F1 for the strict column) is
then applied to the outer models' predictions of bag ``k``, which no choice has seen. The person
thresholds and the leg threshold for tracking are chosen the same way (:func:`~.train_legs.tracking_view`
on the inner predictions), and give each bag's people found and the false people on its people-free
sixth. The single models are scored by the same nesting (``shift`` ``inf``: the motion model;
``geometry``: the geometry model alone). The shipped setting is the one the same choice makes on
the six outer folds' predictions, its thresholds for tracking by :func:`~.train_legs.tracking_view`
on them.

**The shifts** (``--shifts``, default :data:`SHIFTS`): over the full grid the nesting chose shifts
of 3-5 (mean F1 0.900) and lost the simulator's standing people (4% found; the bags' people walk), so
the shipped model was chosen within ``--shifts 0 0.5``: the largest shift at which
``wheelchair-assist eval velocity --seed K`` (K = 1, 2, 3) found the standing people at least as
often as the geometry-only model (README, "Perception on real data").

**The model (``fit``).** Both models trained on every scan, written as one ``.npz`` with the
chosen rule, shift and thresholds (:meth:`~.classifier.CombinedClassifier.save`); ``fit`` prints no
score. With ``--augment K`` the geometry model also learns from K copies of each scan as another
laser would see it, one of two in a smaller room (:func:`~.dataset.random_profile`: a wall behind the
people, who in the bags walk in open space). The shipped ``legs_model_combined.npz``, the default
detector, was made with (``D=../shared/data/legs``, ``P`` the six ``--pos`` bags, as in
:mod:`~.train_legs`; 72 fits, about 42 min on one core with the copies, then 8 min of scoring with
the single models; ``--cache`` keeps the held-out predictions, so a second run only scores)::

    python -m wheelchair_assist.perception.train_combined cv $P --neg $D/leg_tracker_negative_2.bag \\
        --shifts 0 0.5 --augment 2 --cache results/legs_combined_preds.npz --json results/legs_combined_cv.json
    python -m wheelchair_assist.perception.train_combined fit $P --neg $D/leg_tracker_negative_2.bag \\
        --from-cv results/legs_combined_cv.json --out src/wheelchair_assist/perception/data/legs_model_combined.npz

The shift's bound came from the full grid without copies (the same ``cv`` without ``--shifts`` and
``--augment``, ``--json results/legs_combined_cv_full.json``; 26 min of scoring).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..geometry import FloatArray
from .classifier import CombinedClassifier, combine_probabilities, default_model_path
from .config import LegDetectorConfig, MotionConfig
from .features import FEATURE_NAMES, Clusters
from .legeval import LegScores
from .motion import UNKNOWN, motion_feature_names
from .train_legs import (
    LEG_THRESHOLDS,
    Candidate,
    Example,
    Held,
    Hyper,
    _masked,
    _pool,
    _score,
    bag_sources,
    dispatch,
    example_rows,
    export,
    fit,
    motion_rows,
    parsers,
    read_cv,
    read_examples,
    save_checked,
    segment,
    table,
    tracking_view,
)

GEOMETRY = Candidate("gb", "all", None, 0, "euclidean", "background", False)
MOTION = Candidate("gb", "all", None, 0, "euclidean", "background", True)
#: The geometry model's log-odds offsets tried (``inf``: the motion model alone).
SHIFTS: tuple[float, ...] = (0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0, math.inf)
RULES: tuple[str, ...] = ("always", "known")
N_GEOMETRY = len(FEATURE_NAMES)


@dataclass(frozen=True)
class Setting:
    """How the two probabilities combine: ``rule`` (``always``, ``known`` or ``geometry``: the
    geometry model alone) and ``shift``."""

    rule: str
    shift: float

    @property
    def label(self) -> str:
        if self.rule == "geometry":
            return "geometry only"
        if math.isinf(self.shift):
            return "motion only"
        return f"{self.rule}/shift {self.shift:g}"


COMBINED: tuple[Setting, ...] = tuple(
    Setting(r, s) for r in RULES for s in SHIFTS if not (r == "known" and math.isinf(s))
)
SINGLE: tuple[Setting, ...] = (Setting("geometry", 0.0), Setting("always", math.inf))


@dataclass(frozen=True, eq=False)
class Data:
    """Every example's clusters, training rows (geometry and displacements; labels) and features."""

    examples: list[Example]
    clusters: dict[int, Clusters]
    x: dict[int, FloatArray]  # training rows (R, F + L)
    y: dict[int, np.ndarray]
    features: dict[int, FloatArray]  # every cluster (C, F + L)
    copy_x: dict[int, FloatArray]  # the geometry model's extra rows from the training copies (R', F)
    copy_y: dict[int, np.ndarray]


def prepare(examples: list[Example], cfg: LegDetectorConfig, match: float) -> Data:
    """Segment every recorded scan, add its displacements, make its training rows; the geometric rows
    of its training copies (other lasers, smaller rooms: :func:`~.dataset.random_profile`) too."""
    clusters = {id(e): segment(e.scan, None, cfg, MOTION.segmentation) for e in examples}
    motion = motion_rows(examples, clusters, -1, cfg)
    x, y, feats, cx, cy = {}, {}, {}, {}, {}
    for e in examples:
        cl, m = clusters[id(e)], motion[id(e)]
        x[id(e)], y[id(e)] = example_rows(e.scan, cl, match, MOTION.negatives, m)
        feats[id(e)] = np.hstack([cl.features, m])
        rows = [
            example_rows(c, segment(c, None, cfg, GEOMETRY.segmentation), match, GEOMETRY.negatives) for c in e.copies
        ]
        cx[id(e)] = np.concatenate([r[0] for r in rows]) if rows else np.zeros((0, N_GEOMETRY))
        cy[id(e)] = np.concatenate([r[1] for r in rows]) if rows else np.zeros(0, int)
    return Data(examples, clusters, x, y, feats, cx, cy)


def candidates(jump_cap: float | None, augment: int = 0) -> tuple[Candidate, Candidate]:
    """The geometry and the motion model's candidates with the jumps capped at ``jump_cap`` (m; ``None``:
    not), the geometry model also trained on ``augment`` copies of each scan."""
    return replace(GEOMETRY, jump_cap=jump_cap, augment=augment), replace(MOTION, jump_cap=jump_cap)


def _fit_pair(data: Data, excluded: set[int], hyper: Hyper, models: tuple[Candidate, Candidate]) -> tuple[Any, Any]:
    """The geometry and the motion model (``models``' candidates) trained on the folds not in
    ``excluded`` (the geometry model on their training copies too)."""
    keep = [e for e in data.examples if e.fold not in excluded]
    x = np.concatenate([data.x[id(e)] for e in keep])
    y = np.concatenate([data.y[id(e)] for e in keep])
    gx = np.concatenate([x[:, :N_GEOMETRY], *(data.copy_x[id(e)] for e in keep)])
    gy = np.concatenate([y, *(data.copy_y[id(e)] for e in keep)])
    geo, mot = models
    return fit(gx, gy, geo, hyper), fit(x, y, mot, hyper)


Pred = tuple[Example, FloatArray, FloatArray, np.ndarray]  # example, geometry and motion probabilities, known


def _predict(data: Data, fitted: tuple[Any, Any], fold: int, models: tuple[Candidate, Candidate]) -> list[Pred]:
    geo, mot = models
    out: list[Pred] = []
    for e in (e for e in data.examples if e.fold == fold):
        f = data.features[id(e)]
        if f.shape[0] == 0:
            out.append((e, np.zeros(0), np.zeros(0), np.zeros(0, dtype=bool)))
            continue
        pg = np.asarray(fitted[0].predict_proba(_masked(f[:, :N_GEOMETRY], geo))[:, 1])
        pm = np.asarray(fitted[1].predict_proba(_masked(f, mot))[:, 1])
        out.append((e, pg, pm, (f[:, N_GEOMETRY:] != UNKNOWN).all(axis=1)))
    return out


def probability(pred: Pred, setting: Setting) -> FloatArray:
    """The cluster probabilities of one prediction under ``setting``."""
    _, pg, pm, known = pred
    if setting.rule == "geometry":
        return pg
    if math.isinf(setting.shift):
        return pm
    return combine_probabilities(pg, pm, setting.shift, known if setting.rule == "known" else None)


def held_rows(data: Data, preds: Sequence[Pred], setting: Setting) -> list[Held]:
    return [(p[0], p[0].scan, data.clusters[id(p[0])], probability(p, setting)) for p in preds]


def _choose(
    data: Data, preds: Sequence[Pred], settings: Sequence[Setting], cfg: LegDetectorConfig, objective: str
) -> tuple[Setting, float, float]:
    """The setting and leg threshold with the best mean ``objective`` over the bags of ``preds``, and that mean."""
    best: tuple[Setting, float, float] | None = None
    for st in settings:
        tab = table(held_rows(data, preds, st), cfg, [(t, t, 1.01) for t in LEG_THRESHOLDS])
        i = tab.best(objective, list(tab.bags), list(tab.folds), None)
        v = float(np.mean([getattr(tab.bags[b][i], objective) for b in tab.bags]))
        if best is None or v > best[2]:
            best = (st, tab.settings[i][0], v)
    assert best is not None
    return best


def still_counts(rows: Sequence[Held], cfg: LegDetectorConfig, threshold: float) -> dict[str, int]:
    """Still and moving labels (:func:`~.train_legs.still_view`) of one bag's rows and those found at ``threshold``."""
    from .train_legs import still_view

    bag = rows[0][0].bag
    sv = still_view(rows, cfg, {bag: {"setting": [threshold]}})
    return {
        "still_labels": sv["still_labels"],
        "still_found": round(sv["still_recall"] * sv["still_labels"]),
        "moving_labels": sv["moving_labels"],
        "moving_found": round(sv["moving_recall"] * sv["moving_labels"]),
    }


def _brief(sc: LegScores) -> dict[str, float]:
    return {"precision": sc.precision, "recall": sc.recall, "f1": sc.f1}


def nested(
    data: Data,
    outer: dict[int, list[Pred]],
    inner: dict[int, dict[int, list[Pred]]],
    settings: Sequence[Setting],
    cfg: LegDetectorConfig,
    max_fp: float,
) -> dict[str, Any]:
    """Each outer fold's bag scored at the setting chosen on its inner folds (module docstring)."""
    per_bag: dict[str, Any] = {}
    negs: list[LegScores] = []
    still = {"still_labels": 0, "still_found": 0, "moving_labels": 0, "moving_found": 0}
    for k, preds in outer.items():
        ipreds = [p for j in sorted(inner[k]) for p in inner[k][j]]
        st, t, v = _choose(data, ipreds, settings, cfg, "f1")
        sst, stt, _ = _choose(data, ipreds, settings, cfg, "strict_f1")
        tc = tracking_view(held_rows(data, ipreds, st), cfg, max_fp)["chosen"]
        pos = [r for r in held_rows(data, preds, st) if r[1].positive]
        neg = [r for r in held_rows(data, preds, st) if not r[1].positive]
        sc = _score(pos, cfg, t, t, 1.01)
        strict = _score([r for r in held_rows(data, preds, sst) if r[1].positive], cfg, stt, stt, 1.01)
        people = _score(pos, cfg, tc["leg_threshold"], tc["person_threshold"], tc["single_leg_threshold"])
        free = _score(neg, cfg, tc["leg_threshold"], tc["person_threshold"], tc["single_leg_threshold"])
        negs.append(free)
        counts = still_counts(pos, cfg, t)
        for key in still:
            still[key] += counts[key]
        per_bag[pos[0][0].bag] = {
            "setting": asdict(st),
            "label": st.label,
            "leg_threshold": t,
            "inner_mean_f1": v,
            **_brief(sc),
            "strict_setting": asdict(sst),
            "strict_leg_threshold": stt,
            "strict_precision": strict.strict_precision,
            "strict_f1": strict.strict_f1,
            "tracking_thresholds": {
                k2: tc[k2] for k2 in ("leg_threshold", "person_threshold", "single_leg_threshold", "confirm_confidence")
            },
            "people_recall": people.people_recall,
            "people_free_scans": free.negative_scans,
            "false_people_per_scan": free.false_people_per_scan,
            **counts,
        }
        print(
            f"  {pos[0][0].bag:38s} {st.label:18s} thr {t:.2f}  P {sc.precision:.3f}  R {sc.recall:.3f}  "
            f"F1 {sc.f1:.3f} (strict {strict.strict_f1:.3f}, {sst.label} at {stt:.2f}) | people "
            f"{people.people_recall:.3f}, false people/scan {free.false_people_per_scan:.3f} | still "
            f"{counts['still_found']}/{counts['still_labels']}",
            flush=True,
        )
    pooled = _pool(negs)
    return {
        "bags": per_bag,
        "mean_f1": float(np.mean([v["f1"] for v in per_bag.values()])),
        "mean_strict_f1": float(np.mean([v["strict_f1"] for v in per_bag.values()])),
        "mean_people_recall": float(np.mean([v["people_recall"] for v in per_bag.values()])),
        "false_people_per_scan": pooled.false_people_per_scan,
        "people_free_scans": pooled.negative_scans,
        **still,
        "still_recall": still["still_found"] / max(still["still_labels"], 1),
        "moving_recall": still["moving_found"] / max(still["moving_labels"], 1),
    }


def run_cv(args: argparse.Namespace) -> dict[str, Any]:
    cfg = LegDetectorConfig(motion=MotionConfig(lags=tuple(args.motion_lags)))
    hyper = Hyper(seed=args.seed)
    shifts = tuple(float(v) for v in args.shifts)
    if not shifts or any(not v >= 0.0 for v in shifts):
        raise SystemExit(f"--shifts must be >= 0 (inf: the motion model alone), got {args.shifts}")
    grid = [st for st in COMBINED if st.shift in shifts]
    cap = None if args.jump_cap in (None, "none") else float(args.jump_cap)
    if args.augment < 0:
        raise SystemExit(f"--augment must be >= 0, got {args.augment}")
    models = candidates(cap, args.augment)  # checks the cap
    geo, mot = models
    t0 = time.perf_counter()
    examples = read_examples(args.pos, args.neg, args.label_topic, args.augment, args.seed)
    data = prepare(examples, cfg, args.match)
    print(f"read and segmented {len(examples)} scans in {time.perf_counter() - t0:.0f} s", flush=True)
    folds = sorted({e.fold for e in examples})
    outer: dict[int, list[Pred]] = {}
    inner: dict[int, dict[int, list[Pred]]] = {}
    cache = None if args.cache is None or not args.cache.exists() else dict(np.load(args.cache))
    if cache is not None:
        stored = float(cache.pop("jump_cap_m", np.nan))
        copies = int(cache.pop("augment", 0))
        if (None if math.isnan(stored) else stored) != cap or copies != args.augment:
            raise SystemExit(
                f"{args.cache}: predictions of models with the jumps capped at {stored:g} m and {copies} "
                f"training copies, not {cap} and {args.augment}"
            )
    index = {id(e): i for i, e in enumerate(examples)}
    saved: dict[str, np.ndarray] = {}

    def predictions(k: int, excluded: set[int], fold: int) -> list[Pred]:
        key = f"{k}_{fold}"
        if cache is not None:
            out: list[Pred] = []
            for e in (e for e in examples if e.fold == fold):
                i, f = index[id(e)], data.features[id(e)]
                known = (f[:, N_GEOMETRY:] != UNKNOWN).all(axis=1)
                out.append((e, cache[f"{key}_g_{i}"], cache[f"{key}_m_{i}"], known))
            return out
        preds = _predict(data, _fit_pair(data, excluded, hyper, models), fold, models)
        for e, pg, pm, _ in preds:
            saved[f"{key}_g_{index[id(e)]}"], saved[f"{key}_m_{index[id(e)]}"] = pg, pm
        return preds

    for k in folds:
        outer[k] = predictions(k, {k}, k)
        inner[k] = {j: predictions(k, {k, j}, j) for j in folds if j != k}
        print(f"fold {k}: models trained ({time.perf_counter() - t0:.0f} s)", flush=True)
    if cache is None and args.cache is not None:
        args.cache.parent.mkdir(parents=True, exist_ok=True)
        saved["jump_cap_m"] = np.array(np.nan if cap is None else cap)
        saved["augment"] = np.array(args.augment)
        np.savez_compressed(args.cache, **saved)  # type: ignore[arg-type]  # numpy's stubs
    report: dict[str, Any] = {
        "command": "train_combined cv",
        "sources": bag_sources(args),
        "hyper": asdict(hyper),
        "match_m": args.match,
        "max_false_people": args.max_false_people,
        "motion": asdict(cfg.motion),
        "models": {"geometry": geo.label, "motion": mot.label},
        "jump_cap_m": cap,
        "augment": args.augment,
        "settings": [asdict(s) for s in grid],
        "nested": {},
    }
    runs = [("combined", grid), *((("geometry", SINGLE[:1]), ("motion", SINGLE[1:])) if args.singles else ())]
    for name, settings in runs:
        print(f"{name}:", flush=True)
        r = nested(data, outer, inner, settings, cfg, args.max_false_people)
        report["nested"][name] = r
        print(
            f"{name}: nested LOBO mean leg F1 {r['mean_f1']:.3f} (strict {r['mean_strict_f1']:.3f}); "
            f"people found {r['mean_people_recall']:.3f}, false people/scan {r['false_people_per_scan']:.3f}; "
            f"still labels {r['still_recall']:.3f} of {r['still_labels']}, moving {r['moving_recall']:.3f} "
            f"({time.perf_counter() - t0:.0f} s)",
            flush=True,
        )
    # the shipped setting: the same choice on the six outer folds' predictions
    all_outer = [p for k in folds for p in outer[k]]
    st, t, v = _choose(data, all_outer, grid, cfg, "f1")
    rows = held_rows(data, all_outer, st)
    tracking = tracking_view(rows, cfg, args.max_false_people)
    tc = tracking["chosen"]
    curve = []
    for s in grid:
        tab = table(held_rows(data, all_outer, s), cfg, [(x, x, 1.01) for x in LEG_THRESHOLDS])
        i = tab.best("f1", list(tab.bags), list(tab.folds), None)
        curve.append({**asdict(s), "leg_threshold": tab.settings[i][0], "mean_f1": tab_mean(tab, i, "f1")})
    report["shipped"] = {
        "setting": asdict(st),
        "label": st.label,
        "f1_threshold": t,
        "lobo_mean_f1_at_it": v,
        "thresholds": {
            "leg_threshold": tc["leg_threshold"],
            "person_threshold": tc["person_threshold"],
            "single_leg_threshold": tc["single_leg_threshold"],
            "confirm_confidence": tc["confirm_confidence"],
            "f1_threshold": t,
        },
        "tracking": tracking,
        "settings_lobo": curve,
    }
    print(
        f"shipped: {st.label} (LOBO mean F1 {v:.3f} at {t:.2f}, not nested); tracking thresholds: leg "
        f"{tc['leg_threshold']}, person {tc['person_threshold']}, lone leg {tc['single_leg_threshold']}, "
        f"confirmation {tc['confirm_confidence']}: {tc['mean_track_recall']:.3f} followed, "
        f"{tc['false_tracks_per_people_free_scan']:.3f} false tracks per people-free scan"
    )
    return report


def tab_mean(tab: Any, i: int, objective: str) -> float:
    return float(np.mean([getattr(tab.bags[b][i], objective) for b in tab.bags]))


def _shipped(cv: dict[str, Any]) -> tuple[Setting, dict[str, float], LegDetectorConfig, float | None, int]:
    shipped, motion = cv["shipped"], cv["motion"]
    cap = cv.get("jump_cap_m")
    return (
        Setting(**shipped["setting"]),
        {k: float(v) for k, v in shipped["thresholds"].items()},
        LegDetectorConfig(motion=MotionConfig(**{**motion, "lags": tuple(motion["lags"])})),
        None if cap is None else float(cap),
        int(cv.get("augment", 0)),
    )


def run_fit(args: argparse.Namespace) -> CombinedClassifier:
    cv, (st, thresholds, cfg, cap, augment) = read_cv(args, "train_combined cv report", _shipped)
    sources = bag_sources(args)
    if st.rule not in RULES or math.isinf(st.shift):
        raise SystemExit(f"{args.from_cv}: the chosen setting {st.label} is not a combination")
    hyper = Hyper(seed=args.seed)
    data = prepare(read_examples(args.pos, args.neg, args.label_topic, augment, args.seed), cfg, args.match)
    gc, mc = models = candidates(cap, augment)
    geo, mot = _fit_pair(data, set(), hyper, models)
    common = {
        "segmentation": MOTION.segmentation,
        "resample_deg": None,
        "hyper": asdict(hyper),
        "match_m": args.match,
        "sources": sources,
        "jump_cap_m": cap,
    }
    lags = list(cfg.motion.lags)
    gm = export(geo, {**common, "candidate": asdict(gc), "motion_lags": None}, FEATURE_NAMES)
    mm = export(
        mot,
        {**common, "candidate": asdict(mc), "motion_lags": lags},
        FEATURE_NAMES + motion_feature_names(cfg.motion.lags),
    )
    nested_report = cv["nested"]
    meta = {
        "threshold": thresholds["leg_threshold"],
        "person_threshold": thresholds["person_threshold"],
        "single_leg_threshold": thresholds["single_leg_threshold"],
        "f1_threshold": thresholds["f1_threshold"],
        "confirm_confidence": thresholds["confirm_confidence"],
        "segmentation": MOTION.segmentation,
        "motion_lags": lags,
        "sources": sources,
        "cross_validated": {
            name: {
                "nested_mean_leg_f1": r["mean_f1"],
                "nested_mean_strict_leg_f1": r["mean_strict_f1"],
                "false_people_per_scan": r["false_people_per_scan"],
                "bags": {b: v["f1"] for b, v in r["bags"].items()},
            }
            for name, r in nested_report.items()
        },
    }
    model = CombinedClassifier(gm, mm, st.shift, st.rule == "known", meta)
    x = np.concatenate([data.features[id(e)] for e in data.examples])
    ref = combine_probabilities(
        geo.predict_proba(_masked(x[:, :N_GEOMETRY], gc))[:, 1],
        mot.predict_proba(_masked(x, mc))[:, 1],
        st.shift,
        (x[:, N_GEOMETRY:] != UNKNOWN).all(axis=1) if st.rule == "known" else None,
    )
    save_checked(model, model.leg_probability(x), ref, args.out)
    print(f"trained the geometry and the motion model ({st.label}); wrote {args.out}")
    return model


def main(argv: Sequence[str] | None = None) -> int:
    ap, sub, common = parsers(
        "train_combined",
        "Nested leave-one-bag-out cross-validation (cv) and training (fit) of the combined leg classifier.",
    )
    q = sub.add_parser("cv", parents=[common], help="nested leave-one-bag-out cross-validation")
    q.add_argument("--motion-lags", nargs="+", type=float, default=list(MotionConfig().lags), help="their lags (s)")
    q.add_argument("--max-false-people", type=float, default=0.15, help="per people-free scan")
    q.add_argument("--json", type=Path, default=None, help="write the report")
    q.add_argument(
        "--shifts", nargs="+", default=[str(v) for v in SHIFTS], help="geometry log-odds offsets (inf: none)"
    )
    q.add_argument("--singles", action=argparse.BooleanOptionalAction, default=True, help="score the single models too")
    q.add_argument("--cache", type=Path, default=None, help="held-out predictions: read if there, else written")
    q.add_argument("--jump-cap", default="none", help="cap (m) of the jumps to the neighbouring clusters, or none")
    q.add_argument(
        "--augment", type=int, default=0, help="training copies of each scan for the geometry model (train_legs)"
    )
    q = sub.add_parser("fit", parents=[common], help="train both models on every bag")
    q.add_argument("--from-cv", type=Path, default=None, help="the cv report")
    q.add_argument("--out", type=Path, default=default_model_path("legs_model_combined.npz"))
    return dispatch(ap.parse_args(argv), 3, "nested leave-one-bag-out", run_cv, run_fit)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
