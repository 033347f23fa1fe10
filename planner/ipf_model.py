"""Nonlinear inverted pendulum plus flywheel (IPF) model: CoP (1), DCM (10) and a plant integrator.

Conventions: world frame x forward, y left, z up; theta = (theta_roll, theta_pitch) about x and y.
"""

from __future__ import annotations

import numpy as np

__all__ = ["natural_frequency", "cop", "dcm", "integrate_constant_acceleration"]


def natural_frequency(gravity: float, com_height: float | np.ndarray) -> float | np.ndarray:
    """omega_0 = sqrt(g / h_c) [1/s] of the LIP used for the DCM and the references (7)."""
    if np.ndim(com_height):
        return np.sqrt(gravity / np.asarray(com_height, dtype=float))
    return float((gravity / com_height) ** 0.5)


def cop(
    com_pos: np.ndarray,
    com_acc: np.ndarray,
    theta_acc: np.ndarray,
    support_z: np.ndarray | float,
    *,
    mass: float,
    inertia_x: float,
    inertia_y: float,
    gravity: float,
) -> np.ndarray:
    """CoP (p_x, p_y) of eq. (1) [m], vectorised over leading dimensions.

    p_x = c_x - (c_z - d_z) c_x_dd / (g + c_z_dd) - I_y theta_pitch_dd / (m (g + c_z_dd))
    p_y = c_y - (c_z - d_z) c_y_dd / (g + c_z_dd) + I_x theta_roll_dd / (m (g + c_z_dd))

    Args:
        com_pos: (..., 3) CoM position [m].
        com_acc: (..., 3) CoM acceleration [m/s^2].
        theta_acc: (..., 2) body angular acceleration (roll, pitch) [rad/s^2].
        support_z: (...) height d_z of the stance foot [m].
    """
    com_pos = np.asarray(com_pos, dtype=float)
    com_acc = np.asarray(com_acc, dtype=float)
    theta_acc = np.asarray(theta_acc, dtype=float)
    denom = gravity + com_acc[..., 2]
    height = com_pos[..., 2] - np.asarray(support_z, dtype=float)
    mass_denom = mass * denom
    px = com_pos[..., 0] - height * com_acc[..., 0] / denom - inertia_y * theta_acc[..., 1] / mass_denom
    py = com_pos[..., 1] - height * com_acc[..., 1] / denom + inertia_x * theta_acc[..., 0] / mass_denom
    out = np.empty(px.shape + (2,))  # np.stack([px, py], axis=-1), without its generic overhead
    out[..., 0] = px
    out[..., 1] = py
    return out


def dcm(com_pos: np.ndarray, com_vel: np.ndarray, omega0: float | np.ndarray) -> np.ndarray:
    """Horizontal DCM c + c_dot / omega_0 (..., 2) [m] of (10)."""
    com_pos = np.asarray(com_pos, dtype=float)
    com_vel = np.asarray(com_vel, dtype=float)
    w = np.asarray(omega0, dtype=float)[..., None] if np.ndim(omega0) else omega0
    return com_pos[..., :2] + com_vel[..., :2] / w


def integrate_constant_acceleration(
    pos: np.ndarray, vel: np.ndarray, acc: np.ndarray, h: float
) -> tuple[np.ndarray, np.ndarray]:
    """Exact double-integrator integration over substeps of length h with one acceleration per substep.

    Args:
        pos, vel: (d,) initial position and velocity.
        acc: (n, d) acceleration of each substep.
        h: substep length [s].

    Returns:
        positions (n, d) and velocities (n, d) at the END of each substep.
    """
    acc = np.asarray(acc, dtype=float)
    vel_end = vel + h * np.cumsum(acc, axis=0)
    vel_start = np.vstack([vel[None, :], vel_end[:-1]])
    pos_end = pos + np.cumsum(vel_start * h + 0.5 * h * h * acc, axis=0)
    return pos_end, vel_end
