"""People tracking: a constant-velocity Kalman filter per person and global nearest-neighbour assignment.

State ``(x, y, vx, vy)`` (m, m/s) in whatever fixed frame the detections are given in (the sensor
frame for a still sensor, the odometry frame for a moving one). Each :meth:`PeopleTracker.update`:

1. predicts every track to the new time (white-acceleration noise ``accel_noise``);
2. assigns detections to tracks by ``scipy.optimize.linear_sum_assignment`` on the distance from
   the predicted position, gated at ``gate`` m, widened to 3 standard deviations of the predicted
   position (at most ``2 gate``) for a track unseen for a while: confirmed tracks first, then
   tentative tracks with the detections left, so that a new track cannot steal an established
   person's detection;
3. updates the assigned tracks (measurement noise ``meas_noise``);
4. starts a tentative track at each unassigned detection allowed to start one (a person, not a
   lone weak leg) of confidence >= ``birth_confidence`` that is farther than ``gate`` from every
   track (a person's other leg does not start a second track);
5. confirms a track at ``confirm_hits`` updates, deletes tentative tracks unseen for
   ``tentative_timeout`` s and confirmed ones unseen for ``confirmed_timeout`` s, and merges two
   tracks closer than ``merge_distance`` (the one with more updates stays).

The heading comes from the motion only: known once the speed reaches ``heading_speed``, kept for
``heading_hold`` s after the person stops, unknown otherwise (``nan``, ``heading_known = False``):
a person who has not moved is never given a guessed heading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..geometry import BoolArray, FloatArray, IntArray
from ..social import Person
from .config import TrackerConfig

_H = np.array([[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0]])


@dataclass(frozen=True, slots=True)
class Track:
    """A snapshot of one track: position (m), velocity (m/s), heading (rad, ``nan`` when unknown)."""

    id: int
    x: float
    y: float
    vx: float
    vy: float
    heading: float
    heading_known: bool
    confirmed: bool
    hits: int
    last_seen: float
    position_std: float

    @property
    def position(self) -> FloatArray:
        return np.array([self.x, self.y])

    @property
    def speed(self) -> float:
        return math.hypot(self.vx, self.vy)

    def to_person(self) -> Person:
        """The :class:`~wheelchair_assist.social.Person` the social model uses (heading 0 when unknown,
        with ``heading_known = False``, hence a round personal space)."""
        th = self.heading if self.heading_known else 0.0
        return Person(self.x, self.y, th, self.vx, self.vy, self.id, self.heading_known)


def predict(mean: FloatArray, cov: FloatArray, dt: float, accel_noise: float) -> tuple[FloatArray, FloatArray]:
    """Constant-velocity prediction of ``mean (K, 4)``, ``cov (K, 4, 4)`` over ``dt`` s."""
    f = np.eye(4)
    f[0, 2] = f[1, 3] = dt
    g = np.array([[0.5 * dt * dt, 0.0], [0.0, 0.5 * dt * dt], [dt, 0.0], [0.0, dt]])
    q = accel_noise**2 * (g @ g.T)
    return mean @ f.T, np.einsum("ij,kjl,ml->kim", f, cov, f) + q


def kalman_update(mean: FloatArray, cov: FloatArray, z: FloatArray, meas_noise: float) -> tuple[FloatArray, FloatArray]:
    """Position update of ``mean (K, 4)``, ``cov (K, 4, 4)`` with measurements ``z (K, 2)`` (m)."""
    r = meas_noise**2 * np.eye(2)
    s = cov[:, :2, :2] + r  # H P H^T + R
    pht = cov[:, :, :2]  # P H^T
    gain = np.einsum("kij,kjl->kil", pht, np.linalg.inv(s))
    innov = z - mean[:, :2]
    new_mean = mean + np.einsum("kij,kj->ki", gain, innov)
    new_cov = cov - np.einsum("kij,kjl->kil", gain, cov[:, :2, :])
    return new_mean, 0.5 * (new_cov + new_cov.transpose(0, 2, 1))


def assign(cost: FloatArray, gate: float) -> tuple[IntArray, IntArray]:
    """Rows and columns of the minimum-cost assignment restricted to entries ``<= gate``."""
    if cost.size == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    big = 1e6
    r, c = linear_sum_assignment(np.where(cost <= gate, cost, big))
    ok = cost[r, c] <= gate
    return r[ok].astype(np.int64), c[ok].astype(np.int64)


class PeopleTracker:
    """Tracks people from per-scan person detections (see the module docstring). Holds its own state;
    ids count up from 1 per tracker."""

    def __init__(self, cfg: TrackerConfig | None = None) -> None:
        self.cfg = TrackerConfig() if cfg is None else cfg
        self.reset()

    def reset(self) -> None:
        """Forget every track; ids start again from 1."""
        self._mean = np.zeros((0, 4))
        self._cov = np.zeros((0, 4, 4))
        self._id = np.zeros(0, dtype=np.int64)
        self._hits = np.zeros(0, dtype=np.int64)
        self._seen = np.zeros(0)
        self._heading = np.zeros(0)
        self._moved = np.zeros(0)  # last time the speed reached heading_speed (-inf: never)
        self._next_id = 1
        self._t: float | None = None

    @property
    def time(self) -> float | None:
        return self._t

    def update(
        self,
        t: float,
        detections: FloatArray,
        confidence: FloatArray | None = None,
        can_start: BoolArray | None = None,
    ) -> list[Track]:
        """Advance to time ``t`` (s) with detections ``(D, 2)`` (m), their confidences ``(D,)`` and
        whether each may start a track ``(D,)`` (default all; a lone weak leg may update a track
        but not start one). Returns every live track (confirmed and tentative)."""
        cfg = self.cfg
        z = np.asarray(detections, dtype=float).reshape(-1, 2)
        conf = np.ones(z.shape[0]) if confidence is None else np.asarray(confidence, dtype=float).reshape(-1)
        start = np.ones(z.shape[0], dtype=bool) if can_start is None else np.asarray(can_start, dtype=bool).reshape(-1)
        if conf.shape[0] != z.shape[0] or start.shape[0] != z.shape[0]:
            raise ValueError(f"got {z.shape[0]} detections, {conf.shape[0]} confidences and {start.shape[0]} flags")
        finite = np.isfinite(z).all(axis=1) & np.isfinite(conf)
        z, conf, start = z[finite], conf[finite], start[finite]
        if self._t is not None and t < self._t:
            raise ValueError(f"time went backwards: {t} after {self._t}")
        dt = 0.0 if self._t is None else t - self._t
        self._t = t
        if self._mean.shape[0] and dt > 0.0:
            self._mean, self._cov = predict(self._mean, self._cov, dt, cfg.accel_noise)
        # association, confirmed tracks first
        confirmed = self._hits >= cfg.confirm_hits
        track_of = np.full(z.shape[0], -1, dtype=np.int64)
        free = np.ones(z.shape[0], dtype=bool)
        for group in (np.flatnonzero(confirmed), np.flatnonzero(~confirmed)):
            cols = np.flatnonzero(free)
            if group.size == 0 or cols.size == 0:
                continue
            d = np.hypot(*(self._mean[group, None, :2] - z[None, cols, :]).transpose(2, 0, 1))
            # the gate widens with the track's position uncertainty (3 sigma), up to twice the base
            sigma = np.sqrt(0.5 * (self._cov[group, 0, 0] + self._cov[group, 1, 1]))
            gate = np.clip(3.0 * sigma, cfg.gate, 2.0 * cfg.gate)
            d = np.where(d <= gate[:, None], d, np.inf)
            r, c = assign(d, 2.0 * cfg.gate)
            track_of[cols[c]] = group[r]
            free[cols[c]] = False
        upd = track_of >= 0
        if upd.any():
            k = track_of[upd]
            self._mean[k], self._cov[k] = kalman_update(self._mean[k], self._cov[k], z[upd], cfg.meas_noise)
            self._hits[k] += 1
            self._seen[k] = t
        # births: unassigned, confident, and not next to an existing track
        born = free & start & (conf >= cfg.birth_confidence)
        if born.any() and self._mean.shape[0]:
            d = np.hypot(*(self._mean[None, :, :2] - z[:, None, :]).transpose(2, 0, 1)).min(axis=1)
            born &= d > cfg.gate
        # a new detection close to another new one in the same scan starts one track only
        nb = np.flatnonzero(born)
        keep_birth: list[int] = []
        for i in nb:
            if all(math.hypot(*(z[i] - z[j])) > cfg.gate for j in keep_birth):
                keep_birth.append(int(i))
        if keep_birth:
            n = len(keep_birth)
            mean = np.zeros((n, 4))
            mean[:, :2] = z[keep_birth]
            cov = np.zeros((n, 4, 4))
            cov[:, 0, 0] = cov[:, 1, 1] = cfg.meas_noise**2
            cov[:, 2, 2] = cov[:, 3, 3] = cfg.init_speed_sigma**2
            self._mean = np.concatenate([self._mean, mean])
            self._cov = np.concatenate([self._cov, cov])
            self._id = np.concatenate([self._id, np.arange(self._next_id, self._next_id + n)])
            self._next_id += n
            self._hits = np.concatenate([self._hits, np.ones(n, dtype=np.int64)])
            self._seen = np.concatenate([self._seen, np.full(n, t)])
            self._heading = np.concatenate([self._heading, np.full(n, np.nan)])
            self._moved = np.concatenate([self._moved, np.full(n, -np.inf)])
        # deletion
        confirmed = self._hits >= cfg.confirm_hits
        timeout = np.where(confirmed, cfg.confirmed_timeout, cfg.tentative_timeout)
        alive = (t - self._seen) <= timeout
        self._keep(alive)
        self._merge()
        # velocity cap and heading from motion
        v = self._mean[:, 2:]
        speed = np.hypot(v[:, 0], v[:, 1])
        over = speed > cfg.max_speed
        if over.any():
            self._mean[over, 2:] *= (cfg.max_speed / speed[over])[:, None]
            speed = np.minimum(speed, cfg.max_speed)
        moving = speed >= max(cfg.heading_speed, 1e-9)
        self._heading[moving] = np.arctan2(v[moving, 1], v[moving, 0])
        self._moved[moving] = t
        return self.tracks()

    def _merge(self) -> None:
        """Drop, of two tracks closer than ``merge_distance``, the one with fewer updates (the later on a tie)."""
        n = self._mean.shape[0]
        if n < 2 or self.cfg.merge_distance <= 0.0:
            return
        d = np.hypot(*(self._mean[:, None, :2] - self._mean[None, :, :2]).transpose(2, 0, 1))
        keep = np.ones(n, dtype=bool)
        order = np.lexsort((self._id, -self._hits))  # most updates first, then the older id
        for i in order:
            if keep[i]:
                close = (d[i] < self.cfg.merge_distance) & keep
                close[i] = False
                keep[close] = False
        self._keep(keep)

    def _keep(self, mask: np.ndarray) -> None:
        self._mean, self._cov, self._id = self._mean[mask], self._cov[mask], self._id[mask]
        self._hits, self._seen = self._hits[mask], self._seen[mask]
        self._heading, self._moved = self._heading[mask], self._moved[mask]

    def tracks(self, confirmed_only: bool = False) -> list[Track]:
        """Snapshots of the live tracks (optionally only the confirmed ones)."""
        cfg, t = self.cfg, (self._t if self._t is not None else 0.0)
        out = []
        for k in range(self._mean.shape[0]):
            confirmed = bool(self._hits[k] >= cfg.confirm_hits)
            if confirmed_only and not confirmed:
                continue
            known = bool(np.isfinite(self._heading[k]) and (t - self._moved[k]) <= cfg.heading_hold)
            m = self._mean[k]
            out.append(
                Track(
                    id=int(self._id[k]),
                    x=float(m[0]),
                    y=float(m[1]),
                    vx=float(m[2]),
                    vy=float(m[3]),
                    heading=float(self._heading[k]) if known else math.nan,
                    heading_known=known,
                    confirmed=confirmed,
                    hits=int(self._hits[k]),
                    last_seen=float(self._seen[k]),
                    position_std=float(math.sqrt(max(0.5 * (self._cov[k, 0, 0] + self._cov[k, 1, 1]), 0.0))),
                )
            )
        return out

    def people(self) -> list[Person]:
        """The confirmed tracks as :class:`~wheelchair_assist.social.Person` values."""
        return [tr.to_person() for tr in self.tracks(confirmed_only=True)]


__all__ = ["PeopleTracker", "Track", "assign", "kalman_update", "predict"]
