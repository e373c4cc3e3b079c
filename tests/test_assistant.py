"""The Assistant and DESIGN 11's safety rules, each with a test; fuzzing of the step's output."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wheelchair_assist import Assistant, AssistantConfig, Flag, Observation, Person
from wheelchair_assist.geometry import TimedPath, integrate_arc
from wheelchair_assist.planning import DirectPlanner, PlanRequest, PlanResult, PlanStatus
from wheelchair_assist.sharing import ALPHA_V_MAX

CFG = AssistantConfig()
CHAIR = CFG.chair
DT = 1.0 / CFG.control_rate_hz
WALL_AHEAD = np.array([[1.5, -3.0, 1.5, 3.0]])


class RaisingPlanner:
    def plan(self, request: PlanRequest) -> PlanResult:
        raise RuntimeError("planner crashed")

    def reset(self, seed: object = None) -> None:
        return None


class NoPathPlanner:
    def plan(self, request: PlanRequest) -> PlanResult:
        return PlanResult(None, PlanStatus.NO_PATH)

    def reset(self, seed: object = None) -> None:
        return None


class ScriptedPlanner:
    """Returns `first` once, then fails."""

    def __init__(self, first: PlanResult) -> None:
        self.first: PlanResult | None = first

    def plan(self, request: PlanRequest) -> PlanResult:
        out, self.first = self.first, None
        return out if out is not None else PlanResult(None, PlanStatus.NO_PATH)

    def reset(self, seed: object = None) -> None:
        return None


def drive(
    assistant: Assistant,
    joystick: tuple[float, float],
    steps: int,
    t0: float = 0.0,
    pose: np.ndarray | None = None,
    **kw: object,
) -> list:
    outs = []
    pose = np.zeros(3) if pose is None else pose
    for k in range(steps):
        t = t0 + k * DT
        out = assistant.step(Observation(t, pose, joystick, **kw))  # type: ignore[arg-type]
        outs.append(out)
        pose = integrate_arc(pose, out.v, out.omega, DT)
    return outs


def test_stick_at_rest_means_stop() -> None:
    a = Assistant(CFG, DirectPlanner(CHAIR), rng=0)
    out = a.step(Observation(0.0, np.zeros(3), (0.0, 0.0), segments=WALL_AHEAD))
    assert (out.v, out.omega) == (0.0, 0.0)
    assert out.stop_reason is Flag.JOYSTICK_AT_REST
    # Moving, then released: the command decays to zero within the braking limit, then stays zero.
    moving = drive(a, (0.0, 0.8), 40, t0=0.05)
    assert moving[-1].v > 0.5
    v0 = moving[-1].v
    released = drive(a, (0.0, 0.0), 30, t0=0.05 + 40 * DT)
    vs = np.array([o.v for o in released])
    assert (np.diff(vs) <= 1e-12).all()
    assert vs[0] == pytest.approx(max(0.0, v0 - CHAIR.a_brake * DT))
    n_stop = math.ceil(v0 / (CHAIR.a_brake * DT))
    assert (vs[n_stop:] == 0.0).all()


def test_policy_none_passes_the_user_command() -> None:
    a = Assistant(CFG.with_policy("none"), DirectPlanner(CHAIR), rng=0)
    outs = drive(a, (0.2, 0.6), 60, segments=WALL_AHEAD)
    last = outs[-1]
    assert (last.alpha_v, last.alpha_omega) == (0.0, 0.0)
    # The radial dead zone (0.05) rescales the deflection: |j| -> (|j| - 0.05) / 0.95.
    scale = (math.hypot(0.2, 0.6) - 0.05) / 0.95 / math.hypot(0.2, 0.6)
    assert last.v == pytest.approx(0.6 * scale) and last.omega == pytest.approx(-0.2 * scale)
    assert (last.v_op, last.omega_op) == (last.v, last.omega)


def test_wall_ahead_raises_alpha_omega() -> None:
    a = Assistant(CFG, DirectPlanner(CHAIR), rng=0)
    far = a.step(Observation(0.0, np.array([-3.0, 0.0, 0.0]), (0.0, 0.5), segments=WALL_AHEAD))
    near = a.step(Observation(0.05, np.array([0.6, 0.0, 0.0]), (0.0, 0.5), segments=WALL_AHEAD))
    assert far.alpha_omega == 0.0 and far.d_A == pytest.approx(4.05)
    assert near.alpha_omega == 1.0 and near.alpha_v == pytest.approx(ALPHA_V_MAX)


@pytest.mark.parametrize(
    ("stamps", "flag"),
    [
        ({"joystick_stamp": -1.0}, Flag.STALE_JOYSTICK),
        ({"scan_stamp": -1.0}, Flag.STALE_SCAN),
        ({"pose_stamp": -1.0}, Flag.STALE_POSE),
    ],
)
def test_stale_inputs_stop_within_the_braking_limit(stamps: dict[str, float], flag: Flag) -> None:
    a = Assistant(CFG, DirectPlanner(CHAIR), rng=0)
    moving = drive(a, (0.0, 1.0), 60)
    v0 = moving[-1].v
    assert v0 > 0.9
    outs = []
    for k in range(40):
        t = 3.0 + k * DT
        stale = dict.fromkeys(stamps, t - 1.0)
        outs.append(a.step(Observation(t, np.zeros(3), (0.0, 1.0), **stale)))
    assert all(o.stop_reason is flag for o in outs)
    vs = np.array([o.v for o in outs])
    assert (np.diff(vs) <= 1e-12).all()
    distance = float(np.sum(vs) * DT)
    assert distance <= v0**2 / (2 * CHAIR.a_brake) + v0 * DT + 1e-9
    assert vs[-1] == 0.0
    # Fresh inputs again: the chair moves again.
    back = drive(a, (0.0, 1.0), 10, t0=5.0)
    assert back[-1].v > 0 and back[-1].stop_reason is None


def test_invalid_inputs_never_reach_the_output() -> None:
    a = Assistant(CFG, DirectPlanner(CHAIR), rng=0)
    out = a.step(Observation(0.0, np.zeros(3), (math.nan, 0.5)))
    assert out.stop_reason is Flag.INVALID_JOYSTICK and out.v == 0.0
    out = a.step(Observation(0.05, np.array([np.nan, 0.0, 0.0]), (0.0, 0.5)))
    assert out.stop_reason is Flag.INVALID_POSE and out.v == 0.0
    pts = np.array([[np.nan, 1.0], [np.inf, 0.0], [2.0, 0.0]])
    out = a.step(Observation(0.1, np.zeros(3), (0.0, 0.5), points=pts))
    assert Flag.INVALID_POINTS in out.flags and out.d_A == pytest.approx(1.55)
    assert out.rejected["points"] == 2
    people = [Person(math.nan, 0.0), Person(3.0, 0.0, 0.0, math.nan, 0.0)]
    out = a.step(Observation(0.15, np.zeros(3), (0.0, 0.5), people=people))
    assert Flag.INVALID_PEOPLE in out.flags and math.isfinite(out.v)
    assert out.rejected["people"] == 2


def test_planner_failure_keeps_a_safe_path_then_brakes() -> None:
    rows = [[k * 0.3, 0.3 * k * 0.5, 0.0, 0.0, 0.5, 0.0] for k in range(20)]
    good = PlanResult(TimedPath.from_rows(np.array(rows)), PlanStatus.PARTIAL)
    a = Assistant(CFG, ScriptedPlanner(good), rng=0)
    near_wall = np.array([[3.0, -3.0, 3.0, 3.0]])
    first = a.step(Observation(0.0, np.zeros(3), (0.0, 0.5)))
    assert first.path is not None
    # The planner now fails, but the kept path is still clear: it is used.
    outs = drive(a, (0.0, 0.5), 8, t0=0.2)
    assert any(Flag.KEPT_LAST_PATH in o.flags for o in outs)
    assert all(o.path is not None for o in outs)
    # A wall appears across the path: the path is dropped and the assistance brakes (v_r = 0).
    blocked = drive(a, (0.0, 0.5), 6, t0=1.0, segments=near_wall)
    last = blocked[-1]
    assert Flag.NO_PLAN in last.flags and last.path is None
    assert (last.v_r, last.omega_r) == (0.0, 0.0)


def test_raising_planner_does_not_block_control() -> None:
    a = Assistant(CFG, RaisingPlanner(), rng=0)
    outs = drive(a, (0.0, 0.6), 20, segments=WALL_AHEAD)
    assert all(Flag.PLANNER_FAILED in o.flags or Flag.NO_PLAN in o.flags for o in outs)
    assert all(math.isfinite(o.v) for o in outs)
    assert a.rejected["planner_errors"] >= 1
    b = Assistant(CFG, NoPathPlanner(), rng=0)
    out = drive(b, (0.0, 0.6), 5)[-1]
    assert Flag.NO_PLAN in out.flags and (out.v_r, out.omega_r) == (0.0, 0.0)


nasty = st.floats(allow_nan=True, allow_infinity=True)


@settings(max_examples=200)
@given(
    st.lists(st.tuples(nasty, nasty), min_size=1, max_size=12),
    st.lists(st.tuples(nasty, nasty), max_size=30),
    st.tuples(st.floats(-50, 50), st.floats(-50, 50), st.floats(-10, 10)),
    st.sampled_from(["none", "uniform", "proposed", "confidence"]),
)
def test_fuzzed_steps_stay_within_limits(
    sticks: list[tuple[float, float]],
    points: list[tuple[float, float]],
    pose: tuple[float, float, float],
    policy: str,
) -> None:
    a = Assistant(CFG.with_policy(policy), DirectPlanner(CHAIR), rng=1)
    pts = np.array(points, dtype=float).reshape(-1, 2)
    prev = (0.0, 0.0)
    for k, stick in enumerate(sticks):
        out = a.step(Observation(k * DT, np.array(pose), stick, points=pts))
        assert math.isfinite(out.v) and math.isfinite(out.omega)
        assert CHAIR.v_min <= out.v <= CHAIR.v_max
        assert abs(out.omega) <= CHAIR.omega_max
        assert abs(out.v - prev[0]) <= max(CHAIR.a_max, CHAIR.a_brake) * DT + 1e-9
        assert abs(out.omega - prev[1]) <= max(CHAIR.alpha_max, CHAIR.alpha_brake) * DT + 1e-9
        assert 0.0 <= out.alpha_v <= 1.0 and 0.0 <= out.alpha_omega <= 1.0
        if not all(math.isfinite(x) for x in stick):
            assert Flag.INVALID_JOYSTICK in out.flags
        if prev == (0.0, 0.0) and out.stop_reason is not None:
            assert (out.v, out.omega) == (0.0, 0.0)
        prev = (out.v, out.omega)


def test_a_plan_made_elsewhere_is_tracked_as_its_own() -> None:
    """use_plan: an assistant that only runs the fast loop, fed with another's plans (a planner process),
    gives the same commands as the one that planned."""
    from wheelchair_assist.planning import make_planner

    planner_side = Assistant(CFG, make_planner("riskrrt", CFG), rng=3)
    control_side = Assistant(CFG, None, rng=99)
    walls = np.array([[-5.0, 1.2, 20.0, 1.2], [-5.0, -1.2, 20.0, -1.2]])
    pose = np.zeros(3)
    for k in range(60):
        obs = Observation(k * DT, pose.copy(), (0.2, 0.8), segments=walls, people=[Person(4.0, -0.5, math.pi)])
        if k % 4 == 0:
            planner_side.plan(obs)
            control_side.use_plan(planner_side.plan_state())
        a, b = planner_side.control(obs), control_side.control(obs)
        assert (a.v, a.omega, a.alpha_v, a.alpha_omega, a.confidence) == (
            b.v,
            b.omega,
            b.alpha_v,
            b.alpha_omega,
            b.confidence,
        )
        assert a.flags == b.flags and a.path is b.path
        pose = pose + DT * np.array([a.v * math.cos(pose[2]), a.v * math.sin(pose[2]), a.omega])
    assert planner_side.path is not None and a.v > 0.3


def test_the_same_rng_gives_the_same_plans_without_a_reset() -> None:
    from wheelchair_assist.planning import RiskRRT

    def run(seed: int) -> list[float]:
        a = Assistant(CFG, RiskRRT(CFG.planner, CFG.chair, CFG.social), rng=seed)
        return [o.omega for o in drive(a, (0.1, 0.8), 30, segments=WALL_AHEAD)]

    assert run(4) == run(4)
