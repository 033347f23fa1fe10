"""Offscreen video of a run: MuJoCo's own offscreen pipeline (EGL by default) encoded to H.264 by imageio-ffmpeg.

Importing this module before :mod:`mujoco` sets ``MUJOCO_GL=egl`` when it is unset (MuJoCo picks the back-end of
``mujoco.Renderer`` once, when it is first imported). :func:`render_video` does not rely on it: it creates its own
offscreen context, EGL by default or the one ``MUJOCO_GL`` names (``osmesa``, ``glfw``).
"""

from __future__ import annotations

import math
import os
import sys
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path

if "mujoco" not in sys.modules:
    os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402  (after MUJOCO_GL is set)
import numpy as np  # noqa: E402

from controller.robot_description import COMAN  # noqa: E402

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

    body: str = COMAN.pelvis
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
VIDEO_INSTALL_HINT = 'pip install -e ".[video]"  (imageio-ffmpeg, which ships an ffmpeg binary)'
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
