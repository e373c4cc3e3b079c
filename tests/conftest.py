"""Shared fixtures: the recorded data, a guard against global RNG use, hypothesis profiles."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

ROOT = Path(__file__).resolve().parents[1]

settings.register_profile("default", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("ci", deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("ci" if os.environ.get("CI") else "default")


def data_dir() -> Path | None:
    """``../shared/data`` next to the repository (or ``$WHEELCHAIR_ASSIST_DATA``), if present."""
    env = os.environ.get("WHEELCHAIR_ASSIST_DATA")
    candidates = [Path(env)] if env else []
    candidates += [ROOT.parent / "shared" / "data", ROOT / ".." / "shared" / "data"]
    for c in candidates:
        if c.is_dir():
            return c.resolve()
    return None


@pytest.fixture
def shared_data() -> Path:
    """The recorded data; skipped only outside CI when it is absent, a failure in CI."""
    d = data_dir()
    if d is None:
        if os.environ.get("CI"):
            pytest.fail("../shared/data is missing, and CI is set: data tests must run in CI")
        pytest.skip("../shared/data is absent (set WHEELCHAIR_ASSIST_DATA to run the data tests)")
    return d


@pytest.fixture(autouse=True)
def _no_global_rng() -> object:
    """Fail a test whose code drew from numpy's global RNG: every random call takes a Generator."""
    before = np.random.get_state(legacy=False)  # noqa: NPY002
    yield
    after = np.random.get_state(legacy=False)  # noqa: NPY002
    same = before["state"]["pos"] == after["state"]["pos"] and np.array_equal(
        before["state"]["key"], after["state"]["key"]
    )
    assert same, "the global numpy RNG was used; pass a Generator instead"
