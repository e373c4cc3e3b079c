"""The demonstration's figure: the pass from above and d_A, alpha_v, alpha_omega over time."""

from __future__ import annotations

from pathlib import Path
from typing import Protocol

import numpy as np

from ..config import SocialConfig
from ..social import personal_contour
from ._mpl import pyplot


class DemoTraceLike(Protocol):
    @property
    def t(self) -> np.ndarray: ...
    @property
    def x(self) -> np.ndarray: ...
    @property
    def y(self) -> np.ndarray: ...
    @property
    def d_A(self) -> np.ndarray: ...
    @property
    def alpha_v(self) -> np.ndarray: ...
    @property
    def alpha_omega(self) -> np.ndarray: ...
    @property
    def wall(self) -> np.ndarray: ...
    @property
    def person(self) -> tuple[float, float, float]: ...


def plot_demo(trace: DemoTraceLike, path: str | Path) -> Path:
    plt = pyplot()
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(8, 7), height_ratios=[1, 1.2])
    for seg in trace.wall:
        ax0.plot(seg[[0, 2]], seg[[1, 3]], color="k", lw=3)
    contour = personal_contour(np.array(trace.person), SocialConfig())
    ax0.fill(contour[:, 0], contour[:, 1], color="tab:orange", alpha=0.3, label="personal space (f >= 0.5)")
    ax0.plot(*trace.person[:2], "o", color="tab:orange")
    sc = ax0.scatter(trace.x, trace.y, c=trace.alpha_omega, cmap="viridis", s=8, vmin=0, vmax=1)
    fig.colorbar(sc, ax=ax0, label="alpha_omega")
    ax0.set_aspect("equal")
    ax0.set_xlabel("x [m]")
    ax0.set_ylabel("y [m]")
    ax0.legend(loc="lower left", fontsize=8)
    ax0.set_title("Scripted pass along a wall and a standing person (proposed sharing)")
    ax1.plot(trace.t, trace.d_A, label="d_A [m]")
    ax1.plot(trace.t, trace.alpha_omega, label="alpha_omega")
    ax1.plot(trace.t, trace.alpha_v, label="alpha_v")
    ax1.axhline(0.5, color="grey", lw=0.5, ls=":")
    ax1.axhline(3.0, color="grey", lw=0.5, ls=":")
    ax1.set_xlabel("t [s]")
    ax1.set_ylim(-0.05, 3.2)
    ax1.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


__all__ = ["plot_demo"]
