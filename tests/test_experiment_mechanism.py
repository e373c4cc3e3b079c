"""Table I's mechanism from a sweep's store (issue 18): paired differences per point, the per-point table,
the figure's data, and the commands (plot-mechanism, sweep-table, --set)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from wheelchair_assist.cli import main
from wheelchair_assist.experiments.batch import TrialOutput
from wheelchair_assist.experiments.mechanism import (
    StoredRun,
    family_of,
    paired_curves,
    point_table,
    point_table_markdown,
    stored_runs,
)
from wheelchair_assist.experiments.reproduce import ExperimentOptions, prepare_world
from wheelchair_assist.experiments.store import ResultStore
from wheelchair_assist.experiments.sweep import variant_name
from wheelchair_assist.viz.mechanism import mechanism_series, versus_series

METRICS = ("exertion", "exertion_per_s", "mean_alpha_omega")


def _metrics(exertion: float, duration: float, alpha: float = 0.5) -> dict[str, float]:
    return {"exertion": exertion, "exertion_per_s": exertion / duration, "mean_alpha_omega": alpha}


def _fill(folder: Path) -> None:
    """A two-mode, two-speed, two-pace grid of uniform and proposed, 3 trials each, in a real store:
    proposed's exertion is uniform's + 10 * (v_max - pace) + the trial's index, its duration 20 s."""
    store = ResultStore(folder)
    for mode in ("euclidean", "user_path"):
        for v_max in (0.4, 0.8):
            for pace in (0.6, 0.8):
                for policy in ("uniform", "proposed"):
                    params = {"danger.mode": mode, "planner.v_max": v_max, "user.speed": pace,
                              "sharing.policy": policy}  # fmt: skip
                    for i in range(3):
                        ex = 50.0 + i + (10.0 * (v_max - pace) + i if policy == "proposed" else 0.0)
                        out = TrialOutput(policy, i, 100 + i, "success", _metrics(ex, 20.0), np.zeros((1, 2)),
                                          scene="corridor_group", user="right-weak", planner="riskrrt",
                                          variant=variant_name(params))  # fmt: skip
                        store.add(out, "d", json.dumps(params, sort_keys=True))


def test_paired_curves_are_differences_over_the_same_trials(tmp_path: Path) -> None:
    _fill(tmp_path)
    runs = stored_runs(tmp_path)
    assert len(runs) == 2 * 2 * 2 * 2 * 3
    assert all("sharing.policy" not in r.params for r in runs)
    curves = paired_curves(runs, metrics=("exertion", "exertion_per_s"))
    assert len(curves) == 8
    for c in curves:
        p = c["params"]
        expected = 10.0 * (p["planner.v_max"] - p["user.speed"]) + 1.0  # the mean of i over 0, 1, 2
        d = c["exertion"]["difference"]
        assert c["pairs"] == 3 and d["n"] == 3
        assert d["mean"] == pytest.approx(expected)
        assert c["exertion"]["proposed"] - c["exertion"]["uniform"] == pytest.approx(expected)
        assert c["exertion_per_s"]["difference"]["mean"] == pytest.approx(expected / 20.0)
        lo, hi = d["ci95"]
        assert lo < d["mean"] < hi  # the differences 0, 1, 2 spread around the mean
    # Sorted by the parameters: the modes, then the speeds.
    keys = [(c["params"]["danger.mode"], c["params"]["planner.v_max"], c["params"]["user.speed"]) for c in curves]
    assert keys == sorted(keys)


def test_a_trial_without_its_pair_is_left_out() -> None:
    point = {"planner.v_max": 0.4}
    runs = [
        StoredRun(point, "proposed", "s", 0, {"exertion": 3.0}),
        StoredRun(point, "uniform", "s", 0, {"exertion": 5.0}),
        StoredRun(point, "proposed", "s", 1, {"exertion": 100.0}),  # no uniform trial 1
        StoredRun({"planner.v_max": 0.6}, "proposed", "s", 0, {"exertion": 1.0}),  # no uniform at all
    ]
    (c,) = paired_curves(runs, metrics=("exertion",))
    assert c["pairs"] == 1 and c["exertion"]["difference"]["mean"] == -2.0
    assert c["exertion"]["proposed"] == 3.0


def test_the_figure_data_is_one_line_per_pace_and_one_panel_per_mode(tmp_path: Path) -> None:
    _fill(tmp_path)
    curves = paired_curves(stored_runs(tmp_path), metrics=("exertion",))
    s = mechanism_series(curves, "exertion", x="planner.v_max", line="user.speed", panel="danger.mode")
    assert set(s) == {"euclidean", "user_path"}
    assert set(s["euclidean"]) == {0.6, 0.8}
    pts = s["user_path"][0.8]
    assert [q[0] for q in pts] == [0.4, 0.8]
    assert [q[1] for q in pts] == pytest.approx([10 * (0.4 - 0.8) + 1, 1.0])
    assert all(q[2] <= q[1] <= q[3] for q in pts)


def test_point_table_by_policy_and_family() -> None:
    runs = [
        StoredRun({"danger.mode": "forward"}, "proposed", "turn-s1-000", 0, {"exertion": 1.0}),
        StoredRun({"danger.mode": "forward"}, "proposed", "turn-s1-001", 0, {"exertion": 3.0}),
        StoredRun({"danger.mode": "forward"}, "proposed", "doorways-s1-000", 0, {"exertion": 7.0}),
        StoredRun({"danger.mode": "forward"}, "none", "turn-s1-000", 0, {"exertion": 9.0}),
    ]
    rows = point_table(runs, ("exertion",))
    means = {(r["policy"], r["family"]): (r["exertion"]["mean"], r["trials"]) for r in rows}
    assert means == {("proposed", None): (pytest.approx(11.0 / 3.0), 3), ("none", None): (9.0, 1)}
    rows = point_table(runs, ("exertion",), by_family=True)
    means = {(r["policy"], r["family"]): r["exertion"]["mean"] for r in rows}
    assert means == {("proposed", "turn"): 2.0, ("proposed", "doorways"): 7.0, ("none", "turn"): 9.0}
    text = point_table_markdown(rows, ("exertion",))
    assert text.splitlines()[0] == "| family | point | policy | trials | exertion |"
    assert "| turn | danger.mode=forward | proposed | 2 | 2.00 [" in text
    with pytest.raises(ValueError, match="unknown metric 'nope'"):
        point_table(runs, ("nope",))
    assert family_of("hall_groups-s1-004") == "hall_groups" and family_of("corridor_group") == "corridor_group"


def test_plot_mechanism_and_sweep_table_commands(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _fill(tmp_path)
    assert main(["plot-mechanism", str(tmp_path)]) == 0
    assert (tmp_path / "mechanism.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    doc = json.loads((tmp_path / "mechanism.json").read_text())
    assert doc["x"] == "planner.v_max" and len(doc["curves"]) == 8
    md = (tmp_path / "mechanism.md").read_text()
    assert "exertion_per_s: proposed - uniform" in md
    capsys.readouterr()
    out = tmp_path / "t.md"
    assert main(["sweep-table", str(tmp_path), "--metrics", "exertion_per_s", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert out.read_text() in printed and printed.count("| proposed |") == 8
    # Errors are one line: no store, a parameter not swept, an unknown metric.
    assert main(["plot-mechanism", str(tmp_path / "nowhere")]) == 2
    assert main(["plot-mechanism", str(tmp_path), "--x", "planner.w_risk", "--no-figures"]) == 2
    assert main(["sweep-table", str(tmp_path), "--metrics", "nope"]) == 2
    assert "no store/" in capsys.readouterr().err


def test_set_changes_the_scenario_and_bad_settings_are_refused(capsys: pytest.CaptureFixture[str]) -> None:
    base = prepare_world(ExperimentOptions())
    assert base.assistant_config.intention.prior_range == 8.0  # the scenario's departure from the paper's 3 m
    world = prepare_world(
        ExperimentOptions(settings=(("intention.prior_range", 3.0), ("danger.mode", "user_path"), ("user.speed", 0.7)))
    )
    assert world.assistant_config.intention.prior_range == 3.0
    assert world.assistant_config.danger.mode == "user_path"
    assert tuple(world.user.speed) == (0.7, 0.7)
    assert world.assistant_config.sharing == base.assistant_config.sharing  # nothing else changed
    with pytest.raises(SystemExit) as exc:
        main(["reproduce", "--set", "intention.prior_range"])
    assert exc.value.code == 2 and "expected PATH=VALUE" in capsys.readouterr().err
    with pytest.raises(ValueError, match="prior_range"):
        prepare_world(ExperimentOptions(settings=(("intention.prior_range", -1.0),)))
    with pytest.raises(ValueError, match="did you mean"):
        prepare_world(ExperimentOptions(settings=(("intention.prior_rnage", 3.0),)))
    assert math.isfinite(world.sim.timeout)


def test_point_table_pairs_each_trial_with_the_reference_policy() -> None:
    """``versus``: the paired difference over trials of the same scene, index and seed; the reference
    trial is the same point's where it was run there, else another folder's (``reference``)."""
    a, b = {"planner.risk_max": 0.2}, {"planner.risk_max": 0.5}
    runs = [
        StoredRun(a, "proposed", "crowd-s1-000", 0, {"success": 1.0, "exertion": 4.0}, seed=7),
        StoredRun(a, "proposed", "crowd-s1-001", 0, {"success": 0.0, "exertion": 9.0}, seed=8),
        StoredRun(a, "proposed", "crowd-s1-002", 0, {"success": 1.0, "exertion": 1.0}, seed=9),  # no pair
        StoredRun(b, "proposed", "crowd-s1-000", 0, {"success": 1.0, "exertion": 6.0}, seed=7),
        StoredRun(b, "none", "crowd-s1-000", 0, {"success": 1.0, "exertion": 5.0}, seed=7),  # b's own
    ]
    arms = [
        StoredRun({}, "none", "crowd-s1-000", 0, {"success": 1.0, "exertion": 1.0}, seed=7),
        StoredRun({}, "none", "crowd-s1-001", 0, {"success": 1.0, "exertion": 2.0}, seed=8),
        StoredRun({}, "none", "crowd-s1-002", 0, {"success": 1.0, "exertion": 0.0}, seed=99),  # another seed
        StoredRun({}, "uniform", "crowd-s1-000", 0, {"success": 0.0, "exertion": 50.0}, seed=7),
    ]
    rows = point_table(runs, ("success", "exertion"), versus="none", reference=arms)
    by = {(r["params"]["planner.risk_max"], r["policy"]): r for r in rows}
    ra = by[(0.2, "proposed")]
    assert ra["pairs"] == 2 and ra["trials"] == 3
    assert ra["exertion - none"]["mean"] == pytest.approx(((4 - 1) + (9 - 2)) / 2)
    assert ra["success - none"]["mean"] == pytest.approx(-0.5)
    rb = by[(0.5, "proposed")]
    assert rb["pairs"] == 1 and rb["exertion - none"]["mean"] == pytest.approx(1.0)  # its own point's none
    assert "pairs" not in by[(0.5, "none")]
    text = point_table_markdown(rows, ("exertion",))
    assert text.splitlines()[0] == "| point | policy | trials | pairs | exertion | exertion - none |"
    assert "| planner.risk_max=0.5 | none | 1 | - | 5.00 [5.00, 5.00] | - |" in text
    # A reference that holds two differing trials of the same scene, index and seed cannot pair.
    clash = [*arms, StoredRun({"x": 1}, "none", "crowd-s1-000", 0, {"success": 0.0, "exertion": 3.0}, seed=7)]
    with pytest.raises(ValueError, match="at two points that differ"):
        point_table(runs, ("exertion",), versus="none", reference=clash)
    with pytest.raises(ValueError, match="no trial has a oracle trial"):
        point_table(runs, ("exertion",), versus="oracle")


def test_sweep_table_versus_a_reference_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``sweep-table FOLDER --versus uniform --reference DIR``: the pairs come from DIR's store."""
    _fill(tmp_path / "sweep")
    ref = ResultStore(tmp_path / "arms")
    for i in range(3):
        out = TrialOutput("none", i, 100 + i, "success", _metrics(40.0, 20.0), np.zeros((1, 2)),
                          scene="corridor_group", user="right-weak", planner="riskrrt", variant="arms")  # fmt: skip
        ref.add(out, "d", json.dumps({"sharing.policy": "none"}))
    capsys.readouterr()
    cmd = ["sweep-table", str(tmp_path / "sweep"), "--metrics", "exertion"]
    assert main([*cmd, "--versus", "none", "--reference", str(tmp_path / "arms")]) == 0
    printed = capsys.readouterr().out
    assert printed.splitlines()[0].endswith("| pairs | exertion | exertion - none |")
    assert printed.count("| 3 | ") == 16  # every point's uniform and proposed rows, 3 pairs each
    assert "| 51.00 [" in printed and "| 11.00 [" in printed  # uniform: 50 + mean(i) = 51; 51 - 40 = 11
    assert main([*cmd, "--reference", str(tmp_path / "arms")]) == 2
    assert "--reference needs --versus" in capsys.readouterr().err
    # The figure: every paired row, and an error without a policy to pair with.
    png = tmp_path / "versus.png"
    assert main([*cmd, "--versus", "none", "--reference", str(tmp_path / "arms"), "--plot", str(png)]) == 0
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert main([*cmd, "--plot", str(png)]) == 2
    assert "--plot needs --versus" in capsys.readouterr().err


def test_the_versus_figure_has_one_line_per_paired_row() -> None:
    a = {"planner.risk_max": 0.2}
    runs = [
        StoredRun(a, "proposed", "crowd-s1-000", 0, {"exertion": 4.0}, seed=7),
        StoredRun(a, "proposed", "turn-s1-000", 0, {"exertion": 2.0}, seed=8),
        StoredRun(a, "none", "crowd-s1-000", 0, {"exertion": 1.0}, seed=7),
        StoredRun(a, "none", "turn-s1-000", 0, {"exertion": 3.0}, seed=8),
    ]
    rows = point_table(runs, ("exertion",), by_family=True, versus="none")
    series = versus_series(rows, "exertion")
    assert series == [
        ("crowd: risk_max 0.2", "proposed", 3.0, 3.0, 3.0),
        ("turn: risk_max 0.2", "proposed", -1.0, -1.0, -1.0),
    ]
