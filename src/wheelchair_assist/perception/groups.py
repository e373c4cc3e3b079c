"""Groups from tracked people: walking together, or standing in an F-formation (Kendon).

Two people are linked when (thresholds in :class:`~wheelchair_assist.perception.config.GroupConfig`):

- both walk (speed >= ``walking_speed``), closer than ``walking_distance``, with similar speeds
  (difference <= ``speed_ratio`` times the larger) and headings (within ``heading_tolerance``):
  a walking group, as in the ETH/UCY recordings;
- both stand, closer than ``standing_distance``, facing a shared o-space: their transactional
  points (``stride`` ahead of each, the same rule as the social model's focus of attention) are
  within ``ospace_distance`` of each other;
- both stand and one heading is unknown (nobody has seen them move): closer than
  ``unknown_heading_distance``.

Groups are the connected components of the links with two or more members; each becomes a
:class:`~wheelchair_assist.social.Group` (focus of attention and radius as DESIGN 3 defines them).
:class:`GroupDetector` adds memory over time for tracked people: a pair's affinity is an
exponential average of its links (time constant ``memory`` s, starting from 0 for a pair not seen
before) and the pair counts while it is >= 0.5, so a group does not blink when one frame's
velocities disagree and two passers-by are not grouped at first sight.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from ..geometry import BoolArray, FloatArray, IntArray, angle_diff
from ..social import Group, Person
from .config import GroupConfig


def pair_links(
    xy: FloatArray, velocity: FloatArray, heading: FloatArray, heading_known: BoolArray, cfg: GroupConfig
) -> BoolArray:
    """``(P, P)`` symmetric links (diagonal false) between people at ``xy (P, 2)`` (m) with velocities
    ``(P, 2)`` (m/s) and headings ``(P,)`` (rad; ignored where ``heading_known`` is false)."""
    p = np.asarray(xy, dtype=float).reshape(-1, 2)
    n = p.shape[0]
    if n < 2:
        return np.zeros((n, n), dtype=bool)
    v = np.asarray(velocity, dtype=float).reshape(-1, 2)
    known = np.asarray(heading_known, dtype=bool).reshape(-1)
    th = np.where(known, np.asarray(heading, dtype=float).reshape(-1), 0.0)
    dist = np.hypot(*(p[:, None, :] - p[None, :, :]).transpose(2, 0, 1))
    speed = np.hypot(v[:, 0], v[:, 1])
    walking = speed >= cfg.walking_speed
    both_walk = walking[:, None] & walking[None, :]
    both_stand = ~walking[:, None] & ~walking[None, :]
    vdir = np.arctan2(v[:, 1], v[:, 0])
    similar_heading = np.abs(angle_diff(vdir[:, None], vdir[None, :])) <= cfg.heading_tolerance
    vmax = np.maximum(speed[:, None], speed[None, :])
    similar_speed = np.abs(speed[:, None] - speed[None, :]) <= cfg.speed_ratio * vmax
    walk = both_walk & (dist <= cfg.walking_distance) & similar_heading & similar_speed
    tp = p + cfg.stride * np.stack([np.cos(th), np.sin(th)], axis=-1)
    tdist = np.hypot(*(tp[:, None, :] - tp[None, :, :]).transpose(2, 0, 1))
    both_known = known[:, None] & known[None, :]
    formation = both_stand & both_known & (dist <= cfg.standing_distance) & (tdist <= cfg.ospace_distance)
    unknown = both_stand & ~both_known & (dist <= cfg.unknown_heading_distance)
    links = walk | formation | unknown
    np.fill_diagonal(links, False)
    return np.asarray(links)


def components(links: BoolArray) -> list[IntArray]:
    """Connected components with two or more members of a ``(P, P)`` link matrix, each sorted."""
    n = links.shape[0]
    if n == 0:
        return []
    r, c = np.nonzero(links)
    graph = coo_matrix((np.ones(r.size), (r, c)), shape=(n, n))
    count, label = connected_components(graph, directed=False)
    out = [np.flatnonzero(label == k).astype(np.int64) for k in range(count)]
    return [g for g in out if g.size >= 2]


def _arrays(people: Sequence[Person]) -> tuple[FloatArray, FloatArray, FloatArray, BoolArray]:
    if not people:
        z = np.zeros((0, 2))
        return z, z, np.zeros(0), np.zeros(0, dtype=bool)
    xy = np.array([[q.x, q.y] for q in people])
    v = np.array([[q.vx, q.vy] for q in people])
    th = np.array([q.theta for q in people])
    known = np.array([q.heading_known for q in people], dtype=bool)
    return xy, v, th, known


def detect_groups(people: Sequence[Person], cfg: GroupConfig | None = None) -> list[Group]:
    """The groups among ``people`` in one frame (no memory), as social-model groups."""
    c = GroupConfig() if cfg is None else cfg
    links = pair_links(*_arrays(people), c)
    return _to_groups(people, components(links), c)


def _to_groups(people: Sequence[Person], comps: list[IntArray], cfg: GroupConfig) -> list[Group]:
    out = []
    for k, members in enumerate(comps):
        idx = [int(i) for i in members]
        walking = bool(np.mean([people[i].speed for i in idx]) >= cfg.walking_speed)
        out.append(Group.from_members(people, idx, cfg.stride, walking=walking, id=k))
    return out


class GroupDetector:
    """Groups over time for tracked people (ids from the tracker), with the memory of the module
    docstring; ``memory = 0`` gives the frame-by-frame answer."""

    def __init__(self, cfg: GroupConfig | None = None) -> None:
        self.cfg = GroupConfig() if cfg is None else cfg
        self._affinity: dict[tuple[int, int], float] = {}
        self._t: float | None = None

    def update(self, t: float, people: Sequence[Person]) -> list[Group]:
        """Groups at time ``t`` (s) among ``people`` (their ``id`` keys the memory)."""
        cfg = self.cfg
        links = pair_links(*_arrays(people), cfg)
        dt = 0.0 if self._t is None else max(t - self._t, 0.0)
        # weight of the newest frame: 1 without memory (and on the first frame), else 1 - exp(-dt / memory)
        first = self._t is None
        alpha = 1.0 if cfg.memory <= 0.0 or first else 1.0 - math.exp(-dt / cfg.memory)
        self._t = t
        ids = [q.id for q in people]
        new: dict[tuple[int, int], float] = {}
        n = len(people)
        for i in range(n):
            for j in range(i + 1, n):
                key = (min(ids[i], ids[j]), max(ids[i], ids[j]))
                prev = self._affinity.get(key, 0.0)  # a pair never seen starts unlinked
                new[key] = prev + alpha * (float(links[i, j]) - prev)
        self._affinity = new
        smooth = np.zeros((n, n), dtype=bool)
        for i in range(n):
            for j in range(i + 1, n):
                key = (min(ids[i], ids[j]), max(ids[i], ids[j]))
                smooth[i, j] = smooth[j, i] = new[key] >= 0.5
        return _to_groups(people, components(smooth), cfg)


__all__ = ["GroupDetector", "components", "detect_groups", "pair_links"]
