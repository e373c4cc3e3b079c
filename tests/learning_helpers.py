"""Synthetic driving logs for the learning tests: straight drives between places, with stops."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from wheelchair_assist.learning import LOG_FIELDS, DriveLog


def drive(
    waypoints: Sequence[tuple[float, float]],
    *,
    speed: float = 0.6,
    dt: float = 0.05,
    dwell_s: float = 0.0,
    pauses: Sequence[tuple[int, float]] = (),
    source: str = "synthetic",
    rng: np.random.Generator | None = None,
    jitter: float = 0.0,
    blocked_s: float = 0.0,
) -> DriveLog:
    """A log that drives through ``waypoints`` at ``speed`` (m/s), stands still ``dwell_s`` s at the end,
    and for each ``(k, seconds)`` in ``pauses`` stops that long at waypoint ``k``. ``jitter`` (m) moves the
    end point (as real parking does). ``blocked_s`` ends the log with the chair held still that long
    while the user pushes the stick (blocked by an obstacle)."""
    pts = [np.asarray(p, dtype=float) for p in waypoints]
    if rng is not None and jitter > 0:
        pts[-1] = pts[-1] + rng.normal(0.0, jitter, 2)
    pause_at = dict(pauses)
    rows: list[list[float]] = []
    t = 0.0

    def still(x: float, y: float, th: float, seconds: float) -> None:
        nonlocal t
        for _ in range(round(seconds / dt)):
            rows.append([t, x, y, th, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0])
            t += dt

    for k in range(len(pts) - 1):
        a, b = pts[k], pts[k + 1]
        length = float(np.hypot(*(b - a)))
        th = math.atan2(b[1] - a[1], b[0] - a[0])
        n = max(1, math.ceil(length / (speed * dt)))
        for i in range(n):
            p = a + (b - a) * (i / n)
            rows.append([t, p[0], p[1], th, speed, 0.0, speed, 0.0, speed, 0.0, 0.2, 2.0])
            t += dt
        if k + 1 in pause_at and k + 1 < len(pts) - 1:
            still(float(b[0]), float(b[1]), th, pause_at[k + 1])
    end = pts[-1]
    last_th = rows[-1][3] if rows else 0.0
    rows.append([t, end[0], end[1], last_th, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0])
    t += dt
    if dwell_s > 0:
        still(float(end[0]), float(end[1]), last_th, dwell_s)
    for _ in range(round(blocked_s / dt)):
        rows.append([t, end[0], end[1], last_th, 0.0, 0.0, speed, -0.2, 0.0, 0.0, 1.0, 0.0])
        t += dt
    arr = np.asarray(rows, dtype=float)
    cols = {name: arr[:, i].copy() for i, name in enumerate(LOG_FIELDS)}
    at_rest = (cols["v_op"] == 0.0) & (cols["omega_op"] == 0.0)
    return DriveLog(source, cols, at_rest)
