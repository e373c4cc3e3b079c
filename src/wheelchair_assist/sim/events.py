"""Typed episode events, the outcome of a trial, and the hysteresis that makes one event per contact."""

from __future__ import annotations

import enum
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Literal


class Outcome(enum.Enum):
    """How a trial ended."""

    SUCCESS = "success"  # the chair reached its goal
    COLLISION = "collision"  # a collision ended it (only with sim.end_on_collision)
    TIMEOUT = "timeout"  # neither before sim.timeout


@dataclass(frozen=True, slots=True)
class Collision:
    """The footprint touched a wall (``with_id`` its name) or a person's body (``with_id`` the person id)."""

    t: float
    kind: Literal["wall", "person"]
    with_id: str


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


__all__ = ["Collision", "ContactKey", "ContactTracker", "Encroachment", "Event", "GoalReached", "Outcome", "Timeout"]
