"""Local planners behind the :class:`Planner` protocol."""

from .base import PlanDiagnostics, Planner, PlanRequest, PlanResult, PlanStatus, Scene, StopReason
from .direct import DirectPlanner
from .registry import PlannerFactory, make_planner, planner_names
from .risk import RiskModel
from .riskrrt import RiskRRT, control_grid

__all__ = [
    "DirectPlanner",
    "PlanDiagnostics",
    "PlanRequest",
    "PlanResult",
    "PlanStatus",
    "Planner",
    "PlannerFactory",
    "RiskModel",
    "RiskRRT",
    "Scene",
    "StopReason",
    "control_grid",
    "make_planner",
    "planner_names",
]
