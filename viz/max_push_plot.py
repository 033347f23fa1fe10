"""The figure of max-push searches (:class:`scenarios.max_push.MaxPushResult`)."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from scenarios.max_push import MaxPushResult
from viz import plot_common as pc
from viz.style import DEFAULT_PLOT_STYLE, PlotStyle

TRIALS_TITLE = "forces tried and verdict"
"""Title of the panel of forces tried."""
POLAR_TITLE = "max recoverable push [N] by direction (0 deg = +x forward)"
"""Title of the polar panel (several directions only)."""


def search_label(result: MaxPushResult) -> str:
    """What a search pushed: direction, reference generator (the NMPC's strategies or the LIP baseline), feet."""
    query = result.query
    planner = query.strategies_label or f"{query.planner} baseline"
    return f"{query.direction_deg:g} deg, {planner}, {query.feet} feet"


def _trials_panel(fig: Figure, ax, results: Sequence[MaxPushResult], style: PlotStyle) -> None:
    """Every force tried, one row per search, recovered / fell, and the max recovered push."""
    for i, result in enumerate(results):
        recovered = [force for force, ok in result.tried if ok]
        fell = [force for force, ok in result.tried if not ok]
        first = i == 0
        ax.plot(recovered, [i] * len(recovered), "o", color=style.recovered, label="recovered" if first else None)
        ax.plot(fell, [i] * len(fell), "x", color=style.fallen, ms=8, label="fell" if first else None)
        ax.plot([result.max_push_N], [i], "|", color=style.com, ms=18, mew=2, label="max recovered" if first else None)
    ax.set_yticks(range(len(results)), [search_label(r) for r in results], fontsize="small")
    ax.set_ylim(-0.7, len(results) - 0.3)
    ax.set_xlabel("push force [N]")
    ax.set_title(TRIALS_TITLE, fontsize="medium")
    ax.grid(True, axis="x", alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), fontsize="x-small", loc="outside lower center", ncols=3)


def _polar_panel(ax, results: Sequence[MaxPushResult]) -> None:
    """The max recoverable push per direction, one closed line per (reference generator, feet)."""
    groups: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for result in results:
        key = (result.query.strategies_label or f"{result.query.planner} baseline", result.query.feet)
        groups.setdefault(key, []).append((result.query.direction_deg, result.max_push_N))
    for (planner, feet), points in groups.items():
        points.sort()
        angles = np.radians([p[0] for p in points])
        values = [p[1] for p in points]
        if len(points) > 2:
            angles, values = np.append(angles, angles[0]), values + values[:1]
        ax.plot(angles, values, "o-", label=f"{planner}, {feet} feet")
    ax.set_title(POLAR_TITLE, fontsize="medium")
    ax.legend(fontsize="x-small", loc="lower left", bbox_to_anchor=(0.0, -0.25))


def max_push_figure(results: Sequence[MaxPushResult], style: PlotStyle = DEFAULT_PLOT_STYLE) -> Figure:
    """The figure of ``plot_max_push``, not yet saved.

    Raises:
        ValueError: no results.
    """
    rows = list(results)
    if not rows:
        raise ValueError("plot_max_push: no max-push results to plot")
    polar = len({r.query.direction_deg for r in rows}) > 1
    height = max(style.panel_height_in, style.max_push_row_height_in * len(rows)) + style.max_push_legend_height_in
    fig = Figure(figsize=(style.panel_width_in * (2.4 if polar else 1.6), height + (style.panel_height_in if polar else 0.0)),
                 dpi=style.dpi, layout="constrained")
    FigureCanvasAgg(fig)
    _trials_panel(fig, fig.add_subplot(1, 2 if polar else 1, 1), rows, style)
    if polar:
        _polar_panel(fig.add_subplot(1, 2, 2, projection="polar"), rows)
    return fig


def plot_max_push(results: Sequence[MaxPushResult], path: Path | str, *,
                  style: PlotStyle = DEFAULT_PLOT_STYLE) -> Path:
    """Write the figure of max-push searches to ``path``; returns the path written.

    Left: every force tried and its verdict (recovered / fell), one row per search, with the max recoverable push
    marked. Right, when the searches cover several directions: a polar chart of the max recoverable push per
    direction, one line per (strategies or baseline, feet).

    Raises:
        ValueError: unsupported suffix (checked before drawing), or no results.
    """
    pc.check_plot_path(path)
    return pc.save(max_push_figure(results, style), path)
