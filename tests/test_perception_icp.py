"""Point-to-line ICP and the occupancy grid, on synthetic rooms with known poses and on the ACES log."""

from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np
import pytest

from perception_helpers import ROOM, synthetic_scan
from wheelchair_assist.config import ConfigError
from wheelchair_assist.geometry import between, point_segment_distances
from wheelchair_assist.io import read_carmen
from wheelchair_assist.perception import (
    GridConfig,
    IcpConfig,
    LaserScan,
    Reference,
    build_grid,
    map_reference,
    match_scans,
    match_to_map,
)


def _err(truth: np.ndarray, est: np.ndarray) -> tuple[float, float]:
    d = between(truth, est)
    return float(np.hypot(d[0], d[1])), float(abs(np.degrees(d[2])))


@pytest.mark.parametrize("offset", [(0.08, -0.08, 0.08), (-0.1, 0.05, -0.12), (0.0, 0.0, 0.0)])
def test_recovers_a_known_motion_in_a_room(offset: tuple[float, float, float]) -> None:
    pose_a, pose_b = np.zeros(3), np.array([0.3, 0.1, 0.1])
    a = synthetic_scan(walls=ROOM, pose=pose_a)
    b = synthetic_scan(walls=ROOM, pose=pose_b)
    truth = between(pose_a, pose_b)
    ref = Reference.from_scan_points(a.points(), 0.5)
    res = match_scans(ref, b.points(), truth + np.array(offset))
    et, er = _err(truth, res.pose)
    assert et < 0.005 and er < 0.1
    assert not res.failed and res.converged and res.rms < 0.005
    assert res.inlier_ratio > 0.8
    assert np.all(np.linalg.eigvalsh(res.covariance) >= -1e-15)


def test_noise_is_averaged_out() -> None:
    rng = np.random.default_rng(4)
    pose_b = np.array([0.2, -0.15, -0.05])
    a = synthetic_scan(walls=ROOM, noise=0.01, rng=rng)
    b = synthetic_scan(walls=ROOM, pose=pose_b, noise=0.01, rng=rng)
    res = match_scans(Reference.from_scan_points(a.points(), 0.5), b.points(), pose_b + np.array([0.05, 0.05, 0.05]))
    et, er = _err(pose_b, res.pose)
    assert et < 0.01 and er < 0.2
    assert 0.005 < res.rms < 0.02  # about the range noise
    assert np.sqrt(res.covariance[0, 0]) < 0.005


def test_a_corridor_is_flagged_degenerate_and_a_mismatch_fails() -> None:
    corridor = np.array([[-50.0, -1.0, 50.0, -1.0], [-50.0, 1.0, 50.0, 1.0]])
    a = synthetic_scan(walls=corridor)
    b = synthetic_scan(walls=corridor, pose=np.array([0.5, 0.0, 0.0]))
    res = match_scans(Reference.from_scan_points(a.points(), 0.5), b.points(), np.array([0.4, 0.0, 0.0]))
    assert res.failed and "degenerate" in res.reason
    far = np.random.default_rng(0).uniform(20, 30, size=(100, 2))
    res = match_scans(Reference.from_scan_points(a.points(), 0.5), far, np.zeros(3))
    assert res.failed and "matched" in res.reason
    few = match_scans(Reference.from_scan_points(a.points(), 0.5), far[:2], np.zeros(3))
    assert few.failed and few.iterations == 0


def test_config_checks() -> None:
    with pytest.raises(ConfigError, match="min_correspondence"):
        IcpConfig(min_correspondence=2.0, max_correspondence=1.0)
    with pytest.raises(ConfigError, match="heading_search_deg"):
        IcpConfig(heading_search_deg=())
    with pytest.raises(ValueError, match="at least 2"):
        Reference.from_scan_points(np.zeros((1, 2)), 0.5)


def test_grid_map_and_localisation_against_it() -> None:
    poses = np.array([[0.0, 0.0, 0.0], [1.5, 0.5, 1.0], [2.5, -1.0, 2.5], [-1.0, 0.5, -1.5]])
    scans = [synthetic_scan(walls=ROOM, pose=p, n_beams=540, fov=2 * np.pi - 0.01) for p in poses]
    grid = build_grid(scans, poses, GridConfig(resolution=0.05))
    occ = grid.occupied_points()
    d = point_segment_distances(occ, ROOM).min(axis=1)
    assert occ.shape[0] > 100 and np.percentile(d, 95) < 0.05
    prob = grid.probability()
    r, c = grid.cell_of(np.array([[1.0, 0.0], [6.0, 0.0]]))[0]
    assert prob[r, c] < 0.2  # seen through: free
    assert grid.cell_of(np.array([[100.0, 0.0]]))[0, 1] >= grid.shape[1]  # outside the map
    # localise a new scan from a pose the map was not built from
    truth = np.array([0.8, -0.6, 0.4])
    scan = synthetic_scan(walls=ROOM, pose=truth, n_beams=360)
    res = match_to_map(map_reference(grid), scan, truth + np.array([0.1, -0.08, 0.06]))
    et, er = _err(truth, res.pose)
    assert et < 0.03 and er < 0.5 and not res.failed
    with pytest.raises(ValueError, match="poses"):
        build_grid(scans, poses[:2])


def test_aces_slice(shared_data: Path, tmp_path: Path) -> None:
    src = shared_data / "scanmatch" / "aces-corrected.log.gz"
    with gzip.open(src, "rt") as fh:
        lines = [ln for ln in fh if ln.startswith("FLASER")][:41]
    part = tmp_path / "aces40.log"
    part.write_text("".join(lines))
    scans = [LaserScan.from_raw(r) for r in read_carmen(part)]
    assert len(scans) == 41 and all(s.n_beams == 180 for s in scans)
    rng = np.random.default_rng(0)
    errs = []
    for k in range(40):
        raws = read_carmen(part)
        truth = between(raws[k].pose, raws[k + 1].pose)
        guess = truth + rng.normal(0, 1, 3) * [0.1, 0.1, np.radians(5)]
        res = match_scans(Reference.from_scan_points(scans[k].points(), 0.5), scans[k + 1].points(), guess)
        errs.append(_err(truth, res.pose))
    e = np.array(errs)
    assert np.median(e[:, 0]) < 0.05 and np.median(e[:, 1]) < 0.5
    assert np.mean((e[:, 0] < 0.05) & (e[:, 1] < 1.0)) >= 0.6
