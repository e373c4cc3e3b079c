"""Driving logs as the learning code reads them: per control step arrays from a recording (the
project's MCAP format, :mod:`wheelchair_assist.recording`, written by the simulator, the interactive
window or the ROS node) or from a simulated trial's trace.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from ..assistant import Flag
from ..geometry import BoolArray, FloatArray
from ..recording import STATE_FIELDS, RecordingError, bag_dir, read_recording

#: The per-step columns of a :class:`DriveLog` (SI units: m, rad, s, m/s, rad/s).
LOG_FIELDS = ("t", "x", "y", "theta", "v", "omega", "v_op", "omega_op", "v_r", "omega_r", "alpha_omega", "d_A")


@dataclass(frozen=True, eq=False)
class DriveLog:
    """One recorded drive. ``columns`` maps each of :data:`LOG_FIELDS` to a ``(K,)`` array; ``v`` and
    ``omega`` are the velocity made good (measured), ``v_op``/``omega_op`` the user's command, ``v_r`` /
    ``omega_r`` the assistance's, ``d_A`` the distance to danger. ``at_rest (K,)`` is the stick at rest
    (or a stop by a safety rule). ``segments (M, 4)`` are the map walls the recording knew,
    ``points (N, 2)`` obstacle points it saw (world frame, subsampled). ``d_Amin``/``d_Amax`` are the
    interval in effect when it was recorded."""

    source: str
    columns: dict[str, FloatArray]
    at_rest: BoolArray
    segments: FloatArray = field(default_factory=lambda: np.zeros((0, 4)))
    points: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    d_Amin: float = 0.5
    d_Amax: float = 3.0
    meta: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, name: str) -> FloatArray:
        return self.columns[name]

    def __len__(self) -> int:
        return int(self.columns["t"].size)

    @property
    def xy(self) -> FloatArray:
        """``(K, 2)`` positions (m)."""
        return np.stack([self.columns["x"], self.columns["y"]], axis=1)

    @property
    def distance(self) -> float:
        """Path length (m)."""
        xy = self.xy
        return float(np.hypot(*np.diff(xy, axis=0).T).sum()) if len(self) > 1 else 0.0


class Columns(Protocol):
    """Per-step arrays by name: a simulated trial's :class:`~wheelchair_assist.sim.Trace`, or a dict."""

    def __getitem__(self, name: str, /) -> FloatArray: ...


def log_from_trace(trace: Columns, source: str = "trace", d_Amin: float = 0.5, d_Amax: float = 3.0) -> DriveLog:
    """A :class:`DriveLog` from a simulated trial's trace (or any :class:`Columns` holding
    :data:`LOG_FIELDS`), with the interval it ran with; no recording needed."""
    cols = {name: np.asarray(trace[name], dtype=float).copy() for name in LOG_FIELDS}
    at_rest = (np.abs(cols["v_op"]) < 1e-9) & (np.abs(cols["omega_op"]) < 1e-9)
    return DriveLog(source, cols, at_rest, d_Amin=d_Amin, d_Amax=d_Amax)


def _rows(msg: Any, width: int) -> FloatArray:
    data = np.asarray(msg.data, dtype=float)
    return data.reshape(-1, width) if data.size and data.size % width == 0 else np.zeros((0, width))


def read_log(path: str | Path, *, point_stride: int = 10, max_points: int = 200_000) -> DriveLog:
    """Read one recording into a :class:`DriveLog`. Every ``point_stride``-th obstacle message is kept
    (at most ``max_points`` points). Errors are :class:`~wheelchair_assist.recording.RecordingError`
    naming the file."""
    rec = read_recording(path)
    state = rec.state
    if state.shape[0] == 0:
        raise RecordingError(f"{rec.path}: no /assistance/state messages: not a wheelchair-assist recording")
    col = {name: state[:, STATE_FIELDS.index(name)] for name in STATE_FIELDS}
    v = np.where(np.isfinite(col["v_meas"]), col["v_meas"], col["v"])
    omega = np.where(np.isfinite(col["omega_meas"]), col["omega_meas"], col["omega"])
    cols = {
        "t": col["t"],
        "x": col["x"],
        "y": col["y"],
        "theta": col["theta"],
        "v": v,
        "omega": omega,
        "v_op": col["v_op"],
        "omega_op": col["omega_op"],
        "v_r": col["v_r"],
        "omega_r": col["omega_r"],
        "alpha_omega": col["alpha_omega"],
        "d_A": col["d_A"],
    }
    rest_bit = 1 << list(Flag).index(Flag.JOYSTICK_AT_REST)
    at_rest = ((col["flags"].astype(np.int64) & rest_bit) != 0) | (col["stop"] > 0)
    ok = np.isfinite(cols["x"]) & np.isfinite(cols["y"]) & np.isfinite(cols["t"])
    cols = {k: np.asarray(a[ok], dtype=float) for k, a in cols.items()}
    maps = rec.messages.get("/assistance/map", [])
    segments = _rows(maps[-1][1], 4) if maps else np.zeros((0, 4))
    obstacles = rec.messages.get("/assistance/obstacles", [])
    chunks = [_rows(m, 2) for _, m in obstacles[:: max(1, point_stride)]]
    points = np.concatenate(chunks, axis=0) if chunks else np.zeros((0, 2))
    points = points[np.isfinite(points).all(axis=1)][:max_points]
    sharing = rec.meta.get("config", {}).get("sharing", {}) if isinstance(rec.meta.get("config"), dict) else {}
    d_Amin = float(sharing.get("d_Amin", 0.5))
    d_Amax = float(sharing.get("d_Amax", 3.0))
    return DriveLog(str(rec.path), cols, at_rest[ok], segments, points, d_Amin, d_Amax, dict(rec.meta))


def expand_log_paths(paths: Iterable[str | Path]) -> list[Path]:
    """Recording paths: each argument is a recording (a bag directory or its ``.mcap``), or a folder of
    recordings (searched one level down, in name order)."""
    out: list[Path] = []
    for raw in paths:
        p = Path(raw)
        d = bag_dir(p)
        if (d / "metadata.yaml").is_file():
            out.append(d)
        elif p.is_dir():
            found = sorted(c for c in p.iterdir() if (c / "metadata.yaml").is_file())
            if not found:
                raise RecordingError(f"{p}: neither a recording nor a folder of recordings")
            out.extend(found)
        else:
            raise RecordingError(f"{p}: no such recording")
    return out


def read_logs(paths: Sequence[str | Path]) -> list[DriveLog]:
    """Read every recording named by ``paths`` (see :func:`expand_log_paths`)."""
    return [read_log(p) for p in expand_log_paths(paths)]


__all__ = ["LOG_FIELDS", "Columns", "DriveLog", "expand_log_paths", "log_from_trace", "read_log", "read_logs"]
