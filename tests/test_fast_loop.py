"""Safety never depends on the planner keeping up (DESIGN 11, issue 19): plans made for an old scene, a
planner that answers late or never. The planner here is the direct one, which ignores people: whatever
keeps the chair off them is the fast loop's."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable

import numpy as np
import pytest

from wheelchair_assist import Assistant, AssistantConfig, Flag, Observation, Person
from wheelchair_assist.assistant import AssistOutput, PlanState
from wheelchair_assist.geometry import TimedPath, integrate_arc, rollout
from wheelchair_assist.geometry import wrap_angle as wrap
from wheelchair_assist.planning import DirectPlanner, PlanRequest, PlanResult, PlanStatus

CFG = AssistantConfig()
DT = 1.0 / CFG.control_rate_hz
BODY = 0.25  # a person's body in the simulator (m)
CORRIDOR = np.array([[-5.0, 1.6, 30.0, 1.6], [-5.0, -1.6, 30.0, -1.6]])


class OldScenePlanner:
    """Answers every request with the plan it made ``latency`` s before: planned on a scene that old."""

    def __init__(self, latency: float) -> None:
        self.inner = DirectPlanner(CFG.chair)
        self.latency = latency
        self.made: list[tuple[float, PlanResult]] = []

    def reset(self, seed: object = None) -> None:
        self.made = []

    def plan(self, request: PlanRequest) -> PlanResult:
        self.made.append((request.t, self.inner.plan(request)))
        old = [res for t, res in self.made if t <= request.t - self.latency + 1e-9]
        return old[-1] if old else PlanResult(None, PlanStatus.NO_PATH)


def stepping_in(t: float) -> list[Person]:
    """Someone walks from the chair's right into its way (1 m/s) and stands there from t = 2.6 s."""
    y = min(0.0, -2.6 + 1.0 * t)
    return [Person(2.6, y, math.pi / 2, 0.0, 1.0 if y < 0.0 else 0.0, id=1)]


def drive(
    control: Callable[[Observation], AssistOutput], people: Callable[[float], list[Person]], steps: int
) -> tuple[list[AssistOutput], list[tuple[float, float]]]:
    """A closed loop: the chair holds each command for one period. Returns the outputs and, per step, the
    gap (m) from the footprint to the nearest person's body and the chair's speed toward that person."""
    pose = np.zeros(3)
    outs, contacts = [], []
    for k in range(steps):
        t = k * DT
        here = people(t)
        out = control(Observation(t, pose.copy(), (0.0, 0.9), segments=CORRIDOR, people=here))
        outs.append(out)
        pose = integrate_arc(pose, out.v, out.omega, DT)
        for p in here:
            d = np.array([p.x - pose[0], p.y - pose[1]])
            dist = float(np.hypot(*d))
            toward = out.v * (math.cos(pose[2]) * d[0] + math.sin(pose[2]) * d[1]) / max(dist, 1e-9)
            contacts.append((dist - CFG.chair.footprint.radius - BODY, toward))
    return outs, contacts


def caused(contacts: list[tuple[float, float]]) -> int:
    """Steps in contact with a person while moving toward them faster than 0.05 m/s (DESIGN 12)."""
    return sum(1 for gap, toward in contacts if gap <= 0.0 and toward > 0.05)


def test_a_plan_made_for_an_old_scene_is_not_tracked_into_a_person() -> None:
    # Every plan is 1 s old: made before the person stepped in, it drives straight through them.
    a = Assistant(CFG, OldScenePlanner(latency=1.0), rng=0)  # type: ignore[arg-type]
    outs, contacts = drive(a.step, stepping_in, 160)
    assert caused(contacts) == 0
    assert min(gap for gap, _ in contacts) > 0.0  # not even touched: the guard stopped short
    tracked_then_dropped = [o for o in outs if Flag.PATH_UNSAFE in o.flags]
    assert tracked_then_dropped and all(o.path is None for o in tracked_then_dropped)
    assert any(o.path is not None for o in outs[:40])  # before the person came, the old plans were tracked
    # The user went on once the way was clear of where the person will be: the chair is not frozen far back.
    assert max(o.v for o in outs) > 0.5


def test_a_planner_that_falls_behind_hands_over_to_the_guard() -> None:
    # The plans reach the control loop late: the planner (another assistant, as in the ROS node's planner
    # process) planned once at t = 0 and then fell silent. Its path goes straight through where the person
    # will stand.
    planner = Assistant(CFG, DirectPlanner(CFG.chair), rng=0)
    planner.plan(Observation(0.0, np.zeros(3), (0.0, 0.9), segments=CORRIDOR, people=stepping_in(0.0)))
    a = Assistant(CFG, None, rng=0)
    a.use_plan(planner.plan_state())
    outs, contacts = drive(a.control, stepping_in, 160)
    ages = np.array([o.plan_age for o in outs])
    assert ages == pytest.approx(np.arange(160) * DT)  # the plan's age is reported every step
    end = planner.plan_state().path.end_time + CFG.safety.path_timeout  # type: ignore[union-attr]
    stale = [o for o, age in zip(outs, ages, strict=True) if age > CFG.safety.plan_max_age]
    assert stale and all(o.path is None for o in stale)
    assert all(Flag.PLAN_STALE in o.flags for o in stale if o.t <= end)  # then it expired
    assert all(o.path is not None for o, age in zip(outs, ages, strict=True) if age < 0.5)
    assert caused(contacts) == 0 and min(gap for gap, _ in contacts) > 0.0


def test_without_the_fast_loop_checks_the_old_plan_drives_into_the_person() -> None:
    # The same scene with the checks disabled (a plan's age not limited, the path not checked, no speed
    # guard): the person is hit, so the two tests above are not passing by luck.
    lax = dataclasses.replace(CFG, safety=dataclasses.replace(CFG.safety, plan_max_age=1e9))
    a = Assistant(lax, OldScenePlanner(latency=1.0), rng=0)  # type: ignore[arg-type]
    a._path_clear = lambda *args: True  # type: ignore[method-assign]
    a._guarded_share = lambda *args: (0.0, math.inf)  # type: ignore[method-assign]
    _, contacts = drive(a.step, stepping_in, 160)
    assert caused(contacts) > 0


def test_plan_age_before_any_plan_is_infinite() -> None:
    a = Assistant(CFG, None, rng=0)
    out = a.control(Observation(0.0, np.zeros(3), (0.0, 0.5)))
    assert out.plan_age == math.inf and PlanState(None, a.intention.last, frozenset()).stamp == -math.inf


DOOR = np.array([[0.0, 0.55, 0.0, 4.0], [0.0, -0.55, 0.0, -4.0]])  # a wall at x = 0 with a 1.1 m door


def _push(a: Assistant, pose: np.ndarray, segments: np.ndarray, steps: int) -> tuple[list[AssistOutput], float]:
    """The user pushes the stick straight forward, whatever the chair meets; the closest the footprint
    came to the walls (m)."""
    outs, closest = [], math.inf
    for k in range(steps):
        out = a.step(Observation(k * DT, pose.copy(), (0.0, 0.6), segments=segments))
        pose[:] = integrate_arc(pose, out.v, out.omega, DT)
        closest = min(closest, float(CFG.chair.footprint.clearance_segments(pose, segments)[0]))
        outs.append(out)
    return outs, closest


class _NoPlan:
    def reset(self, seed: object = None) -> None:
        return None

    def plan(self, request: object) -> None:
        return None


def test_a_chair_held_at_a_door_frame_is_turned_toward_the_door_not_frozen() -> None:
    # 0.3 m before a 1.1 m door and 0.2 m off its axis, heading 11 degrees left: straight on, the
    # footprint meets the lower frame. Without a plan the guard holds the chair; it used to hold it for
    # good (doorway, 5 of 10 trials timed out standing).
    start = np.array([-0.29, -0.2, 0.19])
    never = dataclasses.replace(CFG, safety=dataclasses.replace(CFG.safety, align_after=None))
    held, _ = _push(Assistant(never, _NoPlan(), rng=0), start.copy(), DOOR, 120)  # type: ignore[arg-type]
    assert max(o.v for o in held[10:]) == 0.0  # the old rule: frozen at the frame
    pose = start.copy()
    outs, closest = _push(Assistant(CFG, _NoPlan(), rng=0), pose, DOOR, 200)  # type: ignore[arg-type]
    aligning = [k for k, o in enumerate(outs) if Flag.ALIGNING in o.flags]
    assert aligning and aligning[0] * DT >= CFG.safety.align_after  # only after a hold of align_after
    assert all(outs[k].v >= 0.0 and outs[k].alpha_omega == 1.0 for k in aligning)
    assert pose[0] > 0.6 and closest > 0.0  # through the door (in two manoeuvres), the frame never touched


def test_a_dead_end_turns_the_chair_round() -> None:
    # The end of a 1.2 m corridor: walls ahead and on both sides, the way out behind.
    end = np.array([[1.0, -0.6, 1.0, 0.6], [-6.0, 0.6, 1.0, 0.6], [-6.0, -0.6, 1.0, -0.6]])
    pose = np.array([0.4, 0.0, 0.0])
    outs, closest = _push(Assistant(CFG, _NoPlan(), rng=0), pose, end, 200)  # type: ignore[arg-type]
    assert any(Flag.ALIGNING in o.flags for o in outs)
    assert abs(wrap(pose[2])) > 2.5 and pose[0] < 0.0 and closest > 0.0  # turned round, driving out


def crossing_slowly(t: float) -> list[Person]:
    """Someone crosses the corridor 2 m ahead of the chair's start, right to left at 0.5 m/s."""
    return [Person(2.0, -1.5 + 0.5 * t, math.pi / 2, 0.0, 0.5, id=1)]


def _end_pose(outs: list[AssistOutput]) -> np.ndarray:
    pose = np.zeros(3)
    for o in outs:
        pose = integrate_arc(pose, o.v, o.omega, DT)
    return pose


def test_a_chair_held_by_someone_walking_across_waits_and_is_not_turned_away() -> None:
    # Only the walker holds the chair, and they move on: turning to a free heading pointed the chair at
    # the wall, and the user's push then pinned it there (shipped corridor_two_way: 3 of 4 timeouts).
    # The chair waits, then drives on along the corridor, touching no one.
    a = Assistant(CFG, _NoPlan(), rng=0)  # type: ignore[arg-type]
    outs, contacts = drive(a.step, crossing_slowly, 240)
    held = [k for k, o in enumerate(outs) if o.v < 0.05 and k > 5]
    assert len(held) * DT > CFG.safety.align_after  # held long enough for a manoeuvre
    assert not any(Flag.ALIGNING in o.flags for o in outs)
    assert min(gap for gap, _ in contacts) > 0.0
    pose = _end_pose(outs)
    assert pose[0] > 7.0 and abs(pose[1]) < 0.05 and abs(wrap(pose[2])) < 0.05  # on along the corridor
    # The rule before: the hold counted as a door frame's, the chair turned away and stayed at the wall.
    old = Assistant(CFG, _NoPlan(), rng=0)  # type: ignore[arg-type]
    old._held_by_walkers = lambda *args: False  # type: ignore[method-assign]
    outs, _ = drive(old.step, crossing_slowly, 240)
    assert any(Flag.ALIGNING in o.flags for o in outs) and _end_pose(outs)[0] < 3.0


def test_the_guard_lets_the_chair_out_of_a_walkers_sweep_but_not_toward_the_walker() -> None:
    # crowd-s1-007: the chair stood inside the sweep of a walker passing 0.72 m from its centre, nearly
    # head-on. Out of the sweep sideways is leaving it (the guard's escape), but that way lay the walker's
    # body: the guard let the chair go at 0.25 m/s and it ran into them (caused). The body where it is
    # now is its own obstacle, so that command is held; straight away from the walker is not.
    a = Assistant(CFG, _NoPlan(), rng=0)  # type: ignore[arg-type]
    walker = Person(-0.45, -0.56, math.atan2(-0.27, 0.93), 0.93, -0.27, id=1)
    pose = np.array([0.0, 0.0, 2.8])
    scene = a._checked(Observation(0.0, pose, (0.0, 0.9), people=[walker]), None).scene
    guarded = a._guarded_people(scene)
    assert guarded.capsules.shape[0] == 2  # the sweep and the body now
    assert a._guarded_share(pose, 0.5, 0.0, scene, guarded)[1] < 0.05
    sweep_only = guarded._replace(capsules=guarded.capsules[:1], walkers=np.zeros((0, 5)))
    assert a._guarded_share(pose, 0.5, 0.0, scene, sweep_only)[1] > 0.25  # the escape alone let it go
    away = np.array([0.0, 0.0, math.atan2(0.56, 0.45)])
    assert a._guarded_share(away, 0.5, 0.0, scene, guarded)[1] > 0.25  # leaving the walker is free


def test_a_walker_coming_toward_the_chair_finds_it_stopped() -> None:
    # crowd-s1-019: a walker at 1.5 m/s, nearly head-on, to pass 0.7 m from the chair's centre; the
    # user pushes on, turning toward the walker's side. The chair stood in the walker's sweep and the
    # guard's escape let it out forward; the walker's body ahead was judged where it stood, 0.3-0.6 m
    # of free arc, and the chair sped up from 0.2 to 0.46 m/s into them (a caused contact). Judged
    # against where the walker will be while the chair stops, it is stopped when they meet.
    def first_contact(walkers_judged: bool) -> tuple[float, float]:
        a = Assistant(CFG, _NoPlan(), rng=0)  # type: ignore[arg-type]
        if not walkers_judged:
            plain = a._guarded_people
            a._guarded_people = lambda scene: plain(scene)._replace(walkers=np.zeros((0, 5)))  # type: ignore[method-assign]
        pose, start, u = np.array([0.0, 0.0, 0.34]), np.array([1.32, -0.26]), np.array([-1.43, -0.46])
        a._fast.last_command = (0.27, 0.70)  # the chair was braking, turning left
        for k in range(40):
            t = k * DT
            w = start + u * t
            walker = Person(w[0], w[1], math.atan2(u[1], u[0]), u[0], u[1], id=1)
            out = a.step(Observation(t, pose.copy(), (0.47, 0.72), people=[walker]))
            pose = integrate_arc(pose, out.v, out.omega, DT)
            d = start + u * (t + DT) - pose[:2]
            if float(np.hypot(*d)) <= CFG.chair.footprint.radius + BODY:
                toward = out.v * (math.cos(pose[2]) * d[0] + math.sin(pose[2]) * d[1]) / float(np.hypot(*d))
                return out.v, toward
        raise AssertionError("the walker passed without touching the chair")

    v, toward = first_contact(walkers_judged=True)
    assert v < 0.01 and toward < 0.01  # stopped: the walker walked into it (suffered, DESIGN 12)
    v_before, _ = first_contact(walkers_judged=False)
    assert v_before > 0.2  # the walker's body judged where it stood: the chair drove on into them


class _KeptPath:
    """A planner that always answers the same path: 0.35 m/s toward a wall, then a tight left turn 8 cm
    short of it (a plan that is clear, at its own pace)."""

    def __init__(self) -> None:
        v = [0.35] * 10 + [0.2] * 8 + [0.3] * 8
        w = [0.0] * 10 + [1.2] * 8 + [0.0] * 8
        poses = rollout(np.zeros(3), v, w, 0.3)
        rows = np.column_stack([0.3 * np.arange(len(poses)), poses, np.append(v, 0.3), np.append(w, 0.0)])
        self.path = TimedPath.from_rows(rows)

    def reset(self, seed: object = None) -> None:
        return None

    def plan(self, request: PlanRequest) -> PlanResult:
        return PlanResult(self.path, PlanStatus.PARTIAL)


@pytest.mark.parametrize("guarded", [True, False])
def test_a_tracked_plan_is_not_followed_into_a_wall_at_the_users_pace(guarded: bool) -> None:
    # The user pushes at 0.9 of full speed and keeps most of it: the chair runs ahead of the plan's timing
    # and cannot make its turn. The blended command's own arc is speed-guarded (SPEED_GUARDED).
    wall = np.array([[1.75, -3.0, 1.75, 3.0]])
    a = Assistant(CFG, _KeptPath(), rng=0)  # type: ignore[arg-type]
    if not guarded:
        a._guarded_share = lambda *args: (0.0, math.inf)  # type: ignore[method-assign]
    pose, closest, outs = np.zeros(3), math.inf, []
    for k in range(160):
        out = a.step(Observation(k * DT, pose.copy(), (0.0, 0.9), segments=wall))
        pose = integrate_arc(pose, out.v, out.omega, DT)
        closest = min(closest, float(CFG.chair.footprint.clearance_segments(pose, wall)[0]))
        outs.append(out)
    if guarded:
        assert closest > 0.0 and any(Flag.SPEED_GUARDED in o.flags for o in outs)
        assert all(Flag.PATH_UNSAFE not in o.flags for o in outs[:40])  # the plan itself was clear
    else:
        assert closest < 0.0  # without it the chair runs into the wall
