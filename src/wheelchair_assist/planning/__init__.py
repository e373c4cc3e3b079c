"""Local planners behind the :class:`Planner` protocol."""

from .base import PlanDiagnostics, Planner, PlanRequest, PlanResult, PlanStatus, Scene, StopReason
from .direct import DirectPlanner

__all__ = [
    "DirectPlanner",
    "PlanDiagnostics",
    "PlanRequest",
    "PlanResult",
    "PlanStatus",
    "Planner",
    "Scene",
    "StopReason",
]
