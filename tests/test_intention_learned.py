"""A learned goal model in the intention estimator and the assistant (intention.prior: learned)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from wheelchair_assist import Assistant, AssistantConfig, Observation
from wheelchair_assist.config import ConfigError, IntentionConfig, from_mapping
from wheelchair_assist.geometry import FloatArray
from wheelchair_assist.intention import GoalModel, IntentionEstimator, posterior
from wheelchair_assist.planning import PlanRequest, PlanResult
from wheelchair_assist.planning.direct import DirectPlanner

LEARNED = IntentionConfig(prior="learned")


class FakeModel:
    """Goal 0 is reached by going north first (through a door), with prior 0.6; others: 0.1."""

    def __init__(self, goals: FloatArray) -> None:
        self.goals = np.asarray(goals, dtype=float)
        self.calls: list[FloatArray | None] = []

    def prior(self, pose: FloatArray, goals: FloatArray) -> FloatArray:
        return np.where(np.hypot(*(np.asarray(goals)[:, :2] - self.goals[0, :2]).T) < 0.1, 0.6, 0.1)

    def bearings(self, pose: FloatArray, goals: FloatArray) -> FloatArray:
        first = np.hypot(*(np.asarray(goals)[:, :2] - self.goals[0, :2]).T) < 0.1
        return np.where(first, math.pi / 2, np.nan)

    def waypoint(self, pose: FloatArray, goal: FloatArray, previous: FloatArray | None) -> FloatArray | None:
        self.calls.append(previous)
        return np.array([pose[0], pose[1] + 2.0, math.pi / 2])


GOALS = np.array([[5.0, 0.0, 0.0], [-3.0, 0.0, math.pi]])


def test_the_learned_kind_is_selectable_and_checked() -> None:
    cfg = from_mapping(AssistantConfig, {"intention": {"prior": "learned"}})
    assert cfg.intention.prior == "learned"
    with pytest.raises(ConfigError, match="did you mean 'learned'"):
        from_mapping(AssistantConfig, {"intention": {"prior": "learnt"}})
    with pytest.raises(ConfigError, match="profile") as info:
        Assistant(cfg, None)
    assert info.value.key == "intention.prior"
    with pytest.raises(ValueError, match="goal model"):
        IntentionEstimator(LEARNED, np.random.default_rng(0))
    assert isinstance(FakeModel(GOALS), GoalModel)


def test_the_model_gives_the_prior_and_the_bearing_of_the_way() -> None:
    model = FakeModel(GOALS)
    # The joystick points north: goal 0 lies east in a straight line but its way starts north.
    post = posterior(np.zeros(3), math.pi / 2, np.array([0.0, 2.5, math.pi / 2]), GOALS, LEARNED, model)
    lik = np.array([1.0, 1.0, 0.5])  # random (north), goal 0 (its way north), goal 1 (west: pi/2 off)
    raw = lik / lik.sum() * np.array([0.05, 0.6, 0.1])
    assert post == pytest.approx(raw / raw.sum())
    # A pre-set goal more than reject_angle (1 rad) from the stick is no candidate.
    south = posterior(np.zeros(3), -math.pi / 2, np.array([0.0, -2.5, 0.0]), GOALS, LEARNED, model)
    assert south[1] == 0.0
    with pytest.raises(ValueError, match="goal model"):
        posterior(np.zeros(3), 0.0, None, GOALS, LEARNED)


@given(st.floats(-4, 4), st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), max_size=5))
def test_the_learned_posterior_is_a_distribution(phi: float, goals: list[tuple[float, float]]) -> None:
    presets = np.array([[x, y, 0.0] for x, y in goals]).reshape(-1, 3)
    post = posterior(np.zeros(3), phi, np.array([2.0, 0.0, 0.0]), presets, LEARNED, FakeModel(GOALS))
    assert (post >= 0).all() and post.sum() == pytest.approx(1.0)


def test_a_kept_learned_goal_is_abandoned_by_the_bearing_of_its_way() -> None:
    est = IntentionEstimator(LEARNED, np.random.default_rng(0), FakeModel(GOALS))
    out = est.update(np.zeros(3), math.pi / 2, GOALS)
    assert not out.is_random and np.allclose(out.goal, GOALS[0])
    # North-east is within 1 rad of the way (north): kept, although the goal itself is east.
    closer = np.array([0.1, 0.0, 0.0])
    assert not est.update(closer, 0.7, GOALS).renewed
    # South is pi from the way: abandoned.
    assert est.update(closer, -math.pi / 2, GOALS).renewed


class RecordingPlanner(DirectPlanner):
    def __init__(self) -> None:
        super().__init__(AssistantConfig().chair)
        self.goals: list[FloatArray] = []

    def plan(self, request: PlanRequest) -> PlanResult:
        self.goals.append(np.asarray(request.goal).copy())
        return super().plan(request)


def test_the_assistant_plans_to_the_models_waypoint_toward_a_learned_goal() -> None:
    cfg = AssistantConfig(intention=LEARNED)
    model = FakeModel(GOALS)
    planner = RecordingPlanner()
    assistant = Assistant(cfg, planner, rng=0, goal_model=model)
    obs = Observation(t=0.0, pose=np.array([0.0, 0.0, math.pi / 2]), joystick=(0.0, 0.8), preset_goals=GOALS)
    out = assistant.step(obs)
    assert out.goal is not None and np.allclose(out.goal, GOALS[0])  # the short-term goal is the place
    assert np.allclose(planner.goals[-1], [0.0, 2.0, math.pi / 2])  # the plan goes to the waypoint
    assistant.step(Observation(t=0.2, pose=np.array([0.0, 0.1, math.pi / 2]), joystick=(0.0, 0.8), preset_goals=GOALS))
    assert model.calls[0] is None and model.calls[-1] is not None  # the last waypoint is passed back
