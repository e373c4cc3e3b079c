"""``wheelchair-assist eval ...``: the four evaluations end to end, their JSON keys and numbers."""

from __future__ import annotations

import gzip
import json
from pathlib import Path

import pytest

from test_io_rosbag import write_following_bag
from wheelchair_assist.cli import main
from wheelchair_assist.perception import default_classifier

METRICS = {"median_trans_m", "median_rot_deg", "success_rate", "ms_per_pair"}


def _run(args: list[str], out: Path) -> dict:  # type: ignore[type-arg]
    assert main([*args, "--json", str(out)]) == 0
    return json.loads(out.read_text())  # type: ignore[no-any-return]


def test_eval_groups(shared_data: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    traj = shared_data / "traj"
    r = _run(["eval", "groups", str(traj / "crowds_zara01.txt"), str(traj / "zara01_groups.txt")], tmp_path / "g.json")
    assert {"precision", "recall", "f1"} <= set(r)
    assert r["f1"] == pytest.approx(0.840, abs=0.002)
    assert "F1" in capsys.readouterr().out


def test_eval_scanmatch_with_peers(shared_data: Path, tmp_path: Path) -> None:
    with gzip.open(shared_data / "scanmatch" / "aces-corrected.log.gz", "rt") as fh:
        lines = [ln for ln in fh if ln.startswith("FLASER")][:31]
    log = tmp_path / "aces30.log"
    log.write_text("".join(lines))
    r = _run(["eval", "scanmatch", str(log), "--peers"], tmp_path / "s.json")
    assert r["pairs"] == 30 and r["seed"] == 0
    assert METRICS <= set(r["ours"])
    assert set(r["peers"]) == {"kiss-icp", "small-gicp"}
    for m in r["peers"].values():
        assert METRICS <= set(m)
    assert r["ours"]["success_rate"] >= 0.6
    assert r["ours"]["median_trans_m"] < r["initial_guess"]["median_trans_m"] / 2
    # the same seed gives the same guesses, hence the same numbers
    again = _run(["eval", "scanmatch", str(log)], tmp_path / "s2.json")
    assert again["ours"]["median_trans_m"] == r["ours"]["median_trans_m"]
    assert again["peers"] == {}


def test_eval_legs_marks_the_bags_the_model_was_trained_on(shared_data: Path, tmp_path: Path) -> None:
    bag = shared_data / "legs" / "leg_tracker_positive_2_extracted.bag"
    r = _run(["eval", "legs", str(bag)], tmp_path / "l.json")
    assert {"precision", "recall", "f1", "false_people_per_scan", "people_recall"} <= set(r)
    # the shipped model was trained on every leg_tracker bag: a training score, left out of the pool
    (b,) = r["bags"]
    assert b["trained_on"] and b["positive_scans"] == 83 and r["positive_scans"] == 0
    assert b["recall"] > 0.8  # (a training score says little; train_legs cv gives the held-out ones)
    meta = default_classifier().metadata
    assert r["leg_threshold"] == pytest.approx(meta["threshold"])
    assert r["person_threshold"] == pytest.approx(meta["person_threshold"])
    rule = _run(["eval", "legs", str(bag), "--classifier", "rule"], tmp_path / "r.json")
    assert rule["positive_scans"] == 83 and rule["classifier"] == "rule" and not rule["bags"][0]["trained_on"]
    assert 0.0 < rule["precision"] < 0.3 < rule["recall"]


def test_eval_scanmatch_recasts_a_log_without_true_poses(shared_data: Path, tmp_path: Path) -> None:
    log = shared_data / "scanmatch" / "csm_stallo2.log"
    r = _run(["eval", "scanmatch", str(log), "--recast", "5"], tmp_path / "c.json")
    assert r["pairs"] == 10 and "re-cast" in r["pair_source"]
    assert r["ours"]["success_rate"] >= 0.9 and r["ours"]["median_trans_m"] < 0.01


def test_eval_velocity_on_simulated_walkers(tmp_path: Path) -> None:
    args = ["eval", "velocity", "--seconds", "12", "--walkers", "2", "--standing", "1"]
    # the tracker's velocities and headings, on the geometry-only model's legs (it pairs a standing
    # person's legs from the first scans; the default's are below)
    r = _run([*args, "--classifier", "model"], tmp_path / "v.json")
    assert r["found"] > 0.6 and r["matched"] > 100 and r["found_standing"] > 0.4
    assert r["velocity_error_median_mps"] < 0.25 and r["velocity_error_p90_mps"] < 0.8
    assert r["heading_error_walking_median_deg"] < 20.0
    assert r["facing_line_error_standing_median_deg"] < 20.0  # the line across the legs; its sign is a guess
    # the model with displacement features finds the walkers, and takes a person who never moves for furniture
    moving = _run([*args, "--classifier", "motion"], tmp_path / "m.json")
    assert moving["found_walking"] > 0.75 and moving["found_standing"] < 0.2
    assert moving["velocity_error_median_mps"] < 0.25
    # the default (combined) sees the standing person the motion model misses
    both = _run(args, tmp_path / "c.json")
    assert both["classifier"] == "combined"
    assert both["found_standing"] > moving["found_standing"] + 0.3 and both["found_walking"] > 0.75
    assert both["velocity_error_median_mps"] < 0.25 and both["heading_error_walking_median_deg"] < 20.0


def test_eval_walls_puts_a_standing_person_in_front_of_walls(tmp_path: Path) -> None:
    r = _run(["eval", "walls", "--classifier", "rule", "--scans", "20"], tmp_path / "w.json")
    gaps = [g["gap_m"] for g in r["gaps"]]
    assert gaps == [0.3, 0.5, 1.0, 1.5, 2.0, 3.0, None]  # None: no wall within the laser's range
    assert all(g["found"] >= 0.85 for g in r["gaps"])  # the rule looks at the legs' shape only
    assert all(0.0 <= g["leg_probability_median"] <= 1.0 for g in r["gaps"])
    again = _run(["eval", "walls", "--classifier", "rule", "--scans", "20"], tmp_path / "w2.json")
    assert again["gaps"] == r["gaps"]  # seeded
    assert main(["eval", "walls", "--distance", "0.1"]) == 2


def test_eval_tracking_with_odometry_on_a_synthetic_bag(tmp_path: Path) -> None:
    bag = tmp_path / "follow.bag"
    write_following_bag(bag, seconds=8.0)
    base = ["eval", "tracking", str(bag), "--scan-topic", "/scan", "--gt-topic", "/truth", "--classifier", "rule"]
    r = _run([*base, "--odom-topic", "/odom", "--gt-frame", "fixed"], tmp_path / "t.json")
    assert {"recall", "id_switches", "realtime_factor"} <= set(r)
    assert r["recall"] > 0.9 and r["id_switches"] == 0 and r["frame"] == "odometry"
    # without odometry the tracks stay in the robot frame and miss the truth given in the odometry frame
    lost = _run([*base, "--gt-frame", "sensor"], tmp_path / "t2.json")
    assert lost["recall"] < 0.2


def test_eval_tracking_on_the_outdoor_bag_start(shared_data: Path, tmp_path: Path) -> None:
    bag = shared_data / "legs" / "leg_tracker_benchmarks_person_following_outdoor_1.bag.zip"
    # the default detector confirms the person later than the geometry-only model: 72.7% of the first
    # 25 s, 87.7% of the first 60 s (the whole bag: 98.5%, README)
    r = _run(["eval", "tracking", str(bag), "--max-seconds", "60"], tmp_path / "o.json")
    assert r["ground_truth_positions"] > 400 and r["classifier"] == "combined"
    assert r["recall"] > 0.85 and r["id_switches"] <= 1
    assert r["realtime_factor"] > 10
    shape = _run(["eval", "tracking", str(bag), "--classifier", "model", "--max-seconds", "25"], tmp_path / "m.json")
    assert shape["recall"] > 0.9 and shape["id_switches"] <= 1 and shape["realtime_factor"] > 10
    rule = _run(["eval", "tracking", str(bag), "--classifier", "rule", "--max-seconds", "25"], tmp_path / "p.json")
    assert rule["recall"] > 0.9


def test_eval_errors_are_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "missing.bag"
    assert main(["eval", "legs", str(missing)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and str(missing) in err
    log = tmp_path / "x.log"
    log.write_text("FLASER 2 1 1 0 0 0 0 0 0 1 h 1\nFLASER 2 1 1 0 0 0 0 0 0 1 h 1\n")
    assert main(["eval", "scanmatch", str(log)]) == 0  # two scans with poses: one pair
    csm = tmp_path / "c.log"
    csm.write_text('{"nrays": 2, "theta": [0, 1], "readings": [1, 1], "odometry": [0, 0, 0]}')
    assert main(["eval", "scanmatch", str(csm), "--recast", "0"]) == 2
    assert "no true poses" in capsys.readouterr().err


def test_eval_option_errors_are_one_line(shared_data: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = shared_data / "legs" / "leg_tracker_positive_2_extracted.bag"
    assert main(["eval", "tracking", str(bag), "--gt-frame", "fixed"]) == 2
    assert "--odom-topic" in capsys.readouterr().err
    assert main(["eval", "tracking", str(bag)]) == 2  # this bag has no /scan_base2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "/scan_base2" in err and "/training_scan" in err
