"""What fuzzing the Assistant found, one test per fix (issue 8): every bad input is rejected, reported and
never reaches the wheels."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from wheelchair_assist import Assistant, AssistantConfig, Flag, Group, Observation, Person
from wheelchair_assist.control import read_axes
from wheelchair_assist.geometry import TimedPath
from wheelchair_assist.planning import DirectPlanner, PlanRequest, PlanResult, PlanStatus

CFG = AssistantConfig()
CHAIR = CFG.chair
DT = 1.0 / CFG.control_rate_hz


class Recording:
    """A planner that remembers its requests and answers with ``answer``."""

    def __init__(self, answer: object = None) -> None:
        self.answer = answer
        self.requests: list[PlanRequest] = []

    def plan(self, request: PlanRequest) -> PlanResult:
        self.requests.append(request)
        if self.answer is None:
            return DirectPlanner(CHAIR).plan(request)
        return self.answer  # type: ignore[return-value]

    def reset(self, seed: object = None) -> None:
        return None


def obs(t: float, **kw: object) -> Observation:
    fields = {"pose": np.zeros(3), "joystick": (0.0, 0.6)}
    fields.update(kw)
    return Observation(t, **fields)  # type: ignore[arg-type]


def test_numpy_axes_are_numbers_and_huge_ones_keep_their_direction() -> None:
    # A ROS Joy message carries float32 axes: they were read as invalid, which stopped the chair.
    r = read_axes(np.float32(0.0), np.float32(0.6), CFG.joystick)
    assert r.valid and not r.at_rest and r.jy == pytest.approx((0.6 - 0.05) / 0.95, rel=1e-6)
    # A deflection so large that its radius overflows: still read as full deflection at 45 degrees.
    big = read_axes(1.7e308, 1.7e308, CFG.joystick)
    assert big.clipped and big.jx == pytest.approx(math.sqrt(0.5)) and big.jy == pytest.approx(math.sqrt(0.5))
    assert not read_axes(True, 0.5, CFG.joystick).valid  # type: ignore[arg-type]


@pytest.mark.parametrize("stick", [(0.0, 0.5, 1.0), (0.5,), None, ("0", "0.5"), (math.inf, 0.0)])
def test_a_joystick_that_is_not_two_finite_numbers_stops(stick: object) -> None:
    a = Assistant(CFG, DirectPlanner(CHAIR), rng=0)
    out = a.step(obs(0.0, joystick=stick))
    assert out.stop_reason is Flag.INVALID_JOYSTICK and (out.v, out.omega) == (0.0, 0.0)
    assert out.rejected["joystick"] == 1


@pytest.mark.parametrize("pose", [np.zeros(2), None, [0.0, "x", 0.0], np.array([2e6, 0.0, 0.0]), np.zeros((2, 3))])
def test_a_pose_that_is_not_three_numbers_in_range_stops(pose: object) -> None:
    a = Assistant(CFG, DirectPlanner(CHAIR), rng=0)
    out = a.step(obs(0.0, pose=pose))
    assert out.stop_reason is Flag.INVALID_POSE and (out.v, out.omega) == (0.0, 0.0)
    assert out.rejected["pose"] == 1


def test_an_invalid_clock_stops_and_planning_resumes_after_it() -> None:
    a = Assistant(CFG, Recording(), rng=0)
    for k in range(20):
        a.step(obs(k * DT))
    v0 = a.step(obs(20 * DT)).v
    assert v0 > 0.4
    outs = [a.step(obs(t)) for t in (math.nan, math.inf, -math.inf, math.nan)]
    assert all(o.stop_reason is Flag.INVALID_TIME for o in outs)
    # Braking at the nominal period, within the braking limit.
    assert outs[0].v == pytest.approx(v0 - CHAIR.a_brake * DT)
    assert outs[-1].rejected["time"] == 4
    planner = a.planner
    assert isinstance(planner, Recording)
    n = len(planner.requests)
    back = [a.step(obs(2.0 + k * DT)) for k in range(10)]
    assert back[-1].stop_reason is None and back[-1].v > 0.0
    assert len(planner.requests) > n and all(math.isfinite(r.t) for r in planner.requests)


def test_a_clock_that_goes_back_plans_at_once() -> None:
    planner = Recording()
    a = Assistant(CFG, planner, rng=0)
    for k in range(10):
        a.step(obs(100.0 + k * DT))
    n = len(planner.requests)
    a.step(obs(0.0))  # the source restarted its clock
    assert len(planner.requests) == n + 1


def test_a_stamp_from_the_future_is_stale() -> None:
    a = Assistant(CFG, DirectPlanner(CHAIR), rng=0)
    assert a.step(obs(0.0, joystick_stamp=0.3)).stop_reason is None  # 0.3 s ahead: within the timeout
    out = a.step(obs(0.05, joystick_stamp=5.0))
    assert out.stop_reason is Flag.STALE_JOYSTICK
    out = a.step(obs(0.1, scan_stamp=0.4))  # within the timeout of the clock: fresh
    assert out.stop_reason is None


@pytest.mark.parametrize(
    "answer",
    [
        "junk",
        PlanResult(
            TimedPath.from_rows(np.array([[0.0, 0.0, 0.0, 0.0, 0.5, 0.0], [0.3, np.nan, 0.0, 0.0, 0.5, 0.0]])),
            PlanStatus.PARTIAL,
        ),
        PlanResult(TimedPath.from_rows(np.array([[0.0, 0.0, 0.0, 0.0, np.inf, 0.0]])), PlanStatus.REACHED),
    ],
)
def test_nonsense_from_the_planner_is_a_failure(answer: object) -> None:
    a = Assistant(CFG, Recording(answer), rng=0)
    outs = [a.step(obs(k * DT)) for k in range(10)]
    assert all(o.path is None for o in outs)
    assert any(Flag.PLANNER_FAILED in o.flags for o in outs) and outs[-1].rejected["planner_errors"] >= 1
    assert all((o.v_r, o.omega_r) == (0.0, 0.0) and math.isfinite(o.v) for o in outs)


@pytest.mark.parametrize("velocity", [(math.nan, 0.0), (1e300, 0.0), (0.0, 50.0), ("a", 0.0), (1.0,)])
def test_a_bad_measured_velocity_is_replaced_by_the_last_command(velocity: object) -> None:
    planner = Recording()
    a = Assistant(CFG, planner, rng=0)
    out = a.step(obs(0.0, velocity=velocity))
    assert Flag.INVALID_VELOCITY in out.flags and out.rejected["velocity"] == 1
    assert planner.requests[-1].velocity == (0.0, 0.0)


def test_people_out_of_range_or_too_fast_are_rejected() -> None:
    a = Assistant(CFG, DirectPlanner(CHAIR), rng=0)
    people = [Person(2e6, 0.0), Person(2.0, 0.0, 0.0, 1e300, 0.0), Person(3.0, 1.0, math.nan), "nobody"]
    out = a.step(obs(0.0, people=people))
    assert Flag.INVALID_PEOPLE in out.flags and out.rejected["people"] == 4
    kept = a.scene.social.people
    assert [(p.x, p.vx, p.heading_known) for p in kept] == [(2.0, 0.0, True), (3.0, 0.0, False)]


def test_groups_survive_the_loss_of_another_person() -> None:
    a = Assistant(CFG, DirectPlanner(CHAIR), rng=0)
    people = [Person(math.nan, 0.0), Person(3.0, 0.5, -math.pi / 2), Person(3.0, -0.5, math.pi / 2)]
    groups = [Group((1, 2), (3.0, 0.0), 0.5), Group((0, 1), (3.0, 0.0), 0.5), Group((1, 2), (3.0, 0.0), -1.0)]
    out = a.step(obs(0.0, people=people, groups=groups))
    # The first group is renumbered to the kept people; the one that lost a member and the one with a
    # negative radius are dropped, and reported.
    assert a.scene.social.groups == (Group((0, 1), (3.0, 0.0), 0.5),)
    assert out.rejected["people"] == 1 and out.rejected["groups"] == 2


def test_at_most_max_people_are_kept_the_nearest() -> None:
    cfg = dataclasses.replace(CFG, safety=dataclasses.replace(CFG.safety, max_people=10))
    a = Assistant(cfg, DirectPlanner(CHAIR), rng=0)
    people = [Person(float(d), 0.0) for d in range(30, 0, -1)]
    out = a.step(obs(0.0, people=people))
    assert Flag.PEOPLE_LIMITED in out.flags and out.rejected["people_limited"] == 20
    assert sorted(p.x for p in a.scene.social.people) == [float(d) for d in range(1, 11)]


def test_bad_goals_and_unreadable_points_are_reported() -> None:
    a = Assistant(CFG, DirectPlanner(CHAIR), rng=0)
    out = a.step(obs(0.0, preset_goals=np.array([[np.nan, 0.0, 0.0], [3.0, 0.0, 0.0]])))
    assert Flag.INVALID_GOALS in out.flags and out.rejected["preset_goals"] == 1
    out = a.step(obs(0.05, points=[[1.0, "wall"], [2.0]]))  # type: ignore[arg-type]
    assert Flag.INVALID_POINTS in out.flags and out.rejected["points"] == 2
