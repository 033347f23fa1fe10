"""Checks of the COMAN MJCF model (models/coman_mjcf): structure, masses, geometry, the
`stand` keyframe in simulation, and that Pinocchio reads the same model as MuJoCo.

Reference numbers come from the iit-coman-ros-pkg tables quoted in models/coman_mjcf/README.md (joint table, link-inertial
table); they are repeated here on purpose so that an accidental edit of the XML is caught.
"""

from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest

MODEL_DIR = Path(__file__).resolve().parents[2] / "models" / "coman_mjcf"
ROBOT_XML = MODEL_DIR / "coman.xml"
SCENE_XML = MODEL_DIR / "scene.xml"

# (name, axis, lower, upper) in depth-first tree order: right leg, left leg, waist, right arm, left arm.
# From the "Actuated joints" table of iit-coman-ros-pkg (models/coman_mjcf/README.md).
JOINTS = [
    ("RHipSag", (0, 1, 0), -1.9199, 0.7854),
    ("RHipLat", (1, 0, 0), -1.0472, 0.4363),
    ("RHipYaw", (0, 0, 1), -0.8727, 0.8727),
    ("RKneeSag", (0, 1, 0), -0.1745, 1.9199),
    ("RAnkLat", (1, 0, 0), -0.6109, 0.6109),
    ("RAnkSag", (0, 1, 0), -1.2217, 1.2217),
    ("LHipSag", (0, 1, 0), -1.9199, 0.7854),
    ("LHipLat", (1, 0, 0), -0.4363, 1.0472),
    ("LHipYaw", (0, 0, 1), -0.8727, 0.8727),
    ("LKneeSag", (0, 1, 0), -0.1745, 1.9199),
    ("LAnkLat", (1, 0, 0), -0.6109, 0.6109),
    ("LAnkSag", (0, 1, 0), -1.2217, 1.2217),
    ("WaistLat", (0.939693, 0, 0.34202), -0.5236, 0.5235),
    ("WaistSag", (0, 1, 0), -0.3491, 0.8727),
    ("WaistYaw", (0, 0, 1), -1.3963, 1.3962),
    ("RShSag", (0, 1, 0), -3.4034, 1.6581),
    ("RShLat", (1, 0, 0), -2.094, 0.31415),
    ("RShYaw", (0, 0, 1), -1.5708, 1.5708),
    ("RElbj", (0, 1, 0), -2.3562, 0.0),
    ("LShSag", (0, 1, 0), -3.4034, 1.6581),
    ("LShLat", (1, 0, 0), -0.31415, 2.094),
    ("LShYaw", (0, 0, 1), -1.5708, 1.5708),
    ("LElbj", (0, 1, 0), -2.3562, 0.0),
]
JOINT_NAMES = [j[0] for j in JOINTS]

# Torque limits (N m): engineering estimates (models/coman_mjcf/README.md, "Torque/velocity limits").
TORQUE_LIMIT = {
    "HipSag": 55, "HipLat": 55, "KneeSag": 55, "AnkSag": 55,
    "HipYaw": 35, "AnkLat": 35,
    "WaistLat": 40, "WaistSag": 40, "WaistYaw": 40,
    "ShSag": 30, "ShLat": 30, "ShYaw": 25, "Elbj": 25,
}

# Link masses (kg), link-inertial table. Forearm = Forearm + WrMot2 + WrMot3 lumped.
BODY_MASS = {
    "Waist": 1.80087, "DWL": 0.54589, "DWS": 0.75398, "DWYTorso": 6.36172,
    "HipMot": 0.89258, "ThighUpLeg": 1.02461, "ThighLowLeg": 1.70011, "LowLeg": 1.40982,
    "Footmot": 0.72992, "Foot": 0.66647,
    "Shp": 0.56782, "Shr": 0.77684, "Shy": 1.04623, "Elb": 0.63307,
    "Forearm": 0.93352 + 0.26071 + 0.05401,
}
SIDED = {"HipMot", "ThighUpLeg", "ThighLowLeg", "LowLeg", "Footmot", "Foot", "Shp", "Shr", "Shy", "Elb", "Forearm"}


def _torque_limit(joint_name):
    return TORQUE_LIMIT[joint_name[1:] if joint_name[0] in "RL" and joint_name[1:] in TORQUE_LIMIT else joint_name]


@pytest.fixture(scope="module")
def robot():
    return mujoco.MjModel.from_xml_path(str(ROBOT_XML))


@pytest.fixture(scope="module")
def scene():
    return mujoco.MjModel.from_xml_path(str(SCENE_XML))


@pytest.fixture(scope="module")
def pin_model():
    return pin.buildModelFromMJCF(str(ROBOT_XML))


def _mj_to_pin_q(qpos):
    """MuJoCo free-joint quaternion is (w, x, y, z); Pinocchio's is (x, y, z, w)."""
    q = np.array(qpos, dtype=float)
    q[3:7] = [qpos[4], qpos[5], qpos[6], qpos[3]]
    return q


# ---------------------------------------------------------------- 1. structure
@pytest.mark.parametrize("which", ["robot", "scene"])
def test_structure(which, request):
    m = request.getfixturevalue(which)
    assert m.nq == 30 and m.nv == 29 and m.nu == 23
    assert m.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE and m.joint(0).name == "root"
    assert m.body(m.jnt_bodyid[0]).name == "Waist"
    hinge = [i for i in range(m.njnt) if m.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE]
    assert len(hinge) == 23 == m.njnt - 1
    assert [m.joint(i).name for i in hinge] == JOINT_NAMES
    for i, (name, axis, lo, hi) in zip(hinge, JOINTS):
        axis = np.asarray(axis, float)
        np.testing.assert_allclose(m.jnt_axis[i], axis / np.linalg.norm(axis), atol=1e-12, err_msg=name)
        assert m.jnt_limited[i], name
        np.testing.assert_allclose(m.jnt_range[i], [lo, hi], atol=1e-12, err_msg=name)
        tau = _torque_limit(name)
        assert m.jnt_actfrclimited[i], name
        np.testing.assert_allclose(m.jnt_actfrcrange[i], [-tau, tau], err_msg=name)
    # actuators: same names and order as the joints, direct torque motors, clamped
    assert [m.actuator(a).name for a in range(m.nu)] == JOINT_NAMES
    for a, name in enumerate(JOINT_NAMES):
        assert m.joint(m.actuator_trnid[a, 0]).name == name
        assert m.actuator_gear[a, 0] == 1.0
        assert m.actuator_ctrllimited[a]
        tau = _torque_limit(name)
        np.testing.assert_allclose(m.actuator_ctrlrange[a], [-tau, tau], err_msg=name)
    # joint defaults (README: armature, damping, no friction loss)
    np.testing.assert_allclose(m.dof_armature[6:], 0.01)
    np.testing.assert_allclose(m.dof_damping[6:], 0.1)
    np.testing.assert_allclose(m.dof_frictionloss, 0.0)
    # sensors at the imu site
    for s, t in [("imu_gyro", mujoco.mjtSensor.mjSENS_GYRO),
                 ("imu_accel", mujoco.mjtSensor.mjSENS_ACCELEROMETER),
                 ("imu_quat", mujoco.mjtSensor.mjSENS_FRAMEQUAT)]:
        assert m.sensor(s).type == t
        assert m.sensor(s).objid == m.site("imu").id
    assert m.opt.timestep == 0.001


def test_collision_filter(scene):
    """Robot geoms never collide with each other; only the floor collides with them."""
    floor = scene.geom("floor").id
    robot_geoms = [g for g in range(scene.ngeom) if g != floor]
    for g in robot_geoms:
        if scene.geom_contype[g] or scene.geom_conaffinity[g]:
            assert scene.geom_contype[g] == 1 and scene.geom_conaffinity[g] == 0, scene.geom(g).name
        assert scene.geom_group[g] in (2, 3), scene.geom(g).name
    assert scene.geom_contype[floor] == 1 and scene.geom_conaffinity[floor] == 1
    # the soles: 0.2 x 0.1 x 0.04 boxes, centre (0.03, 0, -0.07) in the ankle frame
    for side, body in [("l", "LFoot"), ("r", "RFoot")]:
        g = scene.geom(f"{side}_sole_geom")
        assert scene.body(g.bodyid[0]).name == body
        assert g.type[0] == mujoco.mjtGeom.mjGEOM_BOX
        np.testing.assert_allclose(g.size, [0.1, 0.05, 0.02])
        np.testing.assert_allclose(g.pos, [0.03, 0, -0.07])
        np.testing.assert_allclose(g.friction, [1.0, 0.02, 0.001])
        np.testing.assert_allclose(scene.site(f"{side}_sole").pos, [0.03, 0, -0.09])


# ---------------------------------------------------------------- 2. mass
def test_masses(robot):
    total = robot.body_subtreemass[robot.body("Waist").id]
    assert 30.5 <= total <= 31.5
    assert robot.body_subtreemass[0] == pytest.approx(total, abs=1e-12)
    expected_bodies = {"world"}
    for base, mass in BODY_MASS.items():
        names = ["R" + base, "L" + base] if base in SIDED else [base]
        for name in names:
            expected_bodies.add(name)
            assert robot.body(name).mass[0] == pytest.approx(mass, abs=1e-9), name
    assert {robot.body(b).name for b in range(robot.nbody)} == expected_bodies
    assert robot.body_subtreemass[0] == pytest.approx(sum(robot.body_mass), abs=1e-12)


# ---------------------------------------------------------------- 3. height
def _geom_top_z(m, d, g):
    """Highest world z of geom g, from its local AABB (centre, half sizes) and pose."""
    centre, half = m.geom_aabb[g, :3], m.geom_aabb[g, 3:]
    R = d.geom_xmat[g].reshape(3, 3)
    return d.geom_xpos[g, 2] + R[2] @ centre + np.abs(R[2]) @ half


def test_standing_height(robot):
    d = mujoco.MjData(robot)
    mujoco.mj_resetDataKeyframe(robot, d, robot.key("zero").id)
    mujoco.mj_kinematics(robot, d)
    for s in ("l_sole", "r_sole"):
        assert d.site(s).xpos[2] == pytest.approx(0.0, abs=1e-9)
    top = max(_geom_top_z(robot, d, g) for g in range(robot.ngeom))
    assert 0.92 <= top <= 0.96, top


# ---------------------------------------------------------------- 4. stand keyframe
def _convex_hull(points):
    """Andrew's monotone chain; returns the hull counter-clockwise."""
    pts = sorted(map(tuple, points))

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def _inside(hull, p, margin=0.0):
    """True if p is inside the CCW hull by at least margin (m)."""
    for a, b in zip(hull, np.roll(hull, -1, axis=0)):
        edge = b - a
        normal_in = np.array([-edge[1], edge[0]]) / np.linalg.norm(edge)
        if (p - a) @ normal_in < margin:
            return False
    return True


CORNERS = ["front_left", "front_right", "rear_left", "rear_right"]


def test_stand_keyframe_kinematics(scene):
    m = scene
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("stand").id)
    mujoco.mj_forward(m, d)
    for s in ("l_sole", "r_sole"):
        assert abs(d.site(s).xpos[2]) < 1e-4, s
        assert d.site(s).xmat.reshape(3, 3)[:, 2] @ [0, 0, 1] > 0.9999, s
    mid = 0.5 * (d.site("l_sole").xpos + d.site("r_sole").xpos)
    np.testing.assert_allclose(mid[:2], 0.0, atol=1e-9)
    np.testing.assert_allclose(d.qvel, 0.0)
    corners = [d.site(f"{side}_foot_{c}").xpos[:2] for side in "lr" for c in CORNERS]
    hull = _convex_hull(corners)
    com = d.subtree_com[m.body("Waist").id]
    assert _inside(hull, com[:2], margin=0.02), com
    # the crouch really is a crouch (-25/50/-25 deg): Waist well below the straight-leg 0.5168 m
    assert 0.46 < d.qpos[2] < 0.49


def _static_feedforward(m, d):
    """Joint torques that hold the current pose statically with both soles sharing the load:
    tau = g_j - J_j^T f, with the sole wrenches f the least-norm solution of J_b^T f = g_b."""
    jac = []
    for s in ("l_sole", "r_sole"):
        jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, d, jp, jr, m.site(s).id)
        jac += [jp, jr]
    jac = np.vstack(jac)
    g = d.qfrc_bias.copy()  # zero velocity: gravity only
    f = np.linalg.lstsq(jac[:, :6].T, g[:6], rcond=None)[0]
    return g[6:] - jac[:, 6:].T @ f


def test_stand_keyframe_simulation(scene):
    """0.5 s of simulation, joints held by PD (kp 300 N m/rad, kd 10 N m s/rad) plus a static
    gravity/contact feed-forward computed once at the keyframe (pure PD at kp 300 lets the
    crouch sag by ~16 mm, which is the gain, not the model)."""
    m = scene
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("stand").id)
    mujoco.mj_forward(m, d)
    q_ref = d.qpos[7:].copy()
    base0 = d.qpos[:3].copy()
    tau_ff = _static_feedforward(m, d)
    kp, kd = 300.0, 10.0
    lo, hi = m.actuator_ctrlrange.T
    floor = m.geom("floor").id
    soles = {m.geom("l_sole_geom").id, m.geom("r_sole_geom").id}
    max_pen, sole_contact = 0.0, set()
    for _ in range(500):  # 0.5 s at 1 kHz
        d.ctrl[:] = np.clip(tau_ff + kp * (q_ref - d.qpos[7:]) - kd * d.qvel[6:], lo, hi)
        mujoco.mj_step(m, d)
        for c in d.contact[: d.ncon]:
            pair = {c.geom1, c.geom2}
            assert floor in pair and len(pair & soles) == 1, (
                f"unexpected contact {m.geom(c.geom1).name} - {m.geom(c.geom2).name}")
            sole_contact |= pair & soles
            max_pen = max(max_pen, -c.dist)
    assert sole_contact == soles
    assert max_pen < 2e-3, max_pen
    assert np.linalg.norm(d.qpos[:3] - base0) < 5e-3
    assert np.all(np.isfinite(d.qpos))


# ---------------------------------------------------------------- 5. Pinocchio
def test_pinocchio_structure(robot, pin_model):
    pm = pin_model
    assert pm.nq == 30 and pm.nv == 29 and pm.njoints == 25  # universe + free flyer + 23
    assert pm.joints[1].shortname() == "JointModelFreeFlyer"
    assert list(pm.names)[2:] == JOINT_NAMES
    revolute = {"JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"}
    for j in range(2, pm.njoints):
        assert pm.joints[j].shortname() in revolute, pm.names[j]
    assert pin.computeTotalMass(pm) == pytest.approx(robot.body_subtreemass[0], abs=1e-9)
    for name in ["l_sole", "r_sole", "imu"] + [f"{s}_foot_{c}" for s in "lr" for c in CORNERS]:
        assert pm.existFrame(name, pin.FrameType.OP_FRAME), name
    np.testing.assert_allclose(pm.armature, robot.dof_armature, atol=1e-15)
    np.testing.assert_allclose(pm.damping, robot.dof_damping, atol=1e-15)
    # torque limits come through actuatorfrcrange; joint ranges through range
    np.testing.assert_allclose(pm.effortLimit[6:], robot.jnt_actfrcrange[1:, 1])
    np.testing.assert_allclose(pm.lowerPositionLimit[7:], robot.jnt_range[1:, 0])
    np.testing.assert_allclose(pm.upperPositionLimit[7:], robot.jnt_range[1:, 1])
    # keyframes arrive as reference configurations, quaternion converted to (x, y, z, w)
    for key in ("stand", "zero"):
        np.testing.assert_allclose(pm.referenceConfigurations[key], _mj_to_pin_q(robot.key(key).qpos), atol=1e-15)


def _mj_body_inertia(m, b):
    """Mass, COM and rotational inertia about the COM of body b, in b's frame."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, m.body_iquat[b])
    R = R.reshape(3, 3)
    return m.body_mass[b], m.body_ipos[b].copy(), R @ np.diag(m.body_inertia[b]) @ R.T


def _combine(m1, c1, I1, m2, c2, I2):
    """Two rigid bodies in one frame -> mass, COM, inertia about the COM (parallel axis)."""
    mass = m1 + m2
    com = (m1 * c1 + m2 * c2) / mass
    inertia = np.zeros((3, 3))
    for mi, ci, Ii in ((m1, c1, I1), (m2, c2, I2)):
        r = ci - com
        inertia += Ii + mi * (r @ r * np.eye(3) - np.outer(r, r))
    return mass, com, inertia


def test_pinocchio_inertias(robot, pin_model):
    """Each Pinocchio joint body carries the same spatial inertia as MuJoCo's body (the fixed
    forearms are merged into the elbow bodies, so merge them on the MuJoCo side too)."""
    m, pm = robot, pin_model
    for j in range(1, pm.njoints):
        name = pm.names[j]
        b = m.jnt_bodyid[m.joint(name).id]
        mass, com, inertia = _mj_body_inertia(m, b)
        # children of b without joints are rigidly attached: lump them in
        for c in range(m.nbody):
            if m.body_parentid[c] == b and m.body_jntnum[c] == 0:
                mc, comc, Ic = _mj_body_inertia(m, c)
                Rc = np.zeros(9)
                mujoco.mju_quat2Mat(Rc, m.body_quat[c])
                Rc = Rc.reshape(3, 3)
                mass, com, inertia = _combine(mass, com, inertia, mc, m.body_pos[c] + Rc @ comc, Rc @ Ic @ Rc.T)
        Y = pm.inertias[j]
        assert Y.mass == pytest.approx(mass, abs=1e-12), name
        np.testing.assert_allclose(Y.lever, com, atol=1e-12, err_msg=name)
        np.testing.assert_allclose(Y.inertia, inertia, atol=1e-12, err_msg=name)


def test_pinocchio_kinematics_match(scene, pin_model):
    m, pm = scene, pin_model
    pdata = pm.createData()
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    configs = [m.key("stand").qpos.copy()]
    q = m.key("stand").qpos.copy()
    q[7:] += rng.uniform(-0.3, 0.3, 23)
    quat = rng.normal(size=4)
    q[3:7] = quat / np.linalg.norm(quat)
    configs.append(q)
    for qpos in configs:
        d.qpos[:] = qpos
        mujoco.mj_forward(m, d)
        qp = _mj_to_pin_q(qpos)
        com = pin.centerOfMass(pm, pdata, qp)
        np.testing.assert_allclose(com, d.subtree_com[m.body("Waist").id], atol=1e-9)
        pin.framesForwardKinematics(pm, pdata, qp)
        for s in ("l_sole", "r_sole", "imu"):
            oMf = pdata.oMf[pm.getFrameId(s)]
            np.testing.assert_allclose(oMf.translation, d.site(s).xpos, atol=1e-9, err_msg=s)
            np.testing.assert_allclose(oMf.rotation, d.site(s).xmat.reshape(3, 3), atol=1e-9, err_msg=s)
