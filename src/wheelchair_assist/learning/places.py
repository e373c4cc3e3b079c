"""Frequent goals from driving logs: stops (where the chair dwells), the legs between them, and the
places (clusters of arrival stops, scikit-learn's DBSCAN) the user keeps driving to, with how often and
from where they are reached. Stops that do not recur (a pause to talk to someone, a one-off errand)
are DBSCAN's noise and are ignored.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from ..config import ConfigError
from ..geometry import FloatArray, IntArray
from . import _checks as check
from .logs import DriveLog


@dataclass(frozen=True)
class PlaceLearningConfig:
    """How stops are found and clustered.

    A *stop* is a run of at least ``min_dwell_s`` s with the stick at rest, the speed made good below
    ``v_stop`` (m/s) and the turn rate below ``omega_stop`` (rad/s): the user chose to stop. With
    ``end_is_stop`` the last pose of every log is one too (a drive ends where the user parks), unless
    the log ends with the chair blocked (still for ``min_dwell_s`` with the stick pushed): a chair held
    by an obstacle is not where its user meant to go. Legs shorter than ``min_leg`` m are not trips. Arrival
    stops within ``eps`` m of each other chain into a place when at least ``min_visits`` of them are
    together (DBSCAN) and the place has at least ``min_share`` of all arrivals; the others are ignored.
    """

    v_stop: float = 0.05
    omega_stop: float = 0.15
    min_dwell_s: float = 2.0
    end_is_stop: bool = True
    min_leg: float = 1.0
    eps: float = 0.6
    min_visits: int = 3
    min_share: float = 0.05

    def __post_init__(self) -> None:
        check.positive(self, "v_stop", "omega_stop", "min_dwell_s", "eps")
        check.non_negative(self, "min_leg", "min_share")
        check.whole(self, "min_visits")
        if check.finite(self, "min_share") >= 1.0:
            raise ConfigError(f"min_share must be < 1, got {self.min_share}", "min_share")


@dataclass(frozen=True)
class Stop:
    """Where and when the chair stood still in log ``log``: ``[t_start, t_end]`` s at ``(x, y)`` m,
    heading ``theta`` rad. ``kind`` is ``"dwell"`` (stood still) or ``"end"`` (the log's last pose)."""

    log: int
    t_start: float
    t_end: float
    x: float
    y: float
    theta: float
    kind: str = "dwell"

    @property
    def duration(self) -> float:
        return self.t_end - self.t_start


@dataclass(frozen=True, eq=False)
class Leg:
    """A drive between two stops: from ``origin (2,)`` (the previous stop, or where the log starts;
    ``origin_stop`` its index in the stop list, -1 for a log start) to stop ``stop``, along ``xy (K, 2)``."""

    log: int
    origin: FloatArray
    origin_stop: int
    stop: int
    xy: FloatArray
    duration: float

    @property
    def length(self) -> float:
        return float(np.hypot(*np.diff(self.xy, axis=0).T).sum()) if self.xy.shape[0] > 1 else 0.0


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """``[start, end)`` index runs where ``mask`` holds."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    d = np.diff(m.astype(np.int8))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(), strict=True))


def find_stops(log: DriveLog, cfg: PlaceLearningConfig, index: int = 0) -> list[Stop]:
    """The stops of one log, in time order (see :class:`PlaceLearningConfig`)."""
    n = len(log)
    if n == 0:
        return []
    t = log["t"]
    x, y, th = log["x"], log["y"], log["theta"]
    still = (np.abs(log["v"]) < cfg.v_stop) & (np.abs(log["omega"]) < cfg.omega_stop)
    out: list[Stop] = []
    for a, b in _runs(still & log.at_rest):
        if t[b - 1] - t[a] + _step(t) >= cfg.min_dwell_s:
            k = (a + b - 1) // 2
            out.append(Stop(index, float(t[a]), float(t[b - 1]), float(x[k]), float(y[k]), float(th[k])))
    held = _runs(still & ~log.at_rest)
    blocked = bool(held) and held[-1][1] == n and t[-1] - t[held[-1][0]] + _step(t) >= cfg.min_dwell_s
    if cfg.end_is_stop and not blocked and (not out or out[-1].t_end < t[-1] - 1e-9):
        out.append(Stop(index, float(t[-1]), float(t[-1]), float(x[-1]), float(y[-1]), float(th[-1]), "end"))
    return out


def _step(t: FloatArray) -> float:
    return float(np.median(np.diff(t))) if t.size > 1 else 0.0


def split_legs(logs: Sequence[DriveLog], cfg: PlaceLearningConfig) -> tuple[list[Stop], list[Leg]]:
    """Every log's stops (one list, log by log) and the legs between consecutive stops. A leg ends at a
    stop and starts at the previous stop (or the log's start); legs shorter than ``min_leg`` are
    dropped, so a stop at the very start of a log (or right after another) is no arrival."""
    stops: list[Stop] = []
    legs: list[Leg] = []
    for li, log in enumerate(logs):
        own = find_stops(log, cfg, li)
        t = log["t"]
        xy = log.xy
        start_k = 0
        origin = xy[0].copy()
        origin_stop = -1
        for s in own:
            si = len(stops)
            stops.append(s)
            a = int(np.searchsorted(t, s.t_start, side="left"))
            path = xy[start_k : a + 1]
            if path.shape[0] >= 2:
                leg = Leg(li, origin, origin_stop, si, path.copy(), float(t[min(a, t.size - 1)] - t[start_k]))
                if leg.length >= cfg.min_leg:
                    legs.append(leg)
            start_k = int(np.searchsorted(t, s.t_end, side="right")) - 1
            start_k = max(0, min(start_k, t.size - 1))
            origin = np.array([s.x, s.y])
            origin_stop = si
    return stops, legs


def join_trips(stops: Sequence[Stop], legs: Sequence[Leg], labels: IntArray) -> list[Leg]:
    """Trips: consecutive legs of a log joined across the one-off stops between them (ignored dwell
    stops), so that a trip runs from place (or log start) to place (or log end)."""
    out: list[Leg] = []
    cur: Leg | None = None
    for leg in legs:
        joins = (
            cur is not None
            and cur.log == leg.log
            and cur.stop == leg.origin_stop
            and labels[cur.stop] < 0
            and stops[cur.stop].kind == "dwell"
        )
        if joins:
            assert cur is not None
            cur = Leg(
                cur.log,
                cur.origin,
                cur.origin_stop,
                leg.stop,
                np.concatenate([cur.xy, leg.xy]),
                cur.duration + leg.duration,
            )
        else:
            if cur is not None:
                out.append(cur)
            cur = leg
    if cur is not None:
        out.append(cur)
    return out


@dataclass(frozen=True)
class Origin:
    """Where trips to a place started: at place ``place`` (its name), or elsewhere (``place == ""``) at
    ``position``; ``count`` trips."""

    position: tuple[float, float]
    count: int
    place: str = ""


@dataclass(frozen=True)
class Place:
    """A frequent goal: ``pose`` ``(x, y, theta)`` (mean arrival position and heading), ``visits`` arrivals,
    ``spread`` m (RMS distance of its stops to the pose), and where its trips came from."""

    name: str
    pose: tuple[float, float, float]
    visits: int
    spread: float
    origins: tuple[Origin, ...] = ()


@dataclass(frozen=True, eq=False)
class PlaceLearning:
    """What :func:`learn_places` found: the places (most visited first), every stop, the trips (legs
    joined across one-off stops, :func:`join_trips`), each stop's place (``labels[i]``: index into
    ``places``, -1 when none), each trip's goal (``leg_goals``, -1: elsewhere), how many stops were
    arrivals and how many of those were ignored (one-off stops)."""

    places: tuple[Place, ...]
    stops: tuple[Stop, ...]
    legs: tuple[Leg, ...]
    labels: IntArray
    leg_goals: IntArray
    arrivals: int
    ignored: int
    config: PlaceLearningConfig = field(default_factory=PlaceLearningConfig)

    def goals(self) -> FloatArray:
        """``(G, 3)`` the places' poses."""
        return np.array([p.pose for p in self.places], dtype=float).reshape(-1, 3)


def _dbscan(xy: FloatArray, eps: float, min_samples: int) -> IntArray:
    try:
        from sklearn.cluster import DBSCAN
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise ImportError("learning places needs scikit-learn: pip install 'wheelchair-assist[learn]'") from exc
    if xy.shape[0] == 0:
        return np.zeros(0, dtype=np.int64)
    return np.asarray(DBSCAN(eps=eps, min_samples=min_samples).fit(xy).labels_, dtype=np.int64)


def learn_places(logs: Sequence[DriveLog], cfg: PlaceLearningConfig | None = None) -> PlaceLearning:
    """Stops, legs and frequent places of ``logs`` (see :class:`PlaceLearningConfig`)."""
    cfg = cfg if cfg is not None else PlaceLearningConfig()
    stops, legs = split_legs(logs, cfg)
    arriving = sorted({leg.stop for leg in legs})
    xy = np.array([[stops[i].x, stops[i].y] for i in arriving], dtype=float).reshape(-1, 2)
    raw = _dbscan(xy, cfg.eps, cfg.min_visits)
    clusters = [c for c in sorted(set(raw.tolist())) if c >= 0]
    total = max(1, len(arriving))
    members = {c: [arriving[k] for k in np.flatnonzero(raw == c)] for c in clusters}
    kept = [c for c in clusters if len(members[c]) >= cfg.min_visits and len(members[c]) / total >= cfg.min_share]
    kept.sort(key=lambda c: (-len(members[c]), c))
    labels = np.full(len(stops), -1, dtype=np.int64)
    centres: list[FloatArray] = []
    for gi, c in enumerate(kept):
        idx = members[c]
        labels[idx] = gi
        centres.append(np.mean([[stops[i].x, stops[i].y] for i in idx], axis=0))
    # Stops that are not arrivals (a log starting at rest) belong to the place they are within eps of.
    arriving_set = set(arriving)
    for i, s in enumerate(stops):
        if i not in arriving_set and centres:
            d = [math.hypot(s.x - c[0], s.y - c[1]) for c in centres]
            if min(d) <= cfg.eps:
                labels[i] = int(np.argmin(d))
    ignored = sum(1 for i in arriving if labels[i] < 0)
    legs = join_trips(stops, legs, labels)
    leg_goals = np.array([labels[leg.stop] for leg in legs], dtype=np.int64)
    names = [f"place{gi + 1}" for gi in range(len(kept))]
    places = []
    for gi, c in enumerate(kept):
        idx = members[c]
        pts = np.array([[stops[i].x, stops[i].y] for i in idx])
        centre = pts.mean(axis=0)
        th = np.array([stops[i].theta for i in idx])
        heading = math.atan2(float(np.sin(th).mean()), float(np.cos(th).mean()))
        spread = float(np.sqrt(np.mean(np.sum((pts - centre) ** 2, axis=1))))
        origins = _origins(legs, leg_goals, gi, labels, names, centres, cfg.eps)
        places.append(Place(names[gi], (float(centre[0]), float(centre[1]), heading), len(idx), spread, origins))
    return PlaceLearning(tuple(places), tuple(stops), tuple(legs), labels, leg_goals, len(arriving), ignored, cfg)


def _origins(
    legs: Sequence[Leg],
    leg_goals: IntArray,
    goal: int,
    labels: IntArray,
    names: Sequence[str],
    centres: Sequence[FloatArray],
    eps: float,
) -> tuple[Origin, ...]:
    """Where the trips to place ``goal`` started, by place (its centre) or elsewhere (0.1 m grid)."""
    counts: dict[tuple[str, float, float], int] = {}
    for leg, g in zip(legs, leg_goals, strict=True):
        if g != goal:
            continue
        at = labels[leg.origin_stop] if leg.origin_stop >= 0 else -1
        if at < 0 and centres:
            d = [math.hypot(leg.origin[0] - c[0], leg.origin[1] - c[1]) for c in centres]
            at = int(np.argmin(d)) if min(d) <= eps else -1
        if at >= 0:
            key = (names[at], round(float(centres[at][0]), 2), round(float(centres[at][1]), 2))
        else:
            key = ("", round(float(leg.origin[0]), 1), round(float(leg.origin[1]), 1))
        counts[key] = counts.get(key, 0) + 1
    out = [Origin((x, y), n, name) for (name, x, y), n in counts.items()]
    out.sort(key=lambda o: (-o.count, o.place == "", o.place, o.position))
    return tuple(out)


__all__ = [
    "Leg",
    "Origin",
    "Place",
    "PlaceLearning",
    "PlaceLearningConfig",
    "Stop",
    "find_stops",
    "join_trips",
    "learn_places",
    "split_legs",
]
