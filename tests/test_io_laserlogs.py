"""CARMEN logs and csm JSON logs: the real files and bad lines."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from wheelchair_assist.io import DataFormatError, read_carmen, read_csm_log
from wheelchair_assist.perception import LaserScan


def test_aces_log(shared_data: Path) -> None:
    scans = read_carmen(shared_data / "scanmatch" / "aces-corrected.log.gz")
    assert len(scans) == 440
    s = scans[0]
    assert s.ranges.size == 180 and s.angle_min == pytest.approx(-math.pi / 2)
    assert s.angle_increment == pytest.approx(math.radians(1.0))
    assert s.pose == pytest.approx([0.89706, -0.180771, -0.454003])
    assert s.stamp == pytest.approx(21.0199)
    assert s.ranges[0] == pytest.approx(6.66)
    assert np.isinf(s.ranges[17])  # "50" means no echo
    ls = LaserScan.from_raw(s)
    assert ls.n_dropped == int(np.isinf(s.ranges).sum()) > 0
    # poses move a little between keyframes
    step = np.hypot(*(scans[1].pose - scans[0].pose)[:2])
    assert 0.05 < step < 2.0


def test_carmen_formats_and_errors(tmp_path: Path) -> None:
    f = tmp_path / "a.log"
    f.write_text(
        "# comment\nODOM 0 0 0 0 0 0 1.0 host 1.0\n"
        "FLASER 4 1.0 2.0 50 3.0 1 2 0.5 1.1 2.1 0.6 12.5 host 12.5\n"
        "ROBOTLASER1 0 -1.0 2.0 0.5 30.0 0.01 0 5 1 2 3 40 5 0 0.1 0.2 0.3 1 2 3 0 0 0 0 0 33.0 host 33.0\n"
    )
    (a,) = read_carmen(f)
    assert a.angle_min == pytest.approx(-math.pi / 2) and a.angle_increment == pytest.approx(math.pi / 4)
    assert a.pose == pytest.approx([1, 2, 0.5]) and a.odometry == pytest.approx([1.1, 2.1, 0.6])
    assert np.isinf(a.ranges[2]) and a.stamp == 12.5
    both = read_carmen(f, kinds=("FLASER", "ROBOTLASER1"))
    r = both[1]
    assert r.angle_min == -1.0 and r.angle_increment == 0.5 and r.ranges.size == 5
    assert np.isinf(r.ranges[3])  # 40 m beyond the 30 m maximum
    assert r.pose == pytest.approx([0.1, 0.2, 0.3]) and r.stamp == 33.0
    bad = tmp_path / "bad.log"
    bad.write_text("FLASER 4 1.0 2.0\n")
    with pytest.raises(DataFormatError, match=r"bad.log:1: FLASER says 4 readings"):
        read_carmen(bad)
    bad.write_text("FLASER 2 1.0 x 1 2 3 4 5 6 7 h 7\n")
    with pytest.raises(DataFormatError, match=r"bad.log:1: expected numbers"):
        read_carmen(bad)
    bad.write_text("ODOM 1 2 3\n")
    with pytest.raises(DataFormatError, match="no FLASER lines"):
        read_carmen(bad)
    with pytest.raises(DataFormatError, match="no such file"):
        read_carmen(tmp_path / "none.log")


def test_csm_log(shared_data: Path, tmp_path: Path) -> None:
    scans = read_csm_log(shared_data / "scanmatch" / "csm_stallo2.log")
    assert len(scans) == 2
    s = scans[0]
    assert s.ranges.size == 1024 and s.angles is not None
    assert s.beam_angles()[0] == pytest.approx(0.0031)
    assert s.odometry == pytest.approx([-0.275, -0.3696, 1.9638])
    assert np.isnan(s.pose).all()  # no true pose in this log
    ls = LaserScan.from_raw(s)
    assert ls.size + ls.n_dropped == 1024
    bad = tmp_path / "c.log"
    bad.write_text('{"nrays": 2, "theta": [0, 1], "readings": [1.0]}')
    with pytest.raises(DataFormatError, match="nrays is 2"):
        read_csm_log(bad)
    bad.write_text('{"nrays": 2,\n "theta": [0, 1], "readings": [1.0, }')
    with pytest.raises(DataFormatError, match=r"c.log:2: not valid JSON"):
        read_csm_log(bad)
