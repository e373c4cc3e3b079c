"""``bench socialforce``: one social-force step of 10, 50 and 200 people in a walled corridor, beside
PySocialForce (``pysocialforce``) on the same people, goals and walls.

Ours: :func:`~wheelchair_assist.sim.social_force_step` (driving, people, walls through the wall index,
group cohesion). PySocialForce: ``Simulator.step()`` with its default forces (desired, social,
obstacle) and its default wall sampling (10 points per metre).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ..sim import Agents, SocialForceConfig, WallIndex, social_force_step
from .common import machine, table

WALLS = np.array([[-2.0, 1.5, 30.0, 1.5], [-2.0, -1.5, 30.0, -1.5]])
SIZES = (10, 50, 200)


def crowd(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` people in the corridor: positions, velocities and goals ``(n, 2)``, half walking each way."""
    pos = np.stack([rng.uniform(0.0, 28.0, n), rng.uniform(-1.1, 1.1, n)], axis=1)
    right = np.arange(n) % 2 == 0
    goal = np.stack([np.where(right, 29.0, -1.0), pos[:, 1]], axis=1)
    vel = np.stack([np.where(right, 1.0, -1.0), np.zeros(n)], axis=1)
    return pos, vel, goal


def _time(fn: Any, min_time: float) -> float:
    fn()
    n, t0 = 0, time.perf_counter()
    while True:
        fn()
        n += 1
        el = time.perf_counter() - t0
        if el >= min_time and n >= 3:
            return el / n


def _ours(n: int, min_time: float) -> float:
    cfg = SocialForceConfig()
    pos, vel, goal = crowd(n, np.random.default_rng(n))
    index = WallIndex(WALLS, cfg.wall_cutoff, cfg.cell_size)
    v0 = np.full(n, 1.2)
    arrive = np.zeros(n, dtype=bool)
    group = np.full(n, -1, dtype=np.int64)
    state = [pos, vel]

    def step() -> None:
        state[0], state[1], _ = social_force_step(
            state[0], state[1], goal, v0, arrive, group, Agents.empty(), index, cfg, 0.05
        )

    return _time(step, min_time)


def _peer(n: int, min_time: float) -> float | None:
    try:
        import pysocialforce as psf
    except ImportError:
        return None
    pos, vel, goal = crowd(n, np.random.default_rng(n))
    state = np.concatenate([pos, vel, goal], axis=1)
    obstacles = [(w[0], w[2], w[1], w[3]) for w in WALLS]
    sim = psf.Simulator(state, groups=None, obstacles=obstacles)
    return _time(lambda: sim.step(1), min_time)


def run(quick: bool = False, sizes: tuple[int, ...] = SIZES) -> dict[str, Any]:
    min_time = 0.2 if quick else 1.0
    rows = []
    for n in sizes:
        ours = _ours(n, min_time)
        peer = _peer(n, min_time)
        rows.append(
            {
                "people": n,
                "ours_step_us": ours * 1e6,
                "peer_step_us": None if peer is None else peer * 1e6,
                "ratio": None if peer is None else peer / ours,
            }
        )
    last = rows[-1]
    try:
        import pysocialforce  # noqa: F401

        peer_name: str | None = "pysocialforce"
    except ImportError:
        peer_name = None
    return {
        "benchmark": "socialforce",
        "sizes": rows,
        "ours_step_us": last["ours_step_us"],
        "peer": peer_name,
        "peer_step_us": last["peer_step_us"],
        "ratio": last["ratio"],
        "ratio_at_people": last["people"],
        "target_ratio": 10.0,
        "machine": machine(),
    }


def render(report: dict[str, Any]) -> str:
    rows = [
        (
            str(r["people"]),
            f"{r['ours_step_us']:.0f}",
            "-" if r["peer_step_us"] is None else f"{r['peer_step_us']:.0f}",
            "-" if r["ratio"] is None else f"{r['ratio']:.1f}x",
        )
        for r in report["sizes"]
    ]
    return (
        "one social-force step in a walled corridor (ours vs PySocialForce)\n"
        + table(rows, ("people", "ours [us]", "peer [us]", "ratio"))
        + f"\ntarget: >= {report['target_ratio']:g}x at {report['ratio_at_people']} people"
    )


__all__ = ["crowd", "render", "run"]
