"""The Assistant and DESIGN 11's safety rules, each with a test; fuzzing of the step's output."""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wheelchair_assist import Assistant, AssistantConfig, Flag, Group, Observation, Person
from wheelchair_assist.assistant import MAX_COORDINATE, MAX_PERSON_SPEED, STOP_FLAGS
from wheelchair_assist.config import POLICIES, ConfigError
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


def test_a_near_wall_raises_alpha_omega() -> None:
    # The euclidean d_A (every direction): a wall along the chair's way, 0.9 m to its side: d_A is 0.45 m
    # (below d_Amin) and the path ahead is clear of it (a path into the wall would not be tracked).
    cfg = dataclasses.replace(CFG, danger=dataclasses.replace(CFG.danger, mode="euclidean"))
    wall = np.array([[-5.0, 0.9, 20.0, 0.9]])
    a = Assistant(cfg, DirectPlanner(CHAIR), rng=0)
    far = a.step(Observation(0.0, np.array([0.0, -3.6, 0.0]), (0.0, 0.5), segments=wall))
    # A fresh assistant near the wall (moving the first one there would be a localisation jump).
    b = Assistant(cfg, DirectPlanner(CHAIR), rng=0)
    near = b.step(Observation(0.05, np.array([0.0, 0.0, 0.0]), (0.0, 0.5), segments=wall))
    assert far.alpha_omega == 0.0 and far.d_A == pytest.approx(4.05)
    assert near.path is not None
    assert near.alpha_omega == 1.0 and near.alpha_v == pytest.approx(ALPHA_V_MAX)


def test_the_user_path_d_A_assists_only_a_command_heading_into_danger() -> None:
    # user_path (the default): the same wall 0.9 m to the side does not count while the user drives along
    # it (nothing on the held command's arc within d_Amax); a command turning into it does (its arc meets
    # the wall 0.85 m on).
    wall = np.array([[-5.0, 0.9, 20.0, 0.9]])
    assert CFG.danger.mode == "user_path"
    along = Assistant(CFG, DirectPlanner(CHAIR), rng=0).step(
        Observation(0.0, np.array([0.0, 0.0, 0.0]), (0.0, 0.5), segments=wall)
    )
    into = Assistant(CFG, DirectPlanner(CHAIR), rng=0).step(
        Observation(0.0, np.array([0.0, 0.0, 0.0]), (-0.8, 0.5), segments=wall)
    )
    assert along.alpha_omega == 0.0 and along.d_A == pytest.approx(CFG.sharing.d_Amax)
    assert into.d_A == pytest.approx(0.85, abs=0.06)


class _NoPlan:
    """A planner that never has a plan."""

    def reset(self, seed: int | None = None) -> None:
        pass

    def plan(self, request: object) -> None:
        return None


def _closed_loop(a: Assistant, pose: np.ndarray, stick: tuple[float, float], steps: int, k0: int = 0) -> list:
    """Drive ``a`` against WALL_AHEAD, moving the pose by each command (exact arcs)."""
    outs = []
    for k in range(k0, k0 + steps):
        out = a.step(Observation(k * DT, pose.copy(), stick, segments=WALL_AHEAD))
        pose[:] = integrate_arc(pose, out.v, out.omega, DT)
        outs.append(out)
    return outs


def test_without_a_plan_the_user_steers_and_the_speed_is_guarded() -> None:
    # No plan: the assistance cannot steer, so the user steers, and the speed is at most the one from
    # which the chair stops `stop_margin` short of the first danger on the user's own path. (The aligning
    # manoeuvre, which turns a chair held for long, is off here: tests/test_fast_loop.py has it.)
    guard_only = dataclasses.replace(CFG, safety=dataclasses.replace(CFG.safety, align_after=None))
    a = Assistant(guard_only, _NoPlan(), rng=0)  # type: ignore[arg-type]
    pose = np.array([-1.0, 0.0, 0.0])
    outs = _closed_loop(a, pose, (0.0, 1.0), 120)
    # No plan: the planner answered nothing, or (near the wall, nothing free within the goal sector's
    # cap) there was no goal to plan to.
    assert all(Flag.NO_PLAN in o.flags and {Flag.PLANNER_FAILED, Flag.NO_GOAL} & o.flags for o in outs)
    assert all(o.alpha_omega == 0.0 for o in outs)
    gap = 1.5 - pose[0] - CHAIR.footprint.bounding_radius
    # Short of it by the stop margin (and the clearance it keeps from what it passes).
    assert (
        outs[-1].v == 0.0
        and 0.5 * CFG.safety.stop_margin <= gap <= CFG.safety.stop_margin + CFG.safety.clearance + 0.02
    )
    assert max(o.v for o in outs) > 0.8  # far from the wall the user had the speed
    # Stopped at the wall, the user turns away: the turn is the user's, and the speed comes back.
    turn = _closed_loop(a, pose, (-0.7, 0.7), 60, k0=120)
    assert turn[0].omega > 0.0 and turn[-1].v > 0.2 and abs(pose[2]) > 0.5
    assert 1.5 - pose[0] >= CHAIR.footprint.bounding_radius  # never touched
    # Far from danger nothing is taken.
    b = Assistant(CFG, _NoPlan(), rng=0)  # type: ignore[arg-type]
    far = [b.step(Observation(k * DT, np.array([-3.0, 0.0, 0.0]), (0.0, 0.8), segments=WALL_AHEAD))
           for k in range(60)]  # fmt: skip
    assert far[-1].alpha_omega == 0.0 and far[-1].alpha_v == 0.0
    assert far[-1].v == pytest.approx(far[-1].v_op) and far[-1].v > 0.7


def test_without_a_plan_the_guard_lets_the_chair_leave_danger_it_touches() -> None:
    # Someone stands 0.69 m ahead, facing the chair: its footprint touches their body. Without a plan the
    # guard holds it from going deeper, but lets it back away (it used to hold every command: the first
    # pose of any path already touched).
    person = [Person(0.69, 0.0, math.pi)]

    def run(stick: tuple[float, float]) -> tuple[list, np.ndarray]:
        a = Assistant(CFG, _NoPlan(), rng=0)  # type: ignore[arg-type]
        pose = np.zeros(3)
        outs = []
        for k in range(30):
            out = a.step(Observation(k * DT, pose.copy(), stick, people=person))
            pose[:] = integrate_arc(pose, out.v, out.omega, DT)
            outs.append(out)
        return outs, pose

    ahead, pose_ahead = run((0.0, 0.6))
    assert all(o.v == 0.0 and o.d_A == 0.0 for o in ahead) and pose_ahead[0] == 0.0
    back, pose_back = run((0.0, -0.8))
    assert back[-1].v < -0.1 and pose_back[0] < -0.2  # away from the person


def test_d_A_and_the_guard_take_people_where_they_will_be() -> None:
    # A person walks across the chair's path at 1.2 m/s from its right. Where they are now their space
    # (d_A) and their body (the guard) are off the path; within the chair's stopping horizon (0.72 s) they
    # reach it.
    now_only = dataclasses.replace(CFG, danger=dataclasses.replace(CFG.danger, prediction_horizon=0.0))

    def first(cfg: AssistantConfig, people: list[Person]) -> object:
        return Assistant(cfg, _NoPlan(), rng=0).step(Observation(0.0, np.zeros(3), (0.0, 0.8), people=people))  # type: ignore[arg-type]

    assert Assistant(CFG).prediction_horizon == pytest.approx(1.0 / 1.5 + 0.05)
    far = [Person(1.0, -1.9, math.pi / 2, 0.0, 1.2)]  # 1.9 m to the side, 1 m ahead
    assert first(CFG, far).d_A < first(now_only, far).d_A - 0.5  # type: ignore[attr-defined]  # 0.13 m, 0.72 m
    # Without a plan the guard stops short of where the walker's body will be, not only of where it is.
    # The walker's future body leaves 0.109 m of free arc, 0.009 m beyond the stop margin: room to stop
    # from 0.106 m/s (one period at that speed, then braking at 1.5 m/s^2), of the 0.79 m/s asked.
    near = [Person(0.8, -1.1, math.pi / 2, 0.0, 1.2)]
    assert first(now_only, near).alpha_v == 0.0  # type: ignore[attr-defined]
    guarded = first(CFG, near)
    assert (1.0 - guarded.alpha_v) * guarded.v_op == pytest.approx(0.106, abs=0.01)  # type: ignore[attr-defined]
    # Someone standing is where they are: the prediction changes nothing.
    standing = [Person(1.0, -1.9, math.pi / 2)]
    assert first(CFG, standing).d_A == pytest.approx(first(now_only, standing).d_A)  # type: ignore[attr-defined]


def test_a_blind_laser_stops_the_chair_until_it_sees_again() -> None:
    a = Assistant(CFG, DirectPlanner(CHAIR), rng=0)
    wall = np.column_stack([np.full(41, 1.5), np.linspace(-1.0, 1.0, 41)])  # 41 returns 1.5 m ahead

    def step(k: int, points: np.ndarray) -> object:
        return a.step(Observation(k * DT, np.zeros(3), (0.0, 0.6), points=points, scan_stamp=k * DT))

    outs = [step(k, wall) for k in range(20)]
    assert outs[-1].v > 0.2 and outs[-1].stop_reason is None
    blind = [step(k, np.zeros((0, 2))) for k in range(20, 40)]
    assert all(o.stop_reason is Flag.SCAN_BLIND for o in blind)  # type: ignore[attr-defined]
    assert blind[-1].v == 0.0 and a.rejected["blind_scans"] == 20  # type: ignore[attr-defined]
    back = [step(k, wall) for k in range(40, 45)]
    assert back[0].stop_reason is None and back[-1].v > 0.0  # type: ignore[attr-defined]
    # Blind again; letting go of the stick acknowledges it (a false alarm must not hold the chair for
    # good), but does not restore trust in a laser that still sees nothing: the chair crawls, and its
    # danger is judged on the last scan that had returns, until a scan with returns arrives.
    assert step(45, np.zeros((0, 2))).stop_reason is Flag.SCAN_BLIND  # type: ignore[attr-defined]
    rest = a.step(Observation(46 * DT, np.zeros(3), (0.0, 0.0), points=np.zeros((0, 2)), scan_stamp=46 * DT))
    assert rest.stop_reason is Flag.JOYSTICK_AT_REST and Flag.SCAN_BLIND not in rest.flags
    again = [step(k, np.zeros((0, 2))) for k in range(47, 60)]
    assert all(o.stop_reason is None and Flag.BLIND_CRAWL in o.flags for o in again)  # type: ignore[attr-defined]
    crawl = CFG.safety.blind_crawl_speed
    assert 0.0 < again[-1].v <= crawl  # type: ignore[attr-defined]
    assert again[-1].d_A == pytest.approx(1.5 - CHAIR.footprint.radius)  # type: ignore[attr-defined]
    seen = [step(k, wall) for k in range(60, 80)]
    assert Flag.BLIND_CRAWL not in seen[0].flags and seen[-1].v > 0.2  # type: ignore[attr-defined]
    # Nothing near before: an empty scan is an open space, not a blind laser.
    b = Assistant(CFG, DirectPlanner(CHAIR), rng=0)
    far = wall + np.array([4.0, 0.0])
    for k in range(10):
        b.step(Observation(k * DT, np.zeros(3), (0.0, 0.6), points=far, scan_stamp=k * DT))
    o = b.step(Observation(10 * DT, np.zeros(3), (0.0, 0.6), points=np.zeros((0, 2)), scan_stamp=10 * DT))
    assert o.stop_reason is None and Flag.SCAN_BLIND not in o.flags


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
    outs = drive(a, (0.0, 0.6), 20, segments=WALL_AHEAD + np.array([2.5, 0.0, 2.5, 0.0]))
    assert all(Flag.PLANNER_FAILED in o.flags or Flag.NO_PLAN in o.flags for o in outs)
    assert all(math.isfinite(o.v) for o in outs)
    assert a.rejected["planner_errors"] >= 1
    b = Assistant(CFG, NoPathPlanner(), rng=0)
    out = drive(b, (0.0, 0.6), 5)[-1]
    assert Flag.NO_PLAN in out.flags and (out.v_r, out.omega_r) == (0.0, 0.0)


nasty = st.floats(allow_nan=True, allow_infinity=True)
#: Examples of the fuzz tests (CI: 120; a longer run: WHEELCHAIR_ASSIST_FUZZ_EXAMPLES=3000).
FUZZ_EXAMPLES = int(os.environ.get("WHEELCHAIR_ASSIST_FUZZ_EXAMPLES", "120"))
coordinate = st.one_of(st.floats(-30, 30), nasty)


@st.composite
def configs(draw: st.DrawFn) -> AssistantConfig:
    """Any valid configuration: limits, dead zone, timeouts, rates, danger mode, policy (the baselines
    too)."""
    chair = dataclasses.replace(
        CHAIR,
        v_max=draw(st.floats(0.1, 3.0)),
        v_min=draw(st.floats(-1.0, 0.0)),
        omega_max=draw(st.floats(0.1, 3.0)),
        a_max=draw(st.floats(0.05, 5.0)),
        a_brake=draw(st.floats(0.05, 5.0)),
        alpha_max=draw(st.floats(0.05, 5.0)),
        alpha_brake=draw(st.floats(0.05, 5.0)),
        footprint_radius=draw(st.floats(0.1, 1.0)),
    )
    rate = draw(st.sampled_from([10.0, 20.0, 50.0]))
    return dataclasses.replace(
        CFG,
        chair=chair,
        joystick=dataclasses.replace(CFG.joystick, dead_zone=draw(st.floats(0.0, 0.9))),
        danger=dataclasses.replace(CFG.danger, mode=draw(st.sampled_from(["euclidean", "forward", "user_path"]))),
        sharing=dataclasses.replace(CFG.sharing, policy=draw(st.sampled_from(POLICIES))),
        safety=dataclasses.replace(
            CFG.safety, joystick_timeout=draw(st.floats(0.05, 2.0)), max_people=draw(st.integers(1, 300))
        ),
        control_rate_hz=rate,
        planner_rate_hz=draw(st.sampled_from([1.0, 5.0, rate])),
    )


people_lists = st.lists(
    st.builds(
        Person, coordinate, coordinate, nasty, st.one_of(st.floats(-3, 3), nasty), st.one_of(st.floats(-3, 3), nasty)
    ),
    max_size=8,
).map(lambda ps: ps + ps[:2])  # duplicates too


@st.composite
def observations(draw: st.DrawFn, k: int, t: float) -> Observation:
    """One step's inputs: the stick, the pose, the clock and stamps, a scan, people and groups, each of
    which may be invalid (NaN, inf, negative, out of range, the wrong shape)."""
    stick = draw(
        st.one_of(
            st.tuples(st.floats(-1.5, 1.5), st.floats(-1.5, 1.5)),
            st.tuples(nasty, nasty),
            st.just((0.0, 0.0)),
            st.just((0.0, 0.0, 0.0)),
        )
    )
    pose = draw(
        st.one_of(
            st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-4, 4)).map(np.array),
            st.tuples(nasty, nasty, nasty).map(np.array),
            st.just(np.zeros(2)),
        )
    )
    n_beams = draw(st.sampled_from([0, 1, 30, 5000]))
    ranges = np.full(n_beams, draw(st.one_of(st.floats(-1.0, 8.0), nasty)))
    ranges[:: max(1, n_beams // 7)] = draw(st.one_of(st.floats(-1.0, 8.0), nasty))
    angles = np.linspace(-2.0, 2.0, n_beams)
    points = np.stack([ranges * np.cos(angles), ranges * np.sin(angles)], axis=1) if n_beams else np.zeros((0, 2))
    people = draw(people_lists)
    groups = [
        Group((i, i + 1), (2.0, 0.0), draw(st.one_of(st.floats(-1.0, 2.0), nasty)))
        for i in range(0, len(people) - 1, 3)
    ]
    clock = draw(st.sampled_from(["ok", "ok", "ok", "nan", "back"]))
    time = t if clock == "ok" else (math.nan if clock == "nan" else t - 1.0)
    stamp = draw(st.one_of(st.none(), st.floats(-2.0, 2.0).map(lambda d: t + d), nasty))
    return Observation(
        time,
        pose,
        stick,
        points=points,
        people=people,
        groups=groups,
        scan_stamp=stamp,
        velocity=draw(st.one_of(st.none(), st.tuples(nasty, nasty))),
    )


def _bad_people(people: list[Person]) -> int:
    bad = 0
    for p in people:
        values = (p.x, p.y, p.theta, p.vx, p.vy)
        in_range = max(abs(p.x), abs(p.y)) <= MAX_COORDINATE and math.hypot(p.vx, p.vy) <= MAX_PERSON_SPEED
        bad += not (all(math.isfinite(v) for v in values) and in_range)
    return bad


@settings(max_examples=FUZZ_EXAMPLES)
@given(configs(), st.data())
def test_fuzzed_steps_stay_within_limits(cfg: AssistantConfig, data: st.DataObject) -> None:
    """Whatever the inputs and the (valid) configuration: a finite command within the velocity and
    acceleration limits, zero from rest whenever a stop rule holds (stick at rest included), and every
    rejected input counted and flagged."""
    chair = cfg.chair
    a = Assistant(cfg, DirectPlanner(chair), rng=1)
    nominal = 1.0 / cfg.control_rate_hz
    prev = (0.0, 0.0)
    last_t: float | None = None
    before: dict[str, int] = {}
    for k in range(data.draw(st.integers(1, 8))):
        o = data.draw(observations(k, k * nominal))
        out = a.step(o)
        # The period the limits apply over: the clock's step, or the nominal one when it is unusable.
        t = o.t if math.isfinite(o.t) else (last_t + nominal if last_t is not None else 0.0)
        dt = t - last_t if last_t is not None and t > last_t else nominal
        last_t = t
        assert math.isfinite(out.v) and math.isfinite(out.omega)
        assert chair.v_min <= out.v <= chair.v_max
        assert abs(out.omega) <= chair.omega_max
        assert abs(out.v - prev[0]) <= max(chair.a_max, chair.a_brake) * dt + 1e-9
        assert abs(out.omega - prev[1]) <= max(chair.alpha_max, chair.alpha_brake) * dt + 1e-9
        assert 0.0 <= out.alpha_v <= 1.0 and 0.0 <= out.alpha_omega <= 1.0
        if prev == (0.0, 0.0) and out.stop_reason is not None:
            assert (out.v, out.omega) == (0.0, 0.0)
        if out.stop_reason is not None:
            assert out.stop_reason in STOP_FLAGS and out.stop_reason in out.flags
        # Every rejected input is reported: the flag, and the count grown by the number rejected.
        got = {
            key: out.rejected.get(key, 0) - before.get(key, 0)
            for key in ("joystick", "pose", "points", "people", "time")
        }
        stick = o.joystick
        if len(stick) != 2 or not all(math.isfinite(x) for x in stick):
            assert Flag.INVALID_JOYSTICK in out.flags and got["joystick"] == 1
        if np.size(o.pose) != 3 or not np.isfinite(o.pose).all():
            assert out.stop_reason is Flag.INVALID_TIME or Flag.INVALID_POSE in out.flags
            assert got["pose"] == 1 or out.stop_reason is Flag.INVALID_TIME
        if not math.isfinite(o.t):
            assert out.stop_reason is Flag.INVALID_TIME and got["time"] == 1
        assert o.points is not None
        with np.errstate(invalid="ignore"):
            bad_points = int(np.count_nonzero(~(np.abs(o.points) <= MAX_COORDINATE).all(axis=1)))
        assert got["points"] == bad_points and (Flag.INVALID_POINTS in out.flags) == (bad_points > 0)
        bad = _bad_people(list(o.people))
        assert got["people"] == bad and (bad == 0 or Flag.INVALID_PEOPLE in out.flags)
        before = dict(out.rejected)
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


@settings(max_examples=max(15, FUZZ_EXAMPLES // 8))
@given(st.integers(0, 2**32 - 1), st.sampled_from([0, 50, 3000]), st.sampled_from([1, 20000]))
def test_fuzzed_crowds_and_huge_scans_with_riskrrt(seed: int, n_people: int, n_points: int) -> None:
    """Thousands of people (duplicates, NaN velocities) and huge scans with the real planner: the command
    stays finite and within the limits, the crowd is cut to the nearest ``max_people``."""
    from wheelchair_assist.planning import make_planner

    rng = np.random.default_rng(seed)
    xy = rng.uniform(-15, 15, (n_people, 2))
    vel = rng.normal(0.0, 1.0, (n_people, 2))
    vel[::7] = np.nan
    people = [Person(float(x), float(y), 0.0, float(vx), float(vy)) for (x, y), (vx, vy) in zip(xy, vel, strict=True)]
    people += people[:10]
    points = rng.uniform(-8, 8, (n_points, 2))
    points[::11] = np.inf
    a = Assistant(CFG, make_planner("riskrrt", CFG), rng=seed)
    prev = 0.0
    for k in range(6):
        out = a.step(Observation(k * DT, np.zeros(3), (0.3, 0.9), points=points, people=people))
        assert math.isfinite(out.v) and math.isfinite(out.omega)
        assert CHAIR.v_min <= out.v <= CHAIR.v_max and abs(out.omega) <= CHAIR.omega_max
        assert abs(out.v - prev) <= max(CHAIR.a_max, CHAIR.a_brake) * DT + 1e-9
        prev = out.v
        assert len(a.scene.social.people) == min(len(people), CFG.safety.max_people)
        if len(people) > CFG.safety.max_people:
            assert Flag.PEOPLE_LIMITED in out.flags


def test_use_plan_from_another_thread_never_mixes_two_plans() -> None:
    """The thread tear of the ROS node: a planner thread hands plans (use_plan) while control() runs.
    Every output's path and goal must come from one and the same plan, and the plan's own flags with it."""
    import sys
    import threading

    from wheelchair_assist.assistant import PlanState
    from wheelchair_assist.intention import IntentionEstimate

    n_plans = 400
    states = []
    for i in range(n_plans):
        t = np.linspace(0.0, 5.0, 6)
        path = TimedPath(t, 0.3 * t, np.full(6, 0.01 * i), np.zeros(6), np.full(6, 0.3), np.zeros(6))
        goal = np.array([float(i), 0.0, 0.0])
        # Plans alternate between two sets of flags, so that flags from the wrong plan would show too.
        flags = frozenset({Flag.KEPT_LAST_PATH}) if i % 2 else frozenset({Flag.NO_GOAL})
        states.append(PlanState(path, IntentionEstimate(goal, 0.5 + 0.001 * i), flags, 0.0))
    index_of_path = {id(s.path): i for i, s in enumerate(states)}
    a = Assistant(CFG, None, rng=0)
    a.use_plan(states[0])
    stop = threading.Event()

    def planner_thread() -> None:
        k = 0
        while not stop.is_set():  # as fast as it can: the worst case for a torn read
            k += 1
            a.use_plan(states[k % n_plans])

    switch = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    worker = threading.Thread(target=planner_thread)
    try:
        worker.start()
        outs = [a.control(Observation(0.5, np.zeros(3), (0.0, 0.8))) for _ in range(3000)]
    finally:
        stop.set()
        worker.join()
        sys.setswitchinterval(switch)
    seen = set()
    for out in outs:
        assert out.path is not None and out.goal is not None
        i = index_of_path[id(out.path)]
        seen.add(i)
        assert out.goal[0] == float(i) and out.confidence == 0.5 + 0.001 * i
        assert (Flag.KEPT_LAST_PATH in out.flags) == bool(i % 2) and (Flag.NO_GOAL in out.flags) == (not i % 2)
    assert len(seen) > 10  # the outputs did follow the new plans


def test_a_new_config_reaches_every_part_of_the_assistant() -> None:
    a = Assistant(CFG, DirectPlanner(CHAIR), rng=0)
    wide = dataclasses.replace(
        CFG,
        intention=dataclasses.replace(CFG.intention, sector_cap=math.pi / 2),
        tracking=dataclasses.replace(CFG.tracking, k_y=9.0),
        safety=dataclasses.replace(CFG.safety, align_after=None),
    )
    a.config = wide
    assert a.intention.cfg.sector_cap == math.pi / 2 and a.tracker.cfg.k_y == 9.0
    assert a._fast.align.after is None and a.policy.name == "proposed"
    learned = dataclasses.replace(CFG, intention=dataclasses.replace(CFG.intention, prior="learned"))
    with pytest.raises(ConfigError, match="learned"):
        a.config = learned


def test_the_social_scene_is_kept_while_the_people_are_the_same() -> None:
    """People arrive at the scan's rate, the control loop runs faster: while the checked people and
    groups are equal the last social scene (with its contours) is kept; a person who moved gives a new one."""
    a = Assistant(AssistantConfig(), DirectPlanner(AssistantConfig().chair), rng=0)
    people = [Person(2.0, 0.5, 0.0), Person(3.0, -0.5, 1.0)]
    obs = Observation(0.0, np.zeros(3), (0.0, 0.5), points=np.zeros((0, 2)), people=people)
    first = a.check(obs).scene.social
    again = a.check(dataclasses.replace(obs, t=0.02, people=list(people))).scene.social
    assert again is first
    moved = a.check(dataclasses.replace(obs, t=0.04, people=[Person(2.0, 0.6, 0.0), people[1]])).scene.social
    assert moved is not first and moved.people[0].y == 0.6
