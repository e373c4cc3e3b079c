"""Simulated user impairments (DESIGN 9) as composable joystick filters.

A filter maps the command the person intends, ``(v_int, omega_int)`` (m/s, rad/s), to what reaches the
joystick, ``(v_op, omega_op)``, and reports the extra effort the person spends fighting it in that
step. Filters are stateful (lag, tremor) but own no global state: :meth:`reset` gives each one the
trial's ``numpy.random.Generator``.

Exertion (paper VI-A) is the sum of the efforts over control steps: for the right weak signal,
``|omega_int - omega_th|`` whenever ``omega_int < omega_th``. It grows with the control rate.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np


@dataclass(frozen=True, slots=True)
class FilterOutput:
    v: float
    omega: float
    effort: float = 0.0


@runtime_checkable
class JoystickFilter(Protocol):
    """What a user impairment is: reset per trial, then one call per control step of ``dt`` s."""

    name: str

    def reset(self, rng: np.random.Generator) -> None: ...

    def apply(self, v: float, omega: float, dt: float) -> FilterOutput: ...


class NoImpairment:
    name = "none"

    def reset(self, rng: np.random.Generator) -> None:
        return None

    def apply(self, v: float, omega: float, dt: float) -> FilterOutput:
        return FilterOutput(v, omega)


@dataclass
class RightWeakSignal:
    """Weak right turns (paper footnote 1): ``omega_op = max(omega_int, omega_th)``, ``omega_th < 0``.

    ``omega_th = -0.1`` rad/s in the paper's simulation, -0.7 in its experiment.
    """

    omega_th: float = -0.1
    name: str = "right-weak"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.omega_th) and self.omega_th <= 0.0):
            raise ValueError(f"right weak signal: omega_th must be <= 0 rad/s, got {self.omega_th}")

    def reset(self, rng: np.random.Generator) -> None:
        return None

    def apply(self, v: float, omega: float, dt: float) -> FilterOutput:
        if omega < self.omega_th:
            return FilterOutput(v, self.omega_th, abs(omega - self.omega_th))
        return FilterOutput(v, omega)


@dataclass
class LeftWeakSignal:
    """Weak left turns, the mirror of :class:`RightWeakSignal`: ``omega_op = min(omega_int, omega_th)``."""

    omega_th: float = 0.1
    name: str = "left-weak"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.omega_th) and self.omega_th >= 0.0):
            raise ValueError(f"left weak signal: omega_th must be >= 0 rad/s, got {self.omega_th}")

    def reset(self, rng: np.random.Generator) -> None:
        return None

    def apply(self, v: float, omega: float, dt: float) -> FilterOutput:
        if omega > self.omega_th:
            return FilterOutput(v, self.omega_th, abs(omega - self.omega_th))
        return FilterOutput(v, omega)


@dataclass
class Tremor:
    """Band-limited tremor added to the command: a sum of ``n_components`` sinusoids with frequencies
    drawn in ``[f_low, f_high]`` Hz and random phases, scaled to RMS ``amp_v`` (m/s) and ``amp_omega``
    (rad/s). Pathological tremor is 3-12 Hz; the default band 4-6 Hz is essential tremor."""

    amp_v: float = 0.08
    amp_omega: float = 0.25
    f_low: float = 4.0
    f_high: float = 6.0
    n_components: int = 6
    name: str = "tremor"
    _freqs: np.ndarray = field(default_factory=lambda: np.zeros((2, 0)), repr=False)
    _phases: np.ndarray = field(default_factory=lambda: np.zeros((2, 0)), repr=False)
    _t: float = 0.0

    def __post_init__(self) -> None:
        if not (0.0 < self.f_low <= self.f_high) or self.amp_v < 0 or self.amp_omega < 0:
            raise ValueError("tremor: need 0 < f_low <= f_high and non-negative amplitudes")

    def reset(self, rng: np.random.Generator) -> None:
        self._freqs = rng.uniform(self.f_low, self.f_high, size=(2, self.n_components))
        self._phases = rng.uniform(0.0, 2.0 * np.pi, size=(2, self.n_components))
        self._t = 0.0

    def apply(self, v: float, omega: float, dt: float) -> FilterOutput:
        if self._freqs.shape[1] == 0:
            raise RuntimeError("Tremor.apply before reset(rng)")
        self._t += dt
        waves = np.sin(2.0 * np.pi * self._freqs * self._t + self._phases).sum(axis=1)
        norm = math.sqrt(2.0 / self.n_components)  # RMS of the sum becomes 1
        return FilterOutput(v + self.amp_v * norm * float(waves[0]), omega + self.amp_omega * norm * float(waves[1]))


@dataclass
class ReactionLag:
    """The command reaches the joystick ``delay`` s late (rest until then)."""

    delay: float = 0.3
    name: str = "lag"
    _buffer: deque[tuple[float, float]] = field(default_factory=deque, repr=False)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.delay) and self.delay >= 0.0):
            raise ValueError(f"reaction lag: delay must be >= 0 s, got {self.delay}")

    def reset(self, rng: np.random.Generator) -> None:
        self._buffer = deque()

    def apply(self, v: float, omega: float, dt: float) -> FilterOutput:
        self._buffer.append((v, omega))
        steps = round(self.delay / dt) if dt > 0 else 0
        if len(self._buffer) <= steps:
            return FilterOutput(0.0, 0.0)
        while len(self._buffer) > steps + 1:
            self._buffer.popleft()
        old_v, old_w = self._buffer[0]
        return FilterOutput(old_v, old_w)


@dataclass
class ReducedRange:
    """The person reaches only ``scale`` of the stick's range."""

    scale: float = 0.6
    name: str = "reduced-range"

    def __post_init__(self) -> None:
        if not 0.0 < self.scale <= 1.0:
            raise ValueError(f"reduced range: scale must be in (0, 1], got {self.scale}")

    def reset(self, rng: np.random.Generator) -> None:
        return None

    def apply(self, v: float, omega: float, dt: float) -> FilterOutput:
        return FilterOutput(v * self.scale, omega * self.scale)


@dataclass
class OverSteer:
    """Turns harder than meant, both ways: ``omega_op = gain * omega_int`` with ``gain > 1`` (the chair
    overshoots, the person corrects: weaving)."""

    gain: float = 1.8
    name: str = "oversteer"

    def __post_init__(self) -> None:
        if not self.gain > 1.0:
            raise ValueError(f"oversteer: gain must be > 1, got {self.gain}")

    def reset(self, rng: np.random.Generator) -> None:
        return None

    def apply(self, v: float, omega: float, dt: float) -> FilterOutput:
        return FilterOutput(v, omega * self.gain)


@dataclass
class UnderSteer:
    """Turns less than meant, both ways: ``omega_op = gain * omega_int`` with ``0 < gain < 1`` (wide
    turns that cut close to walls and people)."""

    gain: float = 0.5
    name: str = "understeer"

    def __post_init__(self) -> None:
        if not 0.0 < self.gain < 1.0:
            raise ValueError(f"understeer: gain must be in (0, 1), got {self.gain}")

    def reset(self, rng: np.random.Generator) -> None:
        return None

    def apply(self, v: float, omega: float, dt: float) -> FilterOutput:
        return FilterOutput(v, omega * self.gain)


@dataclass
class WhiteNoise:
    """Gaussian noise of ``sigma_v`` (m/s) and ``sigma_omega`` (rad/s) on every step."""

    sigma_v: float = 0.05
    sigma_omega: float = 0.1
    name: str = "noise"
    _rng: np.random.Generator | None = field(default=None, repr=False)

    def reset(self, rng: np.random.Generator) -> None:
        self._rng = rng

    def apply(self, v: float, omega: float, dt: float) -> FilterOutput:
        if self._rng is None:
            raise RuntimeError("WhiteNoise.apply before reset(rng)")
        n = self._rng.normal(size=2)
        return FilterOutput(v + self.sigma_v * float(n[0]), omega + self.sigma_omega * float(n[1]))


class Chain:
    """Filters applied in order; the efforts add up."""

    def __init__(self, filters: Sequence[JoystickFilter]) -> None:
        self.filters = list(filters)
        self.name = "+".join(f.name for f in self.filters) or "none"

    def reset(self, rng: np.random.Generator) -> None:
        for f in self.filters:
            f.reset(rng)

    def apply(self, v: float, omega: float, dt: float) -> FilterOutput:
        effort = 0.0
        for f in self.filters:
            out = f.apply(v, omega, dt)
            v, omega, effort = out.v, out.omega, effort + out.effort
        return FilterOutput(v, omega, effort)


IMPAIRMENTS: dict[str, type] = {
    "none": NoImpairment,
    "right-weak": RightWeakSignal,
    "left-weak": LeftWeakSignal,
    "tremor": Tremor,
    "lag": ReactionLag,
    "reduced-range": ReducedRange,
    "noise": WhiteNoise,
    "oversteer": OverSteer,
    "understeer": UnderSteer,
}


def make_impairment(spec: str, **params: float) -> JoystickFilter:
    """An impairment by name; ``"a+b"`` chains several (``params`` go to the first that accepts them)."""
    names = [s.strip() for s in spec.split("+") if s.strip()]
    if not names:
        raise ValueError("empty impairment name")
    filters: list[JoystickFilter] = []
    for name in names:
        if name not in IMPAIRMENTS:
            import difflib

            hint = difflib.get_close_matches(name, list(IMPAIRMENTS), n=1)
            extra = f" (did you mean {hint[0]!r}?)" if hint else ""
            raise ValueError(f"unknown impairment {name!r}{extra}; known: {', '.join(IMPAIRMENTS)}")
        cls = IMPAIRMENTS[name]
        accepted = {k: v for k, v in params.items() if k in getattr(cls, "__dataclass_fields__", {})}
        filters.append(cls(**accepted))
    return filters[0] if len(filters) == 1 else Chain(filters)


__all__ = [
    "IMPAIRMENTS",
    "Chain",
    "FilterOutput",
    "JoystickFilter",
    "LeftWeakSignal",
    "NoImpairment",
    "OverSteer",
    "ReactionLag",
    "ReducedRange",
    "RightWeakSignal",
    "Tremor",
    "UnderSteer",
    "WhiteNoise",
    "make_impairment",
]
