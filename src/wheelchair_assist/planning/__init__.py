"""Local planners behind the :class:`Planner` protocol."""

from .base import PlanDiagnostics, Planner, PlanRequest, PlanResult, PlanStatus, Scene, StopReason
from .direct import DirectPlanner
from .registry import PlannerFactory, make_planner, planner_names

__all__ = [
    "DirectPlanner",
    "PlanDiagnostics",
    "PlanRequest",
    "PlanResult",
    "PlanStatus",
    "Planner",
    "PlannerFactory",
    "Scene",
    "StopReason",
    "make_planner",
    "planner_names",
]
