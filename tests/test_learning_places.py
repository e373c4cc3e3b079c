"""Frequent goals from logs: stops, trips joined across one-off stops, DBSCAN places, from-where counts."""

from __future__ import annotations

import math

import numpy as np
import pytest

from learning_helpers import drive
from wheelchair_assist.config import ConfigError
from wheelchair_assist.learning import PlaceLearningConfig, find_stops, learn_places

KITCHEN = (1.0, 4.0)
DESK = (8.0, 4.0)
SOFA = (8.0, -3.0)
HUB = (4.5, 0.5)


def _session(rng: np.random.Generator) -> tuple[list, list[tuple[float, float]]]:
    """Trips between three planted places through a hub, three one-off pauses and two one-off places."""
    plan = [KITCHEN, DESK, SOFA, KITCHEN, DESK, KITCHEN, SOFA, DESK, SOFA, KITCHEN, DESK]
    logs = []
    pauses = []
    for k in range(len(plan) - 1):
        a, b = plan[k], plan[k + 1]
        way = [a, HUB, b]
        stop = []
        if k in (1, 4, 7):  # a one-off stop on the way, each somewhere else
            mid = (HUB[0] + 0.3 * k, HUB[1] + 0.2 * k)
            way = [a, mid, HUB, b]
            stop = [(1, 4.0)]
            pauses.append(mid)
        logs.append(drive(way, pauses=stop, rng=rng, jitter=0.1, source=f"trip{k}"))
    # Two drives to places never visited again.
    logs.append(drive([DESK, HUB, (2.0, -4.0)], source="errand1"))
    logs.append(drive([(2.0, -4.0), HUB, (11.0, 0.0)], source="errand2"))
    return logs, pauses


def test_planted_places_are_recovered_within_half_a_metre_and_one_off_stops_are_ignored() -> None:
    logs, pauses = _session(np.random.default_rng(1))
    result = learn_places(logs)
    goals = result.goals()
    assert len(result.places) == 3
    for planted in (KITCHEN, DESK, SOFA):
        assert float(np.hypot(*(goals[:, :2] - planted).T).min()) < 0.5
    for p in (*pauses, (2.0, -4.0), (11.0, 0.0)):
        assert float(np.hypot(*(goals[:, :2] - p).T).min()) > 1.0
    # Visits: kitchen 3, desk 4, sofa 3 (the errand from the desk does not count as a visit).
    visits = sorted(p.visits for p in result.places)
    assert visits == [3, 3, 4]
    # Ignored arrival stops: the 3 pauses and the 2 errand destinations.
    assert result.ignored == 5
    # Trips are joined across the pauses: 10 planned trips plus the 2 errands.
    assert len(result.legs) == 12


def test_from_where_counts_the_previous_place_not_the_pause() -> None:
    logs, _ = _session(np.random.default_rng(2))
    result = learn_places(logs)
    desk = min(result.places, key=lambda p: math.hypot(p.pose[0] - DESK[0], p.pose[1] - DESK[1]))
    names = {p.name: p for p in result.places}
    by_place = {o.place: o.count for o in desk.origins}
    kitchen = min(names.values(), key=lambda p: math.hypot(p.pose[0] - KITCHEN[0], p.pose[1] - KITCHEN[1]))
    sofa = min(names.values(), key=lambda p: math.hypot(p.pose[0] - SOFA[0], p.pose[1] - SOFA[1]))
    # To the desk: from the kitchen 3 times (one with a pause on the way), from the sofa once.
    assert by_place == {kitchen.name: 3, sofa.name: 1}
    assert sum(o.count for o in desk.origins) == desk.visits


def test_stops_need_the_dwell_time_and_the_log_end_is_a_stop() -> None:
    log = drive([(0.0, 0.0), (3.0, 0.0), (6.0, 0.0)], pauses=[(1, 1.0)])
    cfg = PlaceLearningConfig(min_dwell_s=2.0)
    stops = find_stops(log, cfg)
    assert [s.kind for s in stops] == ["end"]
    assert stops[0].x == pytest.approx(6.0)
    stops = find_stops(drive([(0.0, 0.0), (3.0, 0.0), (6.0, 0.0)], pauses=[(1, 3.0)]), cfg)
    assert [s.kind for s in stops] == ["dwell", "end"]
    assert stops[0].x == pytest.approx(3.0) and stops[0].duration == pytest.approx(2.95, abs=0.06)
    assert find_stops(log, PlaceLearningConfig(end_is_stop=False)) == []


def test_a_blocked_chair_is_no_stop() -> None:
    cfg = PlaceLearningConfig()
    # Held still with the stick pushed (an obstacle in the way) for 10 s, then the log ends: no stop.
    assert find_stops(drive([(0.0, 0.0), (3.0, 0.0)], blocked_s=10.0), cfg) == []
    # A short hold (under min_dwell_s) still ends where the user parks.
    assert [s.kind for s in find_stops(drive([(0.0, 0.0), (3.0, 0.0)], blocked_s=1.0), cfg)] == ["end"]
    # Three drives stuck at the same spot make no place.
    stuck = [drive([(0.0, 0.0), (3.0, 0.0)], blocked_s=10.0) for _ in range(4)]
    assert learn_places(stuck).places == ()


def test_a_place_needs_min_visits() -> None:
    logs = [drive([(0.0, 0.0), (5.0, 0.0)]) for _ in range(2)] + [drive([(5.0, 0.0), (0.0, 0.0)])]
    assert learn_places(logs, PlaceLearningConfig(min_visits=3)).places == ()
    assert len(learn_places(logs, PlaceLearningConfig(min_visits=2)).places) == 1


def test_bad_config_names_the_key() -> None:
    with pytest.raises(ConfigError, match="eps") as info:
        PlaceLearningConfig(eps=0.0)
    assert info.value.key == "eps"
    with pytest.raises(ConfigError, match="min_visits"):
        PlaceLearningConfig(min_visits=0)
