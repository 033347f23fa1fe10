"""Matplotlib figures of runs: IPF scenarios (like the paper's Fig. 3), closed-loop runs (like Fig. 6), max push.

The figures are drawn on :class:`matplotlib.figure.Figure` objects with the Agg canvas (no pyplot state, no
display needed) and written to PNG (or any format matplotlib infers from the suffix). Each ``plot_*`` function
returns the path written. Time panels shade the push interval.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from sim.recording import SLACK_NAMES, as_float_array, SOLE_HALF_SIZE_M, ipf_context, support_bounds, support_height

__all__ = ["PlotStyle", "plot_closed_loop_result", "plot_ipf_result", "plot_max_push"]


@dataclass(frozen=True)
class PlotStyle:
    """Figure sizes and colours.

    Attributes:
        panel_width_in: width of one panel column [inch].
        panel_height_in: height of one panel row [inch].
        plane_height_in: height of the x-y plane panel [inch].
        dpi: resolution of raster output [dots per inch].
        push_alpha: opacity of the push-interval shading [-].
        foot_alpha: opacity of the landed-foot rectangles [-].
        line_width: width of the trajectory lines [pt].
        arrow_m_per_N: length of the push arrow in the x-y plane per newton [m/N].
        marker_time_offset_s: x and y markers of the same step are drawn this far apart in time [s].
    """

    panel_width_in: float = 4.6
    panel_height_in: float = 2.6
    plane_height_in: float = 4.2
    dpi: int = 110
    push_alpha: float = 0.2
    foot_alpha: float = 0.25
    line_width: float = 1.2
    arrow_m_per_N: float = 0.0005
    marker_time_offset_s: float = 0.02
    com: str = "black"
    cop: str = "tab:red"
    cop_planned: str = "tab:orange"
    dcm: str = "tab:blue"
    foot: str = "tab:green"
    reference: str = "0.5"
    final_dcm: str = "tab:purple"
    bound: str = "0.35"
    push: str = "tab:orange"
    recovered: str = "tab:green"
    fallen: str = "tab:red"


DEFAULT_PLOT_STYLE = PlotStyle()
"""Style used when none is given."""
N_COLUMNS = 3
"""Panels per row below the x-y plane."""
BOUND_LINESTYLE = "--"
MAX_PUSH_ROW_HEIGHT_IN = 0.35
"""Height of one search row of the max-push figure [inch]."""
MAX_PUSH_LEGEND_HEIGHT_IN = 1.0
"""Room for the axis label and legend below the max-push rows [inch]."""
"""Line style of bounds and references."""


def _figure(rows: int, style: PlotStyle, plane: bool = True) -> tuple[Figure, Any]:
    height = rows * style.panel_height_in + (style.plane_height_in if plane else 0.0)
    fig = Figure(figsize=(N_COLUMNS * style.panel_width_in, height), dpi=style.dpi, layout="constrained")
    FigureCanvasAgg(fig)
    ratios = ([style.plane_height_in] if plane else []) + [style.panel_height_in] * rows
    grid = fig.add_gridspec(len(ratios), N_COLUMNS, height_ratios=ratios)
    return fig, grid


def _save(fig: Figure, path: Path | str) -> Path:
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out)
    return out


def _arr(container: Mapping[str, Any] | None, key: str) -> np.ndarray | None:
    if not container or container.get(key) is None:
        return None
    arr = as_float_array(container[key])
    return arr if arr.size else None


def _series(result: Mapping[str, Any], what: str) -> Mapping[str, Any]:
    if not isinstance(result, Mapping):
        raise ValueError(f"{what}: result must be a dict, got {type(result).__name__}")
    series = result.get("series")
    if not isinstance(series, Mapping) or not series.get("t"):
        raise ValueError(f"{what}: result has no time series (result['series']['t'] is missing or empty)")
    return series


def _shade(ax: Axes, interval: tuple[float, float] | None, style: PlotStyle, label: bool = False) -> None:
    if interval is not None:
        ax.axvspan(interval[0], interval[1], color=style.push, alpha=style.push_alpha, lw=0,
                   label="push" if label else None)


def _rect(ax: Axes, center: Sequence[float], half: Sequence[float], color: str, *, fill: bool, ls: str = "-",
          alpha: float = 1.0, label: str | None = None) -> None:
    ax.add_patch(Rectangle((center[0] - half[0], center[1] - half[1]), 2 * half[0], 2 * half[1],
                           facecolor=color if fill else "none", edgecolor=color, linestyle=ls,
                           alpha=alpha, label=label))


def _push_arrow(ax: Axes, tip_xy: np.ndarray, force: np.ndarray, style: PlotStyle) -> None:
    """The push as an arrow ending at the CoM where it acts, labelled with its magnitude."""
    tail = tip_xy - np.asarray(force[:2]) * style.arrow_m_per_N
    ax.annotate("", xy=tip_xy, xytext=tail, arrowprops={"arrowstyle": "->", "color": style.push, "lw": 2})
    ax.plot([], [], color=style.push, lw=2, label=f"push {np.linalg.norm(force):.0f} N")


def _finish_plane_axis(ax: Axes) -> None:
    """Equal scaling, labels, grid and legend of the x-y plane panel."""
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="x-small", loc="upper left", ncols=3)


def _finish_time_axis(ax: Axes, ylabel: str, title: str) -> None:
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize="medium")
    ax.grid(True, alpha=0.3)
    handles, _ = ax.get_legend_handles_labels()
    if handles:
        ax.legend(fontsize="x-small", loc="best")


# ---------------------------------------------------------------------------------------------------------------
# IPF
# ---------------------------------------------------------------------------------------------------------------
def _reference_at_steps(series: Mapping[str, Any], steps: Sequence[Mapping[str, Any]]) -> list[np.ndarray]:
    """The reference location of each finished step: ``step_locations_ref[0]`` of the last update before it ends."""
    ut = _arr(series, "update_t")
    ref = _arr(series, "step_locations_ref")
    if ut is None or ref is None:
        return []
    out = []
    for s in steps:
        idx = int(np.searchsorted(ut, float(s["t_end"]), side="left")) - 1
        if idx >= 0:
            out.append(ref[idx, 0])
    return out


def plot_ipf_result(result: Mapping[str, Any], path: Path | str, *, style: PlotStyle = DEFAULT_PLOT_STYLE) -> Path:
    """Multi-panel figure of an IPF result, like the paper's Fig. 3; returns the path written.

    Panels: the x-y plane (CoM, CoP and DCM paths, landed feet as 0.20 x 0.10 m rectangles, reference footholds
    dashed, final DCM of every step with its bound region (10) around the new support, push arrow); CoP x and y
    vs the support-region bounds; the final DCM offset at every landing vs its bounds; CoM height vs reference;
    body roll / pitch; the four CoP slacks. The push interval is shaded.

    Raises:
        ValueError: the result has no series.
    """
    series = _series(result, "plot_ipf_result")
    steps = list(result.get("steps") or [])
    ctx = ipf_context(result)
    push = (ctx.push_start_s, ctx.push_start_s + ctx.push_duration_s) if ctx.push_start_s is not None else None
    t = np.asarray(series["t"], dtype=float)
    com, cop, dcm = _arr(series, "com_pos"), _arr(series, "cop"), _arr(series, "dcm")
    theta, support = _arr(series, "theta"), _arr(series, "support_location")
    fig, grid = _figure(2, style)
    fig.suptitle(f"{result.get('scenario', 'IPF run')}: CoP, DCM and footsteps"
                 + (" (diverged)" if result.get("diverged") else ""))

    ax = fig.add_subplot(grid[0, :])
    footholds = np.array(([support[0]] if support is not None else []) + [s["landing"] for s in steps]).reshape(-1, 3)
    references = np.array(_reference_at_steps(series, steps)).reshape(-1, 3)
    if ctx.point_feet:
        ax.plot(footholds[:, 0], footholds[:, 1], "s", color=style.foot, label="point feet")
        ax.plot(references[:, 0], references[:, 1], "s", mfc="none", color=style.reference, label="reference footholds")
    else:
        for i, f in enumerate(footholds):
            _rect(ax, f, SOLE_HALF_SIZE_M, style.foot, fill=True, alpha=style.foot_alpha,
                  label="feet" if i == 0 else None)
        for i, f in enumerate(references):
            _rect(ax, f, SOLE_HALF_SIZE_M, style.reference, fill=False, ls=BOUND_LINESTYLE,
                  label="reference footholds" if i == 0 else None)
    if com is not None:
        ax.plot(com[:, 0], com[:, 1], color=style.com, lw=style.line_width, label="CoM")
    if cop is not None:
        ax.plot(cop[:, 0], cop[:, 1], color=style.cop, lw=style.line_width, label="CoP")
    if dcm is not None:
        ax.plot(dcm[:, 0], dcm[:, 1], color=style.dcm, lw=style.line_width, alpha=0.7, label="DCM")
    for i, s in enumerate(steps):
        if s.get("final_dcm_offset") is None:
            continue
        land = np.asarray(s["landing"], dtype=float)
        final = land[:2] + np.asarray(s["final_dcm_offset"], dtype=float)
        ax.plot(final[0], final[1], "x", color=style.final_dcm, ms=7, label="final DCM of a step" if i == 0 else None)
        if s.get("bounds") is not None:
            b = np.asarray(s["bounds"], dtype=float)
            ax.add_patch(Rectangle((land[0] + b[0], land[1] + b[2]), b[1] - b[0], b[3] - b[2], facecolor="none",
                                   edgecolor=style.final_dcm, linestyle=BOUND_LINESTYLE,
                                   label="bound region (10)" if i == 0 else None))
    if push is not None and com is not None:
        k = int(np.clip(np.searchsorted(t, push[0]), 0, t.size - 1))
        _push_arrow(ax, com[k, :2], np.asarray(ctx.push_force_N), style)
    _finish_plane_axis(ax)

    for col, (axis, bounds) in enumerate((("x", ctx.cop_x_bounds), ("y", ctx.cop_y_bounds))):
        a = fig.add_subplot(grid[1, col])
        _shade(a, push, style, label=True)
        if cop is not None:
            a.plot(t, cop[:, col], color=style.cop, lw=style.line_width, label=f"CoP {axis}")
        if support is not None:
            a.plot(t, support[:, col] + bounds[0], color=style.bound, ls=BOUND_LINESTYLE, label="support bounds")
            a.plot(t, support[:, col] + bounds[1], color=style.bound, ls=BOUND_LINESTYLE)
        if dcm is not None:
            a.plot(t, dcm[:, col], color=style.dcm, lw=style.line_width, alpha=0.6, label=f"DCM {axis}")
        _finish_time_axis(a, f"{axis} [m]", f"CoP {axis} vs support region")

    a = fig.add_subplot(grid[1, 2])
    _shade(a, push, style)
    done = [s for s in steps if s.get("final_dcm_offset") is not None and s.get("bounds") is not None]
    if done:
        st = np.array([float(s["t_end"]) for s in done])
        off = np.array([s["final_dcm_offset"] for s in done], dtype=float)
        b = np.array([s["bounds"] for s in done], dtype=float)
        for k, (axis, color) in enumerate((("x", style.dcm), ("y", style.cop))):
            ts = st + (k - 0.5) * style.marker_time_offset_s
            a.vlines(ts, b[:, 2 * k], b[:, 2 * k + 1], color=color, alpha=0.4, lw=4, label=f"bounds {axis} (10)")
            a.plot(ts, off[:, k], "o", color=color, label=f"offset {axis}")
    _finish_time_axis(a, "offset [m]", "final DCM offset at each landing")

    a = fig.add_subplot(grid[2, 0])
    _shade(a, push, style)
    if com is not None:
        ground = support[:, 2] if support is not None else np.zeros(t.size)
        a.plot(t, com[:, 2] - ground, color=style.com, lw=style.line_width, label="CoM height")
        if ctx.com_height is not None:
            a.plot(t, ctx.com_height(t), color=style.reference, ls=BOUND_LINESTYLE, label="reference h_c")
    _finish_time_axis(a, "height above support [m]", "CoM height")

    a = fig.add_subplot(grid[2, 1])
    _shade(a, push, style)
    if theta is not None:
        a.plot(t, np.degrees(theta[:, 0]), lw=style.line_width, label="roll")
        a.plot(t, np.degrees(theta[:, 1]), lw=style.line_width, label="pitch")
    _finish_time_axis(a, "angle [deg]", "body angles")

    a = fig.add_subplot(grid[2, 2])
    _shade(a, push, style)
    ut, slacks = _arr(series, "update_t"), _arr(series, "slacks")
    if ut is not None and slacks is not None:
        for i, name in enumerate(SLACK_NAMES):
            a.step(ut, slacks[:, i], where="post", lw=style.line_width, label=name)
    _finish_time_axis(a, "slack [m]", "CoP slacks")
    return _save(fig, path)


# ---------------------------------------------------------------------------------------------------------------
# closed loop
# ---------------------------------------------------------------------------------------------------------------
def _push_interval(result: Mapping[str, Any], t: np.ndarray, push_force: np.ndarray | None) -> tuple[float, float] | None:
    push = result.get("push")
    start = push.get("start_s", push.get("time_s")) if isinstance(push, Mapping) else None
    if start is not None:
        return float(start), float(start) + float(push.get("duration_s", 0.0))
    if push_force is not None:
        active = np.linalg.norm(push_force, axis=1) > 0.0
        if np.any(active):
            idx = np.flatnonzero(active)
            return float(t[idx[0]]), float(t[idx[-1]])
    return None


FOOTHOLD_CHANGE_M = 1e-3
"""A support location moving more than this between two NMPC updates marks a new step [m]."""


def _final_plans(step: np.ndarray, support: np.ndarray | None, sides: Sequence[str] | None = None) -> np.ndarray:
    """The planned next footstep of the last NMPC update of every step (the one the robot landed on).

    Steps are told apart by the support side when given, else by the support location moving.
    """
    if sides is not None and len(sides) == step.shape[0]:
        changed = np.array([a != b for a, b in zip(sides[:-1], sides[1:])], dtype=bool)
        return step[np.append(np.flatnonzero(changed), step.shape[0] - 1)]
    if support is None or support.shape[0] != step.shape[0]:
        return np.unique(np.round(step[:, :2] / FOOTHOLD_CHANGE_M) * FOOTHOLD_CHANGE_M, axis=0)
    moved = np.linalg.norm(np.diff(support[:, :2], axis=0), axis=1) > FOOTHOLD_CHANGE_M
    last = np.append(np.flatnonzero(moved), step.shape[0] - 1)
    return step[last]


def _contact_intervals(contact: np.ndarray) -> list[tuple[int, int, int]]:
    """(foot, first sample, last sample) of every contact interval."""
    out = []
    for k in range(contact.shape[1]):
        c = contact[:, k].astype(int)
        edges = np.diff(np.concatenate([[0], c, [0]]))
        for start, stop in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
            out.append((k, int(start), int(stop) - 1))
    return out


def plot_closed_loop_result(result: Mapping[str, Any], path: Path | str, *,
                            torque_limits: Sequence[float] | None = None,
                            style: PlotStyle = DEFAULT_PLOT_STYLE) -> Path:
    """Multi-panel figure of a closed-loop MuJoCo result, like the paper's Fig. 6; returns the path written.

    Panels: the x-y plane (CoM, measured / planned CoP, DCM, footprints of every contact interval, NMPC planned
    footsteps and final DCMs); CoP x and y measured vs planned vs the support bounds (axis-aligned box of the
    soles in contact); DCM (and the NMPC final DCM offset vs its bounds); CoM height vs reference; body roll /
    pitch vs reference; slacks (NMPC) or normal forces; torques (|tau| / limit with ``torque_limits`` in N m,
    actuator order, else max |tau|); NMPC solve time. Missing keys leave their panel empty.

    Raises:
        ValueError: the result has no series, or ``torque_limits`` does not match the torque width.
    """
    series = _series(result, "plot_closed_loop_result")
    nmpc = result.get("nmpc") if isinstance(result.get("nmpc"), Mapping) and result["nmpc"].get("t") else None
    t = np.asarray(series["t"], dtype=float)
    com, com_ref = _arr(series, "com"), _arr(series, "com_ref")
    rpy = _arr(series, "body_rpy") if series.get("body_rpy") else _arr(series, "base_rpy")
    rpy_ref = _arr(series, "body_rpy_ref")
    sole_pos, contact = _arr(series, "sole_pos"), _arr(series, "in_contact")
    cop, cop_planned, dcm = _arr(series, "cop"), _arr(series, "cop_planned"), _arr(series, "dcm")
    tau, push_force = _arr(series, "tau"), _arr(series, "push_force")
    normal = _arr(series, "measured_normal_force")
    push = _push_interval(result, t, push_force)
    half = np.zeros((2, 2)) if result.get("feet") == "point" else np.tile(SOLE_HALF_SIZE_M, (2, 1))
    fig, grid = _figure(3, style)
    verdict = "fell" if result.get("fell") else "recovered"
    fig.suptitle(f"{result.get('scenario', 'closed loop')} ({result.get('planner', '')}, {result.get('feet', '')} feet): "
                 f"{verdict}")

    ax = fig.add_subplot(grid[0, :])
    if sole_pos is not None and contact is not None:
        draw_half = np.tile(SOLE_HALF_SIZE_M, (2, 1)) if result.get("feet") != "point" else half
        for i, (k, start, stop) in enumerate(_contact_intervals(contact.astype(bool))):
            mid = sole_pos[(start + stop) // 2, k]
            if result.get("feet") == "point":
                ax.plot(mid[0], mid[1], "s", color=style.foot, label="contacts" if i == 0 else None)
            else:
                _rect(ax, mid, draw_half[k], style.foot, fill=True, alpha=style.foot_alpha,
                      label="footprints" if i == 0 else None)
    if nmpc is not None:
        step = _arr(nmpc, "step_location")
        offset = _arr(nmpc, "final_dcm_offset")
        if step is not None:
            for i, s in enumerate(_final_plans(step, _arr(nmpc, "support_location"), nmpc.get("support_side"))):
                _rect(ax, s, SOLE_HALF_SIZE_M, style.foot, fill=False, ls=BOUND_LINESTYLE,
                      label="NMPC planned footsteps" if i == 0 else None)
            if offset is not None:
                final = step[:, :2] + offset
                ax.plot(final[:, 0], final[:, 1], ".", color=style.final_dcm, ms=3, label="planned final DCM")
    for arr, color, label, alpha in ((com, style.com, "CoM", 1.0), (cop, style.cop, "CoP measured", 0.8),
                                     (cop_planned, style.cop_planned, "CoP planned", 0.8),
                                     (dcm, style.dcm, "DCM", 0.7)):
        if arr is not None:
            ax.plot(arr[:, 0], arr[:, 1], color=color, lw=style.line_width, alpha=alpha, label=label)
    if push is not None and push_force is not None and com is not None:
        k = int(np.argmax(np.linalg.norm(push_force, axis=1)))
        _push_arrow(ax, com[k, :2], push_force[k], style)
    _finish_plane_axis(ax)

    bounds = support_bounds(sole_pos, contact.astype(bool), half) if sole_pos is not None and contact is not None else None
    for col, axis in enumerate("xy"):
        a = fig.add_subplot(grid[1, col])
        _shade(a, push, style, label=True)
        if cop is not None:
            a.plot(t, cop[:, col], color=style.cop, lw=style.line_width, label="measured")
        if cop_planned is not None:
            a.plot(t, cop_planned[:, col], color=style.cop_planned, lw=style.line_width, label="planned")
        elif nmpc is not None and _arr(nmpc, "planned_cop") is not None:
            a.step(np.asarray(nmpc["t"]), _arr(nmpc, "planned_cop")[:, col], where="post", color=style.cop_planned,
                   label="planned (NMPC)")
        if bounds is not None:
            a.plot(t, bounds[:, 2 * col], color=style.bound, ls=BOUND_LINESTYLE, label="support bounds")
            a.plot(t, bounds[:, 2 * col + 1], color=style.bound, ls=BOUND_LINESTYLE)
        _finish_time_axis(a, f"{axis} [m]", f"CoP {axis}")

    a = fig.add_subplot(grid[1, 2])
    _shade(a, push, style)
    if dcm is not None:
        a.plot(t, dcm[:, 0], color=style.dcm, lw=style.line_width, label="DCM x")
        a.plot(t, dcm[:, 1], color=style.cop, lw=style.line_width, label="DCM y")
    title = "DCM"
    if nmpc is not None and _arr(nmpc, "final_dcm_offset") is not None:
        ut, off, b = np.asarray(nmpc["t"], dtype=float), _arr(nmpc, "final_dcm_offset"), _arr(nmpc, "dcm_bounds")
        a.step(ut, off[:, 0], where="post", color=style.final_dcm, label="final offset x")
        a.step(ut, off[:, 1], where="post", color=style.final_dcm, ls=":", label="final offset y")
        if b is not None:
            for i in range(4):
                a.step(ut, b[:, i], where="post", color=style.bound, ls=BOUND_LINESTYLE, lw=0.8,
                       label="bounds (10)" if i == 0 else None)
        title = "DCM and final DCM offset vs bounds"
    _finish_time_axis(a, "[m]", title)

    a = fig.add_subplot(grid[2, 0])
    _shade(a, push, style)
    ground = support_height(sole_pos, contact.astype(bool) if contact is not None else None, t.size)
    if com is not None:
        a.plot(t, com[:, 2] - ground, color=style.com, lw=style.line_width, label="CoM height")
    if com_ref is not None:
        a.plot(t, com_ref[:, 2] - ground, color=style.reference, ls=BOUND_LINESTYLE, label="reference")
    _finish_time_axis(a, "height above support [m]", "CoM height")

    a = fig.add_subplot(grid[2, 1])
    _shade(a, push, style)
    for k, name in enumerate(("roll", "pitch")):
        if rpy is not None:
            line, = a.plot(t, np.degrees(rpy[:, k]), lw=style.line_width, label=name)
            if rpy_ref is not None:
                a.plot(t, np.degrees(rpy_ref[:, k]), color=line.get_color(), ls=BOUND_LINESTYLE, label=f"{name} ref")
    _finish_time_axis(a, "angle [deg]", "body angles")

    a = fig.add_subplot(grid[2, 2])
    _shade(a, push, style)
    slacks = _arr(nmpc, "slacks") if nmpc is not None else None
    if slacks is not None:
        for i, name in enumerate(SLACK_NAMES):
            a.step(np.asarray(nmpc["t"]), slacks[:, i], where="post", lw=style.line_width, label=name)
        _finish_time_axis(a, "slack [m]", "CoP slacks")
    else:
        if normal is not None:
            for k, side in enumerate(("left", "right")):
                a.plot(t, normal[:, k], lw=style.line_width, label=side)
        _finish_time_axis(a, "F_z [N]", "normal forces (no NMPC slacks)")

    a = fig.add_subplot(grid[3, 0])
    _shade(a, push, style)
    if tau is not None:
        if torque_limits is not None:
            limits = np.asarray(torque_limits, dtype=float).ravel()
            if limits.size != tau.shape[1]:
                raise ValueError(f"torque_limits has {limits.size} values, tau has {tau.shape[1]} joints")
            a.plot(t, np.max(np.abs(tau) / limits, axis=1), color=style.com, lw=style.line_width, label="max |tau| / limit")
            a.axhline(1.0, color=style.fallen, ls=BOUND_LINESTYLE, label="limit")
            _finish_time_axis(a, "[-]", "joint torques vs limits")
        else:
            a.plot(t, np.max(np.abs(tau), axis=1), color=style.com, lw=style.line_width, label="max |tau|")
            _finish_time_axis(a, "[N m]", "joint torques")
    else:
        _finish_time_axis(a, "[N m]", "joint torques (not recorded)")

    a = fig.add_subplot(grid[3, 1])
    _shade(a, push, style)
    if normal is not None and slacks is not None:
        for k, side in enumerate(("left", "right")):
            a.plot(t, normal[:, k], lw=style.line_width, label=side)
    if push_force is not None:
        a.plot(t, np.linalg.norm(push_force, axis=1), color=style.com, ls=":", lw=style.line_width, label="push |F|")
    _finish_time_axis(a, "[N]", "contact normal forces and push")

    a = fig.add_subplot(grid[3, 2])
    if nmpc is not None and _arr(nmpc, "solve_ms") is not None:
        ut = np.asarray(nmpc["t"], dtype=float)
        a.plot(ut, _arr(nmpc, "solve_ms"), ".", color=style.dcm, label="solve time [ms]")
        if _arr(nmpc, "iterations") is not None:
            a.plot(ut, _arr(nmpc, "iterations"), ".", color=style.cop, label="iterations")
        status = nmpc.get("status") or []
        failed = [tt for tt, s in zip(ut, status) if s != "solved"]
        if failed:
            a.plot(failed, np.zeros(len(failed)), "x", color=style.fallen, label="not solved")
    _finish_time_axis(a, "[ms] / [-]", "NMPC solve time and iterations")
    return _save(fig, path)


# ---------------------------------------------------------------------------------------------------------------
# max push
# ---------------------------------------------------------------------------------------------------------------
def _max_push_label(row: Mapping[str, Any]) -> str:
    return f"{row.get('direction_deg', 0.0):g} deg, {row.get('strategies', '?')}, {row.get('feet', '?')} feet"


def plot_max_push(results: Sequence[Mapping[str, Any]], path: Path | str, *,
                  style: PlotStyle = DEFAULT_PLOT_STYLE) -> Path:
    """Figure of max-push searches (rows of ``sim.max_push.MaxPushResult.to_json()``); returns the path written.

    Left: every force tried (N) and its verdict (recovered / fell), one row per search, with the max
    recoverable push marked. Right, when the searches cover several directions: a polar chart of the max
    recoverable push per direction, one line per (strategies, feet).

    Raises:
        ValueError: no results, or a row without ``max_push_N`` / ``tried`` (named in the message).
    """
    rows = list(results)
    if not rows:
        raise ValueError("plot_max_push: results is empty")
    for i, row in enumerate(rows):
        for key in ("max_push_N", "tried"):
            if key not in row:
                raise ValueError(f"plot_max_push: result {i} has no {key!r}")
    directions = sorted({float(r.get("direction_deg", 0.0)) for r in rows})
    polar = len(directions) > 1
    height = max(style.panel_height_in, MAX_PUSH_ROW_HEIGHT_IN * len(rows)) + MAX_PUSH_LEGEND_HEIGHT_IN
    fig = Figure(figsize=(style.panel_width_in * (2.4 if polar else 1.6), height + (style.panel_height_in if polar else 0.0)),
                 dpi=style.dpi, layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 2 if polar else 1, 1)
    for i, row in enumerate(rows):
        tried = [(float(f), bool(ok)) for f, ok in row["tried"]]
        ok_f = [f for f, ok in tried if ok]
        bad_f = [f for f, ok in tried if not ok]
        ax.plot(ok_f, [i] * len(ok_f), "o", color=style.recovered, label="recovered" if i == 0 else None)
        ax.plot(bad_f, [i] * len(bad_f), "x", color=style.fallen, ms=8, label="fell" if i == 0 else None)
        ax.plot([row["max_push_N"]], [i], "|", color=style.com, ms=18, mew=2, label="max recovered" if i == 0 else None)
    ax.set_yticks(range(len(rows)), [_max_push_label(r) for r in rows], fontsize="small")
    ax.set_ylim(-0.7, len(rows) - 0.3)
    ax.set_xlabel("push force [N]")
    ax.set_title("forces tried and verdict", fontsize="medium")
    ax.grid(True, axis="x", alpha=0.3)
    fig.legend(*ax.get_legend_handles_labels(), fontsize="x-small", loc="outside lower center", ncols=3)
    if polar:
        pax = fig.add_subplot(1, 2, 2, projection="polar")
        groups: dict[tuple[str, str], list[tuple[float, float]]] = {}
        for row in rows:
            key = (str(row.get("strategies", "?")), str(row.get("feet", "?")))
            groups.setdefault(key, []).append((float(row.get("direction_deg", 0.0)), float(row["max_push_N"])))
        for (strategies, feet), pts in groups.items():
            pts.sort()
            ang = np.radians([p[0] for p in pts])
            val = [p[1] for p in pts]
            if len(pts) > 2:
                ang, val = np.append(ang, ang[0]), val + val[:1]
            pax.plot(ang, val, "o-", label=f"{strategies}, {feet} feet")
        pax.set_title("max recoverable push [N] by direction (0 deg = +x forward)", fontsize="medium")
        pax.legend(fontsize="x-small", loc="lower left", bbox_to_anchor=(0.0, -0.25))
    return _save(fig, path)
