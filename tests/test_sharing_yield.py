"""The turn yielded to a user turning against the plan (issue 19): end to end on a suite scene, and the
social spaces on the user's path as what holds it back."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from wheelchair_assist import Assistant, AssistantConfig, Observation, Person
from wheelchair_assist.experiments.batch import world_from_spec
from wheelchair_assist.experiments.suite import trial_seed
from wheelchair_assist.geometry import TimedPath, rollout
from wheelchair_assist.planning import PlanRequest, PlanResult, PlanStatus
from wheelchair_assist.sim import Outcome
from wheelchair_assist.sim.episode import Episode
from wheelchair_assist.sim.families import generate_scene, scene_source


def _exertion_per_s(yield_turn: float) -> tuple[float, Outcome | None]:
    """doorways-s1-019 (a left-weak user with tremor, two doors) under the proposed policy."""
    spec = generate_scene("doorways", 19, 1)
    world = world_from_spec(spec, Path(scene_source(spec)), None)
    cfg = world.assistant_config
    cfg = dataclasses.replace(cfg, sharing=dataclasses.replace(cfg.sharing, yield_turn=yield_turn))
    ep = Episode(dataclasses.replace(world, assistant_config=cfg), "proposed")
    ep.reset(trial_seed(1, "doorways", 19, 0))
    outcome = None
    while not ep.done:
        outcome = ep.step().outcome
    tr = ep.trace().columns
    return float(np.sum(tr["effort"]) / tr["t"][-1]), outcome


@pytest.mark.slow
def test_a_left_weak_user_is_not_steered_away_from_the_route_they_turn_back_to() -> None:
    # Without the yield the plan turned the chair right at the doors while the user, whose left turns are
    # weak, turned left back to the route: 1.5 rad/s of effort per second, against 0.01 alone (suite run;
    # 0.57 with the guard's continuous room, against 0.11 with the yield).
    with_yield, out_yield = _exertion_per_s(0.1)
    without, out_without = _exertion_per_s(0.0)
    assert out_yield is Outcome.SUCCESS and out_without is Outcome.SUCCESS
    assert without > 0.5
    assert with_yield < 0.3 and with_yield < without / 3.0


class _LeftPlan:
    """A planner whose every answer turns left (0.4 m/s, 0.5 rad/s for 3 s) from where the chair is."""

    def reset(self, seed: object = None) -> None:
        return None

    def plan(self, request: PlanRequest) -> PlanResult:
        v, w = [0.4] * 10, [0.5] * 10
        poses = rollout(request.pose, v, w, 0.3)
        rows = np.column_stack([request.t + 0.3 * np.arange(11), poses, np.append(v, 0.4), np.append(w, 0.5)])
        return PlanResult(TimedPath.from_rows(rows), PlanStatus.PARTIAL)


def _first_shares(**scene: object) -> tuple[float, float, float]:
    """``(alpha_omega, omega, d_A)`` of the first step: the user turns right firmly (the stick at 0.3
    right, 0.8 forward) while the plan turns left."""
    cfg = AssistantConfig()
    a = Assistant(cfg, _LeftPlan(), rng=0)  # type: ignore[arg-type]
    out = a.step(Observation(0.0, np.zeros(3), (0.3, 0.8), **scene))  # type: ignore[arg-type]
    assert out.path is not None
    return out.alpha_omega, out.omega, out.d_A


def test_near_a_wall_the_users_turn_is_theirs_near_a_person_the_plan_keeps_it() -> None:
    from wheelchair_assist.sharing import alpha_omega

    sharing = AssistantConfig().sharing
    # A wall 0.15 m to the right of the footprint: the user's own turn meets it 0.9 m on, where eq. 8
    # gives the plan 0.94 of the steering (0.79 after the yield as it was, scaled by d_A). The guard keeps
    # the chair off walls whoever steers, and no social space lies on the user's path, so the user's
    # firm turn against the plan takes all of it back.
    a_w, omega, d_A = _first_shares(segments=np.array([[-5.0, -0.6, 10.0, -0.6]]))
    assert alpha_omega(d_A, sharing.d_Amin, sharing.d_Amax) > 0.8 and a_w == 0.0 and omega < 0.0
    # A person standing ahead on the right, where the user's turn leads: their personal space is the
    # danger (the guard keeps the chair off the body, not out of the space), and the plan keeps its share.
    a_w, omega, d_A = _first_shares(people=[Person(1.5, -0.8, math.pi / 2)])
    assert a_w == alpha_omega(d_A, sharing.d_Amin, sharing.d_Amax) == 1.0 and omega > 0.0
