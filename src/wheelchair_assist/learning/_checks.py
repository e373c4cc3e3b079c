"""Value checks for the learning code's frozen dataclasses (errors name the key)."""

from __future__ import annotations

import math

from ..config import ConfigError


def finite(obj: object, name: str) -> float:
    value = getattr(obj, name)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ConfigError(f"{name} must be a finite number, got {value!r}", name)
    return float(value)


def positive(obj: object, *names: str) -> None:
    for name in names:
        if finite(obj, name) <= 0.0:
            raise ConfigError(f"{name} must be > 0, got {getattr(obj, name)!r}", name)


def non_negative(obj: object, *names: str) -> None:
    for name in names:
        if finite(obj, name) < 0.0:
            raise ConfigError(f"{name} must be >= 0, got {getattr(obj, name)!r}", name)


def whole(obj: object, name: str, low: int = 1) -> None:
    value = getattr(obj, name)
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ConfigError(f"{name} must be a whole number >= {low}, got {value!r}", name)


def fraction(obj: object, name: str) -> None:
    v = finite(obj, name)
    if not 0.0 <= v <= 1.0:
        raise ConfigError(f"{name} must be in [0, 1], got {v!r}", name)
