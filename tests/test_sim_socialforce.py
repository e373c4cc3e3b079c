"""The social-force model, one physical effect per test."""

from __future__ import annotations

import numpy as np

from wheelchair_assist.geometry import point_segment_distances
from wheelchair_assist.sim import (
    Agents,
    ChairAgent,
    Crowd,
    GroupPlan,
    PersonPlan,
    ReplayTracks,
    SocialForceConfig,
    WallIndex,
    agent_repulsion,
    group_cohesion,
    social_force_step,
    wall_repulsion,
)

CFG = SocialForceConfig()


def _repulsion_at(d: float) -> float:
    pos = np.array([[0.0, 0.0]])
    agents = np.array([[d, 0.0]])
    f = agent_repulsion(
        pos,
        np.zeros((1, 2)),
        np.array([0.25]),
        agents,
        np.array([0.25]),
        np.array([2.0]),
        np.array([0.3]),
        np.array([-1]),
        0.35,
        10.0,
    )
    return float(f[0, 0])


def test_repulsion_points_away_and_decreases_with_distance() -> None:
    forces = [_repulsion_at(d) for d in (0.6, 1.0, 1.5, 2.5)]
    assert all(f < 0 for f in forces)  # the other agent is at +x: the push is toward -x
    mags = np.abs(forces)
    assert np.all(np.diff(mags) < 0)
    # Exponential law: the ratio over 0.3 m (one range b) is e.
    assert np.isclose(_repulsion_at(1.0) / _repulsion_at(1.3), np.e)


def test_repulsion_is_stronger_from_ahead_than_from_behind() -> None:
    pos = np.zeros((1, 2))
    direction = np.array([[1.0, 0.0]])
    kw = {"agent_radius": np.array([0.25]), "a": np.array([2.0]), "b": np.array([0.3]), "self_index": np.array([-1])}
    ahead = agent_repulsion(pos, direction, np.array([0.25]), np.array([[1.0, 0.0]]), lambda_=0.35, cutoff=5.0, **kw)
    behind = agent_repulsion(pos, direction, np.array([0.25]), np.array([[-1.0, 0.0]]), lambda_=0.35, cutoff=5.0, **kw)
    assert abs(ahead[0, 0]) > abs(behind[0, 0])
    assert np.isclose(abs(behind[0, 0]) / abs(ahead[0, 0]), 0.35)


def test_a_walker_along_a_wall_keeps_off_it() -> None:
    wall = np.array([[-5.0, 0.0, 30.0, 0.0]])
    index = WallIndex(wall, CFG.wall_cutoff)
    pos = np.array([[0.0, 0.45]])  # 0.2 m between the body (r = 0.25) and the wall
    vel = np.array([[1.2, 0.0]])
    target = np.array([[25.0, 0.0]])  # the target pulls slightly toward the wall
    ys = []
    for _ in range(100):
        pos, vel, _ = social_force_step(
            pos, vel, target, np.array([1.2]), np.array([False]), np.array([-1]), Agents.empty(), index, CFG, 0.05
        )
        ys.append(pos[0, 1])
    assert min(ys) > CFG.person_radius  # the body never touches the wall
    assert ys[-1] > 0.45  # it moved away from the wall
    # The wall force itself points away from the wall and vanishes beyond the cutoff.
    f_near = wall_repulsion(np.array([[0.0, 0.5]]), np.array([0.25]), index, 4.0, 0.15, CFG.wall_cutoff)
    f_far = wall_repulsion(np.array([[0.0, 1.6]]), np.array([0.25]), index, 4.0, 0.15, CFG.wall_cutoff)
    assert f_near[0, 1] > 0 and abs(f_near[0, 0]) < 1e-12
    assert np.all(f_far == 0.0)


def test_wall_index_finds_every_segment_within_the_cutoff_and_ignores_far_ones() -> None:
    rng = np.random.default_rng(3)
    a = rng.uniform(-10, 10, (40, 2))
    seg = np.concatenate([a, a + rng.uniform(-3, 3, (40, 2))], axis=1)
    index = WallIndex(seg, cutoff=1.5, cell=1.0)
    pts = rng.uniform(-12, 12, (300, 2))
    rows = index.candidates(pts)
    truth = point_segment_distances(pts, seg) <= 1.5
    for i in range(pts.shape[0]):
        assert set(np.nonzero(truth[i])[0]) <= set(rows[i].tolist())


def test_wall_cost_does_not_grow_with_total_wall_length() -> None:
    corridor = np.array([[0.0, 1.2, 20.0, 1.2], [0.0, -1.2, 20.0, -1.2]])
    far = np.array([[x, 50.0, x + 5.0, 50.0] for x in range(0, 2000, 10)], dtype=float)  # 1 km of walls far away
    small = WallIndex(corridor, 1.5)
    big = WallIndex(np.concatenate([corridor, far]), 1.5)
    assert small.width == big.width  # the candidates per query stay the same
    pts = np.array([[5.0, 0.5], [10.0, -0.7]])
    assert np.allclose(
        wall_repulsion(pts, np.full(2, 0.25), small, 4.0, 0.15, 1.5),
        wall_repulsion(pts, np.full(2, 0.25), big, 4.0, 0.15, 1.5),
    )


def test_group_cohesion_pulls_a_straggler_back_and_leaves_a_close_group_alone() -> None:
    pos = np.array([[0.0, 0.0], [0.5, 0.0], [6.0, 0.0]])
    f = group_cohesion(pos, np.array([0, 0, 0]), 1.5, 1.0)
    assert (
        f[2, 0] < 0 and f[0, 0] > 0 and abs(f[2, 0]) > 2 * np.abs(f[:2]).max()
    )  # all toward the centroid, the straggler most
    close = group_cohesion(pos[:2], np.array([0, 0]), 1.5, 1.0)
    assert np.all(close == 0.0)


def _walkers(group: bool) -> float:
    people = (
        PersonPlan(1, (0.0, 0.5, 0.0), np.array([[40.0, 0.5]]), speed=1.4),
        PersonPlan(2, (0.0, -0.5, 0.0), np.array([[40.0, -0.5]]), speed=0.9),
    )
    groups = (GroupPlan(0, (0, 1), True),) if group else ()
    crowd = Crowd(people, ReplayTracks.empty(400), groups, None, CFG)
    crowd.reset(np.random.default_rng(0))
    for _ in range(300):
        crowd.step(0.05, None)
    snap = crowd.snapshot()
    return float(np.hypot(*(snap.xy[0] - snap.xy[1])))


def test_a_walking_group_keeps_together() -> None:
    apart = _walkers(group=False)
    together = _walkers(group=True)
    assert apart > 5.0  # different speeds separate two strangers
    assert together < 2.0  # the same two as a group stay close


def test_people_step_aside_for_the_chair() -> None:
    person = (PersonPlan(1, (5.0, 0.0, np.pi), np.array([[-5.0, 0.0]]), speed=1.0),)
    crowd = Crowd(person, ReplayTracks.empty(200), (), None, CFG)
    crowd.reset(np.random.default_rng(0))
    chair = ChairAgent(np.array([0.0, 0.3]), np.zeros(2), 0.45)
    gaps = []
    for _ in range(200):
        crowd.step(0.05, chair)
        snap = crowd.snapshot()
        gaps.append(float(np.hypot(*(snap.xy[0] - chair.xy))) - 0.45 - CFG.person_radius)
    assert min(gaps) > 0.0  # never touches the chair standing in its way
    assert crowd.snapshot().xy[0, 0] < -1.0  # and got past it
