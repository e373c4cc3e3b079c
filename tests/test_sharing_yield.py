"""The turn yielded to a user turning against the plan (issue 19), end to end on a suite scene."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from wheelchair_assist.experiments.batch import world_from_spec
from wheelchair_assist.experiments.suite import trial_seed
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
