"""The simulated laser: exact ranges against known geometry, misses, legs, noise and dropouts."""

from __future__ import annotations

import math

import numpy as np

from wheelchair_assist.sim import Laser, LaserConfig, beam_angles, cast_scan, leg_circles, ray_circles, ray_segments


def test_defaults_are_a_hokuyo_urg_04lx() -> None:
    cfg = LaserConfig()
    assert (cfg.fov_deg, cfg.beams, cfg.max_range, cfg.rate_hz) == (240.0, 683, 5.6, 10.0)
    a = beam_angles(cfg.fov_deg, cfg.beams)
    assert a.size == 683 and np.isclose(a[0], -math.radians(120)) and np.isclose(a[-1], math.radians(120))
    assert np.isclose(a[341], 0.0)  # the middle beam looks straight ahead


def test_ranges_to_a_wall_are_exact() -> None:
    wall = np.array([[2.0, -10.0, 2.0, 10.0]])
    angles = np.radians([-60.0, -30.0, 0.0, 45.0])
    r = cast_scan(np.zeros(3), angles, 50.0, wall, np.zeros((0, 3)))
    assert np.allclose(r, 2.0 / np.cos(angles))
    # Rotating the sensor rotates the beams: facing +y, the wall at x = 2 is to the right.
    r = cast_scan(np.array([0.0, 0.0, math.pi / 2]), np.array([-math.pi / 2]), 50.0, wall, np.zeros((0, 3)))
    assert np.isclose(r[0], 2.0)


def test_no_hit_is_inf_and_out_of_range_is_inf() -> None:
    wall = np.array([[2.0, -1.0, 2.0, 1.0]])
    dirs = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0]])
    r = ray_segments(np.zeros(2), dirs, wall)
    assert r[0] == 2.0 and np.isinf(r[1]) and np.isinf(r[2])
    far = cast_scan(np.zeros(3), np.zeros(1), 1.5, wall, np.zeros((0, 3)))
    assert np.isinf(far[0])


def test_circles_and_the_nearest_surface_wins() -> None:
    circles = np.array([[3.0, 0.0, 0.5], [1.5, 0.0, 0.1]])
    r = ray_circles(np.zeros(2), np.array([[1.0, 0.0], [0.0, 1.0]]), circles)
    assert np.isclose(r[0], 1.4) and np.isinf(r[1])
    # A tangent ray at y = 0.5 grazes the big circle at x = 3.
    r = ray_circles(np.array([0.0, 0.5]), np.array([[1.0, 0.0]]), circles[:1])
    assert np.isclose(r[0], 3.0)
    wall = np.array([[2.0, -1.0, 2.0, 1.0]])
    r = cast_scan(np.zeros(3), np.zeros(1), 10.0, wall, circles)
    assert np.isclose(r[0], 1.4)


def test_a_person_is_two_legs_across_the_heading() -> None:
    legs = leg_circles(np.array([[2.0, 0.0]]), np.array([0.0]), spacing=0.3, radius=0.05)
    assert np.allclose(np.sort(legs[:, 1]), [-0.15, 0.15]) and np.allclose(legs[:, 0], 2.0)
    laser = Laser(LaserConfig(noise_sigma=0.0, dropout=0.0))
    r = laser.scan(np.zeros(3), np.zeros((0, 4)), np.array([[2.0, 0.0]]), np.array([0.0]), None)
    hits = np.isfinite(r)
    assert hits.any()
    # The beam straight ahead passes between the legs; the ones aimed at the legs stop at ~1.95 m.
    assert np.isinf(r[341])
    assert np.isclose(r[hits].min(), math.hypot(2.0, 0.11) - 0.06, atol=0.02)


def test_noise_and_dropouts_follow_their_parameters() -> None:
    wall = np.array([[2.0, -20.0, 2.0, 20.0]])
    laser = Laser(LaserConfig(fov_deg=60.0, beams=2001, noise_sigma=0.02, dropout=0.1))
    exact = cast_scan(np.zeros(3), laser.angles, 5.6, wall, np.zeros((0, 3)))
    r = laser.scan(np.zeros(3), wall, np.zeros((0, 2)), np.zeros(0), np.random.default_rng(1))
    ok = np.isfinite(r)
    assert 0.07 < 1.0 - ok.mean() < 0.13
    err = r[ok] - exact[ok]
    assert abs(err.mean()) < 0.003 and 0.017 < err.std() < 0.023
    pts = laser.points(np.zeros(3), r)
    assert pts.shape == (ok.sum(), 2) and np.allclose(pts[:, 0], 2.0, atol=0.1)
