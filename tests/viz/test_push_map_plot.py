"""The push-map figure: one polar heat map per map on one colour scale, the colour the cell's max delta-v, the worst
cell marked, missing cells blank."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.max_push import MaxPushResult, Trial
from scenarios.push_map import MapSet, PushMap, PushMapGrid, SearchRange
from scenarios.result import Verdict
from viz.push_map_plot import push_map_figure, plot_push_map

MASS_KG = 30.0


def _map(forces: dict[tuple[float, float], float], grid: PushMapGrid, map_set: MapSet = MapSet()) -> PushMap:
    cells = {}
    for cell, force in forces.items():
        trials = [Trial(0.0, Verdict.RECOVERED), Trial(400.0, Verdict.FELL), Trial(force, Verdict.RECOVERED)]
        cells[cell] = MaxPushResult(map_set.query(*cell), force, trials, fallen_above_N=force + 5.0, mass_kg=MASS_KG)
    return PushMap(map_set, grid, SearchRange(), cells, mass_kg=MASS_KG)


def test_the_heat_map_colours_each_cell_by_its_delta_v_and_marks_the_worst(tmp_path):
    grid = PushMapGrid(4, 2)
    forces = {cell: 100.0 + 10.0 * index for index, cell in enumerate(grid.cells)}
    forces[(180.0, 0.5)] = 20.0
    fig = push_map_figure([_map(forces, grid)])
    polar = [ax for ax in fig.axes if ax.name == "polar"]
    assert len(polar) == 1
    mesh = polar[0].collections[0]
    values = np.asarray(mesh.get_array()).reshape(grid.phases, grid.directions)  # rows: phases
    assert values[1, 2] == pytest.approx(20.0 * 0.1 / MASS_KG)  # phase 0.5, 180 deg
    assert values[0, 1] == pytest.approx(forces[(90.0, 0.0)] * 0.1 / MASS_KG)
    marker = polar[0].collections[1].get_offsets()[0]
    np.testing.assert_allclose(marker, [np.pi, 0.75])  # 180 deg, in the middle of the outer ring
    assert "worst 0.067 m/s at 180 deg, phase 0.5" in polar[0].get_title()
    assert plot_push_map([_map(forces, grid)], tmp_path / "map.png").stat().st_size > 1000


def test_several_maps_share_one_colour_scale_and_missing_cells_are_blank(tmp_path):
    grid = PushMapGrid(2, 1)
    strong = _map({(0.0, 0.0): 200.0, (180.0, 0.0): 150.0}, grid)
    partial = _map({(0.0, 0.0): 100.0}, grid, MapSet(planner="lip"))
    fig = push_map_figure([strong, partial])
    polar = [ax for ax in fig.axes if ax.name == "polar"]
    assert len(polar) == 2
    norms = [ax.collections[0].norm for ax in polar]
    assert all(norm.vmax == pytest.approx(200.0 * 0.1 / MASS_KG) for norm in norms)
    values = polar[1].collections[0].get_array()
    assert np.ma.is_masked(values) and bool(np.ma.getmaskarray(values)[0, 1] if values.ndim == 2
                                            else np.ma.getmaskarray(values)[1])
    assert "lip baseline" in polar[1].get_title()
    assert plot_push_map([strong, partial], tmp_path / "compare.svg").stat().st_size > 1000


def test_no_map_or_a_bad_suffix_is_refused(tmp_path):
    with pytest.raises(ValueError, match="no push maps"):
        push_map_figure([])
    with pytest.raises(ValueError):
        plot_push_map([_map({}, PushMapGrid(1, 1))], tmp_path / "map.txt")


def test_the_figure_grows_by_one_map_width_per_map():
    from viz.push_map_plot import MAP_SIZE_IN

    grid = PushMapGrid(2, 1)
    one = _map({(0.0, 0.0): 200.0, (180.0, 0.0): 150.0}, grid)
    two = _map({(0.0, 0.0): 100.0}, grid, MapSet(planner="lip"))
    (width_1, height_1), (width_2, height_2) = (push_map_figure(maps).get_size_inches() for maps in ([one], [one, two]))
    assert width_2 - width_1 == pytest.approx(MAP_SIZE_IN)
    assert height_1 == height_2 and MAP_SIZE_IN < height_1 < MAP_SIZE_IN + 1.0  # a map and its title


def test_maps_side_by_side_and_a_map_without_a_finished_cell_drawn_blank():
    grid = PushMapGrid(2, 1)
    maps = [_map({(0.0, 0.0): 100.0}, grid), _map({}, grid, MapSet(planner="lip")), _map({}, grid, MapSet(seed=1))]
    polar = [ax for ax in push_map_figure(maps).axes if ax.name == "polar"]
    lefts = [ax.get_position().x0 for ax in polar]
    assert len(polar) == 3 and lefts == sorted(lefts) and len(set(lefts)) == 3  # one column each, in order
    blank = push_map_figure(maps[1:])  # no finite delta-v anywhere: the scale is 0..1, every cell masked
    (mesh, *_), *_ = [ax.collections for ax in blank.axes if ax.name == "polar"]
    assert mesh.norm.vmax == 1.0 and np.ma.getmaskarray(mesh.get_array()).all()
