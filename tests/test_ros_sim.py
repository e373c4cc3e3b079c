"""The whole loop over real DDS on one machine: ``wheelchair-assist ros`` (the node) and ``wheelchair-assist
ros-sim`` (the simulated chair, laser and user), two processes (three with the planner's), at real
time."""

from __future__ import annotations

import contextlib
import json
import math
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ros_support import busy_cores, cli, domain_id, namespace, require_ros

require_ros()

pytestmark = [pytest.mark.ros, pytest.mark.slow]
DOMAIN = domain_id(__name__)


def _stop(proc: subprocess.Popen[str], timeout: float = 15.0) -> tuple[int, str, str]:
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
    return proc.returncode, out, err


def _run_sim(args: list[str]) -> str:
    """Run ``ros-sim`` to its end (90 s at most); its standard output."""
    sim = cli(args, DOMAIN)
    try:
        out, err = sim.communicate(timeout=90)
    except subprocess.TimeoutExpired:
        sim.kill()
        out, err = sim.communicate()
        pytest.fail(f"ros-sim did not finish: {out}\n{err}")
    assert sim.returncode == 0, f"{out}\n{err}"
    return out


@pytest.mark.parametrize(("people", "busy"), [("topic", False), ("perception", False), ("topic", True)])
def test_ros_sim_drives_corridor_group_to_the_meeting_point(tmp_path: Path, people: str, busy: bool) -> None:
    """The paper's experiment over ROS at real time. With the people on a topic (the simulator's, as in
    Table I) the chair enters no space; with the node's own leg perception, a person the detector misses
    for a while has no space to keep out of (seen in 1 run of 3 on a busy machine: a standing person by
    the corner missed for 3 s at 1.2 m), so there only safety is asserted: no collision, the goal reached.
    ``busy``: every core kept busy by a load generator during the run (issue 19: the node's planner
    falls behind; the fast loop keeps the chair safe)."""
    params = tmp_path / "corridor_group.yaml"
    report = tmp_path / "report.json"
    ns = namespace()
    ros_args = ["--ros-args", "-r", f"__ns:={ns}"]
    topic = ["--people"] if people == "topic" else []
    write = cli(["ros-sim", "corridor_group", "--write-params", str(params), "--policy", "proposed", *topic], DOMAIN)
    assert write.wait(timeout=60) == 0, write.communicate()
    record = tmp_path / "run.mcap"
    node = cli(["ros", "--params", str(params), "--record", str(record), *ros_args, "-p", "use_sim_time:=true"], DOMAIN)
    try:
        # Real time, as on a chair: the fast loop keeps it safe when the planner falls behind on a busy machine.
        sim_args = [
            "ros-sim",
            "corridor_group",
            "--rate",
            "1",
            "--json",
            str(report),
            "--wait",
            "30",
            *topic,
            *ros_args,
        ]
        with busy_cores() if busy else contextlib.nullcontext():
            out = _run_sim(sim_args)
    finally:
        code, _, node_err = _stop(node)
    assert code == 0, node_err
    r = json.loads(report.read_text())
    # The paper's experiment (DESIGN 10) over ROS: the right-weak user reaches the group's meeting point with
    # the proposed sharing, with no collision and no entry into a personal or group space.
    assert r["outcome"] == "success", r
    assert r["collisions"] == 0, r
    if people == "topic":
        assert r["encroachments"] == 0, r
    assert r["goal_distance"] <= 0.6 + 1e-9
    assert 15.0 < r["duration"] < 60.0
    # The node answered nearly every step over DDS (the first steps come before its first command).
    assert r["steps_without_command"] <= 0.02 * r["steps"], r
    assert r["commands"] >= r["steps"] * 0.95
    assert "success" in out
    # The node recorded the run: one state row per control step, the scans as received.
    from wheelchair_assist.recording import read_recording

    rec = read_recording(record)
    assert rec.state.shape[0] >= r["steps"] * 0.9
    assert len(rec.messages["/scan"]) >= r["steps"] // 2 - 5
    assert rec.column("alpha_omega").max() > 0.5  # the assistance was there at the corner


def test_ros_sim_says_when_no_node_answers(tmp_path: Path) -> None:
    sim = cli(["ros-sim", "corridor_group", "--wait", "1", "--ros-args", "-r", f"__ns:={namespace()}"], DOMAIN)
    _, err = sim.communicate(timeout=60)
    assert sim.returncode == 1
    assert "no node publishes" in err and "use_sim_time" in err


@pytest.mark.parametrize(("drift", "busy"), [(None, False), (0, False), (0, True)])
def test_ros_sim_with_the_node_localised_in_the_scenarios_map(tmp_path: Path, drift: int | None, busy: bool) -> None:
    """The node localised by scan-to-map ICP in the scenario's map; ``drift``: the simulated odometry
    drifts from the true pose (``ros-sim --odom-drift``, eval localization's model), as a real chair's;
    ``busy``: every core kept busy by a load generator (the corrected pose carries its scan's stamp: stamped
    when published, a busy machine's late publication read as 0.15-0.17 m of error against 0.04 m)."""
    import threading

    import rclpy
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PoseWithCovarianceStamped, TransformStamped
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    params, map_yaml = tmp_path / "cg.yaml", tmp_path / "cg_map.yaml"
    write = cli(["ros-sim", "corridor_group", "--write-params", str(params), "--write-map", str(map_yaml)], DOMAIN)
    assert write.wait(timeout=60) == 0, write.communicate()
    assert "localization: icp" in params.read_text() and map_yaml.with_suffix(".pgm").exists()
    ns = namespace()
    ros_args = ["--ros-args", "-r", f"__ns:={ns}"]
    # listen to what the node publishes of its localisation
    ctx = Context()
    rclpy.init(context=ctx, domain_id=DOMAIN)
    listener = Node("listener", context=ctx, namespace=ns)
    poses: list[PoseWithCovarianceStamped] = []
    tfs: list[TransformStamped] = []
    diags: list[DiagnosticArray] = []
    listener.create_subscription(PoseWithCovarianceStamped, "localization/pose", poses.append, 10)
    listener.create_subscription(TransformStamped, "localization/map_to_odom", tfs.append, 10)
    listener.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10)
    executor = SingleThreadedExecutor(context=ctx)
    executor.add_node(listener)
    stop = threading.Event()

    def spin_listener() -> None:
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.05)

    spin = threading.Thread(target=spin_listener, daemon=True)
    spin.start()
    report = tmp_path / "report.json"
    node = cli(["ros", "--params", str(params), *ros_args, "-p", "use_sim_time:=true"], DOMAIN)
    try:
        sim_args = ["ros-sim", "corridor_group", "--rate", "2", "--timeout", "20" if drift is None else "30"]
        sim_args += ["--json", str(report), *([] if drift is None else ["--odom-drift", str(drift)]), *ros_args]
        with busy_cores() if busy else contextlib.nullcontext():
            _run_sim(sim_args)
    finally:
        code, _, node_err = _stop(node)
        stop.set()
        spin.join(timeout=5)
        executor.shutdown()
        listener.destroy_node()
        ctx.try_shutdown()
    assert code == 0, node_err
    r = json.loads(report.read_text())
    # (a short episode: the node's start, which reads the map, weighs more than in the test above)
    assert r["collisions"] == 0 and r["commands"] >= 0.3 * r["steps"], r

    assert len(poses) > 5 and poses[-1].header.frame_id == "map"
    assert tfs and tfs[-1].header.frame_id == "map" and tfs[-1].child_frame_id == "odom"
    if drift is not None:
        _check_drift_corrected(r, poses)
        return
    # the node matched the scans against the map: corrected poses in the map frame, map -> odom near
    # the identity (the simulated odometry is exact: the correction is all error). Each scan is matched
    # from the odometry at its own stamp, looked up again once that odometry has arrived: matched from
    # the previous odometry message instead, the correction was pulled 0.37-0.57 m off near the corner
    # (the chair's turn over one odometry period); with the look-up, 0.07-0.08 m at worst (README).
    offsets = [math.hypot(t.transform.translation.x, t.transform.translation.y) for t in tfs]
    assert max(offsets) < 0.25 and float(np.median(offsets)) < 0.1, (max(offsets), float(np.median(offsets)))
    loc = [s for d in diags for s in d.status if s.name.endswith("localization")]
    assert loc, "no localization status in /diagnostics"
    values = {kv.key: kv.value for kv in loc[-1].values}
    assert values["mode"] == "icp" and float(values["fitness"]) > 0.5
    # the corridor is degenerate (its end beyond the laser's reach): those scans fall back, reported
    assert int(values["matches"]) > 5 and int(values["fallbacks"]) >= 0, (values, r)


def _check_drift_corrected(r: dict, poses: list) -> None:  # type: ignore[type-arg]
    """The node's corrected poses (``localization/pose``) nearer the truth than the drifting odometry at
    the same instants (the report's trajectory), once the odometry has drifted."""
    traj = np.asarray(r["trajectory"], dtype=float)
    assert traj.shape[1] == 7 and r["odom_error_final_m"] > 0.1, r["odom_error_final_m"]
    t = np.array([p.header.stamp.sec + 1e-9 * p.header.stamp.nanosec for p in poses])
    xy = np.array([[p.pose.pose.position.x, p.pose.pose.position.y] for p in poses])
    k = np.clip(np.searchsorted(traj[:, 0], t), 0, traj.shape[0] - 1)
    ours = np.hypot(xy[:, 0] - traj[k, 1], xy[:, 1] - traj[k, 2])
    odom = np.hypot(traj[k, 4] - traj[k, 1], traj[k, 5] - traj[k, 2])
    late = odom > 0.05  # once the odometry is off by more than the laser's noise and the map's cells
    print(f"odometry error median {np.median(odom[late]):.3f} m, corrected {np.median(ours[late]):.3f} m")
    assert late.sum() > 5 and np.median(ours[late]) < 0.5 * np.median(odom[late]), (ours[late], odom[late])
