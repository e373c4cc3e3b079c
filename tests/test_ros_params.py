"""The ROS layer's parts that need no middleware: the parameter file and its ROS form, the message checks,
and the CLI commands that run without ROS (``ros-sim --write-params``, ``replay``)."""

from __future__ import annotations

import math
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np
import pytest
import yaml

from wheelchair_assist.cli import main
from wheelchair_assist.config import ConfigError
from wheelchair_assist.ros.convert import (
    InvalidMessage,
    joy_axes,
    joy_message_axes,
    laser_scan,
    odometry,
    people_from_poses,
    seconds_to_stamp,
    yaw_of,
)
from wheelchair_assist.ros.params import (
    JoyConfig,
    NodeParams,
    load_params,
    parameter_types,
    params_from_mapping,
    params_from_ros,
    ros_parameters,
    scenario_params,
)
from wheelchair_assist.sim import load_scenario

# -- parameters ---------------------------------------------------------------------------------------


def test_defaults_are_the_cores_with_the_nodes_rates() -> None:
    p = load_params(None)
    assert p.assistant.control_rate_hz == 50.0 and p.assistant.planner_rate_hz == 10.0
    assert p.assistant.sharing.policy == "proposed" and p.node.planner == "riskrrt" and p.node.classifier == "combined"
    assert p.node.localization == "odom" and p.node.map == ""
    assert p == NodeParams()


def test_localization_needs_a_readable_map(tmp_path: Path) -> None:
    from wheelchair_assist.io.maps import write_map
    from wheelchair_assist.ros.planner import make_localizer

    with pytest.raises(ConfigError, match="needs a map"):
        params_from_mapping({"node": {"localization": "icp"}})
    with pytest.raises(ConfigError, match=r"odom.*icp"):
        params_from_mapping({"node": {"localization": "amcl"}})
    p = params_from_mapping({"node": {"localization": "icp", "map": str(tmp_path / "missing.yaml")}})
    with pytest.raises(ConfigError, match=r"node\.map.*missing\.yaml"):
        make_localizer(p.node)
    occ = np.zeros((40, 40), dtype=bool)
    occ[5, 5:35] = occ[5:35, 5] = occ[34, 5:35] = True
    write_map(tmp_path / "box.yaml", occ, ~occ, 0.05, np.zeros(2))
    p = params_from_mapping({"node": {"localization": "icp", "map": str(tmp_path / "box.yaml")}})
    loc = make_localizer(p.node)
    assert loc.reference.size == occ.sum() and loc.correction.tolist() == [0.0, 0.0, 0.0]


def test_a_file_sets_core_and_node_values(tmp_path: Path) -> None:
    f = tmp_path / "chair.yaml"
    f.write_text(
        "chair: {v_max: 0.8, footprint_polygon: [[0.5, 0.3], [-0.4, 0.3], [-0.4, -0.3], [0.5, -0.3]]}\n"
        "control_rate_hz: 40\n"
        "node: {topics: {joy: /joy}, joy: {deadman_button: 4}, laser_mount: [0.3, 0.0, 0.1], preset_goals: [1, 2, 0]}\n"
    )
    p = load_params(f)
    assert p.assistant.chair.v_max == 0.8 and p.assistant.control_rate_hz == 40.0
    assert p.assistant.planner_rate_hz == 10.0
    assert p.node.topics.joy == "/joy" and p.node.joy.deadman_button == 4
    assert p.node.laser_mount == (0.3, 0.0, 0.1) and p.node.preset_goals == (1.0, 2.0, 0.0)


@pytest.mark.parametrize(
    ("text", "key", "message"),
    [
        ("chiar: {}", "chiar", "did you mean 'chair'"),
        ("node: {topcs: {}}", "node.topcs", "did you mean 'topics'"),
        ("node: {joy: {axis_y: 0}}", "node.joy.axis_y", "must differ"),
        ("node: {planner: riskrr}", "node.planner", "did you mean 'riskrrt'"),
        ("node: {people_source: tracker}", "node.people_source", "expected one of"),
        ("node: {preset_goals: [1, 2]}", "node.preset_goals", "triples"),
        ("sharing: {policy: proposd}", "sharing.policy", "did you mean 'proposed'"),
        ("node: {perception: {legs: {pair_distance: -1}}}", "node.perception.legs.pair_distance", "> 0"),
    ],
)
def test_bad_files_name_the_file_and_the_key(tmp_path: Path, text: str, key: str, message: str) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text(text + "\n")
    with pytest.raises(ConfigError, match=message) as err:
        load_params(f)
    assert err.value.key == key
    assert str(err.value).startswith(str(f))


def test_ros_parameters_round_trip_every_leaf() -> None:
    p = params_from_mapping(
        {
            "chair": {"footprint_polygon": [[0.5, 0.3], [-0.4, 0.3], [-0.4, -0.3]]},
            "planner": {"time_cap_s": 0.05},
            "node": {"preset_goals": [1.0, 2.0, 0.5], "perception": {"legs": {"leg_threshold": 0.4}}},
        }
    )
    values = ros_parameters(p)
    assert set(values) == set(parameter_types())
    # ROS parameter values: scalars, flat lists, None for unset optional values.
    assert values["chair.footprint_polygon"] == [0.5, 0.3, -0.4, 0.3, -0.4, -0.3]
    assert values["tracking.k_theta"] is None and values["planner.time_cap_s"] == 0.05
    assert values["node.topics.joy"] == "joy" and values["node.laser_mount"] == [0.0, 0.0, 0.0]
    assert all(isinstance(v, bool | int | float | str | list) or v is None for v in values.values())
    assert params_from_ros(values) == p


def test_ros_values_pass_the_same_checks() -> None:
    values = ros_parameters(NodeParams())
    values["chair.v_max"] = 2  # an integer from `-p chair.v_max:=2` is a number like any other
    assert params_from_ros(values).assistant.chair.v_max == 2.0
    values["chair.v_max"] = "fast"
    with pytest.raises(ConfigError, match=r"chair\.v_max: expected a number"):
        params_from_ros(values)
    with pytest.raises(ConfigError, match=r"did you mean 'chair\.v_max'"):
        params_from_ros({**ros_parameters(NodeParams()), "chair.v_mx": 1.0})


def test_scenario_params_load_back() -> None:
    world = load_scenario("corridor_group")
    p = params_from_mapping(scenario_params(world, "uniform", people_topic=True))
    assert p.assistant.sharing.policy == "uniform" and p.node.people_source == "topic"
    assert p.assistant.intention.prior_range == world.assistant_config.intention.prior_range
    assert p.assistant.control_rate_hz == world.assistant_config.control_rate_hz  # the scenario's rates, not the node's


# -- message checks -------------------------------------------------------------------------------------


def test_joy_mapping_follows_the_ros_convention() -> None:
    joy_config = JoyConfig()
    # ROS: axes[0] is positive to the left; the core's jx is positive to the right.
    assert joy_axes([0.5, 0.8], [], joy_config) == (-0.5, 0.8)
    assert joy_axes([0.5, 0.8], [], JoyConfig(invert_x=True, invert_y=True)) == (0.5, -0.8)
    assert joy_axes([0.0, 0.0, 0.0, 0.2, -0.4], [], JoyConfig(axis_x=3, axis_y=4)) == (-0.2, -0.4)
    with pytest.raises(InvalidMessage) as err:
        joy_axes([0.1], [], joy_config)
    assert err.value.kind == "joy_axes"
    nan = joy_axes([math.nan, 0.5], [], joy_config)
    assert math.isnan(nan[0]) and nan[1] == 0.5  # passed on: the core stops and reports it


def test_deadman_button() -> None:
    joy_config = JoyConfig(deadman_button=4)
    assert joy_axes([0.2, 1.0], [0, 0, 0, 0, 1], joy_config) == (-0.2, 1.0)
    assert joy_axes([0.2, 1.0], [0, 0, 0, 0, 0], joy_config) == (0.0, 0.0)
    with pytest.raises(InvalidMessage) as err:
        joy_axes([0.2, 1.0], [1, 1], joy_config)
    assert err.value.kind == "joy_buttons"


@pytest.mark.parametrize("joy_config", [JoyConfig(), JoyConfig(axis_x=3, axis_y=1, invert_y=True, deadman_button=5)])
def test_joy_message_axes_inverts_joy_axes(joy_config: JoyConfig) -> None:
    axes, buttons = joy_message_axes(0.3, -0.7, joy_config)
    assert joy_axes(axes, buttons, joy_config) == pytest.approx((0.3, -0.7))


def _scan(ranges: Any, a0: float = -1.0, inc: float = 0.01, n: int | None = None) -> SimpleNamespace:
    r = np.asarray(ranges, dtype=float)
    count = r.size if n is None else n
    return SimpleNamespace(
        angle_min=a0,
        angle_max=a0 + inc * (count - 1),
        angle_increment=inc,
        range_min=0.05,
        range_max=5.0,
        ranges=r,
        header=SimpleNamespace(stamp=SimpleNamespace(sec=3, nanosec=500_000_000), frame_id="laser"),
    )


def test_scan_drops_invalid_beams_and_keeps_the_rest() -> None:
    r = np.full(201, 2.0)
    r[[3, 50, 120]] = [math.nan, math.inf, 0.01]
    scan = laser_scan(_scan(r), (0.3, 0.0, 0.0))
    assert scan.size == 198 and scan.n_dropped == 3 and scan.n_beams == 201
    assert scan.stamp == 3.5 and scan.frame_id == "laser"
    pts = scan.points_in_chair()
    assert np.allclose(np.hypot(pts[:, 0] - 0.3, pts[:, 1]), 2.0)  # the mount offset applies


def test_scan_of_a_clockwise_laser_is_reversed() -> None:
    r = np.linspace(1.0, 3.0, 101)
    scan = laser_scan(_scan(r, a0=0.5, inc=-0.01), (0.0, 0.0, 0.0))
    assert np.all(np.diff(scan.angles) > 0)
    assert scan.ranges[0] == pytest.approx(3.0) and scan.angles[0] == pytest.approx(-0.5)


@pytest.mark.parametrize(
    ("msg", "kind"),
    [
        (_scan(np.ones(100), n=683), "scan_size"),
        (_scan(np.ones(0)), "scan_size"),
        (_scan(np.ones(10), inc=0.0), "scan_fields"),
        (_scan(np.ones(10), a0=math.nan), "scan_fields"),
    ],
)
def test_bad_scans_are_rejected_by_kind(msg: SimpleNamespace, kind: str) -> None:
    with pytest.raises(InvalidMessage) as err:
        laser_scan(msg, (0.0, 0.0, 0.0))
    assert err.value.kind == kind


def test_a_scan_one_beam_off_is_accepted() -> None:
    # Drivers disagree on whether angle_max is the last beam: one beam more or less is fine.
    assert laser_scan(_scan(np.ones(101), n=100), (0.0, 0.0, 0.0)).n_beams == 101


def _pose(x: float, y: float, qz: float, qw: float) -> SimpleNamespace:
    return SimpleNamespace(
        position=SimpleNamespace(x=x, y=y, z=0.0), orientation=SimpleNamespace(x=0.0, y=0.0, z=qz, w=qw)
    )


def test_odometry_and_yaw() -> None:
    th = 2.5
    msg = SimpleNamespace(
        pose=SimpleNamespace(pose=_pose(1.0, -2.0, 3 * math.sin(th / 2), 3 * math.cos(th / 2))),  # not normalised
        twist=SimpleNamespace(twist=SimpleNamespace(linear=SimpleNamespace(x=0.4), angular=SimpleNamespace(z=-0.2))),
    )
    odom = odometry(msg)
    assert np.allclose(odom.pose, [1.0, -2.0, th]) and odom.velocity == (0.4, -0.2)
    msg.twist.twist.linear.x = math.inf
    with pytest.raises(InvalidMessage, match="velocity"):
        odometry(msg)
    with pytest.raises(InvalidMessage):
        yaw_of(0.0, 0.0, 0.0, 0.0)


def test_people_from_poses_in_the_chair_frame() -> None:
    poses = [_pose(2.0, 0.0, 0.0, 1.0), _pose(math.nan, 0.0, 0.0, 1.0), _pose(1.0, 1.0, 1.0, 0.0)]
    people, bad = people_from_poses(poses, np.array([1.0, 1.0, math.pi / 2]))
    assert bad == 1 and len(people) == 2
    assert (people[0].x, people[0].y) == pytest.approx((1.0, 3.0))
    assert people[0].theta == pytest.approx(math.pi / 2) and people[0].heading_known
    assert people[1].theta == pytest.approx(-math.pi / 2)  # pi + pi/2, wrapped


def test_stamps() -> None:
    assert seconds_to_stamp(3.9999999999) == (4, 0)
    assert seconds_to_stamp(12.25) == (12, 250_000_000)


# -- command line ----------------------------------------------------------------------------------------


def test_ros_sim_writes_the_nodes_parameter_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cg.yaml"
    assert main(["ros-sim", "corridor_group", "--write-params", str(out), "--policy", "uniform", "--people"]) == 0
    p = load_params(out)
    assert p.assistant.sharing.policy == "uniform" and p.node.people_source == "topic"
    assert yaml.safe_load(out.read_text())["intention"]["prior_range"] == 8.0


def test_ros_rejects_a_bad_parameter_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text("node: {joy: {deadman: 4}}\n")
    assert main(["ros", "--params", str(f)]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml" in err and "did you mean 'deadman_button'" in err and len(err.strip().splitlines()) == 1


def test_replay_rerun_reports_a_recording(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from wheelchair_assist.recording import Recorder
    from wheelchair_assist.sim import Episode

    world = load_scenario("corridor_group")
    ep = Episode(world, "proposed")
    path = tmp_path / "trial.mcap"
    with Recorder(path, ep.config, {"planner": ep.planner_name}) as rec:
        ep.recorder = rec
        ep.reset(1)
        rec.meta["assistant_seed"] = ep.assistant_seed
        for _ in range(30):
            ep.step()
    assert main(["replay", str(path), "--rerun"]) == 0
    out = capsys.readouterr().out
    assert "30 steps re-run; outputs differ (> 1e-06) in 0 steps" in out
    assert main(["replay", str(tmp_path / "missing.mcap"), "--rerun"]) == 2
    assert "no such recording" in capsys.readouterr().err


def test_odometry_at_a_scans_stamp_interpolates_extrapolates_a_little_and_says_how_far() -> None:
    from wheelchair_assist.ros.planner import MAX_EXTRAPOLATION_S, odometry_at

    hist = [
        (1.0, np.array([0.0, 0.0, 0.0]), (1.0, 0.0)),
        (1.1, np.array([0.1, 0.0, 0.0]), (1.0, 0.5)),
    ]
    pose, gap = odometry_at(hist, 1.05)
    assert gap == 0.0 and np.allclose(pose, [0.05, 0.0, 0.0])
    # after the newest: carried forward by its velocity (1 m/s, 0.5 rad/s) for 0.05 s
    pose, gap = odometry_at(hist, 1.15)
    assert math.isclose(gap, 0.05) and math.isclose(pose[2], 0.025) and 0.14 < pose[0] < 0.15
    # too far after it: the newest as it is, the gap reported (the slow loop then skips the match)
    pose, gap = odometry_at(hist, 1.1 + 5.0)
    assert gap > MAX_EXTRAPOLATION_S and np.allclose(pose, hist[-1][1])
    # before the history, or no history: unknown
    assert odometry_at(hist, 0.5)[1] == math.inf and odometry_at([], 1.0)[1] == math.inf
    # no stamp: the newest, as before
    pose, gap = odometry_at(hist, 0.0)
    assert gap == 0.0 and np.allclose(pose, hist[-1][1])
