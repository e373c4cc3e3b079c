"""Distance to danger d_A (DESIGN 4): euclidean, forward and user_path readings."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from wheelchair_assist.config import DangerConfig, SocialConfig
from wheelchair_assist.danger import (
    blocked_poses,
    clip_segments_to_half_plane,
    danger_distance,
    first_blocked,
    guard_distance,
    held_arc,
    predicted_danger_distance,
    stop_speed,
)
from wheelchair_assist.geometry import Footprint
from wheelchair_assist.sharing import alpha_omega
from wheelchair_assist.social import Group, Person, SocialScene, personal_contour

FP = Footprint(0.45)
CORRIDOR = np.array([[-10.0, 1.2, 10.0, 1.2], [-10.0, -1.2, 10.0, -1.2]])


def test_euclidean_corridor_note() -> None:
    d = danger_distance(np.zeros(3), FP, segments=CORRIDOR)
    assert d == pytest.approx(0.75)
    # DESIGN 4's note: in a 2.4 m corridor alpha_omega is about 0.98 everywhere.
    assert alpha_omega(d, 0.5, 3.0) == pytest.approx(0.976, abs=2e-3)


def test_points_and_touching() -> None:
    pts = np.array([[2.0, 0.0], [0.0, -3.0]])
    assert danger_distance(np.zeros(3), FP, points=pts) == pytest.approx(1.55)
    assert danger_distance(np.zeros(3), FP, points=np.array([[0.3, 0.0]])) == 0.0
    assert danger_distance(np.zeros(3), FP) == math.inf
    # Non-finite points are ignored, not propagated.
    assert danger_distance(np.zeros(3), FP, points=np.array([[np.nan, 0.0], [2.0, 0.0]])) == pytest.approx(1.55)


def test_forward_ignores_what_is_behind() -> None:
    pts = np.array([[-1.0, 0.0], [3.0, 0.0]])
    assert danger_distance(np.zeros(3), FP, points=pts, mode="euclidean") == pytest.approx(0.55)
    assert danger_distance(np.zeros(3), FP, points=pts, mode="forward", command=(0.5, 0.0)) == pytest.approx(2.55)
    # Reversing looks behind.
    assert danger_distance(np.zeros(3), FP, points=pts, mode="forward", command=(-0.2, 0.0)) == pytest.approx(0.55)
    # A wall segment crossing behind the chair is clipped to its part ahead.
    wall = np.array([[-2.0, -1.0, 2.0, 1.0]])  # passes through the origin
    assert danger_distance(np.array([0.0, 0.0, 0.0]), FP, segments=wall, mode="forward", command=(1, 0)) == 0.0
    behind = np.array([[-2.0, -1.0, -1.0, 1.0]])
    assert danger_distance(np.zeros(3), FP, segments=behind, mode="forward", command=(1, 0)) == math.inf


def test_clip_segments_to_half_plane() -> None:
    s = clip_segments_to_half_plane(np.array([[-1.0, 0.0, 1.0, 2.0], [-2, 0, -1, 0], [1, 1, 2, 2]]))
    assert s.shape == (2, 4)
    assert np.allclose(s[0], [0.0, 1.0, 1.0, 2.0])


def test_inside_a_social_contour_is_zero() -> None:
    contour = personal_contour(np.array([1.0, 0.0, math.pi]), SocialConfig())
    assert danger_distance(np.array([0.9, 0.0, 0.0]), FP, contours=[contour]) == 0.0
    # From 3 m in front of a person facing the chair: front contour radius 0.9 * sqrt(2 ln 2).
    far = danger_distance(np.array([-2.0, 0.0, 0.0]), FP, contours=[contour])
    assert far == pytest.approx(3.0 - 0.9 * math.sqrt(2 * math.log(2)) - 0.45, abs=0.01)


def test_user_path_arc_length_to_contact() -> None:
    wall_ahead = np.array([[2.0, -2.0, 2.0, 2.0]])
    d = danger_distance(np.zeros(3), FP, segments=wall_ahead, mode="user_path", command=(0.5, 0.0), horizon=3.0)
    assert d == pytest.approx(1.55, abs=0.05)
    # Driving away from it, nothing is met within the horizon.
    d2 = danger_distance(
        np.array([0.0, 0.0, math.pi]), FP, segments=wall_ahead, mode="user_path", command=(0.5, 0.0), horizon=3.0
    )
    assert d2 == 3.0
    # Turning along a circle of radius 1 to the left never reaches the wall at x = 2.
    d3 = danger_distance(np.zeros(3), FP, segments=wall_ahead, mode="user_path", command=(0.5, 0.5), horizon=3.0)
    assert d3 == 3.0
    # Turning in place near nothing: horizon; touching: 0.
    assert danger_distance(np.zeros(3), FP, points=np.array([[0.3, 0]]), mode="user_path", command=(0, 1)) == 0.0


def test_unknown_mode_is_an_error() -> None:
    with pytest.raises(ValueError, match="unknown d_A mode"):
        danger_distance(np.zeros(3), FP, points=np.array([[1.0, 0.0]]), mode="sideways")


@pytest.mark.parametrize("seed", range(40))
def test_predicted_d_A_computes_only_the_spaces_that_can_be_nearest(seed: int) -> None:
    # The pruned computation (only the spaces whose swept region can be the nearest danger) gives exactly
    # the d_A of every space swept.
    rng = np.random.default_rng(seed)
    people = [
        Person(*rng.uniform(-6, 6, 2), rng.uniform(-3, 3), *rng.uniform(-1.3, 1.3, 2), heading_known=rng.random() > 0.2)
        for _ in range(int(rng.integers(1, 12)))
    ]
    groups = [Group.from_members(people, [0, 1], 0.6)] if len(people) > 2 and seed % 2 else []
    scene = SocialScene(tuple(people), tuple(groups), SocialConfig())
    points = rng.uniform(-6, 6, (int(rng.integers(0, 300)), 2))
    walls = rng.uniform(-6, 6, (int(rng.integers(0, 4)), 4))
    pose = np.array([*rng.uniform(-2, 2, 2), rng.uniform(-3, 3)])
    for horizon in (0.0, 0.72, 2.0):
        polys, discs = scene.predicted_contours(horizon)
        full = danger_distance(pose, FP, points=points, segments=walls, contours=polys, discs=discs)
        fresh = SocialScene(tuple(people), tuple(groups), SocialConfig())  # no contour computed yet
        cfg = DangerConfig(mode="euclidean")
        pruned = predicted_danger_distance(
            pose, FP, cfg, 3.0, points=points, segments=walls, social=fresh, prediction=horizon
        )
        assert pruned == full


def test_capsules_block_like_the_swept_bodies_they_are() -> None:
    # A body (0.25 m) walking across 1.2 m ahead: blocked where the chair's footprint meets the segment it
    # sweeps, leaving it allowed (escape), and a polygon footprint meets it by its bounding disc.
    caps = np.array([[1.2, -1.0, 1.2, 0.0, 0.25]])
    poses = np.column_stack([np.linspace(0.0, 1.0, 11), np.zeros(11), np.zeros(11)])
    empty = {"points": np.zeros((0, 2)), "segments": np.zeros((0, 4)), "contours": np.zeros((0, 0, 2))}
    blocked = blocked_poses(poses, FP, capsules=caps, escape=True, **empty)  # type: ignore[arg-type]
    gap = 1.2 - poses[:, 0] - 0.45 - 0.25
    assert np.array_equal(blocked, gap <= 0.0)
    back = blocked_poses(poses[::-1], FP, capsules=caps, escape=True, **empty)  # type: ignore[arg-type]
    assert not back.any()  # moving away from a body it touches
    square = Footprint(0.45, ((0.3, 0.3), (-0.3, 0.3), (-0.3, -0.3), (0.3, -0.3)))
    boxed = blocked_poses(poses, square, capsules=caps, **empty)  # type: ignore[arg-type]
    assert np.array_equal(boxed, 1.2 - poses[:, 0] - square.bounding_radius - 0.25 <= 0.0)


def test_an_escape_may_stay_where_the_chair_is_but_not_slide_along() -> None:
    # The chair touches a body (gap -0.05 m). A plan that waits there, or turns in place, goes no deeper:
    # never blocked (a duplicate of the chair's pose used to be, as "along"); sliding along it is.
    caps = np.array([[0.0, 0.65, 0.0, 0.65, 0.25]])
    empty = {"points": np.zeros((0, 2)), "segments": np.zeros((0, 4)), "contours": np.zeros((0, 0, 2))}
    stay = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.4], [0.0, 0.0, 1.2]])
    assert not blocked_poses(stay, FP, capsules=caps, escape=True, **empty).any()  # type: ignore[arg-type]
    along = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.2, 0.05, 0.0]])
    blocked = blocked_poses(along, FP, capsules=caps, escape=True, **empty)  # type: ignore[arg-type]
    assert blocked.tolist() == [False, False, False, True]  # 0.1 m sideways touches 8 mm less deeply; the last, deeper
    assert blocked_poses(stay, FP, capsules=caps, **empty)[1:].all()  # type: ignore[arg-type]  # no escape


@pytest.mark.parametrize("escape", [False, True])
@pytest.mark.parametrize("disc", [True, False])
def test_first_blocked_is_the_first_of_blocked_poses(escape: bool, disc: bool) -> None:
    """The two-stretch search gives the index blocked_poses' first True gives, over 200 random scenes
    (points, walls, social contours, capsules) and held arcs of every length."""
    rng = np.random.default_rng(7)
    fp = Footprint(0.45) if disc else Footprint(0.45, ((0.5, 0.33), (-0.5, 0.33), (-0.5, -0.33), (0.5, -0.33)))
    found = 0
    for _ in range(200):
        pose = np.array([0.0, 0.0, rng.uniform(-math.pi, math.pi)])
        points = rng.uniform(-4.0, 4.0, (int(rng.integers(0, 40)), 2))
        segments = rng.uniform(-4.0, 4.0, (int(rng.integers(0, 4)), 4))
        people = [Person(*rng.uniform(-4.0, 4.0, 2), rng.uniform(-3, 3)) for _ in range(int(rng.integers(0, 4)))]
        scene = SocialScene(people, [], SocialConfig())
        polys, discs = scene.predicted_contours(0.0)
        capsules = np.hstack([rng.uniform(-4.0, 4.0, (2, 4)), np.full((2, 1), 0.25)]) if rng.random() < 0.5 else None
        _, poses = held_arc(pose, (float(rng.uniform(-0.2, 1.0)), float(rng.uniform(-1.0, 1.0))), 3.0, 0.05)
        caps = np.zeros((0, 5)) if capsules is None else capsules

        check = functools.partial(
            blocked_poses, footprint=fp, points=points, segments=segments, contours=polys, discs=discs,
            capsules=caps, escape=escape, margin=0.03,
        )  # fmt: skip
        blocked = check(poses)
        expected = int(np.argmax(blocked)) if blocked.any() else None
        first = first_blocked(poses, check)
        assert first == expected
        found += expected is not None and expected >= 12
    assert found > 5  # the second stretch was exercised


def test_stop_speed_without_closing_is_the_guards_braking_rule() -> None:
    # One control period driven, then braking at a_brake: v dt + v^2 / (2 a) = room (golden: 0.8 m at
    # 1.5 m/s^2 and 20 Hz gives 1.4760 m/s).
    a, rate = 1.5, 20.0
    assert stop_speed(0.8, a, rate) == math.sqrt((a / rate) ** 2 + 2.0 * a * 0.8) - a / rate
    assert stop_speed(0.8, a, rate) == pytest.approx(1.476008, abs=1e-6)
    assert stop_speed(0.0, a, rate) == 0.0 and stop_speed(-0.2, a, rate) == 0.0
    with pytest.raises(ValueError, match="closing"):
        stop_speed(0.5, a, rate, -0.1)


@given(
    room=st.floats(0.0, 3.0),
    closing=st.floats(0.0, 2.0),
    more=st.floats(0.01, 1.0),
    a=st.floats(0.5, 3.0),
)
def test_stop_speed_uses_the_room_with_what_comes_toward_the_chair(
    room: float, closing: float, more: float, a: float
) -> None:
    # From the speed returned, the chair's stop and the obstacle's approach over the same time fill the
    # room exactly; an obstacle coming faster leaves a lower speed.
    rate = 20.0
    v = stop_speed(room, a, rate, closing)
    assert v >= 0.0
    stopping_time = 1.0 / rate + v / a
    used = v / rate + v * v / (2.0 * a) + closing * stopping_time
    if v > 0.0:
        assert used == pytest.approx(room, abs=1e-9)
    else:
        assert closing / rate >= room - 1e-12
    assert stop_speed(room, a, rate, closing + more) <= v


@given(
    x=st.floats(0.3, 2.5),
    y=st.floats(-1.5, 1.5),
    wall=st.floats(0.5, 1.5),
    v=st.floats(0.1, 1.0),
    omega=st.floats(-1.0, 1.0),
    person=st.booleans(),
)
def test_the_guards_free_arc_is_a_lower_bound_that_moves_with_the_chair(
    x: float, y: float, wall: float, v: float, omega: float, person: bool
) -> None:
    # The guard searches the arc every 5 cm; its answer is never more than the free arc found 100 times
    # finer, never less than the last free pose of its own search, and within one step of either.
    seg = np.array([[-5.0, wall, 5.0, wall]])
    pts = np.array([[x, y]])
    caps = np.array([[x, y, x + 0.3, y - 0.2, 0.25]]) if person else np.zeros((0, 5))
    empty = np.zeros((0, 4, 2))

    def free(step: float) -> float:
        return guard_distance(
            np.zeros(3), FP, points=pts, segments=seg, contours=empty, discs=None, command=(v, omega),
            horizon=1.0, step=step, capsules=caps, margin=0.03,
        )  # fmt: skip

    coarse, fine = free(0.05), free(0.0005)
    assert coarse <= fine + 1e-9
    assert fine - coarse <= 0.05 + 1e-9
    if coarse < 1.0:  # blocked within the horizon: at least the last pose its 5 cm search found free
        s, poses = held_arc(np.zeros(3), (v, omega), 1.0, 0.05)
        blocked = blocked_poses(
            poses, FP, points=pts, segments=seg, contours=empty, capsules=caps, escape=True, margin=0.03
        )
        k = int(np.argmax(blocked))
        assert s[k - 1] - 1e-9 <= coarse <= s[k] + 1e-9


def test_the_guards_free_arc_shrinks_with_the_chair_not_by_whole_steps() -> None:
    # Driving toward a wall 1 m ahead, the free arc the guard reads falls by what the chair drove, to
    # within a millimetre, at every 1 cm: the speed it allows falls smoothly instead of jumping to zero
    # at each 5 cm step of its search (the stop-and-go behind a slow walker, shipped-s1-029).
    seg = np.array([[1.0, -2.0, 1.0, 2.0]])

    def read(d: float) -> float:
        return guard_distance(
            np.array([d, 0.0, 0.0]), FP, points=np.zeros((0, 2)), segments=seg, contours=np.zeros((0, 4, 2)),
            discs=None, command=(0.5, 0.0), horizon=1.0, step=0.05, margin=0.03,
        )  # fmt: skip

    reads = [read(d) for d in np.arange(0.0, 0.5, 0.01)]
    assert reads[0] == pytest.approx(1.0 - 0.45 - 0.03, abs=1e-3)
    assert np.allclose(np.diff(reads), -0.01, atol=1e-3)
