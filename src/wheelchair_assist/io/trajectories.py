"""Readers for recorded pedestrian trajectories: the ETH/UCY text format and group files.

The trajectory format has one row per person and frame, ``frame ped_id x y`` (tab or space separated,
metres). In the UCY files used here frames are numbered every 10 and 10 frames are 0.4 s
(``frame_period = 0.04`` s). A group file has one group per line: the ids of its members.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..geometry import FloatArray


class DataFormatError(ValueError):
    """A data file is not in the expected format; the message names the file and the line."""


#: Largest person id and coordinate or frame number (m, frames) a trajectory file may hold.
_MAX_ID = 2**53
_MAX_VALUE = 1.0e9


@dataclass(frozen=True, eq=False)
class Track:
    """One person's samples: times ``t`` (s, increasing) and positions ``xy (K, 2)`` (m)."""

    id: int
    t: FloatArray
    xy: FloatArray

    def position(self, time: float | FloatArray) -> FloatArray:
        """Linearly interpolated position(s) at ``time``; NaN outside the recorded span."""
        tt = np.atleast_1d(np.asarray(time, dtype=float))
        x = np.interp(tt, self.t, self.xy[:, 0], left=np.nan, right=np.nan)
        y = np.interp(tt, self.t, self.xy[:, 1], left=np.nan, right=np.nan)
        out = np.stack([x, y], axis=-1)
        return out[0] if np.ndim(time) == 0 else out

    def velocity(self, time: float | FloatArray) -> FloatArray:
        """Velocity (m/s) by central differences of the samples, interpolated at ``time``."""
        tt = np.atleast_1d(np.asarray(time, dtype=float))
        if self.t.size < 2:
            out = np.zeros((tt.size, 2))
        else:
            vx = np.gradient(self.xy[:, 0], self.t)
            vy = np.gradient(self.xy[:, 1], self.t)
            out = np.stack([np.interp(tt, self.t, vx), np.interp(tt, self.t, vy)], axis=-1)
        return out[0] if np.ndim(time) == 0 else out

    @property
    def start(self) -> float:
        return float(self.t[0])

    @property
    def end(self) -> float:
        return float(self.t[-1])


@dataclass(frozen=True, eq=False)
class TrajectorySet:
    """All tracks of a recording, by person id, and the frame period used to read it."""

    tracks: dict[int, Track]
    frame_period: float
    source: str = ""

    @property
    def ids(self) -> list[int]:
        return sorted(self.tracks)

    @property
    def span(self) -> tuple[float, float]:
        return min(t.start for t in self.tracks.values()), max(t.end for t in self.tracks.values())

    def frames(self) -> FloatArray:
        """Sorted unique sample times (s)."""
        return np.unique(np.concatenate([t.t for t in self.tracks.values()]))

    def at(self, time: float) -> tuple[list[int], FloatArray, FloatArray]:
        """People present at ``time``: ids, positions ``(P, 2)`` and velocities ``(P, 2)``."""
        ids, pos, vel = [], [], []
        for pid in self.ids:
            tr = self.tracks[pid]
            if tr.start <= time <= tr.end:
                ids.append(pid)
                pos.append(tr.position(time))
                vel.append(tr.velocity(time))
        if not ids:
            return [], np.zeros((0, 2)), np.zeros((0, 2))
        return ids, np.array(pos), np.array(vel)


def read_trajectories(path: str | Path, frame_period: float = 0.04) -> TrajectorySet:
    """Read an ETH/UCY ``frame ped_id x y`` file; errors name the file and line."""
    p = Path(path)
    if not frame_period > 0:
        raise ValueError(f"frame_period must be > 0 s, got {frame_period}")
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DataFormatError(f"{p}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DataFormatError(f"{p}: cannot read: {exc}") from None
    rows: list[tuple[float, int, float, float]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        fields = line.split()
        if not fields or fields[0].startswith("#"):
            continue
        if len(fields) < 4:
            raise DataFormatError(f"{p}:{lineno}: expected 4 columns 'frame ped_id x y', got {len(fields)}")
        try:
            frame, pid, x, y = float(fields[0]), float(fields[1]), float(fields[2]), float(fields[3])
        except ValueError:
            raise DataFormatError(f"{p}:{lineno}: expected numbers in 'frame ped_id x y', got {line[:80]!r}") from None
        if not all(np.isfinite([frame, pid, x, y])) or not pid.is_integer():
            raise DataFormatError(f"{p}:{lineno}: non-finite value or non-integer id in {line[:80]!r}")
        if abs(pid) > _MAX_ID or max(abs(frame), abs(x), abs(y)) > _MAX_VALUE:
            raise DataFormatError(
                f"{p}:{lineno}: a value is out of range (|id| > {_MAX_ID} or > {_MAX_VALUE:g}) in {line[:80]!r}"
            )
        rows.append((frame, int(pid), x, y))
    if not rows:
        raise DataFormatError(f"{p}: no trajectory rows")
    arr = np.array([(r[0], r[1], r[2], r[3]) for r in rows])
    tracks: dict[int, Track] = {}
    for pid in np.unique(arr[:, 1]).astype(int):
        sel = arr[arr[:, 1] == pid]
        sel = sel[np.argsort(sel[:, 0], kind="stable")]
        t = sel[:, 0] * frame_period
        keep = np.concatenate([[True], np.diff(t) > 0])  # a repeated frame keeps its first row
        tracks[int(pid)] = Track(int(pid), t[keep], sel[keep][:, 2:4].copy())
    return TrajectorySet(tracks, frame_period, str(p))


def read_groups(path: str | Path) -> list[tuple[int, ...]]:
    """Read a group file: one group per line, the member ids separated by spaces."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DataFormatError(f"{p}: no such file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise DataFormatError(f"{p}: cannot read: {exc}") from None
    groups = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        fields = line.split()
        if not fields or fields[0].startswith("#"):
            continue
        try:
            ids = tuple(int(float(f)) for f in fields)
        except (ValueError, OverflowError):  # not numbers, NaN or infinite
            raise DataFormatError(f"{p}:{lineno}: expected person ids, got {line[:80]!r}") from None
        if any(abs(i) > _MAX_ID for i in ids):
            raise DataFormatError(f"{p}:{lineno}: a person id is out of range (|id| > {_MAX_ID}) in {line[:80]!r}")
        groups.append(ids)
    return groups


__all__ = ["DataFormatError", "Track", "TrajectorySet", "read_groups", "read_trajectories"]
