"""The space-time lattice (planning/lattice.py): its motions are the chair's, its paths keep their margin
off people where they will be and off walls, it escapes without getting nearer, it says when there is
no way, and the fallback planner hands over only when the primary has no path and the chair is held."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from wheelchair_assist.config import AssistantConfig, ChairConfig, PlannerConfig
from wheelchair_assist.experiments.batch import run_trial
from wheelchair_assist.experiments.suite import SuiteOptions, suite_jobs, suite_scenes
from wheelchair_assist.geometry import TimedPath, integrate_arc
from wheelchair_assist.planning import PlanRequest, PlanResult, PlanStatus, Scene, make_planner
from wheelchair_assist.planning.lattice import FallbackPlanner, LatticeConfig, SpaceTimeLattice, primitives
from wheelchair_assist.sim.loader import world_from_spec
from wheelchair_assist.social import Person, SocialScene

CHAIR = ChairConfig()
REACH = CHAIR.footprint.bounding_radius + PlannerConfig().person_radius


def plan(
    scene: Scene,
    goal: tuple[float, float, float],
    *,
    pose: tuple[float, float, float] = (0.0, 0.0, 0.0),
    velocity: tuple[float, float] = (0.0, 0.0),
    min_speed: float = 0.0,
    cfg: LatticeConfig | None = None,
) -> PlanResult:
    lattice = SpaceTimeLattice(cfg)
    return lattice.plan(PlanRequest(0.0, np.array(pose), velocity, np.array(goal), scene, min_speed=min_speed))


def gaps_to(path: TimedPath, person: Person) -> np.ndarray:
    """The gap (m) between the chair's disc and the person's at each sample, the person moving on."""
    px = person.x + person.vx * path.t
    py = person.y + person.vy * path.t
    return np.asarray(np.hypot(path.x - px, path.y - py) - REACH)


def margin_at(t: np.ndarray) -> np.ndarray:
    cfg = LatticeConfig()
    return np.asarray(np.minimum(cfg.margin + cfg.margin_rate * t, cfg.margin_max))


@settings(max_examples=60, deadline=None)
@given(
    v0=st.floats(-0.3, 1.0),
    w0=st.floats(-1.0, 1.0),
    vt=st.floats(-0.3, 1.0),
    wt=st.floats(-1.0, 1.0),
    th=st.floats(-math.pi, math.pi),
)
def test_primitives_are_exact_arcs_within_the_chairs_accelerations(
    v0: float, w0: float, vt: float, wt: float, th: float
) -> None:
    dt, n = 0.25, 4
    state = np.array([[1.0, -2.0, th, v0, w0]])
    poses, controls = primitives(state, np.array([[vt, wt]]), dt, n, CHAIR.a_max, CHAIR.alpha_max)
    assert poses.shape == (1, 1, n, 3) and controls.shape == (1, 1, n, 2)
    prev_pose, prev = state[0, :3], state[0, 3:5]
    for k in range(n):
        v, w = controls[0, 0, k]
        assert abs(v - prev[0]) <= CHAIR.a_max * dt + 1e-12
        assert abs(w - prev[1]) <= CHAIR.alpha_max * dt + 1e-12
        expected = integrate_arc(prev_pose, v, w, dt)
        assert np.allclose(poses[0, 0, k, :2], expected[:2], atol=1e-9)
        assert math.cos(poses[0, 0, k, 2] - expected[2]) == pytest.approx(1.0)
        prev_pose, prev = poses[0, 0, k], (v, w)
    # The target is reached once the accelerations allow it, and held.
    assert controls[0, 0, -1, 0] == pytest.approx(vt) or abs(vt - v0) > CHAIR.a_max * dt * (n - 1)


def test_an_open_goal_is_reached_on_a_path_the_tracker_can_follow() -> None:
    res = plan(Scene(), (2.0, 0.0, 0.0))
    assert res.status is PlanStatus.REACHED and res.path is not None
    path = res.path
    assert math.hypot(path.x[-1] - 2.0, path.y[-1]) <= PlannerConfig().goal_tolerance
    assert (np.diff(path.t) > 0).all() and path.t[0] == 0.0
    assert (np.abs(np.diff(path.v)) <= CHAIR.a_max * 0.25 + 1e-9).all()
    assert (path.v <= PlannerConfig().v_max + 1e-12).all()
    assert res.risk == pytest.approx(0.0, abs=1e-9)


def test_a_standing_person_in_the_way_is_passed_with_the_margin() -> None:
    person = Person(2.0, 0.0, math.pi)
    res = plan(Scene(social=SocialScene((person,))), (4.0, 0.0, 0.0))
    assert res.path is not None and res.status in (PlanStatus.PARTIAL, PlanStatus.REACHED)
    path = res.path
    assert path.x[-1] > 2.0  # past the person, not stopped in front
    assert (gaps_to(path, person) >= margin_at(path.t) - 1e-9).all()


def test_a_crossing_walker_is_kept_off_where_they_will_be() -> None:
    walker = Person(3.0, 1.5, -math.pi / 2, 0.0, -0.5)
    res = plan(Scene(social=SocialScene((walker,))), (4.0, 0.0, 0.0))
    assert res.path is not None
    assert (gaps_to(res.path, walker) >= margin_at(res.path.t) - 1e-9).all()
    assert res.path.x[-1] > 2.5


def test_walls_are_kept_off() -> None:
    walls = np.array([[-1.0, 1.0, 8.0, 1.0], [-1.0, -1.0, 8.0, -1.0]])
    res = plan(Scene(segments=walls), (4.0, 0.0, 0.0))
    assert res.path is not None
    assert (np.abs(res.path.y) <= 1.0 - CHAIR.footprint.bounding_radius).all()


def test_no_path_when_an_oncoming_walker_fills_the_corridor() -> None:
    walls = np.array([[-1.0, 1.0, 8.0, 1.0], [-1.0, -1.0, 8.0, -1.0]])
    walker = Person(5.0, 0.0, math.pi, -0.5, 0.0)
    res = plan(Scene(segments=walls, social=SocialScene((walker,))), (4.0, 0.0, 0.0))
    assert res.status is PlanStatus.NO_PATH and res.path is None


def test_from_beside_a_person_it_gets_no_nearer() -> None:
    person = Person(0.0, REACH + 0.05, -math.pi / 2)  # 5 cm off the chair's left side
    res = plan(Scene(social=SocialScene((person,))), (3.0, 0.0, 0.0))
    assert res.path is not None
    assert (gaps_to(res.path, person) >= 0.05 - 1e-3 - 1e-9).all()


def test_the_users_kept_speed_bounds_the_plan_from_below() -> None:
    scene = Scene(social=SocialScene((Person(2.0, 0.0, math.pi),)))
    res = plan(scene, (4.0, 0.0, 0.0), velocity=(0.3, 0.0), min_speed=0.3)
    assert res.path is not None
    assert (res.path.v >= 0.3 - 1e-12).all()


def test_bad_input_is_a_failed_cycle() -> None:
    res = plan(Scene(), (math.nan, 0.0, 0.0))
    assert res.status is PlanStatus.FAILED and res.path is None


@pytest.mark.parametrize(("field", "value"), [("step", 0.0), ("layers", 0), ("margin", -0.1), ("cell", math.nan)])
def test_bad_lattice_settings_are_refused(field: str, value: float) -> None:
    with pytest.raises(ValueError, match=f"lattice.{field}"):
        LatticeConfig(**{field: value})  # type: ignore[arg-type]


class _Stub:
    def __init__(self, status: PlanStatus) -> None:
        self.status = status
        self.calls = 0

    def plan(self, request: PlanRequest) -> PlanResult:
        self.calls += 1
        path = None if self.status is PlanStatus.NO_PATH else TimedPath.from_rows(np.zeros((1, 6)))
        return PlanResult(path, self.status)

    def reset(self, seed: object = None) -> None:
        return None


@pytest.mark.parametrize(
    ("primary", "speed", "answers"),
    [(PlanStatus.NO_PATH, 0.0, "fallback"), (PlanStatus.NO_PATH, 0.3, "primary"), (PlanStatus.PARTIAL, 0.0, "primary")],
)
def test_the_fallback_answers_only_when_the_primary_has_no_path_and_the_chair_is_held(
    primary: PlanStatus, speed: float, answers: str
) -> None:
    first, second = _Stub(primary), _Stub(PlanStatus.PARTIAL)
    planner = FallbackPlanner(first, second)
    res = planner.plan(PlanRequest(0.0, np.zeros(3), (speed, 0.0), np.array([3.0, 0.0, 0.0]), Scene()))
    assert (second.calls == 1) is (answers == "fallback")
    assert (res.status is PlanStatus.PARTIAL) is (answers == "fallback" or primary is PlanStatus.PARTIAL)
    assert planner.fallbacks == (1 if answers == "fallback" else 0) and planner.cycles == 1


def test_the_planners_are_in_the_table() -> None:
    cfg = AssistantConfig()
    assert isinstance(make_planner("lattice", cfg), SpaceTimeLattice)
    both = make_planner("riskrrt+lattice", cfg)
    assert isinstance(both, FallbackPlanner) and isinstance(both.fallback, SpaceTimeLattice)


def test_held_in_a_corner_the_fallback_finds_the_way_out() -> None:
    """turn-s1-004 (a reduced-range user): with RiskRRT alone the plan and the user's turn on the spot
    cancel for 8 s standing pushed (README, "Freezes"); with the lattice answering while the chair is
    held it arrives in 32.7 s, standing pushed 1.4 s, with no collision (docs/decisions.md)."""
    opts = SuiteOptions(families=("turn",), scenes=40, seed=1, policies=("proposed",), unimpaired=False, only=(4,))
    job = suite_jobs(opts, suite_scenes(opts), "riskrrt+lattice")[0][0]
    world = world_from_spec(job.spec, Path(job.source), job.data_dir)
    out = run_trial(world, job.policy, job.planner, job.user, 0, job.seed)
    assert out.outcome == "success"
    assert out.metrics["collisions"] == 0
    assert out.metrics["time_standing_pushed"] < 5.0
    assert out.metrics["duration"] == pytest.approx(32.7, abs=0.05)


def test_lattice_settings_load_from_yaml_and_unknown_keys_are_refused(tmp_path: Path) -> None:
    from wheelchair_assist.config import ConfigError, load_config

    good = tmp_path / "lattice.yaml"
    good.write_text("margin: 0.2\nlayers: 6\n")
    assert load_config(good, LatticeConfig) == LatticeConfig(margin=0.2, layers=6)
    bad = tmp_path / "typo.yaml"
    bad.write_text("beem: 3\n")
    with pytest.raises(ConfigError, match="did you mean 'beam'"):
        load_config(bad, LatticeConfig)
