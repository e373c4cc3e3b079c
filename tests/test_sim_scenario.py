"""Scenario files: the shipped ones load; errors name the file, the key and what was expected."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wheelchair_assist.config import ConfigError
from wheelchair_assist.sim import Episode, load_scenario, shipped_scenarios

BASE = "chair:\n  start: [0.0, 0.0, 0.0]\n  route: [[0.0, 0.0], [5.0, 0.0]]\n"


def _write(tmp_path: Path, text: str) -> Path:
    f = tmp_path / "s.yaml"
    f.write_text(text)
    return f


def test_the_shipped_scenarios_are_there() -> None:
    names = shipped_scenarios()
    for n in ("corridor_group", "doorway", "corridor_two_way", "passing_group", "crowd_zara01"):
        assert n in names


@pytest.mark.parametrize("name", ["corridor_group", "doorway", "corridor_two_way", "passing_group"])
def test_shipped_scenarios_load_and_step(name: str) -> None:
    world = load_scenario(name)
    ep = Episode(world, "proposed", "direct")
    ep.reset(0)
    for _ in range(10):
        ep.step()
    assert ep.t == pytest.approx(10 * world.dt)


def test_corridor_group_goal_is_the_groups_meeting_point_pulled_back() -> None:
    world = load_scenario("corridor_group")
    assert world.preset_goals.shape == (1, 3)
    assert np.allclose(world.preset_goals[0], world.chair_goal)
    assert np.allclose(world.chair_route[-1], world.chair_goal[:2])
    g = world.groups[0]
    assert not g.walking and len(g.members) == 3


@pytest.mark.parametrize(
    ("text", "key", "expected"),
    [
        (BASE + "peple: []\n", "peple", "did you mean 'people'"),
        (BASE + "sim: {timeout: -1}\n", "sim.timeout", "> 0"),
        (BASE + "laser: {beams: many}\n", "laser.beams", "whole number"),
        ("chair:\n  route: [[0, 0], [1, 0]]\n", "chair.start", "required"),
        (BASE + "people:\n  - {id: 1, pose: [1, 1, 0]}\ngroups:\n  - {members: [1, 7]}\n", "groups[0].members", "7"),
        (BASE + "people:\n  - {id: 1}\n", "people[0].pose", "route"),
        (BASE + "world:\n  walls:\n    - {points: [[0, 0]]}\n", "world.walls[0].points", "two or more"),
        (BASE + "goals:\n  - {meeting_point: 3}\n", "goals[0].meeting_point", "not in groups"),
        (BASE + "user: {speed: [0.9, 0.2]}\n", "user.speed", "low <= high"),
        (BASE + "replay: {file: nowhere/none.txt}\n", "replay.file", "not found"),
    ],
)
def test_errors_name_the_file_and_the_key(tmp_path: Path, text: str, key: str, expected: str) -> None:
    f = _write(tmp_path, text)
    with pytest.raises(ConfigError) as exc:
        load_scenario(f)
    msg = str(exc.value)
    assert str(f) in msg and key in msg and expected in msg


def test_an_unknown_scenario_name_lists_the_shipped_ones() -> None:
    with pytest.raises(ConfigError, match="corridor_group"):
        load_scenario("corridor_grop")


@pytest.mark.data
def test_the_replayed_crowd_is_resampled_to_the_step(shared_data: Path) -> None:
    world = load_scenario("crowd_zara01", data_dir=shared_data)
    rp = world.replay
    assert rp.count > 10 and rp.xy.shape[0] == world.steps + 1
    present = np.isfinite(rp.xy).all(axis=2)
    k = int(np.argmax(present.sum(axis=1)))
    # Between two recorded frames (0.4 s) a walker moves about 0.05 m per 0.05 s step.
    moved = np.hypot(*(rp.xy[k + 1] - rp.xy[k])[present[k] & present[k + 1]].T)
    assert 0.0 < np.median(moved) < 0.15
    assert any(g.walking for g in world.groups)
    ep = Episode(world, "none", "direct")
    ep.reset(0)
    for _ in range(20):
        ep.step()
    assert ep.people.snapshot().present.sum() > 3


@pytest.mark.data
def test_a_replay_file_is_found_next_to_the_scenario(tmp_path: Path, shared_data: Path) -> None:
    (tmp_path / "traj").mkdir()
    (tmp_path / "traj" / "mini.txt").write_text(
        "".join((shared_data / "traj" / "crowds_zara01.txt").read_text().splitlines(True)[:200])
    )
    f = _write(tmp_path, BASE + "replay: {file: traj/mini.txt}\n")
    world = load_scenario(f)
    assert world.replay.count > 0


def test_a_replayed_person_walks_in_instead_of_appearing_out_of_nothing() -> None:
    from wheelchair_assist.sim.loader import walk_in

    dt = 0.1
    xy = np.full((12, 2), np.nan)
    vel = np.full((12, 2), np.nan)
    xy[6:9] = [[1.0, 0.0], [1.1, 0.0], [1.2, 0.0]]  # the recording begins them at row 6, walking at 1 m/s
    vel[6:9] = [1.0, 0.0]
    a, v = walk_in(xy, vel, 3, dt)
    assert np.isnan(a[:3]).all() and np.isnan(a[9:]).all()  # 3 rows before, nothing after
    assert a[3:6] == pytest.approx(np.array([[0.7, 0.0], [0.8, 0.0], [0.9, 0.0]]))
    assert v[3:6] == pytest.approx(np.tile([1.0, 0.0], (3, 1)))
    assert np.array_equal(a[6:9], xy[6:9])  # the recorded rows are untouched
    assert np.isnan(xy[:6]).all()  # and the input too
    # where the recording has the person outside the region they were cut to, they walk in from there
    recorded = xy.copy()
    recorded[4:6] = [[0.5, 0.3], [0.75, 0.2]]
    a2, _ = walk_in(xy, vel, 3, dt, recorded, np.where(np.isfinite(recorded), 1.0, np.nan))
    assert a2[3] == pytest.approx([0.7, 0.0]) and a2[4:6] == pytest.approx(recorded[4:6])
    # a track present from the first row, or no rows to add: as recorded
    first = xy.copy()
    first[0] = [5.0, 5.0]
    a3, _ = walk_in(first, vel, 10, dt)
    assert np.array_equal(a3[0], [5.0, 5.0])  # bridged from where it starts again
    assert a3[1:6] == pytest.approx(np.array([[0.5 + 0.1 * k, 0.0] for k in range(5)]))
    assert walk_in(xy, vel, 0, dt)[0] is xy


def test_a_replayed_person_walks_out_instead_of_vanishing() -> None:
    from wheelchair_assist.sim.loader import walk_out

    dt = 0.1
    xy = np.full((12, 2), np.nan)
    vel = np.full((12, 2), np.nan)
    xy[3:6] = [[1.0, 0.0], [1.1, 0.0], [1.2, 0.0]]  # the recording ends them at row 5, walking at 1 m/s
    vel[3:6] = [1.0, 0.0]
    a, v = walk_out(xy, vel, 3, dt)
    assert np.isnan(a[:3]).all() and np.isnan(a[9:]).all()  # nothing before, 3 rows after
    assert a[6:9] == pytest.approx(np.array([[1.3, 0.0], [1.4, 0.0], [1.5, 0.0]]))
    assert v[6:9] == pytest.approx(np.tile([1.0, 0.0], (3, 1)))
    assert np.array_equal(a[3:6], xy[3:6]) and np.isnan(xy[6:]).all()  # recorded rows and input untouched
    # where the recording has them beyond the region they were cut to, they walk out there
    recorded = xy.copy()
    recorded[6:8] = [[1.25, 0.2], [1.3, 0.4]]
    a2, _ = walk_out(xy, vel, 3, dt, recorded, np.where(np.isfinite(recorded), 1.0, np.nan))
    assert a2[6:8] == pytest.approx(recorded[6:8]) and a2[8] == pytest.approx([1.5, 0.0])
    # past the recording's end (the last row) everyone has left
    late = xy.copy()
    late[9:11] = [[3.0, 0.0], [3.1, 0.0]]
    vel[9:11] = [1.0, 0.0]
    assert np.isnan(walk_out(late, vel, 3, dt)[0][11]).all()
    assert walk_out(xy, vel, 0, dt)[0] is xy


@pytest.mark.parametrize("key", ["walk_in", "walk_out"])
def test_walk_in_and_out_are_checked(tmp_path: Path, key: str) -> None:
    f = _write(tmp_path, BASE + f"replay: {{file: traj/crowds_zara01.txt, {key}: -1}}\n")
    with pytest.raises(ConfigError, match=key):
        load_scenario(f)


def _zara01_with_and_without(shared_data: Path, key: str) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """crowd_zara01's replay as shipped and with ``key`` (walk_in or walk_out, 3 s as shipped) set to 0:
    the control period, who is present in each ``(T, R)`` and the shipped tracks' positions ``(T, R, 2)``."""
    from dataclasses import replace

    from wheelchair_assist.config import from_mapping, read_yaml
    from wheelchair_assist.sim.loader import read_replay, scenario_path
    from wheelchair_assist.sim.schema import ScenarioSpec

    world = load_scenario("crowd_zara01", data_dir=shared_data)
    src = scenario_path("crowd_zara01")
    spec = from_mapping(ScenarioSpec, read_yaml(src)).replay
    assert spec is not None and getattr(spec, key) == 3.0
    bare = read_replay(replace(spec, **{key: 0.0}), src, shared_data, str(src), world.dt, world.steps).tracks
    ours = world.replay
    p0 = np.isfinite(bare.xy).all(axis=2)
    p1 = np.isfinite(ours.xy).all(axis=2)
    assert (p1 | ~p0).all()  # everyone recorded is still there
    return world.dt, p0, p1, ours.xy


@pytest.mark.data
def test_no_replayed_person_of_the_crowd_appears_out_of_nothing(shared_data: Path) -> None:
    """The recording's people appear where it begins them (its camera's edge, its annotation's start);
    with ``walk_in`` (3 s by default) each is there, walking, 3 s before."""
    dt, p0, p1, xy = _zara01_with_and_without(shared_data, "walk_in")
    rows = round(3.0 / dt)
    begins = [(k, i) for i in range(p0.shape[1]) for k in np.flatnonzero(p0[1:, i] & ~p0[:-1, i]) + 1 if k >= rows]
    assert len(begins) > 5
    for k, i in begins:
        assert p1[k - rows : k, i].all()
        step = np.hypot(*np.diff(xy[k - rows : k + 1, i], axis=0).T)
        assert step.max() < 2.5 * dt  # walking in, no jump (< 2.5 m/s)


@pytest.mark.data
def test_no_replayed_person_of_the_crowd_vanishes_where_they_stand(shared_data: Path) -> None:
    """The recording's people end where it ends them (its camera's edge, its annotation's end); with
    ``walk_out`` (3 s by default) each walks on for 3 s more (crowd-s1-002: one ended beside the chair,
    and the empty scan that followed stopped it as a blind laser for 7.8 s)."""
    dt, p0, p1, xy = _zara01_with_and_without(shared_data, "walk_out")
    rows = round(3.0 / dt)
    last = p0.shape[0] - 1
    ends = [(k, i) for i in range(p0.shape[1]) for k in np.flatnonzero(p0[:-1, i] & ~p0[1:, i]) if k + rows < last]
    assert len(ends) > 5
    for k, i in ends:
        assert p1[k : k + rows + 1, i].all()
        step = np.hypot(*np.diff(xy[k : k + rows + 1, i], axis=0).T)
        assert step.max() < 2.5 * dt  # walking out, no jump (< 2.5 m/s)
