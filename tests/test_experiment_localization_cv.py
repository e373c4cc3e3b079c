"""The localisation thresholds chosen by cross-validation over contiguous blocks of a log."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from perception_helpers import ROOM, synthetic_scan
from wheelchair_assist.config import ConfigError
from wheelchair_assist.experiments import evaluation as ev
from wheelchair_assist.experiments.localization_cv import (
    THRESHOLDS,
    CrossValidation,
    ThresholdGrid,
    contiguous_blocks,
    cross_validate_thresholds,
    localization_cv,
    select_thresholds,
    thresholds_from,
    thresholds_of,
)
from wheelchair_assist.geometry import compose
from wheelchair_assist.perception import GridConfig, build_grid, map_reference
from wheelchair_assist.perception.localization import LocalizerConfig, MapLocalizer

# the reference setting of these tests (not the shipped defaults, which the cross-validation may move)
DEFAULTS = LocalizerConfig(min_fitness=0.5, min_constraint=0.05, weak_direction=0.15, max_jump=0.25, max_turn=0.35)


@given(st.integers(2, 12), st.integers(0, 200))
def test_blocks_partition_the_scans_in_order(folds: int, extra: int) -> None:
    n = 2 * folds + extra
    blocks = contiguous_blocks(n, folds)
    assert len(blocks) == folds
    assert [i for b in blocks for i in b] == list(range(n))  # every scan once, in order
    sizes = [len(b) for b in blocks]
    assert min(sizes) >= 2 and max(sizes) - min(sizes) <= 1


def test_blocks_need_two_folds_and_two_scans_each() -> None:
    with pytest.raises(ConfigError, match="at least 2 folds"):
        contiguous_blocks(10, 1)
    with pytest.raises(ConfigError, match="too few"):
        contiguous_blocks(9, 5)


def test_grid_candidates_and_parsing() -> None:
    grid = ThresholdGrid()
    cands = grid.candidates(LocalizerConfig(weak_direction=0.2))
    assert len(cands) == 3**4 and len(set(cands)) == 81
    assert replace(LocalizerConfig(), weak_direction=0.2) in cands  # the default grid is around the defaults
    assert all(c.weak_direction == 0.2 for c in cands)
    g = ThresholdGrid.parse(["max_jump=0.1,0.2", "min_fitness = 0.3"])
    assert g.max_jump == (0.1, 0.2) and g.min_fitness == (0.3,) and g.max_turn == ThresholdGrid().max_turn
    with pytest.raises(ConfigError, match="did you mean 'max_jump'"):
        ThresholdGrid.parse(["max_jmp=0.1"])
    with pytest.raises(ConfigError, match="expected numbers"):
        ThresholdGrid.parse(["max_jump=0.1,x"])
    with pytest.raises(ConfigError, match="NAME=V1"):
        ThresholdGrid.parse(["max_jump"])
    with pytest.raises(ConfigError, match="at least one value"):
        ThresholdGrid(max_turn=())
    with pytest.raises(ConfigError, match="repeats"):
        ThresholdGrid(max_turn=(0.2, 0.2))
    with pytest.raises(ConfigError, match="min_fitness"):
        ThresholdGrid(min_fitness=(1.5,)).candidates(DEFAULTS)
    assert thresholds_from(["min_fitness=0.5", "max_jump=0.3"]) == replace(
        LocalizerConfig(), min_fitness=0.5, max_jump=0.3
    )
    assert thresholds_from([]) == LocalizerConfig()
    with pytest.raises(ConfigError, match="one value"):
        thresholds_from(["max_jump=0.3,0.4"])


def test_selection_takes_the_lowest_and_breaks_ties_toward_the_defaults() -> None:
    cands = ThresholdGrid(min_fitness=(0.4, 0.5), max_jump=(0.15, 0.25), min_constraint=(0.05,), max_turn=(0.35,))
    c = cands.candidates(DEFAULTS)  # (0.4, .15), (0.4, .25), (0.5, .15), (0.5, .25) = the defaults
    assert thresholds_of(c[3]) == thresholds_of(DEFAULTS)
    assert select_thresholds(c, np.array([0.10, 0.20, 0.30, 0.40]), DEFAULTS, tie_m=0.0) == 0
    # within the tie: the defaults, even when listed last
    assert select_thresholds(c, np.array([0.1000, 0.1005, 0.1009, 0.1008]), DEFAULTS, tie_m=1e-3) == 3
    # tied without the defaults: the fewest thresholds changed (one, not two)
    assert select_thresholds(c, np.array([0.1, 0.1, 0.1, 0.5]), DEFAULTS, tie_m=1e-3) == 1
    with pytest.raises(ValueError, match="NaN"):
        select_thresholds(c, np.array([0.1, np.nan, 0.1, 0.1]), DEFAULTS)


def test_the_held_out_block_never_chooses_and_is_scored_alone() -> None:
    """A candidate that is best only because of one block wins every fold but the one holding that
    block out; test seeds are used only on the held-out block, for the chosen setting and the defaults."""
    grid = ThresholdGrid(min_fitness=(0.4, 0.5), min_constraint=(0.05,), max_jump=(0.25,), max_turn=(0.35,))
    c = grid.candidates(DEFAULTS)
    other = c[0]  # min_fitness 0.4; c[1] is the defaults
    folds, test = 5, (7, 8)
    cv = CrossValidation(folds, (0, 1), test, grid)
    calls: list[tuple[float, int, int]] = []

    def score(cfg: LocalizerConfig, block: int, seed: int) -> float:
        calls.append((cfg.min_fitness, block, seed))
        if seed in test:  # would make "other" win everywhere, were it used to choose
            return 0.01 * block + (0.0 if cfg == other else 5.0) + 1e-3 * seed
        if cfg == other:
            return 0.0 if block == 2 else 1.2  # mean over four blocks with block 2: 0.9 < 1.0
        return 1.0

    r = cross_validate_thresholds(score, DEFAULTS, cv)
    chosen = [f["chosen"]["min_fitness"] for f in r["folds"]]
    assert chosen == [0.4, 0.4, 0.5, 0.4, 0.4]
    assert all(f["chosen"] in [thresholds_of(x) for x in c] for f in r["folds"])
    assert r["folds"][2]["chosen_is_defaults"] and r["folds"][2]["train_ate_chosen_m"] == pytest.approx(1.0)
    assert r["folds"][0]["train_ate_chosen_m"] == pytest.approx(0.9)
    assert r["folds"][0]["train_ate_defaults_m"] == pytest.approx(1.0)
    for f in r["folds"]:
        k, mf = f["fold"], f["chosen"]["min_fitness"]
        expect = np.mean([0.01 * k + (0.0 if mf == 0.4 else 5.0) + 1e-3 * s for s in test])
        assert f["heldout_ate_chosen_m"] == pytest.approx(expect)
        assert f["heldout_ate_defaults_m"] == pytest.approx(np.mean([0.01 * k + 5.0 + 1e-3 * s for s in test]))
    test_calls = {(mf, b) for mf, b, s in calls if s in test}
    assert test_calls == {(0.4, k) for k in (0, 1, 3, 4)} | {(0.5, k) for k in range(folds)}
    assert len(calls) == len(set(calls)) == r["replays"]  # each replay once
    assert r["majority"] == thresholds_of(other) and r["majority_folds"] == 4 and not r["majority_is_defaults"]
    assert r["chosen_values"]["min_fitness"] == {"0.4": 4, "0.5": 1}
    table = {e["thresholds"]["min_fitness"]: e["per_block"] for e in r["selection_ate_per_candidate_m"]}
    assert table == {0.4: [1.2, 1.2, 0.0, 1.2, 1.2], 0.5: [1.0] * 5}
    assert r["mean_heldout_ate_chosen_m"] == pytest.approx(np.mean([f["heldout_ate_chosen_m"] for f in r["folds"]]))
    # a flat score: every fold keeps the defaults
    flat = cross_validate_thresholds(lambda cfg, b, s: 0.05, DEFAULTS, cv)
    assert flat["majority_is_defaults"] and all(f["chosen_is_defaults"] for f in flat["folds"])
    with pytest.raises(ConfigError, match="overlap"):
        CrossValidation(selection_seeds=(0, 1), test_seeds=(1, 2))
    with pytest.raises(ConfigError, match=">= 0"):
        CrossValidation(selection_seeds=(-1,))
    with pytest.raises(ConfigError, match="at least 2 folds"):
        CrossValidation(folds=1)
    assert CrossValidation(selection_seeds=[3, 4]).selection_seeds == (3, 4)  # type: ignore[arg-type]


def _room_log(n: int = 32) -> tuple[list, np.ndarray]:  # type: ignore[type-arg]
    truth = [np.array([0.0, 0.0, 0.0])]
    for _ in range(n - 1):
        truth.append(compose(truth[-1], np.array([0.12, 0.0, 0.1])))
    poses = np.array(truth)
    rng = np.random.default_rng(3)
    scans = [synthetic_scan(walls=ROOM, pose=p, n_beams=360, noise=0.005, rng=rng) for p in poses]
    return scans, poses


def test_localization_cv_on_a_synthetic_log_is_reproducible_and_scores_each_block_alone() -> None:
    scans, truth = _room_log()
    full = [synthetic_scan(walls=ROOM, pose=p, n_beams=540, fov=2 * np.pi - 0.01) for p in truth[::4]]
    ref = map_reference(build_grid(full, truth[::4], GridConfig(resolution=0.05)))
    # a fitness bar of 0.999 or a constraint bar of 0.9 refuses every match: the odometry alone
    grid = ThresholdGrid(min_fitness=(0.5, 0.999), min_constraint=(0.05, 0.9), max_jump=(0.01, 0.25), max_turn=(0.35,))
    drift = ev.OdometryDrift(trans_noise=0.1, scale_bias=0.2, heading_bias=0.15)
    cv = CrossValidation(4, (0,), (5,), grid)
    r = localization_cv(scans, truth, ref, cv, defaults=DEFAULTS, drift=drift)
    again = localization_cv(scans, truth, ref, cv, defaults=DEFAULTS, drift=drift)
    r.pop("seconds")
    again.pop("seconds")
    assert json.dumps(r, sort_keys=True) == json.dumps(again, sort_keys=True)  # same seeds, same report
    assert [tuple(f["block"]) for f in r["folds"]] == [(0, 8), (8, 16), (16, 24), (24, 32)]
    cands = [thresholds_of(c) for c in grid.candidates(DEFAULTS)]
    for f in r["folds"]:
        assert f["chosen"] in cands
        assert f["chosen"]["min_fitness"] == 0.5 and f["chosen"]["min_constraint"] == 0.05
        assert f["heldout_ate_chosen_m"] <= f["heldout_ate_odometry_m"]
        # the held-out score is a replay of that block alone, from its true start, with the test seed
        a, b = f["block"]
        odom = drift.odometry(truth[a:b], np.random.default_rng([5, f["fold"]]))
        est, _ = ev.replay_localization(MapLocalizer(ref, DEFAULTS), scans[a:b], odom, truth[a])
        assert f["heldout_ate_defaults_m"] == ev.trajectory_errors(est, truth[a:b])["ate_rmse_m"]
    mean_odometry = np.mean([f["heldout_ate_odometry_m"] for f in r["folds"]])
    assert r["mean_heldout_ate_chosen_m"] < 0.6 * mean_odometry
    assert r["majority_is_defaults"] and r["scans"] == 32 and set(r["defaults"]) == set(THRESHOLDS)
    # other test seeds: other held-out numbers, the same choices
    other = localization_cv(scans, truth, ref, CrossValidation(4, (0,), (6,), grid), defaults=DEFAULTS, drift=drift)
    assert [f["chosen"] for f in other["folds"]] == [f["chosen"] for f in r["folds"]]
    assert [f["heldout_ate_defaults_m"] for f in other["folds"]] != [f["heldout_ate_defaults_m"] for f in r["folds"]]


def test_eval_localization_cv_command_on_aces(
    shared_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from wheelchair_assist.cli import main

    log = str(shared_data / "scanmatch" / "aces-corrected.log.gz")
    one = ["--grid", "min_fitness=0.5", "--grid", "min_constraint=0.05", "--grid", "max_turn=0.35"]
    args = ["eval", "localization-cv", log, "--folds", "4", "--seeds", "0", "--test-seeds", "9", *one]
    assert main([*args, "--grid", "max_jump=0.25,0.4", "--json", str(tmp_path / "cv.json")]) == 0
    r = json.loads((tmp_path / "cv.json").read_text())
    assert r["scans"] == 440 and r["candidates"] == 2 and r["map"] == "built from the log"
    assert [f["block"] for f in r["folds"]] == [[0, 110], [110, 220], [220, 330], [330, 440]]
    for f in r["folds"]:
        assert f["chosen"]["max_jump"] in (0.25, 0.4)
        assert f["heldout_ate_chosen_m"] < f["heldout_ate_odometry_m"]
        # a tie on the training blocks keeps the defaults
        if f["train_ate_chosen_m"] == f["train_ate_defaults_m"]:
            assert f["chosen_is_defaults"]
    assert "held-out ATE" in capsys.readouterr().out
    assert main([*args, "--grid", "max_jmp=0.25"]) == 2
    assert main([*args, "--test-seeds", "0"]) == 2
