"""Contacts of the chair: footprint gaps, blocked motion, one collision event per contact."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from wheelchair_assist.geometry import Footprint
from wheelchair_assist.sim import (
    ChairBody,
    Collision,
    ContactTracker,
    Episode,
    Outcome,
    WallIndex,
    footprint_gaps,
    load_scenario,
)

WALL = np.array([[2.0, -5.0, 2.0, 5.0]])


def test_footprint_gaps_to_walls_and_people_are_exact() -> None:
    disc = Footprint(0.45)
    sg, dg = footprint_gaps(np.zeros(3), disc, WALL, np.array([[0.0, 1.0, 0.25]]))
    assert np.isclose(sg[0], 1.55) and np.isclose(dg[0], 0.30)
    square = Footprint(0.5, ((0.5, 0.5), (-0.5, 0.5), (-0.5, -0.5), (0.5, -0.5)))
    sg, dg = footprint_gaps(np.array([0.0, 0.0, np.pi / 4]), square, WALL, np.array([[0.0, 2.0, 0.25]]))
    assert np.isclose(sg[0], 2.0 - np.sqrt(0.5)) and np.isclose(dg[0], 2.0 - np.sqrt(0.5) - 0.25)


def test_driving_into_a_wall_is_blocked_at_contact() -> None:
    body = ChairBody(Footprint(0.45), WallIndex(WALL, 1.0))
    pose = np.zeros(3)
    for _ in range(100):
        res = body.move(pose, 0.8, 0.0, 0.05, np.zeros((0, 3)))
        pose = res.pose
    assert np.isclose(pose[0], 2.0 - 0.45, atol=1e-6)  # touching, never through
    assert res.blocked and abs(res.v) < 1e-6


def test_sliding_along_a_wall_keeps_the_tangential_motion() -> None:
    body = ChairBody(Footprint(0.45), WallIndex(WALL, 1.0))
    pose = np.array([1.55, 0.0, np.pi / 4])  # touching, heading 45 degrees into the wall
    res = body.move(pose, 1.0, 0.0, 0.1, np.zeros((0, 3)))
    assert np.isclose(res.pose[0], 1.55) and np.isclose(res.pose[1], 0.1 * np.sin(np.pi / 4))


def test_a_person_blocks_the_chair_too() -> None:
    body = ChairBody(Footprint(0.45), WallIndex(np.zeros((0, 4)), 1.0))
    person = np.array([[1.5, 0.0, 0.25]])
    pose = np.zeros(3)
    for _ in range(60):
        pose = body.move(pose, 0.6, 0.0, 0.05, person).pose
    assert np.isclose(np.hypot(*(pose[:2] - person[0, :2])), 0.70, atol=1e-6)


def test_contact_tracker_counts_one_event_per_contact() -> None:
    tr = ContactTracker(release=0.05)
    gaps = [0.3, 0.0, -0.0, 0.01, 0.04, 0.0, 0.2, 0.0]
    new = [tr.update({"w": g}) for g in gaps]
    assert [len(n) for n in new] == [0, 1, 0, 0, 0, 0, 0, 1]  # jitter below the release is the same contact


def _wall_ahead(tmp_path: Path) -> Path:
    f = tmp_path / "wall_ahead.yaml"
    f.write_text(
        "name: wall_ahead\n"
        "world:\n  walls:\n    - {name: front, points: [[4.0, -3.0], [4.0, 3.0]]}\n"
        "chair:\n  start: [0.0, 0.0, 0.0]\n  route: [[0.0, 0.0], [8.0, 0.0]]\n"
        "user: {impairment: none, noise: [0.0, 0.0]}\n"
        "sim: {timeout: 15.0}\n"
    )
    return f


def test_an_episode_counts_one_collision_when_the_user_pushes_into_a_wall(tmp_path: Path) -> None:
    world = load_scenario(_wall_ahead(tmp_path))
    ep = Episode(world, "none", "direct")
    res = ep.run(0)
    collisions = [e for e in res.events if isinstance(e, Collision)]
    assert len(collisions) == 1 and collisions[0].kind == "wall" and collisions[0].with_id == "front"
    assert res.outcome is Outcome.TIMEOUT
    assert res.trace["x"].max() <= 4.0 - 0.45 + 1e-6  # motion into the wall was blocked
