"""End to end: a short recorded session, `learn` from the recordings, then `run` and `habits evaluate`
with the profile, through the command line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from wheelchair_assist.cli import main
from wheelchair_assist.learning import load_profile

# Two rooms joined by a 1.5 m door; the user drives between a place in each.
TWO_ROOMS = {
    "name": "two_rooms",
    "world": {
        "walls": [
            {"name": "outer", "points": [[0, 0], [8, 0], [8, 4], [0, 4]], "closed": True},
            {"name": "wall_low", "points": [[4, 0], [4, 1.25]]},
            {"name": "wall_high", "points": [[4, 2.75], [4, 4]]},
        ]
    },
    "roadmap": {"nodes": [{"name": "a", "at": [2.5, 2.0]}, {"name": "b", "at": [5.5, 2.0]}], "edges": [["a", "b"]]},
    "places": [
        {"name": "left", "pose": [1.0, 2.0, 3.1416], "node": "a", "weight": 1.0},
        {"name": "right", "pose": [7.0, 2.0, 0.0], "node": "b", "weight": 1.0},
    ],
    "chair": {"start": [1.0, 2.0, 0.0], "route": [[1.0, 2.0], [7.0, 2.0]], "goal_tolerance": 0.25},
    "user": {"impairment": "right-weak", "omega_th": -0.2},
    "sim": {"timeout": 30.0},
}


def test_learn_from_recordings_then_run_with_the_profile(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    scenario = tmp_path / "two_rooms.yaml"
    scenario.write_text(yaml.safe_dump(TWO_ROOMS), encoding="utf-8")
    logs = tmp_path / "logs"
    common = ["--planner", "direct", "--workers", "1", "--seed", "2"]
    assert main(["habits", "simulate", str(scenario), "--trips", "6", "--out", str(logs), *common]) == 0
    session = json.loads((logs / "session.json").read_text())
    assert len(session["trips"]) == 6 and len(list(logs.glob("trip_*"))) == 6
    config = tmp_path / "learn.yaml"
    config.write_text("iterations: 5\n", encoding="utf-8")
    profile_path = tmp_path / "me.yaml"
    code = main(
        [
            "learn",
            str(logs),
            "--map",
            str(scenario),
            "--out",
            str(profile_path),
            "--config",
            str(config),
            "--user",
            "me",
        ]
    )
    assert code == 0
    printed = capsys.readouterr().out
    assert "2 frequent goals" in printed and "goal prior (max-ent IRL" in printed
    profile = load_profile(profile_path)
    assert sorted(g.visits for g in profile.goals) == [3, 3] and profile.prior.present
    # The goals are the two places, within 0.5 m.
    for g in profile.goals:
        assert min(abs(g.pose[0] - 1.0), abs(g.pose[0] - 7.0)) < 0.5 and abs(g.pose[1] - 2.0) < 0.5

    out = tmp_path / "run"
    code = main(
        [
            "run",
            str(scenario),
            "--policy",
            "proposed",
            "--trials",
            "1",
            "--no-figures",
            "--out",
            str(out),
            "--profile",
            str(profile_path),
            *common,
        ]
    )
    assert code == 0
    doc = json.loads((out / "results.json").read_text())
    assert "intention.prior: learned (max-ent IRL)" in doc["profile"]["notes"]
    assert doc["frameworks"]["proposed"]["success_rate"]["mean"] == 1.0

    ev = tmp_path / "eval"
    code = main(
        [
            "habits",
            "evaluate",
            str(scenario),
            "--profile",
            str(profile_path),
            "--trips",
            "2",
            "--truth",
            str(logs / "session.json"),
            "--out",
            str(ev),
            *common,
        ]
    )
    assert code == 0
    res = json.loads((ev / "results.json").read_text())
    assert res["places"]["favourites_recovered"] == 2
    learned = res["evaluation"]["summary"]["learned"]
    none = res["evaluation"]["summary"]["none"]
    # With the profile the short-term goal is the destination from early on; without it rarely.
    assert learned["agree_share"]["mean"] > none["agree_share"]["mean"] + 0.3
    assert "Paired differences" in (ev / "table.md").read_text()


def test_learn_reports_bad_recordings(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    code = main(["learn", str(tmp_path / "nothing"), "--out", str(tmp_path / "p.yaml")])
    assert code == 2
    assert "no such recording" in capsys.readouterr().err
