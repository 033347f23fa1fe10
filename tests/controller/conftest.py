"""Shared fixtures of the controller tests: random states, finite differences along a motion, WBC commands."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin
import pytest

from controller.robot_model import RobotModel
from controller.wbc import WbcCommand

FD_STEP = 1.0e-5
"""Time step of the central differences [s]."""


@pytest.fixture
def random_state(robot: RobotModel) -> Callable[..., tuple[np.ndarray, np.ndarray]]:
    """``random_state(seed)`` -> (q, v): the stand keyframe with perturbed joints and a tilted, moving base."""

    def make(seed: int, joint_std: float = 0.2, velocity_std: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
        rng = np.random.default_rng(seed)
        q = robot.q_reference.copy()
        q[3:7] = pin.Quaternion(pin.exp3(rng.normal(0.0, 0.1, 3))).coeffs()
        q[7:] += rng.normal(0.0, joint_std, robot.na)
        return q, rng.normal(0.0, velocity_std, robot.nv)

    return make


@pytest.fixture
def time_derivative(robot: RobotModel) -> Callable[..., np.ndarray]:
    """``time_derivative(f, q, v, a=None, frames=())``: d/dt f(robot) along q(t) = q (+) (t v + t^2/2 a),
    v(t) = v + t a at t = 0, by central differences (``robot`` is left updated at (q, v)).

    For a velocity f = J(q) v this is J a + J_dot v: with a = 0 the drift J_dot v."""

    def derivative(f: Callable[[RobotModel], np.ndarray], q: np.ndarray, v: np.ndarray,
                   a: np.ndarray | None = None, frames: tuple[int, ...] = ()) -> np.ndarray:
        a = np.zeros_like(v) if a is None else a
        values = []
        for t in (FD_STEP, -FD_STEP):
            robot.update(pin.integrate(robot.model, q, t * v + 0.5 * t * t * a), v + t * a, frames)
            values.append(np.array(f(robot), dtype=float, copy=True))
        robot.update(q, v, frames)
        return (values[0] - values[1]) / (2.0 * FD_STEP)

    return derivative


@pytest.fixture
def stand_command(robot: RobotModel) -> Callable[..., WbcCommand]:
    """``stand_command(in_contact=(True, True), loads=(1, 1), model=robot)``: hold the CoM and soles of ``model``
    (at its last update)."""

    def make(in_contact: tuple[bool, bool] = (True, True), loads: tuple[float, float] = (1.0, 1.0),
             model: RobotModel = robot) -> WbcCommand:
        robot = model
        soles = np.stack([robot.sole_translation(k).copy() for k in range(2)])
        rotations = np.stack([robot.sole_rotation(k).copy() for k in range(2)])
        z3, z23 = np.zeros(3), np.zeros((2, 3))
        return WbcCommand(robot.com_pos.copy(), z3, z3, z3, z3, z3, in_contact, np.array(loads, dtype=float),
                          soles, z23, z23, rotations, z3)

    return make


@pytest.fixture
def target_of() -> Callable[..., np.ndarray]:
    """``target_of(A, w, g)``: the target b of a task objective g = -A^T W b (A of full row rank, W = diag(w))."""

    def solve(jacobian: np.ndarray, weights: np.ndarray | float, g: np.ndarray) -> np.ndarray:
        return np.linalg.lstsq(jacobian.T, -g, rcond=None)[0] / weights

    return solve
