"""The figure formats: checked before a run, all writable by matplotlib, and ``import viz`` stays light."""

from __future__ import annotations

import subprocess
import sys

import pytest
from matplotlib.backend_bases import FigureCanvasBase

import viz
from viz.plot_formats import SUPPORTED_PLOT_FORMATS, check_plot_path


def test_check_plot_path_refuses_other_suffixes_in_one_line_naming_the_path(tmp_path):
    for bad in ("out.txt", "out"):
        with pytest.raises(ValueError) as error:
            check_plot_path(tmp_path / bad)
        message = str(error.value)
        assert str(tmp_path / bad) in message and "\n" not in message
        assert all(suffix in message for suffix in SUPPORTED_PLOT_FORMATS)
    assert check_plot_path(tmp_path / "figure.PDF") == tmp_path / "figure.PDF"


def test_supported_formats_are_formats_matplotlib_writes():
    writable = {f".{name}" for name in FigureCanvasBase.get_supported_filetypes()}
    assert set(SUPPORTED_PLOT_FORMATS) <= writable
    assert {".png", ".pdf", ".svg"} <= set(SUPPORTED_PLOT_FORMATS)


def test_import_viz_loads_neither_rerun_nor_matplotlib():
    code = "import sys, viz; viz.check_plot_path('a.png'); print('rerun' in sys.modules, 'matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


def test_public_names_resolve_to_the_modules():
    from viz.closed_loop_recording import record_closed_loop
    from viz.ipf_plot import plot_ipf

    assert viz.record_closed_loop is record_closed_loop and viz.plot_ipf is plot_ipf
    with pytest.raises(AttributeError, match="nope"):
        viz.nope  # noqa: B018
