"""Typed episode events, the outcome of a trial, and the hysteresis that makes one event per contact.

A collision is *caused* by the chair or *suffered* by it (DESIGN 12): caused when the chair moved into
the obstacle, its velocity toward the contact point above :data:`CAUSED_SPEED` at contact; suffered when
a person walked into a stopped or receding chair, or appeared already touching it (a replay's track
beginning there, which no sensor could have seen). Walls and furniture do not move: their contacts are
always caused.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..geometry import FloatArray, Footprint, points_in_polygon

#: Speed (m/s) of the chair toward a contact point above which the chair caused the contact (DESIGN 12).
CAUSED_SPEED = 0.05


class Outcome(enum.Enum):
    """How a trial ended."""

    SUCCESS = "success"  # the chair reached its goal
    COLLISION = "collision"  # a collision ended it (only with sim.end_on_collision)
    TIMEOUT = "timeout"  # neither before sim.timeout


@dataclass(frozen=True, slots=True)
class Collision:
    """The footprint touched a wall (``with_id`` its name) or a person's body (``with_id`` the person id).

    ``caused``: the chair drove into it (always for a wall); otherwise the person walked into the chair.
    """

    t: float
    kind: Literal["wall", "person"]
    with_id: str
    caused: bool = True


@dataclass(frozen=True, slots=True)
class Encroachment:
    """The footprint entered a personal space (``owner`` the person id) or a group's space (the group id)."""

    t: float
    space: Literal["personal", "group"]
    owner: int


@dataclass(frozen=True, slots=True)
class GoalReached:
    t: float


@dataclass(frozen=True, slots=True)
class Timeout:
    t: float


Event = Collision | Encroachment | GoalReached | Timeout


def approach_speed(pose: FloatArray, v: float, omega: float, footprint: Footprint, point: FloatArray) -> float:
    """Speed (m/s) at which the chair at ``pose (3,)``, moving with ``(v, omega)`` (m/s, rad/s), closes
    on ``point (2,)`` (a person's centre): the rigid-body velocity of the footprint's point nearest to it,
    along the direction from that footprint point to ``point``. Negative when the chair recedes.

    For a disc the nearest point lies on the line through the centre, so turning adds nothing; for a
    polygon a turn that sweeps a corner into the person counts. A point inside a polygon footprint is
    approached along the direction from the chair's centre.
    """
    p = np.asarray(pose, dtype=float).reshape(3)
    c, s = math.cos(p[2]), math.sin(p[2])
    dx, dy = float(point[0] - p[0]), float(point[1] - p[1])
    local = np.array([c * dx + s * dy, -s * dx + c * dy])
    if footprint.is_disc:
        near = np.zeros(2)
    else:
        poly = footprint.vertices
        a, b = poly, np.roll(poly, -1, axis=0)
        ab = b - a
        t = np.clip(((local - a) * ab).sum(axis=1) / np.maximum((ab * ab).sum(axis=1), 1e-12), 0.0, 1.0)
        cand = a + t[:, None] * ab
        near = cand[int(np.argmin(np.hypot(*(cand - local).T)))]
        if bool(points_in_polygon(local[None, :], poly)[0]):
            near = np.zeros(2)
    n = local - near
    dist = math.hypot(float(n[0]), float(n[1]))
    if dist < 1e-9:
        return 0.0
    # The velocity of the footprint point ``near`` in the chair frame: v along x plus omega x near.
    vel = np.array([v - omega * near[1], omega * near[0]])
    return float(vel @ n) / dist


#: What a contact is with: a kind ("wall", "person", "personal", "group") and an index or id.
ContactKey = tuple[str, int]


class ContactTracker:
    """Rising edges of contacts with hysteresis: a key enters contact when its gap is ``<= start`` and
    leaves it only once the gap exceeds ``release``; keys absent from an update keep their state only
    while ``keep_absent`` (a person out of the scene leaves contact)."""

    def __init__(self, release: float, start: float = 1e-6) -> None:
        if not release > start:
            raise ValueError("ContactTracker: release must exceed start")
        self.release = release
        self.start = start
        self.active: set[ContactKey] = set()

    def reset(self) -> None:
        self.active = set()

    def update(self, gaps: Mapping[ContactKey, float]) -> list[ContactKey]:
        """Feed this step's gaps (m) by key; return the keys whose contact began now."""
        new = []
        for key, gap in gaps.items():
            if key in self.active:
                if gap > self.release:
                    self.active.discard(key)
            elif gap <= self.start:
                self.active.add(key)
                new.append(key)
        self.active &= set(gaps)
        return new


__all__ = [
    "CAUSED_SPEED",
    "Collision",
    "ContactKey",
    "ContactTracker",
    "Encroachment",
    "Event",
    "GoalReached",
    "Outcome",
    "Timeout",
    "approach_speed",
]
