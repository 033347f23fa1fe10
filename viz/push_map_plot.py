"""The figures of push-recovery capability maps (:class:`scenarios.push_map.PushMap`): a polar heat map per map,
direction as the angle (0 deg = +x forward, counter-clockwise), phase as the radius (0 at the centre), the colour
the cell's max recovered push as a velocity change; the worst cell is marked, missing cells are left blank."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from scenarios.push_map import PushMap
from viz import plot_common as pc
from viz.style import DEFAULT_PLOT_STYLE, PlotStyle

COLOUR_MAP = "viridis"
"""Colours of the max delta-v (dark = weak)."""
COLOUR_LABEL = "max recovered delta-v [m/s]"
"""Label of the colour bar."""
WORST_MARKER = {"marker": "X", "s": 140, "color": "tab:red", "edgecolors": "white", "linewidths": 1.2, "zorder": 5}
"""How the worst cell is marked."""
MAP_SIZE_IN = 4.6
"""Width and height of one polar panel [inch]."""
COLOUR_BAR_WIDTH_IN = 1.0
"""Room for the colour bar [inch]."""


def _edges(count: int, span: float, centred: bool) -> np.ndarray:
    """Cell edges of ``count`` evenly spaced values on ``span``; centred: each cell centred on its value."""
    step = span / count
    start = -step / 2.0 if centred else 0.0
    return start + step * np.arange(count + 1)


def _panel(ax, push_map: PushMap, norm: Normalize) -> None:
    grid = push_map.grid
    values = np.ma.masked_invalid(push_map.delta_v_grid())  # (directions, phases)
    theta = _edges(grid.directions, 2.0 * np.pi, centred=True)
    radius = _edges(grid.phases, 1.0, centred=False)
    mesh = ax.pcolormesh(theta, radius, values.T, cmap=COLOUR_MAP, norm=norm, shading="flat",
                         edgecolors="white", linewidth=0.5)
    worst = push_map.worst_cell()
    if worst is not None:
        index = grid.phase_values.index(worst[1])
        ax.scatter([np.radians(worst[0])], [(radius[index] + radius[index + 1]) / 2.0], **WORST_MARKER)
    ax.set_xticks(np.radians(grid.directions_deg), [f"{d:g}" for d in grid.directions_deg], fontsize="x-small")
    ax.set_yticks(radius[:-1] + np.diff(radius) / 2.0, [f"{p:g}" for p in grid.phase_values], fontsize="x-small")
    ax.set_ylim(0.0, 1.0)
    ax.grid(False)
    mean, area = push_map.mean_delta_v(), push_map.capability_area()
    figures = [f"mean {mean:.3f} m/s" if mean is not None else "no cell finished"]
    if area is not None:
        figures.append(f"area {area:.3f} m$^2$/s$^2$")
    if worst is not None:
        figures.append(f"worst {push_map.delta_v(worst):.3f} m/s at {worst[0]:g} deg, phase {worst[1]:g}")
    ax.set_title(f"{push_map.map_set.label}\n" + "; ".join(figures), fontsize="small")
    return mesh


def push_map_figure(maps: Sequence[PushMap], style: PlotStyle = DEFAULT_PLOT_STYLE) -> Figure:
    """The maps side by side on one colour scale (a cell's colour compares across them), not yet saved.

    Raises:
        ValueError: no maps.
    """
    rows = list(maps)
    if not rows:
        raise ValueError("plot_push_map: no push maps to plot")
    values = np.concatenate([m.delta_v_grid().ravel() for m in rows])
    finite = values[np.isfinite(values)]
    top = float(finite.max()) if finite.size and finite.max() > 0.0 else 1.0
    norm = Normalize(vmin=0.0, vmax=top)
    fig = Figure(figsize=(MAP_SIZE_IN * len(rows) + COLOUR_BAR_WIDTH_IN, MAP_SIZE_IN + 0.6), dpi=style.dpi,
                 layout="constrained")
    FigureCanvasAgg(fig)
    axes = [fig.add_subplot(1, len(rows), index + 1, projection="polar") for index in range(len(rows))]
    mesh = None
    for ax, push_map in zip(axes, rows):
        mesh = _panel(ax, push_map, norm)
    fig.colorbar(mesh, ax=axes, label=COLOUR_LABEL, shrink=0.8)
    fig.suptitle("push-recovery capability map\ndirection [deg] as the angle, phase as the radius (0 at the centre), "
                 "X = the worst cell", fontsize="small")
    return fig


def plot_push_map(maps: Sequence[PushMap], path: Path | str, *, style: PlotStyle = DEFAULT_PLOT_STYLE) -> Path:
    """Write the polar heat map(s) of ``maps`` to ``path`` (several maps: side by side, one colour scale).

    Raises:
        ValueError: unsupported suffix (checked before drawing), or no maps.
    """
    pc.check_plot_path(path)
    return pc.save(push_map_figure(maps, style), path)
