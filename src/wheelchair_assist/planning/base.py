"""What a local planner accepts and returns: the seam between the assistant and any planner."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

from ..geometry import FloatArray, TimedPath
from ..social import SocialScene


@dataclass(frozen=True, eq=False)
class Scene:
    """What the chair perceives at time ``stamp`` (s), in the world frame.

    ``points (N, 2)``: obstacle points (a laser scan converted to the world); ``segments (M, 4)``: map
    walls; ``social``: the people and groups with their spaces.
    """

    points: FloatArray = field(default_factory=lambda: np.zeros((0, 2)))
    segments: FloatArray = field(default_factory=lambda: np.zeros((0, 4)))
    social: SocialScene = field(default_factory=SocialScene)
    stamp: float = 0.0


class PlanStatus(enum.Enum):
    """How a planning cycle ended."""

    REACHED = "reached"  # a path ends within the goal tolerance
    PARTIAL = "partial"  # the best path gets closer but does not reach the goal
    NO_PATH = "no_path"  # nothing safe to follow (every branch too risky)
    FAILED = "failed"  # the planner raised or returned nonsense


class StopReason(enum.Enum):
    """Why a cycle stopped growing the tree."""

    NODE_BUDGET = "node_budget"
    TIME_CAP = "time_cap"
    TREE_FULL = "tree_full"
    EXHAUSTED = "exhausted"  # no open node left to expand
    GOAL_REACHED = "goal_reached"  # a node reached the goal and the planner was asked to stop there
    NOT_RUN = "not_run"


@dataclass(frozen=True)
class PlanDiagnostics:
    tree_size: int = 0
    grown: int = 0
    best_risk: float = 0.0
    stop_reason: StopReason = StopReason.NOT_RUN
    elapsed_s: float = 0.0
    rebuilt: bool = False


@dataclass(frozen=True)
class PlanRequest:
    """Plan from ``pose (3,)`` moving at ``velocity = (v, omega)`` at time ``t`` (s) toward ``goal (3,)``.

    ``min_speed`` (m/s) is the speed the chair will keep whatever the plan says (the user's share of it
    under the proposed sharing): plans slower than that could not be followed.
    """

    t: float
    pose: FloatArray
    velocity: tuple[float, float]
    goal: FloatArray
    scene: Scene
    min_speed: float = 0.0


@dataclass(frozen=True)
class PlanResult:
    path: TimedPath | None
    status: PlanStatus
    risk: float = 0.0
    diagnostics: PlanDiagnostics = field(default_factory=PlanDiagnostics)


@runtime_checkable
class Planner(Protocol):
    """A local planner: a time-stamped path toward the short-term goal given the scene."""

    def plan(self, request: PlanRequest) -> PlanResult: ...

    def reset(self, seed: int | np.random.Generator | None = None) -> None: ...


__all__ = ["PlanDiagnostics", "PlanRequest", "PlanResult", "PlanStatus", "Planner", "Scene", "StopReason"]
