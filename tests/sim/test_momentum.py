"""The measured-momentum observer (sim/momentum.py): the CoP - CMP offset of an angular-momentum rate, the moment of
the contact forces about the CoM, and the QP's rate against Pinocchio's centroidal momentum derivative."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from sim.momentum import MIN_NORMAL_FORCE_N, MomentumSampler, contact_moment_about, cop_offset_of_rate


def test_cop_offset_is_minus_rate_y_and_plus_rate_x_over_the_normal_force() -> None:
    """Eq. (1): p_x = ... - L_dot_y / F_z, p_y = ... + L_dot_x / F_z."""
    np.testing.assert_allclose(cop_offset_of_rate(np.array([3.0, 6.0, 1.0]), 300.0), [-0.02, 0.01], rtol=1e-15)
    assert np.isnan(cop_offset_of_rate(np.ones(3), 0.5 * MIN_NORMAL_FORCE_N)).all()


def test_contact_moment_about_a_point() -> None:
    """A vertical force under the point's x offset and a pure moment: M = m + (o - c) x f."""
    forces = np.array([[0.0, 0.0, 100.0], [0.0, 0.0, 0.0]])
    moments = np.array([[0.0, 0.0, 0.0], [1.0, -2.0, 0.5]])
    origins = np.array([[0.05, 0.0, 0.0], [0.0, -0.1, 0.0]])
    moment = contact_moment_about(np.array([0.0, 0.0, 0.5]), forces, moments, origins)
    # (0.05, 0, -0.5) x (0, 0, 100) = (0, -5, 0)
    np.testing.assert_allclose(moment, [1.0, -7.0, 0.5], rtol=0, atol=1e-14)


def test_contact_moment_kernel_gives_numpys_bits() -> None:
    """The compiled moment against ``moments.sum(0) + np.cross(origins - point, forces).sum(0)``, bit for bit, for
    two feet and for five points, signed zeros included."""
    rng = np.random.default_rng(9)
    for count in (1, 2, 5):
        for _ in range(100):
            forces, moments, origins = (rng.normal(0.0, scale, (count, 3)) for scale in (100.0, 5.0, 0.3))
            moments[0, 1] = -0.0
            forces[-1, 0] = 0.0
            point = rng.normal(0.0, 0.5, 3)
            expected = moments.sum(axis=0) + np.cross(origins - point, forces).sum(axis=0)
            assert contact_moment_about(point, forces, moments, origins).tobytes() == expected.tobytes()


def test_qp_rate_is_the_centroidal_momentum_derivative(robot, mj_model) -> None:
    rng = np.random.default_rng(3)
    q = robot.q_reference.copy()
    q[7:] += rng.normal(0.0, 0.1, robot.na)
    v, a = rng.normal(0.0, 0.3, robot.nv), rng.normal(0.0, 1.0, robot.nv)
    sampler = MomentumSampler(mj_model, robot.model)
    data = robot.model.createData()
    step = 1e-6
    values = [pin.computeCentroidalMomentum(robot.model, data, pin.integrate(robot.model, q, t * v + 0.5 * t * t * a),
                                            v + t * a).angular.copy() for t in (step, -step)]
    np.testing.assert_allclose(sampler.qp_rate(q, v, a), (values[0] - values[1]) / (2 * step), rtol=0, atol=1e-5)


def test_the_planned_cmp_offset_is_the_plans_rate_over_its_normal_force(robot, mj_model) -> None:
    """The plan's CoP - CMP is (-L_dot_y, L_dot_x) / (m (g + c_z_ddot)) with the plan's vertical acceleration."""
    import mujoco
    from types import SimpleNamespace

    data = mujoco.MjData(mj_model)
    mujoco.mj_resetDataKeyframe(mj_model, data, mj_model.key("stand").id)
    mujoco.mj_forward(mj_model, data)
    rate = np.array([1.0, -2.0, 0.3])
    tick = SimpleNamespace(
        robot=SimpleNamespace(mass=30.0, gravity=9.81, centroidal_momentum=np.zeros(6), q=None, v=None),
        reference=SimpleNamespace(angular_momentum_rate=rate, angular_momentum=None,
                                  com_acceleration=np.array([0.0, 0.0, 1.5])),
        measured=SimpleNamespace(com_position=np.array([0.0, 0.0, 0.5])),
        output=SimpleNamespace(ok=False), data=data)
    sample = MomentumSampler(mj_model, robot.model).sample(tick)
    normal = 30.0 * (9.81 + 1.5)
    np.testing.assert_allclose(sample.cmp_offset_ref, [2.0 / normal, 1.0 / normal], rtol=1e-15)
    qp_rate = sample.angular_momentum_rate_qp  # a fallback tick has no QP solution: NaN on the three axes
    assert qp_rate.shape == (3,) and np.isnan(qp_rate).all()
    # a plan without a flywheel (no momentum planned) reads zero planned momentum on the three axes
    assert sample.angular_momentum_ref.tolist() == [0.0, 0.0, 0.0]
    planned = np.array([0.2, -0.1, 0.0])
    tick.reference.angular_momentum = planned
    with_momentum = MomentumSampler(mj_model, robot.model).sample(tick)
    assert with_momentum.angular_momentum_ref.tolist() == planned.tolist()
    assert not np.shares_memory(with_momentum.angular_momentum_ref, planned)
