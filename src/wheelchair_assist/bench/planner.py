"""``bench planner``: RiskRRT beside OMPL's control-based RRT, in one run, on the same world.

The world is a 2.4 m corridor that turns right into a hallway (the shape of ``corridor_group``). Both
planners plan for the same unicycle (the chair's limits), hold each control for the same duration
(``dt`` = 0.3 s) and see the same 683-beam scan and the same people:

- **ours**: :class:`RiskRRT` with its full risk model on (static, predicted people, social field).
- **peer**: OMPL's ``control.RRT`` from the ``ompl`` wheel, with the state validity checker and the
  state propagator written in Python, as a Python user of OMPL would: the propagator integrates the
  exact arc, the validity checker queries a k-d tree of the scan for the footprint's clearance, checks
  the discs of the people and rejects states inside a personal space (``f >= tau_s``).

Reported: nodes per second of both and the ratio (ours / peer), the time to a first path reaching the
goal region, the cost of a 500-node cycle and its p99 while the chair drives along its plan, and how
both scale with 0, 10, 50 and 200 people. The process is pinned to one core when the OS allows it, and
the nodes-per-second figures are the best of interleaved rounds of both planners (the machine's load
moves single runs by tens of percent).
"""

from __future__ import annotations

import math
import os
import time
from dataclasses import dataclass
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from ..config import ChairConfig, PlannerConfig, SocialConfig
from ..geometry import FloatArray
from ..planning import PlanRequest, RiskRRT, Scene
from ..sim import beam_angles, cast_scan, leg_circles
from ..social import Person, SocialScene
from .common import machine, table

#: Walls (x0, y0, x1, y1) of the corridor (along +x, 2.4 m wide) and the hallway turning right.
WALLS = np.array(
    [
        [-2.0, 1.2, 12.0, 1.2],  # corridor, left wall, continues past the hallway
        [-2.0, -1.2, 8.0, -1.2],  # corridor, right wall, up to the hallway
        [8.0, -1.2, 8.0, -10.0],  # hallway, west wall
        [11.0, -1.2, 11.0, -10.0],  # hallway, east wall
        [11.0, -1.2, 12.0, -1.2],
        [12.0, -1.2, 12.0, 1.2],  # the corridor's far end
        [-2.0, -1.2, -2.0, 1.2],
        [8.0, -10.0, 11.0, -10.0],
    ]
)
START = np.array([6.5, 0.0, 0.0])
GOAL = np.array([9.5, -3.0, -math.pi / 2])
BOUNDS = ((-2.0, 12.0), (-10.0, 1.2))


def make_people(n: int, seed: int = 7) -> tuple[Person, ...]:
    """``n`` people, at least 1.5 m from the start, placed so that the passage stays open when few:
    half stand against a wall facing along the passage (none at the junction), half walk along it
    (0.5-1.2 m/s) the way the chair goes (along the corridor, then down the hallway)."""
    rng = np.random.default_rng(seed)
    out: list[Person] = []
    while len(out) < n:
        standing = len(out) % 2 == 1
        in_hallway = rng.random() < 0.5
        side = float(rng.choice([-1.0, 1.0]))
        if in_hallway:
            x = 9.5 + side * (1.2 if standing else 0.6)
            y = float(rng.uniform(-9.5, -1.8) if not standing else rng.uniform(-9.5, -3.5))
            heading = side * math.pi / 2 if standing else -math.pi / 2
        else:
            x = float(rng.uniform(1.5, 11.5) if not standing else rng.uniform(1.5, 7.0))
            y = side * (0.9 if standing else 0.6)
            heading = float(rng.choice([0.0, math.pi])) if standing else 0.0
        if math.hypot(x - START[0], y - START[1]) < 1.5:
            continue
        speed = 0.0 if standing else float(rng.uniform(0.5, 1.2))
        out.append(Person(x, y, heading, speed * math.cos(heading), speed * math.sin(heading), id=len(out)))
    return tuple(out)


def scan_points(
    pose: FloatArray, people: tuple[Person, ...], n_beams: int = 683, fov_deg: float = 240.0, max_range: float = 5.6
) -> FloatArray:
    """World points of a simulated scan from ``pose``: walls and two leg circles per person."""
    local = beam_angles(fov_deg, n_beams)
    xy = np.array([[p.x, p.y] for p in people]).reshape(-1, 2)
    legs = leg_circles(xy, np.array([p.theta for p in people]), 0.22, 0.06)
    r = cast_scan(pose, local, max_range, WALLS, legs)
    ang = pose[2] + local
    ok = np.isfinite(r)
    return np.stack([pose[0] + r[ok] * np.cos(ang[ok]), pose[1] + r[ok] * np.sin(ang[ok])], axis=1)


@dataclass
class _World:
    people: tuple[Person, ...]
    scene: Scene


def make_world(n_people: int) -> _World:
    people = make_people(n_people)
    social = SocialScene(people, (), SocialConfig())
    return _World(people, Scene(points=scan_points(START, people), segments=np.zeros((0, 4)), social=social))


# --------------------------------------------------------------------------------------------------
# ours


def ours_nodes_per_s(world: _World, nodes: int, repeats: int, seed: int = 0) -> tuple[float, float]:
    """Median nodes/s of a fresh tree grown to ``nodes`` nodes, and the share of them within risk_max."""
    rates, safe = [], []
    cfg = PlannerConfig(node_budget=nodes, max_nodes=nodes + 64)
    for k in range(repeats):
        planner = RiskRRT(cfg, ChairConfig(), SocialConfig(), seed=seed + k)
        request = PlanRequest(0.0, START, (0.0, 0.0), GOAL, world.scene)
        t0 = time.perf_counter()
        res = planner.plan(request)
        rates.append(res.diagnostics.grown / (time.perf_counter() - t0))
        safe.append(float(np.mean(planner.node_risks()[1] <= cfg.risk_max)))
    return float(np.median(rates)), float(np.median(safe))


def ours_time_to_goal(world: _World, repeats: int, seed: int = 0) -> float:
    """Median wall time (s) until a node reaches the goal region (NaN if never within 20000 nodes)."""
    times = []
    cfg = PlannerConfig(node_budget=20000, max_nodes=20064, stop_at_goal=True)
    for k in range(repeats):
        planner = RiskRRT(cfg, ChairConfig(), SocialConfig(), seed=seed + k)
        t0 = time.perf_counter()
        res = planner.plan(PlanRequest(0.0, START, (0.0, 0.0), GOAL, world.scene))
        el = time.perf_counter() - t0
        times.append(el if res.status.value == "reached" else math.nan)
    return float(np.nanmedian(times)) if not np.isnan(times).all() else math.nan


def ours_cycles(n_people: int, cycles: int, budget: int = 500, seed: int = 0) -> FloatArray:
    """Wall times (s) of ``cycles`` planning cycles while the chair drives its plan at 5 Hz."""
    people = make_people(n_people)
    planner = RiskRRT(PlannerConfig(node_budget=budget), ChairConfig(), SocialConfig(), seed=seed)
    pose = START.copy()
    vel = (0.0, 0.0)
    out = np.empty(cycles)
    period = 0.2
    for k in range(cycles):
        t = k * period
        moved = tuple(Person(p.x + p.vx * t, p.y + p.vy * t, p.theta, p.vx, p.vy, p.id) for p in people)
        scene = Scene(points=scan_points(pose, moved), social=SocialScene(moved, (), SocialConfig()), stamp=t)
        t0 = time.perf_counter()
        res = planner.plan(PlanRequest(t, pose, vel, GOAL, scene))
        out[k] = time.perf_counter() - t0
        if res.path is not None:
            ref, v, w = res.path.reference(t + period)
            pose, vel = ref, (v, w)
        if math.hypot(pose[0] - GOAL[0], pose[1] - GOAL[1]) < 0.5:
            pose, vel = START.copy(), (0.0, 0.0)
    return out


# --------------------------------------------------------------------------------------------------
# the peer


class _OmplPeer:
    """OMPL control RRT with a Python validity checker and propagator (imports ``ompl`` lazily)."""

    def __init__(self, world: _World, goal_radius: float) -> None:
        from ompl import base as ob
        from ompl import control as oc

        self.ob, self.oc = ob, oc
        chair, social, cfg = ChairConfig(), SocialConfig(), PlannerConfig()
        self.radius = chair.footprint_radius
        kd = cKDTree(world.scene.points)
        people = np.array([[p.x, p.y] for p in world.people]).reshape(-1, 2)
        heading = np.array([p.theta for p in world.people])
        cos_h, sin_h = np.cos(heading), np.sin(heading)
        r, r_person = self.radius, self.radius + cfg.person_radius
        sf, sr, ss_ = social.sigma_front, social.sigma_rear, social.sigma_side
        tau = social.tau_s

        def valid(state: Any) -> bool:
            x, y = state.getX(), state.getY()
            d, _ = kd.query((x, y))
            if d <= r:
                return False
            if people.shape[0] == 0:
                return True
            dx = x - people[:, 0]
            dy = y - people[:, 1]
            if np.any(dx * dx + dy * dy < r_person * r_person):
                return False
            u = cos_h * dx + sin_h * dy
            w = -sin_h * dx + cos_h * dy
            su = np.where(u >= 0.0, sf, sr)
            f = np.exp(-(u * u / (2.0 * su * su) + w * w / (2.0 * ss_ * ss_)))
            return bool(f.max() < tau)

        def propagate(start: Any, control: Any, duration: float, result: Any) -> None:
            x, y, th = start.getX(), start.getY(), start.getYaw()
            v, om = control[0], control[1]
            half = 0.5 * om * duration
            chord = v * duration * (math.sin(half) / half if abs(half) > 1e-12 else 1.0)
            result.setX(x + chord * math.cos(th + half))
            result.setY(y + chord * math.sin(th + half))
            result.setYaw(math.atan2(math.sin(th + om * duration), math.cos(th + om * duration)))

        space = ob.SE2StateSpace()
        bounds = ob.RealVectorBounds(2)
        bounds.setLow(0, BOUNDS[0][0])
        bounds.setHigh(0, BOUNDS[0][1])
        bounds.setLow(1, BOUNDS[1][0])
        bounds.setHigh(1, BOUNDS[1][1])
        space.setBounds(bounds)
        cspace = oc.RealVectorControlSpace(space, 2)
        cb = ob.RealVectorBounds(2)
        cb.setLow(0, cfg.v_min)
        cb.setHigh(0, chair.v_max)
        cb.setLow(1, -chair.omega_max)
        cb.setHigh(1, chair.omega_max)
        cspace.setBounds(cb)
        self.setup = oc.SimpleSetup(cspace)
        self.setup.setStateValidityChecker(valid)
        self.setup.setStatePropagator(propagate)
        start = space.allocState()
        start.setX(float(START[0]))
        start.setY(float(START[1]))
        start.setYaw(float(START[2]))
        self.setup.setStartState(start)
        si = self.setup.getSpaceInformation()
        si.setPropagationStepSize(cfg.dt)
        si.setMinMaxControlDuration(1, 1)
        self.si = si
        gx, gy = float(GOAL[0]), float(GOAL[1])

        class _Region(ob.GoalRegion):  # type: ignore[misc]
            def __init__(self, si_: Any) -> None:
                super().__init__(si_)
                self.setThreshold(goal_radius)

            def distanceGoal(self, state: Any) -> float:
                return math.hypot(state.getX() - gx, state.getY() - gy)

        self.goal = _Region(si)
        self.setup.setGoal(self.goal)
        self.planner = oc.RRT(si)
        self.setup.setPlanner(self.planner)

    def grow(self, seconds: float) -> tuple[int, float, bool]:
        """Solve for ``seconds``: (vertices, elapsed s, solved)."""
        self.setup.clear()
        t0 = time.perf_counter()
        solved = self.setup.solve(seconds)
        el = time.perf_counter() - t0
        data = self.ob.PlannerData(self.si)
        self.planner.getPlannerData(data)
        return int(data.numVertices()), el, bool(self.setup.haveExactSolutionPath()) and bool(solved)


def _quiet_ompl() -> None:
    try:
        from ompl import util as ou

        ou.setLogLevel(ou.LOG_WARN)
    except (ImportError, AttributeError):
        pass


def peer_nodes_per_s(world: _World, seconds: float) -> float:
    """OMPL's vertices per second growing toward an unreachable goal for ``seconds``."""
    peer = _OmplPeer(world, goal_radius=1e-9)
    n, el, _ = peer.grow(seconds)
    return n / el


def peer_time_to_goal(world: _World, repeats: int, limit_s: float) -> float:
    times = []
    for _ in range(repeats):
        peer = _OmplPeer(world, goal_radius=PlannerConfig().goal_tolerance)
        _, el, solved = peer.grow(limit_s)
        times.append(el if solved else math.nan)
    return float(np.nanmedian(times)) if not np.isnan(times).all() else math.nan


# --------------------------------------------------------------------------------------------------


def _pin_one_core() -> bool:
    try:
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    except (AttributeError, OSError):
        return False
    return True


def run(quick: bool = False) -> dict[str, Any]:
    pinned = _pin_one_core()
    _quiet_ompl()
    nodes = 1500 if quick else 5000
    repeats = 1 if quick else 5
    peer_seconds = 0.3 if quick else 1.0
    world10 = make_world(10)
    # Interleaved rounds, best of each side: the machine's load moves both by tens of percent.
    ours_rates, peer_rates, safe = [], [], []
    for k in range(repeats):
        r, sh = ours_nodes_per_s(world10, nodes, 1, seed=k)
        ours_rates.append(r)
        safe.append(sh)
        peer_rates.append(peer_nodes_per_s(world10, peer_seconds))
    ours_rate, peer_rate, ours_safe = max(ours_rates), max(peer_rates), float(np.median(safe))
    cycles = ours_cycles(10, 20 if quick else 150)
    scaling = []
    for n in (0, 10, 50, 200):
        if quick and n == 200:
            continue
        w = world10 if n == 10 else make_world(n)
        c = ours_cycles(n, 10 if quick else 40)
        o_rate, _ = (ours_rate, ours_safe) if n == 10 else ours_nodes_per_s(w, nodes, 1)
        p_rate = peer_rate if n == 10 else peer_nodes_per_s(w, peer_seconds / 2)
        scaling.append(
            {
                "people": n,
                "ours_cycle_ms_p50": float(np.percentile(c, 50) * 1e3),
                "ours_cycle_ms_p99": float(np.percentile(c, 99) * 1e3),
                "ours_nodes_per_s": o_rate,
                "peer_nodes_per_s": p_rate,
                "ratio": o_rate / p_rate,
            }
        )
    # Time to a first path into the goal region: in the static world both planners solve the same
    # problem; with 10 people ours also respects their predicted motion, OMPL's checker only their
    # present positions.
    world0 = make_world(0)
    limit = 2.0 if quick else 10.0
    ours_ttg0 = ours_time_to_goal(world0, repeats)
    peer_ttg0 = peer_time_to_goal(world0, repeats, limit)
    ours_ttg = ours_time_to_goal(world10, repeats)
    peer_ttg = peer_time_to_goal(world10, repeats, limit)
    return {
        "benchmark": "planner",
        "world": (
            "corridor (2.4 m) turning right into a hallway; 683-beam scan; "
            "start 1.5 m before the corner, goal 3 m into the hallway"
        ),
        "people": 10,
        "ours_nodes_per_s": ours_rate,
        "ours_nodes_per_s_rounds": ours_rates,
        "ours_share_within_risk_max": ours_safe,
        "peer_nodes_per_s": peer_rate,
        "peer_nodes_per_s_rounds": peer_rates,
        "ratio": ours_rate / peer_rate,
        "ours_time_to_goal_s": ours_ttg,
        "peer_time_to_goal_s": peer_ttg,
        "time_to_goal_ratio": peer_ttg / ours_ttg if ours_ttg > 0 else math.nan,
        "ours_time_to_goal_static_s": ours_ttg0,
        "peer_time_to_goal_static_s": peer_ttg0,
        "time_to_goal_static_ratio": peer_ttg0 / ours_ttg0 if ours_ttg0 > 0 else math.nan,
        "cycle_nodes": 500,
        "cycle_p50_ms": float(np.percentile(cycles, 50) * 1e3),
        "cycle_p99_ms": float(np.percentile(cycles, 99) * 1e3),
        "cycles": int(cycles.size),
        "scaling": scaling,
        "targets": {"ratio_min": 2.0, "cycle_p99_ms_max": 50.0},
        "pinned_to_one_core": pinned,
        "peer": "ompl control.RRT (Python validity checker and propagator)",
        "machine": machine(),
    }


def render(r: dict[str, Any]) -> str:
    rows = [
        ("nodes / s (10 people)", f"{r['ours_nodes_per_s']:.0f}", f"{r['peer_nodes_per_s']:.0f}", f"{r['ratio']:.2f}"),
        (
            "time to goal region, no people [s]",
            f"{r['ours_time_to_goal_static_s']:.3f}",
            f"{r['peer_time_to_goal_static_s']:.3f}",
            f"{r['time_to_goal_static_ratio']:.2f}",
        ),
        (
            "time to goal region, 10 people [s]",
            f"{r['ours_time_to_goal_s']:.3f}",
            f"{r['peer_time_to_goal_s']:.3f}",
            f"{r['time_to_goal_ratio']:.2f}",
        ),
    ]
    out = [table(rows, ("", "ours (RiskRRT)", "peer (OMPL RRT)", "ratio"))]
    out.append(
        "(time to goal: nan = not reached; with people ours plans against their predicted motion, "
        "OMPL's checker sees them standing still)"
    )
    out.append(
        f"500-node cycle while driving, 10 people: p50 {r['cycle_p50_ms']:.1f} ms, "
        f"p99 {r['cycle_p99_ms']:.1f} ms over {r['cycles']} cycles (target p99 < 50 ms)"
    )
    srows = [
        (
            str(s["people"]),
            f"{s['ours_cycle_ms_p50']:.1f}",
            f"{s['ours_cycle_ms_p99']:.1f}",
            f"{s['ours_nodes_per_s']:.0f}",
            f"{s['peer_nodes_per_s']:.0f}",
            f"{s['ratio']:.2f}",
        )
        for s in r["scaling"]
    ]
    out.append(table(srows, ("people", "cycle p50 [ms]", "cycle p99 [ms]", "ours nodes/s", "peer nodes/s", "ratio")))
    verdict = "met" if r["ratio"] >= 2.0 and r["cycle_p99_ms"] < 50.0 else "NOT met"
    out.append(f"targets (ratio >= 2, cycle p99 < 50 ms): {verdict}")
    return "\n".join(out)


__all__ = ["GOAL", "START", "WALLS", "make_people", "make_world", "render", "run", "scan_points"]
