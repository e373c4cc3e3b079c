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
