"""The ROS 2 node under attack (issue 8), on a real middleware on loopback: malformed messages of every
input type, bursts at 10x the normal rates, publishers that stop and come back, stamps from the future.
The node keeps its loop rate and the safety rules of DESIGN 11 throughout."""

from __future__ import annotations

import math
import os
import threading
import time
import zlib
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np
import pytest

from ros_support import SchedulingProbe, require_ros, rigs, scan_ranges

require_ros()

pytestmark = pytest.mark.ros
#: A DDS domain of this module's own, in 100-130.
DOMAIN = 100 + (zlib.crc32(__name__.encode()) + os.getpid()) % 31


@pytest.fixture
def rig() -> Iterator[Any]:
    with rigs(DOMAIN) as make:
        yield make


def _columns(r: Any, rows: list[np.ndarray]) -> dict[str, np.ndarray]:
    return {name: r.state_column(name, rows) for name in ("t", "v", "omega", "stop")}


def _check_limits(r: Any, rows: list[np.ndarray]) -> None:
    """Every recorded step: a finite command within the velocity and acceleration limits."""
    c = _columns(r, rows)
    chair = r.assist.config.chair
    assert np.isfinite(c["v"]).all() and np.isfinite(c["omega"]).all()
    assert (c["v"] <= chair.v_max + 1e-9).all() and (c["v"] >= chair.v_min - 1e-9).all()
    assert (np.abs(c["omega"]) <= chair.omega_max + 1e-9).all()
    dt = np.diff(c["t"])
    ok = dt > 1e-6
    acc = np.diff(c["v"])[ok] / dt[ok]
    assert acc.max(initial=0.0) <= chair.a_max * (1 + 1e-6) and acc.min(initial=0.0) >= -chair.a_brake * (1 + 1e-6)
    alpha = np.abs(np.diff(c["omega"])[ok] / dt[ok])
    assert alpha.max(initial=0.0) <= max(chair.alpha_max, chair.alpha_brake) * (1 + 1e-6)


class Flood:
    """A thread of its own publishing ``make()`` at ``rate_hz`` through the rig's test node."""

    def __init__(self, publisher: Any, make: Callable[[], Any], rate_hz: float) -> None:
        self.publisher, self.make, self.period = publisher, make, 1.0 / rate_hz
        self.sent = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        next_t = time.monotonic()
        while not self._stop.is_set():
            self.publisher.publish(self.make())
            self.sent += 1
            next_t += self.period
            time.sleep(max(0.0, next_t - time.monotonic()))

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)


def test_bursts_at_ten_times_the_rates_keep_the_loop_rate_and_the_limits(rig: Any) -> None:
    r = rig()
    r.axes = [0.0, 0.8]
    r.ranges = scan_ranges(wall_ahead=2.5)[0]
    assert r.wait_until(lambda: len(r.states) > 50, 6.0)
    Joy, _, Odometry, _ = r.msgs
    rate = r.assist.config.control_rate_hz

    def joy() -> Any:
        m = Joy()
        m.header.stamp = r.node.get_clock().now().to_msg()
        m.axes = [float(a) for a in r.axes]
        return m

    def odom() -> Any:
        m = Odometry()
        m.header.stamp = r.node.get_clock().now().to_msg()
        m.pose.pose.orientation.w = 1.0
        return m

    n0, steps0 = len(r.states), sum(r.assist.control_stats.steps.values())
    t0 = time.monotonic()
    probe = SchedulingProbe(1.0 / rate)
    floods = [Flood(r.joy_pub, joy, 500.0), Flood(r.odom_pub, odom, 500.0), Flood(r.scan_pub, r.scan_message, 100.0)]
    r.wait(2.0)
    r.axes = [0.0, 0.0]  # released during the burst: the command must come down to exactly zero
    r.wait(1.5)
    for f in floods:
        f.stop()
    late = probe.stop()
    elapsed = time.monotonic() - t0
    rows = list(r.states[n0:])
    steps = sum(r.assist.control_stats.steps.values()) - steps0
    sent = sum(f.sent for f in floods)
    print(f"\nburst: {sent} messages in {elapsed:.1f} s ({sent / elapsed:.0f}/s), {steps} control steps "
          f"({steps / elapsed:.1f}/s, nominal {rate:g}); a bare periodic thread {late * 1e3:.1f} ms late")  # fmt: skip
    # The burst was a burst: joystick messages far beyond what the token bucket lets run a step (1.8x the
    # rate). Their senders get what a busy machine leaves them, so the bound is on that, not on 500/s.
    assert floods[0].sent / elapsed > 4.0 * rate
    # The loop rate: at most twice the nominal (joystick messages may run a step early), never starved.
    assert 0.8 * rate <= steps / elapsed <= 2.0 * rate + 2.0
    gaps = np.diff(r.state_column("t", rows))
    # Three periods, plus what the machine made a bare periodic thread wait meanwhile (0 when it is quiet).
    assert np.percentile(gaps, 99) <= 3.0 / rate + late
    _check_limits(r, rows)
    # Released: braked at the braking limit to exactly zero, and held there.
    assert r.wait_until(lambda: r.state_column("v")[-1] == 0.0 and r.state_column("omega")[-1] == 0.0, 2.0)
    assert r.stop_reasons[-1] == "joystick_at_rest"
    assert r.assist.control_stats.errors == 0


def _malformed(r: Any, rng: np.random.Generator) -> list[tuple[Any, Any]]:
    """Messages of every input type with wrong sizes, NaN, infinities, huge values, zero and
    non-unit quaternions, and stamps from the past or the future."""
    Joy, LaserScan, Odometry, _ = r.msgs
    nasty = [math.nan, math.inf, -math.inf, 3.0e38, -3.0e38, 1e-45, 0.0]

    def value() -> float:
        return float(rng.choice(nasty)) if rng.random() < 0.6 else float(rng.uniform(-5, 5))

    def stamp(m: Any) -> None:
        now = r.node.get_clock().now().nanoseconds * 1e-9
        t = float(rng.choice([now, now - 30.0, now + 3600.0, 1.0, now]))
        m.header.stamp.sec, m.header.stamp.nanosec = int(t), int((t % 1.0) * 1e9)

    j = Joy()
    stamp(j)
    j.axes = [value() for _ in range(int(rng.integers(0, 6)))]
    j.buttons = [int(b) for b in rng.integers(-5, 5, int(rng.integers(0, 6)))]
    s = LaserScan()
    stamp(s)
    n = int(rng.choice([0, 1, 100, 683, 20000]))
    s.ranges = [value() for _ in range(min(n, 50))] + [float(v) for v in rng.uniform(-1, 30, max(0, n - 50))]
    s.angle_min, s.angle_increment = value(), value()
    s.angle_max = value() if rng.random() < 0.5 else s.angle_min + s.angle_increment * max(0, n - 1)
    s.range_min, s.range_max = value(), value()
    o = Odometry()
    stamp(o)
    p, q = o.pose.pose.position, o.pose.pose.orientation
    p.x, p.y, p.z = value(), value(), value()
    q.x, q.y, q.z, q.w = value(), value(), value(), value()
    o.twist.twist.linear.x, o.twist.twist.angular.z = value(), value()
    return [(r.joy_pub, j), (r.scan_pub, s), (r.odom_pub, o)]


def test_malformed_messages_never_break_the_loop_or_the_limits(rig: Any) -> None:
    r = rig()
    r.axes = [0.0, 0.7]
    # A wall in sight, as indoors: after garbage scans full of near returns, an empty scan would be a
    # blind laser (it stops the chair until the stick is let go).
    r.ranges = scan_ranges(wall_ahead=4.5)[0]
    assert r.wait_until(lambda: len(r.states) > 50, 6.0)
    rng = np.random.default_rng(8)
    n0 = len(r.states)
    t0 = time.monotonic()
    sent = 0
    while time.monotonic() - t0 < 3.0:
        for pub, msg in _malformed(r, rng):
            pub.publish(msg)
            sent += 1
        time.sleep(0.01)
    elapsed = time.monotonic() - t0
    r.wait(0.5)
    rows = list(r.states[n0:])
    rejected = sum(sum(st.rejected.values()) for st in (r.assist.joy_stats, r.assist.scan_stats, r.assist.odom_stats))
    print(f"\nmalformed: {sent} messages, {rejected} rejected, {len(rows)} control steps in {elapsed:.1f} s")
    assert rejected >= sent // 3
    assert r.assist.joy_stats.rejected["future_stamp"] > 0 and r.assist.scan_stats.rejected["out_of_order"] > 0
    assert len(rows) / (elapsed + 0.5) >= 0.8 * r.assist.config.control_rate_hz
    _check_limits(r, rows)
    assert r.assist.control_stats.errors == 0
    # The valid stream goes on: the chair drives again once the garbage stops.
    n1 = len(r.states)
    assert r.wait_until(lambda: len(r.states) > n1 + 50 and r.state_column("v")[-1] > 0.3, 6.0)
    assert r.stop_reasons[-1] == "none"


def test_one_stamp_from_the_future_does_not_silence_a_topic(rig: Any) -> None:
    # A message stamped an hour ahead used to make every later message "out of order" for that hour:
    # the joystick went stale and the chair stayed stopped.
    r = rig()
    r.axes = [0.0, 0.8]
    assert r.wait_until(lambda: len(r.states) > 0 and r.state_column("v")[-1] > 0.4, 6.0)
    Joy, _, _, _ = r.msgs
    ahead = Joy()
    ahead.header.stamp.sec = int(r.node.get_clock().now().nanoseconds * 1e-9) + 3600
    ahead.axes = [0.0, 0.0]
    r.joy_pub.publish(ahead)
    assert r.wait_until(lambda: r.assist.joy_stats.rejected["future_stamp"] == 1, 2.0)
    r.wait(1.0)  # longer than the joystick timeout
    assert r.assist.joy_stats.rejected["out_of_order"] == 0
    assert r.state_column("v")[-1] > 0.4 and r.stop_reasons[-1] == "none"


def test_every_publisher_stopping_stops_the_chair_within_its_braking_distance(rig: Any) -> None:
    r = rig()
    r.axes = [0.0, 1.0]
    assert r.wait_until(lambda: len(r.states) > 0 and r.state_column("v")[-1] > 0.8, 6.0)
    cut = len(r.states)
    r.joy_on = r.scan_on = r.odom_on = False
    assert r.wait_until(lambda: len(r.states) > cut and r.state_column("v")[-1] == 0.0, 4.0)
    rows = list(r.states[cut - 1 :])
    c = _columns(r, rows)
    chair, safety = r.assist.config.chair, r.assist.config.safety
    period = 1.0 / r.assist.config.control_rate_hz
    timeouts = {
        "joystick_stamp": safety.joystick_timeout,
        "scan_stamp": safety.scan_timeout,
        "pose_stamp": safety.pose_timeout,
    }
    first = int(np.argmax(c["stop"] > 0))  # the first step with a stop reason
    # The inputs the core had at its last step without one, and when the first of them went stale.
    stamps = {k: r.state_column(k, rows)[first - 1] for k in timeouts}
    last_input = max(stamps.values())
    deadline = min(stamps[k] + timeouts[k] for k in timeouts)
    # Noticed at the first control step past the deadline (whatever the machine's load: the step before
    # it ran in time, the step itself is the timer's next) ...
    assert c["t"][first - 1] <= deadline + 1e-6 < c["t"][first]
    # ... which a loaded machine can delay (0.17 s with both cores busy beside this test), never for long.
    assert c["t"][first] - deadline <= 1.0
    # ... then braked within the braking distance of the speed it had.
    v_d = c["v"][first - 1]
    moved = float(np.sum(c["v"][first + 1 :] * np.diff(c["t"][first:])))
    bound = v_d**2 / (2 * chair.a_brake) + v_d * (period + 0.05)
    print(
        f"\nall publishers stopped: noticed {c['t'][first] - last_input:.3f} s after the last input, at {v_d:.2f} m/s; "
        f"{moved:.3f} m to a stop (bound {bound:.3f} m)"
    )
    assert moved <= bound
    _check_limits(r, rows)
    r.joy_on = r.scan_on = r.odom_on = True
    t_back = time.monotonic()
    assert r.wait_until(lambda: r.stop_reasons[-1] == "none" and r.state_column("v")[-1] > 0.1, 4.0)
    assert time.monotonic() - t_back < 1.5
