"""Groups from people: walking together, F-formations, unknown headings, memory, and zara01."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from wheelchair_assist.perception import GroupConfig, GroupDetector, detect_groups
from wheelchair_assist.perception.groups import components, pair_links
from wheelchair_assist.social import Person


def _walker(x: float, y: float, vx: float, vy: float, i: int) -> Person:
    return Person(x, y, float(np.arctan2(vy, vx)), vx, vy, i, True)


def test_walking_side_by_side_is_a_group_crossing_is_not() -> None:
    people = [_walker(0, 0, 1.2, 0, 1), _walker(0, 0.8, 1.25, 0.05, 2), _walker(0.5, -0.8, -1.2, 0, 3)]
    groups = detect_groups(people)
    assert len(groups) == 1 and groups[0].members == (0, 1) and groups[0].walking
    # the walking group's focus is the members' centroid (DESIGN 3)
    assert groups[0].center == pytest.approx((0.0, 0.4))


def test_f_formation_facing_each_other_and_back_to_back() -> None:
    a = Person(0.0, 0.0, 0.0, id=1)
    b = Person(1.2, 0.0, np.pi, id=2)
    (g,) = detect_groups([a, b])
    assert g.center == pytest.approx((0.6, 0.0)) and not g.walking  # midpoint, stride rule
    back = [Person(0.0, 0.0, np.pi, id=1), Person(1.2, 0.0, 0.0, id=2)]
    assert detect_groups(back) == []


def test_unknown_heading_groups_by_proximity_only() -> None:
    a = Person(0.0, 0.0, 0.0, id=1, heading_known=False)
    b = Person(0.8, 0.0, 0.0, id=2, heading_known=False)
    c = Person(3.0, 0.0, 0.0, id=3, heading_known=False)
    (g,) = detect_groups([a, b, c])
    assert g.members == (0, 1)


def test_links_are_symmetric_and_components_transitive() -> None:
    rng = np.random.default_rng(2)
    xy = rng.uniform(0, 5, size=(12, 2))
    v = rng.normal(0, 1, size=(12, 2))
    links = pair_links(xy, v, np.arctan2(v[:, 1], v[:, 0]), np.ones(12, dtype=bool), GroupConfig())
    assert (links == links.T).all() and not links.diagonal().any()
    chain = np.zeros((4, 4), dtype=bool)
    chain[0, 1] = chain[1, 0] = chain[1, 2] = chain[2, 1] = True
    assert [c.tolist() for c in components(chain)] == [[0, 1, 2]]


def test_memory_delays_a_new_pair_and_holds_a_known_one() -> None:
    det = GroupDetector(GroupConfig(memory=1.0))
    apart = [_walker(0, 0, 1, 0, 1), _walker(0, 5, 1, 0, 2)]
    together = [_walker(0, 0, 1, 0, 1), _walker(0, 0.7, 1, 0, 2)]
    assert det.update(0.0, apart) == []
    assert det.update(0.4, together) == []  # 1 - exp(-0.4) = 0.33 < 0.5
    assert len(det.update(0.8, together)) == 1
    for k in range(10):
        det.update(1.2 + 0.4 * k, together)
    assert len(det.update(5.4, apart)) == 1  # one disagreeing frame does not break it


def test_zara01_slice(shared_data: Path) -> None:
    from wheelchair_assist.experiments.evaluation import eval_groups

    head = shared_data / "traj" / "crowds_zara01.txt"
    r = eval_groups(head, shared_data / "traj" / "zara01_groups.txt")
    assert r["frames"] == 872 and r["true_pairs"] == 2543
    assert r["f1"] == pytest.approx(0.840, abs=0.002)
    assert r["recall"] > 0.9 and r["precision"] > 0.7
