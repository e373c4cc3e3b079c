"""A direct planner: turn toward the goal and drive to it, ignoring obstacles.

It is the reference the assistant falls back on in tests and demonstrations; the risk-aware planner
is :class:`~wheelchair_assist.planning.riskrrt.RiskRRT`.
"""

from __future__ import annotations

import math
import time

import numpy as np

from ..config import ChairConfig
from ..geometry import TimedPath, integrate_arc, wrap_angle
from .base import PlanDiagnostics, PlanRequest, PlanResult, PlanStatus, StopReason


class DirectPlanner:
    """Pure pursuit of the goal point under the chair's limits, ``horizon`` s ahead in steps of ``dt``."""

    def __init__(
        self, chair: ChairConfig, *, dt: float = 0.3, horizon: float = 6.0, cruise: float = 0.6, tolerance: float = 0.3
    ) -> None:
        self.chair = chair
        self.dt = dt
        self.horizon = horizon
        self.cruise = cruise
        self.tolerance = tolerance

    def reset(self, seed: int | np.random.Generator | None = None) -> None:
        return None

    def plan(self, request: PlanRequest) -> PlanResult:
        start = time.perf_counter()
        pose = np.asarray(request.pose, dtype=float).copy()
        goal = np.asarray(request.goal, dtype=float)
        v, w = request.velocity
        rows = []
        t = request.t
        steps = max(1, int(self.horizon / self.dt))
        c = self.chair
        reached = False
        for _ in range(steps):
            dx, dy = goal[0] - pose[0], goal[1] - pose[1]
            dist = math.hypot(dx, dy)
            if dist < self.tolerance:
                reached = True
                rows.append([t, *pose, 0.0, 0.0])
                break
            err = float(wrap_angle(math.atan2(dy, dx) - pose[2]))
            w_t = max(-c.omega_max, min(c.omega_max, 2.0 * err))
            v_t = min(self.cruise, dist / 1.5) * max(0.0, math.cos(err))
            v = max(v - c.a_brake * self.dt, min(v + c.a_max * self.dt, v_t))
            w = max(w - c.alpha_max * self.dt, min(w + c.alpha_max * self.dt, w_t))
            rows.append([t, *pose, v, w])
            pose = integrate_arc(pose, v, w, self.dt)
            t += self.dt
        else:
            rows.append([t, *pose, v, w])
        path = TimedPath.from_rows(np.array(rows))
        diag = PlanDiagnostics(
            tree_size=len(rows),
            grown=len(rows),
            stop_reason=StopReason.NODE_BUDGET,
            elapsed_s=time.perf_counter() - start,
        )
        return PlanResult(path, PlanStatus.REACHED if reached else PlanStatus.PARTIAL, 0.0, diag)


__all__ = ["DirectPlanner"]
