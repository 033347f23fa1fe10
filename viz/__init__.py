"""Recordings (Rerun) and figures (matplotlib) of the runs, drawn from their typed results.

* closed loop (:class:`scenarios.result.RunResult`): :func:`record_closed_loop`, :func:`plot_closed_loop`;
* IPF (:class:`scenarios.ipf_result.IpfResult`): :func:`record_ipf`, :func:`plot_ipf`;
* max push (:class:`scenarios.max_push.MaxPushResult`): :func:`plot_max_push`;
* before a run: :func:`check_plot_path` refuses a figure suffix outside :data:`SUPPORTED_PLOT_FORMATS`;
* reading a recording back: :func:`read_scalar_series`, :func:`read_points_series`, :func:`recording_entities`.

The names are loaded on first use, so ``import viz`` (and the path check) does not load rerun or matplotlib.
"""

from __future__ import annotations

from importlib import import_module
from typing import Any

from viz.plot_formats import SUPPORTED_PLOT_FORMATS, check_plot_path

_LAZY = {
    "record_closed_loop": "viz.closed_loop_recording",
    "record_ipf": "viz.ipf_recording",
    "plot_closed_loop": "viz.closed_loop_plot",
    "plot_ipf": "viz.ipf_plot",
    "plot_max_push": "viz.max_push_plot",
    "read_scalar_series": "viz.read",
    "read_points_series": "viz.read",
    "recording_entities": "viz.read",
    "SCALAR_ENTITIES": "viz.entities",
}

__all__ = ["SUPPORTED_PLOT_FORMATS", "check_plot_path", *_LAZY]


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module 'viz' has no attribute {name!r}")
    value = getattr(import_module(_LAZY[name]), name)
    globals()[name] = value
    return value
