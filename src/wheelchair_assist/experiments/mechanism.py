"""What a sweep's stored trials say, point by point (issue 18).

``wheelchair-assist plot-mechanism DIR`` reads the trials a sweep stored in ``DIR/store/`` (every point's
parameters are in each row) and computes, for every point but the sharing policy, the paired difference
``a - b`` (default proposed - uniform) of exertion per second and of summed exertion over the same trials
(same scene, same trial index, so the same seed and user draw): the curves of Table I's mechanism, one
per user pace, against the planner's speed, one panel per ``d_A`` mode
(``examples/sweep_table1_mechanism.yaml``). ``wheelchair-assist sweep-table DIR`` writes the mean
[95% interval] of any metrics per point and policy (optionally per scene family): the ``d_A`` modes'
table; with ``--versus none`` each row also gets its paired difference from the user alone over the same
trials (same scene, trial index and seed), the reference taken from the same point or from another
folder's store (``--reference DIR``: a sweep of the policies at their defaults on the same scenes and
seeds, say ``examples/sweep_arms.yaml``). Both only read the store; nothing is re-run.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..sim import mean_ci95
from ..viz.mechanism import MechanismAxes
from .store import ResultStore

#: proposed - uniform against the planner's speed, one line per user pace, one panel per d_A mode.
DEFAULT_AXES = MechanismAxes()

#: The metrics ``sweep-table`` shows by default: the d_A modes' comparison of issue 18.
TABLE_METRICS = (
    "mean_alpha_v",
    "mean_alpha_omega",
    "share_alpha_high",
    "share_alpha_low",
    "collisions_caused",
    "encroachments",
    "success",
    "exertion_per_s",
)


@dataclass(frozen=True)
class StoredRun:
    """One stored trial as these tables use it: its point's parameters (without the sharing policy),
    its policy, its scene and trial index, its metrics and (when known) its seed."""

    params: Mapping[str, Any]
    policy: str
    scene: str
    trial: int
    metrics: Mapping[str, float]
    seed: int | None = None


def stored_runs(folder: str | Path) -> list[StoredRun]:
    """Every trial stored in ``folder/store/`` (read only; an empty or missing store is an error)."""
    root = Path(folder)
    if not (root / "store").is_dir():
        raise ValueError(f"{root}: no store/ folder (the output folder of a sweep, run or suite)")
    store = ResultStore(root, resume=True)
    runs = []
    for s in store.stored().values():
        params = dict(json.loads(s.params)) if s.params else {}
        policy = str(params.pop("sharing.policy", s.key.policy))
        metrics = {k: float(v) for k, v in s.output.metrics.items() if k != "outcome"}
        runs.append(StoredRun(params, policy, s.key.scene, int(s.key.trial), metrics, int(s.key.seed)))
    if not runs:
        raise ValueError(f"{root}: the store holds no trial")
    return runs


def _point_key(params: Mapping[str, Any]) -> str:
    return json.dumps(dict(sorted(params.items())), sort_keys=True)


def paired_curves(
    runs: Sequence[StoredRun],
    *,
    a: str = "proposed",
    b: str = "uniform",
    metrics: Sequence[str] = ("exertion_per_s", "exertion"),
) -> list[dict[str, Any]]:
    """For every point (the parameters but the policy) run under both ``a`` and ``b``: the point's
    parameters, the number of pairs, and per metric the paired difference ``a - b`` (mean, 95% interval,
    n) and each policy's mean. Pairs are the trials with the same scene and trial index under both.
    Sorted by the parameters."""
    by: dict[str, dict[str, dict[tuple[str, int], StoredRun]]] = {}
    params_of: dict[str, Mapping[str, Any]] = {}
    for r in runs:
        k = _point_key(r.params)
        params_of[k] = r.params
        by.setdefault(k, {}).setdefault(r.policy, {})[(r.scene, r.trial)] = r
    out = []
    for k in sorted(by, key=lambda k: [(n, _sortable(v)) for n, v in sorted(params_of[k].items())]):
        pol = by[k]
        if a not in pol or b not in pol:
            continue
        common = sorted(set(pol[a]) & set(pol[b]))
        if not common:
            continue
        row: dict[str, Any] = {"params": dict(params_of[k]), "pairs": len(common)}
        for m in metrics:
            va = [pol[a][c].metrics[m] for c in common]
            vb = [pol[b][c].metrics[m] for c in common]
            row[m] = {
                "difference": mean_ci95([x - y for x, y in zip(va, vb, strict=True)]),
                a: sum(va) / len(va),
                b: sum(vb) / len(vb),
            }
        out.append(row)
    return out


def _sortable(v: Any) -> tuple[int, float, str]:
    if isinstance(v, int | float) and not isinstance(v, bool):
        return (0, float(v), "")
    return (1, 0.0, json.dumps(v, sort_keys=True))


def family_of(scene: str) -> str:
    """A suite scene's family (``turn-s1-003`` -> ``turn``); a named scenario is its own family."""
    head, sep, _ = scene.rpartition("-s")
    return head if sep and head else scene


def _reference_trials(
    runs: Sequence[StoredRun], reference: Sequence[StoredRun], versus: str
) -> tuple[dict[tuple[str, str, int, int | None], StoredRun], dict[tuple[str, int, int | None], StoredRun]]:
    """``versus``'s trials by (point, scene, trial, seed) in ``runs``, and by (scene, trial, seed) in
    ``reference`` (where one trial may stand at one point only: two differing trials of the same scene,
    index and seed are an error, since a pairing could not choose between them)."""
    here = {(_point_key(r.params), r.scene, r.trial, r.seed): r for r in runs if r.policy == versus}
    there: dict[tuple[str, int, int | None], StoredRun] = {}
    for r in reference:
        if r.policy != versus:
            continue
        k = (r.scene, r.trial, r.seed)
        if k in there and there[k].metrics != r.metrics:
            raise ValueError(
                f"the reference holds {versus} trial {r.trial} of {r.scene} at two points that differ "
                f"({_params_text(there[k].params)}; {_params_text(r.params)}): give a folder with one"
            )
        there[k] = r
    return here, there


def point_table(
    runs: Sequence[StoredRun],
    metrics: Sequence[str] = TABLE_METRICS,
    *,
    by_family: bool = False,
    versus: str | None = None,
    reference: Sequence[StoredRun] = (),
) -> list[dict[str, Any]]:
    """Mean [95% interval] of each metric per point and policy (and per scene family with
    ``by_family``): ``{"params", "policy", "family" (or None), "trials", metric: {mean, ci95, n}}``.

    With ``versus`` (a policy, say ``none``) every other policy's row also gets ``"versus"`` and
    ``"pairs"`` and, per metric, ``"<metric> - <versus>"``: the mean [95% interval] of the paired
    difference over its trials that have a ``versus`` trial of the same scene, index and seed, taken
    from the same point if it was run there, else from ``reference`` (another folder's trials)."""
    groups: dict[tuple[str, str, str | None], list[StoredRun]] = {}
    params_of: dict[str, Mapping[str, Any]] = {}
    for r in runs:
        k = _point_key(r.params)
        params_of[k] = r.params
        groups.setdefault((k, r.policy, family_of(r.scene) if by_family else None), []).append(r)
    here, there = _reference_trials(runs, reference, versus) if versus is not None else ({}, {})
    out = []
    for (k, policy, fam), rs in sorted(groups.items(), key=lambda g: (g[0][2] or "", g[0][1], g[0][0])):
        missing = [m for m in metrics if m not in rs[0].metrics]
        if missing:
            raise ValueError(f"unknown metric {missing[0]!r}; stored: {', '.join(sorted(rs[0].metrics))}")
        row: dict[str, Any] = {"params": dict(params_of[k]), "policy": policy, "family": fam, "trials": len(rs)}
        for m in metrics:
            row[m] = mean_ci95([r.metrics[m] for r in rs])
        if versus is not None and policy != versus:
            pairs = []
            for r in rs:
                ref = here.get((k, r.scene, r.trial, r.seed)) or there.get((r.scene, r.trial, r.seed))
                if ref is not None:
                    pairs.append((r, ref))
            row["versus"], row["pairs"] = versus, len(pairs)
            for m in metrics:
                if pairs and m not in pairs[0][1].metrics:
                    raise ValueError(f"the {versus} trials have no metric {m!r}")
                row[f"{m} - {versus}"] = mean_ci95([a.metrics[m] - b.metrics[m] for a, b in pairs])
        out.append(row)
    if versus is not None and not any(r.get("pairs") for r in out):
        raise ValueError(f"no trial has a {versus} trial of the same scene, index and seed to pair with")
    return out


def _cell(stat: Mapping[str, Any], digits: int) -> str:
    m = stat.get("mean")
    if m is None or not math.isfinite(float(m)):
        return "-"
    lo, hi = stat["ci95"]
    if lo is None or hi is None:
        return f"{m:.{digits}f}"
    return f"{m:.{digits}f} [{lo:.{digits}f}, {hi:.{digits}f}]"


def _params_text(params: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in sorted(params.items())) or "-"


def point_table_markdown(rows: Sequence[Mapping[str, Any]], metrics: Sequence[str] = TABLE_METRICS) -> str:
    """:func:`point_table`'s rows as one markdown table (mean [95% interval]; with a ``versus`` policy,
    each metric's paired difference from it beside the metric, and the number of pairs)."""
    fam = any(r["family"] is not None for r in rows)
    versus = next((r["versus"] for r in rows if "versus" in r), None)
    cols: list[str] = [c for m in metrics for c in ((m, f"{m} - {versus}") if versus else (m,))]
    head = ["family"] * fam + ["point", "policy", "trials"] + ["pairs"] * (versus is not None) + cols
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [str(r["family"])] * fam + [_params_text(r["params"]), str(r["policy"]), str(r["trials"])]
        if versus is not None:
            cells.append(str(r.get("pairs", "-")))
        cells += [_cell(r[c], 2) if c in r else "-" for c in cols]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def curves_markdown(curves: Sequence[Mapping[str, Any]], a: str = "proposed", b: str = "uniform") -> str:
    """:func:`paired_curves` as a markdown table: each point, its pairs, and per metric ``a - b``
    [95% interval] beside both policies' means."""
    metrics = [k for k in (curves[0] if curves else {}) if k not in ("params", "pairs")]
    head = ["point", "pairs"] + [f"{m}: {a} - {b}" for m in metrics] + [f"{m}: {p}" for m in metrics for p in (a, b)]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for c in curves:
        cells = [_params_text(c["params"]), str(c["pairs"])]
        cells += [_cell(c[m]["difference"], 2) for m in metrics]
        cells += [f"{c[m][p]:.2f}" for m in metrics for p in (a, b)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_mechanism(
    folder: str | Path, axes: MechanismAxes = DEFAULT_AXES, *, out: str | Path | None = None, figure: bool = True
) -> list[Path]:
    """``mechanism.json``, ``mechanism.md`` and (``figure``) ``mechanism.png`` (or ``out``) in ``folder``
    from its stored trials: the paired ``a - b`` curves against ``x``, one line per value of ``line``,
    one panel per value of ``panel`` (``axes``)."""
    a, b, x, line, panel = axes.a, axes.b, axes.x, axes.line, axes.panel
    root = Path(folder)
    curves = paired_curves(stored_runs(root), a=a, b=b)
    if not curves:
        raise ValueError(f"{root}: no point was run under both {a} and {b}")
    for c in curves:
        if x not in c["params"]:
            raise ValueError(f"{root}: the swept parameters {sorted(c['params'])} do not include {x!r}")
    written = []
    p = root / "mechanism.json"
    doc = {"a": a, "b": b, "x": x, "line": line, "panel": panel, "curves": curves}
    p.write_text(json.dumps(doc, indent=2, default=float) + "\n", encoding="utf-8")
    written.append(p)
    p = root / "mechanism.md"
    p.write_text(f"# {a} - {b}, paired over the same trials\n\n" + curves_markdown(curves, a, b), encoding="utf-8")
    written.append(p)
    if figure:
        from ..viz.mechanism import plot_mechanism  # matplotlib only when a figure is asked for

        png = Path(out) if out is not None else root / "mechanism.png"
        written.append(plot_mechanism(curves, png, axes))
    return written


__all__ = [
    "TABLE_METRICS",
    "MechanismAxes",
    "StoredRun",
    "curves_markdown",
    "family_of",
    "paired_curves",
    "point_table",
    "point_table_markdown",
    "stored_runs",
    "write_mechanism",
]
