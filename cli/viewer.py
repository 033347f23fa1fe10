"""The interactive MuJoCo viewer: whether it can open here, and a replay of a run's configurations."""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Mapping
from pathlib import Path

import mujoco
import numpy as np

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


def replay(model: mujoco.MjModel, times: np.ndarray, qpos: np.ndarray) -> None:
    """Replay a ``qpos`` series (one row per time [s]) in the viewer, in real time."""
    data = mujoco.MjData(model)
    with launch_viewer(model, data) as viewer:
        start = time.perf_counter()
        for t, row in zip(times, qpos):
            data.qpos[:] = row
            mujoco.mj_kinematics(model, data)
            viewer.sync()
            delay = t - (time.perf_counter() - start)
            if delay > 0:
                time.sleep(delay)
