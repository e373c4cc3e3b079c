"""The figure of Table I's mechanism (issue 18): a paired difference between two policies against one
swept parameter, one line per value of a second, one panel per value of a third, one row per metric."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ._mpl import pyplot, save


@dataclass(frozen=True)
class MechanismAxes:
    """What the figure compares: ``a - b`` against ``x``, one line per value of ``line``, one panel per
    value of ``panel`` (dotted parameter paths of the sweep)."""

    a: str = "proposed"
    b: str = "uniform"
    x: str = "planner.v_max"
    line: str = "user.speed"
    panel: str = "danger.mode"


_LABELS = {"exertion_per_s": "exertion per second", "exertion": "exertion, summed at 20 Hz"}


def mechanism_series(
    curves: Sequence[Mapping[str, Any]], metric: str, *, x: str, line: str, panel: str
) -> dict[Any, dict[Any, list[tuple[float, float, float, float]]]]:
    """``{panel value: {line value: [(x, mean, lo, hi), ...] sorted by x}}`` of ``metric``'s paired
    difference (a parameter not swept is ``None``: one panel or one line)."""
    out: dict[Any, dict[Any, list[tuple[float, float, float, float]]]] = {}
    for c in curves:
        p = c["params"]
        d = c[metric]["difference"]
        if d["mean"] is None:
            continue
        lo, hi = d["ci95"]
        key_line = p.get(line)
        key_line = tuple(key_line) if isinstance(key_line, list) else key_line
        out.setdefault(p.get(panel), {}).setdefault(key_line, []).append(
            (float(p[x]), float(d["mean"]), float(lo), float(hi))
        )
    for lines in out.values():
        for pts in lines.values():
            pts.sort()
    return out


def plot_mechanism(
    curves: Sequence[Mapping[str, Any]],
    path: str | Path,
    axes_of: MechanismAxes | None = None,
    metrics: Sequence[str] = ("exertion_per_s", "exertion"),
) -> Path:
    """``a - b`` (mean and 95% interval over the paired trials) against ``x``: rows are ``metrics``,
    columns the values of ``panel``, lines the values of ``line`` (a dotted vertical line of the same
    colour where ``x`` equals a numeric ``line`` value: the planner as fast as the user). Below zero,
    ``a`` needs less."""
    axes_of = axes_of if axes_of is not None else MechanismAxes()
    a, b, x, line, panel = axes_of.a, axes_of.b, axes_of.x, axes_of.line, axes_of.panel
    plt = pyplot()
    series = {m: mechanism_series(curves, m, x=x, line=line, panel=panel) for m in metrics}
    panels = sorted({k for s in series.values() for k in s}, key=str)
    lines = sorted({k for s in series.values() for ls in s.values() for k in ls}, key=str)
    colours = {v: f"C{i}" for i, v in enumerate(lines)}
    fig, axes = plt.subplots(len(metrics), max(1, len(panels)), figsize=(4.6 * max(1, len(panels)), 3.4 * len(metrics)),
                             squeeze=False, sharex=True)  # fmt: skip
    for r, m in enumerate(metrics):
        for c, pv in enumerate(panels):
            ax = axes[r][c]
            ax.axhline(0.0, color="k", lw=0.8)
            for lv, pts in sorted(series[m].get(pv, {}).items(), key=lambda kv: str(kv[0])):
                xs = [q[0] for q in pts]
                ax.plot(xs, [q[1] for q in pts], "o-", color=colours[lv], label=f"{line} {lv}")
                ax.fill_between(xs, [q[2] for q in pts], [q[3] for q in pts], color=colours[lv], alpha=0.15)
                if isinstance(lv, int | float) and not isinstance(lv, bool):
                    ax.axvline(float(lv), color=colours[lv], ls=":", lw=1.0)
            if r == 0:
                ax.set_title(f"{panel} {pv}" if pv is not None else "")
            if r == len(metrics) - 1:
                ax.set_xlabel(x)
            if c == 0:
                ax.set_ylabel(f"{a} - {b}\n{_LABELS.get(m, m)}")
            ax.grid(alpha=0.3)
    axes[0][0].legend(fontsize=8)
    fig.suptitle(f"{a} - {b} over the same trials (below 0: {a} needs less); dotted: {x} = {line}", fontsize=10)
    fig.tight_layout()
    return save(fig, path)


def versus_series(rows: Sequence[Mapping[str, Any]], metric: str) -> list[tuple[str, str, float, float, float]]:
    """``(row label, policy, mean, lo, hi)`` of ``metric``'s paired difference from the ``versus``
    policy for every row of :func:`~wheelchair_assist.experiments.mechanism.point_table` that has one
    (the label: the family, if any, and the point's parameters), in the rows' order."""
    out = []
    for r in rows:
        versus = r.get("versus")
        if versus is None:
            continue
        d = r[f"{metric} - {versus}"]
        if d["mean"] is None:
            continue
        lo, hi = d["ci95"]
        lo, hi = (d["mean"], d["mean"]) if lo is None or hi is None else (lo, hi)
        point = ", ".join(f"{k.rpartition('.')[2]} {v}" for k, v in sorted(r["params"].items())) or "defaults"
        label = f"{r['family']}: {point}" if r.get("family") is not None else point
        out.append((label, str(r["policy"]), float(d["mean"]), float(lo), float(hi)))
    return out


def plot_versus(rows: Sequence[Mapping[str, Any]], metrics: Sequence[str], path: str | Path) -> Path:
    """Each row's paired difference from the ``versus`` policy (mean and 95% interval over the same
    trials), one panel per metric, one line per point (and family), one colour per policy: where the
    interval crosses 0 the sweep cannot tell the point from the reference."""
    plt = pyplot()
    series = {m: versus_series(rows, m) for m in metrics}
    labels = list(dict.fromkeys(q[0] for s in series.values() for q in s))
    if not labels:
        raise ValueError("no row has a paired difference to plot (give --versus POLICY)")
    policies = list(dict.fromkeys(q[1] for s in series.values() for q in s))
    colours = {p: f"C{i}" for i, p in enumerate(policies)}
    versus = next(str(r["versus"]) for r in rows if r.get("versus") is not None)
    ncols = min(3, len(metrics))
    nrows = -(-len(metrics) // ncols)
    height = 1.0 + 0.26 * len(labels) * max(1, len(policies)) ** 0.5
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.4 * ncols + 2.8, height * nrows), squeeze=False, sharey=True)
    step = 0.6 / max(1, len(policies))
    for c, m in enumerate(metrics):
        ax = axes[c // ncols][c % ncols]
        ax.axvline(0.0, color="k", lw=0.8)
        for label, policy, mean, lo, hi in series[m]:
            y = labels.index(label) + (policies.index(policy) - (len(policies) - 1) / 2) * step
            ax.plot([lo, hi], [y, y], color=colours[policy], lw=2)
            ax.plot([mean], [y], "o", color=colours[policy], label=policy)
        ax.set_title(f"{m} - {versus}", fontsize=9)
        ax.grid(alpha=0.3)
    for c in range(len(metrics), nrows * ncols):
        axes[c // ncols][c % ncols].set_visible(False)
    for row in axes:
        row[0].set_yticks(range(len(labels)))
        row[0].set_yticklabels(labels, fontsize=7)
    axes[0][0].invert_yaxis()
    handles, names = axes[0][0].get_legend_handles_labels()
    seen = dict(zip(names, handles, strict=True))
    if len(seen) > 1:
        axes[0][ncols - 1].legend(seen.values(), seen.keys(), fontsize=8)
    fig.suptitle(f"paired differences from {versus} over the same scenes and seeds (mean, 95% interval)", fontsize=10)
    fig.tight_layout()
    return save(fig, path)


__all__ = ["MechanismAxes", "mechanism_series", "plot_mechanism", "plot_versus", "versus_series"]
