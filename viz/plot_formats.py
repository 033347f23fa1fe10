"""Which figure files the plots write (checked before a run starts, without loading matplotlib)."""

from __future__ import annotations

from pathlib import Path

SUPPORTED_PLOT_FORMATS = (".png", ".pdf", ".svg")
"""File suffixes of the figures the plots write (matplotlib's Agg, PDF and SVG back-ends)."""


def check_plot_path(path: Path | str) -> Path:
    """``path`` as a Path when its suffix is a supported figure format.

    Raises:
        ValueError: one line naming the path and the supported suffixes.
    """
    out = Path(path)
    if out.suffix.lower() not in SUPPORTED_PLOT_FORMATS:
        found = f"suffix {out.suffix!r}" if out.suffix else "no suffix"
        raise ValueError(f"{out}: cannot write a plot with {found}; use one of {', '.join(SUPPORTED_PLOT_FORMATS)}")
    return out
