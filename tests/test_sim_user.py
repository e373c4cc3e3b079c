"""The simulated driver: it follows its route; the weak signals and the exertion sum."""

from __future__ import annotations

import numpy as np
import pytest

from wheelchair_assist.config import ChairConfig, JoystickConfig
from wheelchair_assist.control import axes_to_command, read_axes
from wheelchair_assist.geometry import integrate_arc, point_segment_distances
from wheelchair_assist.sim import RouteDriver, UserConfig, axes_for_command, build_impairment

CHAIR = ChairConfig()
STICK = JoystickConfig()


def _drive(route: np.ndarray, cfg: UserConfig, seconds: float, seed: int = 0) -> tuple[np.ndarray, float]:
    driver = RouteDriver(route, cfg, CHAIR, STICK)
    driver.reset(np.random.default_rng(seed))
    pose = np.array([route[0, 0], route[0, 1], 0.0])
    poses, effort = [pose], 0.0
    for _ in range(int(seconds / 0.05)):
        cmd = driver.act(pose, 0.05)
        effort += cmd.effort
        pose = integrate_arc(pose, cmd.v_op, cmd.omega_op, 0.05)
        poses.append(pose)
    return np.array(poses), effort


def test_the_driver_follows_an_l_shaped_route() -> None:
    route = np.array([[0.0, 0.0], [6.0, 0.0], [6.0, -5.0]])
    poses, effort = _drive(route, UserConfig(impairment="none", noise=(0.0, 0.0)), 30.0)
    segs = np.concatenate([route[:-1], route[1:]], axis=1)
    cross = point_segment_distances(poses[:, :2], segs).min(axis=1)
    assert cross.max() < 0.5  # corner cutting of pure pursuit stays within the look-ahead's reach
    assert np.hypot(*(poses[-1, :2] - route[-1])) < 0.3
    assert effort == 0.0


def test_the_right_weak_user_turns_wider_and_spends_effort() -> None:
    route = np.array([[0.0, 0.0], [6.0, 0.0], [6.0, -5.0]])
    cfg = UserConfig(impairment="right-weak", omega_th=-0.1, noise=(0.0, 0.0), min_speed_fraction=0.6)
    poses, effort = _drive(route, cfg, 30.0)
    assert poses[:, 0].max() > 7.0  # overshoots the corner: it cannot turn right faster than 0.1 rad/s
    assert effort > 10.0


def test_exertion_of_a_known_sequence() -> None:
    weak = build_impairment("right-weak", 0.1)  # the sign is set by the impairment
    weak.reset(np.random.default_rng(0))
    intended = [0.0, -0.05, -0.1, -0.3, -0.6, 0.2, -1.0]
    outs = [weak.apply(0.5, w, 0.05) for w in intended]
    assert [o.omega for o in outs] == [0.0, -0.05, -0.1, -0.1, -0.1, 0.2, -0.1]
    assert sum(o.effort for o in outs) == pytest.approx(0.2 + 0.5 + 0.9)
    left = build_impairment("left-weak", -0.1)
    left.reset(np.random.default_rng(0))
    assert left.apply(0.5, 0.6, 0.05).effort == pytest.approx(0.5)
    chain = build_impairment("right-weak+tremor", 0.1)
    chain.reset(np.random.default_rng(0))
    assert chain.name == "right-weak+tremor"


def test_the_stick_reproduces_the_command_through_the_dead_zone() -> None:
    for v, w in [(0.6, -0.1), (0.2, 0.5), (0.05, 0.0), (1.0, 0.0)]:
        jx, jy = axes_for_command(v, w, CHAIR, STICK)
        reading = read_axes(jx, jy, STICK)
        assert np.allclose(axes_to_command(reading.jx, reading.jy, CHAIR), (v, w), atol=1e-9)
    assert axes_for_command(0.0, 0.0, CHAIR, STICK) == (0.0, 0.0)


def test_each_trial_draws_its_own_speed_lookahead_and_noise() -> None:
    driver = RouteDriver(np.array([[0.0, 0.0], [5.0, 0.0]]), UserConfig(), CHAIR, STICK)
    draws = set()
    for seed in range(5):
        driver.reset(np.random.default_rng(seed))
        assert 0.5 <= driver.speed <= 0.7 and 0.9 <= driver.lookahead <= 1.1 and 0.0 <= driver.noise_sigma <= 0.05
        draws.add((driver.speed, driver.lookahead))
    assert len(draws) == 5
    driver.reset(np.random.default_rng(3))
    again = (driver.speed, driver.lookahead)
    driver.reset(np.random.default_rng(3))
    assert (driver.speed, driver.lookahead) == again
