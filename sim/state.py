"""State conversion between MuJoCo and Pinocchio for a free-floating robot.

Conventions (MuJoCo 4 and Pinocchio 4; ``tests/model/test_mujoco_pinocchio.py`` checks them):

* base quaternion: MuJoCo ``qpos[3:7]`` is (w, x, y, z); Pinocchio ``q[3:7]`` is (x, y, z, w);
* base linear velocity: MuJoCo ``qvel[0:3]`` is expressed in the world frame, Pinocchio ``v[0:3]``
  in the base (local) frame; the angular velocity ``[3:6]`` is local in both;
* joint coordinates are identical when both models come from the same MJCF.

Hence ``v_pin = T @ qvel`` with ``T = blockdiag(R^T, I_3, I_{n})`` (:func:`base_velocity_map`), and
``M_mujoco = T^T M_pin T``.
"""

from __future__ import annotations

import math

import numpy as np

from controller.jit import kernel

BASE_NQ = 7
"""Configuration size of the free joint (position + unit quaternion)."""
BASE_NV = 6
"""Velocity size of the free joint (linear + angular)."""


@kernel
def _rotation_rows(w: float, x: float, y: float,
                   z: float) -> tuple[tuple[float, float, float], ...]:  # pragma: no cover - compiled
    """Rows of the rotation matrix of a quaternion (w, x, y, z), normalised here: R = I + s (w [v]x + [v]x^2) with
    s = 2 / |q|^2 (the one formula of the conversions, from Python and from the loop's kernel)."""
    scale = 2.0 / (w * w + x * x + y * y + z * z)
    return (
        (1.0 - scale * (y * y + z * z), scale * (x * y - w * z), scale * (x * z + w * y)),
        (scale * (x * y + w * z), 1.0 - scale * (x * x + z * z), scale * (y * z - w * x)),
        (scale * (x * z - w * y), scale * (y * z + w * x), 1.0 - scale * (x * x + y * y)),
    )


def quat_to_rotation(quat_wxyz: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) of a unit quaternion given as (w, x, y, z)."""
    return np.array(_rotation_rows(*np.asarray(quat_wxyz, dtype=float).tolist()))


def _check_dimensions(nq: int, nv: int, got: str) -> None:
    """A free-floating state has nv = nq - 1 >= 6 (``got`` names what was given, for the error)."""
    if nq < BASE_NQ or nv != nq - 1:
        raise ValueError(f"expected a free-floating state with len(qvel) == len(qpos) - 1 >= 6, got {got}")


def _check_sizes(qpos: np.ndarray, qvel: np.ndarray) -> None:
    # a vector of another rank counts as no size
    _check_dimensions(qpos.size if qpos.ndim == 1 else -1, qvel.size if qvel.ndim == 1 else -1,
                      f"qpos shape {qpos.shape} and qvel shape {qvel.shape}")
    # a finite sum is the cheap proof that every entry is finite; otherwise look entry by entry
    if not (math.isfinite(float(qpos.sum()) + float(qvel.sum()))) and not (
            np.all(np.isfinite(qpos)) and np.all(np.isfinite(qvel))):
        raise ValueError("state contains NaN or inf values")


def mujoco_to_pinocchio(qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Convert a MuJoCo (qpos, qvel) of a free-floating robot to Pinocchio (q, v)."""
    qpos = np.asarray(qpos, dtype=float)
    qvel = np.asarray(qvel, dtype=float)
    _check_sizes(qpos, qvel)
    return StateConverter(qpos.size, qvel.size).to_pinocchio(qpos, qvel)


class StateConverter:
    """:func:`mujoco_to_pinocchio` for one robot size without its checks, for the loop's every tick (which has
    checked the state's finiteness already), in one kernel.

    Args:
        nq, nv: sizes of the MuJoCo configuration and velocity (free joint included); nv = nq - 1 >= 6.
    """

    def __init__(self, nq: int, nv: int) -> None:
        _check_dimensions(nq, nv, f"nq {nq} and nv {nv}")

    def to_pinocchio(self, qpos: np.ndarray, qvel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio (q, v), new arrays, of the float64 MuJoCo (qpos, qvel) of the size given at construction (one
        kernel: the same numbers as the element-by-element conversion)."""
        q, v = np.empty(qpos.shape[0]), np.empty(qvel.shape[0])
        _to_pinocchio_into(qpos, qvel, q, v)
        return q, v


@kernel
def _to_pinocchio_into(qpos: np.ndarray, qvel: np.ndarray, q: np.ndarray,
                       v: np.ndarray) -> None:  # pragma: no cover - compiled
    """Pinocchio's (q, v) of MuJoCo's (qpos, qvel) into ``q``, ``v``: the quaternion (w, x, y, z) reordered to
    (x, y, z, w), the base's world linear velocity rotated into the base frame by R^T, R the rotation of
    :func:`_rotation_rows`, the rest copied."""
    for i in range(3):
        q[i] = qpos[i]
    q[3], q[4], q[5], q[6] = qpos[4], qpos[5], qpos[6], qpos[3]
    for i in range(BASE_NQ, qpos.shape[0]):
        q[i] = qpos[i]
    for i in range(3, qvel.shape[0]):
        v[i] = qvel[i]
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = _rotation_rows(qpos[3], qpos[4], qpos[5], qpos[6])
    a, b, c = qvel[0], qvel[1], qvel[2]
    v[0] = r00 * a + r10 * b + r20 * c
    v[1] = r01 * a + r11 * b + r21 * c
    v[2] = r02 * a + r12 * b + r22 * c


def pinocchio_to_mujoco(q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Convert a Pinocchio (q, v) of a free-floating robot to MuJoCo (qpos, qvel)."""
    q = np.asarray(q, dtype=float)
    v = np.asarray(v, dtype=float)
    _check_sizes(q, v)
    qpos = q.copy()
    qpos[3] = q[6]
    qpos[4:7] = q[3:6]
    qvel = v.copy()
    rotation = quat_to_rotation(qpos[3:7])
    qvel[0:3] = rotation @ v[0:3]
    return qpos, qvel


def base_velocity_map(qpos: np.ndarray) -> np.ndarray:
    """Matrix ``T`` (nv, nv) with ``v_pinocchio = T @ qvel_mujoco`` at configuration ``qpos`` (MuJoCo order)."""
    qpos = np.asarray(qpos, dtype=float)
    nv = qpos.size - 1
    velocity_map = np.eye(nv)
    velocity_map[0:3, 0:3] = quat_to_rotation(qpos[3:7]).T
    return velocity_map


MEASURED_SIZE = 24
"""Length of :func:`measured_values`' output: CoM position and velocity, the two soles, the base's and the body's
roll, pitch, yaw, the base's angular velocity and the angular momentum, 3 each."""


@kernel
def _rpy_into(rotation: np.ndarray, out: np.ndarray, offset: int) -> None:  # pragma: no cover - compiled
    """(roll, pitch, yaw) of R = Rz Ry Rx into ``out[offset : offset + 3]`` [rad]; the sine of the pitch is
    clamped to [-1, 1] (a NaN read as 1)."""
    sine = rotation[2, 0]
    if not sine <= 1.0:  # min(1.0, sine) of Python floats
        sine = 1.0
    if not sine >= -1.0:
        sine = -1.0
    out[offset] = math.atan2(rotation[2, 1], rotation[2, 2])
    out[offset + 1] = -math.asin(sine)
    out[offset + 2] = math.atan2(rotation[1, 0], rotation[0, 0])


@kernel
def measured_values(com_position: np.ndarray, com_velocity: np.ndarray, sole_left: np.ndarray,
                    sole_right: np.ndarray, base_rotation: np.ndarray, body_rotation: np.ndarray, momentum: np.ndarray,
                    out: np.ndarray) -> None:  # pragma: no cover - compiled
    """The measured state's vectors into ``out`` (:data:`MEASURED_SIZE`), 3 each: the CoM position and velocity,
    the left and right soles, the roll, pitch and yaw of ``base_rotation`` and of ``body_rotation``, and the
    angular part of the centroidal ``momentum`` (6,) at 21..23; 18..20, the base's angular velocity in the world,
    are left to the caller (numpy's matrix product, whose rounding a loop does not reproduce)."""
    for i in range(3):
        out[i] = com_position[i]
        out[3 + i] = com_velocity[i]
        out[6 + i] = sole_left[i]
        out[9 + i] = sole_right[i]
        out[21 + i] = momentum[3 + i]
    _rpy_into(base_rotation, out, 12)
    _rpy_into(body_rotation, out, 15)
