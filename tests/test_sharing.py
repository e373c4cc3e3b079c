"""Control sharing (DESIGN 8): golden values, smoothness, policies, blend and limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from wheelchair_assist.config import ChairConfig
from wheelchair_assist.sharing import (
    ALPHA_V_MAX,
    alpha_omega,
    alpha_v,
    assistance_gains,
    blend,
    clip_command,
    rate_limit,
    yielded_alpha,
)

CHAIR = ChairConfig()
any_float = st.floats(allow_nan=True, allow_infinity=True)


def test_alpha_omega_golden() -> None:
    assert alpha_omega(0.2, 0.5, 3.0) == 1.0
    assert alpha_omega(0.5, 0.5, 3.0) == 1.0
    assert alpha_omega(1.75, 0.5, 3.0) == pytest.approx(0.5)
    assert alpha_omega(3.0, 0.5, 3.0) == pytest.approx(0.0)
    assert alpha_omega(5.0, 0.5, 3.0) == 0.0
    # s = 1/3: (1 + cos(pi/3)) / 2 = 0.75.
    assert alpha_omega(0.5 + 2.5 / 3, 0.5, 3.0) == pytest.approx(0.75)
    assert alpha_omega(math.inf, 0.5, 3.0) == 0.0
    assert alpha_omega(math.nan, 0.5, 3.0) == 1.0  # unknown distance: treat as danger
    arr = alpha_omega(np.array([0.0, 1.75, 10.0]), 0.5, 3.0)
    assert isinstance(arr, np.ndarray) and arr == pytest.approx([1.0, 0.5, 0.0])
    with pytest.raises(ValueError, match="d_Amin"):
        alpha_omega(1.0, 3.0, 3.0)


def test_alpha_v_golden() -> None:
    assert alpha_v(0.0) == 0.0
    assert alpha_v(1.0) == pytest.approx((1 - math.exp(-1)) / 2)
    assert ALPHA_V_MAX == pytest.approx(0.31606, abs=1e-5)
    assert alpha_v(0.5) == pytest.approx((1 - math.exp(-0.5)) / 2)
    assert isinstance(alpha_v(np.array([0.2])), np.ndarray)


@given(st.floats(-10, 10), st.floats(-10, 10))
def test_alpha_omega_monotone_and_bounded(a: float, b: float) -> None:
    lo, hi = min(a, b), max(a, b)
    assert 0.0 <= alpha_omega(hi, 0.5, 3.0) <= alpha_omega(lo, 0.5, 3.0) <= 1.0
    assert 0.0 <= alpha_v(alpha_omega(lo, 0.5, 3.0)) <= ALPHA_V_MAX + 1e-12


def test_alpha_omega_is_continuous_and_c1() -> None:
    d = np.linspace(0.0, 4.0, 40001)
    a = alpha_omega(d, 0.5, 3.0)
    assert np.max(np.abs(np.diff(a))) < 1e-3  # no jump anywhere (the paper's misprint jumps at d_Amax)
    slope = np.gradient(a, d)
    for edge in (0.5, 3.0):
        k = int(np.argmin(np.abs(d - edge)))
        assert abs(slope[k]) < 1e-2  # flat at both ends
    assert (np.diff(a) <= 1e-15).all()


def test_policies() -> None:
    assert assistance_gains("none", 0.0, 0.5, 3.0) == (0.0, 0.0)
    assert assistance_gains("uniform", 1.75, 0.5, 3.0) == pytest.approx((0.5, 0.5))
    assert assistance_gains("proposed", 1.75, 0.5, 3.0) == pytest.approx(((1 - math.exp(-0.5)) / 2, 0.5))
    a_v, a_w = assistance_gains("confidence", 0.0, 0.5, 3.0, confidence=0.4)
    assert (a_v, a_w) == pytest.approx((0.4 * ALPHA_V_MAX, 0.4))
    assert assistance_gains("confidence", 0.0, 0.5, 3.0, confidence=math.nan) == (0.0, 0.0)
    with pytest.raises(ValueError, match="unknown policy"):
        assistance_gains("max", 0.0, 0.5, 3.0)


def test_blend_golden() -> None:
    assert blend(1.0, 0.2, 0.0, -0.4, 0.25, 0.5) == pytest.approx((0.75, -0.1))
    assert blend(1.0, 0.2, 0.3, -0.4, 0.0, 0.0) == (1.0, 0.2)
    assert blend(1.0, 0.2, 0.3, -0.4, 1.0, 1.0) == (0.3, -0.4)


@given(any_float, any_float, st.floats(-1, 1), st.floats(-1, 1), st.floats(1e-3, 1.0))
def test_clip_command_always_within_limits(v: float, w: float, pv: float, pw: float, dt: float) -> None:
    prev_v = max(CHAIR.v_min, min(CHAIR.v_max, pv))
    prev_w = pw * CHAIR.omega_max
    out = clip_command(v, w, prev_v, prev_w, dt, CHAIR)
    assert math.isfinite(out.v) and math.isfinite(out.omega)
    assert CHAIR.v_min <= out.v <= CHAIR.v_max
    assert -CHAIR.omega_max <= out.omega <= CHAIR.omega_max
    dv = out.v - prev_v
    dw = out.omega - prev_w
    assert abs(dv) <= max(CHAIR.a_max, CHAIR.a_brake) * dt + 1e-9
    assert abs(dw) <= max(CHAIR.alpha_max, CHAIR.alpha_brake) * dt + 1e-9
    # Speeding up is limited by a_max, slowing down by a_brake.
    if abs(out.v) > abs(prev_v) and out.v * prev_v >= 0:
        assert abs(out.v) - abs(prev_v) <= CHAIR.a_max * dt + 1e-9


def test_rate_limit_golden() -> None:
    # Braking from 1.0 at 1.5 m/s^2 over 0.1 s gives 0.85; accelerating gives 1.1.
    assert float(rate_limit(1.0, 0.0, 1.0, 1.5, 0.1)) == pytest.approx(0.85)
    assert float(rate_limit(1.0, 2.0, 1.0, 1.5, 0.1)) == pytest.approx(1.1)
    # Crossing zero: 0.05 m/s brakes to 0 in 1/30 s, then reverses for the remaining 1/15 s at 1 m/s^2.
    assert float(rate_limit(0.05, -1.0, 1.0, 1.5, 0.1)) == pytest.approx(-(0.1 - 0.05 / 1.5) * 1.0)
    assert float(rate_limit(-0.5, 0.0, 1.0, 1.5, 0.1)) == pytest.approx(-0.35)
    out = clip_command(math.nan, 0.3, 0.5, 0.0, 0.1, CHAIR)
    assert out.v == pytest.approx(0.35) and out.omega == 0.0  # NaN request -> braking toward zero


def test_the_policy_registry_matches_the_configuration_and_the_protocol() -> None:
    """One policy class per name the configuration accepts; each is a SharingPolicy with its own name; the
    paper's policies' gains are those of assistance_gains, and their command is eq. 7 with those gains."""
    from wheelchair_assist.config import PAPER_POLICIES, POLICIES, SharingConfig
    from wheelchair_assist.intention import IntentionEstimate
    from wheelchair_assist.planning import Scene
    from wheelchair_assist.sharing import (
        POLICY_TITLES,
        SHARING_POLICIES,
        SharedCommand,
        SharingContext,
        SharingPolicy,
        make_policy,
    )

    assert tuple(SHARING_POLICIES) == POLICIES == tuple(POLICY_TITLES)
    assert POLICIES[:4] == PAPER_POLICIES
    planners = {"uniform", "proposed", "confidence", "blend-timid", "blend-aggressive", "gate"}
    for name in POLICIES:
        policy: SharingPolicy = make_policy(SharingConfig(policy=name, d_Amin=0.4, d_Amax=2.0))  # type: ignore[arg-type]
        assert policy.name == name and policy.plans == (name in planners)
        assert 0.0 <= policy.kept_speed(0.8) <= 0.8
    for name in PAPER_POLICIES:
        # The user turns against the plan here: without the yield the shares are the gains of d_A and P_g.
        policy = make_policy(SharingConfig(policy=name, d_Amin=0.4, d_Amax=2.0, yield_turn=0.0))  # type: ignore[arg-type]
        for d in (0.1, 1.2, 2.5):
            a_v, a_w = assistance_gains(name, d, 0.4, 2.0, 0.7)
            ctx = SharingContext(
                0.0, 0.05, np.zeros(3), (0.6, -0.1), (0.3, 0.4), True, (0.0, 0.0), d,
                IntentionEstimate(np.ones(3), 0.7), Scene(), CHAIR,
            )  # fmt: skip
            assert policy.command(ctx) == SharedCommand(*blend(0.6, -0.1, 0.3, 0.4, a_v, a_w), a_v, a_w)
    with pytest.raises(ValueError, match="no gains"):
        assistance_gains("shared-dwa", 1.0, 0.5, 3.0)
    assert make_policy(SharingConfig(policy="uniform")).kept_speed(0.8) == 0.0
    assert make_policy(SharingConfig(policy="proposed")).kept_speed(0.8) == pytest.approx((1 - ALPHA_V_MAX) * 0.8)


def test_yielded_alpha_golden() -> None:
    # Halfway out of danger (s = 0.5), the user turning at half of yield_turn against the plan: 1 - 0.25.
    assert yielded_alpha(0.5, 0.05, -0.4, 1.75, 0.5, 3.0, 0.1) == pytest.approx(0.375)
    assert yielded_alpha(0.5, -0.3, 0.4, 1.75, 0.5, 3.0, 0.1) == pytest.approx(0.25)  # firm: f = 1
    assert yielded_alpha(0.5, 0.3, 0.4, 1.75, 0.5, 3.0, 0.1) == 0.5  # the same way: no yield
    assert yielded_alpha(1.0, -0.3, 0.4, 0.3, 0.5, 3.0, 0.1) == 1.0  # in danger: the plan keeps it
    assert yielded_alpha(0.5, -0.3, 0.4, math.nan, 0.5, 3.0, 0.1) == 0.5  # unknown d_A: no yield
    assert yielded_alpha(0.5, -0.3, 0.4, 1.75, 0.5, 3.0, 0.0) == 0.5  # off: eq. 8


turn = st.floats(-1.0, 1.0)


@given(st.floats(0.0, 1.0), turn, turn, st.floats(0.0, 6.0), st.floats(0.01, 0.5))
def test_yielded_alpha_only_lowers_the_share_against_the_user(
    a_w: float, omega_op: float, omega_r: float, d_A: float, yield_turn: float
) -> None:
    out = yielded_alpha(a_w, omega_op, omega_r, d_A, 0.5, 3.0, yield_turn)
    assert 0.0 <= out <= a_w
    if omega_op * omega_r >= 0.0 or d_A <= 0.5:
        assert out == a_w
    # A firmer turn against the plan, or more room, never gives the plan more of the steering.
    assert yielded_alpha(a_w, 1.5 * omega_op, omega_r, d_A, 0.5, 3.0, yield_turn) <= out + 1e-12
    assert yielded_alpha(a_w, omega_op, omega_r, d_A + 0.5, 0.5, 3.0, yield_turn) <= out + 1e-12


def test_the_proposed_policies_yield_the_turn_to_a_user_turning_against_the_plan() -> None:
    from wheelchair_assist.config import SharingConfig
    from wheelchair_assist.intention import IntentionEstimate
    from wheelchair_assist.planning import Scene
    from wheelchair_assist.sharing import SharingContext, make_policy

    def ctx(omega_op: float, d_A: float) -> SharingContext:
        return SharingContext(
            0.0, 0.05, np.zeros(3), (0.5, omega_op), (0.4, -0.5), True, (0.5, 0.0), d_A,
            IntentionEstimate(np.ones(3), 1.0), Scene(), CHAIR,
        )  # fmt: skip

    for name in ("proposed", "confidence"):
        policy = make_policy(SharingConfig(policy=name))  # type: ignore[arg-type]
        a_v, a_w = assistance_gains(name, 1.75, 0.5, 3.0, 1.0)
        against, along = policy.command(ctx(0.2, 1.75)), policy.command(ctx(-0.2, 1.75))
        assert along.alpha_omega == pytest.approx(a_w) and against.alpha_omega == pytest.approx(a_w / 2)
        assert against.alpha_v == along.alpha_v == pytest.approx(a_v)  # the speed's share is eq. 9's
        assert against.omega == pytest.approx(0.75 * 0.2 + 0.25 * -0.5)
        assert policy.command(ctx(0.2, 0.3)).alpha_omega == 1.0  # in danger the plan keeps the steering
    uniform = make_policy(SharingConfig(policy="uniform"))
    assert uniform.command(ctx(0.2, 1.75)).alpha_omega == pytest.approx(0.5)  # the paper's uniform: unchanged
    from wheelchair_assist.sharing import shared_command

    for name in ("proposed", "confidence", "uniform"):
        policy = make_policy(SharingConfig(policy=name))  # type: ignore[arg-type]
        want = policy.command(ctx(0.2, 1.75))
        got = shared_command(SharingConfig(policy=name), 1.75, 0.5, 0.2, 0.4, -0.5, 1.0)  # type: ignore[arg-type]
        assert got == pytest.approx((want.v, want.omega, want.alpha_v, want.alpha_omega))
