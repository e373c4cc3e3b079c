"""ROS 1 bags: the real leg bags, a zipped bag, a synthetic bag with odometry, and bad files."""

from __future__ import annotations

import math
import zipfile
from pathlib import Path

import numpy as np
import pytest

from perception_helpers import person
from wheelchair_assist.io import DataFormatError, open_bag, positions_from_msg, read_odometry
from wheelchair_assist.io.rosbag1 import LASER_SCAN, yaw_from_quaternion
from wheelchair_assist.perception.synthetic import ray_circle_ranges


def test_positive_bag_topics_and_first_messages(shared_data: Path) -> None:
    with open_bag(shared_data / "legs" / "leg_tracker_positive_2_extracted.bag") as bag:
        assert bag.topics["/training_scan"].count == 83
        assert bag.topics["/leg_cluster_positions"].msgtype == "geometry_msgs/msg/PoseArray"
        assert bag.topics_of_type(LASER_SCAN) == ["/training_scan"]
        scan = next(bag.scans("/training_scan"))
        assert scan.ranges.size == 768 and scan.frame_id == "right_laser"
        assert scan.angle_increment == pytest.approx(0.006136, abs=1e-6)
        assert scan.beam_angles()[0] == pytest.approx(-2.3562, abs=1e-4)
        assert len(list(bag.scans("/training_scan", limit=5))) == 5
        _, _t, msg = next(bag.messages(["/leg_cluster_positions"]))
        frame, ids, xy = positions_from_msg(msg)
        assert frame == "right_laser" and ids == [-1, -1]
        assert xy[0] == pytest.approx([1.8199, -0.1905], abs=1e-4)
        with pytest.raises(DataFormatError, match=r"no topic '/scan'.*training_scan"):
            bag.require_topic("/scan")
        with pytest.raises(DataFormatError, match="not sensor_msgs/msg/LaserScan"):
            next(bag.scans("/leg_cluster_positions"))


def test_zipped_outdoor_bag_with_its_own_message_type(shared_data: Path) -> None:
    with open_bag(shared_data / "legs" / "leg_tracker_benchmarks_person_following_outdoor_1.bag.zip") as bag:
        assert bag.topics["/scan_base2"].count == 7170
        assert bag.topics["/ground_truth_people_tracks"].msgtype == "leg_tracker/msg/Person"
        assert bag.duration == pytest.approx(720.08, abs=0.01)
        msgs = bag.messages(["/ground_truth_people_tracks"], stop=bag.start_time + 1.0)
        _, _, msg = next(msgs)
        _frame, ids, xy = positions_from_msg(msg)  # leg_tracker/Person: a pose and an id, no header
        assert ids == [2] and xy[0] == pytest.approx([1.1847, 0.2093], abs=1e-4)
        scan = next(bag.scans("/scan_base2"))
        assert scan.ranges.size == 245 and scan.range_max == pytest.approx(5.6)
        assert np.isnan(scan.ranges).any() and np.isinf(scan.ranges).any()


def test_bad_bags_name_the_file(tmp_path: Path) -> None:
    with pytest.raises(DataFormatError, match="no such file"), open_bag(tmp_path / "none.bag"):
        pass
    junk = tmp_path / "junk.bag"
    junk.write_bytes(b"#ROSBAG V2.0\n" + b"\0" * 64)
    with pytest.raises(DataFormatError, match=r"junk\.bag"), open_bag(junk):
        pass
    z = tmp_path / "two.zip"
    with zipfile.ZipFile(z, "w") as zf:
        zf.writestr("a.bag", b"x")
        zf.writestr("b.bag", b"y")
    with pytest.raises(DataFormatError, match=r"expected one \.bag"), open_bag(z):
        pass


def test_yaw_from_quaternion() -> None:
    for yaw in (-3.0, -1.0, 0.0, 0.5, 2.9):
        assert yaw_from_quaternion(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)) == pytest.approx(yaw)


def write_following_bag(path: Path, seconds: float = 8.0) -> np.ndarray:
    """A robot driving at 0.5 m/s along x (odometry on /odom) behind a person walking at 0.5 m/s
    1.5 m ahead of it; scans on /scan in the robot frame, the person's true position on /truth in
    the odometry frame. Returns the person's true positions (K, 2)."""
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS1_NOETIC)
    T = ts.types
    header = T["std_msgs/msg/Header"]
    stamp = T["builtin_interfaces/msg/Time"]
    n_beams = 361
    angles = np.linspace(-np.pi / 2, np.pi / 2, n_beams)
    truth = []
    with Writer(path) as w:
        c_scan = w.add_connection("/scan", "sensor_msgs/msg/LaserScan", typestore=ts)
        c_odom = w.add_connection("/odom", "nav_msgs/msg/Odometry", typestore=ts)
        c_true = w.add_connection("/truth", "geometry_msgs/msg/PoseArray", typestore=ts)
        for k in range(int(seconds * 10)):
            t = 0.1 * k
            ns = int(1e9 + t * 1e9)
            st = stamp(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)
            robot = np.array([0.5 * t, 0.0, 0.0])
            who = np.array([1.5 + 0.5 * t, 0.3 * math.sin(0.5 * t)])
            q = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
            pose = T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=robot[0], y=0.0, z=0.0), orientation=q
            )
            cov = np.zeros(36)
            odom = T["nav_msgs/msg/Odometry"](
                header=header(seq=k, stamp=st, frame_id="odom"),
                child_frame_id="base_link",
                pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=cov),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=T["geometry_msgs/msg/Twist"](
                        linear=T["geometry_msgs/msg/Vector3"](x=0.5, y=0.0, z=0.0),
                        angular=T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
                    ),
                    covariance=cov,
                ),
            )
            w.write(c_odom, ns, ts.serialize_ros1(odom, "nav_msgs/msg/Odometry"))
            legs, radii = person((who[0] - robot[0], who[1]), spread=0.25)
            r = ray_circle_ranges(angles, legs, radii).astype(np.float32)
            scan = T["sensor_msgs/msg/LaserScan"](
                header=header(seq=k, stamp=st, frame_id="laser"),
                angle_min=float(angles[0]),
                angle_max=float(angles[-1]),
                angle_increment=float(angles[1] - angles[0]),
                time_increment=0.0,
                scan_time=0.1,
                range_min=0.05,
                range_max=8.0,
                ranges=r,
                intensities=np.zeros(0, dtype=np.float32),
            )
            w.write(c_scan, ns + 1000, ts.serialize_ros1(scan, "sensor_msgs/msg/LaserScan"))
            p = T["geometry_msgs/msg/Pose"](
                position=T["geometry_msgs/msg/Point"](x=who[0], y=who[1], z=0.0), orientation=q
            )
            msg = T["geometry_msgs/msg/PoseArray"](header=header(seq=k, stamp=st, frame_id="odom"), poses=[p])
            w.write(c_true, ns + 50_000_000, ts.serialize_ros1(msg, "geometry_msgs/msg/PoseArray"))
            truth.append(who)
    return np.array(truth)


def test_synthetic_bag_odometry(tmp_path: Path) -> None:
    path = tmp_path / "follow.bag"
    write_following_bag(path, seconds=2.0)
    with open_bag(path) as bag:
        t, poses = read_odometry(bag, "/odom")
        assert t.size == 20 and np.allclose(np.diff(t), 0.1)
        assert poses[-1] == pytest.approx([0.95, 0.0, 0.0])
        with pytest.raises(DataFormatError, match="no topic"):
            read_odometry(bag, "/tf")
