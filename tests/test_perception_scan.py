"""LaserScan validation and frames; ray casting; segmentation and cluster features on known shapes."""

from __future__ import annotations

import numpy as np
import pytest

from perception_helpers import ROOM, synthetic_scan
from wheelchair_assist.io.scans import RawScan
from wheelchair_assist.perception.features import FEATURE_NAMES, RADIUS_CAP, segment_scan, split_runs
from wheelchair_assist.perception.scan import LaserScan
from wheelchair_assist.perception.synthetic import leg_pair, ray_circle_ranges, ray_segment_ranges

F = {n: i for i, n in enumerate(FEATURE_NAMES)}


def test_invalid_ranges_are_dropped_with_a_count() -> None:
    r = np.array([1.0, np.nan, np.inf, -np.inf, 0.01, 30.0, 2.0, 5.0])
    a = np.linspace(-1.0, 1.0, r.size)
    s = LaserScan.from_ranges(r, a, 0.02, 20.0, stamp=3.0)
    assert s.n_beams == 8 and s.n_dropped == 5 and s.size == 3
    assert s.ranges.tolist() == [1.0, 2.0, 5.0]
    assert s.index.tolist() == [0, 6, 7]
    assert np.allclose(s.angles, a[[0, 6, 7]])
    assert np.isfinite(s.points()).all()
    # the limits themselves are valid
    edge = LaserScan.from_ranges(np.array([0.02, 20.0]), np.array([0.0, 0.1]), 0.02, 20.0)
    assert edge.n_dropped == 0


def test_points_in_sensor_chair_and_world_frames() -> None:
    s = LaserScan.from_ranges(
        np.array([1.0, 2.0]), np.array([0.0, np.pi / 2]), 0.0, 5.0, sensor_pose=np.array([0.5, 0.0, np.pi])
    )
    assert np.allclose(s.points(), [[1.0, 0.0], [0.0, 2.0]])
    # the sensor looks backwards from 0.5 m ahead of the chair's origin
    assert np.allclose(s.points_in_chair(), [[-0.5, 0.0], [0.5, -2.0]])
    world = s.points_in_world(np.array([10.0, 0.0, np.pi / 2]))
    assert np.allclose(world, [[10.0, -0.5], [12.0, 0.5]])


def test_from_raw_and_bad_input() -> None:
    raw = RawScan(np.array([1.0, np.nan, 3.0]), -0.1, 0.1, 0.1, 5.0, stamp=7.0, frame_id="laser")
    s = LaserScan.from_raw(raw)
    assert s.n_dropped == 1 and s.stamp == 7.0 and s.frame_id == "laser"
    assert np.allclose(s.angles, [-0.1, 0.1])
    with pytest.raises(ValueError, match="same length"):
        LaserScan.from_ranges(np.ones(3), np.zeros(2), 0.0, 1.0)
    with pytest.raises(ValueError, match="increase"):
        LaserScan.from_ranges(np.ones(3), np.array([0.0, 0.2, 0.1]), 0.0, 2.0)
    with pytest.raises(ValueError, match="range_min"):
        LaserScan.from_ranges(np.ones(2), np.array([0.0, 0.1]), 3.0, 2.0)


def test_ray_casting_golden_values() -> None:
    a = np.array([0.0, np.pi / 2, np.pi])
    r = ray_circle_ranges(a, np.array([[2.0, 0.0]]), np.array([0.5]))
    assert r[0] == pytest.approx(1.5) and np.isinf(r[1:]).all()
    w = ray_segment_ranges(a, np.array([[1.0, -1.0, 1.0, 1.0], [-3.0, -1.0, -3.0, 1.0], [-1.0, 2.0, 1.0, 2.0]]))
    assert w.tolist() == pytest.approx([1.0, 2.0, 3.0])
    # inside a circle: no hit
    assert np.isinf(ray_circle_ranges(a, np.array([[0.1, 0.0]]), np.array([0.5]))).all()


def test_leg_pair_is_two_separate_legs_in_range() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        c, r = leg_pair(rng, distance=(1.0, 2.0), bearing=(-0.5, 0.5))
        assert np.hypot(*(c[0] - c[1])) > r.sum()
        assert 1.0 - 0.3 <= np.hypot(*c.mean(axis=0)) <= 2.0 + 0.3
        assert ((r >= 0.045) & (r <= 0.09)).all()


def test_split_runs_at_jumps() -> None:
    pts = np.array([[0.0, 0.0], [0.05, 0.0], [0.1, 0.0], [1.0, 0.0], [1.05, 0.0], [3.0, 0.0]])
    assert split_runs(pts, 0.13).tolist() == [0, 3, 5]
    assert split_runs(np.zeros((0, 2)), 0.13).size == 0


def test_features_of_a_leg_and_a_wall() -> None:
    scan = synthetic_scan(np.array([[2.0, 0.0]]), np.array([0.06]), np.array([[4.0, -3.0, 4.0, 3.0]]))
    cl = segment_scan(scan)
    assert cl.size == 3  # the leg splits the wall behind it in two
    leg = int(np.argmin(np.hypot(*(cl.centroids - [2.0, 0.0]).T)))
    wall = 0 if leg != 0 else 1
    f = cl.features
    # the leg: the visible half circle of radius 6 cm, about 12 cm wide, its circle recovered
    assert f[leg, F["radius"]] == pytest.approx(0.06, abs=0.005)
    assert f[leg, F["circularity"]] < 1e-3
    assert 0.09 < f[leg, F["width"]] < 0.125
    assert f[leg, F["distance"]] == pytest.approx(1.96, abs=0.03)
    assert f[leg, F["iav_std"]] < 0.05  # a circular arc sees its chord under a constant angle
    assert f[leg, F["occluded_left"]] == 0 and f[leg, F["occluded_right"]] == 0
    assert f[leg, F["jump_left"]] > 1.5
    # the wall: a straight line, its circle radius capped
    assert f[wall, F["linearity"]] < 1e-6
    assert f[wall, F["radius"]] == RADIUS_CAP
    assert f[wall, F["mean_curvature"]] < 1e-3
    # the wall behind the leg is occluded by it
    assert f[wall, F["occluded_left"]] + f[wall, F["occluded_right"]] >= 1
    assert f[leg, F["n_points"]] == cl.sizes[leg]


def test_segmentation_drops_small_and_far_clusters() -> None:
    scan = synthetic_scan(walls=ROOM, n_beams=360)
    cl = segment_scan(scan)
    assert cl.size >= 3
    assert (cl.sizes >= 3).all()
    assert (cl.features[:, F["distance"]] <= 10.0).all()
    # every point of a cluster is within 13 cm of the next one
    for c in range(cl.size):
        q = cl.cluster_points(c)
        assert (np.hypot(*np.diff(q, axis=0).T) <= 0.13).all()


def test_resampling_keeps_the_nearest_beam_and_the_grid() -> None:
    angles = np.radians(np.arange(0.0, 90.0, 0.25))
    ranges = 2.0 + 0.001 * np.arange(angles.size)
    ranges[10:14] = np.inf  # no return
    scan = LaserScan.from_ranges(ranges, angles, 0.05, 10.0)
    step = np.radians(1.0)
    r = scan.resampled(step)
    assert r.angle_increment == pytest.approx(step)
    assert np.allclose(np.diff(r.angles) / step, np.round(np.diff(r.angles) / step))  # on the 1-degree grid
    assert r.n_beams == 90 and r.size == 89  # the beams of degree 3 (10..13) gave nothing
    # each kept beam is the original one pointing at the grid angle
    k = np.round((r.angles - angles[0]) / np.radians(0.25)).astype(int)
    assert np.allclose(r.ranges, ranges[k]) and (np.diff(r.index) >= 1).all()
    assert scan.resampled(np.radians(0.2)) is scan  # already as fine: unchanged
    with pytest.raises(ValueError, match="step"):
        scan.resampled(0.0)


def test_a_gap_without_returns_splits_clusters_and_leaves_open_space_beside_them() -> None:
    from wheelchair_assist.perception.config import SegmentationConfig

    angles = np.radians(np.arange(-20.0, 20.0, 0.35))
    ranges = np.full(angles.size, np.inf)
    ranges[50:58] = 2.0  # a short arc, then nothing, then a wall 4 cm behind it
    ranges[62:90] = 2.04
    scan = LaserScan.from_ranges(ranges, angles, 0.05, 5.6)
    cl = segment_scan(scan)
    assert cl.size == 2  # the 3 missing beams (more than 2) split them
    arc = int(np.argmin(cl.features[:, F["distance"]]))
    assert cl.features[arc, F["jump_left"]] == 5.0 and cl.features[arc, F["occluded_left"]] == 0
    # without the rule, the points across the gap are neighbours: one cluster
    one = segment_scan(scan, SegmentationConfig(max_missing_beams=None))
    assert one.size == 1


def test_other_lasers_see_a_copy_of_the_scan() -> None:
    from wheelchair_assist.perception.dataset import LaserProfile, as_seen_by

    scan = synthetic_scan(walls=ROOM, n_beams=720)
    rng = np.random.default_rng(0)
    coarse = as_seen_by(scan, LaserProfile("c", decimate=2), rng)
    assert coarse.angle_increment == pytest.approx(2 * scan.angle_increment)
    even = scan.index % 2 == 0
    assert coarse.size == even.sum() and np.array_equal(coarse.index, scan.index[even] // 2)
    short = as_seen_by(scan, LaserProfile("s", noise=0.01, range_max=3.0, dropout=0.1), rng)
    assert short.ranges.max() <= 3.0 and short.range_max == 3.0
    assert 0.5 * scan.size < short.size < scan.size


def test_euclidean_clusters_join_a_far_leg_seen_on_both_sides_of_a_near_pole() -> None:
    # a thin pole at 1 m in front of a leg at 2 m: its shadow splits the leg's returns in two runs,
    # closer together than the split distance, which single linkage joins (leg_tracker's clusters)
    scan = synthetic_scan(np.array([[1.0, 0.0], [2.0, 0.0]]), np.array([0.02, 0.1]))
    runs = segment_scan(scan, method="runs")
    eucl = segment_scan(scan, method="euclidean")
    assert runs.size == 3 and eucl.size == 2
    far = int(np.argmax(np.hypot(*eucl.centroids.T)))
    idx = eucl.cluster_indices(far)
    assert (np.diff(idx) > 0).all() and (np.diff(idx) > 1).any()  # scan order, skipping the pole's beams
    assert eucl.sizes[far] == runs.sizes[0] + runs.sizes[2]
    assert abs(eucl.centroids[far, 1]) < 0.02 and 1.9 < eucl.centroids[far, 0] < 2.0
    assert eucl.features[far, F["n_points"]] == eucl.sizes[far]
    with pytest.raises(ValueError, match="euclidean or runs"):
        segment_scan(scan, method="nearest")


def test_a_scan_seen_in_a_smaller_room_has_a_wall_behind_its_legs() -> None:
    from wheelchair_assist.perception.dataset import LaserProfile, as_seen_by, walled

    scan = synthetic_scan(np.array([[2.0, 0.0]]), np.array([0.06]), n_beams=360)  # a leg in open space
    assert scan.n_dropped > 0  # the beams past the leg return nothing
    room = walled(scan, 3.0, 0.0, np.random.default_rng(0))
    assert room.size == room.n_beams == scan.n_beams and room.n_dropped == 0
    assert room.ranges.max() == pytest.approx(3.0)
    kept = np.isin(room.index, scan.index)
    assert np.array_equal(room.ranges[scan.index], np.minimum(scan.ranges, 3.0))
    assert room.angles[scan.index] == pytest.approx(scan.angles) and (~kept).any()
    # the leg is still there, its neighbours now a wall 1 m behind it instead of open space
    near = segment_scan(room)
    leg = int(np.argmin(near.features[:, F["distance"]]))
    assert near.features[leg, F["jump_left"]] == pytest.approx(1.0 + 0.06, abs=0.1)
    far = as_seen_by(scan, LaserProfile("w", wall_gap=(0.5, 0.5)), np.random.default_rng(0), farthest=2.0)
    assert far.ranges.max() == pytest.approx(2.5)
