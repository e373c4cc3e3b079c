"""Laser log files: CARMEN logs (``FLASER``/``RLASER``/``ROBOTLASER1`` lines) and Censi's csm JSON logs.

CARMEN ``FLASER n r_1..r_n x y theta odom_x odom_y odom_theta ipc_timestamp hostname logger_timestamp``:
``n`` ranges (m) over a field of view of ``fov_deg`` (180 by default) centred on the laser's +x,
beam ``i`` at ``-fov/2 + i * fov/n`` (rad); ``x y theta`` is the laser's pose (in the Radish
"corrected" logs, the SLAM-corrected pose) and ``odom_*`` its odometry. ``ROBOTLASER1`` lines carry
their own start angle, field of view and maximum range. A reading at or above ``no_return_range``
(the value the log writes for "no echo", 50 m in the ACES log) becomes ``inf``, so that validation
drops it. Files ending in ``.gz`` are read through gzip.

csm logs are a sequence of JSON objects, one per scan, with ``nrays``, ``theta`` (beam angles),
``readings``, ``valid``, ``odometry``, optional ``true_pose``/``estimate`` and ``timestamp``.
"""

from __future__ import annotations

import gzip
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..geometry import FloatArray
from .scans import RawScan
from .trajectories import DataFormatError


def _read_text(p: Path) -> str:
    try:
        if p.suffix == ".gz":
            with gzip.open(p, "rt", encoding="utf-8") as fh:
                return fh.read()
        return p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise DataFormatError(f"{p}: no such file") from None
    except (OSError, UnicodeDecodeError, EOFError) as exc:
        raise DataFormatError(f"{p}: cannot read: {exc}") from None


def _floats(fields: list[str], p: Path, lineno: int) -> FloatArray:
    try:
        return np.array([float(f) for f in fields])
    except ValueError:
        raise DataFormatError(f"{p}:{lineno}: expected numbers, got {' '.join(fields[:6])}...") from None


def _count(value: float, p: Path, lineno: int, what: str) -> int:
    """A count written as a number on a log line: a whole number >= 0."""
    if not (math.isfinite(value) and value >= 0 and float(value).is_integer()):
        raise DataFormatError(f"{p}:{lineno}: the {what} count must be a whole number >= 0, got {value!r}")
    return int(value)


def read_carmen(
    path: str | Path,
    *,
    fov_deg: float = 180.0,
    no_return_range: float = 50.0,
    range_min: float = 0.0,
    kinds: tuple[str, ...] = ("FLASER",),
) -> list[RawScan]:
    """The laser scans of a CARMEN log (``kinds``: ``FLASER``, ``RLASER``, ``ROBOTLASER1``), in file order.

    ``RawScan.pose`` is the pose written on the line and ``RawScan.odometry`` the odometry pose.
    Errors name the file and the line.
    """
    p = Path(path)
    if not (0.0 < fov_deg <= 360.0):
        raise ValueError(f"fov_deg must be in (0, 360], got {fov_deg}")
    if not no_return_range > 0.0:
        raise ValueError(f"no_return_range must be > 0 m, got {no_return_range}")
    text = _read_text(p)
    scans: list[RawScan] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        fields = line.split()
        if not fields or fields[0] not in kinds:
            continue
        kind = fields[0]
        if kind in ("FLASER", "RLASER"):
            try:
                n = int(fields[1])
            except (IndexError, ValueError):
                raise DataFormatError(f"{p}:{lineno}: {kind} without a reading count") from None
            nums = fields[2 : 2 + n + 7]
            if n < 1 or len(nums) < n + 7:
                raise DataFormatError(
                    f"{p}:{lineno}: {kind} says {n} readings but the line has {len(fields) - 2} values after it"
                )
            vals = _floats(nums, p, lineno)
            ranges, pose, odom, stamp = vals[:n], vals[n : n + 3], vals[n + 3 : n + 6], vals[n + 6]
            fov = math.radians(fov_deg)
            start, inc, rmax = -fov / 2.0, fov / n, no_return_range
        else:  # ROBOTLASER1
            head = _floats(fields[2:9], p, lineno)
            if head.size < 7 or not np.isfinite(head).all():
                raise DataFormatError(f"{p}:{lineno}: ROBOTLASER1 needs 7 finite header values after its laser type")
            start, fov, inc, rmax = float(head[0]), float(head[1]), float(head[2]), float(head[3])
            n = _count(head[6], p, lineno, "reading")
            rest = fields[9:]
            if n < 1 or len(rest) < n + 1:
                raise DataFormatError(f"{p}:{lineno}: ROBOTLASER1 says {n} readings but the line is shorter")
            ranges = _floats(rest[:n], p, lineno)
            n_rem = _count(_floats(rest[n : n + 1], p, lineno)[0], p, lineno, "remission")
            tail = _floats(rest[n + 1 + n_rem : n + 1 + n_rem + 12], p, lineno)
            if tail.size < 12:
                raise DataFormatError(f"{p}:{lineno}: ROBOTLASER1 line ends before its poses and timestamp")
            pose, odom, stamp = tail[0:3], tail[3:6], float(tail[11])
            rmax = min(rmax, no_return_range)
        r = ranges.astype(float).copy()
        r[r >= rmax] = np.inf
        scans.append(
            RawScan(
                ranges=r,
                angle_min=float(start),
                angle_increment=float(inc),
                range_min=float(range_min),
                range_max=float(np.nextafter(rmax, 0.0)),
                stamp=float(stamp),
                frame_id=kind,
                pose=pose.copy(),
                odometry=odom.copy(),
            )
        )
    if not scans:
        raise DataFormatError(f"{p}: no {'/'.join(kinds)} lines")
    return scans


def _json_objects(text: str, p: Path) -> list[dict[str, Any]]:
    dec = json.JSONDecoder()
    out: list[dict[str, Any]] = []
    i, n = 0, len(text)
    while True:
        while i < n and text[i].isspace():
            i += 1
        if i >= n:
            return out
        try:
            obj, i = dec.raw_decode(text, i)
        except json.JSONDecodeError as exc:
            line = text.count("\n", 0, exc.pos) + 1
            raise DataFormatError(f"{p}:{line}: not valid JSON: {exc.msg}") from None
        except RecursionError:
            raise DataFormatError(f"{p}: scan {len(out)}: JSON nested too deeply") from None
        if not isinstance(obj, dict):
            raise DataFormatError(f"{p}: scan {len(out)} is not a JSON object")
        out.append(obj)


def _pose_or_nan(obj: dict[str, Any], key: str) -> FloatArray:
    v = obj.get(key)
    if not isinstance(v, list) or len(v) != 3:
        return np.full(3, np.nan)
    return np.array([np.nan if x is None else float(x) for x in v], dtype=float)


def read_csm_log(path: str | Path) -> list[RawScan]:
    """The scans of a csm JSON log; invalid beams (``valid`` 0, or a null reading) become NaN."""
    p = Path(path)
    objs = _json_objects(_read_text(p), p)
    if not objs:
        raise DataFormatError(f"{p}: no scans")
    scans = []
    for k, o in enumerate(objs):
        try:
            scans.append(_csm_scan(o, k))
        except (KeyError, TypeError, ValueError, OverflowError, IndexError) as exc:
            # Wrong types or shapes anywhere in the object: one error naming the scan.
            raise DataFormatError(f"{p}: scan {k}: {_csm_problem(exc)}") from None
    return scans


def _csm_problem(exc: Exception) -> str:
    if isinstance(exc, _CsmError):
        return str(exc)
    if isinstance(exc, KeyError):
        return f"missing key {exc}"
    return f"a field has the wrong type or shape ({type(exc).__name__}: {str(exc)[:120]})"


class _CsmError(ValueError):
    """A csm scan object is inconsistent (the message says how)."""


def _csm_scan(o: dict[str, Any], k: int) -> RawScan:
    nrays = int(o["nrays"])
    theta = np.array(o["theta"], dtype=float).reshape(-1)
    readings = np.array([np.nan if r is None else float(r) for r in o["readings"]]).reshape(-1)
    if nrays < 1 or theta.size != nrays or readings.size != nrays:
        raise _CsmError(f"nrays is {nrays} but theta has {theta.size} and readings {readings.size} values")
    valid = np.array(o.get("valid", [1] * nrays), dtype=float).reshape(-1)
    if valid.size == nrays:
        readings[valid == 0] = np.nan
    ts = o.get("timestamp", [k, 0])
    stamp = float(ts[0]) + float(ts[1]) * 1e-6 if isinstance(ts, list) and len(ts) == 2 else float(k)
    inc = float(np.median(np.diff(theta))) if nrays > 1 else 0.0
    return RawScan(
        ranges=readings,
        angle_min=float(theta[0]),
        angle_increment=inc,
        range_min=float(o.get("min_reading", 0.0) or 0.0),
        range_max=float(o.get("max_reading", np.inf) or np.inf),
        stamp=stamp,
        frame_id="csm",
        angles=theta,
        pose=_pose_or_nan(o, "true_pose"),
        odometry=_pose_or_nan(o, "odometry"),
    )


__all__ = ["read_carmen", "read_csm_log"]
