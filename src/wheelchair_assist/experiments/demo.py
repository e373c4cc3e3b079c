"""The built-in demonstration: a scripted pass along a wall and past a standing person.

The chair starts 0.75 m (footprint to wall) from a wall, drives straight ahead with the stick held
forward, drifts toward a person standing beside the line, and the assistance (proposed policy,
RiskRRT) rises and falls with ``d_A`` and steers around the person's space. It prints ``d_A``,
``alpha_v`` and ``alpha_omega`` over time.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..assistant import Assistant, AssistOutput, Observation
from ..config import AssistantConfig
from ..geometry import integrate_arc
from ..planning import RiskRRT
from ..social import Person


@dataclass(frozen=True)
class DemoTrace:
    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    d_A: np.ndarray
    alpha_v: np.ndarray
    alpha_omega: np.ndarray
    v_op: np.ndarray
    omega_op: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    wall: np.ndarray
    person: tuple[float, float, float]


def run_demo(duration: float = 14.0, seed: int = 0, policy: str = "proposed") -> DemoTrace:
    """Run the scripted pass and return its trace (the chair moves by exact arcs at 20 Hz)."""
    cfg = AssistantConfig().with_policy(policy)
    assistant = Assistant(cfg, RiskRRT(cfg.planner, cfg.chair, cfg.social, seed=seed), rng=seed)
    wall = np.array([[-2.0, 1.2, 14.0, 1.2], [14.0, 1.2, 14.0, -3.0]])
    person = (6.0, -0.9, np.pi / 2)
    people = [Person(*person)]
    dt = 1.0 / cfg.control_rate_hz
    pose = np.zeros(3)
    rows: list[tuple[float, ...]] = []
    out: AssistOutput | None = None
    for k in range(int(duration / dt)):
        t = k * dt
        # The scripted user: full forward, a slight drift toward the person after 4 s.
        jx = 0.0 if t < 4.0 else 0.08
        jy = 0.0 if t > duration - 2.0 else 0.7
        vel = (out.v, out.omega) if out is not None else (0.0, 0.0)
        out = assistant.step(Observation(t, pose, (jx, jy), segments=wall, people=people, velocity=vel))
        rows.append((t, *pose, out.d_A, out.alpha_v, out.alpha_omega, out.v_op, out.omega_op, out.v, out.omega))
        pose = integrate_arc(pose, out.v, out.omega, dt)
    arr = np.array(rows)
    names = ("t", "x", "y", "theta", "d_A", "alpha_v", "alpha_omega", "v_op", "omega_op", "v", "omega")
    cols = {name: arr[:, i] for i, name in enumerate(names)}
    return DemoTrace(**cols, wall=wall, person=person)


def format_trace(trace: DemoTrace, every: float = 0.5) -> str:
    """A table of the trace every ``every`` s."""
    lines = [
        f"{'t [s]':>6} {'x [m]':>6} {'y [m]':>6} {'d_A [m]':>8} {'alpha_v':>8} {'alpha_omega':>11} "
        f"{'v_op':>6} {'v':>6} {'omega_op':>8} {'omega':>6}"
    ]
    step = max(1, round(every / float(trace.t[1] - trace.t[0])))
    for i in range(0, trace.t.size, step):
        lines.append(
            f"{trace.t[i]:6.2f} {trace.x[i]:6.2f} {trace.y[i]:6.2f} {trace.d_A[i]:8.2f} {trace.alpha_v[i]:8.3f} "
            f"{trace.alpha_omega[i]:11.3f} {trace.v_op[i]:6.2f} {trace.v[i]:6.2f} {trace.omega_op[i]:8.2f} "
            f"{trace.omega[i]:6.2f}"
        )
    return "\n".join(lines)


__all__ = ["DemoTrace", "format_trace", "run_demo"]
