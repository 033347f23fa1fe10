"""TOML scenario files, the progress bar, the viewer check and the offscreen video helpers."""

from __future__ import annotations

import io
import sys

import numpy as np
import pytest

from sim.cli_support import (
    ProgressBar,
    VideoCamera,
    frame_indices,
    load_scenario_config,
    parse_scenario_config,
    render_frames,
    render_video,
    viewer_available,
)

VALID = """
scenario = "step-in-place"
duration_s = 6
seed = 3
feet = "finite"

[gait]
step_period_s = 0.8
step_length_m = 0.1
n_steps = 6

[push]
force_N = 150.0
direction_deg = 90.0
time_s = 2.4
duration_s = 0.1

[strategies]
hip = false

[terrain]
kind = "stairs"
step_height_m = 0.05

[weights]
preset = "finite-feet"
"""


def _write(tmp_path, text: str):
    path = tmp_path / "scenario.toml"
    path.write_text(text)
    return path


def test_valid_config_is_loaded(tmp_path):
    config = load_scenario_config(_write(tmp_path, VALID))
    assert config["scenario"] == "step-in-place"
    assert config["duration_s"] == 6.0 and isinstance(config["duration_s"], float)
    assert config["gait"] == {"step_period_s": 0.8, "step_length_m": 0.1, "n_steps": 6}
    assert config["push"]["direction_deg"] == 90.0
    assert config["strategies"] == {"hip": False}
    assert config["terrain"]["kind"] == "stairs"
    assert config["weights"] == {"preset": "finite-feet"}
    assert parse_scenario_config({"strategies": {"hip": False}}).strategies.names() == "ankle,stepping,height"


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("[gait]\nstep_perod_s = 0.8\n", r"unknown config key 'gait\.step_perod_s'.*step_period_s"),
        ("[wind]\nspeed = 3.0\n", r"unknown config key 'wind'.*\[gait\]"),
        ("colour = 'red'\n", r"unknown config key 'colour'"),
        ("[push]\nforce_N = 'strong'\n", r"'push\.force_N' must be a number \(float\) \[N\], got str"),
        ("[gait]\nn_steps = 2.5\n", r"'gait\.n_steps' must be an integer, got float"),
        ("[strategies]\nhip = 1\n", r"'strategies\.hip' must be a boolean"),
        ("[strategies]\nhip = 'no'\n", r"'strategies\.hip' must be a boolean"),
        ("seed = true\n", r"'seed' must be an integer, got bool"),
        ("gait = 3\n", r"'gait' must be a table"),
        ("[push]\nforce_N = -1.0\n", r"'push\.force_N' must be >= 0"),
        ("[terrain]\nkind = 'lava'\n", r"'terrain\.kind' must be one of"),
        ("this is not toml", r"not valid TOML"),
    ],
)
def test_bad_config_is_rejected_by_name(tmp_path, text, match):
    with pytest.raises(ValueError, match=match):
        load_scenario_config(_write(tmp_path, text))


def test_missing_config_file(tmp_path):
    with pytest.raises(FileNotFoundError):
        load_scenario_config(tmp_path / "nope.toml")


class _Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def test_progress_bar_output_and_rate_limit():
    stream, clock = io.StringIO(), _Clock()
    with ProgressBar("sweep", force=True, stream=stream, clock=clock, min_interval_s=0.25) as progress:
        for k in range(101):  # 100 updates over 1 s: at most ~5 redraws plus the final one
            clock.now = 0.01 * k
            progress(k / 100)
    text = stream.getvalue()
    draws = text.count("\r")
    assert 2 <= draws <= 6
    assert "sweep [" in text and "100.0 %" in text and text.endswith("\n")
    assert "#" * 30 in text  # full bar at the end


def test_progress_bar_silent_when_quiet_or_not_a_tty():
    quiet = io.StringIO()
    bar = ProgressBar(quiet=True, force=True, stream=quiet)
    bar(0.5)
    bar.close()
    assert quiet.getvalue() == ""
    not_tty = io.StringIO()  # StringIO.isatty() is False
    bar = ProgressBar(stream=not_tty)
    bar(1.0)
    bar.close()
    assert not_tty.getvalue() == ""
    with pytest.raises(ValueError, match="finite"):
        ProgressBar(stream=not_tty)(float("nan"))


def test_viewer_unavailable_without_display_says_why():
    ok, why = viewer_available(environ={}, platform="linux")
    assert not ok
    assert "DISPLAY" in why and "WAYLAND_DISPLAY" in why


def test_viewer_check_with_a_display():
    ok, why = viewer_available(environ={"DISPLAY": ":0"}, platform="linux")
    assert ok, why
    assert "DISPLAY=:0" in why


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
    with pytest.raises(RuntimeError, match="pip install imageio-ffmpeg"):
        render_video(mj_model, qpos, np.arange(3) * 0.01, tmp_path / "v.mp4")


def test_render_frames_offscreen(mj_model):
    camera = VideoCamera(width_px=160, height_px=120)
    qpos = np.tile(mj_model.key_qpos[0], (2, 1))
    try:
        frames = list(render_frames(mj_model, qpos, np.array([0.0, 0.01]), fps=30.0, camera=camera))
    except RuntimeError as error:  # no OpenGL back-end on this machine
        pytest.skip(str(error))
    assert len(frames) == 1
    assert frames[0].shape == (120, 160, 3) and frames[0].dtype == np.uint8
    assert frames[0].std() > 0.0
    with pytest.raises(ValueError, match="qpos_series"):
        next(render_frames(mj_model, qpos[:, :5], np.array([0.0, 0.01])))


def test_summary_table_names_verdict_timings_and_rerun_command():
    from sim.cli_support import format_summary

    result = {"scenario": "step-in-place", "fell": False, "recovered": True, "sim_time_s": 10.0, "wall_time_s": 8.0,
              "real_time_factor": 1.25, "wbc_step_ms": {"median": 0.46, "p99": 0.84}, "qp_failures": 0,
              "nmpc": {"slacks": [[0.0, 0.01, 0.0, -0.02]], "final_dcm_offset": [[0.01, -0.003]], "solve_ms": [3.0, 5.0]}}
    text = format_summary(result, recording="runs/demo.rrd")
    assert "recovered" in text and "real-time factor" in text and "1.25" in text
    assert "max CoP slack" in text and "0.02 m" in text
    assert "rerun runs/demo.rrd" in text
    fallen = format_summary({**result, "fell": True, "recovered": False, "fall_reason": "torso_tilt: 50 deg"})
    assert "not recovered (fell) (torso_tilt: 50 deg)" in fallen
    ipf = {"scenario": "ipf-stairs-push", "diverged": False, "dcm_offset_within_bounds": True, "max_cop_slack_m": 0.07,
           "nmpc_solve_ms": {"median": 1.5, "p99": 4.4, "max": 4.7}}
    text = format_summary(ipf)
    assert "bounded" in text and "median 1.5" in text
