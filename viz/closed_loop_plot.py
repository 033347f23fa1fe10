"""The figure of a closed-loop MuJoCo run, like the paper's Fig. 6."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import mujoco
import numpy as np
from matplotlib.figure import Figure

from scenarios.result import RunResult
from sim.scene import RobotFacts, load_model
from viz import plot_common as pc
from viz.closed_loop_view import SIDES, ClosedLoopView
from viz.geometry import contact_intervals, last_of_each_step
from viz.style import DEFAULT_PLOT_STYLE, PlotStyle


def _plane(fig: Figure, grid, view: ClosedLoopView, style: PlotStyle) -> None:
    """x-y plane: footprints of every contact interval, the NMPC's footstep of every step and its planned final
    DCMs, CoM / CoP / DCM paths, push arrow."""
    ax, s = fig.add_subplot(grid[0, :]), view.series
    half = np.zeros(2) if view.point_feet else view.sole_half_sizes[0]
    mids = np.array([s.sole_pos[(start + stop) // 2, foot] for foot, start, stop in contact_intervals(s.in_contact)])
    pc.feet(ax, mids.reshape(-1, 3), half, style, "contacts" if view.point_feet else "footprints")
    if view.nmpc is not None:
        last = last_of_each_step(view.nmpc.support_side)
        pc.feet(ax, view.nmpc.step_location[last], half, style, "NMPC planned footsteps", fill=False)
        final = view.nmpc.step_location[:, :2] + view.nmpc.final_dcm_offset
        ax.plot(final[:, 0], final[:, 1], ".", color=style.final_dcm, ms=3, label="planned final DCM")
    for values, color, label, alpha in ((s.com, style.com, "CoM", 1.0), (s.cop, style.cop, "CoP measured", 0.8),
                                        (s.dcm, style.dcm, "DCM", 0.7)):
        ax.plot(values[:, 0], values[:, 1], color=color, lw=style.line_width, alpha=alpha, label=label)
    if view.push_interval is not None:
        k = int(np.argmax(np.linalg.norm(s.push_force, axis=1)))
        pc.push_arrow(ax, s.com[k, :2], s.push_force[k], style)
    pc.finish_plane_axis(ax)


def _cop_dcm_panels(fig: Figure, grid, view: ClosedLoopView, style: PlotStyle) -> None:
    """CoP x and y (measured, planned, support bounds); DCM with the planned final DCM offset vs its bounds and the
    measured DCM minus the plan's at each update."""
    s, nmpc, push = view.series, view.nmpc, view.push_interval
    for col, axis in enumerate("xy"):
        ax = fig.add_subplot(grid[1, col])
        pc.shade(ax, push, style, label=True)
        ax.plot(s.t, s.cop[:, col], color=style.cop, lw=style.line_width, label="measured")
        if nmpc is not None:
            ax.step(nmpc.t, nmpc.planned_cop[:, col], where="post", color=style.cop_planned, label="planned (NMPC)")
        ax.plot(s.t, view.support_bounds[:, 2 * col], color=style.bound, ls=style.bound_linestyle,
                label="support bounds")
        ax.plot(s.t, view.support_bounds[:, 2 * col + 1], color=style.bound, ls=style.bound_linestyle)
        pc.finish_time_axis(ax, f"{axis} [m]", f"CoP {axis}")
    ax = fig.add_subplot(grid[1, 2])
    pc.shade(ax, push, style)
    ax.plot(s.t, s.dcm[:, 0], color=style.dcm, lw=style.line_width, label="DCM x")
    ax.plot(s.t, s.dcm[:, 1], color=style.cop, lw=style.line_width, label="DCM y")
    title = "DCM"
    if nmpc is not None:
        ax.step(nmpc.t, nmpc.final_dcm_offset[:, 0], where="post", color=style.final_dcm, label="final offset x")
        ax.step(nmpc.t, nmpc.final_dcm_offset[:, 1], where="post", color=style.final_dcm, ls=":",
                label="final offset y")
        for i in range(4):
            ax.step(nmpc.t, nmpc.dcm_bounds[:, i], where="post", color=style.bound, ls=style.bound_linestyle, lw=0.8,
                    label="bounds (10)" if i == 0 else None)
        for k, (axis, marker) in enumerate((("x", "."), ("y", "+"))):
            ax.plot(nmpc.t, nmpc.dcm_error[:, k], marker, color=style.dcm, ms=3,
                    label=f"DCM {axis} minus the plan's, at updates")
        title = "DCM and final DCM offset vs bounds"
    pc.finish_time_axis(ax, "[m]", title)


def _normal_forces(ax, view: ClosedLoopView, style: PlotStyle) -> None:
    for k, side in enumerate(SIDES):
        ax.plot(view.series.t, view.series.measured_normal_force[:, k], lw=style.line_width, label=side)


def _torque_panel(ax, view: ClosedLoopView, torque_limits: np.ndarray, style: PlotStyle) -> None:
    """The largest |tau| / limit over the joints at every sample, against 1."""
    tau = view.series.tau
    if torque_limits.size != tau.shape[1]:
        raise ValueError(f"torque limits have {torque_limits.size} values, tau has {tau.shape[1]} joints")
    ax.plot(view.series.t, np.max(np.abs(tau) / torque_limits, axis=1), color=style.com, lw=style.line_width,
            label="max |tau| / limit")
    ax.axhline(1.0, color=style.fallen, ls=style.bound_linestyle, label="limit")
    pc.finish_time_axis(ax, "[-]", "joint torques vs limits")


def _solver_panel(ax, view: ClosedLoopView, style: PlotStyle) -> None:
    """NMPC solve time and iterations of every update, failed updates marked."""
    nmpc = view.nmpc
    if nmpc is not None:
        ax.plot(nmpc.t, nmpc.solve_ms, ".", color=style.dcm, label="solve time [ms]")
        ax.plot(nmpc.t, nmpc.iterations, ".", color=style.cop, label="iterations")
        failed = [t for t, status in zip(nmpc.t, nmpc.status) if status != "solved"]
        if failed:
            ax.plot(failed, np.zeros(len(failed)), "x", color=style.fallen, label="not solved")
    pc.finish_time_axis(ax, "[ms] / [-]", "NMPC solve time and iterations")


def _lower_panels(fig: Figure, grid, view: ClosedLoopView, torque_limits: np.ndarray, style: PlotStyle) -> None:
    """CoM height, body angles, slacks (or normal forces without NMPC); torques, forces and push, NMPC solver."""
    s = view.series
    axes = [[fig.add_subplot(grid[row, col]) for col in range(3)] for row in (2, 3)]
    for ax in (*axes[0], *axes[1][:2]):
        pc.shade(ax, view.push_interval, style)
    pc.height_panel(axes[0][0], s.t, s.com[:, 2] - view.ground, s.com_ref[:, 2] - view.ground, "reference", style)
    pc.angles_panel(axes[0][1], s.t, s.body_rpy, s.body_rpy_ref, style)
    if view.nmpc is not None:
        pc.slacks_panel(axes[0][2], view.nmpc.t, view.nmpc.slacks, style)
        _normal_forces(axes[1][1], view, style)
    else:
        _normal_forces(axes[0][2], view, style)
        pc.finish_time_axis(axes[0][2], "F_z [N]", "normal forces (no NMPC slacks)")
    _torque_panel(axes[1][0], view, torque_limits, style)
    axes[1][1].plot(s.t, np.linalg.norm(s.push_force, axis=1), color=style.com, ls=":", lw=style.line_width,
                    label="push |F|")
    pc.finish_time_axis(axes[1][1], "[N]", "contact normal forces and push")
    _solver_panel(axes[1][2], view, style)


def _angular_momentum_panels(fig: Figure, grid, view: ClosedLoopView, style: PlotStyle) -> None:
    """The hip strategy's chain (:mod:`sim.momentum`): planned (the NMPC's flywheel) against measured centroidal
    angular momentum, and the CoP - CMP offset it makes in x and y."""
    s = view.series
    sampled = s.angular_momentum.shape[0] == s.t.size
    axes = [fig.add_subplot(grid[4, col]) for col in range(3)]
    for ax in axes:
        pc.shade(ax, view.push_interval, style)
    if sampled:
        for k, axis, ls in ((0, "x", ":"), (1, "y", "-")):
            axes[0].plot(s.t, s.angular_momentum_ref[:, k], color=style.cop_planned, ls=ls, label=f"L_{axis} planned")
            axes[0].plot(s.t, s.angular_momentum[:, k], color=style.com, ls=ls, lw=style.line_width,
                         label=f"L_{axis} measured")
            axes[1 + k].plot(s.t, s.cmp_offset_ref[:, k], color=style.cop_planned, label="planned (flywheel)")
            axes[1 + k].plot(s.t, s.cmp_offset[:, k], color=style.cop, lw=style.line_width, alpha=0.8,
                             label="measured (contact moment)")
    pc.finish_time_axis(axes[0], "[N m s]", "centroidal angular momentum")
    for k, axis in enumerate("xy"):
        pc.finish_time_axis(axes[1 + k], f"{axis} [m]", f"CoP - CMP {axis}")


def closed_loop_figure(result: RunResult, model_or_torque_limits: mujoco.MjModel | Sequence[float] | np.ndarray,
                       style: PlotStyle = DEFAULT_PLOT_STYLE) -> Figure:
    """The figure of ``plot_closed_loop``, not yet saved."""
    if isinstance(model_or_torque_limits, mujoco.MjModel):
        model = model_or_torque_limits
        limits = np.asarray(model.actuator_ctrlrange, dtype=float)[:, 1]
    else:
        model = load_model(feet=result.feet)  # the soles of the run's feet
        limits = np.asarray(model_or_torque_limits, dtype=float).ravel()
    view = ClosedLoopView.of(result, RobotFacts.from_model(model))
    fig, grid = pc.new_figure(4, style)
    fig.suptitle(f"{result.scenario} ({result.planner}, {result.feet} feet): {result.verdict.value}")
    _plane(fig, grid, view, style)
    _cop_dcm_panels(fig, grid, view, style)
    _lower_panels(fig, grid, view, limits, style)
    _angular_momentum_panels(fig, grid, view, style)
    return fig


def plot_closed_loop(result: RunResult, path: Path | str,
                     model_or_torque_limits: mujoco.MjModel | Sequence[float] | np.ndarray, *,
                     style: PlotStyle = DEFAULT_PLOT_STYLE) -> Path:
    """Write the figure of a closed-loop run to ``path``; returns the path written.

    ``model_or_torque_limits`` is the run's MuJoCo model (soles and actuator limits), or the torque limits [N m]
    in actuator order (the soles are then those of ``load_model(feet=result.feet)``).

    Panels: the x-y plane (CoM, measured CoP, DCM, footprints of every contact interval, NMPC footsteps and
    planned final DCMs, push arrow); CoP x and y measured vs planned vs the support bounds (axis-aligned box of
    the soles in contact); DCM and the NMPC final DCM offset vs its bounds; CoM height vs reference; body roll /
    pitch vs reference; CoP slacks (or normal forces without NMPC); max |tau| / limit; contact normal forces and
    push; NMPC solve time and iterations; planned against measured centroidal angular momentum and CoP - CMP offset
    in x and y (the hip strategy). The push interval is shaded.

    Raises:
        ValueError: unsupported suffix (checked before drawing), no series, or torque limits of the wrong width.
    """
    pc.check_plot_path(path)
    return pc.save(closed_loop_figure(result, model_or_torque_limits, style), path)
