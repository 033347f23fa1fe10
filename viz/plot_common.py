"""Matplotlib pieces shared by the figures: the grid, saving, push shading, feet, arrows and common panels.

Figures are drawn on :class:`matplotlib.figure.Figure` objects with the Agg canvas (no pyplot state, no display).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from viz.entities import SLACK_NAMES
from viz.plot_formats import check_plot_path
from viz.style import PlotStyle

N_COLUMNS = 3
"""Panels per row below the x-y plane."""
Interval = tuple[float, float]


def new_figure(rows: int, style: PlotStyle) -> tuple[Figure, Any]:
    """A figure with the x-y plane on top (spanning the columns) and ``rows`` rows of :data:`N_COLUMNS` panels."""
    height = rows * style.panel_height_in + style.plane_height_in
    fig = Figure(figsize=(N_COLUMNS * style.panel_width_in, height), dpi=style.dpi, layout="constrained")
    FigureCanvasAgg(fig)
    grid = fig.add_gridspec(rows + 1, N_COLUMNS, height_ratios=[style.plane_height_in] + [style.panel_height_in] * rows)
    return fig, grid


def save(fig: Figure, path: Path | str) -> Path:
    """Write ``fig`` to ``path`` (format from the suffix, see :data:`viz.plot_formats.SUPPORTED_PLOT_FORMATS`)."""
    out = check_plot_path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    return out


def shade(ax: Axes, interval: Interval | None, style: PlotStyle, label: bool = False) -> None:
    """Shade the push interval of a time panel."""
    if interval is not None:
        ax.axvspan(interval[0], interval[1], color=style.push, alpha=style.push_alpha, lw=0,
                   label="push" if label else None)


def rect(ax: Axes, center: Sequence[float], half: Sequence[float], color: str, *, fill: bool, ls: str = "-",
         alpha: float = 1.0, label: str | None = None) -> None:
    """An axis-aligned rectangle of half sizes ``half`` centred at ``center`` (x, y) [m]."""
    ax.add_patch(Rectangle((center[0] - half[0], center[1] - half[1]), 2 * half[0], 2 * half[1],
                           facecolor=color if fill else "none", edgecolor=color, linestyle=ls, alpha=alpha,
                           label=label))


def region(ax: Axes, center: Sequence[float], bounds: Sequence[float], color: str, ls: str,
           label: str | None = None) -> None:
    """The outline of the region center + [b0, b1] x [b2, b3] [m]."""
    b = [float(v) for v in bounds]
    ax.add_patch(Rectangle((center[0] + b[0], center[1] + b[2]), b[1] - b[0], b[3] - b[2], facecolor="none",
                           edgecolor=color, linestyle=ls, label=label))


def feet(ax: Axes, centers: np.ndarray, half: Sequence[float], style: PlotStyle, label: str, *,
         fill: bool = True, color: str | None = None) -> None:
    """Feet at ``centers`` (k, >= 2): rectangles of ``half``, or square markers when ``half`` is zero (point
    feet); solid and green (landed), or dashed outlines of ``color`` (planned, reference)."""
    color = color or style.foot
    if min(half) <= 0.0:
        ax.plot(centers[:, 0], centers[:, 1], "s", color=color, mfc=color if fill else "none", label=label)
        return
    for i, center in enumerate(centers):
        rect(ax, center, half, color, fill=fill, ls="-" if fill else style.bound_linestyle,
             alpha=style.foot_alpha if fill else 1.0, label=label if i == 0 else None)


def push_arrow(ax: Axes, tip_xy: np.ndarray, force: np.ndarray, style: PlotStyle) -> None:
    """The push as an arrow ending at the CoM where it acts, labelled with its magnitude."""
    tail = tip_xy - np.asarray(force[:2]) * style.arrow_m_per_N
    ax.annotate("", xy=tip_xy, xytext=tail, arrowprops={"arrowstyle": "->", "color": style.push, "lw": 2})
    ax.plot([], [], color=style.push, lw=2, label=f"push {np.linalg.norm(force):.0f} N")


def finish_plane_axis(ax: Axes) -> None:
    """Equal scaling, labels, grid and legend of the x-y plane panel."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small", loc="upper left", ncols=3)


def finish_time_axis(ax: Axes, ylabel: str, title: str) -> None:
    """Labels, title, grid and (when something is labelled) legend of a time panel."""
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize="medium")
    ax.grid(True, alpha=0.3)
    handles, _ = ax.get_legend_handles_labels()
    if handles:
        ax.legend(fontsize="x-small", loc="best")


def height_panel(ax: Axes, t: np.ndarray, height: np.ndarray, reference: np.ndarray, reference_label: str,
                 style: PlotStyle) -> None:
    """CoM height above the support [m] against its reference."""
    ax.plot(t, height, color=style.com, lw=style.line_width, label="CoM height")
    ax.plot(t, reference, color=style.reference, ls=style.bound_linestyle, label=reference_label)
    finish_time_axis(ax, "height above support [m]", "CoM height")


def angles_panel(ax: Axes, t: np.ndarray, rpy: np.ndarray, rpy_ref: np.ndarray | None, style: PlotStyle) -> None:
    """Body roll and pitch [deg] (and their references)."""
    for k, name in enumerate(("roll", "pitch")):
        line, = ax.plot(t, np.degrees(rpy[:, k]), lw=style.line_width, label=name)
        if rpy_ref is not None:
            ax.plot(t, np.degrees(rpy_ref[:, k]), color=line.get_color(), ls=style.bound_linestyle, label=f"{name} ref")
    finish_time_axis(ax, "angle [deg]", "body angles")


def slacks_panel(ax: Axes, t: np.ndarray, slacks: np.ndarray, style: PlotStyle) -> None:
    """The four CoP slacks of every NMPC update [m]."""
    for i, name in enumerate(SLACK_NAMES):
        ax.step(t, slacks[:, i], where="post", lw=style.line_width, label=name)
    finish_time_axis(ax, "slack [m]", "CoP slacks")
