"""ETH/UCY trajectory and group readers, on the real zara01 file and on bad files."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wheelchair_assist.io import DataFormatError, read_groups, read_trajectories


def test_reads_zara01(shared_data: Path) -> None:
    ts = read_trajectories(shared_data / "traj" / "crowds_zara01.txt")
    assert len(ts.tracks) == 148
    t0, t1 = ts.span
    assert t0 == 0.0 and t1 > 300.0
    # Samples 0.4 s apart, walking speeds of people.
    tr = ts.tracks[1]
    assert np.allclose(np.diff(tr.t), 0.4)
    speed = np.hypot(*tr.velocity(tr.t).T)
    assert 0.3 < np.median(speed) < 2.0
    ids, pos, vel = ts.at(10.0)
    assert len(ids) == pos.shape[0] == vel.shape[0] > 0
    groups = read_groups(shared_data / "traj" / "zara01_groups.txt")
    assert groups[0] == (1, 2) and (16, 17, 19) in groups


def test_interpolation_and_span(tmp_path: Path) -> None:
    f = tmp_path / "t.txt"
    f.write_text("0 1 0.0 0.0\n10 1 1.0 0.0\n20 1 2.0 2.0\n")
    ts = read_trajectories(f, frame_period=0.04)
    tr = ts.tracks[1]
    assert tr.position(0.2) == pytest.approx([0.5, 0.0])
    assert np.isnan(tr.position(5.0)).all()
    assert tr.velocity(0.0) == pytest.approx([2.5, 0.0])


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("0 1 2\n", "expected 4 columns"),
        ("0 1 a b\n", "expected numbers"),
        ("", "no trajectory rows"),
        ("0 1.5 0 0\n", "non-integer id"),
    ],
)
def test_bad_files_name_file_and_line(tmp_path: Path, text: str, match: str) -> None:
    f = tmp_path / "bad.txt"
    f.write_text(text)
    with pytest.raises(DataFormatError, match=match) as err:
        read_trajectories(f)
    assert str(f) in str(err.value)
    g = tmp_path / "g.txt"
    g.write_text("1 2\nx y\n")
    with pytest.raises(DataFormatError, match=r"g.txt:2"):
        read_groups(g)
