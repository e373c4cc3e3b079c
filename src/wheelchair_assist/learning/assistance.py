"""Assistance fitted to the user: the danger interval ``[d_Amin, d_Amax]`` of DESIGN 8 adapted from
logged ``v``, ``omega_op`` (the user), ``omega_r`` (the assistance), ``alpha_omega`` and ``d_A``.

Two kinds of evidence, both counted while the chair moves, each giving a factor on both ends of the
interval:

- **near-misses** widen it: the distance to danger ``d_A`` falls below ``near_miss`` m (one per dip,
  released above ``near_miss_release``). At ``rate`` near-misses per 100 m above ``widen_rate``, the
  factor is ``(rate / widen_rate) ** near_weight`` (help starts farther out); at or below it, 1.
- **the steering gain** narrows or widens it: while the assistance acts (``alpha_omega > min_alpha``)
  outside the full-assistance zone (``d_A`` beyond ``d_Amin + far_fraction (d_Amax - d_Amin)``) and
  user and assistance turn the same way (both faster than ``min_turn`` rad/s), the user's steering
  gain ``g`` is the geometric mean of ``|omega_op| / |omega_r|``. A user who keeps turning harder than
  the assistance asks (``g > reference_gain``, 1 by default) overrides help they do not need: the
  factor ``(reference_gain / g) ** gain_weight`` narrows the interval. A user who keeps turning less
  (``g < reference_gain``: the assistance has to add the turn, the under-steering that leads to
  near-misses) gets the same factor, above 1, and the interval widens. Opposite turns are not
  counted: away from danger the assistance's short-term plans change often and disagree in sign with
  any user about as often.

The scale is the product of the two factors, each and the product within ``1 +/- max_step``; a change
smaller than ``deadband`` is no change, and with more than ``guard`` times ``widen_rate`` near-misses
the interval is never narrowed (safety first). Both ends are then clipped to their bounds with at
least ``min_gap`` m between them. The fit is a report (:attr:`IntervalFit.report`) of why; it is
applied only when asked (off by default).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..config import ConfigError
from . import _checks as check
from .logs import DriveLog


@dataclass(frozen=True)
class IntervalFitConfig:
    """Thresholds and bounds of the interval fit (see the module). Distances in m, rates in rad/s."""

    near_miss: float = 0.15
    near_miss_release: float = 0.35
    widen_rate: float = 10.0
    far_fraction: float = 0.0
    min_alpha: float = 0.05
    min_turn: float = 0.05
    reference_gain: float = 1.0
    gain_weight: float = 1.0
    min_turning_s: float = 10.0
    moving_speed: float = 0.05
    near_weight: float = 0.5
    max_step: float = 0.3
    deadband: float = 0.05
    guard: float = 2.0
    d_Amin_bounds: tuple[float, float] = (0.3, 1.0)
    d_Amax_bounds: tuple[float, float] = (1.5, 5.0)
    min_gap: float = 1.0

    def __post_init__(self) -> None:
        check.positive(self, "near_miss", "near_miss_release", "widen_rate", "min_turn", "reference_gain")
        check.positive(self, "max_step", "min_gap", "moving_speed", "guard", "near_weight")
        check.non_negative(self, "gain_weight")
        check.non_negative(self, "deadband")
        check.non_negative(self, "min_turning_s")
        check.fraction(self, "far_fraction")
        check.fraction(self, "min_alpha")
        if self.near_miss_release <= self.near_miss:
            raise ConfigError("near_miss_release must be > near_miss", "near_miss_release")
        if self.max_step >= 1.0:
            raise ConfigError(f"max_step must be < 1, got {self.max_step}", "max_step")
        for name in ("d_Amin_bounds", "d_Amax_bounds"):
            lo, hi = getattr(self, name)
            if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 <= lo < hi):
                raise ConfigError(f"{name} must be [low, high] with 0 <= low < high, got {[lo, hi]}", name)
        if self.d_Amin_bounds[0] + self.min_gap > self.d_Amax_bounds[1]:
            raise ConfigError("the bounds leave no interval min_gap wide", "min_gap")


@dataclass(frozen=True)
class IntervalStatistics:
    """The evidence in the logs: distance travelled (m), time moving (s), near-misses, and the time (s)
    of same-way assisted turns beyond the full-assistance zone with the sum of ``log(|omega_op| /
    |omega_r|)`` over those steps (``turning_steps`` of them)."""

    distance: float
    moving_s: float
    near_misses: int
    turning_s: float
    log_gain_sum: float
    turning_steps: int

    @property
    def near_miss_rate(self) -> float:
        """Near-misses per 100 m."""
        return 100.0 * self.near_misses / self.distance if self.distance > 0 else 0.0

    @property
    def steering_gain(self) -> float:
        """Geometric mean of ``|omega_op| / |omega_r|`` over the counted turns (NaN without any)."""
        return math.exp(self.log_gain_sum / self.turning_steps) if self.turning_steps else math.nan


def _dips(d: np.ndarray, low: float, release: float) -> int:
    """Entries below ``low`` with hysteresis: a dip ends once ``d`` exceeds ``release``."""
    count, inside = 0, False
    for value in d:
        if not math.isfinite(value):
            continue
        if not inside and value < low:
            count += 1
            inside = True
        elif inside and value > release:
            inside = False
    return count


def interval_statistics(logs: Sequence[DriveLog], cfg: IntervalFitConfig | None = None) -> IntervalStatistics:
    """Count the evidence of :func:`fit_interval` in ``logs`` (each with the interval it was recorded with)."""
    cfg = cfg if cfg is not None else IntervalFitConfig()
    distance = moving_s = turning = log_sum = 0.0
    near = steps = 0
    for log in logs:
        if len(log) < 2:
            continue
        t = log["t"]
        step = float(np.median(np.diff(t)))
        dt = np.clip(np.diff(t, append=t[-1]), 0.0, 5.0 * step)
        distance += log.distance
        moving = (np.abs(log["v"]) > cfg.moving_speed) & ~log.at_rest
        moving_s += float(dt[moving].sum())
        near += _dips(np.where(moving, log["d_A"], np.nan), cfg.near_miss, cfg.near_miss_release)
        far_at = log.d_Amin + cfg.far_fraction * (log.d_Amax - log.d_Amin)
        op, r = log["omega_op"], log["omega_r"]
        with np.errstate(invalid="ignore"):
            same = (op * r > 0.0) & (np.abs(op) > cfg.min_turn) & (np.abs(r) > cfg.min_turn)
            sel = moving & (log["alpha_omega"] > cfg.min_alpha) & (log["d_A"] > far_at) & same
        turning += float(dt[sel].sum())
        steps += int(sel.sum())
        if sel.any():
            log_sum += float(np.log(np.abs(op[sel]) / np.abs(r[sel])).sum())
    return IntervalStatistics(distance, moving_s, near, turning, log_sum, steps)


@dataclass(frozen=True)
class IntervalFit:
    """The fitted interval (m), the one it started from, the scale applied, the rule that decided
    (``widen``, ``narrow`` or ``keep``), the evidence and the report."""

    d_Amin: float
    d_Amax: float
    base: tuple[float, float]
    scale: float
    rule: str
    statistics: IntervalStatistics
    report: tuple[str, ...]


def scaled_interval(base: tuple[float, float], scale: float, cfg: IntervalFitConfig) -> tuple[float, float]:
    """``base`` scaled by ``scale``, each end clipped to its bounds, at least ``min_gap`` apart."""
    lo = min(max(base[0] * scale, cfg.d_Amin_bounds[0]), cfg.d_Amin_bounds[1])
    hi = min(max(base[1] * scale, cfg.d_Amax_bounds[0]), cfg.d_Amax_bounds[1])
    if hi - lo < cfg.min_gap:
        hi = min(lo + cfg.min_gap, cfg.d_Amax_bounds[1])
        lo = max(min(lo, hi - cfg.min_gap), cfg.d_Amin_bounds[0])
    return float(lo), float(hi)


def decide(stats: IntervalStatistics, base: tuple[float, float], cfg: IntervalFitConfig) -> IntervalFit:
    """The fit for given evidence (see the module); pure, so that its bounds can be checked anywhere."""
    lo_f, hi_f = 1.0 - cfg.max_step, 1.0 + cfg.max_step
    rate = stats.near_miss_rate
    f_near = min(hi_f, max(1.0, rate / cfg.widen_rate) ** cfg.near_weight)
    lines = [
        f"{stats.distance:.0f} m driven, {stats.moving_s:.0f} s moving; interval in the logs "
        f"[{base[0]:.2f}, {base[1]:.2f}] m",
        f"near-misses (d_A < {cfg.near_miss:g} m): {stats.near_misses}, {rate:.2f} per 100 m "
        f"(widening above {cfg.widen_rate:g}): x{f_near:.2f}",
    ]
    gain = stats.steering_gain
    f_gain = 1.0
    if stats.turning_s >= cfg.min_turning_s and math.isfinite(gain):
        f_gain = min(hi_f, max(lo_f, (cfg.reference_gain / gain) ** cfg.gain_weight)) if gain > 0 else hi_f
        lines.append(
            f"steering gain |omega_op| / |omega_r| over {stats.turning_s:.0f} s of assisted turns the same way "
            f"outside the full-assistance zone: {gain:.2f} (reference {cfg.reference_gain:g}; above it narrows, "
            f"below it widens): x{f_gain:.2f}"
        )
    else:
        lines.append(
            f"steering gain: too few assisted turns to judge ({stats.turning_s:.1f} s < {cfg.min_turning_s:g} s): x1"
        )
    scale = min(hi_f, max(lo_f, f_near * f_gain))
    if rate > cfg.guard * cfg.widen_rate and scale < 1.0:
        scale = 1.0
        lines.append(f"near-misses above {cfg.guard:g} x the threshold: no narrowing (safety first)")
    if abs(scale - 1.0) < cfg.deadband:
        scale, rule = 1.0, "keep"
        lines.append(f"-> keep: the evidence moves the interval by less than {cfg.deadband:.0%}")
    elif scale > 1.0:
        rule = "widen"
        lines.append(f"-> widen: scale x{scale:.2f} (at most x{hi_f:.2f})")
    else:
        rule = "narrow"
        lines.append(f"-> narrow: scale x{scale:.2f} (at least x{lo_f:.2f})")
    lo, hi = scaled_interval(base, scale, cfg)
    lines.append(
        f"fitted interval [{lo:.2f}, {hi:.2f}] m (bounds d_Amin {list(cfg.d_Amin_bounds)}, d_Amax "
        f"{list(cfg.d_Amax_bounds)}, gap >= {cfg.min_gap:g})"
    )
    return IntervalFit(lo, hi, base, scale, rule, stats, tuple(lines))


def fit_interval(
    logs: Sequence[DriveLog], cfg: IntervalFitConfig | None = None, base: tuple[float, float] | None = None
) -> IntervalFit:
    """Fit ``[d_Amin, d_Amax]`` to the user of ``logs``, starting from ``base`` (default: the interval
    the first log was recorded with)."""
    cfg = cfg if cfg is not None else IntervalFitConfig()
    if base is None:
        base = (logs[0].d_Amin, logs[0].d_Amax) if logs else (0.5, 3.0)
    return decide(interval_statistics(logs, cfg), (float(base[0]), float(base[1])), cfg)


__all__ = [
    "IntervalFit",
    "IntervalFitConfig",
    "IntervalStatistics",
    "decide",
    "fit_interval",
    "interval_statistics",
    "scaled_interval",
]
