"""The habits experiment's own metrics: agreement with the destination, place recovery, paired diffs."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wheelchair_assist.experiments.habits import agreement, paired


def test_agreement_golden() -> None:
    t = np.arange(11) * 1.0
    xy = np.stack([np.arange(11) * 1.0, np.zeros(11)], axis=1)  # 1 m/s toward x = 10
    dest = np.array([10.0, 0.0])
    goals = np.full((11, 2), np.nan)
    goals[2:4] = dest  # agrees at t = 2, 3
    goals[5:] = dest + np.array([0.3, 0.0])  # and from t = 5 on (within 0.5 m)
    m = agreement(t, xy, goals, dest)
    # Arrival (within 1 m) at t = 9; unbroken agreement from t = 5: 4 s and 4 m before arrival.
    assert m["arrived"] == 1.0
    assert m["agree_time_s"] == pytest.approx(4.0) and m["agree_distance_m"] == pytest.approx(4.0)
    assert m["agree_share"] == pytest.approx(6 / 9)
    assert m["first_agree_s"] == pytest.approx(7.0)
    goals[8] = np.nan  # a break just before arrival
    assert agreement(t, xy, goals, dest)["agree_time_s"] == 0.0
    never = agreement(t, xy * 0.5, goals, dest)  # stops at x = 5: never arrives
    assert never["arrived"] == 0.0 and math.isnan(never["agree_time_s"])


def test_paired_differences_use_common_finite_trips() -> None:
    rows = {
        "a": [{"trip": 0, "m": 3.0}, {"trip": 1, "m": 5.0}, {"trip": 2, "m": math.nan}],
        "b": [{"trip": 0, "m": 1.0}, {"trip": 1, "m": 2.0}, {"trip": 2, "m": 0.0}, {"trip": 3, "m": 9.0}],
    }
    d = paired(rows, "a", "b", "m")
    assert d["n"] == 2 and d["mean"] == pytest.approx(2.5)
