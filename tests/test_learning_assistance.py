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


def test_overrides_far_from_danger_are_the_conflicting_share_of_assisted_time() -> None:
    n = 400
    d = np.full(n, 2.5)  # far: beyond 0.5 + 0.4 * 2.5 = 1.5 m
    op = np.where(np.arange(n) < 100, 0.8, 0.0)  # a quarter of the time the user turns, the assistance not
    stats = interval_statistics([_log(d, op, np.zeros(n))])
    assert stats.override_share == pytest.approx(0.25, abs=0.01)
    # Near danger the same disagreement is not an override of unneeded help.
    near = interval_statistics([_log(np.full(n, 1.0), op, np.zeros(n))])
    assert near.assisted_far_s == 0.0 and math.isnan(near.override_share)


def test_an_under_steering_user_widens_and_an_over_steering_user_narrows() -> None:
    n = 4000  # 100 m at 0.5 m/s
    dips = np.full(n, 1.0)
    dips[::400] = 0.05  # 10 near-misses in 100 m
    wide = fit_interval([_log(dips, np.zeros(n), np.zeros(n))], base=BASE)
    assert wide.rule == "widen" and wide.d_Amax > BASE[1] and wide.d_Amin > BASE[0]
    fight = np.where(np.arange(n) % 2 == 0, 0.9, -0.9)
    narrow = fit_interval([_log(np.full(n, 2.5), fight, np.zeros(n))], base=BASE)
    assert narrow.rule == "narrow" and narrow.d_Amax < BASE[1] and narrow.d_Amin < BASE[0]
    calm = fit_interval([_log(np.full(n, 2.5), np.zeros(n), np.zeros(n))], base=BASE)
    assert calm.rule == "keep" and (calm.d_Amin, calm.d_Amax) == BASE
    # Near-misses win over overrides: safety first.
    both = np.full(n, 2.5)
    both[::400] = 0.05
    assert fit_interval([_log(both, fight, np.zeros(n))], base=BASE).rule == "widen"
    assert any("near-misses" in line for line in wide.report)


@given(
    st.floats(0.0, 1e4),
    st.integers(0, 10_000),
    st.floats(0.0, 1e4),
    st.floats(0.0, 1.0),
    st.floats(0.3, 1.0),
    st.floats(1.5, 5.0),
)
def test_the_fit_never_leaves_its_bounds(
    distance: float, near: int, assisted: float, share: float, lo: float, hi: float
) -> None:
    stats = IntervalStatistics(distance, distance, near, assisted, assisted * share)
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
