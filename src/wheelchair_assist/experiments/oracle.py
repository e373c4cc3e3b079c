"""Could anyone have got through? An omniscient reachability check of a scene (issue 19).

``wheelchair-assist oracle`` asks of a scene what no local planner can know: with every person's
future known, is there any way from the chair's start to its goal within the timeout? People replayed
from a recording do not react to the chair, so their future is the recording's and the answer is
exact; people that do react (reactive replay, simulated walkers) are moved as if the chair were absent,
and the answer is marked approximate.

The chair is a disc (its footprint's bounding radius) on a grid whose cell it crosses in one step at
``speed`` m/s, in any of the 8 directions (so up to 1.41 times that diagonally), with no acceleration
limit and no turning: an optimistic chair. "No way" then means that no chair of that size and speed
gets through; "a way" bounds what a planner could have done. Two answers are given: with no contact at
all (``arrival_s``), and with people allowed to walk into the chair while it waits (``arrival_waiting_s``:
a suffered contact, which DESIGN 12 does not count against the chair).

The kernels (:func:`disc_mask`, :func:`stamp_discs`, :func:`reach`) work on boolean grids indexed
``[i, j]`` for the cell centred at ``origin + cell * (i, j)``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, fields
from typing import Any

import numpy as np
from scipy.ndimage import binary_dilation

from ..geometry import FloatArray, integrate_arc, point_segment_distances
from ..planning import PlanRequest
from ..planning import Scene as PlanScene
from ..planning.lattice import LatticeConfig, SpaceTimeLattice
from ..sim.episode import Episode
from ..sim.people import ChairAgent
from ..sim.world import World
from ..social import Person, SocialScene
from .batch import run_trial

#: The 8-neighbourhood and the cell itself: one step of the grid chair.
_MOVES = np.ones((3, 3), dtype=bool)


def disc_mask(radius: float, cell: float) -> np.ndarray:
    """Boolean ``(2k + 1, 2k + 1)`` mask of the cells whose centre is closer than ``radius`` (m) to the
    centre cell, for cells of ``cell`` m."""
    if not (radius > 0.0 and cell > 0.0):
        raise ValueError(f"radius ({radius}) and cell ({cell}) must be > 0")
    k = math.ceil(radius / cell)
    off = np.arange(-k, k + 1)
    di, dj = np.meshgrid(off, off, indexing="ij")
    return np.asarray(np.hypot(di, dj) * cell < radius)


def stamp_discs(
    shape: tuple[int, int], origin: FloatArray, cell: float, centres: FloatArray, mask: np.ndarray
) -> np.ndarray:
    """Boolean grid of ``shape``: True where ``mask`` (from :func:`disc_mask`) centred at the cell
    nearest each of ``centres (K, 2)`` (m) covers it."""
    occ = np.zeros(shape, dtype=bool)
    c = np.asarray(centres, dtype=float).reshape(-1, 2)
    if c.shape[0] == 0:
        return occ
    k = mask.shape[0] // 2
    ij = np.round((c - np.asarray(origin, dtype=float).reshape(1, 2)) / cell).astype(np.int64)
    for i, j in ij:
        i0, j0 = int(i) - k, int(j) - k
        a0, a1 = max(0, i0), min(shape[0], i0 + mask.shape[0])
        b0, b1 = max(0, j0), min(shape[1], j0 + mask.shape[1])
        if a0 < a1 and b0 < b1:
            occ[a0:a1, b0:b1] |= mask[a0 - i0 : a1 - i0, b0 - j0 : b1 - j0]
    return occ


@dataclass(frozen=True)
class Reach:
    """When the goal was first reached (in steps; None: never), with no contact and with waiting allowed."""

    strict: int | None
    waiting: int | None


def reach(
    free: Iterable[np.ndarray],
    static: np.ndarray,
    start: tuple[int, int],
    goal: np.ndarray,
    steps: int,
    history: list[np.ndarray] | None = None,
) -> Reach:
    """Time-expanded reachability on a grid.

    ``free`` yields, for steps 1, 2, ..., the cells free at that step (boolean grids of ``static``'s
    shape); ``static`` the cells free of walls; ``start`` the start cell (reached at step 0); ``goal``
    the goal cells. Each step a reached cell reaches its 8 neighbours and itself where they are free.
    With waiting allowed, a reached cell off the walls also stays reached when a person covers it (they
    walk into the waiting chair). At most ``steps`` steps; stops once both answers are known. A
    ``history`` list gets the cells reached with no contact at each step from 0 (for :func:`backtrack`).
    """
    strict = np.zeros(static.shape, dtype=bool)
    strict[start] = True
    waiting = strict.copy()
    found: dict[str, int] = {}
    if history is not None:
        history.append(strict.copy())
    if goal[start]:
        return Reach(0, 0)
    for k, here in enumerate(free, start=1):
        if k > steps:
            break
        if "strict" not in found and strict.any():
            strict = binary_dilation(strict, _MOVES) & here
            if history is not None:
                history.append(strict.copy())
            if (strict & goal).any():
                found["strict"] = k
        if "waiting" not in found:
            waiting = (binary_dilation(waiting, _MOVES) & here) | (waiting & static)
            if (waiting & goal).any():
                found["waiting"] = k
        # Waiting never loses a cell, so it runs until found; the strict search ends once found or caught.
        if "waiting" in found and ("strict" in found or not strict.any()):
            break
    return Reach(found.get("strict"), found.get("waiting"))


def backtrack(history: Sequence[np.ndarray], goal: np.ndarray) -> list[tuple[int, int]]:
    """The cells ``[(i, j)]`` of one way with no contact, step 0 to the last of ``history`` (the grids
    :func:`reach` kept, the last one touching ``goal``): from a goal cell reached last, each step back to
    a neighbour (or the cell itself) reached one step earlier."""
    last = np.argwhere(history[-1] & goal)
    if last.shape[0] == 0:
        raise ValueError("the last grid of the history reaches no goal cell")
    i, j = (int(v) for v in last[0])
    cells = [(i, j)]
    for grid in reversed(history[:-1]):
        a0, b0 = max(0, i - 1), max(0, j - 1)
        near = np.argwhere(grid[a0 : i + 2, b0 : j + 2])
        # Prefer staying (a wait), then the straightest move: the way drawn is one of many.
        order = np.argsort(np.hypot(near[:, 0] + a0 - i, near[:, 1] + b0 - j), kind="stable")
        i, j = int(near[order[0], 0]) + a0, int(near[order[0], 1]) + b0
        cells.append((i, j))
    return cells[::-1]


@dataclass(frozen=True, eq=False)
class OracleResult:
    """The answer for one scene: arrival times (s; None: no way within the timeout) at ``speed`` (m/s) on
    cells of ``cell`` m, the timeout (s), the straight-line distance start-goal (m), whether the
    people's future was exact (none of them reacts to the chair), and one way with no contact, ``way
    (K, 3)``: time (s), x, y (m) each step (None without one)."""

    scene: str
    speed: float
    cell: float
    arrival_s: float | None
    arrival_waiting_s: float | None
    timeout_s: float
    straight_line_m: float
    exact: bool
    way: FloatArray | None = None

    def as_dict(self) -> dict[str, Any]:
        return _as_dict(self, "way")


def _as_dict(result: Any, array: str) -> dict[str, Any]:
    """A result's fields in order, its ``array`` field (time, x, y rows) rounded to the mm as a list."""
    row = {f.name: getattr(result, f.name) for f in fields(result)}
    value = row[array]
    row[array] = None if value is None else np.round(value, 3).tolist()
    return row


def _grid_step(world: World, speed: float, max_cell: float) -> tuple[int, float]:
    """The grid chair's step: how many of the world's steps it takes to cross a cell at ``speed`` m/s,
    and that cell (m), at most ``max_cell``."""
    if not speed > 0.0 or not math.isfinite(speed):
        raise ValueError(f"speed must be a finite number > 0 m/s, got {speed!r}")
    sub = max(1, math.floor(max_cell / (speed * world.dt) + 1e-9))
    return sub, speed * world.dt * sub


def people_exact(world: World) -> bool:
    """True when no person reacts to the chair (plain replay, no simulated people): their future is known."""
    return not world.replay.reactive and len(world.people) == 0


def oracle(world: World, seed: int, speed: float = 0.4, *, max_cell: float = 0.1, margin: float = 4.0) -> OracleResult:
    """Is there a way from ``world``'s start to its goal within its timeout for a disc chair at ``speed``
    (m/s), the people moving as in the trial of ``seed`` (module docstring)?

    The cell is what the chair crosses in a whole number of the world's steps at ``speed``, at most
    ``max_cell`` m; the grid covers the start and the goal with ``margin`` m round them, inside the walls'
    extent.
    """
    sub, cell = _grid_step(world, speed, max_cell)
    dt = world.dt
    ep = Episode(world, "none")
    ep.reset(seed)
    r_chair = ep.footprint.bounding_radius
    r_person = world.social_force.person_radius
    start = np.asarray(world.chair_start[:2], dtype=float)
    goal = np.asarray(world.chair_goal[:2], dtype=float)
    segs = np.asarray(world.walls.segments, dtype=float).reshape(-1, 4)
    lo, hi = np.minimum(start, goal) - margin, np.maximum(start, goal) + margin
    if segs.shape[0]:
        ends = segs.reshape(-1, 2)
        lo, hi = np.maximum(lo, ends.min(axis=0) - cell), np.minimum(hi, ends.max(axis=0) + cell)
    shape = (math.ceil((hi[0] - lo[0]) / cell) + 1, math.ceil((hi[1] - lo[1]) / cell) + 1)
    ii, jj = np.meshgrid(np.arange(shape[0]), np.arange(shape[1]), indexing="ij")
    centres = np.column_stack([lo[0] + cell * ii.ravel(), lo[1] + cell * jj.ravel()])
    static = np.ones(shape, dtype=bool)
    if segs.shape[0]:
        static = (point_segment_distances(centres, segs).min(axis=1) > r_chair).reshape(shape)
    goal_cells = (np.hypot(centres[:, 0] - goal[0], centres[:, 1] - goal[1]) <= world.goal_tolerance).reshape(shape)
    s_ij = (int(np.clip(round((start[0] - lo[0]) / cell), 0, shape[0] - 1)),
            int(np.clip(round((start[1] - lo[1]) / cell), 0, shape[1] - 1)))  # fmt: skip
    static[s_ij] = True  # the start is where the chair is, whatever the grid's rounding
    mask = disc_mask(r_chair + r_person, cell)
    steps = math.floor(world.sim.timeout / (sub * dt))

    # A person and the chair must not swap cells between two frames: what they close in a step stays
    # below a person's disc's width (about 5 m/s at the plans' pace; checked on every frame).
    bound = 2.0 * (r_chair + r_person) - 2.0 * cell

    def frames() -> Iterable[np.ndarray]:
        prev = ep.people.snapshot()
        for _ in range(steps):
            for _ in range(sub):
                ep.people.step(dt, None)
            snap = ep.people.snapshot()
            both = np.logical_and(prev.present, snap.present)
            if both.any() and float(np.hypot(*(snap.xy[both] - prev.xy[both]).T).max()) > bound:
                raise ValueError(f"{world.name}: a person moves over {bound:.2f} m in {sub * dt:.2f} s; lower max_cell")
            prev = snap
            yield static & ~stamp_discs(shape, lo, cell, snap.xy[snap.present], mask)

    history: list[np.ndarray] = []
    got = reach(frames(), static, s_ij, goal_cells, steps, history)
    step_s = sub * dt
    way = None
    if got.strict is not None:
        cells = np.asarray(backtrack(history[: got.strict + 1], goal_cells), dtype=float)
        t = step_s * np.arange(cells.shape[0], dtype=float)
        way = np.column_stack([t, lo[0] + cell * cells[:, 0], lo[1] + cell * cells[:, 1]])
    return OracleResult(
        scene=world.name,
        speed=speed,
        cell=cell,
        arrival_s=None if got.strict is None else got.strict * step_s,
        arrival_waiting_s=None if got.waiting is None else got.waiting * step_s,
        timeout_s=world.sim.timeout,
        straight_line_m=float(np.hypot(*(goal - start))),
        exact=people_exact(world),
        way=way,
    )


@dataclass(frozen=True, eq=False)
class PredictiveResult:
    """A receding-horizon grid chair that knows only what the assistant knows (:func:`predictive_oracle`):
    its arrival (s; None: not within the timeout), its contacts with people (each start of an overlap)
    and those of them it caused (moving toward the person at over 0.05 m/s, DESIGN 12), and its track
    ``(K, 3)``: time (s), x, y (m)."""

    scene: str
    speed: float
    cell: float
    margin: float
    horizon: float
    arrival_s: float | None
    contacts: int
    caused: int
    timeout_s: float
    exact: bool
    track: FloatArray

    def as_dict(self) -> dict[str, Any]:
        return _as_dict(self, "track")


#: A contact is caused when the chair closes on the person faster than this (m/s; DESIGN 12's rule).
_CAUSED_SPEED = 0.05


def predictive_oracle(
    world: World,
    seed: int,
    speed: float = 0.4,
    *,
    margin: float = 0.2,
    horizon: float = 10.0,
    window: float = 6.0,
    max_cell: float = 0.1,
) -> PredictiveResult:
    """Could a planner that knows only what ours knows have got through? The grid chair of
    :func:`oracle` (a disc at ``speed`` m/s, 8 directions, no turning or acceleration limits) replans
    every grid step on a ``2 window`` m square round itself, with each person at their position now
    moving on at their velocity now (the constant-velocity prediction the assistant plans on) and kept
    ``margin`` m off the chair, over ``horizon`` s; it takes the first step of the way to the goal, or,
    with none within the horizon, of the way to the reached cell nearest the goal (waiting when nothing
    is reached). The people then move as they really do (people who react see the chair), and contacts
    are counted against their real positions. Walls are known exactly."""
    sub, cell = _grid_step(world, speed, max_cell)
    if not (margin >= 0.0 and horizon > 0.0 and window > 0.0):
        raise ValueError(f"margin ({margin}) must be >= 0, horizon ({horizon}) and window ({window}) > 0")
    dt = world.dt
    tau = sub * dt
    ep = Episode(world, "none")
    ep.reset(seed)
    r_chair = ep.footprint.bounding_radius
    r_person = world.social_force.person_radius
    goal = np.asarray(world.chair_goal[:2], dtype=float)
    pos = np.asarray(world.chair_start[:2], dtype=float).copy()
    segs = np.asarray(world.walls.segments, dtype=float).reshape(-1, 4)
    half = math.ceil(window / cell)
    n = 2 * half + 1
    ii, jj = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    offsets = cell * np.column_stack([ii.ravel() - half, jj.ravel() - half])
    centre = (half, half)
    # Walls farther than the window's corner plus the chair's radius leave every cell free: not measured.
    reach_walls = math.sqrt(2.0) * half * cell + r_chair + cell
    mask = disc_mask(r_chair + r_person + margin, cell)
    layers = max(1, math.floor(horizon / tau))
    timeout = world.sim.timeout
    t, steps, contacts, caused = 0.0, 0, 0, 0
    touching: set[int] = set()
    track = [(0.0, float(pos[0]), float(pos[1]))]
    arrival: float | None = None
    while t < timeout - 1e-9:
        if math.hypot(*(goal - pos)) <= world.goal_tolerance:
            arrival = t
            break
        snap = ep.people.snapshot()
        here = snap.present.astype(bool)
        origin = pos - half * cell
        cells_xy = pos + offsets
        static = np.ones((n, n), dtype=bool)
        near = segs[point_segment_distances(pos[None, :], segs)[0] <= reach_walls] if segs.shape[0] else segs
        if near.shape[0]:
            static = (point_segment_distances(cells_xy, near).min(axis=1) > r_chair).reshape(n, n)
        static[centre] = True  # the chair is where it is
        to_goal = np.hypot(cells_xy[:, 0] - goal[0], cells_xy[:, 1] - goal[1]).reshape(n, n)
        goal_cells = to_goal <= world.goal_tolerance
        if not goal_cells.any():  # the goal beyond the window: its cells nearest the goal
            goal_cells = to_goal <= to_goal.min() + cell
        history: list[np.ndarray] = []
        frames = _predicted_frames(static, origin, cell, snap.xy[here], snap.vel[here], tau, layers, mask)
        got = reach(frames, static, centre, goal_cells, layers, history)
        step = np.zeros(2)
        if got.strict is not None:
            way = backtrack(history[: got.strict + 1], goal_cells)
        else:
            last = max((k for k, h in enumerate(history) if h.any()), default=0)
            nearest = np.where(history[last], to_goal, np.inf)
            end = np.zeros((n, n), dtype=bool)
            end[np.unravel_index(int(np.argmin(nearest)), nearest.shape)] = True
            way = backtrack(history[: last + 1], end)
        if len(way) > 1:
            step = cell * (np.asarray(way[1], dtype=float) - np.asarray(centre, dtype=float))
        vel_chair = step / tau
        for _ in range(sub):
            ep.people.step(dt, ChairAgent(pos.copy(), vel_chair, r_chair))
            pos = pos + vel_chair * dt
        steps += 1
        t = steps * tau
        track.append((t, float(pos[0]), float(pos[1])))
        new, new_caused, touching = _contacts(ep, pos, vel_chair, r_chair + r_person, touching)
        contacts, caused = contacts + new, caused + new_caused
    return PredictiveResult(
        scene=world.name, speed=speed, cell=cell, margin=margin, horizon=horizon, arrival_s=arrival,
        contacts=contacts, caused=int(caused), timeout_s=timeout, exact=people_exact(world),
        track=np.asarray(track, dtype=float),
    )  # fmt: skip


def _contacts(
    ep: Episode, pos: FloatArray, vel_chair: FloatArray, reach: float, touching: set[int]
) -> tuple[int, int, set[int]]:
    """The contacts begun this step between the chair at ``pos (2,)`` moving at ``vel_chair (2,)`` (m/s)
    and the people of ``ep`` (centres nearer than ``reach`` m; those in ``touching`` already were), how
    many of them it caused (closing on the person at over :data:`_CAUSED_SPEED`), and who touches now."""
    snap = ep.people.snapshot()
    here = snap.present.astype(bool)
    ids = snap.ids[here]
    rel = snap.xy[here] - pos
    dist = np.hypot(rel[:, 0], rel[:, 1])
    inside = np.flatnonzero(dist < reach)
    contacts = caused = 0
    for k in inside:
        if int(ids[k]) in touching:
            continue
        contacts += 1
        closing = float(vel_chair @ rel[k]) / max(float(dist[k]), 1e-9)
        caused += closing > _CAUSED_SPEED
    return contacts, caused, {int(i) for i in ids[inside]}


def kinematic_oracle(
    world: World,
    seed: int,
    speed: float = 0.4,
    *,
    replan: float = 0.5,
    lattice: LatticeConfig | None = None,
) -> PredictiveResult:
    """The predictive chair with the real chair's motions: what :func:`predictive_oracle` asks, answered
    by a unicycle under the chair's speed, turn-rate and acceleration limits that plans with the
    space-time lattice (:class:`~wheelchair_assist.planning.lattice.SpaceTimeLattice`, top speed
    ``speed`` m/s) toward the scene's goal every ``replan`` s, knowing each person's position and
    velocity then, and follows the plan's controls exactly until the next; with no plan it brakes to a
    stop. No guard, no user: only the planner's own margins keep it off people. People move as they
    really do (reactive ones see the chair); contacts and caused contacts are counted as in
    :func:`predictive_oracle`. Its ``cell`` is 0 and ``margin`` and ``horizon`` the lattice's."""
    if not (speed > 0.0 and replan > 0.0):
        raise ValueError(f"speed ({speed}) and replan ({replan}) must be > 0")
    lc = lattice if lattice is not None else LatticeConfig()
    dt = world.dt
    sub = max(1, round(replan / dt))
    ep = Episode(world, "none")
    ep.reset(seed)
    chair = ep.assistant.config.chair
    planner_cfg = dataclasses.replace(ep.assistant.config.planner, v_max=speed)
    planner = SpaceTimeLattice(lc, planner_cfg, chair, ep.assistant.config.social)
    r_chair = ep.footprint.bounding_radius
    r_person = world.social_force.person_radius
    goal = np.asarray(world.chair_goal, dtype=float)
    pose = np.asarray(world.chair_start, dtype=float).copy()
    segs = np.asarray(world.walls.segments, dtype=float).reshape(-1, 4)
    v, w = 0.0, 0.0
    timeout = world.sim.timeout
    t, contacts, caused = 0.0, 0, 0
    touching: set[int] = set()
    track = [(0.0, float(pose[0]), float(pose[1]))]
    arrival: float | None = None
    k = 0
    while t < timeout - 1e-9:
        if math.hypot(*(goal[:2] - pose[:2])) <= world.goal_tolerance:
            arrival = t
            break
        snap = ep.people.snapshot()
        here = np.flatnonzero(snap.present.astype(bool))
        people = tuple(
            Person(float(snap.xy[i, 0]), float(snap.xy[i, 1]), math.atan2(snap.vel[i, 1], snap.vel[i, 0]),
                   float(snap.vel[i, 0]), float(snap.vel[i, 1]), int(snap.ids[i]))
            for i in here
        )  # fmt: skip
        scene = PlanScene(segments=segs, social=SocialScene(people), stamp=t)
        result = planner.plan(PlanRequest(t, pose.copy(), (v, w), goal, scene))
        path = result.path
        for _ in range(sub):
            if path is not None:
                _, v, w = path.reference(t)
            else:  # no plan: brake to a stop
                v = math.copysign(max(0.0, abs(v) - chair.a_brake * dt), v)
                w = math.copysign(max(0.0, abs(w) - chair.alpha_brake * dt), w)
            vel_chair = v * np.array([math.cos(pose[2]), math.sin(pose[2])])
            ep.people.step(dt, ChairAgent(pose[:2].copy(), vel_chair, r_chair))
            pose = np.asarray(integrate_arc(pose, v, w, dt), dtype=float)
            k += 1
            t = k * dt
            track.append((t, float(pose[0]), float(pose[1])))
            moving = v * np.array([math.cos(pose[2]), math.sin(pose[2])])  # along the heading reached
            new, new_caused, touching = _contacts(ep, pose[:2], moving, r_chair + r_person, touching)
            contacts, caused = contacts + new, caused + new_caused
            if math.hypot(*(goal[:2] - pose[:2])) <= world.goal_tolerance or t >= timeout - 1e-9:
                break
    return PredictiveResult(
        scene=world.name, speed=speed, cell=0.0, margin=lc.margin, horizon=lc.layers * lc.step,
        arrival_s=arrival, contacts=contacts, caused=int(caused), timeout_s=timeout,
        exact=people_exact(world), track=np.asarray(track, dtype=float),
    )  # fmt: skip


def _predicted_frames(
    static: np.ndarray,
    origin: FloatArray,
    cell: float,
    xy: FloatArray,
    vel: FloatArray,
    tau: float,
    layers: int,
    mask: np.ndarray,
) -> Iterable[np.ndarray]:
    """The cells free at steps 1..``layers`` of ``tau`` s: off the walls (``static``) and off each person's
    ``mask`` at their position ``xy (P, 2)`` moved on at their velocity ``vel (P, 2)``."""
    for k in range(1, layers + 1):
        yield static & ~stamp_discs((static.shape[0], static.shape[1]), origin, cell, xy + k * tau * vel, mask)


def predictive_markdown(rows: Sequence[tuple[str, str, PredictiveResult]]) -> str:
    """A table of predictive-oracle answers, one row per ``(scene, note, result)``."""
    lines = [
        "| scene | trial | speed | margin | horizon | arrival | contacts (caused) | timeout | people |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for scene, note, r in rows:
        people = "replayed" if r.exact else "they react"
        arrival = "none" if r.arrival_s is None else f"{r.arrival_s:.1f} s"
        lines.append(
            f"| {scene} | {note} | {r.speed:g} m/s | {r.margin:g} m | {r.horizon:g} s | {arrival} | "
            f"{r.contacts} ({r.caused}) | {r.timeout_s:.0f} s | {people} |"
        )
    return "\n".join(lines) + "\n"


def trial_tracks(world: World, policy: str, seed: int) -> tuple[FloatArray, list[FloatArray]]:
    """The chair's path ``(N, 2)`` in the trial of ``seed`` under ``policy``, and each person's track
    ``(T_k, 2)`` (m) while present, for drawing beside the oracle's way."""
    tr = run_trial(world, policy, None, None, 0, seed, keep_trace=True).trace
    assert tr is not None  # kept: keep_trace
    xy = np.column_stack([tr.columns["x"], tr.columns["y"]])
    if not tr.people_xy:
        return xy, []
    people = np.stack(tr.people_xy)
    present = np.stack(tr.people_present).astype(bool)
    tracks = [people[present[:, k], k] for k in range(people.shape[1])]
    return xy, [t for t in tracks if t.shape[0]]


def oracle_markdown(rows: Sequence[tuple[str, str, OracleResult]]) -> str:
    """A table of oracle answers, one row per ``(scene, note, result)``."""

    def t(v: float | None) -> str:
        return "no way" if v is None else f"{v:.1f} s"

    lines = [
        "| scene | trial | straight line | speed | no contact | waiting allowed | timeout | people |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for scene, note, r in rows:
        people = "exact (replayed)" if r.exact else "approximate (they react)"
        lines.append(
            f"| {scene} | {note} | {r.straight_line_m:.1f} m | {r.speed:g} m/s | {t(r.arrival_s)} | "
            f"{t(r.arrival_waiting_s)} | {r.timeout_s:.0f} s | {people} |"
        )
    return "\n".join(lines) + "\n"


__all__ = [
    "OracleResult",
    "PredictiveResult",
    "Reach",
    "backtrack",
    "disc_mask",
    "oracle",
    "oracle_markdown",
    "people_exact",
    "predictive_markdown",
    "predictive_oracle",
    "reach",
    "stamp_discs",
    "trial_tracks",
]
