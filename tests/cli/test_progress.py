"""The progress bar: redraw rate, silence when quiet or not on a terminal; lines written over it."""

from __future__ import annotations

import io

import pytest

from cli.progress import ProgressBar, write_line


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


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_line_replaces_the_bar_on_a_terminal_and_is_plain_in_a_file() -> None:
    terminal, file = _Terminal(), io.StringIO()
    write_line(terminal, "cell 0 deg done")
    write_line(file, "cell 0 deg done")
    assert terminal.getvalue() == "\r\x1b[2Kcell 0 deg done\n"
    assert file.getvalue() == "cell 0 deg done\n"
