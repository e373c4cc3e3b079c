"""Kanayama tracking (DESIGN 7): convergence to straight and circular references from an offset."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wheelchair_assist.config import TrackingConfig
from wheelchair_assist.control import KanayamaTracker, kanayama, tracking_errors
from wheelchair_assist.geometry import TimedPath, integrate_arc, wrap_angle


def reference_path(v: float, w: float, duration: float, dt: float = 0.1) -> TimedPath:
    rows = []
    pose = np.zeros(3)
    for k in range(int(duration / dt) + 1):
        rows.append([k * dt, *pose, v, w])
        pose = integrate_arc(pose, v, w, dt)
    return TimedPath.from_rows(np.array(rows))


def test_errors_and_law_golden() -> None:
    e = tracking_errors(np.array([0.0, 0.0, math.pi / 2]), np.array([1.0, 0.0, math.pi / 2]))
    assert e == pytest.approx([0.0, -1.0, 0.0], abs=1e-12)
    v, w = kanayama(np.zeros(3), np.array([0.5, 0.2, 0.1]), 1.0, 0.3, 1.0, 4.0, 4.0)
    assert float(v) == pytest.approx(math.cos(0.1) + 0.5)
    assert float(w) == pytest.approx(0.3 + 1.0 * (4.0 * 0.2 + 4.0 * math.sin(0.1)))
    # On the reference the law returns the reference velocity.
    v0, w0 = kanayama(np.array([1, 2, 0.3]), np.array([1, 2, 0.3]), 0.7, -0.2, 1.0, 4.0, 4.0)
    assert (float(v0), float(w0)) == pytest.approx((0.7, -0.2))


@pytest.mark.parametrize(("v", "w"), [(0.6, 0.0), (0.5, 0.4)])
def test_converges_from_an_offset_start(v: float, w: float) -> None:
    path = reference_path(v, w, 30.0)
    tracker = KanayamaTracker(TrackingConfig(reference="time"))
    pose = np.array([-0.3, 0.4, 0.3])
    dt = 0.02
    errors = []
    for k in range(int(25.0 / dt)):
        t = k * dt
        cmd_v, cmd_w = tracker.command(pose, path, t)
        cmd_v = min(1.0, max(-0.3, cmd_v))
        cmd_w = min(1.0, max(-1.0, cmd_w))
        pose = integrate_arc(pose, cmd_v, cmd_w, dt)
        ref, _, _ = path.reference(t + dt)
        errors.append([math.hypot(*(ref[:2] - pose[:2])), abs(wrap_angle(ref[2] - pose[2]))])
    err = np.array(errors)
    assert err[0, 0] > 0.3
    assert err[-100:, 0].max() < 0.02
    assert err[-100:, 1].max() < 0.02
    # The position error shrinks over time (compare the first and last thirds).
    n = len(err) // 3
    assert err[-n:, 0].mean() < 0.1 * err[:n, 0].mean()


def test_progress_reference_follows_the_path_at_another_speed() -> None:
    """The user keeps the speed: the chair drives the path's shape at its own pace (here 1.3x faster, for
    6 s: within the 2 s the progress search looks ahead; the assistant re-plans every 0.2 s)."""
    path = reference_path(0.5, 0.4, 30.0)  # a circle of radius 1.25 m
    tracker = KanayamaTracker(TrackingConfig())
    pose = np.zeros(3)
    dt = 0.02
    radial = []
    for k in range(int(6.0 / dt)):
        _, cmd_w = tracker.command(pose, path, k * dt)
        pose = integrate_arc(pose, 0.65, max(-1.0, min(1.0, cmd_w)), dt)  # the chair's speed is not the plan's
        radial.append(abs(math.hypot(pose[0], pose[1] - 1.25) - 1.25))
    assert max(radial[100:]) < 0.1
    timed = KanayamaTracker(TrackingConfig(reference="time"))
    pose = np.zeros(3)
    radial_t = []
    for k in range(int(6.0 / dt)):
        _, cmd_w = timed.command(pose, path, k * dt)
        pose = integrate_arc(pose, 0.65, max(-1.0, min(1.0, cmd_w)), dt)
        radial_t.append(abs(math.hypot(pose[0], pose[1] - 1.25) - 1.25))
    assert max(radial_t[100:]) > 2 * max(radial[100:])  # the clock-time reference lags and cuts the circle
