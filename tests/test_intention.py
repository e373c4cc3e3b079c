"""Short-term intention (DESIGN 5): sector sampling, likelihood, priors, posterior, re-prediction."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from wheelchair_assist.config import ConfigError, IntentionConfig
from wheelchair_assist.geometry import wrap_angle
from wheelchair_assist.intention import (
    IntentionEstimator,
    draw_random_goal,
    likelihood,
    needs_new_goal,
    posterior,
    preset_prior,
    sample_random_goal,
)

CFG = IntentionConfig()


@given(st.floats(-10, 10), st.floats(-10, 10), st.floats(-4, 4), st.floats(-4, 4), st.integers(0, 2**32 - 1))
def test_random_goal_lies_in_the_sector(x: float, y: float, th: float, phi: float, seed: int) -> None:
    g = sample_random_goal(np.array([x, y, th]), phi, CFG, np.random.default_rng(seed))
    r = math.hypot(g[0] - x, g[1] - y)
    assert 1.5 - 1e-9 <= r <= 3.5 + 1e-9
    bearing = math.atan2(g[1] - y, g[0] - x)
    assert abs(wrap_angle(bearing - phi)) <= 0.18 + 1e-9
    assert g[2] == pytest.approx(bearing)


def test_random_goals_are_uniform_by_area() -> None:
    rng = np.random.default_rng(3)
    r = np.array([math.hypot(*sample_random_goal(np.zeros(3), 0.0, CFG, rng)[:2]) for _ in range(4000)])
    # Area-uniform: P(r < r_mid) = (r_mid^2 - r_min^2) / (r_max^2 - r_min^2).
    r_mid = 2.5
    expected = (r_mid**2 - 1.5**2) / (3.5**2 - 1.5**2)
    assert np.mean(r < r_mid) == pytest.approx(expected, abs=0.03)


def _free_beyond(angle: float):  # type: ignore[no-untyped-def]
    """Free space only at bearings beyond ``angle`` (rad) to the left of +x, seen from the origin."""
    return lambda xy: np.arctan2(xy[:, 1], xy[:, 0]) > angle


@pytest.mark.parametrize("seed", range(5))
def test_the_random_goal_sector_widens_only_up_to_its_cap(seed: int) -> None:
    # A wall ahead leaves free space only 1 rad (57 degrees) to the left of the stick. The sector used to
    # widen to +-pi/2 and put the goal there, so the assistance steered up to 90 degrees from the stick.
    free = _free_beyond(1.0)
    g = sample_random_goal(np.zeros(3), 0.0, CFG, np.random.default_rng(seed), free)
    assert g is None or abs(math.atan2(g[1], g[0])) <= CFG.sector_cap + 1e-9
    assert g is None and CFG.sector_cap == pytest.approx(math.pi / 4)
    # Within the cap it still widens toward free space (here beyond 0.5 rad, inside +-pi/4).
    draw = draw_random_goal(np.zeros(3), 0.0, CFG, np.random.default_rng(seed), _free_beyond(0.5))
    assert draw.goal is not None and 0.5 < math.atan2(draw.goal[1], draw.goal[0]) <= CFG.sector_cap + 1e-9
    assert CFG.phi_r < draw.half_angle <= CFG.sector_cap
    # The old reach, for comparison: a cap of pi/2 finds the free space at 57 degrees.
    wide = dataclasses.replace(CFG, sector_cap=math.pi / 2)
    g_wide = sample_random_goal(np.zeros(3), 0.0, wide, np.random.default_rng(seed), free)
    assert g_wide is not None and math.atan2(g_wide[1], g_wide[0]) > 1.0


def test_the_estimator_counts_how_often_the_cap_fires() -> None:
    est = IntentionEstimator(CFG, np.random.default_rng(0))
    out = est.update(np.zeros(3), 0.0, None, _free_beyond(1.0))
    assert out.goal is None and out.confidence == 0.0  # nothing free within the cap: no goal
    assert est.stats == {"draws": 1, "widened": 1, "cap_reached": 1, "none_free": 1}
    # The next update draws again (here the sector is free).
    out = est.update(np.zeros(3), 0.0, None, lambda xy: np.ones(len(xy), dtype=bool))
    assert out.goal is not None and out.is_random and est.stats["draws"] == 2 and est.stats["none_free"] == 1
    # Without a free random goal, a pre-set goal still competes alone.
    other = IntentionEstimator(CFG, np.random.default_rng(0))
    preset = np.array([[2.0, 0.4, 0.2]])
    out = other.update(np.zeros(3), 0.0, preset, _free_beyond(1.0))
    assert out.goal is not None and not out.is_random and out.goal == pytest.approx(preset[0])


def test_likelihood_golden() -> None:
    goals = np.array([[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0]])
    lik = likelihood(np.zeros(3), 0.0, goals)
    # Raw values 1, 1/2, 0, normalised.
    assert lik == pytest.approx([2 / 3, 1 / 3, 0.0])
    # The paper's misprint (1 - |phi|) / pi would go negative past 1 rad: ours never does.
    assert (likelihood(np.zeros(3), 2.0, goals) >= 0).all()


def test_priors_golden() -> None:
    assert preset_prior(np.array([0.0, 1.5, 3.0, 4.0]), "linear", 3.0) == pytest.approx([1.0, 0.5, 0.0, 0.0])
    assert preset_prior(np.array([0.5, 2.0]), "inverse", 3.0) == pytest.approx([2.0, 0.5])
    with pytest.raises(ValueError, match="unknown prior"):
        preset_prior(np.array([1.0]), "gaussian", 3.0)


def test_posterior_golden_and_confidence() -> None:
    # Random goal straight ahead (L = 1), pre-set goal 1.5 m to the left (phi = pi/2: L = 1/2,
    # linear prior 1/2). Posterior ∝ [1 * 0.05, 0.5 * 0.5] normalised after L normalisation.
    x_r = np.array([2.0, 0.0, 0.0])
    preset = np.array([[0.0, 1.5, 0.0]])
    post = posterior(np.zeros(3), 0.0, x_r, preset, CFG)
    lik = np.array([1.0, 0.5]) / 1.5
    raw = lik * np.array([0.05, 0.5])
    assert post == pytest.approx(raw / raw.sum())
    assert post[1] > post[0]


@given(
    st.floats(-4, 4),
    st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=0, max_size=6),
    st.sampled_from(["linear", "inverse"]),
)
def test_posterior_is_a_distribution(phi: float, goals: list[tuple[float, float]], prior: str) -> None:
    cfg = IntentionConfig(prior=prior)  # type: ignore[arg-type]
    presets = np.array([[gx, gy, 0.0] for gx, gy in goals]).reshape(-1, 3)
    post = posterior(np.zeros(3), phi, np.array([2.0, 0.0, 0.0]), presets, cfg)
    assert post.shape == (1 + len(goals),)
    assert (post >= 0).all()
    assert post.sum() == pytest.approx(1.0)


def test_reprediction_rule() -> None:
    assert needs_new_goal(None, 0.0, CFG)
    assert needs_new_goal(0.4, 3.0, CFG)  # reached
    assert not needs_new_goal(2.0, 3.2, CFG)  # on its way
    assert needs_new_goal(3.3, 3.2, CFG)  # out of reach: beyond max(d_max, d_0)
    assert not needs_new_goal(3.2, 3.4, CFG)  # a far random goal is not discarded at once
    assert needs_new_goal(3.0, 2.0, CFG)  # d >= d_max


def test_estimator_keeps_goal_at_rest_and_renews_when_reached() -> None:
    est = IntentionEstimator(CFG, np.random.default_rng(0))
    first = est.update(np.zeros(3), 0.0)
    assert first.renewed and first.goal is not None and first.is_random and first.confidence == 1.0
    kept = est.update(np.array([0.2, 0.0, 0.0]), 0.05)
    assert not kept.renewed and np.array_equal(kept.goal, first.goal)
    rest = est.update(np.array([0.3, 0.0, 0.0]), None)
    assert np.array_equal(rest.goal, first.goal) and not rest.renewed
    at_goal = est.update(first.goal, 0.0)
    assert at_goal.renewed and not np.array_equal(at_goal.goal, first.goal)


def test_estimator_prefers_a_preset_goal_in_the_joystick_direction() -> None:
    est = IntentionEstimator(CFG, np.random.default_rng(1))
    preset = np.array([[1.0, 0.1, 0.0]])
    out = est.update(np.zeros(3), 0.0, preset)
    assert not out.is_random and np.array_equal(out.goal, preset[0])
    # Confidence of the kept pre-set goal falls when the stick turns away from it.
    toward = est.update(np.zeros(3), 0.0, preset).confidence
    away = est.update(np.zeros(3), 0.9, preset).confidence
    assert away < toward


def test_a_preset_goal_behind_the_stick_is_no_candidate() -> None:
    # hall_groups (issue 19): a near pre-set goal 120 degrees from the stick won over the random goal's
    # delta, was abandoned at the next update and won again, holding a turning user to it.
    preset = np.array([[-0.5, 1.0, 0.0], [2.0, 0.3, 0.0]])
    x_r = np.array([2.5, 0.0, 0.0])
    post = posterior(np.zeros(3), 0.0, x_r, preset, CFG)
    assert post[1] == 0.0 and post[2] > 0.0 and post.sum() == pytest.approx(1.0)
    # 80 degrees off is still a candidate (the paper's correction of an impaired stick), and wins
    side = np.array([[0.3, 1.6, 0.0]])
    assert np.argmax(posterior(np.zeros(3), 0.0, x_r, side, CFG)) == 1
    # every pre-set goal behind and no random goal: none is chosen, the user steers
    est = IntentionEstimator(CFG, np.random.default_rng(1))
    none_free = est.update(np.zeros(3), 0.0, preset[:1], is_free=lambda xy: np.zeros(len(xy), dtype=bool))
    assert none_free.goal is None and none_free.confidence == 0.0
    assert posterior(np.zeros(3), 0.0, None, preset[:1], CFG).tolist() == [0.0]
    # at pi the rule is off: the goal behind competes again (the code before issue 19's rule)
    off = dataclasses.replace(CFG, behind_angle=math.pi)
    assert posterior(np.zeros(3), 0.0, x_r, preset, off)[1] > 0.0
    with pytest.raises(ConfigError, match="behind_angle"):
        IntentionConfig(behind_angle=4.0)


def test_a_turn_on_the_spot_points_the_way_deliberately() -> None:
    # hall_groups-s1-029 (issue 19): a user turning on the spot to the right (the stick sideways, no
    # speed) abandoned the near meeting point 80 degrees from the stick by the reject rule, and the
    # renewal chose it again (80 < behind_angle's 90 degrees); at the next forward push the assistance
    # steered back to it: 21 s standing and a timeout. Turning on the spot, a pre-set goal more than
    # reject_angle from the stick is no candidate; the one the stick points at wins.
    near = np.array([2.0 * math.cos(0.175), 2.0 * math.sin(0.175), 0.0])  # 80 degrees from the stick (+y), 2 m
    far = np.array([0.13, 2.5, 0.0])  # 3 degrees from it, 2.5 m
    presets = np.stack([near, far])
    x_r = np.array([0.0, 2.5, math.pi / 2])
    phi = math.pi / 2
    pushed = posterior(np.zeros(3), phi, x_r, presets, CFG)
    assert np.argmax(pushed) == 1  # driving that way: the near goal wins (its prior), as before
    turning = posterior(np.zeros(3), phi, x_r, presets, CFG, on_spot=True)
    assert turning[1] == 0.0 and turning.sum() == pytest.approx(1.0)
    assert np.argmax(turning) == 2
    # a goal within reject_angle of the turning stick stays a candidate
    assert posterior(np.zeros(3), phi, x_r, np.stack([np.array([0.8, 2.0, 0.0]), far]), CFG, on_spot=True)[1] > 0.0
    # the estimator: a renewal while turning on the spot does not choose the near goal again
    est = IntentionEstimator(CFG, np.random.default_rng(0))
    goal = est.update(np.zeros(3), phi, presets, on_spot=True).goal
    assert goal is not None and not np.allclose(goal, near)
    assert np.allclose(IntentionEstimator(CFG, np.random.default_rng(0)).update(np.zeros(3), phi, presets).goal, near)
