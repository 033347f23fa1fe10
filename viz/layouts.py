"""Default viewer layouts (blueprints) stored in the recordings."""

from __future__ import annotations

import rerun.blueprint as rrb


def _plot(name: str, origin: str) -> rrb.TimeSeriesView:
    return rrb.TimeSeriesView(name=name, origin=origin)


def _balance_tab() -> rrb.Grid:
    """CoP and DCM (the paper's Fig. 3 / Fig. 6 plots), CoM height, body angles and slacks."""
    return rrb.Grid(
        _plot("CoP x [m]", "plots/cop/x"),
        _plot("CoP y [m]", "plots/cop/y"),
        _plot("DCM [m]", "plots/dcm"),
        _plot("CoM height [m]", "plots/com_height"),
        _plot("body angles [rad]", "plots/body_angles"),
        _plot("CoP slacks [m]", "plots/slacks"),
        name="balance",
    )


def _nmpc_tab() -> rrb.Grid:
    """Final DCM offset vs (10), footstep adjustment, the DCM off the plan, solver figures and status log."""
    return rrb.Grid(
        _plot("final DCM offset [m] vs bounds (10)", "plots/final_dcm_offset"),
        _plot("footstep adjustment [m]", "plots/footstep_adjustment"),
        _plot("DCM off the plan at updates [m]", "plots/dcm_off_plan"),
        _plot("NMPC", "plots/nmpc"),
        rrb.TextLogView(name="status", origin="logs"),
        name="NMPC",
    )


def _torque_tab() -> rrb.Grid:
    return rrb.Grid(
        _plot("torque / limit", "plots/torque_ratio"),
        _plot("joint torques [N m]", "plots/torque"),
        _plot("contacts", "plots/contact"),
        _plot("push [N]", "plots/push"),
        name="torques & contacts",
    )


def _hip_tab() -> rrb.Grid:
    """The hip strategy's chain: planned against measured angular momentum, its rate and the CoP - CMP offset."""
    return rrb.Grid(
        _plot("angular momentum x [N m s]", "plots/angular_momentum/x"),
        _plot("angular momentum y [N m s]", "plots/angular_momentum/y"),
        _plot("angular momentum rate x [N m]", "plots/angular_momentum_rate/x"),
        _plot("angular momentum rate y [N m]", "plots/angular_momentum_rate/y"),
        _plot("CoP - CMP x [m]", "plots/cmp_offset/x"),
        _plot("CoP - CMP y [m]", "plots/cmp_offset/y"),
        name="hip strategy",
    )


def ipf_blueprint() -> rrb.Blueprint:
    """Layout of an IPF recording: 3-D view, the Fig. 3 plots, and a tab of NMPC figures."""
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Spatial3DView(name="3-D", origin="world"), rrb.Tabs(_balance_tab(), _nmpc_tab()),
                       column_shares=[2, 3]),
        collapse_panels=True,
    )


def closed_loop_blueprint() -> rrb.Blueprint:
    """Layout of a closed-loop recording: robot in 3-D, balance plots, NMPC, torque and hip-strategy tabs."""
    return rrb.Blueprint(
        rrb.Horizontal(rrb.Spatial3DView(name="robot", origin="world"),
                       rrb.Tabs(_balance_tab(), _nmpc_tab(), _torque_tab(), _hip_tab()), column_shares=[2, 3]),
        collapse_panels=True,
    )
