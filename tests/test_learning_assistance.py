"""The interval fitted to the user: evidence counted from logs, the direction of the fit, its bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from wheelchair_assist.config import ConfigError
from wheelchair_assist.learning import LOG_FIELDS, DriveLog, IntervalFitConfig, fit_interval
from wheelchair_assist.learning.assistance import IntervalStatistics, decide, interval_statistics

CFG = IntervalFitConfig()
BASE = (0.5, 3.0)


def _log(d_A: np.ndarray, omega_op: np.ndarray, omega_r: np.ndarray, alpha: float = 0.3, v: float = 0.5) -> DriveLog:
    n = d_A.size
    t = np.arange(n) * 0.05
    cols = {k: np.zeros(n) for k in LOG_FIELDS}
    cols.update(
        t=t,
        x=v * t,
        v=np.full(n, v),
        v_op=np.full(n, v),
        d_A=d_A,
        omega_op=omega_op,
        omega_r=omega_r,
        alpha_omega=np.full(n, alpha),
    )
    return DriveLog("synthetic", cols, np.zeros(n, dtype=bool))


def test_near_misses_are_counted_once_per_dip() -> None:
    # Two dips below 0.15 m; the wobble around 0.15 inside a dip does not count twice (release 0.35).
    d = np.concatenate([np.full(100, 1.0), [0.1, 0.2, 0.1, 0.12], np.full(50, 1.0), [0.05], np.full(50, 1.0)])
    stats = interval_statistics([_log(d, np.zeros(d.size), np.zeros(d.size))])
    assert stats.near_misses == 2
    assert stats.distance == pytest.approx(0.5 * 0.05 * (d.size - 1))


def test_the_steering_gain_counts_same_way_assisted_turns_outside_full_assistance() -> None:
    n = 400
    d = np.full(n, 2.5)
    op = np.where(np.arange(n) < 200, 0.9, -0.4)  # half the time 1.8x the assistance, half the other way
    r = np.full(n, 0.5)
    stats = interval_statistics([_log(d, op, r)])
    assert stats.steering_gain == pytest.approx(1.8)  # opposite turns are not counted
    assert stats.turning_s == pytest.approx(200 * 0.05, abs=0.06)
    # Within the full-assistance zone (d_A < d_Amin) nothing counts.
    near = interval_statistics([_log(np.full(n, 0.3), op, r)])
    assert near.turning_s == 0.0 and math.isnan(near.steering_gain)


def test_an_under_steering_user_widens_and_an_over_steering_user_narrows() -> None:
    n = 4000  # 100 m at 0.5 m/s
    same = np.full(n, 0.5)
    dips = np.full(n, 1.0)
    dips[::300] = 0.05  # 14 near-misses in 100 m
    near = fit_interval([_log(dips, same, same)], base=BASE)  # steering gain 1: only the near-misses count
    assert near.rule == "widen" and near.d_Amax > BASE[1] and near.d_Amin > BASE[0]
    assert near.statistics.near_misses == 14
    assert near.scale == pytest.approx(math.sqrt(near.statistics.near_miss_rate / 10.0))
    under = fit_interval([_log(np.full(n, 2.5), np.full(n, 0.4), same)], base=BASE)  # turns 0.8x as hard
    assert under.rule == "widen" and under.scale == pytest.approx(1.0 / 0.8)
    over = fit_interval([_log(np.full(n, 2.5), np.full(n, 0.6), same)], base=BASE)  # 1.2x
    assert over.rule == "narrow" and over.d_Amax < BASE[1] and over.d_Amin < BASE[0]
    assert over.scale == pytest.approx(1.0 / 1.2)
    assert fit_interval([_log(np.full(n, 2.5), np.full(n, 0.9), same)], base=BASE).scale == pytest.approx(0.7)
    calm = fit_interval([_log(np.full(n, 2.5), np.full(n, 0.51), same)], base=BASE)
    assert calm.rule == "keep" and (calm.d_Amin, calm.d_Amax) == BASE
    # Both at once: the factors multiply; past the guard (2 x widen_rate) there is no narrowing.
    many = np.full(n, 2.5)
    many[::100] = 0.05  # 40 per 100 m
    both = fit_interval([_log(many, np.full(n, 0.9), same)], base=BASE)
    assert both.rule == "keep" and any("safety first" in line for line in both.report)
    assert any("near-misses" in line for line in near.report)


@given(
    st.floats(0.0, 1e4),
    st.integers(0, 10_000),
    st.floats(0.0, 1e4),
    st.floats(-5.0, 5.0),
    st.integers(0, 100_000),
    st.floats(0.3, 1.0),
    st.floats(1.5, 5.0),
)
def test_the_fit_never_leaves_its_bounds(
    distance: float, near: int, turning: float, log_gain: float, steps: int, lo: float, hi: float
) -> None:
    stats = IntervalStatistics(distance, distance, near, turning, log_gain * steps, steps)
    fit = decide(stats, (lo, hi), CFG)
    assert CFG.d_Amin_bounds[0] <= fit.d_Amin <= CFG.d_Amin_bounds[1]
    assert CFG.d_Amax_bounds[0] <= fit.d_Amax <= CFG.d_Amax_bounds[1]
    assert fit.d_Amax - fit.d_Amin >= CFG.min_gap - 1e-9
    assert 1.0 - CFG.max_step - 1e-12 <= fit.scale <= 1.0 + CFG.max_step + 1e-12


def test_bad_fit_config_names_the_key() -> None:
    with pytest.raises(ConfigError) as info:
        IntervalFitConfig(near_miss_release=0.1)
    assert info.value.key == "near_miss_release"
    with pytest.raises(ConfigError, match="min_gap"):
        IntervalFitConfig(d_Amin_bounds=(0.3, 1.0), d_Amax_bounds=(1.5, 1.6), min_gap=2.0)
