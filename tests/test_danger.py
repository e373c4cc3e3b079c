"""Distance to danger d_A (DESIGN 4): euclidean, forward and user_path readings."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wheelchair_assist.config import SocialConfig
from wheelchair_assist.danger import clip_segments_to_half_plane, danger_distance
from wheelchair_assist.geometry import Footprint
from wheelchair_assist.sharing import alpha_omega
from wheelchair_assist.social import personal_contour

FP = Footprint(0.45)
CORRIDOR = np.array([[-10.0, 1.2, 10.0, 1.2], [-10.0, -1.2, 10.0, -1.2]])


def test_euclidean_corridor_note() -> None:
    d = danger_distance(np.zeros(3), FP, segments=CORRIDOR)
    assert d == pytest.approx(0.75)
    # DESIGN 4's note: in a 2.4 m corridor alpha_omega is about 0.98 everywhere.
    assert alpha_omega(d, 0.5, 3.0) == pytest.approx(0.976, abs=2e-3)


def test_points_and_touching() -> None:
    pts = np.array([[2.0, 0.0], [0.0, -3.0]])
    assert danger_distance(np.zeros(3), FP, points=pts) == pytest.approx(1.55)
    assert danger_distance(np.zeros(3), FP, points=np.array([[0.3, 0.0]])) == 0.0
    assert danger_distance(np.zeros(3), FP) == math.inf
    # Non-finite points are ignored, not propagated.
    assert danger_distance(np.zeros(3), FP, points=np.array([[np.nan, 0.0], [2.0, 0.0]])) == pytest.approx(1.55)


def test_forward_ignores_what_is_behind() -> None:
    pts = np.array([[-1.0, 0.0], [3.0, 0.0]])
    assert danger_distance(np.zeros(3), FP, points=pts, mode="euclidean") == pytest.approx(0.55)
    assert danger_distance(np.zeros(3), FP, points=pts, mode="forward", command=(0.5, 0.0)) == pytest.approx(2.55)
    # Reversing looks behind.
    assert danger_distance(np.zeros(3), FP, points=pts, mode="forward", command=(-0.2, 0.0)) == pytest.approx(0.55)
    # A wall segment crossing behind the chair is clipped to its part ahead.
    wall = np.array([[-2.0, -1.0, 2.0, 1.0]])  # passes through the origin
    assert danger_distance(np.array([0.0, 0.0, 0.0]), FP, segments=wall, mode="forward", command=(1, 0)) == 0.0
    behind = np.array([[-2.0, -1.0, -1.0, 1.0]])
    assert danger_distance(np.zeros(3), FP, segments=behind, mode="forward", command=(1, 0)) == math.inf


def test_clip_segments_to_half_plane() -> None:
    s = clip_segments_to_half_plane(np.array([[-1.0, 0.0, 1.0, 2.0], [-2, 0, -1, 0], [1, 1, 2, 2]]))
    assert s.shape == (2, 4)
    assert np.allclose(s[0], [0.0, 1.0, 1.0, 2.0])


def test_inside_a_social_contour_is_zero() -> None:
    contour = personal_contour(np.array([1.0, 0.0, math.pi]), SocialConfig())
    assert danger_distance(np.array([0.9, 0.0, 0.0]), FP, contours=[contour]) == 0.0
    # From 3 m in front of a person facing the chair: front contour radius 0.9 * sqrt(2 ln 2).
    far = danger_distance(np.array([-2.0, 0.0, 0.0]), FP, contours=[contour])
    assert far == pytest.approx(3.0 - 0.9 * math.sqrt(2 * math.log(2)) - 0.45, abs=0.01)


def test_user_path_arc_length_to_contact() -> None:
    wall_ahead = np.array([[2.0, -2.0, 2.0, 2.0]])
    d = danger_distance(np.zeros(3), FP, segments=wall_ahead, mode="user_path", command=(0.5, 0.0), horizon=3.0)
    assert d == pytest.approx(1.55, abs=0.05)
    # Driving away from it, nothing is met within the horizon.
    d2 = danger_distance(
        np.array([0.0, 0.0, math.pi]), FP, segments=wall_ahead, mode="user_path", command=(0.5, 0.0), horizon=3.0
    )
    assert d2 == 3.0
    # Turning along a circle of radius 1 to the left never reaches the wall at x = 2.
    d3 = danger_distance(np.zeros(3), FP, segments=wall_ahead, mode="user_path", command=(0.5, 0.5), horizon=3.0)
    assert d3 == 3.0
    # Turning in place near nothing: horizon; touching: 0.
    assert danger_distance(np.zeros(3), FP, points=np.array([[0.3, 0]]), mode="user_path", command=(0, 1)) == 0.0


def test_unknown_mode_is_an_error() -> None:
    with pytest.raises(ValueError, match="unknown d_A mode"):
        danger_distance(np.zeros(3), FP, points=np.array([[1.0, 0.0]]), mode="sideways")
