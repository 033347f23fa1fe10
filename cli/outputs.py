"""The files a run writes: planned and checked before the run starts, written atomically after it.

Every run writes a Rerun recording and a plot under ``runs/`` unless ``--no-output`` is given (``--rrd`` and
``--plot`` choose the paths); ``--json`` adds the figures. Each file is first written under a temporary name in
its folder and then renamed, so an interrupted run never leaves a half-written file.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from scenarios.errors import ConfigError

RUNS_DIR = Path("runs")
"""Where runs write their recording and plot by default (git-ignored)."""
RECORDING_SUFFIX = ".rrd"
"""Suffix of Rerun recordings."""
VIDEO_SUFFIX = ".mp4"
"""Suffix of videos."""


@dataclass(frozen=True)
class OutputPlan:
    """The files (and viewer) a run will produce; None = not asked for.

    Attributes:
        json: the figures.
        recording: the Rerun recording.
        plot: the figure.
        video: the offscreen MP4.
        viewer: replay in the MuJoCo viewer.
    """

    json: Path | None = None
    recording: Path | None = None
    plot: Path | None = None
    video: Path | None = None
    viewer: bool = False


def _check_writable(option: str, path: Path) -> None:
    """A one-line error naming ``option`` unless ``path`` can be created as a file."""
    if path.is_dir():
        raise ConfigError(f"{option} {path}: is a directory")
    parent = path.parent
    existing = parent
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise ConfigError(f"{option} {path}: {existing} is not a directory")
    if not os.access(existing, os.W_OK):
        raise ConfigError(f"{option} {path}: {existing} is not writable")


def _check_video(path: Path) -> None:
    from cli.video import VIDEO_INSTALL_HINT

    if path.suffix.lower() != VIDEO_SUFFIX:
        raise ConfigError(f"--video {path}: the video is an MP4, the path must end in {VIDEO_SUFFIX}")
    try:
        import imageio_ffmpeg  # noqa: F401  (the import is the check)
    except ImportError:
        raise ConfigError(f"--video needs the video extra: {VIDEO_INSTALL_HINT}") from None


def plan_outputs(args: Any, stem: str, recording: bool = True) -> OutputPlan:
    """The outputs of the parsed options, checked: every path writable, the plot format supported, the video
    extra installed, a display for the viewer. Raises ConfigError naming the option otherwise."""
    from viz import check_plot_path

    default = not args.no_output
    stamp = time.strftime("%Y%m%d-%H%M%S")
    rrd_path = getattr(args, "rrd", None)
    plan = OutputPlan(
        json=args.json,
        recording=(rrd_path or (RUNS_DIR / f"{stem}-{stamp}{RECORDING_SUFFIX}" if default else None)) if recording
        else None,
        plot=args.plot or (RUNS_DIR / f"{stem}-{stamp}.png" if default else None),
        video=getattr(args, "video", None),
        viewer=bool(getattr(args, "viewer", False)),
    )
    for option, path in (("--json", plan.json), ("--rrd", plan.recording), ("--plot", plan.plot),
                         ("--video", plan.video)):
        if path is not None:
            _check_writable(option, path)
    if plan.recording is not None and plan.recording.suffix != RECORDING_SUFFIX:
        raise ConfigError(f"--rrd {plan.recording}: a Rerun recording must end in {RECORDING_SUFFIX}")
    if plan.plot is not None:
        try:
            check_plot_path(plan.plot)
        except ValueError as error:
            raise ConfigError(f"--plot: {error}") from None
    if plan.video is not None:
        _check_video(plan.video)
    if plan.viewer:
        from cli.viewer import viewer_available

        available, why = viewer_available()
        if not available:
            raise ConfigError(f"--viewer: {why}")
    return plan


@contextlib.contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix) to write to; renamed to ``path`` when the block succeeds,
    removed when it fails."""
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = path.with_name(f".{path.stem}.{os.getpid()}.partial{path.suffix}")
    try:
        yield temporary
        os.replace(temporary, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            temporary.unlink()


def _json_default(value: Any) -> Any:
    if hasattr(value, "tolist"):
        return value.tolist()
    raise TypeError(f"cannot write {type(value).__name__} to JSON")


def _no_nan(value: Any) -> Any:
    """``value`` with every non-finite float replaced by None (JSON has no NaN)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: _no_nan(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_no_nan(item) for item in value]
    return value


def write_json(path: Path, document: dict[str, Any]) -> Path:
    """Write ``document`` to ``path`` atomically (NaN and inf as null)."""
    with atomic_path(path) as temporary:
        temporary.write_text(json.dumps(_no_nan(document), indent=1, default=_json_default, allow_nan=False))
    return path
