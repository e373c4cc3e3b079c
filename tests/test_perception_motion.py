"""The displacement features: static things under a known ego-motion stay at ~0, moving ones move."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from perception_helpers import ROOM, synthetic_scan
from wheelchair_assist.config import ConfigError
from wheelchair_assist.geometry import compose, inverse, transform_points
from wheelchair_assist.io import DataFormatError
from wheelchair_assist.perception import LegDetector, LegDetectorConfig
from wheelchair_assist.perception.classifier import TreeEnsemble
from wheelchair_assist.perception.config import MotionConfig
from wheelchair_assist.perception.features import FEATURE_NAMES, N_FEATURES, Clusters, segment_scan
from wheelchair_assist.perception.motion import (
    DISPLACEMENT_CAP,
    UNKNOWN,
    MotionHistory,
    cluster_displacement,
    motion_feature_names,
)
from wheelchair_assist.perception.scan import LaserScan

CHAIR_LEG = np.array([[2.0, -1.0]])  # a static post (world), radius 3 cm
WALKER_START = np.array([2.6, 0.6])  # a leg, radius 6 cm, walking away from the origin along x


def _scene(k: int, sensor_pose: np.ndarray, step: float = 0.15) -> tuple[np.ndarray, LaserScan]:
    """Scan ``k`` from ``sensor_pose`` (world): the room, the post, and the leg moved ``k * step`` m along x."""
    leg = WALKER_START + np.array([k * step, 0.0])
    circles = np.vstack([CHAIR_LEG, leg])
    scan = synthetic_scan(circles, np.array([0.03, 0.06]), ROOM, pose=sensor_pose)
    return leg, replace(scan, stamp=k / 7.5)


def _nearest_cluster(clusters: Clusters, world_xy: np.ndarray, sensor_pose: np.ndarray) -> int:
    local = transform_points(inverse(sensor_pose), world_xy[None])[0]
    return int(np.argmin(np.hypot(*(clusters.centroids - local).T)))


def test_the_kernel_takes_each_clusters_median_distance_and_caps_it() -> None:
    earlier = np.array([[0.0, 0.0]])
    # cluster 0: three points 0.1, 0.3, 0.2 m from the earlier point; cluster 1: four points (median of the middle two)
    pts = np.array([[0.1, 0.0], [0.3, 0.0], [0.0, 0.2], [0.0, 0.1], [0.4, 0.0], [0.2, 0.0], [0.3, 0.0]])
    members = np.arange(7)
    offsets = np.array([0, 3, 7])
    d = cluster_displacement(pts, members, offsets, earlier, np.zeros(3))
    assert d == pytest.approx([0.2, 0.25])
    # the current sensor 0.1 m ahead of the earlier one (along x): every point 0.1 m farther on x
    d = cluster_displacement(pts, members, offsets, earlier, np.array([0.1, 0.0, 0.0]))
    assert d[1] == pytest.approx(np.median([0.2, 0.5, 0.3, 0.4]))
    far = cluster_displacement(pts + 50.0, members, offsets, earlier, np.zeros(3))
    assert (far == DISPLACEMENT_CAP).all()
    assert (cluster_displacement(pts, members, offsets, np.zeros((0, 2)), np.zeros(3)) == DISPLACEMENT_CAP).all()


@pytest.mark.parametrize("odometry", [True, False])
def test_a_static_post_stays_still_and_a_walking_leg_moves_under_ego_motion(odometry: bool) -> None:
    # the sensor drives forward and turns: 8 cm and 3 degrees per scan (7.5 Hz)
    step = np.array([0.08, 0.01, np.radians(3.0)])
    pose = np.zeros(3)
    hist = MotionHistory(MotionConfig())
    assert hist.names == ("displacement_0.13s", "displacement_0.27s", "displacement_0.40s")
    seen = []
    for k in range(6):
        leg, scan = _scene(k, pose)
        cl = segment_scan(scan)
        f = hist.update(scan, cl, pose if odometry else None)
        post, walker = _nearest_cluster(cl, CHAIR_LEG[0], pose), _nearest_cluster(cl, leg, pose)
        seen.append((f[post], f[walker]))
        pose = compose(pose, step)
    # the first scan has no history; the second has one lag (0.13 s), the fourth all three
    assert (seen[0][0] == UNKNOWN).all() and (seen[1][0][1:] == UNKNOWN).all() and seen[1][0][0] != UNKNOWN
    for post_f, walker_f in seen[3:]:
        assert (post_f >= 0.0).all() and (post_f < 0.01).all()  # static in the world: ~0 despite the ego-motion
        # the leg walked 0.15 m per scan along x: at each lag, the distance to the nearest earlier
        # point of it is most of its travel (less the part along its own surface)
        travel = np.array([0.15, 0.30, 0.45])
        assert (walker_f >= 0.75 * travel).all() and (walker_f <= travel + 0.01).all()
    assert hist.failed_matches == 0 and hist.matches == (0 if odometry else 5)


def test_a_gap_another_laser_layout_or_a_failed_match_starts_the_history_again() -> None:
    hist = MotionHistory(MotionConfig(max_gap=0.5))
    _, s0 = _scene(0, np.zeros(3))
    _, s1 = _scene(1, np.zeros(3))
    hist.update(s0, segment_scan(s0))
    late = replace(s1, stamp=s0.stamp + 0.9)
    assert (hist.update(late, segment_scan(late)) == UNKNOWN).all()
    nxt = replace(s1, stamp=late.stamp + 0.133)
    assert (hist.update(nxt, segment_scan(nxt))[:, 0] != UNKNOWN).all()
    # a scan matched against nothing alike (a wall moved 3 m): no usable motion, no features
    empty = synthetic_scan(None, None, np.array([[9.0, -0.3, 9.0, 0.3]]))
    lost = replace(empty, stamp=nxt.stamp + 0.133)
    assert (hist.update(lost, segment_scan(lost)) == UNKNOWN).all()
    assert hist.failed_matches == 1


def test_lags_are_times_so_another_scan_rate_takes_the_nearest_earlier_scan() -> None:
    # a 10 Hz laser, the leg walking 0.1 m per scan: lags 0.133, 0.267, 0.4 s take the scans 0.1, 0.3, 0.4 s old
    hist = MotionHistory(MotionConfig())
    for k in range(6):
        leg = WALKER_START + np.array([k * 0.1, 0.0])
        scan = replace(synthetic_scan(np.vstack([CHAIR_LEG, leg]), np.array([0.03, 0.06]), ROOM), stamp=0.1 * k)
        cl = segment_scan(scan)
        f = hist.update(scan, cl, np.zeros(3))
    walker = _nearest_cluster(cl, leg, np.zeros(3))
    travel = np.array([0.1, 0.3, 0.4])
    assert (f[walker] >= 0.75 * travel).all() and (f[walker] <= travel + 0.01).all()


def test_motion_config_is_checked() -> None:
    with pytest.raises(ConfigError, match="lags"):
        MotionConfig(lags=())
    with pytest.raises(ConfigError, match="lags"):
        MotionConfig(lags=(0.1, -0.2))
    with pytest.raises(ConfigError, match="ego_motion"):
        MotionConfig(ego_motion="gps")


class _MovingLegs:
    """A classifier taking the displacement features: a cluster moving 5 cm or more at the first lag is a leg."""

    motion_lags = (0.133, 0.267, 0.4)

    def leg_probability(self, features: np.ndarray) -> np.ndarray:
        assert features.shape[1] == N_FEATURES + 3
        return (features[:, N_FEATURES] >= 0.05).astype(float)


def test_the_detector_keeps_one_history_per_laser_and_finds_the_moving_leg() -> None:
    det = LegDetector(LegDetectorConfig(leg_threshold=0.5, single_leg_threshold=0.5), _MovingLegs())
    assert det.motion is not None and det.motion.lags == (0.133, 0.267, 0.4)
    for k in range(3):
        leg, scan = _scene(k, np.zeros(3))
        # a second laser's scans interleaved (another frame): they must not disturb the first one's history
        other = replace(synthetic_scan(None, None, ROOM), stamp=scan.stamp + 0.01, frame_id="rear")
        d = det.detect(scan)
        det.detect(other)
    assert d.n_legs == 1 and np.hypot(*(d.leg_xy[0] - leg)) < 0.08  # the moving leg, not the post
    assert det.motion_report() == {"scans": 6, "matches": 4, "failed_matches": 0}  # 2 + 2 matches, one per later scan
    det.reset()
    assert det.detect(scan).n_legs == 0  # no history: nothing has moved yet


def test_a_model_with_motion_features_round_trips(tmp_path: Path) -> None:
    names = FEATURE_NAMES + motion_feature_names((0.133, 0.267, 0.4))
    f = np.array([[N_FEATURES, -1, -1]])
    ens = TreeEnsemble(
        feature=f,
        threshold=np.array([[0.05, 0.0, 0.0]]),
        left=np.array([[1, 0, 0]]),
        right=np.array([[2, 0, 0]]),
        value=np.array([[0.0, 0.1, 0.9]]),
        feature_names=names,
        metadata={"motion_lags": [0.133, 0.267, 0.4]},
    )
    back = TreeEnsemble.load(ens.save(tmp_path / "m.npz"))
    assert back.motion_lags == (0.133, 0.267, 0.4) and back.feature_names == names
    x = np.zeros((2, len(names)))
    x[1, N_FEATURES] = 0.2
    assert back.leg_probability(x) == pytest.approx([0.1, 0.9])
    # a model naming motion features without their lags (or the other way round) is refused
    bad = replace(ens, metadata={})
    with pytest.raises(DataFormatError, match="features"):
        TreeEnsemble.load(bad.save(tmp_path / "bad.npz"))


def test_training_features_come_from_earlier_scans_of_the_same_run_only() -> None:
    pytest.importorskip("sklearn")
    from wheelchair_assist.perception.dataset import LabelledScan
    from wheelchair_assist.perception.train_legs import Example, motion_rows

    cfg = LegDetectorConfig()

    def examples(last_step: float) -> list[Example]:
        out = []
        for k in range(5):
            _, scan = _scene(k, np.zeros(3), step=last_step if k == 4 else 0.15)
            s = LabelledScan(scan, np.zeros((0, 2)), "bag", "/scan", k, False)
            out.append(Example(s, "bag", 0 if k < 3 else 1))  # scans 3 and 4 are another fold
        return out

    a, b = examples(0.15), examples(0.6)  # the same scans but the last
    rows = [motion_rows(ex, {id(e): segment_scan(e.scan.scan) for e in ex}, -1, cfg) for ex in (a, b)]
    fa, fb = ([r[id(e)] for e in ex] for r, ex in zip(rows, (a, b), strict=True))
    for k in range(4):  # a later scan changes nothing before it
        assert np.array_equal(fa[k], fb[k])
    assert (fa[0] == UNKNOWN).all() and (fa[2][:, :2] != UNKNOWN).all()
    assert (fa[3] == UNKNOWN).all()  # a fold starts its own history: nothing from the fold before
    assert (fa[4][:, 0] != UNKNOWN).all()


def test_still_labels_are_those_that_stayed_within_5_cm_over_0_4_s() -> None:
    pytest.importorskip("sklearn")
    from wheelchair_assist.perception.dataset import LabelledScan
    from wheelchair_assist.perception.train_legs import Example, label_motion, still_view

    rows = []
    for k in range(6):
        _, scan = _scene(k, np.zeros(3))
        labels = np.array([[1.0, 0.0], [2.0 + 0.1 * k, 1.0]])  # one standing, one walking 0.75 m/s
        s = LabelledScan(scan, labels, "bag", "/scan", k, True)
        cl = segment_scan(scan)
        rows.append((Example(s, "bag", 0), s, cl, np.zeros(cl.size)))
    d = label_motion(rows)
    assert np.isnan(d[id(rows[1][1])]).all()  # nothing 0.4 s (+/- 0.2 s) before the second scan
    assert d[id(rows[5][1])] == pytest.approx([0.0, 0.3])  # 0.4 s before: scan 2
    v = still_view(rows, LegDetectorConfig(), {"bag": {"setting": [0.5]}})
    assert v["still_labels"] == v["moving_labels"] == 4 and v["still_recall"] == v["moving_recall"] == 0.0


def test_the_motion_model_is_shipped_beside_the_geometry_model() -> None:
    from wheelchair_assist.perception import geometry_classifier, motion_classifier

    default, moving = geometry_classifier(), motion_classifier()
    assert default.motion_lags is None and default.feature_names == FEATURE_NAMES
    assert moving.motion_lags is not None and len(moving.feature_names) == N_FEATURES + len(moving.motion_lags)
    # the geometry model needs no history: one scan alone gives the same legs every time
    det = LegDetector(LegDetectorConfig(), default)
    _, scan = _scene(0, np.zeros(3))
    assert det.motion is None and det.detect(scan).n_legs == det.detect(scan).n_legs
    assert LegDetector(LegDetectorConfig(), moving).motion is not None
