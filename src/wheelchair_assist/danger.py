"""Distance to danger ``d_A`` (DESIGN 4, paper V-B).

``d_A`` is the gap (m) between the chair's footprint and the closest obstacle (laser points or map
segments) or social contour (``f >= tau_s``); 0 when touching or inside. Three readings:

- ``euclidean``: in every direction;
- ``forward``: only what lies within +/-90 degrees of the direction of motion (the half-plane ahead of
  the chair when the command drives forward, behind it when reversing; all directions when turning in
  place or at rest, because then nothing is "ahead");
- ``user_path``: the arc length the chair would travel holding the user's command before its footprint
  touches danger, searched up to ``horizon``; ``horizon`` when nothing is met.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from .config import DangerConfig
from .geometry import (
    BoolArray,
    FloatArray,
    Footprint,
    integrate_arc,
    point_segment_distances,
    points_in_polygons,
    polygons_array,
    polygons_edges,
    segments_intersect,
    to_local,
)
from .social import SocialScene, contour_discs, swept_contours

_EMPTY_POINTS = np.zeros((0, 2))
_EMPTY_SEGMENTS = np.zeros((0, 4))
_NO_DISCS = (np.zeros((0, 2)), np.zeros(0))
_NO_CAPSULES = np.zeros((0, 5))


def clip_segments_to_half_plane(segments: FloatArray) -> FloatArray:
    """Clip segments ``(M, 4)`` given in a local frame to the half-plane ``x >= 0``; ``(M', 4)``."""
    s = np.asarray(segments, dtype=float).reshape(-1, 4)
    x0, x1 = s[:, 0], s[:, 2]
    keep = (x0 >= 0.0) | (x1 >= 0.0)
    s = s[keep]
    x0, x1 = s[:, 0], s[:, 2]
    out = s.copy()
    # Only the segments that cross x = 0 (`cut`) use `y_at`; the others (zero-length ones included) may
    # give NaN there.
    with np.errstate(invalid="ignore", divide="ignore"):
        t = x0 / (x0 - x1)
        y_at = s[:, 1] + t * (s[:, 3] - s[:, 1])
    cut = (x0 < 0.0) ^ (x1 < 0.0)
    first_out = cut & (x0 < 0.0)
    second_out = cut & (x1 < 0.0)
    out[first_out, 0] = 0.0
    out[first_out, 1] = y_at[first_out]
    out[second_out, 2] = 0.0
    out[second_out, 3] = y_at[second_out]
    return out


def _footprint_gap_local(footprint: Footprint, points: FloatArray, segments: FloatArray) -> float:
    """Gap from a footprint at the origin to local points ``(N, 2)`` and segments ``(M, 4)``."""
    origin = np.zeros((1, 3))
    gap = np.inf
    if points.shape[0]:
        gap = min(gap, float(footprint.clearance_points(origin, points)[0]))
    if segments.shape[0]:
        gap = min(gap, float(footprint.clearance_segments(origin, segments)[0]))
    return gap


Discs = tuple[FloatArray, FloatArray]
"""Bounding discs of contours: centres ``(C, 2)`` and radii ``(C,)`` (``social.contour_discs``)."""


def _near_contours(polys: FloatArray, discs: Discs, xy: FloatArray, reach: float) -> FloatArray:
    """The contours of ``polys (C, K, 2)`` (bounded by ``discs``) that come within ``reach`` (m) of any
    of the points ``xy (N, 2)``; the others cannot touch a footprint of that reach at those points."""
    centres, radii = discs
    d = np.hypot(xy[:, None, 0] - centres[None, :, 0], xy[:, None, 1] - centres[None, :, 1]).min(axis=0)
    return np.asarray(polys[d - radii <= reach])


def _euclidean_disc_gap(
    p: FloatArray, radius: float, pts: FloatArray, seg: FloatArray, polys: FloatArray, discs: Discs
) -> float:
    """``d_A`` in the euclidean mode for a disc footprint: the gap (m) from the disc at ``p`` to the
    points, walls and social contours ``polys (C, K, 2)``; 0 inside a contour. Contours whose bounding
    disc lies farther than the nearest point, wall or contour vertex are skipped: the nearest edge is
    never among them, so the minimum is the one over every edge."""
    best = np.inf  # an upper bound on the distance from the centre to the nearest danger
    d_pts = np.inf
    if pts.shape[0]:
        d_pts = float(np.hypot(pts[:, 0] - p[0], pts[:, 1] - p[1]).min())
        best = d_pts
    d_seg = np.inf
    if seg.shape[0]:
        d_seg = float(point_segment_distances(p[None, :2], seg).min())
        best = min(best, d_seg)
    if polys.shape[0]:
        centres, radii = discs
        to_centre = np.hypot(centres[:, 0] - p[0], centres[:, 1] - p[1])
        around = to_centre <= radii
        if around.any() and points_in_polygons(p[None, :2], polys[around]).any():
            return 0.0  # inside a social contour
        vertex = np.hypot(polys[:, 0, 0] - p[0], polys[:, 0, 1] - p[1])
        best = min(best, float(vertex.min()))
        near = polys[to_centre - radii <= best]
        if near.shape[0]:
            d_seg = float(point_segment_distances(p[None, :2], np.concatenate([seg, polygons_edges(near)])).min())
    gap = np.inf
    if pts.shape[0]:
        gap = d_pts - radius
    if seg.shape[0] or polys.shape[0]:
        gap = min(gap, d_seg - radius)
    return max(0.0, gap)


def danger_distance(
    pose: FloatArray,
    footprint: Footprint,
    *,
    points: FloatArray | None = None,
    segments: FloatArray | None = None,
    contours: FloatArray | Sequence[FloatArray] = (),
    mode: str = "euclidean",
    command: tuple[float, float] = (0.0, 0.0),
    horizon: float = 3.0,
    step: float = 0.05,
    discs: Discs | None = None,
) -> float:
    """``d_A`` (m) for the chair at ``pose (3,)``.

    ``points (N, 2)`` are obstacle points and ``segments (M, 4)`` map walls, both in the world frame;
    ``contours`` are the social ``tau_s`` polygons (``discs`` their bounding discs when known, e.g.
    ``SocialScene.contour_discs``). ``command = (v, omega)`` is the user's command, which
    sets the direction of motion (``forward``) or the held path (``user_path``), up to ``horizon`` (m).
    Returns 0 when the footprint touches or overlaps danger, ``inf`` with nothing around (``euclidean``,
    ``forward``) or ``horizon`` (``user_path``).
    """
    p = np.asarray(pose, dtype=float).reshape(3)
    pts = _EMPTY_POINTS if points is None else np.asarray(points, dtype=float).reshape(-1, 2)
    seg = _EMPTY_SEGMENTS if segments is None else np.asarray(segments, dtype=float).reshape(-1, 4)
    pts = pts[np.isfinite(pts).all(axis=1)]
    seg = seg[np.isfinite(seg).all(axis=1)]
    polys = polygons_array(contours)
    if polys.shape[0] and discs is None:
        discs = contour_discs(polys)
    if mode == "user_path":
        return _user_path_distance(p, footprint, pts, seg, (polys, discs), command, horizon, step)
    if mode == "euclidean" and footprint.is_disc:
        assert discs is not None or not polys.shape[0]
        return _euclidean_disc_gap(p, footprint.radius, pts, seg, polys, discs if discs is not None else _NO_DISCS)
    # Inside a social contour is distance 0 in every mode.
    if polys.shape[0] and points_in_polygons(p[None, :2], polys).any():
        return 0.0
    all_segments = np.concatenate([seg, polygons_edges(polys)], axis=0) if polys.shape[0] else seg
    local_pts = to_local(p, pts)
    a = to_local(p, all_segments[:, :2])
    b = to_local(p, all_segments[:, 2:])
    local_seg = np.concatenate([a, b], axis=1)
    if mode == "forward":
        v = float(command[0])
        if v != 0.0 and np.isfinite(v):
            sign = 1.0 if v > 0.0 else -1.0
            local_pts = local_pts[sign * local_pts[:, 0] >= 0.0]
            flipped = local_seg * np.array([sign, 1.0, sign, 1.0])
            local_seg = clip_segments_to_half_plane(flipped) * np.array([sign, 1.0, sign, 1.0])
    elif mode != "euclidean":
        raise ValueError(f"unknown d_A mode {mode!r}; expected euclidean, forward or user_path")
    gap = _footprint_gap_local(footprint, local_pts, local_seg)
    return max(0.0, gap)


def held_arc(
    pose: FloatArray, command: tuple[float, float], horizon: float, step: float
) -> tuple[FloatArray, FloatArray]:
    """Arc lengths ``s (n,)`` and poses ``(n, 3)`` along ``command = (v, omega)`` held from ``pose``, every
    ``step`` metres of travel up to ``horizon`` (one pose, the start, when turning in place)."""
    v, omega = float(command[0]), float(command[1])
    if not (np.isfinite(v) and np.isfinite(omega)):
        v, omega = 0.0, 0.0
    n = max(1, int(np.ceil(horizon / step))) + 1 if abs(v) > 1e-9 else 1
    s = np.linspace(0.0, horizon, n) if n > 1 else np.zeros(1)
    duration = s / abs(v) if abs(v) > 1e-9 else np.zeros(1)
    return s, integrate_arc(np.broadcast_to(pose, (n, 3)), v, omega, duration)


def blocked_poses(
    poses: FloatArray,
    footprint: Footprint,
    *,
    points: FloatArray,
    segments: FloatArray,
    contours: FloatArray,
    discs: Discs | None = None,
    capsules: FloatArray = _NO_CAPSULES,
    escape: bool = False,
    margin: float = 0.0,
) -> BoolArray:
    """Which of ``poses (n, 3)`` put the footprint, grown by ``margin`` (m), on danger: finite ``points
    (N, 2)``, ``segments (M, 4)``, contours ``(C, K, 2)`` bounded by ``discs``, ``capsules (Q, 5)``
    (segments ``(x0, y0, x1, y1)`` with a radius, e.g. people's bodies swept by their motion); ``(n,)``
    bool. A polygon footprint meets a capsule by its bounding disc.

    With ``escape`` (a disc footprint), ``poses[0]`` is where the chair is and is never blocked, and a
    later pose is blocked only by an obstacle it touches at least as deeply as the chair does now (the
    signed gaps, :func:`_signed_gaps`): the chair may leave what it touches, never go deeper or along."""
    xy = poses[:, :2]
    reach = (footprint.bounding_radius + margin) * (1.0 + 1e-9) + 1e-9
    spread = float(np.hypot(xy[:, 0] - xy[0, 0], xy[:, 1] - xy[0, 1]).max())
    # What lies beyond the footprint's reach of every pose cannot touch it.
    if points.shape[0]:
        points = points[np.hypot(points[:, 0] - xy[0, 0], points[:, 1] - xy[0, 1]) <= spread + reach]
    if contours.shape[0]:
        contours = _near_contours(contours, discs if discs is not None else contour_discs(contours), xy, reach)
    capsule_gaps = np.zeros((poses.shape[0], 0))
    if capsules.shape[0]:
        near = point_segment_distances(xy[:1], capsules[:, :4])[0] - capsules[:, 4] <= spread + reach
        capsules = capsules[near]
        bounding = footprint.bounding_radius
        capsule_gaps = point_segment_distances(xy, capsules[:, :4]) - capsules[None, :, 4] - bounding
    if not (escape and footprint.is_disc):
        gap = capsule_gaps.min(axis=1, initial=np.inf)
        if points.shape[0]:
            gap = np.minimum(gap, footprint.clearance_points(poses, points))
        if segments.shape[0]:
            gap = np.minimum(gap, footprint.clearance_segments(poses, segments))
        if contours.shape[0]:
            gap = np.minimum(gap, footprint.clearance_regions(poses, contours))
        return np.asarray(gap <= margin)
    blocked = np.zeros(poses.shape[0], dtype=bool)
    for g in _signed_gaps(xy, footprint.radius + margin, points, segments, contours, capsule_gaps - margin):
        blocked |= ((g <= 0.0) & (g <= g[0:1])).any(axis=1)
    # Where the chair is, it stays: poses[0], and any later pose at its place (a disc turning in place, a
    # plan that waits), touch nothing more deeply than the chair does now.
    blocked[np.hypot(xy[:, 0] - xy[0, 0], xy[:, 1] - xy[0, 1]) <= 1e-9] = False
    return blocked


def _signed_gaps(
    xy: FloatArray, r: float, points: FloatArray, segments: FloatArray, contours: FloatArray, capsule_gaps: FloatArray
) -> list[FloatArray]:
    """The signed gaps ``(n, m)`` from a disc of radius ``r`` at each of ``xy (n, 2)`` to each obstacle,
    one matrix per kind (the capsules' given): negative by the overlap with a point or wall, inside a
    contour by the distance to its boundary."""
    gaps = [capsule_gaps] if capsule_gaps.shape[1] else []
    if points.shape[0]:
        gaps.append(np.hypot(xy[:, None, 0] - points[None, :, 0], xy[:, None, 1] - points[None, :, 1]) - r)
    if segments.shape[0]:
        gaps.append(point_segment_distances(xy, segments) - r)
    if contours.shape[0]:
        d = point_segment_distances(xy, polygons_edges(contours)).reshape(xy.shape[0], contours.shape[0], -1)
        d = d.min(axis=2)
        gaps.append(np.where(points_in_polygons(xy, contours), -d - r, d - r))
    return gaps


def free_headings(
    pose: FloatArray,
    footprint: Footprint,
    headings: FloatArray,
    length: float,
    *,
    points: FloatArray,
    segments: FloatArray,
    contours: FloatArray,
    discs: Discs | None = None,
    capsules: FloatArray = _NO_CAPSULES,
    step: float = 0.1,
    margin: float = 0.0,
) -> BoolArray:
    """Which of the straight stretches of ``length`` m from the chair's position at ``pose (3,)`` along
    ``headings (D,)`` (world, rad) its footprint can drive clear of danger, leaving what it touches
    (:func:`blocked_poses`' escape): ``(D,)`` bool. Turning in place to a heading is not checked (a
    disc footprint turns in place without sweeping anything)."""
    h = np.asarray(headings, dtype=float).reshape(-1)
    s = np.arange(step, length + 0.5 * step, step)
    x = pose[0] + np.cos(h)[:, None] * s[None, :]
    y = pose[1] + np.sin(h)[:, None] * s[None, :]
    along = np.stack([x, y, np.broadcast_to(h[:, None], x.shape)], axis=-1).reshape(-1, 3)
    poses = np.vstack([np.asarray(pose, dtype=float).reshape(1, 3), along])
    blocked = blocked_poses(
        poses,
        footprint,
        points=points,
        segments=segments,
        contours=contours,
        discs=discs,
        capsules=capsules,
        escape=True,
        margin=margin,
    )
    return np.asarray(~blocked[1:].reshape(h.size, s.size).any(axis=1))


def _user_path_distance(
    pose: FloatArray,
    footprint: Footprint,
    pts: FloatArray,
    seg: FloatArray,
    contours: tuple[FloatArray, Discs | None],
    command: tuple[float, float],
    horizon: float,
    step: float,
    escape: bool = False,
    capsules: FloatArray = _NO_CAPSULES,
    margin: float = 0.0,
    refine: bool = False,
) -> float:
    s, poses = held_arc(pose, command, horizon, step)
    polys, discs = contours

    def check(stretch: FloatArray) -> BoolArray:
        return blocked_poses(
            stretch, footprint, points=pts, segments=seg, contours=polys, discs=discs, capsules=capsules,
            escape=escape, margin=margin,
        )  # fmt: skip

    first = first_blocked(poses, check)
    if first is None:
        return float(horizon)
    if not refine:
        return float(s[first])
    last_free = first - 1  # >= 0: with the escape poses[0] is never blocked
    if not (escape and footprint.is_disc) or last_free < 0:
        return float(s[max(last_free, 0)])
    extra = _room_beyond(poses[[0, last_free], :2], footprint.radius + margin, pts, seg, polys, capsules)
    return float(s[last_free] + min(max(extra, 0.0), float(s[first] - s[last_free])))


def _room_beyond(
    xy: FloatArray, r: float, points: FloatArray, segments: FloatArray, contours: FloatArray, capsules: FloatArray
) -> float:
    """How far (m) a disc of radius ``r`` may still travel from ``xy[1]``, a free pose of an arc that starts
    at ``xy[0]``, before the escape rule of :func:`blocked_poses` blocks it: travelling ``d`` moves the
    disc's centre by at most ``d``, so each signed gap falls by at most ``d``, and an obstacle blocks only
    once its gap is at most ``min(0, its gap at xy[0])``. A lower bound (``inf`` with nothing around)."""
    capsule_gaps = np.zeros((2, 0))
    if capsules.shape[0]:
        capsule_gaps = point_segment_distances(xy, capsules[:, :4]) - capsules[None, :, 4] - r
    room = math.inf
    for g in _signed_gaps(xy, r, points, segments, contours, capsule_gaps):
        if g.shape[1]:
            room = min(room, float((g[1] - np.minimum(0.0, g[0])).min()))
    return room


#: The poses of a held arc :func:`first_blocked` checks first (0.6 m at the default 5 cm step: the part
#: of the arc where ``d_A`` gives the planner all the steering, eq. 8's ``d_Amin`` and a margin).
FIRST_STRETCH = 12


def first_blocked(poses: FloatArray, check: Callable[[FloatArray], BoolArray]) -> int | None:
    """The index of the first of ``poses (n, 3)`` that ``check`` (:func:`blocked_poses` with its
    obstacles) blocks, or None: the same answer as ``check(poses)``'s first True, computed on the first
    :data:`FIRST_STRETCH` poses and then, only when those are clear, on the rest (each pose's answer
    depends only on itself and, with the escape, on ``poses[0]``, which both stretches include). Near
    danger the arc's far end is never computed."""
    n = poses.shape[0]
    head = min(n, FIRST_STRETCH)
    blocked = check(poses[:head])
    if blocked.any():
        return int(np.argmax(blocked))
    if head == n:
        return None
    rest = check(np.vstack([poses[:1], poses[head:]]))[1:]
    return head + int(np.argmax(rest)) if rest.any() else None


def guard_distance(
    pose: FloatArray,
    footprint: Footprint,
    *,
    points: FloatArray,
    segments: FloatArray,
    contours: FloatArray,
    discs: Discs | None,
    command: tuple[float, float],
    horizon: float,
    step: float,
    capsules: FloatArray = _NO_CAPSULES,
    margin: float = 0.0,
) -> float:
    """The guard's free arc (m): how far the chair can hold the user's ``command`` from ``pose`` before
    its footprint, grown by ``margin``, touches danger (``capsules`` among it, :func:`blocked_poses`), up
    to ``horizon``, allowed to leave what it already touches (the ``escape``; a polygon footprint is
    blocked by whatever it touches).

    A lower bound on that length, never more: the arc is searched every ``step`` m, and the answer is the
    last free pose's arc length, plus (a disc footprint) the room its signed gaps still leave
    (:func:`_room_beyond`), at most one ``step``. So the answer moves continuously with the chair instead of
    by whole steps, and a guard that brakes for it does not stop and go in steps of ``step``."""
    pts = points[np.isfinite(points).all(axis=1)] if points.shape[0] else points
    seg = segments[np.isfinite(segments).all(axis=1)] if segments.shape[0] else segments
    return _user_path_distance(
        pose,
        footprint,
        pts,
        seg,
        (contours, discs),
        command,
        horizon,
        step,
        escape=True,
        capsules=capsules,
        margin=margin,
        refine=True,
    )


def stop_speed(room: float, a_brake: float, rate_hz: float, closing: float = 0.0) -> float:
    """The highest speed (m/s) from which the chair, driving one control period (``1 / rate_hz`` s) and then
    braking at ``a_brake`` (m/s^2), stops within ``room`` (m) while the obstacle comes toward it at
    ``closing`` (m/s) all the while: the root of ``v dt + v^2 / (2 a_brake) + closing (dt + v / a_brake) =
    room``; 0 when even a chair at rest has no room (``room <= closing dt``)."""
    if closing < 0.0:
        raise ValueError(f"closing is a speed toward the chair (m/s >= 0), got {closing}")
    room -= closing / rate_hz
    if room <= 0.0:
        return 0.0
    b = a_brake / rate_hz + closing
    return math.sqrt(b * b + 2.0 * a_brake * room) - b


def predicted_danger_distance(
    pose: FloatArray,
    footprint: Footprint,
    cfg: DangerConfig,
    horizon: float,
    *,
    points: FloatArray,
    segments: FloatArray,
    social: SocialScene,
    prediction: float,
    command: tuple[float, float] = (0.0, 0.0),
) -> float:
    """``d_A`` (m, :func:`danger_distance` with the mode and step of ``cfg`` up to ``horizon``) with the
    people's and walking groups' spaces where they will be over the next ``prediction`` s
    (:meth:`SocialScene.predicted_contours <wheelchair_assist.social.SocialScene.predicted_contours>`).
    In the euclidean mode with a disc footprint only the spaces that can be the nearest are computed:
    those whose swept region's bounding disc comes nearer than an upper bound on the nearest danger (a
    point, a wall, or the near side of a space where it is now), which leaves the minimum unchanged."""
    p = np.asarray(pose, dtype=float).reshape(3)
    pts = points[np.isfinite(points).all(axis=1)] if points.shape[0] else points
    seg = segments[np.isfinite(segments).all(axis=1)] if segments.shape[0] else segments
    if not (cfg.mode == "euclidean" and footprint.is_disc and prediction > 0.0 and (social.people or social.groups)):
        polys, discs = social.predicted_contours(prediction)
        return danger_distance(
            p, footprint, points=pts, segments=seg, contours=polys, mode=cfg.mode, command=command,
            horizon=horizon, step=cfg.user_path_step, discs=discs,
        )  # fmt: skip
    best = np.inf
    if pts.shape[0]:
        best = float(np.hypot(pts[:, 0] - p[0], pts[:, 1] - p[1]).min())
    if seg.shape[0]:
        best = min(best, float(point_segment_distances(p[None, :2], seg).min()))
    centres, outer, inner = social.contour_bounds
    to_centre = np.hypot(centres[:, 0] - p[0], centres[:, 1] - p[1])
    best = min(best, max(0.0, float((to_centre - inner).min())))  # a space now lies within its swept one
    shift = social.contour_velocities * prediction
    mid = centres + 0.5 * shift
    reach = outer + 0.5 * np.hypot(shift[:, 0], shift[:, 1])
    near = np.hypot(mid[:, 0] - p[0], mid[:, 1] - p[1]) - reach <= best
    polys = swept_contours(social.contours_of(near), shift[near])
    return _euclidean_disc_gap(p, footprint.radius, pts, seg, polys, contour_discs(polys))


def danger_distance_from_config(
    pose: FloatArray,
    footprint: Footprint,
    cfg: DangerConfig,
    horizon: float,
    *,
    points: FloatArray | None = None,
    segments: FloatArray | None = None,
    contours: FloatArray | Sequence[FloatArray] = (),
    command: tuple[float, float] = (0.0, 0.0),
    discs: Discs | None = None,
) -> float:
    """:func:`danger_distance` with the mode and step of ``cfg``."""
    return danger_distance(
        pose,
        footprint,
        points=points,
        segments=segments,
        contours=contours,
        mode=cfg.mode,
        command=command,
        horizon=horizon,
        step=cfg.user_path_step,
        discs=discs,
    )


def free_goals(
    origin: FloatArray,
    goals: FloatArray,
    footprint: Footprint,
    *,
    points: FloatArray | None = None,
    segments: FloatArray | None = None,
    contours: FloatArray | Sequence[FloatArray] = (),
    margin: float = 0.1,
    sight_margin: float = 0.15,
) -> BoolArray:
    """Which goal positions ``(M, 2)`` the chair could reach from ``origin (2,)``: ``(M,)`` bool.

    A goal is free when the footprint there keeps ``margin`` (m) from every obstacle point and wall and
    stays out of every social contour, and when the straight line to it crosses no wall and passes no
    obstacle point closer than ``sight_margin`` (it is in the open, not behind a wall).
    """
    g = np.asarray(goals, dtype=float).reshape(-1, 2)
    o = np.asarray(origin, dtype=float).reshape(2)
    pts = _EMPTY_POINTS if points is None else np.asarray(points, dtype=float).reshape(-1, 2)
    seg = _EMPTY_SEGMENTS if segments is None else np.asarray(segments, dtype=float).reshape(-1, 4)
    pts = pts[np.isfinite(pts).all(axis=1)]
    seg = seg[np.isfinite(seg).all(axis=1)]
    poses = np.column_stack([g, np.zeros(g.shape[0])])
    ok = np.ones(g.shape[0], dtype=bool)
    if pts.shape[0]:
        ok &= footprint.clearance_points(poses, pts) > margin
        lines = np.column_stack([np.broadcast_to(o, g.shape), g])
        ok &= point_segment_distances(pts, lines).min(axis=0) > sight_margin
    if seg.shape[0]:
        ok &= footprint.clearance_segments(poses, seg) > margin
        lines = np.column_stack([np.broadcast_to(o, g.shape), g])
        ok &= ~segments_intersect(lines, seg).any(axis=1)
    polys = polygons_array(contours)
    if polys.shape[0]:
        ok &= footprint.clearance_regions(poses, polys) > 0.0
    return ok


__all__ = [
    "Discs",
    "blocked_poses",
    "clip_segments_to_half_plane",
    "danger_distance",
    "danger_distance_from_config",
    "first_blocked",
    "free_goals",
    "free_headings",
    "guard_distance",
    "held_arc",
    "predicted_danger_distance",
]
