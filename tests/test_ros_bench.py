"""``bench ros``: the report's shape and consistency on a short run (no timing is asserted)."""

from __future__ import annotations

import math

import pytest

from ros_support import domain_id, require_ros

require_ros()

pytestmark = pytest.mark.ros


def test_bench_ros_reports_latencies_with_the_planner_busy(monkeypatch: pytest.MonkeyPatch) -> None:
    from wheelchair_assist.bench import get

    for name in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_LOCALHOST_ONLY"):
        monkeypatch.setenv(name, {"ROS_LOCALHOST_ONLY": "1"}.get(name, "LOCALHOST"))
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain_id(__name__)))
    run, render = get("ros")
    report = run(messages=60)
    assert report["messages"] == 60 and report["answered"] == 60
    assert 0.0 < report["ours_p50_ms"] <= report["ours_p90_ms"] <= report["ours_p99_ms"] <= report["ours_max_ms"]
    assert report["peer_latency_ms"] == 15.0
    assert report["ratio"] == pytest.approx(15.0 / report["ours_p99_ms"])
    assert report["target_met"] == (report["ours_p99_ms"] < 5.0)
    # The planner loop was busy with the ten people (two facing pairs are groups) during the run.
    assert report["planner_people"] == 10 and report["planner_groups"] >= 2
    assert report["planner_cycles_during_run"] >= 1 and math.isfinite(report["planner_cycle_p50_ms"])
    # The floor (an echo node over the same transport) answered every message too.
    assert 0.0 < report["floor_p50_ms"] <= report["floor_p99_ms"] <= report["floor_max_ms"]
    text = render(report)
    assert "joy -> cmd_vel" in text and "floor: rclpy echo node" in text and "60 of 60" in text
