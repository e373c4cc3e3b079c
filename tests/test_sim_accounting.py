"""Fair accounting (DESIGN 12): caused and suffered collisions on constructed contacts, and the metrics
beyond the paper (exertion per second, the user's authority, standing while pushed)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from wheelchair_assist.geometry import Footprint
from wheelchair_assist.sim import (
    CAUSED_SPEED,
    FREEZE_S,
    TRACE_FIELDS,
    ChairAgent,
    ChairSpec,
    Collision,
    Episode,
    Outcome,
    PeopleSnapshot,
    ScenarioSpec,
    Trace,
    TrialResult,
    WallSpec,
    WorldSpec,
    aggregate,
    approach_speed,
    build_world,
    trial_metrics,
)


class Scripted:
    """People who move at constant velocity whatever the chair does (a :class:`HumanMotion`)."""

    def __init__(self, xy: list[tuple[float, float]], vel: list[tuple[float, float]]) -> None:
        self.xy0 = np.array(xy, dtype=float).reshape(-1, 2)
        self.v = np.array(vel, dtype=float).reshape(-1, 2)
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        self.xy = self.xy0.copy()

    def step(self, dt: float, chair: ChairAgent | None) -> None:
        self.xy = self.xy + self.v * dt

    def snapshot(self) -> PeopleSnapshot:
        n = self.xy.shape[0]
        return PeopleSnapshot(
            np.arange(1, n + 1), self.xy.copy(), self.v.copy(), np.zeros(n), np.ones(n, dtype=bool), ()
        )


def _world(walls: tuple[WallSpec, ...] = ()) -> object:
    spec = ScenarioSpec(
        chair=ChairSpec(start=(0.0, 0.0, 0.0), route=((20.0, 0.0),)), world=WorldSpec(walls=walls), name="t"
    )
    return build_world(spec, Path("t.yaml"))


def _drive(ep: Episode, v: float, omega: float, steps: int) -> list[Collision]:
    ep.reset(0)
    out: list[Collision] = []
    for _ in range(steps):
        out += [e for e in ep.advance(v, omega) if isinstance(e, Collision)]
    return out


def test_the_approach_speed_is_the_footprints_velocity_toward_the_point() -> None:
    disc = Footprint(0.45)
    pose = np.array([1.0, 2.0, math.pi / 2])  # facing +y
    assert approach_speed(pose, 0.5, 0.0, disc, np.array([1.0, 3.0])) == pytest.approx(0.5)
    assert approach_speed(pose, 0.5, 0.0, disc, np.array([1.0, 1.0])) == pytest.approx(-0.5)
    assert approach_speed(pose, 0.5, 0.0, disc, np.array([2.0, 2.0])) == pytest.approx(0.0, abs=1e-12)
    # A disc turning in place closes on nothing; a long polygon turning in place sweeps a corner into a person.
    assert approach_speed(pose, 0.0, 1.0, disc, np.array([1.0, 3.0])) == pytest.approx(0.0, abs=1e-12)
    box = Footprint(0.45, ((0.6, 0.3), (-0.4, 0.3), (-0.4, -0.3), (0.6, -0.3)))
    front_left = np.array([0.7, -0.4])  # just right of the front right corner, at heading 0
    assert approach_speed(np.zeros(3), 0.0, -1.0, box, front_left) > CAUSED_SPEED
    assert approach_speed(np.zeros(3), 0.0, 1.0, box, front_left) < 0.0


def test_the_chair_driving_into_a_wall_is_caused() -> None:
    world = _world((WallSpec(points=((2.0, -3.0), (2.0, 3.0)), name="front"),))
    ep = Episode(world, "none", "direct", human_motion=Scripted([], []))
    hits = _drive(ep, 0.5, 0.0, 80)
    assert len(hits) == 1 and hits[0].kind == "wall" and hits[0].with_id == "front" and hits[0].caused


def test_even_a_crawl_into_a_wall_is_caused() -> None:
    """Walls never walk into the chair: below the speed threshold a wall contact is still caused."""
    world = _world((WallSpec(points=((0.47, -3.0), (0.47, 3.0)), name="front"),))
    ep = Episode(world, "none", "direct", human_motion=Scripted([], []))
    hits = _drive(ep, 0.01, 0.0, 100)
    assert len(hits) == 1 and hits[0].caused


def test_a_person_walking_into_a_stopped_chair_is_suffered() -> None:
    ep = Episode(_world(), "none", "direct", human_motion=Scripted([(4.0, 0.0)], [(-1.0, 0.0)]))
    hits = _drive(ep, 0.0, 0.0, 80)
    assert len(hits) == 1 and hits[0].kind == "person" and hits[0].with_id == "1" and not hits[0].caused


def test_a_person_walking_into_a_receding_chair_is_suffered() -> None:
    ep = Episode(_world(), "none", "direct", human_motion=Scripted([(3.0, 0.0)], [(-1.2, 0.0)]))
    hits = _drive(ep, -0.2, 0.0, 80)
    assert len(hits) == 1 and not hits[0].caused


def test_a_person_walking_into_the_side_of_a_passing_chair_is_suffered() -> None:
    # The person reaches the chair's side when its centre has just passed them: they close in, it does not.
    ep = Episode(_world(), "none", "direct", human_motion=Scripted([(0.7, -3.0)], [(0.0, 1.5)]))
    hits = _drive(ep, 0.5, 0.0, 60)
    assert len(hits) == 1 and not hits[0].caused


def test_the_chair_driving_into_a_person_is_caused_even_when_they_meet_head_on() -> None:
    standing = Episode(_world(), "none", "direct", human_motion=Scripted([(3.0, 0.0)], [(0.0, 0.0)]))
    hits = _drive(standing, 0.6, 0.0, 120)
    assert len(hits) == 1 and hits[0].caused
    head_on = Episode(_world(), "none", "direct", human_motion=Scripted([(5.0, 0.0)], [(-1.0, 0.0)]))
    hits = _drive(head_on, 0.4, 0.0, 120)
    assert len(hits) == 1 and hits[0].caused


def _result(events: list[object], columns: dict[str, np.ndarray], outcome: Outcome, duration: float) -> TrialResult:
    n = len(next(iter(columns.values())))
    cols = {name: np.zeros(n) for name in TRACE_FIELDS}
    cols.update(columns)
    return TrialResult(0, outcome, list(events), Trace(cols), duration)  # type: ignore[arg-type]


def test_the_metrics_count_caused_and_suffered_and_add_up() -> None:
    n = 200
    events = [
        Collision(1.0, "wall", "w", caused=True),
        Collision(2.0, "person", "3", caused=False),
        Collision(3.0, "person", "4", caused=True),
    ]
    res = _result(
        events, {"effort": np.full(n, 0.5), "v_op": np.full(n, 0.5), "v": np.full(n, 0.5)}, Outcome.SUCCESS, 10.0
    )
    m = trial_metrics(res, 0.05)
    assert m["collisions"] == 3 and m["collisions_caused"] == 2 and m["collisions_suffered"] == 1
    assert m["collisions_wall"] == 1 and m["collisions_person"] == 2
    # Exertion per second: the sum over the trial's duration.
    assert m["exertion"] == pytest.approx(100.0) and m["exertion_per_s"] == pytest.approx(10.0)
    assert m["freeze"] == 0.0 and m["timeout"] == 0.0
    summary = aggregate([{**m, "outcome": "success", "seed": 0}])
    assert summary["collisions_caused"]["mean"] == 2 and summary["freeze_rate"]["mean"] == 0.0


def test_standing_while_pushed_counts_time_and_freezes_past_five_seconds() -> None:
    dt, n = 0.05, 400  # 20 s
    v_op = np.full(n, 0.6)
    v = np.full(n, 0.6)
    v[100:230] = 0.0  # held 6.5 s while the user pushes
    v[300:320] = 0.01  # and 1 s more
    v_op[350:] = 0.0  # at rest, standing: not pushed
    v[350:] = 0.0
    omega = np.zeros(n)
    omega[320:340] = 0.6  # turning in place is moving
    v[320:340] = 0.0
    res = _result([], {"v_op": v_op, "v": v, "omega": omega, "omega_op": omega}, Outcome.TIMEOUT, n * dt)
    m = trial_metrics(res, dt)
    assert m["time_standing_pushed"] == pytest.approx(7.5)
    assert m["longest_standing_pushed"] == pytest.approx(6.5)
    assert m["freeze"] == 1.0 and m["time_standing_pushed"] > FREEZE_S
    assert m["timeout"] == 1.0 and m["success"] == 0.0


def test_the_users_authority_shares() -> None:
    n = 100
    alpha = np.linspace(0.0, 1.0, n)
    v_op = np.full(n, 0.5)
    v_cmd = v_op.copy()
    v_cmd[:30] += 0.02  # 2% of v_max off: changed
    v_cmd[30:40] += 0.005  # within 1%: unchanged
    res = _result([], {"alpha_omega": alpha, "v_op": v_op, "v_cmd": v_cmd}, Outcome.SUCCESS, 5.0)
    m = trial_metrics(res, 0.05)
    assert m["share_alpha_high"] == pytest.approx(np.mean(alpha > 0.9))
    assert m["share_alpha_low"] == pytest.approx(np.mean(alpha < 0.1))
    assert m["share_unchanged"] == pytest.approx(0.7)
    # The range is the chair's: a faster chair makes the same difference smaller.
    assert trial_metrics(res, 0.05, full_scale=(3.0, 1.0))["share_unchanged"] == pytest.approx(1.0)


def test_an_episode_reports_caused_and_suffered_beside_the_total() -> None:
    ep = Episode(_world(), "none", "direct", impairment="none", human_motion=Scripted([(6.0, 0.0)], [(-0.8, 0.0)]))
    res = ep.run(3)
    m = trial_metrics(res, ep.dt)
    assert m["collisions"] == m["collisions_caused"] + m["collisions_suffered"] >= 1


class Appearing:
    """One person who is absent until ``t_appear`` s and then stands at ``ahead`` m in front of wherever
    the chair is (a replay's track beginning at the chair: nobody could have seen them coming); with
    ``t_appear = 0`` they stand at the chair's position ``ahead`` m on from the start all along."""

    def __init__(self, t_appear: float, ahead: float) -> None:
        self.t_appear, self.ahead = t_appear, ahead
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        self.t, self.xy, self.here = 0.0, np.array([[self.ahead, 0.0]]), self.t_appear <= 0.0

    def step(self, dt: float, chair: ChairAgent | None) -> None:
        self.t += dt
        if not self.here and self.t >= self.t_appear - 1e-9 and chair is not None:
            self.xy = np.array([[float(chair.xy[0]) + self.ahead, float(chair.xy[1])]])
            self.here = True

    def snapshot(self) -> PeopleSnapshot:
        present = np.array([self.here])
        return PeopleSnapshot(np.array([1]), self.xy.copy(), np.zeros((1, 2)), np.zeros(1), present, ())


def test_a_person_who_appears_touching_the_chair_is_a_suffered_contact() -> None:
    # The chair drives on at the user's pace; someone begins 0.5 m ahead of its centre (inside its 0.45 m
    # disc and their 0.25 m body): the chair's speed toward them is the user's, but nobody could have
    # seen them. Standing there from the start, the same person is a caused contact.
    appeared = Episode(_world(), "none", "direct", impairment="none", human_motion=Appearing(4.0, 0.5)).run(3)
    [hit] = [e for e in appeared.events if isinstance(e, Collision)]
    assert hit.kind == "person" and not hit.caused and hit.t == pytest.approx(4.0, abs=0.06)
    stood = Episode(_world(), "none", "direct", impairment="none", human_motion=Appearing(0.0, 3.0)).run(3)
    hits = [e for e in stood.events if isinstance(e, Collision)]
    assert hits and hits[0].caused
