"""The scenario loader: where scenario and data files are found, and :func:`load_scenario`, which reads a
YAML file (or a shipped scenario by name) through the schema (:mod:`.schema`) into a world (:mod:`.world`).

Every error names the file, the key and what was expected.
"""

from __future__ import annotations

import math
import os
from importlib import resources
from pathlib import Path

import numpy as np

from ..config import ConfigError, from_mapping, read_yaml
from ..geometry import FloatArray
from ..io import DataFormatError, read_groups, read_trajectories
from .people import ReplayTracks
from .schema import ReplaySpec, ScenarioSpec
from .world import ReplayedPeople, World, build_world, control_clock

DATA_ENV = "WHEELCHAIR_ASSIST_DATA"


def shipped_scenarios() -> list[str]:
    """Names of the scenario files shipped in the package."""
    root = resources.files("wheelchair_assist") / "scenarios"
    return sorted(p.name[: -len(".yaml")] for p in root.iterdir() if p.name.endswith(".yaml"))


def scenario_path(name_or_path: str | Path) -> Path:
    """A scenario file: an existing path, or the name of a shipped scenario (``corridor_group``)."""
    p = Path(name_or_path)
    if p.is_file():
        return p
    root = resources.files("wheelchair_assist") / "scenarios"
    candidate = root / f"{name_or_path}.yaml"
    if candidate.is_file():
        return Path(str(candidate))
    known = ", ".join(shipped_scenarios())
    raise ConfigError(f"{name_or_path}: no such scenario file (shipped scenarios: {known})")


def resolve_data_file(name: str, scenario: Path, data_dir: Path | None, source: str, key: str) -> Path:
    """Find a data file named in a scenario (see :class:`~.schema.ReplaySpec`); errors list where it looked."""
    rel = Path(name)
    if rel.is_absolute():
        places = [rel]
    else:
        places = [scenario.parent / rel]
        if data_dir is not None:
            places.append(Path(data_dir) / rel)
        env = os.environ.get(DATA_ENV)
        if env:
            places.append(Path(env) / rel)
        for anc in [*scenario.resolve().parents, *Path.cwd().resolve().parents, Path.cwd().resolve()]:
            places.append(anc / "shared" / "data" / rel)
    for p in places:
        if p.is_file():
            return p
    shown = "; ".join(str(p) for p in places[:4]) + ("; ..." if len(places) > 4 else "")
    raise ConfigError(
        f"{source}: {key}: data file {name!r} not found (looked in {shown}); pass --data-dir DIR or set {DATA_ENV}",
        key,
    )


def read_replay(
    spec: ReplaySpec, scenario: Path, data_dir: Path | None, source: str, dt: float, steps: int
) -> ReplayedPeople:
    """The people of a scenario's ``replay`` for a trial of ``steps`` control periods of ``dt`` s: the
    recording from ``spec.start`` on, transformed, cut to the region, resampled to the control step."""
    path = resolve_data_file(spec.file, scenario, data_dir, source, "replay.file")
    try:
        rec = read_trajectories(path, spec.frame_period)
    except DataFormatError as exc:
        raise ConfigError(f"{source}: replay.file: {exc}", "replay.file") from None
    # Rows only up to just past the recording's end: later steps reuse the last row (everyone absent), so a
    # long timeout costs no memory.
    rows = min(steps, max(0, math.ceil((rec.span[1] - spec.start) / dt) + 1))
    times: FloatArray = spec.start + dt * np.arange(rows + 1, dtype=float)
    th = math.radians(spec.rotate_deg)
    rot = np.array([[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]])
    shift = np.asarray(spec.shift, dtype=float)
    ids, xys, vels = [], [], []
    for pid in rec.ids:
        tr = rec.tracks[pid]
        if tr.end < times[0] or tr.start > times[-1]:
            continue
        xy = recorded = tr.position(times) @ rot.T + shift
        vel = recorded_vel = tr.velocity(times) @ rot.T
        if spec.region is not None:
            x0, y0, x1, y1 = spec.region
            inside = (xy[:, 0] >= x0) & (xy[:, 0] <= x1) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)
            xy = np.where(inside[:, None], xy, np.nan)
        present = np.isfinite(xy).all(axis=1)
        if not present.any():
            continue
        vel = np.where(present[:, None], vel, np.nan)
        xy, vel = walk_in(xy, vel, round(spec.walk_in / dt), dt, recorded, recorded_vel)
        xy, vel = walk_out(xy, vel, round(spec.walk_out / dt), dt, recorded, recorded_vel)
        ids.append(pid + spec.id_offset)
        xys.append(xy)
        vels.append(vel)
    if not ids:
        return ReplayedPeople(ReplayTracks.empty(rows + 1))
    tracks = ReplayTracks(
        np.array(ids, dtype=np.int64), np.stack(xys, axis=1), np.stack(vels, axis=1), reactive=spec.reactive
    )
    return ReplayedPeople(tracks, _replay_groups(spec, scenario, data_dir, source))


def walk_in(
    xy: FloatArray,
    vel: FloatArray,
    rows: int,
    dt: float,
    recorded: FloatArray | None = None,
    recorded_vel: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """One person's track ``xy, vel (T, 2)`` (m, m/s; NaN where absent) with each of its beginnings
    (an absent row, then a present one at row ``k > 0``) preceded by up to ``rows`` rows of the person
    walking in: where the recording has them (``recorded``, ``recorded_vel (T, 2)``: the track before
    it was cut to a region), there; elsewhere at the velocity of row ``k``, at row ``k - j`` at
    ``xy[k] - j dt vel[k]``. Only absent rows are filled, so a track that pauses for less than ``rows``
    rows is bridged from where it starts again."""
    if rows <= 0:
        return xy, vel
    present: np.ndarray = np.asarray(np.isfinite(xy).all(axis=1), dtype=bool)
    starts = np.flatnonzero(present[1:] & ~present[:-1]) + 1
    if starts.size == 0:
        return xy, vel
    xy, vel = xy.copy(), vel.copy()
    for k in starts:
        j = np.arange(1, min(rows, int(k)) + 1)
        rows_j = k - j
        free = ~present[rows_j]
        stop = int(np.argmin(free)) if not free.all() else free.size  # up to the previous present row
        j, rows_j = j[:stop], rows_j[:stop]
        v = np.nan_to_num(vel[k])
        xy[rows_j] = xy[k] - (j * dt)[:, None] * v
        vel[rows_j] = v
        if recorded is not None and recorded_vel is not None:
            known = np.isfinite(recorded[rows_j]).all(axis=1) & np.isfinite(recorded_vel[rows_j]).all(axis=1)
            xy[rows_j[known]] = recorded[rows_j[known]]
            vel[rows_j[known]] = recorded_vel[rows_j[known]]
    return xy, vel


def walk_out(
    xy: FloatArray,
    vel: FloatArray,
    rows: int,
    dt: float,
    recorded: FloatArray | None = None,
    recorded_vel: FloatArray | None = None,
) -> tuple[FloatArray, FloatArray]:
    """:func:`walk_in` backwards in time: each of the track's endings (a present row ``k``, then an absent
    one) followed by up to ``rows`` rows of the person walking on, where the recording has them or at
    the velocity of row ``k``, so that nobody vanishes where a recording ends them (beside the chair:
    a near obstacle gone in one scan, which the assistant must take for a blind laser). The last row is
    kept as it was: past the recording's end everyone has left."""
    if rows <= 0:
        return xy, vel
    back = None if recorded is None else recorded[::-1]
    back_vel = None if recorded_vel is None else -recorded_vel[::-1]
    out_xy, out_vel = walk_in(xy[::-1], -vel[::-1], rows, dt, back, back_vel)
    out_xy, out_vel = out_xy[::-1].copy(), -out_vel[::-1]
    out_xy[-1], out_vel[-1] = xy[-1], vel[-1]
    return out_xy, out_vel


def _replay_groups(spec: ReplaySpec, scenario: Path, data_dir: Path | None, source: str) -> tuple[tuple[int, ...], ...]:
    """The recording's walking groups (replayed ids), from ``spec.groups_file`` when it names one."""
    if spec.groups_file is None:
        return ()
    gpath = resolve_data_file(spec.groups_file, scenario, data_dir, source, "replay.groups_file")
    try:
        return tuple(tuple(m + spec.id_offset for m in g) for g in read_groups(gpath))
    except DataFormatError as exc:
        raise ConfigError(f"{source}: replay.groups_file: {exc}", "replay.groups_file") from None


def load_scenario(path: str | Path, data_dir: str | Path | None = None) -> World:
    """Read a scenario file (or a shipped scenario's name) into a :class:`~.world.World`."""
    p = scenario_path(path)
    data = read_yaml(p)
    if data is None:
        raise ConfigError(f"{p}: empty scenario file (it needs at least chair.start and chair.route)")
    try:
        spec = from_mapping(ScenarioSpec, data)
    except ConfigError as exc:
        msg = exc.detail
        if exc.key and not msg.startswith(exc.key):
            msg = f"{exc.key}: {msg}"
        raise ConfigError(f"{p}: {msg}", exc.key) from None
    if "chair" not in data:
        raise ConfigError(f"{p}: chair: required (start pose and route of the chair)", "chair")
    return world_from_spec(spec, p, data_dir)


def world_from_spec(spec: ScenarioSpec, source: Path, data_dir: str | Path | None = None) -> World:
    """A :class:`ScenarioSpec` (read from ``source``, or generated: data files are looked up from it) into a
    world, its replayed people read first."""
    replayed = None
    if spec.replay is not None:
        data_root = None if data_dir is None else Path(data_dir)
        replayed = read_replay(spec.replay, source, data_root, str(source), *control_clock(spec))
    return build_world(spec, source, replayed)


__all__ = [
    "DATA_ENV",
    "load_scenario",
    "read_replay",
    "resolve_data_file",
    "scenario_path",
    "shipped_scenarios",
    "walk_in",
    "walk_out",
    "world_from_spec",
]
