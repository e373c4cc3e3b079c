"""Geometry: angle wrapping, SE(2) identities, exact unicycle arcs, distances, footprints, paths."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from wheelchair_assist.geometry import (
    Footprint,
    Pose,
    TimedPath,
    compose,
    integrate_arc,
    inverse,
    point_polygon_distances,
    point_segment_distances,
    points_in_polygon,
    points_in_polygons,
    polygon_area,
    rollout,
    segment_segment_distances,
    to_local,
    transform_points,
    wrap_angle,
)

finite = st.floats(-1e3, 1e3, allow_nan=False)
angle = st.floats(-50.0, 50.0, allow_nan=False)
pose_st = st.tuples(finite, finite, angle).map(np.array)


@given(angle)
def test_wrap_angle_range_and_direction(a: float) -> None:
    w = wrap_angle(a)
    assert -math.pi < w <= math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
    assert math.isclose(math.sin(w), math.sin(a), abs_tol=1e-9)


def test_wrap_angle_golden() -> None:
    assert wrap_angle(math.pi) == pytest.approx(math.pi)
    assert wrap_angle(-math.pi) == pytest.approx(math.pi)
    assert wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    assert np.allclose(wrap_angle(np.array([0.0, 2 * math.pi, -0.1])), [0.0, 0.0, -0.1])


@given(pose_st)
def test_inverse_times_pose_is_identity(p: np.ndarray) -> None:
    ident = compose(inverse(p), p)
    assert np.allclose(ident, 0.0, atol=1e-6)
    assert np.allclose(compose(p, inverse(p)), 0.0, atol=1e-6)


@given(pose_st, pose_st, pose_st)
def test_compose_is_associative(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> None:
    left = compose(compose(a, b), c)
    right = compose(a, compose(b, c))
    assert np.allclose(left[:2], right[:2], atol=1e-6)
    assert math.isclose(math.cos(left[2] - right[2]), 1.0, abs_tol=1e-9)


@given(pose_st, st.lists(st.tuples(finite, finite), min_size=1, max_size=5))
def test_transform_and_to_local_are_inverse(p: np.ndarray, pts: list[tuple[float, float]]) -> None:
    a = np.array(pts)
    assert np.allclose(to_local(p, transform_points(p, a)), a, atol=1e-6)


def test_transform_points_golden() -> None:
    p = np.array([1.0, 2.0, math.pi / 2])
    assert np.allclose(transform_points(p, [[1.0, 0.0]]), [[1.0, 3.0]])
    assert np.allclose(Pose(1, 2, math.pi / 2).transform_points([[0.0, 1.0]]), [[0.0, 2.0]])
    assert (Pose(1, 0, 0) @ Pose(1, 0, math.pi)).as_array() == pytest.approx([2, 0, math.pi])
    assert Pose(0, 0, 3 * math.pi).theta == pytest.approx(math.pi)


def test_arc_integration_golden() -> None:
    # Straight line.
    assert np.allclose(integrate_arc([0, 0, 0], 1.0, 0.0, 2.0), [2.0, 0.0, 0.0])
    # Quarter circle of radius 1 (v = 1, omega = 1 for pi/2 s) ends at (1, 1) facing +y.
    assert np.allclose(integrate_arc([0, 0, 0], 1.0, 1.0, math.pi / 2), [1.0, 1.0, math.pi / 2])
    # A full circle returns to the start; turning in place only changes the heading.
    assert np.allclose(integrate_arc([1, 2, 0.3], 0.5, 0.5, 4 * math.pi), [1, 2, 0.3], atol=1e-9)
    assert np.allclose(integrate_arc([1, 2, 0.3], 0.0, 1.0, 1.0), [1, 2, 1.3])


@given(st.floats(-1.5, 1.5), st.floats(-2, 2), st.floats(0.01, 2.0))
def test_arc_halves_compose(v: float, w: float, dt: float) -> None:
    """Two half steps of a held control equal one full step (the integration is exact)."""
    start = np.array([0.3, -0.2, 0.7])
    one = integrate_arc(start, v, w, dt)
    two = integrate_arc(integrate_arc(start, v, w, dt / 2), v, w, dt / 2)
    assert np.allclose(one[:2], two[:2], atol=1e-9)
    assert math.isclose(math.cos(one[2] - two[2]), 1.0, abs_tol=1e-12)


def test_arc_small_omega_is_continuous() -> None:
    a = integrate_arc([0, 0, 0], 1.0, 1e-12, 1.0)
    assert np.allclose(a, [1.0, 0.0, 0.0], atol=1e-9)
    b = rollout([0, 0, 0], [1.0, 1.0], [0.0, math.pi / 2], 1.0)
    assert b.shape == (3, 3)
    assert np.allclose(b[1], [1, 0, 0])


def test_distances_golden() -> None:
    seg = np.array([[0.0, 0.0, 2.0, 0.0]])
    d = point_segment_distances([[1.0, 1.0], [3.0, 0.0], [-1.0, -1.0]], seg)
    assert np.allclose(d[:, 0], [1.0, 1.0, math.sqrt(2)])
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    assert polygon_area(square) == pytest.approx(1.0)
    assert list(points_in_polygon([[0.5, 0.5], [1.5, 0.5]], square)) == [True, False]
    assert np.allclose(point_polygon_distances([[0.5, 0.5], [2.0, 0.5]], square), [0.0, 1.0])
    many = np.stack([square, square + 5.0])
    assert points_in_polygons([[5.5, 5.5]], many).tolist() == [[False, True]]
    crossing = segment_segment_distances([[0, -1, 0, 1]], [[-1, 0, 1, 0]])
    assert crossing[0, 0] == 0.0
    apart = segment_segment_distances([[0, 1, 1, 1]], [[0, 0, 1, 0]])
    assert apart[0, 0] == pytest.approx(1.0)


def test_footprint_disc_and_polygon() -> None:
    disc = Footprint(0.45)
    pts = np.array([[1.0, 0.0]])
    assert disc.clearance_points([[0, 0, 0]], pts)[0] == pytest.approx(0.55)
    assert disc.clearance_segments([[0, 0, 0]], [[-5, 1.2, 5, 1.2]])[0] == pytest.approx(0.75)
    box = Footprint(0.45, ((0.6, 0.3), (-0.3, 0.3), (-0.3, -0.3), (0.6, -0.3)))
    assert box.clearance_points([[0, 0, 0]], pts)[0] == pytest.approx(0.4)
    # Rotated by 90 degrees the box's front no longer faces the point.
    assert box.clearance_points([[0, 0, math.pi / 2]], pts)[0] == pytest.approx(0.7)
    assert box.bounding_radius == pytest.approx(math.hypot(0.6, 0.3))
    with pytest.raises(ValueError, match="radius"):
        Footprint(-1.0)


def test_timed_path_reference_follows_arcs() -> None:
    rows = []
    pose = np.zeros(3)
    for k in range(5):
        rows.append([k * 0.5, *pose, 1.0, 0.4])
        pose = integrate_arc(pose, 1.0, 0.4, 0.5)
    path = TimedPath.from_rows(np.array(rows))
    ref, v, w = path.reference(1.25)
    assert np.allclose(ref, integrate_arc([0, 0, 0], 1.0, 0.4, 1.25))
    assert (v, w) == (1.0, 0.4)
    assert path.after(1.25).t[0] == 1.0
    with pytest.raises(ValueError, match="increase"):
        TimedPath.from_rows(np.array([[0, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0]]))
