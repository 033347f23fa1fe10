"""Command-line helpers: TOML scenario files, a progress bar, the MuJoCo viewer check and offscreen video.

Importing this module before :mod:`mujoco` sets ``MUJOCO_GL=egl`` when it is unset (MuJoCo picks the back-end of
``mujoco.Renderer`` once, when it is first imported, and ``import sim`` already imports mujoco). :func:`render_video`
does not rely on it: it creates its own offscreen context, EGL by default or the one ``MUJOCO_GL`` names
(``osmesa``, ``glfw``), so it works without a display whatever was imported first.

Scenario file schema (every key optional; a missing key keeps the scenario's default; units in the names)::

    scenario = "step-in-place"   # str: a run_sim.py scenario name
    duration_s = 6.0             # float > 0 [s]
    seed = 0                     # int
    feet = "finite"              # "finite" | "point"
    planner = "nmpc"             # str: reference generator

    [gait]
    step_period_s = 0.8          # float > 0 [s]
    step_length_m = 0.0          # float [m], forward displacement per step
    step_width_m = 0.145         # float > 0 [m]
    double_support_fraction = 0.2  # float in [0, 1) [-]
    n_steps = 10                 # int > 0

    [push]
    force_N = 150.0              # float >= 0 [N]
    direction_deg = 0.0          # float [deg], 0 = +x forward, 90 = +y left
    time_s = 2.4                 # float >= 0 [s]
    duration_s = 0.1             # float > 0 [s]

    [strategies]
    ankle = true                 # bool
    hip = true                   # bool
    stepping = true              # bool
    height = true                # bool

    [terrain]
    kind = "stairs"              # "flat" | "stairs"
    step_height_m = 0.05         # float [m]
    step_depth_m = 0.30          # float > 0 [m]
    num_steps = 3                # int > 0
    first_edge_x_m = 0.375       # float [m]
    ceiling_clearance_m = 0.91   # float > 0 [m]: adds a ceiling slab at this height ...
    ceiling_x_start_m = 0.5      # float [m]       ... between these x
    ceiling_x_end_m = 1.5        # float [m]

    [weights]
    preset = "finite-feet"       # "finite-feet" | "point-feet" (Table II columns)

Unknown keys or sections and values of the wrong type raise a ValueError naming the key and the expected type.
"""

from __future__ import annotations

import math
import os
import sys
import time
import tomllib
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import IO, Any

if "mujoco" not in sys.modules:
    os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402  (after MUJOCO_GL is set)
import numpy as np  # noqa: E402

from planner.config import WEIGHT_PRESETS as PLANNER_WEIGHT_PRESETS  # noqa: E402

__all__ = [
    "GaitSection",
    "ProgressBar",
    "PushSection",
    "ScenarioConfig",
    "StrategiesSection",
    "TerrainSection",
    "VideoCamera",
    "WeightsSection",
    "format_summary",
    "frame_indices",
    "launch_viewer",
    "load_scenario_config",
    "parse_scenario_config",
    "render_frames",
    "render_video",
    "summary_rows",
    "viewer_available",
]

# ---------------------------------------------------------------------------------------------------------------
# TOML scenario configuration
# ---------------------------------------------------------------------------------------------------------------
_TYPE_NAMES = {float: "a number (float)", int: "an integer", bool: "a boolean (true/false)", str: "a string"}


def _spec(kind: type, unit: str = "", *, check: str | None = None, choices: tuple[str, ...] = ()) -> Any:
    """A config field: absent (None) by default, with its expected type, unit and value check in the metadata."""
    return field(default=None, metadata={"type": kind, "unit": unit, "check": check, "choices": choices})


def _check_value(key: str, value: Any, meta: Mapping[str, Any]) -> Any:
    kind = meta["type"]
    unit = f" [{meta['unit']}]" if meta["unit"] else ""
    expected = f"{_TYPE_NAMES[kind]}{unit}"
    if kind is float:
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    elif kind is int:
        ok = isinstance(value, int) and not isinstance(value, bool)
    else:
        ok = isinstance(value, kind)
    if not ok:
        raise ValueError(f"config key {key!r} must be {expected}, got {type(value).__name__} {value!r}")
    if kind is float:
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"config key {key!r} must be finite{unit}, got {value!r}")
    check = meta["check"]
    if check == "positive" and not value > 0:
        raise ValueError(f"config key {key!r} must be > 0{unit}, got {value!r}")
    if check == "non_negative" and not value >= 0:
        raise ValueError(f"config key {key!r} must be >= 0{unit}, got {value!r}")
    if check == "fraction" and not 0.0 <= value < 1.0:
        raise ValueError(f"config key {key!r} must be in [0, 1), got {value!r}")
    if meta["choices"] and value not in meta["choices"]:
        raise ValueError(f"config key {key!r} must be one of {', '.join(map(repr, meta['choices']))}, got {value!r}")
    return value


def _parse_section(cls: type, table: Any, prefix: str) -> Any:
    if not isinstance(table, Mapping):
        raise ValueError(f"config key {prefix!r} must be a table ([{prefix}]), got {type(table).__name__} {table!r}")
    known = {f.name: f for f in fields(cls) if "type" in f.metadata}
    values = {}
    for key, value in table.items():
        name = f"{prefix}.{key}" if prefix else key
        if key not in known:
            where = f" of [{prefix}]" if prefix else ""
            extra = "" if prefix else f"; sections: {', '.join(f'[{s}]' for s in _SECTIONS)}"
            raise ValueError(f"unknown config key {name!r}; known keys{where}: {', '.join(sorted(known))}{extra}")
        values[key] = _check_value(name, value, known[key].metadata)
    return cls(**values)


def _set_values(obj: Any) -> dict[str, Any]:
    return {f.name: getattr(obj, f.name) for f in fields(obj) if "type" in f.metadata and getattr(obj, f.name) is not None}


@dataclass(frozen=True)
class GaitSection:
    """[gait]: step timing and geometry.

    Attributes:
        step_period_s: duration of one step [s].
        step_length_m: forward displacement per step [m].
        step_width_m: lateral distance between the feet [m].
        double_support_fraction: fraction of a step in double support [-].
        n_steps: number of steps [-].
    """

    step_period_s: float | None = _spec(float, "s", check="positive")
    step_length_m: float | None = _spec(float, "m")
    step_width_m: float | None = _spec(float, "m", check="positive")
    double_support_fraction: float | None = _spec(float, check="fraction")
    n_steps: int | None = _spec(int, check="positive")


@dataclass(frozen=True)
class PushSection:
    """[push]: one horizontal push on the pelvis.

    Attributes:
        force_N: magnitude [N] (0 = no push).
        direction_deg: direction [deg], 0 = +x forward, 90 = +y left.
        time_s: start time [s].
        duration_s: length [s].
    """

    force_N: float | None = _spec(float, "N", check="non_negative")
    direction_deg: float | None = _spec(float, "deg")
    time_s: float | None = _spec(float, "s", check="non_negative")
    duration_s: float | None = _spec(float, "s", check="positive")


@dataclass(frozen=True)
class StrategiesSection:
    """[strategies]: the balance strategies switched on (true) or off (false).

    Attributes:
        ankle: CoP modulation in the foot.
        hip: upper-body rotation.
        stepping: footstep adjustment.
        height: CoM height variation.
    """

    ankle: bool | None = _spec(bool)
    hip: bool | None = _spec(bool)
    stepping: bool | None = _spec(bool)
    height: bool | None = _spec(bool)

    def names(self, default: bool = True) -> str:
        """Comma list of the enabled strategies (a strategy not set counts as ``default``)."""
        return ",".join(f.name for f in fields(self) if (getattr(self, f.name) if getattr(self, f.name) is not None
                                                          else default))


TERRAIN_KINDS = ("flat", "stairs")
"""Terrain kinds of the [terrain] section."""
WEIGHT_PRESETS = tuple(PLANNER_WEIGHT_PRESETS)
"""Weight presets (the two columns of the paper's Table II, and both re-weighted for the dynamic simulation)."""
FEET_TYPES = ("finite", "point")
"""Foot types."""


@dataclass(frozen=True)
class TerrainSection:
    """[terrain]: the ground (see ``sim.scene.stairs_terrain`` and ``ceiling_terrain``).

    Attributes:
        kind: "flat" or "stairs".
        step_height_m: rise of one stair [m].
        step_depth_m: depth of one stair [m].
        num_steps: number of stairs [-].
        first_edge_x_m: x of the first stair edge [m].
        ceiling_clearance_m: height of a ceiling's underside above the floor [m] (a ceiling is added when set).
        ceiling_x_start_m: ceiling start along x [m].
        ceiling_x_end_m: ceiling end along x [m].
    """

    kind: str | None = _spec(str, choices=TERRAIN_KINDS)
    step_height_m: float | None = _spec(float, "m")
    step_depth_m: float | None = _spec(float, "m", check="positive")
    num_steps: int | None = _spec(int, check="positive")
    first_edge_x_m: float | None = _spec(float, "m")
    ceiling_clearance_m: float | None = _spec(float, "m", check="positive")
    ceiling_x_start_m: float | None = _spec(float, "m")
    ceiling_x_end_m: float | None = _spec(float, "m")

    def __post_init__(self) -> None:
        start, end = self.ceiling_x_start_m, self.ceiling_x_end_m
        if start is not None and end is not None and not end > start:
            raise ValueError(f"config key 'terrain.ceiling_x_end_m' ({end!r} m) must be > "
                             f"'terrain.ceiling_x_start_m' ({start!r} m)")


@dataclass(frozen=True)
class WeightsSection:
    """[weights]: cost-weight preset.

    Attributes:
        preset: "finite-feet" or "point-feet" (Table II), or "finite-feet-dynamic" / "point-feet-dynamic" (the
            closed loop's defaults).
    """

    preset: str | None = _spec(str, choices=WEIGHT_PRESETS)


_SECTIONS: dict[str, type] = {
    "gait": GaitSection,
    "push": PushSection,
    "strategies": StrategiesSection,
    "terrain": TerrainSection,
    "weights": WeightsSection,
}


@dataclass(frozen=True)
class ScenarioConfig:
    """A scenario file: top-level run options and the sections (None = not set in the file).

    Attributes:
        scenario: scenario name.
        duration_s: simulated duration [s].
        seed: random seed.
        feet: "finite" or "point".
        planner: reference generator name.
        gait, push, strategies, terrain, weights: the sections.
    """

    scenario: str | None = _spec(str)
    duration_s: float | None = _spec(float, "s", check="positive")
    seed: int | None = _spec(int)
    feet: str | None = _spec(str, choices=FEET_TYPES)
    planner: str | None = _spec(str)
    gait: GaitSection = field(default_factory=GaitSection)
    push: PushSection = field(default_factory=PushSection)
    strategies: StrategiesSection = field(default_factory=StrategiesSection)
    terrain: TerrainSection = field(default_factory=TerrainSection)
    weights: WeightsSection = field(default_factory=WeightsSection)

    def to_dict(self) -> dict[str, Any]:
        """Only the keys set: ``{"scenario": ..., "gait": {"step_period_s": ...}, ...}`` (empty sections omitted)."""
        out: dict[str, Any] = _set_values(self)
        for name in _SECTIONS:
            values = _set_values(getattr(self, name))
            if values:
                out[name] = values
        return out


def parse_scenario_config(data: Mapping[str, Any]) -> ScenarioConfig:
    """Validate a parsed TOML document against the schema (see the module docstring).

    Raises:
        ValueError: unknown key or section, wrong type or bad value (the key and expected type are named).
    """
    top = {k: v for k, v in data.items() if k not in _SECTIONS}
    base = _parse_section(ScenarioConfig, top, "")
    sections = {name: _parse_section(cls, data[name], name) for name, cls in _SECTIONS.items() if name in data}
    return ScenarioConfig(**{**_set_values(base), **sections})


def load_scenario_config(path: Path | str) -> dict[str, Any]:
    """Read a TOML scenario file and return the keys it sets (see :meth:`ScenarioConfig.to_dict`).

    Raises:
        FileNotFoundError: no such file.
        ValueError: not valid TOML, or a key / type / value the schema rejects (named in the message).
    """
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"scenario config file not found: {p}")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as error:
        raise ValueError(f"{p}: not valid TOML: {error}") from error
    try:
        return parse_scenario_config(data).to_dict()
    except ValueError as error:
        raise ValueError(f"{p}: {error}") from error


# ---------------------------------------------------------------------------------------------------------------
# progress bar
# ---------------------------------------------------------------------------------------------------------------
PROGRESS_MIN_INTERVAL_S = 0.25
"""Shortest time between two redraws of the progress bar [s] (at most 4 updates per second)."""
PROGRESS_BAR_WIDTH = 30
"""Width of the bar in characters."""


class ProgressBar:
    """Text progress bar on stderr: ``progress(fraction)`` with fraction in [0, 1].

    Redraws at most once per ``min_interval_s`` (and always at 100 %). Silent when ``quiet``, or when the stream
    is not a terminal unless ``force``. Use as a context manager or call :meth:`close` to end the line.

    Args:
        label: text before the bar.
        quiet: never print.
        force: print even when the stream is not a terminal (CI logs, tests).
        stream: where to write (default ``sys.stderr``).
        min_interval_s: shortest time between redraws [s].
        width: bar width [characters].
        clock: monotonic clock [s] (injectable for tests).
    """

    def __init__(self, label: str = "", *, quiet: bool = False, force: bool = False, stream: IO[str] | None = None,
                 min_interval_s: float = PROGRESS_MIN_INTERVAL_S, width: int = PROGRESS_BAR_WIDTH,
                 clock: Callable[[], float] = time.monotonic) -> None:
        if not (math.isfinite(min_interval_s) and min_interval_s >= 0.0):
            raise ValueError(f"min_interval_s must be >= 0 s, got {min_interval_s!r}")
        if width < 1:
            raise ValueError(f"width must be >= 1 character, got {width!r}")
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = not quiet and (force or bool(isatty and isatty()))
        self.min_interval_s = min_interval_s
        self.width = width
        self.clock = clock
        self._start = clock()
        self._last_draw: float | None = None
        self._last_fraction = 0.0
        self._drawn = False
        self._done = False
        self._last_length = 0

    def __call__(self, fraction: float) -> None:
        if not math.isfinite(fraction):
            raise ValueError(f"progress fraction must be finite, got {fraction!r}")
        fraction = min(1.0, max(0.0, float(fraction)))
        self._last_fraction = fraction
        if not self.enabled or self._done:
            return
        now = self.clock()
        if fraction < 1.0 and self._last_draw is not None and now - self._last_draw < self.min_interval_s:
            return
        self._draw(fraction, now)
        if fraction >= 1.0:
            self._done = True

    def _draw(self, fraction: float, now: float) -> None:
        filled = int(round(fraction * self.width))
        elapsed = now - self._start
        eta = f"  eta {elapsed * (1.0 - fraction) / fraction:5.1f} s" if 0.0 < fraction < 1.0 else ""
        text = f"\r{self.label + ' ' if self.label else ''}[{'#' * filled}{'.' * (self.width - filled)}] " \
               f"{100.0 * fraction:5.1f} %  {elapsed:5.1f} s{eta}"
        padding = " " * max(0, self._last_length - len(text))
        self.stream.write(text + padding)
        self.stream.flush()
        self._last_length = len(text)
        self._last_draw = now
        self._drawn = True

    def close(self) -> None:
        """End the line (after a final redraw of the last fraction)."""
        if self.enabled and self._drawn:
            if not self._done:
                self._draw(self._last_fraction, self.clock())
            self.stream.write("\n")
            self.stream.flush()
        self._drawn = False
        self._done = True

    def __enter__(self) -> "ProgressBar":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


# ---------------------------------------------------------------------------------------------------------------
# run summary
# ---------------------------------------------------------------------------------------------------------------
def _stat_text(value: Any, unit: str) -> str:
    if isinstance(value, Mapping):
        parts = [f"{k} {v:.3g}" for k, v in value.items() if isinstance(v, (int, float)) and v is not None]
        return f"{', '.join(parts)} {unit}".strip() if parts else "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.4g} {unit}".strip()
    return f"{value} {unit}".strip()


def summary_rows(result: Mapping[str, Any]) -> list[tuple[str, str]]:
    """(label, value with unit) rows summarising a run: verdict, max slack, DCM offset, RTF, solve times.

    Works on IPF results (``run_ipf_scenario``) and closed-loop results (``run_wbc_scenario``, with the optional
    ``nmpc`` update series); keys a result lacks are left out.
    """
    rows: list[tuple[str, str]] = [("scenario", str(result.get("scenario", "?")))]
    if "fell" in result:
        verdict = "fell" if result["fell"] else "no fall"
        if "recovered" in result:
            verdict = "recovered" if result["recovered"] else f"not recovered ({verdict})"
        if result.get("fell") and result.get("fall_reason"):
            verdict += f" ({result['fall_reason']})"
        rows.append(("verdict", verdict))
    elif "diverged" in result:
        rows.append(("verdict", f"diverged ({result.get('divergence_reason', '')})" if result["diverged"] else "bounded"))
    if "dcm_offset_within_bounds" in result:
        rows.append(("final DCM offsets within (11)", _stat_text(bool(result["dcm_offset_within_bounds"]), "")))
    if "max_cop_slack_m" in result:
        rows.append(("max CoP slack", _stat_text(float(result["max_cop_slack_m"]), "m")))
    nmpc = result.get("nmpc") if isinstance(result.get("nmpc"), Mapping) else None
    if nmpc and nmpc.get("slacks") and "max_cop_slack_m" not in result:
        rows.append(("max CoP slack", _stat_text(float(np.abs(np.asarray(nmpc["slacks"], dtype=float)).max()), "m")))
    if nmpc and nmpc.get("final_dcm_offset"):
        offset = np.abs(np.asarray(nmpc["final_dcm_offset"], dtype=float)).max(axis=0)
        rows.append(("max |final DCM offset| x, y", f"{offset[0]:.3g}, {offset[1]:.3g} m"))
    for key, label, unit in (("sim_time_s", "simulated", "s"), ("simulated_s", "simulated", "s"),
                             ("wall_time_s", "wall time", "s"), ("real_time_factor", "real-time factor", "")):
        if result.get(key) is not None:
            rows.append((label, _stat_text(float(result[key]), unit)))
    if result.get("nmpc_solve_ms") is not None:
        rows.append(("NMPC solve", _stat_text(result["nmpc_solve_ms"], "ms")))
    elif nmpc and nmpc.get("solve_ms"):
        solve = np.asarray(nmpc["solve_ms"], dtype=float)
        rows.append(("NMPC solve", _stat_text({"median": float(np.median(solve)), "max": float(solve.max())}, "ms")))
    if result.get("wbc_step_ms") is not None:
        rows.append(("whole-body QP step", _stat_text(result["wbc_step_ms"], "ms")))
    if result.get("qp_failures") is not None:
        rows.append(("QP failures", str(result["qp_failures"])))
        if result.get("qp_solved_without_friction"):
            rows.append(("QP ticks solved without friction", str(result["qp_solved_without_friction"])))
    if result.get("max_foot_slip_m") is not None:
        rows.append(("max foot slip", _stat_text(float(result["max_foot_slip_m"]), "m")))
    return rows


def format_summary(result: Mapping[str, Any], recording: Path | str | None = None,
                   plot: Path | str | None = None) -> str:
    """The summary table of a run as text, with where its recording / plot went and the command to open it."""
    rows = summary_rows(result)
    if plot is not None:
        rows.append(("plot", str(plot)))
    if recording is not None:
        rows.append(("recording", str(recording)))
        rows.append(("open it with", f"rerun {recording}"))
    width = max(len(label) for label, _ in rows)
    return "\n".join(f"  {label:<{width}}  {value}" for label, value in rows)


# ---------------------------------------------------------------------------------------------------------------
# viewer
# ---------------------------------------------------------------------------------------------------------------
def viewer_available(environ: Mapping[str, str] | None = None, platform: str | None = None) -> tuple[bool, str]:
    """Whether the interactive MuJoCo viewer can open here, and why (not).

    On Linux the viewer (GLFW) needs an X11 or Wayland display: ``DISPLAY`` or ``WAYLAND_DISPLAY`` set.
    On macOS ``launch_passive`` requires the script to run under ``mjpython``.

    Args:
        environ: environment to inspect (default ``os.environ``).
        platform: ``sys.platform`` value to assume (default the real one).
    """
    env = os.environ if environ is None else environ
    plat = sys.platform if platform is None else platform
    if plat.startswith("linux"):
        display, wayland = env.get("DISPLAY", ""), env.get("WAYLAND_DISPLAY", "")
        if not display and not wayland:
            return False, ("no display: neither DISPLAY nor WAYLAND_DISPLAY is set, so the MuJoCo viewer cannot open "
                           "a window (headless machine, SSH without -X, or CI). Run without --viewer, write a "
                           "recording (--rrd) and open it with `rerun`, or render a video (--video, offscreen EGL).")
        where = f"DISPLAY={display}" if display else f"WAYLAND_DISPLAY={wayland}"
    elif plat == "darwin":
        if "mjpython" not in Path(sys.executable).name and not env.get("MJPYTHON_BIN"):
            return False, "on macOS the MuJoCo passive viewer needs the script to be started with `mjpython`"
        where = "macOS"
    else:
        where = plat
    try:
        import mujoco.viewer  # noqa: F401  (the import is the check)
    except Exception as error:  # noqa: BLE001 - any import failure means no viewer
        return False, f"mujoco.viewer cannot be imported: {error}"
    return True, f"display available ({where})"


def launch_viewer(model: mujoco.MjModel, data: mujoco.MjData):
    """Open the passive MuJoCo viewer on ``data`` (sync it with ``handle.sync()``); raises when none can open.

    Raises:
        RuntimeError: no display (the reason from :func:`viewer_available`).
    """
    ok, why = viewer_available()
    if not ok:
        raise RuntimeError(why)
    import mujoco.viewer

    return mujoco.viewer.launch_passive(model, data)


# ---------------------------------------------------------------------------------------------------------------
# offscreen video
# ---------------------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class VideoCamera:
    """Tracking camera of the offscreen video.

    Attributes:
        body: name of the tracked body.
        distance_m: distance to the tracked body [m].
        azimuth_deg: horizontal viewing angle about the tracked body [deg] (MuJoCo's camera azimuth).
        elevation_deg: elevation [deg] (negative = from above).
        width_px: frame width [pixel] (even, for H.264).
        height_px: frame height [pixel] (even).
    """

    body: str = "Waist"
    distance_m: float = 2.2
    azimuth_deg: float = 135.0
    elevation_deg: float = -15.0
    width_px: int = 640
    height_px: int = 480

    def __post_init__(self) -> None:
        for name in ("width_px", "height_px"):
            value = getattr(self, name)
            if not (isinstance(value, int) and value > 0 and value % 2 == 0):
                raise ValueError(f"VideoCamera.{name} must be a positive even number of pixels, got {value!r}")
        if not (math.isfinite(self.distance_m) and self.distance_m > 0.0):
            raise ValueError(f"VideoCamera.distance_m must be > 0 m, got {self.distance_m!r}")


_FRAME_TIME_TOLERANCE_S = 1e-9
"""Round-off tolerance when matching frame times to sample times [s]."""
VIDEO_INSTALL_HINT = "pip install imageio-ffmpeg  (it ships an ffmpeg binary)"
"""What to install to write MP4 videos."""


def frame_indices(times: np.ndarray, fps: float) -> np.ndarray:
    """Index of the sample shown in each video frame: the latest sample at or before each frame time."""
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or times.size == 0:
        raise ValueError(f"times must be a non-empty 1-D series, got shape {times.shape}")
    if np.any(np.diff(times) < 0.0):
        raise ValueError("times must be non-decreasing")
    if not (math.isfinite(fps) and fps > 0.0):
        raise ValueError(f"fps must be > 0 frames per second, got {fps!r}")
    n_frames = int(math.floor((times[-1] - times[0]) * fps + _FRAME_TIME_TOLERANCE_S * fps)) + 1
    frame_t = times[0] + np.arange(n_frames) / fps
    return np.clip(np.searchsorted(times, frame_t + _FRAME_TIME_TOLERANCE_S, side="right") - 1, 0, times.size - 1)


OFFSCREEN_BACKENDS = ("egl", "osmesa", "glfw")
"""OpenGL back-ends of the offscreen renderer; ``MUJOCO_GL`` picks one (default egl)."""
MAX_SCENE_GEOMS = 10000
"""Capacity of the abstract scene of the offscreen renderer [geoms]."""


class _OffscreenRenderer:
    """MuJoCo's low-level offscreen pipeline (``mjv_updateScene`` / ``mjr_render`` / ``mjr_readPixels``) on its own
    GL context, so that it works whatever back-end ``mujoco`` chose when it was first imported."""

    def __init__(self, model: mujoco.MjModel, width: int, height: int) -> None:
        if width > model.vis.global_.offwidth or height > model.vis.global_.offheight:
            raise ValueError(
                f"video frame {width}x{height} px exceeds the model's offscreen buffer "
                f"{model.vis.global_.offwidth}x{model.vis.global_.offheight} px (<visual><global offwidth/offheight>)"
            )
        backend = os.environ.get("MUJOCO_GL", "").lower().strip() or "egl"
        if backend not in OFFSCREEN_BACKENDS:
            backend = "egl"
        try:
            if backend == "osmesa":
                from mujoco.osmesa import GLContext
            elif backend == "glfw":
                from mujoco.glfw import GLContext
            else:
                from mujoco.egl import GLContext
            self._gl = GLContext(width, height)
            self._gl.make_current()
            self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        except Exception as error:  # noqa: BLE001 - GL set-up failures come as several types
            raise RuntimeError(
                f"offscreen rendering with the {backend!r} OpenGL back-end failed ({error}). EGL needs the Mesa "
                "EGL libraries (Debian: libegl1, libgl1-mesa-dri); OSMesa needs libosmesa6 and MUJOCO_GL=osmesa."
            ) from error
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._context)
        self.model = model
        self.scene = mujoco.MjvScene(model, maxgeom=MAX_SCENE_GEOMS)
        self.option = mujoco.MjvOption()
        self.perturb = mujoco.MjvPerturb()
        self.viewport = mujoco.MjrRect(0, 0, width, height)
        self._rgb = np.empty((height, width, 3), dtype=np.uint8)

    def render(self, data: mujoco.MjData, camera: mujoco.MjvCamera) -> np.ndarray:
        mujoco.mjv_updateScene(self.model, data, self.option, self.perturb, camera,
                               mujoco.mjtCatBit.mjCAT_ALL.value, self.scene)
        mujoco.mjr_render(self.viewport, self.scene, self._context)
        mujoco.mjr_readPixels(self._rgb, None, self.viewport, self._context)
        return np.flipud(self._rgb).copy()  # OpenGL rows start at the bottom

    def close(self) -> None:
        self._context.free()
        self._gl.free()


def render_frames(model: mujoco.MjModel, qpos_series: np.ndarray, times: np.ndarray, fps: float = 30.0,
                  camera: VideoCamera = VideoCamera()) -> Iterator[np.ndarray]:
    """Yield RGB frames (height, width, 3; uint8) of the ``qpos`` series at ``fps``, rendered offscreen.

    Raises:
        ValueError: series of mismatched shapes, a bad fps, or a frame larger than the offscreen buffer.
        RuntimeError: no OpenGL back-end could be set up (says what to install).
    """
    qpos = np.atleast_2d(np.asarray(qpos_series, dtype=float))
    times = np.asarray(times, dtype=float)
    if qpos.shape != (times.size, model.nq):
        raise ValueError(f"qpos_series has shape {qpos.shape}, expected ({times.size}, nq={model.nq})")
    indices = frame_indices(times, fps)
    renderer = _OffscreenRenderer(model, camera.width_px, camera.height_px)
    data = mujoco.MjData(model)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, camera.body)
    if body < 0:
        raise ValueError(f"VideoCamera.body {camera.body!r} is not a body of the model")
    cam.trackbodyid = body
    cam.distance, cam.azimuth, cam.elevation = camera.distance_m, camera.azimuth_deg, camera.elevation_deg
    try:
        for i in indices:
            data.qpos[:] = qpos[i]
            mujoco.mj_forward(model, data)
            yield renderer.render(data, cam)
    finally:
        renderer.close()


def render_video(model: mujoco.MjModel, qpos_series: np.ndarray, times: np.ndarray, path: Path | str,
                 fps: float = 30.0, camera: VideoCamera = VideoCamera(),
                 progress: Callable[[float], None] | None = None) -> Path:
    """Render a ``qpos`` series (one row per time [s]) offscreen to an MP4 at ``fps``; returns the path.

    Renders with MuJoCo's offscreen pipeline (EGL by default, ``MUJOCO_GL`` picks osmesa or glfw; about 0.13 s per
    320x240 frame in software Mesa) and encodes H.264 with ``imageio_ffmpeg``.

    Raises:
        RuntimeError: imageio-ffmpeg is not installed (says what to install) or offscreen rendering fails.
        ValueError: series of mismatched shapes, or a bad fps.
    """
    try:
        import imageio_ffmpeg
    except ImportError as error:
        raise RuntimeError(f"writing an MP4 video needs the imageio-ffmpeg package: {VIDEO_INSTALL_HINT}") from error
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    n_frames = frame_indices(np.asarray(times, dtype=float), fps).size
    writer = imageio_ffmpeg.write_frames(str(out), (camera.width_px, camera.height_px), fps=fps,
                                         codec="libx264", pix_fmt_in="rgb24", macro_block_size=2)
    writer.send(None)  # start the ffmpeg process
    try:
        for k, frame in enumerate(render_frames(model, qpos_series, times, fps, camera)):
            writer.send(np.ascontiguousarray(frame))
            if progress is not None:
                progress((k + 1) / n_frames)
    finally:
        writer.close()
    return out
