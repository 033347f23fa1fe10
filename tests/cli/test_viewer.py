"""The viewer check says why it cannot open."""

from __future__ import annotations

from cli.viewer import viewer_available


def test_viewer_unavailable_without_display_says_why():
    ok, why = viewer_available(environ={}, platform="linux")
    assert not ok
    assert "DISPLAY" in why and "WAYLAND_DISPLAY" in why


def test_viewer_check_with_a_display():
    ok, why = viewer_available(environ={"DISPLAY": ":0"}, platform="linux")
    assert ok, why
    assert "DISPLAY=:0" in why
