"""The social-force model of the simulated people, vectorised over people (and pairs of people).

Each term is a pure function of arrays returning accelerations ``(P, 2)`` in m/s^2 (unit mass):

- :func:`driving_force`: toward the current target at the desired speed, relaxation time ``tau``;
- :func:`agent_repulsion`: from other people and the chair, ``a exp((r_i + r_j - d) / b)`` along the
  line between them, weighted by the anisotropy ``lambda + (1 - lambda) (1 + cos phi) / 2``;
- :func:`wall_repulsion`: from the wall segments near each person (a :class:`WallIndex` query, so the
  cost does not grow with the total wall length), ``a_w exp((r_i - d) / b_w)``;
- :func:`group_cohesion`: members of a walking group pulled toward their centroid once beyond a
  threshold that grows with the group's size (Moussaid et al. 2010).

:func:`social_force_step` sums them and integrates one semi-implicit Euler step with a speed cap.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import FloatArray, IntArray
from .config import SocialForceConfig
from .walls import WallIndex


def driving_force(
    pos: FloatArray, vel: FloatArray, target: FloatArray, v0: FloatArray, arrive: FloatArray, tau: float, slow: float
) -> FloatArray:
    """``(v_des e - v) / tau`` with ``e`` the unit vector to ``target (P, 2)``.

    ``v0 (P,)`` desired speeds (m/s); where ``arrive (P,)`` is true the desired speed falls linearly to 0
    within ``slow`` m of the target, so a person comes to rest there.
    """
    d = target - pos
    dist = np.hypot(d[:, 0], d[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        e = np.where(dist[:, None] > 1e-9, d / dist[:, None], 0.0)
    speed = np.where(arrive, v0 * np.minimum(1.0, dist / slow), v0)
    return np.asarray((speed[:, None] * e - vel) / tau)


def agent_repulsion(
    pos: FloatArray,
    direction: FloatArray,
    radius: FloatArray,
    agents: FloatArray,
    agent_radius: FloatArray,
    a: FloatArray,
    b: FloatArray,
    self_index: IntArray,
    lambda_: float,
    cutoff: float,
) -> FloatArray:
    """Repulsion ``(P, 2)`` on people at ``pos (P, 2)`` from agents at ``agents (A, 2)``.

    ``direction (P, 2)``: each person's unit direction of motion (zero when standing: isotropic half
    weight); ``radius (P,)``, ``agent_radius (A,)`` body radii (m); ``a (A,)`` strengths (m/s^2),
    ``b (A,)`` ranges (m); ``self_index (P,)`` the agent row that is the person itself (-1: none).
    Agents farther than ``cutoff`` m (centre to centre) are ignored.
    """
    d = pos[:, None, :] - agents[None, :, :]  # (P, A, 2): from agent j to person i
    dist = np.hypot(d[..., 0], d[..., 1])
    mine = np.arange(agents.shape[0])[None, :] == self_index[:, None]
    valid = (~mine) & (dist > 1e-9) & (dist < cutoff)
    safe = np.where(valid, dist, 1.0)
    n = d / safe[..., None]
    mag = a[None, :] * np.exp((radius[:, None] + agent_radius[None, :] - safe) / b[None, :])
    moving = np.hypot(direction[:, 0], direction[:, 1]) > 0.0
    cos_phi = -np.einsum("paj,pj->pa", n, direction)  # agent ahead of the person: cos_phi = 1
    weight = np.where(moving[:, None], lambda_ + (1.0 - lambda_) * (1.0 + cos_phi) / 2.0, 0.5 * (1.0 + lambda_))
    f = np.where(valid, mag * weight, 0.0)
    return np.asarray(np.einsum("pa,paj->pj", f, n))


def wall_repulsion(
    pos: FloatArray, radius: FloatArray, index: WallIndex, a_wall: float, b_wall: float, cutoff: float
) -> FloatArray:
    """Repulsion ``(P, 2)`` from the wall segments near each person, summed over segments within ``cutoff``.

    ``a_wall exp((r_i - d) / b_wall)`` along the normal from the closest point of each segment.
    """
    closest, dist, _ = index.nearest(pos)
    d = pos[:, None, :] - closest
    valid = (dist < cutoff) & (dist > 1e-9)
    safe = np.where(valid, dist, 1.0)
    n = d / safe[..., None]
    mag = np.where(valid, a_wall * np.exp((radius[:, None] - safe) / b_wall), 0.0)
    return np.asarray(np.einsum("pk,pkj->pj", mag, n))


def group_cohesion(pos: FloatArray, group: IntArray, strength: float, spacing: float) -> FloatArray:
    """Attraction ``(P, 2)`` of walking-group members to their group's centroid.

    ``group (P,)`` holds a group number per person (-1: none). A member farther than
    ``(n - 1) / 2 * spacing`` m from the centroid of its ``n``-member group is pulled back with
    ``strength`` (1/s^2) times the excess distance.
    """
    out = np.zeros_like(pos)
    member = group >= 0
    if not member.any():
        return out
    g = group[member]
    n_groups = int(g.max()) + 1
    counts = np.bincount(g, minlength=n_groups).astype(float)
    cx = np.bincount(g, weights=pos[member, 0], minlength=n_groups) / np.maximum(counts, 1.0)
    cy = np.bincount(g, weights=pos[member, 1], minlength=n_groups) / np.maximum(counts, 1.0)
    d = np.stack([cx[g], cy[g]], axis=1) - pos[member]
    dist = np.hypot(d[:, 0], d[:, 1])
    threshold = (counts[g] - 1.0) / 2.0 * spacing
    excess = np.maximum(0.0, dist - threshold)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = np.where(dist[:, None] > 1e-9, d / dist[:, None], 0.0)
    out[member] = strength * excess[:, None] * unit
    return out


@dataclass(frozen=True, eq=False)
class Agents:
    """What the simulated people react to besides each other: other agents ``(A, 2)`` (replayed
    people, the chair) with their radii and force parameters."""

    pos: FloatArray
    radius: FloatArray
    a: FloatArray
    b: FloatArray

    @staticmethod
    def empty() -> Agents:
        z = np.zeros(0)
        return Agents(np.zeros((0, 2)), z, z, z)


def social_force_step(
    pos: FloatArray,
    vel: FloatArray,
    target: FloatArray,
    v0: FloatArray,
    arrive: FloatArray,
    group: IntArray,
    others: Agents,
    index: WallIndex | None,
    cfg: SocialForceConfig,
    dt: float,
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One step of ``dt`` s for ``P`` people: returns new ``(pos, vel)`` ``(P, 2)`` and the acceleration.

    People repel each other and ``others``, avoid the walls of ``index`` and keep their groups together.
    Speeds are capped at ``max_speed_factor * v0``.
    """
    p = pos.shape[0]
    radius = np.full(p, cfg.person_radius)
    speed = np.hypot(vel[:, 0], vel[:, 1])
    with np.errstate(invalid="ignore", divide="ignore"):
        direction = np.where(speed[:, None] > 0.05, vel / speed[:, None], 0.0)
    agents = np.concatenate([pos, others.pos], axis=0)
    agent_radius = np.concatenate([radius, others.radius])
    a = np.concatenate([np.full(p, cfg.a_people), others.a])
    b = np.concatenate([np.full(p, cfg.b_people), others.b])
    acc = driving_force(pos, vel, target, v0, arrive, cfg.tau, cfg.arrival_radius)
    acc = acc + agent_repulsion(
        pos, direction, radius, agents, agent_radius, a, b, np.arange(p), cfg.lambda_, cfg.people_cutoff
    )
    if index is not None:
        acc = acc + wall_repulsion(pos, radius, index, cfg.a_wall, cfg.b_wall, cfg.wall_cutoff)
    acc = acc + group_cohesion(pos, group, cfg.group_cohesion, cfg.group_spacing)
    new_vel = vel + acc * dt
    cap = cfg.max_speed_factor * np.maximum(v0, 1e-9)
    s = np.hypot(new_vel[:, 0], new_vel[:, 1])
    new_vel = new_vel * np.minimum(1.0, cap / np.maximum(s, 1e-12))[:, None]
    return pos + new_vel * dt, new_vel, acc


__all__ = [
    "Agents",
    "agent_repulsion",
    "driving_force",
    "group_cohesion",
    "social_force_step",
    "wall_repulsion",
]
