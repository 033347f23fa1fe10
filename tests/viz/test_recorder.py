"""The Recorder writes what it is given, as columns on the sim_time timeline, and the readers get it back."""

from __future__ import annotations

import numpy as np
import pytest

from viz.read import (
    has_blueprint,
    read_arrows_series,
    read_points_series,
    read_scalar_series,
    read_static,
    read_strips_series,
    recording_entities,
)
from viz.layouts import closed_loop_blueprint
from viz.recorder import Recorder


def test_series_points_strips_and_arrows_read_back(tmp_path):
    t = np.arange(5) * 0.01
    values = np.array([0.0, 1.0, np.nan, 3.0, 4.0])
    points = np.column_stack([t, -t, np.ones(5)])
    points[1] = np.nan
    with Recorder(tmp_path / "r.rrd", closed_loop_blueprint()) as rec:
        rec.series("plots/a", t, values, name="a")
        rec.points_series("world/p", t, points, (1.0, 0.0, 0.0, 1.0))
        rec.strips_series("world/s", t[:2], [[np.zeros((2, 3))], [np.ones((5, 3)), np.ones((5, 3))]], (0, 0, 1, 1))
        active = np.array([False, True, True, False, False])
        rec.arrows_series("world/f", t, np.zeros((5, 3)), np.tile([1.0, 0.0, 0.0], (5, 1)), active, (1, 0, 0, 1))
    path = tmp_path / "r.rrd"
    times, read = read_scalar_series(path, "plots/a")
    np.testing.assert_allclose(times, t[[0, 1, 3, 4]], atol=1e-9)  # the NaN sample is dropped
    np.testing.assert_allclose(read, [0.0, 1.0, 3.0, 4.0])
    times, pts = read_points_series(path, "world/p")
    assert times.size == 5 and [len(p) for p in pts] == [1, 0, 1, 1, 1]  # a NaN row draws nothing
    np.testing.assert_allclose(pts[4][0], points[4])
    _, strips = read_strips_series(path, "world/s")
    assert [len(group) for group in strips] == [1, 2] and strips[1][0].shape == (5, 3)
    times, vectors = read_arrows_series(path, "world/f")
    assert [len(v) for v in vectors] == [0, 1, 1, 0, 0]
    assert recording_entities(path) >= {"plots/a", "world/p", "world/s", "world/f"}
    assert has_blueprint(path)


def test_mismatched_lengths_are_refused(tmp_path):
    with Recorder(tmp_path / "bad.rrd") as rec:
        with pytest.raises(ValueError, match="plots/a"):
            rec.series("plots/a", np.arange(3), np.arange(4))
        with pytest.raises(ValueError, match="world/p"):
            rec.points_series("world/p", np.arange(3), np.zeros((2, 3)), (1, 1, 1, 1))


def test_reading_a_missing_entity_names_it(tmp_path):
    with Recorder(tmp_path / "r.rrd") as rec:
        rec.series("plots/a", np.arange(2), np.arange(2))
    with pytest.raises(KeyError, match="plots/nope"):
        read_scalar_series(tmp_path / "r.rrd", "plots/nope")


def test_empty_series_record_nothing_and_one_sample_series_are_recorded(tmp_path):
    path = tmp_path / "edge.rrd"
    with Recorder(path, closed_loop_blueprint()) as rec:
        rec.strips_series("world/none", np.zeros(0), [], (0, 0, 1, 1))
        rec.text_series("logs/none", [], [], [])
        rec.strips_series("world/one", np.array([0.5]), [[np.zeros((2, 3))]], (0, 0, 1, 1))
        rec.text_series("logs/one", [0.5], ["one"], ["WARN"])
    entities = recording_entities(path)
    assert "world/one" in entities and "logs/one" in entities
    assert "world/none" not in entities and "logs/none" not in entities
    times, strips = read_strips_series(path, "world/one")
    np.testing.assert_allclose(times, [0.5], atol=1e-9)
    assert len(strips) == 1 and strips[0][0].shape == (2, 3)


def test_a_legend_carries_its_name_and_its_colour_when_given_one(tmp_path):
    path = tmp_path / "legend.rrd"
    with Recorder(path, closed_loop_blueprint()) as rec:
        rec.legend("plots/coloured", "coloured", (1.0, 0.5, 0.0, 1.0))
        rec.legend("plots/plain", "plain")
    assert read_static(path, "plots/coloured", "SeriesLines:names") == ["coloured"]
    assert read_static(path, "plots/coloured", "SeriesLines:colors") == [0xFF7F00FF]  # packed 0xRRGGBBAA
    assert read_static(path, "plots/plain", "SeriesLines:names") == ["plain"]
    with pytest.raises(KeyError, match="SeriesLines:colors"):
        read_static(path, "plots/plain", "SeriesLines:colors")  # the viewer picks one
