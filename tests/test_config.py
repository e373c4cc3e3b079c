"""Configuration: the paper's defaults, YAML loading, unknown keys with a suggestion, checked values."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from wheelchair_assist.config import (
    AssistantConfig,
    ChairConfig,
    ConfigError,
    IntentionConfig,
    PlannerConfig,
    SharingConfig,
    SocialConfig,
    from_mapping,
    load_config,
    to_mapping,
)


def test_paper_defaults() -> None:
    cfg = AssistantConfig()
    s = cfg.social
    assert (s.sigma_front, s.sigma_rear, s.sigma_side, s.stride, s.tau_s) == (0.9, 0.5, 0.6, 0.6, 0.5)
    i = cfg.intention
    assert (i.r_min, i.r_max, i.phi_r, i.delta, i.d_min, i.d_max) == (1.5, 3.5, 0.18, 0.05, 0.5, 3.0)
    assert i.prior == "linear" and i.prior_range == 3.0
    assert (cfg.sharing.d_Amin, cfg.sharing.d_Amax, cfg.sharing.policy) == (0.5, 3.0, "proposed")
    assert cfg.chair.footprint_radius == 0.45
    assert (cfg.tracking.k_x, cfg.tracking.k_y, cfg.tracking.gain_theta) == (1.0, 4.0, 4.0)
    p = cfg.planner
    assert (p.dt, p.depth, p.n_v, p.n_omega, p.window) == (0.3, 50, 3, 5, 5.0)
    assert cfg.danger.mode == "user_path"  # our default (docs/decisions.md, "d_A"); DESIGN 4: euclidean


def test_unknown_key_suggests(tmp_path: Path) -> None:
    f = tmp_path / "params.yaml"
    f.write_text("social:\n  sigma_fornt: 1.0\n")
    with pytest.raises(ConfigError) as err:
        load_config(f)
    msg = str(err.value)
    assert str(f) in msg and "social.sigma_fornt" in msg and "did you mean 'sigma_front'" in msg
    assert err.value.key == "social.sigma_fornt"


@pytest.mark.parametrize(
    ("text", "key", "words"),
    [
        ("chair:\n  footprint_radius: -0.4\n", "chair.footprint_radius", "> 0"),
        ("sharing:\n  d_Amin: 3.0\n  d_Amax: 1.0\n", "sharing.d_Amin", "must be < d_Amax"),
        ("sharing:\n  policy: proposd\n", "sharing.policy", "did you mean 'proposed'"),
        ("sharing:\n  yield_turn: -0.1\n", "sharing.yield_turn", ">= 0"),
        ("social:\n  tau_s: 1.5\n", "social.tau_s", "(0, 1)"),
        ("intention:\n  r_min: 4.0\n", "intention.r_min", "r_max"),
        ("planner:\n  n_omega: 4\n", "planner.n_omega", "odd"),
        ("planner:\n  dt: fast\n", "planner.dt", "expected a number"),
        ("control_rate_hz: 10\nplanner_rate_hz: 20\n", "planner_rate_hz", "must not exceed"),
        ("chair: 3\n", "chair", "mapping"),
    ],
)
def test_invalid_values_name_the_key(tmp_path: Path, text: str, key: str, words: str) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text(text)
    with pytest.raises(ConfigError) as err:
        load_config(f)
    assert err.value.key == key
    assert words in str(err.value)
    assert str(err.value).startswith(str(f))
    assert "\n" not in str(err.value)


def test_yaml_syntax_and_missing_file(tmp_path: Path) -> None:
    f = tmp_path / "broken.yaml"
    f.write_text("social: [1, 2\n")
    with pytest.raises(ConfigError, match=r"broken.yaml: not valid YAML at line"):
        load_config(f)
    with pytest.raises(ConfigError, match="no such file"):
        load_config(tmp_path / "absent.yaml")


def test_empty_file_gives_defaults_and_roundtrip(tmp_path: Path) -> None:
    f = tmp_path / "empty.yaml"
    f.write_text("")
    assert load_config(f) == AssistantConfig()
    cfg = from_mapping(
        AssistantConfig, {"chair": {"v_max": 0.8, "footprint_polygon": [[0.5, 0.3], [-0.3, 0.3], [-0.3, -0.3]]}}
    )
    assert cfg.chair.v_max == 0.8
    assert cfg.chair.footprint.polygon == ((0.5, 0.3), (-0.3, 0.3), (-0.3, -0.3))
    assert from_mapping(AssistantConfig, to_mapping(cfg)) == cfg


def test_configured_zero_is_kept_not_replaced_by_default() -> None:
    cfg = from_mapping(AssistantConfig, {"sharing": {"d_Amin": 0}, "planner": {"goal_bias": 0.0}})
    assert cfg.sharing.d_Amin == 0.0
    assert cfg.planner.goal_bias == 0.0


def test_direct_construction_checks() -> None:
    with pytest.raises(ConfigError, match="v_min"):
        ChairConfig(v_min=0.5)
    with pytest.raises(ConfigError, match="d_min"):
        IntentionConfig(d_min=4.0)
    with pytest.raises(ConfigError, match="finite"):
        SocialConfig(sigma_side=math.nan)
    with pytest.raises(ConfigError, match="policy"):
        SharingConfig(policy="always")  # type: ignore[arg-type]
    with pytest.raises(ConfigError, match="node_budget"):
        PlannerConfig(node_budget=0)
    assert AssistantConfig().with_policy("none").sharing.policy == "none"
