"""The max-push figure of search results: forces tried per search, and a polar chart over directions."""

from __future__ import annotations

import numpy as np
import pytest

from planner import Strategies
from scenarios.max_push import MaxPushQuery, MaxPushResult, Trial
from scenarios.result import Verdict
from viz.max_push_plot import max_push_figure, plot_max_push, search_label


def _search(direction: float, max_push: float, strategies: Strategies | None = Strategies(), planner: str = "nmpc"):
    trials = [Trial(0.0, Verdict.RECOVERED), Trial(400.0, Verdict.FELL), Trial(max_push, Verdict.RECOVERED),
              Trial(max_push + 5.0, Verdict.FELL)]
    query = MaxPushQuery(direction_deg=direction, strategies=strategies, planner=planner)
    return MaxPushResult(query, max_push, trials, fallen_above_N=max_push + 5.0)


def test_one_search_shows_every_force_tried(tmp_path):
    result = _search(0.0, 180.0)
    fig = max_push_figure([result])
    assert len(fig.axes) == 1
    ax = fig.axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    np.testing.assert_allclose(lines["recovered"].get_xdata(), [0.0, 180.0])
    np.testing.assert_allclose(lines["fell"].get_xdata(), [400.0, 185.0])
    np.testing.assert_allclose(lines["max recovered"].get_xdata(), [180.0])
    assert [t.get_text() for t in ax.get_yticklabels()] == ["0 deg, ankle,hip,step,height, finite feet"]
    assert plot_max_push([result], tmp_path / "one.png").stat().st_size > 1000


def test_several_directions_add_a_polar_chart_per_planner(tmp_path):
    rows = [_search(d, m) for d, m in ((0.0, 180.0), (90.0, 120.0), (180.0, 150.0), (270.0, 110.0))]
    rows += [_search(d, 0.6 * m, planner="lip") for d, m in ((0.0, 180.0), (90.0, 120.0))]
    fig = max_push_figure(rows)
    assert len(fig.axes) == 2 and fig.axes[1].name == "polar"
    polar = {line.get_label(): line for line in fig.axes[1].get_lines()}
    nmpc = polar["ankle,hip,step,height, finite feet"]
    np.testing.assert_allclose(nmpc.get_ydata(), [180.0, 120.0, 150.0, 110.0, 180.0])  # closed around
    np.testing.assert_allclose(polar["lip baseline, finite feet"].get_ydata(), [108.0, 72.0])
    assert search_label(rows[-1]) == "90 deg, lip baseline, finite feet"
    assert plot_max_push(rows, tmp_path / "polar.pdf").stat().st_size > 1000


def test_no_results_is_refused(tmp_path):
    with pytest.raises(ValueError, match="no max-push results"):
        plot_max_push([], tmp_path / "none.png")


def test_a_polar_line_is_closed_only_around_three_directions_or_more():
    for directions in ((0.0, 90.0), (0.0, 90.0, 180.0)):
        rows = [_search(d, 100.0 + d) for d in directions]
        (line,) = max_push_figure(rows).axes[1].get_lines()
        closed = len(directions) > 2
        np.testing.assert_allclose(line.get_ydata(), [100.0 + d for d in directions] + ([100.0] if closed else []))
    one = [_search(0.0, 150.0), _search(90.0, 120.0, planner="lip")]  # one direction per line
    for line in max_push_figure(one).axes[1].get_lines():
        assert len(line.get_ydata()) == 1
