"""The omniscient reachability check (``wheelchair-assist oracle``): kernels, scenes and the command."""

from __future__ import annotations

import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from wheelchair_assist.cli import main
from wheelchair_assist.experiments.oracle import disc_mask, oracle, people_exact, reach, stamp_discs
from wheelchair_assist.experiments.suite import trial_seed
from wheelchair_assist.sim.families import build_scene, generate_scene
from wheelchair_assist.sim.world import World


@given(st.floats(0.05, 2.0), st.floats(0.02, 0.3))
def test_disc_mask_holds_the_cells_closer_than_the_radius(radius: float, cell: float) -> None:
    m = disc_mask(radius, cell)
    k = m.shape[0] // 2
    assert m.shape == (2 * k + 1, 2 * k + 1) and m[k, k]
    i, j = np.nonzero(m)
    assert (np.hypot(i - k, j - k) * cell < radius).all()
    assert m.sum() == (np.hypot(*np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1))) * cell < radius).sum()


def test_stamp_discs_clips_at_the_grid_edge() -> None:
    mask = disc_mask(0.15, 0.1)  # the cell and its 8 neighbours (the diagonal ones 0.141 m away)
    assert mask.sum() == 9
    occ = stamp_discs((5, 4), np.zeros(2), 0.1, np.array([[0.0, 0.0], [0.41, 0.2], [9.0, 9.0]]), mask)
    assert occ[:2, :2].all() and occ.sum() == 4 + 6  # the corner disc clipped to 4, the edge one to 6
    with pytest.raises(ValueError, match="> 0"):
        disc_mask(0.0, 0.1)


def _corridor(steps: int, blocked: dict[int, np.ndarray] | None = None) -> list[np.ndarray]:
    frames = []
    for k in range(1, steps + 1):
        free = np.ones((30, 5), dtype=bool)
        if blocked and k in blocked:
            free &= ~blocked[k]
        frames.append(free)
    return frames


def test_reach_in_an_empty_corridor_takes_one_step_a_cell() -> None:
    goal = np.zeros((30, 5), dtype=bool)
    goal[29, 2] = True
    got = reach(_corridor(100), np.ones((30, 5), dtype=bool), (0, 2), goal, 100)
    assert (got.strict, got.waiting) == (29, 29)
    assert reach(_corridor(100), np.ones((30, 5), dtype=bool), (0, 2), goal, 20).strict is None  # too short


def test_reach_waits_for_a_door_to_open() -> None:
    barrier = np.zeros((30, 5), dtype=bool)
    barrier[10] = True
    goal = np.zeros((30, 5), dtype=bool)
    goal[29, 2] = True
    got = reach(_corridor(100, dict.fromkeys(range(1, 20), barrier)), np.ones((30, 5), dtype=bool), (0, 2), goal, 100)
    assert (got.strict, got.waiting) == (39, 39)  # through at step 20, then 19 cells more


def test_a_line_of_people_walking_at_the_chair_blocks_it_unless_it_may_wait() -> None:
    # A full-width line 3 cells deep walks from i = 20 to i = 0, one cell a step: the chair cannot get
    # round it, and with no contact allowed it is caught; allowed to wait, it is walked through and goes on.
    # (3 cells: deeper than the chair and the line close in a step, as a person's disc is in a scene.)
    blocked = {}
    for k in range(1, 21):
        line = np.zeros((30, 5), dtype=bool)
        line[max(0, 20 - k) : 23 - k] = True
        blocked[k] = line
    goal = np.zeros((30, 5), dtype=bool)
    goal[29, 2] = True
    got = reach(_corridor(100, blocked), np.ones((30, 5), dtype=bool), (0, 2), goal, 100)
    assert got.strict is None and got.waiting is not None and got.waiting >= 29


def test_oracle_on_a_turn_scene_is_bounded_by_the_straight_line() -> None:
    spec = generate_scene("turn", 0, 1)
    world = build_scene(spec)
    r = oracle(world, trial_seed(1, "turn", 0, 0), 0.5)
    assert not r.exact and not people_exact(world)  # simulated people: their future if the chair were absent
    assert r.arrival_s is not None and r.arrival_waiting_s is not None
    assert r.arrival_waiting_s <= r.arrival_s <= r.timeout_s
    # 8 directions: at most sqrt(2) times faster than the speed along the straight line (less the tolerance).
    assert r.arrival_s >= (r.straight_line_m - world.goal_tolerance) / (math.sqrt(2.0) * 0.5) - 1e-9
    # The way drawn is a way: from the start to the goal, a cell (or a diagonal) a step at most.
    way = r.way
    assert way is not None and way[-1, 0] == pytest.approx(r.arrival_s)
    assert np.hypot(*(way[0, 1:] - world.chair_start[:2])) <= r.cell
    assert np.hypot(*(way[-1, 1:] - world.chair_goal[:2])) <= world.goal_tolerance + 1e-9
    assert (np.hypot(*np.diff(way[:, 1:], axis=0).T) <= math.sqrt(2.0) * r.cell + 1e-9).all()
    with pytest.raises(ValueError, match="speed"):
        oracle(world, 0, 0.0)


def test_backtrack_finds_a_way_through_the_opening() -> None:
    from wheelchair_assist.experiments.oracle import backtrack

    barrier = np.zeros((30, 5), dtype=bool)
    barrier[10, :4] = True  # a wall with a gap at j = 4
    goal = np.zeros((30, 5), dtype=bool)
    goal[29, 0] = True
    frames = _corridor(100, dict.fromkeys(range(1, 101), barrier))
    history: list[np.ndarray] = []
    got = reach(frames, np.ones((30, 5), dtype=bool), (0, 0), goal, 100, history)
    assert got.strict is not None
    cells = backtrack(history[: got.strict + 1], goal)
    assert cells[0] == (0, 0) and cells[-1] == (29, 0) and len(cells) == got.strict + 1
    assert all(max(abs(a[0] - b[0]), abs(a[1] - b[1])) <= 1 for a, b in itertools.pairwise(cells))
    assert (10, 4) in cells and not any(barrier[c] for c in cells)


def _crowd_009(data: Path) -> World:
    """crowd-s1-009: it timed out under every sharing policy in the 40-scene run."""
    return build_scene(generate_scene("crowd", 9, 1, data_dir=data), data)


def test_the_crowds_timeouts_had_a_way_through(shared_data: Path) -> None:
    # crowd-s1-009's replayed people do not react, so the oracle's answer is exact: at the plans'
    # 0.4 m/s there is a way with no contact.
    r = oracle(_crowd_009(shared_data), trial_seed(1, "crowd", 9, 0), 0.4)
    assert r.exact
    assert r.arrival_s == pytest.approx(30.5)


def test_oracle_command_checks_a_suites_failures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    doc = {
        "suite": {"seed": 1, "users": ["none", "right-weak"]},
        "per_trial": [
            {"family": "turn", "scene": 0, "trial": 0, "seed": trial_seed(1, "turn", 0, 0), "policy": "proposed",
             "outcome": "timeout"},
            {"family": "turn", "scene": 1, "trial": 0, "seed": trial_seed(1, "turn", 1, 0), "policy": "proposed",
             "outcome": "success"},
        ],
    }  # fmt: skip
    f = tmp_path / "suite.json"
    f.write_text(json.dumps(doc))
    out = tmp_path / "oracle.json"
    plots = tmp_path / "plots"
    assert main(["oracle", "--from", str(f), "--speed", "0.5", "--json", str(out), "--plot", str(plots)]) == 0
    text = capsys.readouterr().out
    assert (plots / "turn-s1-000.png").stat().st_size > 10_000
    assert "| turn-s1-000 | proposed: timeout |" in text and "turn-s1-001" not in text
    rows = json.loads(out.read_text())
    assert len(rows) == 1 and rows[0]["speed"] == 0.5 and rows[0]["arrival_s"] is not None
    assert main(["oracle", "--from", str(f), "--policy", "uniform"]) == 2
    assert "no trial of policy 'uniform'" in capsys.readouterr().err
    assert main(["oracle", "--families", "turn", "--only", "0", "--seed", "1", "--speed", "-1"]) == 2
    assert "speed must be" in capsys.readouterr().err


def test_the_predictive_grid_chair_on_a_turn_scene() -> None:
    # Knowing only the present, the grid chair still gets round the corner; its track is a track: from
    # the start to the goal, a cell (or a diagonal) a step, and its caused contacts are among its contacts.
    from wheelchair_assist.experiments.oracle import predictive_oracle

    spec = generate_scene("turn", 0, 1)
    world = build_scene(spec)
    r = predictive_oracle(world, trial_seed(1, "turn", 0, 0), 0.5)
    assert r.arrival_s is not None and r.arrival_s <= r.timeout_s
    straight = float(np.hypot(*(world.chair_goal[:2] - world.chair_start[:2])))
    assert r.arrival_s >= (straight - world.goal_tolerance) / (math.sqrt(2.0) * 0.5) - 1e-9
    tr = r.track
    assert tr[0, 0] == 0.0 and np.allclose(tr[0, 1:], world.chair_start[:2])
    assert tr[-1, 0] == pytest.approx(r.arrival_s)
    assert np.hypot(*(tr[-1, 1:] - world.chair_goal[:2])) <= world.goal_tolerance + 1e-9
    assert (np.hypot(*np.diff(tr[:, 1:], axis=0).T) <= math.sqrt(2.0) * r.cell + 1e-9).all()
    assert 0 <= r.caused <= r.contacts
    assert r.as_dict()["margin"] == 0.2 and len(r.as_dict()["track"]) == tr.shape[0]
    for bad in ({"margin": -0.1}, {"horizon": 0.0}, {"window": 0.0}):
        with pytest.raises(ValueError, match="margin"):
            predictive_oracle(world, 0, 0.5, **bad)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="speed"):
        predictive_oracle(world, 0, math.nan)


def test_knowing_only_the_present_a_grid_chair_crosses_crowd_009(shared_data: Path) -> None:
    # A grid chair that replans every step on the people's positions and velocities now (what the
    # assistant knows), 0.2 m off them, crosses crowd-s1-009 at a user's 0.8 m/s in 17.3 s without
    # touching anyone: the information was enough.
    from wheelchair_assist.experiments.oracle import predictive_oracle

    r = predictive_oracle(_crowd_009(shared_data), trial_seed(1, "crowd", 9, 0), 0.8)
    assert r.exact
    assert r.arrival_s == pytest.approx(17.3)
    assert (r.contacts, r.caused) == (0, 0)


def test_oracle_command_predictive(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "predictive.json"
    plots = tmp_path / "plots"
    args = ["oracle", "--families", "turn", "--only", "0", "--seed", "1", "--speed", "0.5", "--predictive"]
    assert main([*args, "--margin", "0.1", "--json", str(out), "--plot", str(plots)]) == 0
    text = capsys.readouterr().out
    assert "| contacts (caused) |" in text and "| turn-s1-000 |  | 0.5 m/s | 0.1 m | 10 s |" in text
    rows = json.loads(out.read_text())
    assert len(rows) == 1 and rows[0]["margin"] == 0.1 and rows[0]["arrival_s"] is not None
    assert (plots / "turn-s1-000.png").stat().st_size > 10_000
    assert main([*args, "--margin", "-1"]) == 2
    assert "margin" in capsys.readouterr().err
    assert main(["oracle", "--families", "turn", "--only", "0", "--seed", "1", "--horizon", "5"]) == 2
    assert "add --predictive" in capsys.readouterr().err


def test_the_predictive_chair_with_the_real_chairs_motions_on_a_turn_scene() -> None:
    # The kinematic predictive chair (the space-time lattice, the chair's limits, no guard) gets round the
    # corner too; its track never moves faster than its top speed allows, and it ends at the goal.
    from wheelchair_assist.experiments.oracle import kinematic_oracle

    world = build_scene(generate_scene("turn", 0, 1))
    r = kinematic_oracle(world, trial_seed(1, "turn", 0, 0), 0.5)
    assert r.arrival_s is not None and r.arrival_s <= r.timeout_s
    straight = float(np.hypot(*(world.chair_goal[:2] - world.chair_start[:2])))
    assert r.arrival_s >= (straight - world.goal_tolerance) / 0.5 - 1e-9
    tr = r.track
    assert tr[0, 0] == 0.0 and np.allclose(tr[0, 1:], world.chair_start[:2])
    assert tr[-1, 0] == pytest.approx(r.arrival_s)
    assert np.hypot(*(tr[-1, 1:] - world.chair_goal[:2])) <= world.goal_tolerance + 1e-9
    assert (np.hypot(*np.diff(tr[:, 1:], axis=0).T) <= 0.5 * world.dt + 1e-9).all()
    assert 0 <= r.caused <= r.contacts and r.cell == 0.0
    for bad in ({"speed": 0.0}, {"replan": 0.0}):
        with pytest.raises(ValueError, match="must be > 0"):
            kinematic_oracle(world, 0, **bad)  # type: ignore[arg-type]


def test_oracle_command_kinematic(capsys: pytest.CaptureFixture[str]) -> None:
    args = ["oracle", "--families", "turn", "--only", "0", "--seed", "1", "--speed", "0.5"]
    assert main([*args, "--predictive", "--kinematic"]) == 0
    assert "| turn-s1-000 |  | 0.5 m/s | 0.1 m | 8 s |" in capsys.readouterr().out
    assert main([*args, "--kinematic"]) == 2
    assert "add --predictive" in capsys.readouterr().err
    assert main([*args, "--predictive", "--kinematic", "--margin", "0.2"]) == 2
    assert "the lattice's" in capsys.readouterr().err
