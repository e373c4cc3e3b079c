"""Assistance fitted to the user: the danger interval ``[d_Amin, d_Amax]`` of DESIGN 8 adapted from
logged ``v_op``/``omega_op`` (the user), ``omega_r`` (the assistance), ``alpha_omega`` and ``d_A``.

Two kinds of evidence, both counted while the chair moves:

- **near-misses**: the distance to danger ``d_A`` falls below ``near_miss`` m (one per dip, released
  above ``near_miss_release``). More than ``widen_rate`` per 100 m travelled means the assistance comes
  too late for this user: the interval is *widened* (both ends scaled up, so help starts farther out).
- **overrides far from danger**: while the assistance acts (``alpha_omega > min_alpha``) although danger
  is far (``d_A`` beyond ``far_fraction`` of the interval), the user turns harder than the assistance
  or the other way (``|omega_op| > |omega_r|`` or opposite signs) by more than ``conflict_omega``. A
  user who turns *less* than the assistance is being helped, not overriding it. When this share of that
  time exceeds ``narrow_share``, the user keeps overriding help they do not need: the interval is
  *narrowed* (both ends scaled down).

Safety first: widening wins when both hold. The scale moves by ``gain`` times the relative excess
over the threshold, at most ``max_step``; both ends are then clipped to their bounds with at least
``min_gap`` m between them. The fit is a report (:attr:`IntervalFit.report`) of why; it is applied
only when asked (off by default).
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
    widen_rate: float = 1.0
    far_fraction: float = 0.4
    conflict_omega: float = 0.4
    min_alpha: float = 0.05
    narrow_share: float = 0.25
    min_assisted_s: float = 5.0
    moving_speed: float = 0.05
    gain: float = 0.5
    max_step: float = 0.3
    d_Amin_bounds: tuple[float, float] = (0.3, 1.0)
    d_Amax_bounds: tuple[float, float] = (1.5, 5.0)
    min_gap: float = 1.0

    def __post_init__(self) -> None:
        check.positive(self, "near_miss", "near_miss_release", "widen_rate", "conflict_omega", "narrow_share")
        check.positive(self, "gain", "max_step", "min_gap", "moving_speed")
        check.non_negative(self, "min_assisted_s")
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
    """The evidence in the logs: distance travelled (m), time moving (s), near-misses, and the assisted
    far-from-danger time (s) with the part of it in conflict (s)."""

    distance: float
    moving_s: float
    near_misses: int
    assisted_far_s: float
    conflict_s: float

    @property
    def near_miss_rate(self) -> float:
        """Near-misses per 100 m."""
        return 100.0 * self.near_misses / self.distance if self.distance > 0 else 0.0

    @property
    def override_share(self) -> float:
        """Share of the assisted far-from-danger time in conflict (NaN without such time)."""
        return self.conflict_s / self.assisted_far_s if self.assisted_far_s > 0 else math.nan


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
    distance = moving_s = assisted = conflict = 0.0
    near = 0
    for log in logs:
        if len(log) < 2:
            continue
        t = log["t"]
        dt = np.diff(t, append=t[-1])
        step = float(np.median(np.diff(t)))
        dt = np.clip(dt, 0.0, 5.0 * step)
        distance += log.distance
        moving = (np.abs(log["v"]) > cfg.moving_speed) & ~log.at_rest
        moving_s += float(dt[moving].sum())
        d = np.where(moving, log["d_A"], np.nan)
        near += _dips(d, cfg.near_miss, cfg.near_miss_release)
        far_at = log.d_Amin + cfg.far_fraction * (log.d_Amax - log.d_Amin)
        with np.errstate(invalid="ignore"):
            helped = moving & (log["alpha_omega"] > cfg.min_alpha) & (log["d_A"] > far_at)
            op, r = log["omega_op"], log["omega_r"]
            harder = (np.abs(op) > np.abs(r)) | (op * r < 0.0)
            fight = helped & harder & (np.abs(op - r) > cfg.conflict_omega)
        assisted += float(dt[helped].sum())
        conflict += float(dt[fight].sum())
    return IntervalStatistics(distance, moving_s, near, assisted, conflict)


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
    lines = [
        f"{stats.distance:.0f} m driven, {stats.moving_s:.0f} s moving; interval in the logs "
        f"[{base[0]:.2f}, {base[1]:.2f}] m",
        f"near-misses (d_A < {cfg.near_miss:g} m): {stats.near_misses}, {stats.near_miss_rate:.2f} per 100 m "
        f"(widen above {cfg.widen_rate:g})",
    ]
    share = stats.override_share
    if stats.assisted_far_s >= cfg.min_assisted_s:
        lines.append(
            f"overrides far from danger (turning harder than or against the assistance by > "
            f"{cfg.conflict_omega:g} rad/s while assisted with "
            f"d_A beyond {cfg.far_fraction:.0%} of the interval): {stats.conflict_s:.1f} of "
            f"{stats.assisted_far_s:.1f} s, share {share:.2f} (narrow above {cfg.narrow_share:g})"
        )
    else:
        lines.append(
            f"overrides far from danger: too little assisted time far from danger ({stats.assisted_far_s:.1f} s "
            f"< {cfg.min_assisted_s:g} s) to judge"
        )
        share = math.nan
    scale, rule = 1.0, "keep"
    if stats.near_miss_rate > cfg.widen_rate:
        rule = "widen"
        scale = 1.0 + min(cfg.max_step, cfg.gain * (stats.near_miss_rate - cfg.widen_rate) / cfg.widen_rate)
        lines.append(f"-> widen: near-misses above the threshold; scale x{scale:.2f} (at most x{1 + cfg.max_step:.2f})")
    elif math.isfinite(share) and share > cfg.narrow_share:
        rule = "narrow"
        scale = 1.0 - min(cfg.max_step, cfg.gain * (share - cfg.narrow_share) / cfg.narrow_share)
        lines.append(
            f"-> narrow: the user overrides help far from danger; scale x{scale:.2f} (at least x{1 - cfg.max_step:.2f})"
        )
    else:
        lines.append("-> keep: neither threshold is passed")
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
