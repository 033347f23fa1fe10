"""Offscreen video: frame sampling, rendering (EGL in CI), and the missing extra."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from cli.video import VideoCamera, frame_indices, render_frames, render_video


def test_frame_indices_sample_at_fps():
    times = np.arange(101) * 0.01  # 1 s at 100 Hz
    idx = frame_indices(times, 30.0)
    assert idx.size == 31 and idx[0] == 0 and idx[-1] == 100
    assert np.all(np.diff(idx) >= 3)
    with pytest.raises(ValueError, match="fps"):
        frame_indices(times, 0.0)


def test_render_video_without_imageio_ffmpeg_says_what_to_install(mj_model, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)  # import fails
    qpos = np.tile(mj_model.qpos0, (3, 1))
    with pytest.raises(RuntimeError, match=r"pip install -e \"\.\[video\]\""):
        render_video(mj_model, qpos, np.arange(3) * 0.01, tmp_path / "v.mp4")


def test_render_frames_offscreen(mj_model):
    camera = VideoCamera(width_px=160, height_px=120)
    qpos = np.tile(mj_model.key_qpos[0], (2, 1))
    frames = list(render_frames(mj_model, qpos, np.array([0.0, 0.01]), fps=30.0, camera=camera))
    assert len(frames) == 1
    assert frames[0].shape == (120, 160, 3) and frames[0].dtype == np.uint8
    assert frames[0].std() > 0.0
    with pytest.raises(ValueError, match="qpos_series"):
        next(render_frames(mj_model, qpos[:, :5], np.array([0.0, 0.01])))
