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


def test_eval_legs_reproduces_the_models_held_out_scores(shared_data: Path, tmp_path: Path) -> None:
    bag = shared_data / "legs" / "leg_tracker_positive_2_extracted.bag"
    r = _run(["eval", "legs", str(bag)], tmp_path / "l.json")
    assert {"precision", "recall", "f1", "false_people_per_scan"} <= set(r)
    assert r["bags"][0]["held_out_only"] and r["positive_scans"] == 24
    meta = default_classifier().metadata["held_out"]
    assert r["precision"] == pytest.approx(meta["precision"]) and r["recall"] == pytest.approx(meta["recall"])
    rule = _run(["eval", "legs", str(bag), "--classifier", "rule", "--split", "held-out"], tmp_path / "r.json")
    assert rule["positive_scans"] == 24 and rule["classifier"] == "rule"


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
    r = _run(["eval", "tracking", str(bag), "--classifier", "rule", "--max-seconds", "25"], tmp_path / "o.json")
    assert r["ground_truth_positions"] > 150
    assert r["recall"] > 0.9 and r["id_switches"] <= 1
    assert r["realtime_factor"] > 10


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
    assert main(["eval", "scanmatch", str(csm)]) == 2
    assert "true pose" in capsys.readouterr().err


def test_eval_option_errors_are_one_line(shared_data: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = shared_data / "legs" / "leg_tracker_positive_2_extracted.bag"
    assert main(["eval", "tracking", str(bag), "--gt-frame", "fixed"]) == 2
    assert "--odom-topic" in capsys.readouterr().err
    assert main(["eval", "tracking", str(bag)]) == 2  # this bag has no /scan_base2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "/scan_base2" in err and "/training_scan" in err
