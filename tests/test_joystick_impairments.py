"""Joystick mapping (DESIGN 2) and user impairments with their exertion (DESIGN 9)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wheelchair_assist.config import ChairConfig, JoystickConfig
from wheelchair_assist.control import (
    Chain,
    LeftWeakSignal,
    NoImpairment,
    ReactionLag,
    ReducedRange,
    RightWeakSignal,
    Tremor,
    WhiteNoise,
    axes_to_command,
    command_to_axes,
    joystick_direction,
    make_impairment,
    read_axes,
)

CHAIR = ChairConfig()


def test_axes_to_command_and_direction() -> None:
    assert axes_to_command(0.0, 1.0, CHAIR) == (1.0, -0.0)
    v, w = axes_to_command(0.5, 0.5, CHAIR)  # forward and to the right
    assert (v, w) == (0.5, -0.5)
    assert joystick_direction(0.0, 1.0) == 0.0
    assert joystick_direction(-1.0, 0.0) == pytest.approx(math.pi / 2)  # left
    assert joystick_direction(0.5, 0.5) == pytest.approx(-math.pi / 4)
    # psi = atan2(omega_op / omega_max, v_op / v_max)
    assert joystick_direction(0.3, 0.8) == pytest.approx(math.atan2(w * 0 + (-0.3), 0.8))
    assert command_to_axes(*axes_to_command(0.3, -0.2, CHAIR), CHAIR) == pytest.approx((0.3, -0.2))


def test_dead_zone_and_invalid_values() -> None:
    cfg = JoystickConfig(dead_zone=0.1)
    assert read_axes(0.05, 0.05, cfg).at_rest
    r = read_axes(0.0, 0.55, cfg)
    assert not r.at_rest and r.jy == pytest.approx(0.5)  # (0.55 - 0.1) / 0.9
    full = read_axes(0.0, 1.0, cfg)
    assert full.jy == pytest.approx(1.0)
    big = read_axes(3.0, 4.0, cfg)
    assert big.clipped and math.hypot(big.jx, big.jy) == pytest.approx(1.0)
    bad = read_axes(math.nan, 0.5, cfg)
    assert bad.at_rest and not bad.valid
    assert read_axes(math.inf, 0.0, cfg).at_rest


def test_right_weak_signal_hand_computed() -> None:
    f = RightWeakSignal(omega_th=-0.1)
    intended = [0.3, 0.0, -0.05, -0.1, -0.4, -1.0, 0.2]
    out = [f.apply(0.5, w, 0.1) for w in intended]
    assert [o.omega for o in out] == pytest.approx([0.3, 0.0, -0.05, -0.1, -0.1, -0.1, 0.2])
    assert all(o.v == 0.5 for o in out)
    # Exertion: |omega_int - omega_th| where omega_int < omega_th: 0.3 + 0.9.
    assert sum(o.effort for o in out) == pytest.approx(1.2)
    with pytest.raises(ValueError, match="omega_th"):
        RightWeakSignal(omega_th=0.2)


def test_left_weak_signal_mirrors() -> None:
    f = LeftWeakSignal(omega_th=0.1)
    o = f.apply(0.5, 0.4, 0.1)
    assert o.omega == 0.1 and o.effort == pytest.approx(0.3)
    assert f.apply(0.5, -0.4, 0.1).omega == -0.4


def test_reaction_lag_delays_by_whole_steps() -> None:
    f = ReactionLag(delay=0.3)
    f.reset(np.random.default_rng(0))
    out = [f.apply(float(k), 0.0, 0.1).v for k in range(6)]
    assert out == [0.0, 0.0, 0.0, 0.0, 1.0, 2.0]
    g = ReactionLag(delay=0.0)
    g.reset(np.random.default_rng(0))
    assert [g.apply(float(k), 0.0, 0.1).v for k in range(3)] == [0.0, 1.0, 2.0]


def test_tremor_is_band_limited_with_the_set_rms() -> None:
    f = Tremor(amp_v=0.0, amp_omega=0.25, f_low=4.0, f_high=6.0)
    f.reset(np.random.default_rng(2))
    dt = 0.005
    w = np.array([f.apply(0.0, 0.0, dt).omega for _ in range(20000)])
    assert np.sqrt(np.mean(w**2)) == pytest.approx(0.25, rel=0.15)
    spectrum = np.abs(np.fft.rfft(w)) ** 2
    freqs = np.fft.rfftfreq(w.size, dt)
    in_band = spectrum[(freqs >= 3.9) & (freqs <= 6.1)].sum()
    assert in_band / spectrum.sum() > 0.95


def test_chain_and_factory() -> None:
    chain = make_impairment("right-weak+reduced-range", omega_th=-0.1, scale=0.5)
    assert isinstance(chain, Chain)
    chain.reset(np.random.default_rng(0))
    o = chain.apply(1.0, -0.4, 0.1)
    assert (o.v, o.omega, o.effort) == pytest.approx((0.5, -0.05, 0.3))
    assert isinstance(make_impairment("none"), NoImpairment)
    assert isinstance(make_impairment("noise"), WhiteNoise)
    assert isinstance(make_impairment("reduced-range"), ReducedRange)
    with pytest.raises(ValueError, match="did you mean 'tremor'"):
        make_impairment("tremmor")


def test_noise_is_seeded() -> None:
    a, b = WhiteNoise(), WhiteNoise()
    a.reset(np.random.default_rng(5))
    b.reset(np.random.default_rng(5))
    assert [a.apply(0, 0, 0.1).omega for _ in range(3)] == [b.apply(0, 0, 0.1).omega for _ in range(3)]
