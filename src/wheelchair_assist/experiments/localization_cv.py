"""The localisation thresholds chosen by cross-validation: ``wheelchair-assist eval localization-cv``.

:class:`~wheelchair_assist.perception.localization.LocalizerConfig` decides when a scan-to-map match
is trusted (``min_fitness``, ``min_constraint``, ``max_jump``, ``max_turn``). This module chooses
them on a CARMEN log without scoring a choice on the scans it was made on:

- the log's scans are cut into ``folds`` contiguous blocks (:func:`contiguous_blocks`); each block is
  replayed on its own, from its true start pose, with odometry made from its true poses by the
  seeded drift model of ``eval localization`` (:class:`~.evaluation.OdometryDrift`), one drift per
  ``(seed, block)``;
- for each held-out block, every setting of a small grid around the defaults
  (:class:`ThresholdGrid`) is scored on the OTHER blocks: the mean over those blocks and the
  *selection* seeds of the ATE RMSE of odometry + ICP; the lowest wins, and settings within
  ``tie_m`` of it count as tied, broken toward the defaults (fewest thresholds changed, then the
  smallest relative change, then grid order: :func:`select_thresholds`);
- the held-out block is then replayed with the chosen setting and with the defaults, with *test*
  seeds (disjoint from the selection seeds): its ATE is the fold's score.

:func:`cross_validate_thresholds` is the kernel: it takes the block score as a function, so that
what it scores (which block, which seeds) is its arguments' business and can be checked;
:func:`localization_cv` scores replays of scans against a map reference, and
:func:`eval_localization_cv` reads the files. The map is one map of the whole log (as in ``eval
localization``): the held-out block's scans are in it, as they are in that check.
"""

from __future__ import annotations

import itertools
import math
import time
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from ..config import ConfigError, unknown_key_error
from ..geometry import FloatArray
from ..io.maps import read_map
from ..perception.config import GridConfig, IcpConfig
from ..perception.icp import Reference
from ..perception.localization import LocalizerConfig, MapLocalizer
from ..perception.mapping import build_grid, map_reference
from ..perception.scan import LaserScan
from .evaluation import OdometryDrift, Report, carmen_scans, replay_localization, table, trajectory_errors

THRESHOLDS = ("min_fitness", "min_constraint", "max_jump", "max_turn")
"""The :class:`LocalizerConfig` fields the cross-validation chooses (``weak_direction`` stays)."""

SELECTION_SEEDS = (0, 1, 2)
"""The drift seeds the thresholds are chosen with (each block's drift is seeded by ``(seed, block)``)."""
TEST_SEEDS = tuple(range(100, 110))
"""The drift seeds of the held-out score (a held-out replay costs at most two settings per seed)."""

BlockScore = Callable[[LocalizerConfig, int, int], float]
"""``score(thresholds, block, seed)``: the ATE (m) of one block's replay with one drift seed."""


@dataclass(frozen=True)
class ThresholdGrid:
    """The candidate values of each chosen threshold; the candidates are their product (in this
    order, the last field varying fastest), every other field taken from a base config."""

    min_fitness: tuple[float, ...] = (0.3, 0.4, 0.5)
    min_constraint: tuple[float, ...] = (0.025, 0.05, 0.1)
    max_jump: tuple[float, ...] = (0.15, 0.25, 0.4)
    max_turn: tuple[float, ...] = (0.2, 0.35, 0.5)

    def __post_init__(self) -> None:
        for name in THRESHOLDS:
            values = tuple(float(v) for v in getattr(self, name))
            if not values:
                raise ConfigError(f"{name}: the grid needs at least one value", name)
            if len(set(values)) != len(values):
                raise ConfigError(f"{name}: a value repeats in {values}", name)
            object.__setattr__(self, name, values)

    def candidates(self, base: LocalizerConfig) -> list[LocalizerConfig]:
        """Every setting of the grid on ``base`` (validated: a value out of range is a ConfigError)."""
        axes = [getattr(self, n) for n in THRESHOLDS]
        return [replace(base, **dict(zip(THRESHOLDS, vals, strict=True))) for vals in itertools.product(*axes)]

    @classmethod
    def parse(cls, specs: Sequence[str]) -> ThresholdGrid:
        """A grid from ``NAME=V1,V2,...`` strings (the CLI's ``--grid``); unnamed axes keep the default."""
        axes: dict[str, tuple[float, ...]] = {}
        for spec in specs:
            name, sep, values = spec.partition("=")
            name = name.strip()
            if not sep:
                raise ConfigError(f"expected NAME=V1,V2,..., got {spec!r}", "grid")
            if name not in THRESHOLDS:
                raise unknown_key_error(name, list(THRESHOLDS), "grid")
            try:
                axes[name] = tuple(float(v) for v in values.split(",") if v.strip())
            except ValueError:
                raise ConfigError(f"{name}: expected numbers separated by commas, got {values!r}", name) from None
        return cls(**axes)


@dataclass(frozen=True)
class CrossValidation:
    """How the thresholds are cross-validated: ``folds`` contiguous blocks, each held out once; the
    drift seeds of the selection and (disjoint from them) of the held-out score; the candidates;
    training scores within ``tie_m`` (m) of the lowest count as tied (broken toward the defaults)."""

    folds: int = 5
    selection_seeds: tuple[int, ...] = SELECTION_SEEDS
    test_seeds: tuple[int, ...] = TEST_SEEDS
    grid: ThresholdGrid = ThresholdGrid()
    tie_m: float = 1e-3

    def __post_init__(self) -> None:
        if self.folds < 2:
            raise ConfigError(f"cross-validation needs at least 2 folds, got {self.folds}", "folds")
        sel, test = tuple(int(s) for s in self.selection_seeds), tuple(int(s) for s in self.test_seeds)
        if not sel or not test:
            raise ConfigError("both the selection seeds and the test seeds need at least one seed", "seeds")
        if min(sel + test) < 0:
            raise ConfigError("seeds must be >= 0", "seeds")
        if set(sel) & set(test):
            raise ConfigError(f"the selection and test seeds overlap: {sorted(set(sel) & set(test))}", "seeds")
        if not math.isfinite(self.tie_m) or self.tie_m < 0.0:
            raise ConfigError(f"tie_m must be >= 0 and finite, got {self.tie_m!r}", "tie_m")
        object.__setattr__(self, "selection_seeds", sel)
        object.__setattr__(self, "test_seeds", test)


def thresholds_of(cfg: LocalizerConfig) -> dict[str, float]:
    """The chosen thresholds of ``cfg``, by name."""
    return {n: float(getattr(cfg, n)) for n in THRESHOLDS}


def thresholds_from(specs: Sequence[str], base: LocalizerConfig | None = None) -> LocalizerConfig:
    """``base`` (the shipped defaults) with thresholds set by ``NAME=V`` strings (the CLI's ``--defaults``)."""
    given = ThresholdGrid.parse(specs)
    names = [spec.partition("=")[0].strip() for spec in specs]
    for n in names:
        if len(getattr(given, n)) != 1:
            raise ConfigError(f"{n}: one value expected, got {getattr(given, n)}", n)
    return replace(LocalizerConfig() if base is None else base, **{n: getattr(given, n)[0] for n in names})


def contiguous_blocks(n_scans: int, folds: int) -> list[range]:
    """``folds`` contiguous blocks of scan indices partitioning ``range(n_scans)`` in order, their
    sizes differing by at most one; each needs at least 2 scans (a start and one matched scan)."""
    if folds < 2:
        raise ConfigError(f"cross-validation needs at least 2 folds, got {folds}", "folds")
    if n_scans < 2 * folds:
        raise ConfigError(f"{n_scans} scans are too few for {folds} blocks of at least 2 scans", "folds")
    size, extra = divmod(n_scans, folds)
    starts = [k * size + min(k, extra) for k in range(folds + 1)]
    return [range(a, b) for a, b in itertools.pairwise(starts)]


def _closeness(cfg: LocalizerConfig, defaults: LocalizerConfig) -> tuple[int, float]:
    """How far ``cfg``'s thresholds are from ``defaults``': how many differ, and their summed relative change."""
    diffs = [
        abs(float(getattr(cfg, n)) - float(getattr(defaults, n))) / max(abs(float(getattr(defaults, n))), 1e-12)
        for n in THRESHOLDS
    ]
    return sum(d > 0.0 for d in diffs), float(sum(diffs))


def select_thresholds(
    candidates: Sequence[LocalizerConfig], scores: FloatArray, defaults: LocalizerConfig, tie_m: float = 1e-3
) -> int:
    """The index of the candidate with the lowest score (``scores (C,)``, m); those within ``tie_m``
    of the lowest are tied, and the tie goes to the candidate closest to ``defaults`` (fewest
    thresholds changed, then the smallest summed relative change, then the first in order)."""
    s = np.asarray(scores, dtype=float).reshape(-1)
    if s.size != len(candidates) or s.size == 0:
        raise ValueError(f"got {s.size} scores for {len(candidates)} candidates")
    if np.isnan(s).any():
        raise ValueError("a candidate's score is NaN")
    near = np.flatnonzero(s <= s.min() + tie_m)
    return int(min(near, key=lambda i: (*_closeness(candidates[int(i)], defaults), int(i))))


def cross_validate_thresholds(score: BlockScore, defaults: LocalizerConfig, cv: CrossValidation) -> Report:
    """Leave-one-block-out choice of the thresholds among ``cv.grid``'s candidates on ``defaults``
    (see the module docstring).

    ``score(cfg, block, seed)`` is called for every candidate, block and selection seed (each
    block trains the folds it is not held out in), and for each fold with its held-out block, the
    test seeds and only the chosen setting and ``defaults``; each ``(cfg, block, seed)`` once.
    Returns per fold the chosen thresholds, their training score beside the defaults', the held-out
    ATE (mean over the test seeds) of both, their means over folds, and how often each setting and
    each threshold's value was chosen."""
    candidates = cv.grid.candidates(defaults)
    folds, sel, test, tie_m = cv.folds, list(cv.selection_seeds), list(cv.test_seeds), cv.tie_m
    memo: dict[tuple[LocalizerConfig, int, int], float] = {}

    def scored(cfg: LocalizerConfig, block: int, seed: int) -> float:
        key = (cfg, block, seed)
        if key not in memo:
            memo[key] = float(score(cfg, block, seed))
        return memo[key]

    # (candidate, block, selection seed): every block is a training block of the other folds
    train = np.array([[[scored(c, b, s) for s in sel] for b in range(folds)] for c in candidates])
    default_train = np.array([[scored(defaults, b, s) for s in sel] for b in range(folds)])
    rows = []
    picks: list[LocalizerConfig] = []
    for k in range(folds):
        others = [b for b in range(folds) if b != k]
        means = train[:, others, :].mean(axis=(1, 2))
        i = select_thresholds(candidates, means, defaults, tie_m)
        chosen = candidates[i]
        picks.append(chosen)
        rows.append(
            {
                "fold": k,
                "chosen": thresholds_of(chosen),
                "chosen_is_defaults": thresholds_of(chosen) == thresholds_of(defaults),
                "tied_candidates": int(np.count_nonzero(means <= means.min() + tie_m)),
                "train_ate_chosen_m": float(means[i]),
                "train_ate_defaults_m": float(default_train[others].mean()),
                "heldout_ate_chosen_m": float(np.mean([scored(chosen, k, s) for s in test])),
                "heldout_ate_defaults_m": float(np.mean([scored(defaults, k, s) for s in test])),
                "heldout_ate_chosen_per_seed_m": [scored(chosen, k, s) for s in test],
                "heldout_ate_defaults_per_seed_m": [scored(defaults, k, s) for s in test],
            }
        )
    by_setting = {tuple(thresholds_of(p).values()): p for p in picks}
    settings = Counter(tuple(thresholds_of(p).values()) for p in picks)
    ranked = sorted(settings.items(), key=lambda kv: (-kv[1], _closeness(by_setting[kv[0]], defaults)))
    top, top_count = ranked[0]
    majority = dict(zip(THRESHOLDS, top, strict=True)) if 2 * top_count > folds else None
    return {
        "folds": rows,
        "defaults": thresholds_of(defaults),
        "candidates": len(candidates),
        "selection_seeds": sel,
        "test_seeds": test,
        "tie_m": tie_m,
        "mean_heldout_ate_chosen_m": float(np.mean([r["heldout_ate_chosen_m"] for r in rows])),
        "mean_heldout_ate_defaults_m": float(np.mean([r["heldout_ate_defaults_m"] for r in rows])),
        "chosen_settings": [{"thresholds": dict(zip(THRESHOLDS, vals, strict=True)), "folds": n} for vals, n in ranked],
        "chosen_values": {
            n: {f"{v:g}": c for v, c in sorted(Counter(float(getattr(p, n)) for p in picks).items())}
            for n in THRESHOLDS
        },
        "majority": majority,
        "majority_folds": top_count if majority is not None else 0,
        "majority_is_defaults": majority is not None and majority == thresholds_of(defaults),
        "selection_ate_defaults_per_block_m": default_train.tolist(),
        "selection_ate_per_candidate_m": [
            {"thresholds": thresholds_of(c), "per_block": t.mean(axis=1).tolist(), "mean": float(t.mean())}
            for c, t in zip(candidates, train, strict=True)
        ],
        "replays": len(memo),
    }


def localization_cv(
    scans: Sequence[LaserScan],
    truth: FloatArray,
    reference: Reference,
    cv: CrossValidation | None = None,
    *,
    defaults: LocalizerConfig | None = None,
    drift: OdometryDrift | None = None,
    icp: IcpConfig | None = None,
) -> Report:
    """:func:`cross_validate_thresholds` over contiguous blocks of ``scans`` taken at true poses
    ``truth (S, 3)``, each replayed against ``reference`` (a map's, :func:`map_reference`) with odometry
    from ``drift`` seeded by ``(seed, block)``. Adds the blocks, the drift and each held-out block's
    ATE of the odometry alone (test seeds)."""
    c = CrossValidation() if cv is None else cv
    poses = np.asarray(truth, dtype=float).reshape(-1, 3)
    if len(scans) != poses.shape[0]:
        raise ValueError(f"got {len(scans)} scans but {poses.shape[0]} poses")
    dm = OdometryDrift() if drift is None else drift
    base = LocalizerConfig() if defaults is None else defaults
    blocks = contiguous_blocks(len(scans), c.folds)

    def odometry(block: int, seed: int) -> FloatArray:
        return dm.odometry(poses[blocks[block]], np.random.default_rng([seed, block]))

    def score(cfg: LocalizerConfig, block: int, seed: int) -> float:
        idx = blocks[block]
        est, _ = replay_localization(
            MapLocalizer(reference, cfg, icp), [scans[i] for i in idx], odometry(block, seed), poses[idx.start]
        )
        return float(trajectory_errors(est, poses[idx])["ate_rmse_m"])

    t0 = time.perf_counter()
    report = cross_validate_thresholds(score, base, c)
    seconds = time.perf_counter() - t0
    for row, idx in zip(report["folds"], blocks, strict=True):
        row["block"] = [idx.start, idx.stop]
        row["heldout_ate_odometry_m"] = float(
            np.mean(
                [trajectory_errors(odometry(row["fold"], s), poses[idx])["ate_rmse_m"] for s in report["test_seeds"]]
            )
        )
    report.update(command="localization-cv", scans=len(scans), drift=asdict(dm), seconds=seconds)
    return report


def eval_localization_cv(
    log_path: str | Path,
    map_path: str | Path | None = None,
    cv: CrossValidation | None = None,
    *,
    defaults: LocalizerConfig | None = None,
    icp: IcpConfig | None = None,
    grid_cfg: GridConfig | None = None,
    fov_deg: float = 180.0,
    no_return_range: float = 50.0,
) -> Report:
    """``wheelchair-assist eval localization-cv``: :func:`localization_cv` on a CARMEN log (the
    default drift; ``defaults``: the thresholds compared with, the shipped ones by default), against
    ``map_path`` (a map_server map) or, without it, the map ``wheelchair-assist map`` makes of the
    log (built in memory with ``grid_cfg``)."""
    scans, truth = carmen_scans(log_path, fov_deg=fov_deg, no_return_range=no_return_range)
    occupancy = read_map(map_path) if map_path is not None else build_grid(scans, truth, grid_cfg)
    report = localization_cv(scans, truth, map_reference(occupancy), cv, defaults=defaults, icp=icp)
    report.update(log=str(log_path), map=str(map_path) if map_path is not None else "built from the log")
    return report


def render_localization_cv(r: Report) -> str:
    def short(t: dict[str, float]) -> str:
        return " ".join(f"{v:g}" for v in t.values())

    rows = [
        [
            str(f["fold"]),
            f"{f['block'][0]}-{f['block'][1] - 1}",
            short(f["chosen"]) + (" (defaults)" if f["chosen_is_defaults"] else ""),
            f"{f['train_ate_chosen_m']:.4f} / {f['train_ate_defaults_m']:.4f}",
            f"{f['heldout_ate_chosen_m']:.4f}",
            f"{f['heldout_ate_defaults_m']:.4f}",
            f"{f['heldout_ate_odometry_m']:.3f}",
        ]
        for f in r["folds"]
    ]
    rows.append(
        ["mean", "", "", "", f"{r['mean_heldout_ate_chosen_m']:.4f}", f"{r['mean_heldout_ate_defaults_m']:.4f}", ""]
    )
    head = (
        f"localisation thresholds by {len(r['folds'])}-fold cross-validation over contiguous blocks of "
        f"{r['scans']} scans; {r['candidates']} candidates ({' '.join(THRESHOLDS)}); selection seeds "
        f"{r['selection_seeds']}, test seeds {r['test_seeds']}; defaults {short(r['defaults'])}"
    )
    header = [
        "fold",
        "scans",
        "chosen",
        "train ATE chosen / defaults m",
        "held-out ATE chosen m",
        "defaults m",
        "odometry m",
    ]
    if r["majority"] is None:
        verdict = "no setting was chosen by most folds"
    elif r["majority_is_defaults"]:
        verdict = f"the defaults were chosen by {r['majority_folds']} of {len(r['folds'])} folds"
    else:
        verdict = f"{short(r['majority'])} was chosen by {r['majority_folds']} of {len(r['folds'])} folds"
    values = "; ".join(f"{n}: {c}" for n, c in r["chosen_values"].items())
    tail = f"\n{verdict} (values chosen: {values}); {r['replays']} replays in {r['seconds']:.0f} s"
    return head + "\n" + table(rows, header) + tail


__all__ = [
    "SELECTION_SEEDS",
    "TEST_SEEDS",
    "THRESHOLDS",
    "BlockScore",
    "CrossValidation",
    "ThresholdGrid",
    "contiguous_blocks",
    "cross_validate_thresholds",
    "eval_localization_cv",
    "localization_cv",
    "render_localization_cv",
    "select_thresholds",
    "thresholds_from",
    "thresholds_of",
]
