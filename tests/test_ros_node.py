"""The ROS 2 node against a real middleware on loopback: joystick, laser and odometry in, the blended
command out, with the safety rules of DESIGN 11, diagnostics, parameters, markers and recording."""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ros_support import domain_id, require_ros, rigs, scan_ranges

require_ros()

from wheelchair_assist.config import ConfigError  # noqa: E402
from wheelchair_assist.interactive.replay import rerun  # noqa: E402
from wheelchair_assist.recording import read_recording  # noqa: E402

pytestmark = pytest.mark.ros
DOMAIN = domain_id(__name__)


@pytest.fixture
def rig() -> Iterator[Any]:
    with rigs(DOMAIN) as make:
        yield make


def _accelerations(rows_t: np.ndarray, v: np.ndarray) -> np.ndarray:
    dt = np.diff(rows_t)
    ok = dt > 1e-6
    return np.diff(v)[ok] / dt[ok]


def test_joy_scan_odom_give_a_command_within_the_limits(rig: Any) -> None:
    r = rig()
    r.ranges = scan_ranges(wall_ahead=None)[0]
    r.axes = [-0.3, 0.9]  # ROS axes: a little to the right (negative axes[0]), mostly forward
    # Until the command has converged to the user's (the acceleration limit takes it there).
    assert r.wait_until(
        lambda: len(r.states) > 80 and abs(r.state_column("v")[-1] - r.state_column("v_op")[-1]) < 1e-6, 8
    )
    rows = list(r.states)
    t, v, w = r.state_column("t", rows), r.state_column("v", rows), r.state_column("omega", rows)
    chair = r.assist.config.chair
    assert np.all(v <= chair.v_max + 1e-9) and np.all(v >= chair.v_min - 1e-9)
    assert np.all(np.abs(w) <= chair.omega_max + 1e-9)
    acc = _accelerations(t, v)
    assert acc.max() <= chair.a_max * (1 + 1e-6) and acc.min() >= -chair.a_brake * (1 + 1e-6)
    alpha = _accelerations(t, w)
    assert np.abs(alpha).max() <= max(chair.alpha_max, chair.alpha_brake) * (1 + 1e-6)
    # Open space: no assistance, the command converges to the user's (right turn = negative omega).
    assert v[-1] > 0.5 and w[-1] < -0.1
    assert r.state_column("alpha_omega", rows)[-1] == 0.0
    assert abs(v[-1] - r.state_column("v_op", rows)[-1]) < 1e-6
    # cmd_vel carries the same values as the state rows.
    assert r.cmds and all(abs(c[1]) <= chair.v_max + 1e-9 for c in r.cmds)
    assert r.status("control")["stop_reason"] == "none"


def test_the_planner_process_plans_for_the_control_loop(rig: Any) -> None:
    r = rig({"node": {"planner_process": True}})
    worker = r.assist.planner_runner
    assert worker is not None and worker.pid is not None and worker.pid != os.getpid()
    r.axes = [0.0, 0.8]
    r.ranges = scan_ranges(wall_ahead=2.0)[0]
    # Plans come back from the other process: the assistance's share (v_r) is tracked and blended.
    assert r.wait_until(lambda: r.assist.planner_report.cycles >= 5, 8.0)
    assert r.wait_until(lambda: len(r.states) > 0 and abs(r.state_column("v_r")[-1]) > 0.05, 4.0)
    assert r.assist.assistant.path is not None
    assert r.status("planner")["rate_hz"] != "0.00"
    r.close()
    assert not worker.process.is_alive()


def test_stick_at_rest_gives_exactly_zero(rig: Any) -> None:
    r = rig()
    r.axes = [0.02, -0.01]  # inside the dead zone
    assert r.wait_until(lambda: len(r.cmds) > 60, 6.0)
    assert all(c[1] == 0.0 and c[2] == 0.0 for c in r.cmds)
    assert r.wait_until(lambda: "joystick_at_rest" in r.stop_reasons, 2.0)


def test_a_wall_ahead_raises_alpha_omega(rig: Any) -> None:
    r = rig()
    r.axes = [0.0, 0.6]
    assert r.wait_until(lambda: len(r.states) > 40, 6.0)
    n_open = len(r.states)
    open_alpha = r.state_column("alpha_omega", r.states[n_open - 20 : n_open])
    r.ranges = scan_ranges(wall_ahead=1.2)[0]
    assert r.wait_until(lambda: len(r.states) > n_open + 60, 6.0)
    rows = r.states[-20:]
    wall_alpha = r.state_column("alpha_omega", rows)
    d_A = r.state_column("d_A", rows)
    assert np.all(open_alpha == 0.0)
    # The wall is 1.2 m from the laser at the chair's centre, straight ahead: d_A = 1.2 - 0.45 m, well inside
    # [d_Amin, d_Amax] (user_path, the default: the held command's arc to its first pose that touches, in
    # steps of danger.user_path_step, so up to one step beyond).
    assert np.all((d_A > 1.2 - 0.45 - 0.02) & (d_A < 1.2 - 0.45 + 0.05 + 0.02))
    assert np.all(wall_alpha > 0.8) and np.all(wall_alpha <= 1.0)


def test_a_silent_joystick_stops_the_chair_within_the_timeout(rig: Any) -> None:
    r = rig()
    r.axes = [0.0, 1.0]
    assert r.wait_until(lambda: len(r.states) and r.state_column("v")[-1] > 0.6, 6.0)
    r.joy_on = False
    cut = len(r.states)
    safety, chair = r.assist.config.safety, r.assist.config.chair
    assert r.wait_until(lambda: len(r.states) > cut and r.state_column("v")[-1] == 0.0, 4.0)
    n = len(r.states)
    assert r.wait_until(lambda: len(r.states) > n + 10, 4.0)  # some steps held at zero
    rows = r.states[cut - 1 :]
    t, v = r.state_column("t", rows), r.state_column("v", rows)
    age = t - r.state_column("joystick_stamp", rows)
    from wheelchair_assist.recording import code_to_stop

    stops = [code_to_stop(s) for s in r.state_column("stop", rows)]
    stale = np.array([s is not None and s.value == "stale_joystick" for s in stops])
    # Noticed at the first step past the timeout, whenever the loop ran it (a busy machine delays the step,
    # not the rule): stale exactly where the joystick's age exceeds the timeout.
    assert np.array_equal(stale, age > safety.joystick_timeout)
    first_stale = int(np.argmax(stale))
    # ... and braked to zero within the braking limit (in the node's time, one step of slack), then held.
    stopped = int(np.argmax(v == 0.0))
    step = float(np.max(np.diff(t[first_stale - 1 : stopped + 1])))
    assert t[stopped] - t[first_stale] <= v[first_stale - 1] / chair.a_brake + 2 * step
    assert np.all(_accelerations(t, v) >= -chair.a_brake * (1 + 1e-6))
    assert np.all(v[stopped:] == 0.0)
    assert r.wait_until(lambda: r.stop_reasons and r.stop_reasons[-1] == "stale_joystick", 2.0)
    assert "stale" in r.status("input joy")["_message"]


@pytest.mark.parametrize(("silent", "reason"), [("scan_on", "stale_scan"), ("odom_on", "stale_pose")])
def test_a_silent_laser_or_odometry_stops_the_chair(rig: Any, silent: str, reason: str) -> None:
    r = rig()
    r.axes = [0.0, 0.8]
    assert r.wait_until(lambda: len(r.states) > 0 and r.state_column("v")[-1] > 0.4, 6.0)
    setattr(r, silent, False)
    assert r.wait_until(lambda: r.stop_reasons[-1:] == [reason], 3.0)
    assert r.wait_until(lambda: r.state_column("v")[-1] == 0.0, 3.0)
    assert "stale" in r.status("input scan" if silent == "scan_on" else "input odom")["_message"]
    setattr(r, silent, True)  # back: the chair may drive again
    assert r.wait_until(lambda: r.state_column("v")[-1] > 0.1 and r.stop_reasons[-1] == "none", 4.0)


def test_nan_ranges_do_not_change_the_output(rig: Any) -> None:
    # Without sharing the command is the user's: any change would come from the scan alone.
    r = rig({"sharing": {"policy": "none"}})
    r.axes = [0.0, 0.6]
    clean = scan_ranges(wall_ahead=1.5)[0]
    r.ranges = clean
    # Until the command is steady (the same wall, the same stick: the same output step after step).
    assert r.wait_until(lambda: len(r.states) > 60 and np.ptp(r.state_column("v", r.states[-20:])) == 0.0, 8.0)
    before = list(r.states[-20:])
    dropped0 = r.assist.control_stats.dropped_beams
    noisy = clean.copy()
    noisy[~np.isfinite(noisy)] = np.nan  # every beam without a return is NaN instead of inf
    noisy[::7] = np.nan  # and some of the wall's beams too: the others still see the same wall
    r.ranges = noisy
    n = len(r.states)
    # Steady again on the noisy scans (a machine too busy to publish in time may have stopped the chair
    # for stale inputs meanwhile; it then drives back to the same steady output).
    assert r.wait_until(lambda: len(r.states) > n + 60 and np.ptp(r.state_column("v", r.states[-20:])) == 0.0, 8.0)
    after = list(r.states[-20:])
    for name in ("d_A", "v_op", "v", "omega"):
        assert np.array_equal(r.state_column(name, before), r.state_column(name, after)), name
    d_A = r.state_column("d_A", after)  # user_path: up to one 0.05 m step beyond the touching pose
    assert np.all((d_A > 1.5 - 0.45 - 0.02) & (d_A < 1.5 - 0.45 + 0.05 + 0.02))
    assert np.all(r.state_column("stop", after) == 0)
    assert r.assist.control_stats.dropped_beams > dropped0
    assert sum(r.assist.scan_stats.rejected.values()) == 0  # NaN beams are "no return", not a bad message


def test_invalid_messages_are_counted_and_never_crash(rig: Any) -> None:
    r = rig()
    r.axes = [0.0, 0.5]
    assert r.wait_until(lambda: len(r.states) > 20, 6.0)
    Joy, _, Odometry, _ = r.msgs
    short = Joy()
    short.axes = [0.3]  # the mapping reads axes 0 and 1
    r.joy_pub.publish(short)
    bad_scan = r.scan_message(np.full(100, 2.0))
    bad_scan.angle_max = r.angle_min + r.angle_inc * 682  # 100 ranges for a 683-beam span
    r.scan_pub.publish(bad_scan)
    nan_odom = Odometry()
    nan_odom.header.frame_id = "odom"
    nan_odom.pose.pose.position.x = math.nan
    nan_odom.pose.pose.orientation.w = 1.0
    r.odom_pub.publish(nan_odom)
    zero_q = Odometry()
    zero_q.header.frame_id = "odom"
    zero_q.pose.pose.orientation.w = 0.0  # a zero quaternion is no rotation at all
    r.odom_pub.publish(zero_q)
    old = r.scan_message()
    old.header.stamp.sec = 1  # older than every stamp so far
    r.scan_pub.publish(old)
    nan_joy = Joy()
    nan_joy.header.stamp = r.node.get_clock().now().to_msg()
    nan_joy.axes = [math.nan, 0.5]
    r.joy_pub.publish(nan_joy)
    assert r.wait_until(
        lambda: (
            r.assist.joy_stats.rejected["joy_axes"] == 1
            and r.assist.scan_stats.rejected["scan_size"] == 1
            and r.assist.odom_stats.rejected["odom_values"] == 1
            and r.assist.odom_stats.rejected["bad_quaternion"] == 1
            and r.assist.scan_stats.rejected["out_of_order"] == 1
            and r.assist.joy_stats.rejected["joy_values"] == 1
        ),
        3.0,
    )
    n = len(r.states)
    assert r.wait_until(lambda: len(r.states) > n + 30, 3.0)  # still driving
    assert r.state_column("v")[-1] > 0.3
    joy = r.status("input joy")
    assert joy["rejected.joy_axes"] == "1" and joy["rejected.joy_values"] == "1"
    assert r.status("input scan")["rejected.scan_size"] == "1"
    assert r.status("input odom")["rejected"] == "2"
    assert r.wait_until(lambda: any(s.name.endswith("input scan") for d in r.diagnostics for s in d.status), 3.0)


def test_shutdown_publishes_a_zero_command(rig: Any) -> None:
    r = rig()
    r.axes = [0.0, 1.0]
    r.wait_started()
    assert r.wait_until(lambda: r.cmds and r.cmds[-1][1] > 0.5, 6.0)
    r.close()
    assert r.cmds[-1][1:] == (0.0, 0.0)
    assert r.stop_reasons[-1] == "shutdown"


def test_cmd_vel_is_twist_stamped_by_default_and_twist_is_selectable(rig: Any) -> None:
    r = rig()
    assert r.assist.node_config.cmd_vel_stamped
    r.axes = [0.0, 0.5]
    assert r.wait_until(lambda: len(r.cmd_msgs) > 10, 6.0)
    m = r.cmd_msgs[-1]
    assert m.__class__.__name__ == "TwistStamped"
    assert m.header.frame_id == "base_link" and m.header.stamp.sec > 0 and m.twist.linear.x >= 0.0
    plain = rig({"node": {"cmd_vel_stamped": False}})
    plain.axes = [0.0, 0.5]
    assert plain.wait_until(lambda: len(plain.cmd_msgs) > 10, 6.0)
    assert plain.cmd_msgs[-1].__class__.__name__ == "Twist" and plain.cmd_msgs[-1].linear.x >= 0.0


def test_parameters_are_ros_parameters_with_the_core_checks(rig: Any) -> None:
    overrides = ["--ros-args", "-p", "sharing.policy:=uniform", "-p", "node.joy.deadman_button:=4"]
    r = rig({"chair": {"v_max": 0.9}}, cli_args=overrides)
    params = r.assist.params
    assert params.assistant.chair.v_max == 0.9  # from the file
    assert params.assistant.sharing.policy == "uniform"  # from the ROS override
    assert params.node.joy.deadman_button == 4
    assert params.assistant.control_rate_hz == 50.0 and params.assistant.planner_rate_hz == 10.0  # the node's defaults
    # ros2 param get: through the node's parameter service.
    from rcl_interfaces.srv import GetParameters

    client = r.node.create_client(GetParameters, f"{r.ns}/wheelchair_assist/get_parameters")
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(GetParameters.Request(names=["chair.v_max", "sharing.policy", "node.topics.joy"]))
    assert r.wait_until(future.done, 5.0)
    values = future.result().values
    assert values[0].double_value == 0.9 and values[1].string_value == "uniform" and values[2].string_value == "joy"
    # The dead man's switch is now on: released, the stick reads as at rest.
    r.axes = [0.0, 1.0]
    r.buttons = [0, 0, 0, 0, 0]
    assert r.wait_until(lambda: "joystick_at_rest" in r.stop_reasons, 4.0)
    r.buttons = [0, 0, 0, 0, 1]
    assert r.wait_until(lambda: r.cmds and r.cmds[-1][1] > 0.3, 4.0)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["-p", "chair.v_maxx:=0.5"], "did you mean 'chair.v_max'"),
        (["-p", "sharing.policy:=proposd"], "did you mean 'proposed'"),
        (["-p", "chair.v_max:=-1.0"], "v_max must be > 0"),
    ],
)
def test_bad_ros_parameters_are_rejected_by_name(rig: Any, args: list[str], message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        rig(cli_args=["--ros-args", *args])


def test_people_from_a_topic_are_grouped_and_drawn(rig: Any) -> None:
    r = rig({"node": {"people_source": "topic"}})
    _, _, _, PoseArray = r.msgs
    from geometry_msgs.msg import Pose

    def people() -> None:
        msg = PoseArray()
        msg.header.frame_id = "odom"
        msg.header.stamp = r.node.get_clock().now().to_msg()
        for x, y, th in ((3.0, 0.6, -math.pi / 2), (3.0, -0.6, math.pi / 2), (3.8, 0.0, math.pi)):
            p = Pose()
            p.position.x, p.position.y = x, y
            p.orientation.z, p.orientation.w = math.sin(th / 2), math.cos(th / 2)
            msg.poses.append(p)
        r.people_pub.publish(msg)

    r.extra.append(people)
    r.axes = [0.0, 0.5]
    assert r.wait_until(lambda: r.assist.planner_report.groups >= 1, 6.0)
    assert r.assist.planner_report.people == 3
    assert r.wait_until(lambda: len(r.markers) >= 2, 4.0)
    wanted = {"social_contours", "people", "people_heading", "groups", "goal", "path", "tree"}
    assert r.wait_until(lambda: wanted <= {m.ns for a in list(r.markers) for m in a.markers}, 5.0)
    contours = [m for a in r.markers for m in a.markers if m.ns == "social_contours"]
    assert len({m.id for m in contours}) >= 4  # three personal spaces and the group's
    assert all(m.header.frame_id == "odom" and len(m.points) > 8 for m in contours)
    # The group ahead makes the core assist (d_A falls, alpha_omega rises).
    assert r.wait_until(lambda: r.states and r.state_column("alpha_omega")[-1] > 0.0, 3.0)


def test_a_recording_reads_back_and_reruns(rig: Any, tmp_path: Path) -> None:
    path = tmp_path / "drive.mcap"
    r = rig(record=path)
    r.axes = [0.1, 0.7]
    r.ranges = scan_ranges(wall_ahead=2.5)[0]
    assert r.wait_until(lambda: len(r.states) > 80, 8.0)
    r.close()
    rec = read_recording(path)
    assert rec.meta["source"] == "ros" and rec.meta["planner"] == "riskrrt"
    rows = rec.state
    assert rows.shape[0] >= 80
    for topic in ("/scan", "/input/joy", "/input/odom", "/joy", "/odom", "/cmd_vel", "/assistance/state"):
        assert rec.messages.get(topic), topic
    scan = rec.messages["/scan"][0][1]
    assert scan.ranges.size == 683
    report = rerun(rec)
    assert report.steps == rows.shape[0]
    # Both ran the same core on the same inputs; only the planner's timing differs (it ran in its own thread).
    assert report.max_dv < 0.2 and report.stop_mismatches <= 2
    assert "steps re-run" in report.render()


def test_a_user_profile_reaches_both_loops(rig: Any, tmp_path: Path) -> None:
    from learning_helpers import drive
    from wheelchair_assist.learning import LearnConfig, learn_profile, save_profile
    from wheelchair_assist.learning.grid import grid_from_segments

    room = np.array([[-1.0, -1.0, 7.0, -1.0], [7.0, -1.0, 7.0, 3.0], [7.0, 3.0, -1.0, 3.0], [-1.0, 3.0, -1.0, -1.0]])
    logs = [drive([(0.0, 0.0), (6.0, 2.0)] if k % 2 == 0 else [(6.0, 2.0), (0.0, 0.0)]) for k in range(6)]
    grid = grid_from_segments(room, resolution=0.25, clearance=0.3)
    profile = learn_profile(logs, grid=grid, grid_source="room", cfg=LearnConfig(iterations=3)).profile
    path = save_profile(profile, tmp_path / "ada.yaml")
    r = rig({"node": {"profile": str(path)}})
    goals = np.asarray(r.assist.params.node.preset_goals).reshape(-1, 3)
    assert goals.shape[0] == 2 and r.assist.config.intention.prior == "learned"
    assert (
        r.assist.planner_runner.loop is not None and r.assist.planner_runner.loop.assistant.intention.model is not None
    )
    r.axes = [0.0, 0.6]
    r.ranges = scan_ranges()[0]
    assert r.wait_until(lambda: r.assist.planner_report.cycles >= 3, 8.0)
    r.close()
