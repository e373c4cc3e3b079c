"""Counters for the node's diagnostics: message rates, ages, rejections, loop timings (no rclpy here).

Each object is written by one thread only (inputs and control: the executor's; the planner's own
statistics: the planner thread) and read by the diagnostics timer; values are plain numbers replaced
whole, so a reader sees each value either before or after an update.
"""

from __future__ import annotations

import math
from collections import Counter, deque
from dataclasses import dataclass, field

import numpy as np


class RateMeter:
    """Events per second over the last ``window`` seconds (of the node's clock)."""

    def __init__(self, window: float = 2.0, maxlen: int = 4096) -> None:
        self.window = window
        self._times: deque[float] = deque(maxlen=maxlen)
        self.count = 0
        self.last = -math.inf

    def tick(self, t: float) -> None:
        self._times.append(t)
        self.count += 1
        self.last = t

    def rate(self, now: float) -> float:
        """Hz over the window ending at ``now``."""
        times = list(self._times)
        recent = [x for x in times if now - self.window < x <= now]
        if len(recent) < 2:
            return 0.0
        span = max(recent[-1] - recent[0], 1e-9)
        return (len(recent) - 1) / span

    def age(self, now: float) -> float:
        """Seconds since the last event (inf before the first)."""
        return now - self.last


#: How far ahead of the node's clock (s) a header stamp may be (clocks of two machines differ a little).
FUTURE_TOLERANCE_S = 1.0


@dataclass
class InputStats:
    """One input topic: arrivals, rejections by kind, out-of-order stamps."""

    meter: RateMeter = field(default_factory=RateMeter)
    rejected: Counter[str] = field(default_factory=Counter)
    last_stamp: float = 0.0
    last_error: str = ""

    def reject(self, kind: str, reason: str) -> None:
        self.rejected[kind] += 1
        self.last_error = reason

    def stamp_problem(self, stamp: float, now: float) -> str | None:
        """What is wrong with a header ``stamp`` (s) at the node's time ``now``: ``"future_stamp"`` when
        it is more than :data:`FUTURE_TOLERANCE_S` ahead of the clock (it is rejected and does not move
        the order check: one such message would otherwise make every later one "out of order" until
        the clock caught up), ``"out_of_order"`` when older than the last accepted one, else None (and
        the stamp is the last accepted). An unset stamp (0) is accepted without the checks."""
        if stamp == 0.0:
            return None
        if math.isfinite(now) and stamp > now + FUTURE_TOLERANCE_S:
            return "future_stamp"
        return None if self.in_order(stamp) else "out_of_order"

    def in_order(self, stamp: float) -> bool:
        """Whether a header ``stamp`` (s) is not older than the last accepted one; an unset stamp (0)
        is accepted without the check. Updates the last stamp when accepted."""
        if stamp == 0.0:
            return True
        if self.last_stamp != 0.0 and stamp < self.last_stamp:
            return False
        self.last_stamp = stamp
        return True


class DurationStats:
    """Durations (s) of the last ``maxlen`` runs of a loop: percentiles for the diagnostics."""

    def __init__(self, maxlen: int = 512) -> None:
        self._d: deque[float] = deque(maxlen=maxlen)
        self.count = 0

    def add(self, seconds: float) -> None:
        self._d.append(seconds)
        self.count += 1

    def percentile_ms(self, q: float) -> float:
        values = list(self._d)
        return float(np.percentile(values, q) * 1e3) if values else math.nan

    def max_ms(self) -> float:
        values = list(self._d)
        return max(values) * 1e3 if values else math.nan


@dataclass(frozen=True)
class PlannerReport:
    """The planner loop's latest cycle, replaced whole by the planner thread."""

    cycles: int = 0
    status: str = "not run"
    flags: tuple[str, ...] = ()
    last_ms: float = math.nan
    tree_size: int = 0
    failures: int = 0
    overruns: int = 0
    last_error: str = ""
    people: int = 0
    groups: int = 0


__all__ = ["DurationStats", "InputStats", "PlannerReport", "RateMeter"]
