"""Map files (map_server YAML + PGM/PNG), odometry corrected by scan-to-map ICP, and the offline check."""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

from perception_helpers import ROOM, synthetic_scan
from wheelchair_assist.config import ConfigError
from wheelchair_assist.experiments import evaluation as ev
from wheelchair_assist.geometry import between, compose
from wheelchair_assist.io import DataFormatError
from wheelchair_assist.io.maps import FREE_VALUE, OCCUPIED_VALUE, UNKNOWN_VALUE, read_map, write_map
from wheelchair_assist.perception import GridConfig, build_grid, map_reference
from wheelchair_assist.perception.localization import LocalizerConfig, MapLocalizer
from wheelchair_assist.perception.mapping import map_cells


@pytest.mark.parametrize("fmt", ["pgm", "png"])
def test_map_files_round_trip(tmp_path: Path, fmt: str) -> None:
    rng = np.random.default_rng(0)
    occ = rng.random((37, 53)) < 0.2
    free = ~occ & (rng.random(occ.shape) < 0.6)
    image = write_map(tmp_path / "m.yaml", occ, free, 0.05, np.array([-1.5, 2.25]), fmt)
    assert image.suffix == "." + fmt and image.exists()
    back = read_map(tmp_path / "m.yaml")
    assert back.shape == occ.shape and back.resolution == 0.05
    assert np.array_equal(back.occupied, occ) and np.array_equal(back.free, free)
    assert back.origin.tolist() == [-1.5, 2.25]
    # the image's first row is the map's top: cell (0, 0) is the image's last row
    raw = image.read_bytes()
    if fmt == "pgm":
        pixels = np.frombuffer(raw[-occ.size :], dtype=np.uint8).reshape(occ.shape)
        expect = np.where(occ, OCCUPIED_VALUE, np.where(free, FREE_VALUE, UNKNOWN_VALUE))[::-1]
        assert np.array_equal(pixels, expect)
    pts = back.occupied_points()
    assert pts.shape == (int(occ.sum()), 2)
    assert (pts[:, 0] > -1.5).all() and (pts[:, 1] > 2.25).all()


def test_plain_pgm_png_filters_and_bad_map_files(tmp_path: Path) -> None:
    (tmp_path / "a.pgm").write_text("P2\n# a comment\n3 2\n255\n0 254 205\n254 0 0\n")
    (tmp_path / "a.yaml").write_text("image: a.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n")
    m = read_map(tmp_path / "a.yaml")
    assert m.occupied.tolist() == [[False, True, True], [True, False, False]]  # bottom row first
    assert m.free.tolist() == [[True, False, False], [False, True, False]]
    # a PNG whose rows use the Sub, Up, Average and Paeth filters
    import struct
    import zlib

    img = np.array([[0, 10, 20], [30, 40, 50], [60, 70, 80], [90, 100, 110]], dtype=np.int64)
    rows = []
    for r in range(4):
        f = r + 1
        prev = img[r - 1] if r else np.zeros(3, dtype=np.int64)
        enc = []
        for x in range(3):
            a = img[r, x - 1] if x else 0
            b, c = prev[x], (prev[x - 1] if x else 0)
            pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
            pred = {1: a, 2: b, 3: (a + b) // 2, 4: a if pa <= pb and pa <= pc else (b if pb <= pc else c)}[f]
            enc.append((img[r, x] - pred) % 256)
        rows.append(bytes([f, *enc]))

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))

    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 3, 4, 8, 0, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(b"".join(rows))) + chunk(b"IEND", b"")
    (tmp_path / "f.png").write_bytes(png)
    meta = "image: f.png\nresolution: 1\norigin: [0, 0, 0]\nnegate: 1\noccupied_thresh: 0.2\n"
    (tmp_path / "f.yaml").write_text(meta)
    f = read_map(tmp_path / "f.yaml")
    assert f.occupied.tolist() == (img[::-1] / 255.0 > 0.2).tolist()  # negate: p = v / 255
    with pytest.raises(DataFormatError, match="no such map"):
        read_map(tmp_path / "missing.yaml")
    (tmp_path / "b.yaml").write_text("image: a.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.5]\n")
    with pytest.raises(DataFormatError, match="rotated"):
        read_map(tmp_path / "b.yaml")
    (tmp_path / "c.yaml").write_text("image: nothing.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")
    with pytest.raises(DataFormatError, match="cannot read"):
        read_map(tmp_path / "c.yaml")
    (tmp_path / "d.pgm").write_bytes(b"P5\n4 4\n255\n" + bytes(5))
    (tmp_path / "d.yaml").write_text("image: d.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n")
    with pytest.raises(DataFormatError, match="pixels"):
        read_map(tmp_path / "d.yaml")


def _room_map(tmp_path: Path) -> Path:
    poses = np.array([[0.0, 0.0, 0.0], [1.5, 0.5, 1.0], [2.5, -1.0, 2.5], [-1.0, 0.5, -1.5]])
    scans = [synthetic_scan(walls=ROOM, pose=p, n_beams=540, fov=2 * np.pi - 0.01) for p in poses]
    grid = build_grid(scans, poses, GridConfig(resolution=0.05))
    occ, free = map_cells(grid)
    write_map(tmp_path / "room.yaml", occ, free, grid.resolution, grid.origin)
    return tmp_path / "room.yaml"


def test_odometry_corrected_against_the_map_and_a_poor_match_falls_back(tmp_path: Path) -> None:
    ref = map_reference(read_map(_room_map(tmp_path)))
    loc = MapLocalizer(ref)
    # the chair drives a loop; its odometry drifts by 2 cm and 1 degree per step
    truth = [np.array([0.0, 0.0, 0.0])]
    for _ in range(30):
        truth.append(compose(truth[-1], np.array([0.1, 0.0, 0.12])))
    odom = [truth[0]]
    for a, b in itertools.pairwise(truth):
        odom.append(compose(odom[-1], between(a, b) + np.array([0.02, 0.0, np.radians(1.0)])))
    errs = []
    for t, o in zip(truth[1:], odom[1:], strict=True):
        out = loc.update(synthetic_scan(walls=ROOM, pose=t, n_beams=360), o)
        assert out.accepted, out.reason
        errs.append(np.hypot(*(out.pose[:2] - t[:2])))
        assert np.allclose(compose(out.correction, o), out.pose)
    drift = np.hypot(*(odom[-1][:2] - truth[-1][:2]))
    # within a cell: the walls lie on cell boundaries here, so the occupied cells' centres sit half a
    # cell (2.5 cm) to one side of every wall
    assert drift > 0.3 and max(errs) < 0.05 and loc.fallbacks == 0
    # a scan of another room: poor fit, the prediction (odometry with the last correction) is kept
    other = synthetic_scan(walls=ROOM * np.array([2.0, 0.5, 2.0, 0.5]), pose=truth[-1], n_beams=360)
    before = loc.correction.copy()
    out = loc.update(other, odom[-1])
    assert not out.accepted and out.reason
    assert np.allclose(out.correction, before) and np.allclose(out.pose, compose(before, odom[-1]))
    assert loc.fallbacks == 1
    # no match tried (the scan's odometry too uncertain): the prediction, counted and reported
    out = loc.skip(odom[-1], "no odometry near the scan")
    assert not out.accepted and out.reason == "no odometry near the scan" and loc.fallbacks == 2
    assert np.allclose(out.correction, before) and np.allclose(out.pose, compose(before, odom[-1]))
    with pytest.raises(ConfigError, match="min_fitness"):
        LocalizerConfig(min_fitness=2.0)


def test_map_command_and_eval_localization_on_aces(shared_data: Path, tmp_path: Path) -> None:
    from wheelchair_assist.cli import main

    log = shared_data / "scanmatch" / "aces-corrected.log.gz"
    assert main(["map", str(log), "--out", str(tmp_path / "aces.yaml"), "--format", "png"]) == 0
    m = read_map(tmp_path / "aces.yaml")
    assert m.resolution == 0.05 and m.occupied.sum() > 5000
    r = ev.eval_localization(log, tmp_path / "aces.yaml", seed=0)
    assert r["scans"] == 440
    # the README's numbers: the drift alone wanders metres off, ICP keeps within centimetres
    assert r["odometry"]["ate_rmse_m"] > 5.0
    assert r["odometry_icp"]["ate_rmse_m"] < 0.15 < r["odometry"]["ate_rmse_m"]
    assert r["matches_accepted"] > 0.9 * (r["scans"] - 1)
    assert r["fallbacks"] == sum(r["fallback_reasons"].values())
    assert main(["eval", "localization", str(log), "--map", str(tmp_path / "missing.yaml")]) == 2


def test_the_odometry_drift_model_biases_and_noise() -> None:
    """The drift of ``eval localization`` and ``ros-sim --odom-drift``: its biases alone give 1% more
    distance and 0.005 rad of heading per metre; the noise grows with the step; a pose sequence's
    odometry is its steps chained."""
    from wheelchair_assist.sim.odometry import OdometryDrift

    rng = np.random.default_rng(0)
    bias_only = OdometryDrift(trans_noise=0.0, rot_noise=0.0, rot_noise_per_m=0.0)
    odom = bias_only.step(np.zeros(3), np.zeros(3), np.array([1.0, 0.0, 0.0]), rng)
    assert odom == pytest.approx([1.01, 0.0, 0.005])
    assert bias_only.step(odom, np.ones(3), np.ones(3), rng) == pytest.approx(odom)  # no motion, no drift
    truth = np.column_stack([np.linspace(0.0, 10.0, 101), np.zeros(101), np.zeros(101)])
    model = OdometryDrift()
    a = model.odometry(truth, np.random.default_rng(3))
    b = [truth[0]]
    r = np.random.default_rng(3)
    for k in range(1, 101):
        b.append(model.step(b[-1], truth[k - 1], truth[k], r))
    assert np.allclose(a, np.array(b)) and np.allclose(a[0], truth[0])
    # 10 m straight: the heading bias alone turns it by 0.05 rad; the noise is 2% of each 0.1 m step
    assert 0.0 < abs(a[-1, 2]) < 0.2 and 0.02 < float(np.hypot(*(a[-1, :2] - truth[-1, :2]))) < 1.0
