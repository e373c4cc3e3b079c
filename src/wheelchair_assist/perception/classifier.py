"""Leg classifiers: a learned tree ensemble evaluated with numpy, and a documented hand-tuned rule.

Both satisfy :class:`LegClassifier`: ``leg_probability(features (C, F)) -> (C,)`` in [0, 1], with the
columns of :data:`~wheelchair_assist.perception.features.FEATURE_NAMES`.

:class:`TreeEnsemble` holds decision trees as padded arrays (``feature``, ``threshold``, ``left``,
``right``, ``value`` of shape ``(T, M)``, a leaf has ``feature = -1``) and walks all samples down all
trees at once, one level per step. Two ways to combine the leaves:
``"mean"`` (a random forest: the mean of the leaves' leg fractions) and ``"logit"`` (gradient
boosting: ``sigmoid(bias + scale * sum of leaf values)``). Samples go left when
``float32(x) <= threshold``, as scikit-learn's trees decide, so an exported model gives the same
numbers without scikit-learn. The package ships three, trained by
``python -m wheelchair_assist.perception.train_legs`` and ``train_combined`` (see those modules): the
geometry-only model (the default, :func:`default_classifier`), the model that also takes each
cluster's displacements (:func:`motion_classifier`) and :class:`CombinedClassifier`, both models at
once (:func:`combined_classifier`): a moving leg found by the motion model, a standing one by the
geometry model at a stricter threshold.

:class:`HandTunedRule` is the fallback when no model is given: a cluster is a leg when it has 3 to 40
points, is 5 to 35 cm wide, is not a straight line (RMS line residual >= 4 mm, or a circle radius
under 20 cm) and stands out from a neighbour by a jump of 10 cm or more; its probability grows with
how well a circle of leg size (radius 4 to 15 cm) fits. On the real data (README, "Perception on
real data") it finds nearly every leg but also much clutter indoors, where the learned model is far
more precise; outdoors, with another laser, it finds the legs the learned model misses.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, Literal, Protocol

import numpy as np

from ..geometry import FloatArray, IntArray
from ..io.trajectories import DataFormatError
from .features import FEATURE_NAMES, JUMP_COLUMNS
from .motion import UNKNOWN, motion_feature_names

#: The geometry-only model (each scan's geometry): ``classifier: model``.
GEOMETRY_MODEL = "legs_model.npz"
#: The model that also takes each cluster's displacements in the world (:mod:`~.motion`): far fewer
#: of the rooms' clutter taken for legs, but a person standing still is furniture to it (README).
MOTION_MODEL = "legs_model_motion.npz"
#: The combined model (:class:`CombinedClassifier`): the motion model, or a geometry-only model at a
#: stricter threshold (a moving leg by its motion, a standing one by its shape).
COMBINED_MODEL = "legs_model_combined.npz"
#: The default detector's model: the geometry-only one (the combined one is an option: README,
#: "Perception on real data").
DEFAULT_MODEL = GEOMETRY_MODEL


class LegClassifier(Protocol):
    """Anything that gives a leg probability ``(C,)`` for cluster features ``(C, F)``."""

    def leg_probability(self, features: FloatArray) -> FloatArray: ...


class _StoredThresholds:
    """The thresholds a trained model stores in its ``metadata`` (chosen by cross-validation)."""

    metadata: dict[str, Any]

    @property
    def leg_threshold(self) -> float:
        """The leg threshold stored with the model (0.5 if none)."""
        return float(self.metadata.get("threshold", 0.5))

    @property
    def person_threshold(self) -> float:
        """The person threshold stored with the model (the leg threshold if none)."""
        return float(self.metadata.get("person_threshold", self.leg_threshold))

    @property
    def single_leg_threshold(self) -> float:
        """The lone-leg person threshold stored with the model (0.8 if none)."""
        return float(self.metadata.get("single_leg_threshold", 0.8))


@dataclass(frozen=True, eq=False)
class TreeEnsemble(_StoredThresholds):
    """Decision trees as arrays, evaluated vectorised (see the module docstring)."""

    feature: IntArray
    threshold: FloatArray
    left: IntArray
    right: IntArray
    value: FloatArray
    combine: Literal["mean", "logit"] = "mean"
    bias: float = 0.0
    scale: float = 1.0
    feature_names: tuple[str, ...] = FEATURE_NAMES
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        shape = self.feature.shape
        if len(shape) != 2 or any(a.shape != shape for a in (self.threshold, self.left, self.right, self.value)):
            raise ValueError("feature, threshold, left, right and value must all have shape (trees, nodes)")
        if self.combine not in ("mean", "logit"):
            raise ValueError(f"combine must be 'mean' or 'logit', got {self.combine!r}")
        if int(self.feature.max(initial=-1)) >= len(self.feature_names):
            raise ValueError("a tree splits on a feature the model does not name")

    @property
    def n_trees(self) -> int:
        return int(self.feature.shape[0])

    @property
    def resample_step(self) -> float | None:
        """The angular step (rad) the model's scans are resampled to (``None``: the laser's own)."""
        deg = self.metadata.get("resample_deg")
        return None if deg is None else math.radians(float(deg))

    @property
    def segmentation(self) -> str:
        """How the model's scans are split into clusters (:mod:`~.features`; ``"runs"`` when not stored)."""
        return str(self.metadata.get("segmentation", "runs"))

    @property
    def motion_lags(self) -> tuple[float, ...] | None:
        """The lags (s) of the displacement features the model takes after the geometric ones
        (:mod:`~.motion`); ``None``: the geometric features only."""
        lags = self.metadata.get("motion_lags")
        return tuple(float(v) for v in lags) if lags else None

    @property
    def jump_cap(self) -> float | None:
        """The cap (m) of the jumps to the neighbouring clusters the model was trained with (stored as
        ``jump_cap_m``; ``None``: the features' own, :data:`~.features.JUMP_CAP`)."""
        cap = self.metadata.get("jump_cap_m")
        return None if cap is None else float(cap)

    @property
    def depth(self) -> int:
        """Upper bound on the number of steps from a root to a leaf (stored, else the node count)."""
        stored = self.metadata.get("max_depth")
        return int(stored) if isinstance(stored, int) else int(self.feature.shape[1])

    def raw_score(self, features: FloatArray) -> FloatArray:
        """``(C, T)`` leaf value reached by each sample in each tree."""
        x = np.asarray(features, dtype=np.float32).astype(np.float64)
        if x.ndim != 2 or x.shape[1] != len(self.feature_names):
            raise ValueError(f"features must have shape (C, {len(self.feature_names)}), got {x.shape}")
        cap = self.jump_cap
        if cap is not None:  # a model trained with the jumps capped: its features start as FEATURE_NAMES
            x[:, JUMP_COLUMNS] = np.minimum(x[:, JUMP_COLUMNS], cap)
        c, t = x.shape[0], self.n_trees
        node = np.zeros((c, t), dtype=np.int64)
        trees = np.broadcast_to(np.arange(t), (c, t))
        rows = np.broadcast_to(np.arange(c)[:, None], (c, t))
        for _ in range(self.depth + 1):
            f = self.feature[trees, node]
            inner = f >= 0
            if not inner.any():
                break
            go_left = x[rows, np.maximum(f, 0)] <= self.threshold[trees, node]
            nxt = np.where(go_left, self.left[trees, node], self.right[trees, node])
            node = np.where(inner, nxt, node)
        return np.asarray(self.value[trees, node])

    def leg_probability(self, features: FloatArray) -> FloatArray:
        """``(C,)`` probability that each cluster is a leg."""
        if np.asarray(features).shape[0] == 0:
            return np.zeros(0)
        leaves = self.raw_score(features)
        if self.combine == "mean":
            return np.asarray(np.clip(leaves.mean(axis=1), 0.0, 1.0))
        z = self.bias + self.scale * leaves.sum(axis=1)
        return np.asarray(1.0 / (1.0 + np.exp(-z)))

    def arrays(self) -> dict[str, np.ndarray]:
        """The model as the arrays of its ``.npz`` file (the metadata as JSON in ``meta``)."""
        meta = {
            "combine": self.combine,
            "bias": self.bias,
            "scale": self.scale,
            "feature_names": list(self.feature_names),
            **self.metadata,
        }
        return {
            "feature": self.feature.astype(np.int16),
            "threshold": self.threshold.astype(np.float64),
            "left": self.left.astype(np.int32),
            "right": self.right.astype(np.int32),
            "value": self.value.astype(np.float32),
            "meta": np.array(json.dumps(meta)),
        }

    def save(self, path: str | Path) -> Path:
        """Write the model as a compressed ``.npz`` (arrays, plus JSON metadata)."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        _savez(p, self.arrays())
        return p

    @classmethod
    def load(cls, path: str | Path) -> TreeEnsemble:
        """Read a model written by :meth:`save`; errors name the file."""
        p = Path(path)
        try:
            with np.load(p, allow_pickle=False) as z:
                arrays = {k: z[k] for k in ("feature", "threshold", "left", "right", "value", "meta")}
        except FileNotFoundError:
            raise DataFormatError(f"{p}: no such model file") from None
        except (OSError, ValueError, KeyError) as exc:
            raise DataFormatError(f"{p}: not a leg model (.npz with trees): {exc}") from None
        return cls.from_arrays(arrays, p)

    @classmethod
    def from_arrays(cls, arrays: dict[str, np.ndarray], source: str | Path) -> TreeEnsemble:
        """The model from the arrays of :meth:`arrays`; errors name ``source``."""
        p = source
        missing = sorted({"feature", "threshold", "left", "right", "value", "meta"} - set(arrays))
        if missing:
            raise DataFormatError(f"{p}: not a leg model (.npz with trees): no {', '.join(missing)}")
        try:
            meta = json.loads(str(arrays["meta"]))
            names = tuple(meta.pop("feature_names"))
            combine = meta.pop("combine")
            bias, scale = float(meta.pop("bias")), float(meta.pop("scale"))
        except (ValueError, KeyError, TypeError) as exc:
            raise DataFormatError(f"{p}: bad model metadata: {exc}") from None
        lags = meta.get("motion_lags")
        want = FEATURE_NAMES + (motion_feature_names(tuple(lags)) if lags else ())
        if names != want:
            raise DataFormatError(f"{p}: the model's features {names} are not this version's {want}")
        try:
            return cls(
                feature=arrays["feature"].astype(np.int64),
                threshold=arrays["threshold"].astype(np.float64),
                left=arrays["left"].astype(np.int64),
                right=arrays["right"].astype(np.int64),
                value=arrays["value"].astype(np.float64),
                combine=combine,
                bias=bias,
                scale=scale,
                feature_names=names,
                metadata=meta,
            )
        except ValueError as exc:
            raise DataFormatError(f"{p}: {exc}") from None


def _savez(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """``arrays`` into a compressed ``.npz`` at ``path``."""
    np.savez_compressed(path, **arrays)  # type: ignore[arg-type]  # numpy's stubs type ** as allow_pickle


def default_model_path(name: str = GEOMETRY_MODEL) -> Path:
    """Path of the model file ``name`` shipped in the package (the geometry-only model's unless told)."""
    return Path(str(resources.files("wheelchair_assist.perception") / "data" / name))


def default_classifier() -> CombinedClassifier:
    """The default detector's classifier: the shipped combined model (:func:`combined_classifier`)."""
    return combined_classifier()


def geometry_classifier() -> TreeEnsemble:
    """The shipped geometry-only model (:data:`GEOMETRY_MODEL`; trained on the leg_tracker bags, see ``train_legs``)."""
    return TreeEnsemble.load(default_model_path(GEOMETRY_MODEL))


def motion_classifier() -> TreeEnsemble:
    """The shipped model with the displacement features (:data:`MOTION_MODEL`)."""
    return TreeEnsemble.load(default_model_path(MOTION_MODEL))


def combined_classifier() -> CombinedClassifier:
    """The shipped combined model (:data:`COMBINED_MODEL`)."""
    c = load_classifier(default_model_path(COMBINED_MODEL))
    if not isinstance(c, CombinedClassifier):
        raise DataFormatError(f"{default_model_path(COMBINED_MODEL)}: not a combined model")
    return c


def combine_probabilities(
    geometry: FloatArray, motion: FloatArray, shift: float, known: np.ndarray | None = None
) -> FloatArray:
    """``(C,)`` the combined leg probability: the larger of the motion model's ``motion (C,)`` and the
    geometry model's ``geometry (C,)`` with its log-odds lowered by ``shift`` (>= 0; ``inf``: the
    motion model alone). A cluster is a leg at threshold ``t`` when the motion model says so at
    ``t`` or the geometry model at the stricter ``sigmoid(logit(t) + shift)``. ``known (C,)``: where
    the shift applies (the clusters whose displacements are known); elsewhere it is 0 (``None``:
    everywhere)."""
    g = np.clip(np.asarray(geometry, dtype=float), 1e-12, 1.0 - 1e-12)
    m = np.asarray(motion, dtype=float)
    if g.shape != m.shape:
        raise ValueError(f"geometry and motion probabilities differ in shape: {g.shape} and {m.shape}")
    if not shift >= 0.0:
        raise ValueError(f"shift must be >= 0, got {shift!r}")
    s = np.full(g.shape, float(shift)) if known is None else np.where(known, float(shift), 0.0)
    with np.errstate(over="ignore"):
        lowered = 1.0 / (1.0 + np.exp(s - np.log(g / (1.0 - g))))
    return np.asarray(np.maximum(m, lowered))


@dataclass(frozen=True, eq=False)
class CombinedClassifier(_StoredThresholds):
    """Moving legs from the motion model, standing legs from the geometry model at a stricter
    threshold (:func:`combine_probabilities`): the features are the motion model's (the geometric
    ones, then the displacements, :mod:`~.motion`); the geometry model takes the geometric ones.
    ``shift``: the geometry model's log-odds offset; with ``known_only`` it applies only to the
    clusters whose displacements are all known (the others: the larger of the two probabilities).
    Thresholds and the segmentation are in ``metadata`` (as a :class:`TreeEnsemble`'s)."""

    geometry: TreeEnsemble
    motion: TreeEnsemble
    shift: float
    known_only: bool = False
    metadata: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.geometry.feature_names)
        if self.geometry.motion_lags is not None or self.motion.motion_lags is None:
            raise ValueError("a combined classifier needs a geometry-only model and a model with displacements")
        if self.motion.feature_names[:n] != self.geometry.feature_names:
            raise ValueError("the motion model's first features must be the geometry model's")
        if self.geometry.segmentation != self.motion.segmentation:
            raise ValueError(
                f"the two models segment differently: {self.geometry.segmentation} and {self.motion.segmentation}"
            )
        if not self.shift >= 0.0:
            raise ValueError(f"shift must be >= 0, got {self.shift!r}")

    @property
    def feature_names(self) -> tuple[str, ...]:
        return self.motion.feature_names

    @property
    def resample_step(self) -> float | None:
        return self.motion.resample_step

    @property
    def segmentation(self) -> str:
        return self.motion.segmentation

    @property
    def motion_lags(self) -> tuple[float, ...] | None:
        return self.motion.motion_lags

    def leg_probability(self, features: FloatArray) -> FloatArray:
        x = np.asarray(features, dtype=float)
        if x.shape[0] == 0:
            return np.zeros(0)
        n = len(self.geometry.feature_names)
        known = (x[:, n:] != UNKNOWN).all(axis=1) if self.known_only else None
        return combine_probabilities(
            self.geometry.leg_probability(x[:, :n]), self.motion.leg_probability(x), self.shift, known
        )

    def save(self, path: str | Path) -> Path:
        """Write both models into one compressed ``.npz`` (each model's arrays under its prefix)."""
        p = Path(path)
        p.parent.mkdir(parents=True, exist_ok=True)
        arrays: dict[str, np.ndarray] = {}
        for prefix, model in (("geometry", self.geometry), ("motion", self.motion)):
            for k, v in model.arrays().items():
                arrays[f"{prefix}_{k}"] = v
        meta = {"kind": "combined", "shift": self.shift, "known_only": self.known_only, **self.metadata}
        _savez(p, {**arrays, "meta": np.array(json.dumps(meta))})
        return p


def load_classifier(path: str | Path) -> TreeEnsemble | CombinedClassifier:
    """A model file written by :meth:`TreeEnsemble.save` or :meth:`CombinedClassifier.save`."""
    p = Path(path)
    try:
        with np.load(p, allow_pickle=False) as z:
            files = set(z.files)
            arrays = {k: z[k] for k in files}
    except FileNotFoundError:
        raise DataFormatError(f"{p}: no such model file") from None
    except (OSError, ValueError) as exc:
        raise DataFormatError(f"{p}: not a leg model (.npz with trees): {exc}") from None
    if "geometry_meta" not in files:
        return TreeEnsemble.from_arrays(arrays, p)
    try:
        meta = json.loads(str(arrays["meta"]))
        shift, known_only = float(meta.pop("shift")), bool(meta.pop("known_only"))
        meta.pop("kind", None)
    except (ValueError, KeyError, TypeError) as exc:
        raise DataFormatError(f"{p}: bad combined-model metadata: {exc}") from None
    parts = {
        prefix: TreeEnsemble.from_arrays(
            {k[len(prefix) + 1 :]: v for k, v in arrays.items() if k.startswith(prefix + "_")}, p
        )
        for prefix in ("geometry", "motion")
    }
    try:
        return CombinedClassifier(parts["geometry"], parts["motion"], shift, known_only, meta)
    except ValueError as exc:
        raise DataFormatError(f"{p}: {exc}") from None


def _col(name: str) -> int:
    return FEATURE_NAMES.index(name)


@dataclass(frozen=True)
class HandTunedRule:
    """The fallback leg rule (no learning); every threshold is in metres except the point counts.

    A leg: ``min_points <= n <= max_points``, ``min_width <= width <= max_width``, not a straight
    segment (``linearity >= min_linearity`` or ``radius <= max_line_radius``), and separated from at
    least one neighbouring cluster by a jump of ``min_jump`` or more (a bump on a wall is not). Its
    probability is ``0.5 + 0.5 * fit`` with ``fit`` in [0, 1] falling with the circle residual
    (``circularity / width``) and with the distance of the circle's radius from the leg range
    ``[min_radius, max_radius]``; clusters failing the test get ``0.25 * fit``, below its
    ``leg_threshold`` of 0.5.
    """

    min_points: int = 3
    max_points: int = 40
    min_width: float = 0.05
    max_width: float = 0.35
    min_linearity: float = 0.004
    max_line_radius: float = 0.2
    min_radius: float = 0.04
    max_radius: float = 0.15
    min_jump: float = 0.1
    leg_threshold: float = 0.5
    person_threshold: float = 0.5
    single_leg_threshold: float = 0.8

    def leg_probability(self, features: FloatArray) -> FloatArray:
        f = np.asarray(features, dtype=float)
        if f.shape[0] == 0:
            return np.zeros(0)
        n, width = f[:, _col("n_points")], f[:, _col("width")]
        lin, circ, rad = f[:, _col("linearity")], f[:, _col("circularity")], f[:, _col("radius")]
        jl, jr = f[:, _col("jump_left")], f[:, _col("jump_right")]
        ok = (n >= self.min_points) & (n <= self.max_points)
        ok &= (width >= self.min_width) & (width <= self.max_width)
        ok &= (lin >= self.min_linearity) | (rad <= self.max_line_radius)
        ok &= np.maximum(jl, jr) >= self.min_jump  # a leg stands out from what is behind it
        rel = circ / np.maximum(width, 1e-3)
        below = np.maximum(self.min_radius - rad, 0.0) / self.min_radius
        above = np.maximum(rad - self.max_radius, 0.0) / self.max_radius
        fit = np.clip(1.0 - 4.0 * rel, 0.0, 1.0) * np.clip(1.0 - below - above, 0.0, 1.0)
        return np.asarray(np.where(ok, 0.5 + 0.5 * fit, 0.25 * fit), dtype=float)


__all__ = [
    "COMBINED_MODEL",
    "DEFAULT_MODEL",
    "GEOMETRY_MODEL",
    "CombinedClassifier",
    "HandTunedRule",
    "LegClassifier",
    "TreeEnsemble",
    "combine_probabilities",
    "combined_classifier",
    "default_classifier",
    "default_model_path",
    "geometry_classifier",
    "load_classifier",
    "motion_classifier",
]
