"""Planners by name, so that scenarios, the CLI and experiments can choose one (a fixed table)."""

from __future__ import annotations

import difflib
from collections.abc import Callable

from ..config import AssistantConfig
from .base import Planner
from .direct import DirectPlanner
from .lattice import FallbackPlanner, SpaceTimeLattice
from .riskrrt import RiskRRT

PlannerFactory = Callable[[AssistantConfig], Planner]

_FACTORIES: dict[str, PlannerFactory] = {
    "direct": lambda cfg: DirectPlanner(cfg.chair, dt=cfg.planner.dt, tolerance=cfg.planner.goal_tolerance),
    "riskrrt": lambda cfg: RiskRRT(cfg.planner, cfg.chair, cfg.social),
    "lattice": lambda cfg: SpaceTimeLattice(None, cfg.planner, cfg.chair, cfg.social),
    "riskrrt+lattice": lambda cfg: FallbackPlanner(
        RiskRRT(cfg.planner, cfg.chair, cfg.social), SpaceTimeLattice(None, cfg.planner, cfg.chair, cfg.social)
    ),
}


def planner_names() -> list[str]:
    return sorted(_FACTORIES)


def make_planner(name: str, cfg: AssistantConfig) -> Planner:
    """A new planner of kind ``name`` configured from ``cfg``."""
    try:
        factory = _FACTORIES[name]
    except KeyError:
        hint = difflib.get_close_matches(name, list(_FACTORIES), n=1)
        extra = f" (did you mean {hint[0]!r}?)" if hint else ""
        raise ValueError(f"unknown planner {name!r}{extra}; known: {', '.join(planner_names())}") from None
    return factory(cfg)


__all__ = ["PlannerFactory", "make_planner", "planner_names"]
