"""The contact sensor against the straightforward implementation it replaced, on recorded states.

The states: the held robot standing, pushed sideways until one foot lifts, then let go (zero torques) so that
it falls and its knees, hands and head meet the floor. At every tick the per-foot forces, moments, counts and
CoPs and the non-foot contacts must agree with the reference below (the sensor's code before it read MuJoCo's
contact sensors), which loops over the contacts one at a time with ``mj_contactForce``.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from holding import hold_pose_step
from sim.contacts import ContactSensor
from sim.push import Push, PushSchedule
from sim.scene import SOLE_GEOMS, SOLE_SITES, load_model

SIDES = ("left", "right")


def reference_sole_wrenches(model: mujoco.MjModel, data: mujoco.MjData):
    """Per-foot force and moment about the sole site (world), contact counts and non-foot geom names,
    one contact at a time."""
    sole_geom = {model.geom(SOLE_GEOMS[side]).id: index for index, side in enumerate(SIDES)}
    forces, moments, counts = np.zeros((2, 3)), np.zeros((2, 3)), np.zeros(2, dtype=int)
    others: set[int] = set()
    force6 = np.zeros(6)
    for index in range(data.ncon):
        contact = data.contact[index]
        geom1, geom2 = int(contact.geom[0]), int(contact.geom[1])
        env1, env2 = model.geom_bodyid[geom1] == 0, model.geom_bodyid[geom2] == 0
        if env1 == env2:
            continue
        robot_geom = geom2 if env1 else geom1
        if robot_geom not in sole_geom:
            others.add(robot_geom)
            continue
        side = sole_geom[robot_geom]
        mujoco.mj_contactForce(model, data, index, force6)
        world = contact.frame.reshape(3, 3).T @ force6[:3]
        if not env1:  # the force acts on geom2; the robot is geom1
            world = -world
        lever = contact.pos - data.site_xpos[model.site(SOLE_SITES[SIDES[side]]).id]
        forces[side] += world
        moments[side] += np.cross(lever, world)
        counts[side] += 1
    names = tuple(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or str(g) for g in sorted(others))
    return forces, moments, counts, names


def reference_cop(data: mujoco.MjData, model: mujoco.MjModel, force: np.ndarray, moment: np.ndarray, side: int,
                  min_normal_force: float):
    if force[2] <= min_normal_force:
        return None
    origin = data.site_xpos[model.site(SOLE_SITES[SIDES[side]]).id]
    return origin + np.array([-moment[1] / force[2], moment[0] / force[2], 0.0])


def recorded_states(model: mujoco.MjModel):
    """Yield the MuJoCo data at every 5th tick of a stand, a lateral push and a fall."""
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    target = data.qpos.copy()
    pushes = PushSchedule(model, (Push(force_N=150.0, direction_deg=90.0, time_s=0.3, duration_s=0.2),))
    for tick in range(3000):
        if tick < 1200:
            pushes.apply(data)
            hold_pose_step(model, data, target)
        else:
            data.ctrl[:] = 0.0
            mujoco.mj_step(model, data)
        if tick % 5 == 0:
            yield data


@pytest.mark.parametrize("terrain", ["flat", "stairs"])
def test_sensor_matches_reference_on_recorded_states(terrain):
    model = load_model(terrain, "finite")
    sensor = ContactSensor(model)
    seen = {"two_feet": 0, "one_foot": 0, "others": 0}
    for data in recorded_states(model):
        forces, moments, counts = sensor.sole_wrenches(data)
        others = sensor.non_foot_contacts(data)
        ref_forces, ref_moments, ref_counts, ref_others = reference_sole_wrenches(model, data)
        np.testing.assert_allclose(forces, ref_forces, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(moments, ref_moments, rtol=1e-12, atol=1e-9)
        np.testing.assert_array_equal(counts, ref_counts)
        assert others == ref_others
        normal_forces, cops = sensor.sole_cops(data)
        np.testing.assert_allclose(normal_forces, ref_forces[:, 2], rtol=1e-12, atol=1e-9)
        for side in range(2):
            expected = reference_cop(data, model, ref_forces[side], ref_moments[side], side, sensor.min_normal_force)
            if expected is None:
                assert cops[side] is None
            else:
                np.testing.assert_allclose(cops[side], expected, rtol=1e-12, atol=1e-9)
        in_contact = ref_forces[:, 2] > sensor.min_normal_force
        seen["two_feet"] += int(in_contact.all())
        seen["one_foot"] += int(in_contact.sum() == 1)
        seen["others"] += int(bool(ref_others))
    # the recording covers every case the sensor distinguishes
    assert all(count > 0 for count in seen.values()), seen


def test_pair_table_orders_the_force_onto_the_robot():
    """MuJoCo's contact force acts on geom2: the sign flips it when the robot's geom is geom1, either order."""
    from sim.contacts import _OTHER, _pair_codes

    model = load_model("flat", "finite")
    code, sign = _pair_codes(model)
    floor = next(g for g in range(model.ngeom) if model.geom_bodyid[g] == 0)
    left = model.geom(SOLE_GEOMS["left"]).id
    shin = next(g for g in range(model.ngeom) if model.geom_bodyid[g] != 0 and g not in
                (left, model.geom(SOLE_GEOMS["right"]).id))
    assert (code[floor, left], sign[floor, left]) == (0, 1.0)
    assert (code[left, floor], sign[left, floor]) == (0, -1.0)
    assert code[floor, shin] == code[shin, floor] == _OTHER
    assert code[left, shin] > _OTHER and code[floor, floor] > _OTHER
