"""Wheel odometry that drifts: the seeded model that turns true poses into odometry, shared by ``eval
localization`` (a log's corrected poses) and ``ros-sim --odom-drift`` (the simulated chair's motion)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..geometry import FloatArray, between, compose


@dataclass(frozen=True)
class OdometryDrift:
    """The drift model that turns true poses into odometry. For each step, the true motion ``(dx, dy,
    dtheta)`` in the previous pose's frame, of length ``d``, becomes ``dx (1 + scale_bias) + N(0,
    (trans_noise d)^2)`` (and ``dy`` alike) and ``dtheta + heading_bias d + N(0, (rot_noise |dtheta| +
    rot_noise_per_m d)^2)``: per-metre and per-radian noise (2% of the distance, 2% of the turn, 0.005
    rad per metre), a 1% scale bias and a heading bias of 0.005 rad per metre (one wheel a little larger
    than the other)."""

    trans_noise: float = 0.02
    rot_noise: float = 0.02
    rot_noise_per_m: float = 0.005
    scale_bias: float = 0.01
    heading_bias: float = 0.005

    def step(self, odom: FloatArray, before: FloatArray, after: FloatArray, rng: np.random.Generator) -> FloatArray:
        """The odometry pose ``(3,)`` after the chair moved from true pose ``before`` to ``after`` (both
        ``(3,)``), from odometry pose ``odom (3,)``: the step's motion with its noise and biases."""
        dx, dy, dth = between(before, after)
        d = math.hypot(dx, dy)
        odx = dx * (1.0 + self.scale_bias) + rng.normal(0.0, self.trans_noise * d)
        ody = dy * (1.0 + self.scale_bias) + rng.normal(0.0, self.trans_noise * d)
        sd = self.rot_noise * abs(dth) + self.rot_noise_per_m * d
        odth = dth + self.heading_bias * d + rng.normal(0.0, sd)
        return np.asarray(compose(odom, np.array([odx, ody, odth])), dtype=float)

    def odometry(self, poses: FloatArray, rng: np.random.Generator) -> FloatArray:
        """Odometry poses ``(S, 3)`` for true ``poses (S, 3)``, starting at the first true pose."""
        out = np.zeros_like(poses)
        out[0] = poses[0]
        for k in range(1, poses.shape[0]):
            out[k] = self.step(out[k - 1], poses[k - 1], poses[k], rng)
        return out


__all__ = ["OdometryDrift"]
