"""Scenes: the point-foot variant, terrain, the robot facts read from the model, the initial state."""

from __future__ import annotations


import mujoco
import numpy as np
import pytest

from sim.scene import RobotFacts, load_model, reset_to_keyframe


def test_point_feet_variant_has_spheres_touching_at_sole_sites():
    model = load_model("flat", "point")
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    for side, prefix in (("left", "l"), ("right", "r")):
        geom = model.geom(f"{prefix}_sole_geom")
        assert geom.type[0] == mujoco.mjtGeom.mjGEOM_SPHERE
        bottom = data.geom_xpos[geom.id] - np.array([0.0, 0.0, geom.size[0]])
        np.testing.assert_allclose(bottom, data.site(f"{prefix}_sole").xpos, atol=1e-9)
    # Same robot: identical masses and inertias as the finite-foot model.
    finite = load_model("flat", "finite")
    np.testing.assert_array_equal(model.body_mass, finite.body_mass)
    np.testing.assert_array_equal(model.body_inertia, finite.body_inertia)


def test_stairs_scene_builds():
    model = load_model("stairs", "finite")
    names = {model.geom(i).name for i in range(model.ngeom)}
    assert {"stair_0", "stair_1", "stair_2"} <= names


def test_stairs_treads_are_a_step_deep_and_the_last_continues_as_the_landing():
    from sim.scene import stairs_terrain

    stairs = stairs_terrain(first_edge_x=0.45, step_depth=0.30, step_height=0.05, num_steps=3, top_length=2.0)
    extents = [(box.center[0] - box.half_size[0], box.center[0] + box.half_size[0]) for box in stairs.boxes]
    np.testing.assert_allclose(extents, [(0.45, 0.75), (0.75, 1.05), (1.05, 3.05)], rtol=0, atol=1e-12)
    assert [box.center[2] + box.half_size[2] for box in stairs.boxes] == pytest.approx([0.05, 0.10, 0.15])


def test_terrain_ground_height_ignores_ceilings():
    from sim.scene import Terrain, ceiling_terrain, stairs_terrain

    stairs = stairs_terrain(first_edge_x=0.45, step_depth=0.30, step_height=0.05, num_steps=3)
    assert [stairs.ground_height(x) for x in (0.3, 0.6, 0.9, 1.2)] == pytest.approx([0.0, 0.05, 0.10, 0.15])
    ceiling = ceiling_terrain(0.5, 1.0, clearance=0.91)
    assert Terrain(boxes=stairs.boxes + ceiling.boxes).ground_height(0.6) == pytest.approx(0.05)
    assert ceiling.ground_height(0.7) == 0.0
    (slab,) = ceiling.boxes
    assert slab.half_size == pytest.approx((0.25, 0.5, 0.025))  # half of 0.5 m long, 1 m wide, 5 cm thick
    assert slab.center == pytest.approx((0.75, 0.0, 0.935))  # its underside at the clearance


def test_robot_facts_are_read_from_the_model():
    finite = RobotFacts.from_model(load_model())
    assert finite.mass_kg == pytest.approx(30.854, abs=1e-3)  # models/coman_mjcf/README.md: 30.854 kg
    assert finite.gravity == pytest.approx(9.81)
    np.testing.assert_allclose(finite.sole_half_sizes, [[0.10, 0.05], [0.10, 0.05]])  # the 0.20 x 0.10 m sole box
    point = RobotFacts.from_model(load_model(feet="point"))
    assert point.point_feet and not finite.point_feet
    assert point.mass_kg == finite.mass_kg


def test_seeded_initial_state_is_perturbed_and_reproducible():
    model = load_model()
    first, second, unperturbed = (mujoco.MjData(model) for _ in range(3))
    reset_to_keyframe(model, first, seed=7)
    reset_to_keyframe(model, second, seed=7)
    reset_to_keyframe(model, unperturbed, seed=0)
    np.testing.assert_array_equal(first.qvel, second.qvel)
    assert np.all(unperturbed.qvel == 0.0)
    assert 1e-4 < np.abs(first.qvel[6:]).max() < 1e-2  # std 1e-3 rad/s over 23 joints
    assert np.all(first.qvel[:6] == 0.0)  # the base starts at rest


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: load_model(scene_path="/nonexistent/coman_missing.xml"), "coman_missing.xml"),
        (lambda: load_model("moon_base"), "moon_base"),
        (lambda: load_model("flat", "hooves"), "hooves"),
    ],
)
def test_bad_input_gives_clear_error(call, message):
    with pytest.raises((ValueError, FileNotFoundError)) as error:
        call()
    assert message in str(error.value)
