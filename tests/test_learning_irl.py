"""Max-ent IRL on a tiny grid: soft values, policy, visitation, the fit, the learned prior and waypoints."""

from __future__ import annotations

import math

import numpy as np
import pytest

from wheelchair_assist.learning.grid import Grid, grid_from_segments
from wheelchair_assist.learning.irl import (
    NEG,
    GoalTask,
    build_mdp,
    cell_path,
    fit_maxent,
    move_rewards,
    path_features,
    soft_policy,
    soft_values,
    visitation,
)
from wheelchair_assist.learning.prior import GoalOrigins, build_goal_model, goal_cells

# A T-junction: a 1.6 m wide stem going up from y = 0 to y = 3, a 1.6 m wide bar across the top from
# x = -3 to x = 3. Goal A at the left end of the bar, goal B at its right end.
WALLS = np.array(
    [
        [-0.8, 0.0, 0.8, 0.0],
        [-0.8, 0.0, -0.8, 3.0],
        [0.8, 0.0, 0.8, 3.0],
        [-0.8, 3.0, -3.0, 3.0],
        [0.8, 3.0, 3.0, 3.0],
        [-3.0, 3.0, -3.0, 4.6],
        [3.0, 3.0, 3.0, 4.6],
        [-3.0, 4.6, 3.0, 4.6],
    ]
)
START = np.array([0.0, 0.5])
A = np.array([-2.4, 3.8])
B = np.array([2.4, 3.8])


def _grid() -> Grid:
    return grid_from_segments(WALLS, resolution=0.2, clearance=0.25)


def _demo(goal: np.ndarray, wobble: float, rng: np.random.Generator) -> np.ndarray:
    ys = np.linspace(START[1], 3.8, 20)
    stem = np.stack([rng.normal(0.0, wobble, ys.size), ys], axis=1)
    xs = np.linspace(0.0, goal[0], 20)
    bar = np.stack([xs, 3.8 + rng.normal(0.0, wobble, xs.size)], axis=1)
    return np.concatenate([stem, bar])


def _tasks(grid: Grid, n_a: int, n_b: int) -> list[GoalTask]:
    mdp = build_mdp(grid)
    rng = np.random.default_rng(0)
    tasks = []
    for goal, n in ((A, n_a), (B, n_b)):
        mask = goal_cells(grid, goal, 0.4)
        start = np.zeros(grid.size)
        feats = np.zeros(mdp.features.shape[0])
        for _ in range(n):
            path = cell_path(grid, _demo(goal, 0.05, rng), mask)
            assert mask[path[-1]]
            start[path[0]] += 1
            feats += path_features(mdp, path)
        tasks.append(GoalTask(mask, start, feats, n))
    return tasks


def test_grid_blocks_the_walls_and_keeps_the_corridors_open() -> None:
    g = _grid()
    free = g.free.reshape(g.shape)
    assert free.reshape(-1)[g.cells(np.array([START, A, B, [0.0, 3.8]]))].all()
    assert not g.free[g.cells(np.array([[0.0, 0.05], [-0.8, 1.5]]))].any()
    assert g.wall_distance.reshape(-1)[g.cells(np.array([[0.0, 1.5]]))[0]] == pytest.approx(0.7, abs=0.11)
    # Walls survive a round trip through the profile's encoding.
    assert np.array_equal(Grid.decode_walls(g.encode_walls(), g.shape), g.walls)
    with pytest.raises(ValueError, match="do not fit"):
        Grid.decode_walls(g.encode_walls(), (g.shape[0] + 5, g.shape[1]))


def test_soft_values_rise_toward_the_goal_and_the_policy_is_a_distribution() -> None:
    g = _grid()
    mdp = build_mdp(g)
    goal = goal_cells(g, A, 0.4)
    v, q, iters = soft_values(mdp, move_rewards(mdp, np.array([2 * mdp.min_theta0, 0.0, 0.0])), goal)
    assert iters < 500
    ys = np.linspace(0.5, 2.5, 6)
    along = v[g.cells(np.stack([np.zeros_like(ys), ys], axis=1))]
    assert (np.diff(along) > 0).all()  # closer to the goal: larger (less negative) soft value
    pi = soft_policy(q, v, goal)
    live = (v > 0.5 * NEG) & ~goal  # cells that reach the goal (the grid's box also holds the outside)
    assert live.sum() > 150
    assert np.allclose(pi[:, live].sum(axis=0), 1.0)
    assert np.allclose(pi[:, ~live].sum(axis=0), 0.0)
    assert (pi >= 0).all() and np.allclose(pi[:, goal], 0.0)
    start = np.zeros(g.size)
    start[g.cells(START[None])[0]] = 1.0
    vis = visitation(mdp, pi, start, goal)
    assert vis.absorbed == pytest.approx(1.0, abs=1e-4)
    # The expected path length is at least the straight distance to the goal region.
    assert vis.features[0] >= math.hypot(*(A - START)) - 0.6


def test_the_fit_raises_the_demonstrations_likelihood() -> None:
    g = _grid()
    fit = fit_maxent(build_mdp(g), _tasks(g, 4, 2), iterations=15)
    assert fit.log_likelihood[-1] > fit.log_likelihood[0] + 1.0
    assert (fit.theta >= 0).all() and fit.theta[0] >= build_mdp(g).min_theta0


def test_the_learned_prior_favours_the_demonstrated_goal_and_is_a_distribution() -> None:
    g = _grid()
    tasks = _tasks(g, 4, 1)
    fit = fit_maxent(build_mdp(g), tasks, iterations=10)
    origins = [GoalOrigins(START[None], np.array([4.0])), GoalOrigins(START[None], np.array([1.0]))]
    model = build_goal_model(
        g, np.array([[*A, math.pi], [*B, 0.0]]), ["A", "B"], [4, 1], origins, fit.theta, trips=5, mean_leg=6.0
    )
    going_up = np.array([0.0, 1.5, math.pi / 2])
    p = model.table(going_up)
    assert p[0] > 2.0 * p[1]  # four trips to A for one to B from the same start
    assert (p >= 0).all() and p.sum() <= 1.0 + 1e-12
    # On the bar heading right, only B's trips pass that way.
    q = model.table(np.array([1.5, 3.8, 0.0]))
    assert q[1] > q[0]
    # Far off every demonstrated path the prior falls to "elsewhere".
    assert model.table(np.array([-2.6, 4.3, math.pi / 2])).sum() < p.sum()
    # A goal the chair is at gets no prior; an unknown goal gets the distance prior.
    assert model.prior(np.array([*A, 0.0]), model.goals)[0] == 0.0
    far = model.prior(going_up, np.array([[0.0, 2.5, 0.0]]))
    assert far[0] == pytest.approx(1.0 - 1.0 / 3.0)


def test_waypoints_go_round_the_corner_and_end_at_the_goal() -> None:
    g = _grid()
    fit = fit_maxent(build_mdp(g), _tasks(g, 3, 3), iterations=5)
    origins = [GoalOrigins(START[None], np.array([3.0]))] * 2
    goals = np.array([[*A, math.pi], [*B, 0.0]])
    model = build_goal_model(g, goals, ["A", "B"], [3, 3], origins, fit.theta, trips=6, mean_leg=6.0)
    low = np.array([0.0, 0.5, math.pi / 2])
    way = model.waypoint(low, goals[0], None)
    assert way is not None
    assert way[1] > 0.5 and math.hypot(way[0] - 0.0, way[1] - 0.5) <= 3.0 + 1e-9
    # Bearing to A from the bottom of the stem: up the stem (not straight at A through the wall).
    b = model.bearings(low, goals)
    assert abs(b[0] - math.pi / 2) < 0.5 and abs(b[1] - math.pi / 2) < 0.5
    top = np.array([-0.2, 3.8, math.pi])
    assert np.allclose(model.waypoint(top, goals[0], None), goals[0])  # in sight: the goal itself
    # Hysteresis: a previous waypoint still ahead and close to the new one is kept.
    nearby = np.array([way[0], way[1] - 0.3, way[2]])
    assert np.allclose(model.waypoint(low, goals[0], nearby), nearby)
    assert model.waypoint(low, np.array([9.0, 9.0, 0.0]), None) is None
