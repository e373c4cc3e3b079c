"""The oracle's way beside a trial's: where anyone could have got through, and where the chair went."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..geometry import FloatArray
from ._mpl import pyplot, save


def plot_oracle_way(
    segments: FloatArray,
    start: FloatArray,
    goal: FloatArray,
    way: FloatArray | None,
    trajectory: FloatArray | None,
    people: Sequence[FloatArray],
    path: str | Path,
    title: str = "",
    label: str = "the trial",
    way_label: str = "a way with no contact",
) -> Path:
    """One scene from above: the walls ``segments (S, 4)``, ``start`` and ``goal`` ``(2,)``, the
    people's tracks (each ``(T, 2)``, faint), a trial's ``trajectory (N, 2)`` (grey) and the oracle's
    ``way (K, 3)`` (time, x, y; coloured by time, legend ``way_label``), all in m."""
    plt = pyplot()
    pts = [np.asarray(segments, dtype=float).reshape(-1, 2), np.asarray(start, dtype=float)[:2].reshape(1, 2),
           np.asarray(goal, dtype=float)[:2].reshape(1, 2)]  # fmt: skip
    if way is not None:
        pts.append(np.asarray(way, dtype=float).reshape(-1, 3)[:, 1:])
    if trajectory is not None:
        pts.append(np.asarray(trajectory, dtype=float).reshape(-1, 2))
    ext = np.ptp(np.vstack(pts), axis=0) + 2.0
    wide = ext[0] > 1.6 * ext[1]  # a corridor: the colour bar goes under it
    fig, ax = plt.subplots(figsize=(10.0, min(8.0, 10.0 * ext[1] / ext[0] + 2.2)) if wide else (6.8, 5.8))
    for s in np.asarray(segments, dtype=float).reshape(-1, 4):
        ax.plot(s[[0, 2]], s[[1, 3]], color="k", lw=2)
    for xy in people:
        xy = np.asarray(xy, dtype=float).reshape(-1, 2)
        if xy.shape[0]:
            ax.plot(xy[:, 0], xy[:, 1], color="tab:orange", lw=0.6, alpha=0.35)
    if trajectory is not None and len(trajectory):
        tr = np.asarray(trajectory, dtype=float).reshape(-1, 2)
        ax.plot(tr[:, 0], tr[:, 1], color="0.35", lw=2.0, label=label)
        ax.plot(tr[-1, 0], tr[-1, 1], "x", color="0.2", ms=9, mew=2)
    if way is not None and len(way):
        w = np.asarray(way, dtype=float).reshape(-1, 3)
        sc = ax.scatter(w[:, 1], w[:, 2], c=w[:, 0], cmap="viridis", s=6, zorder=3, label=way_label)
        fig.colorbar(sc, ax=ax, label="time on the way [s]", orientation="horizontal" if wide else "vertical")
    ax.plot(*np.asarray(start, dtype=float)[:2], "ks", ms=6)
    ax.plot(*np.asarray(goal, dtype=float)[:2], "*", color="gold", mec="k", ms=14)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.12) if wide else (0.0, 1.0), fontsize=8, ncol=2 if wide else 1)
    if title:
        ax.set_title(title, fontsize=9)
    fig.tight_layout()
    return save(fig, path)


__all__ = ["plot_oracle_way"]
