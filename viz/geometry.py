"""Geometry shared by the recordings and the figures: sole outlines, support regions, terrain, quaternions.

Sizes always come from the run (the MuJoCo model's soles, the IPF's CoP region), never from constants here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

SAME_HEIGHT_TOLERANCE_M = 1e-6
"""Two footholds closer than this in height stand on the same tread [m]."""


def mujoco_quat_to_xyzw(quat_wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo quaternions (w, x, y, z) as rerun's (x, y, z, w), vectorised over leading axes."""
    quat = np.asarray(quat_wxyz, dtype=float)
    return np.concatenate([quat[..., 1:4], quat[..., 0:1]], axis=-1)


def roll_pitch_quat_xyzw(roll: np.ndarray, pitch: np.ndarray) -> np.ndarray:
    """Quaternions (x, y, z, w) of R = Ry(pitch) Rx(roll), vectorised."""
    cr, sr = np.cos(0.5 * roll), np.sin(0.5 * roll)
    cp, sp = np.cos(0.5 * pitch), np.sin(0.5 * pitch)
    # q_y(pitch) * q_x(roll) (Hamilton product, scalar last)
    return np.stack([cp * sr, sp * cr, -sp * sr, cp * cr], axis=-1)


def region_outline(center_xy: Sequence[float], bounds: Sequence[float], z: float) -> np.ndarray:
    """Closed outline (5, 3) of the axis-aligned region center + [b0, b1] x [b2, b3] at height ``z`` [m]."""
    x0, y0 = float(center_xy[0]), float(center_xy[1])
    b = [float(v) for v in bounds]
    return np.array([[x0 + b[0], y0 + b[2], z], [x0 + b[1], y0 + b[2], z], [x0 + b[1], y0 + b[3], z],
                     [x0 + b[0], y0 + b[3], z], [x0 + b[0], y0 + b[2], z]])


def sole_rectangle(center: Sequence[float], half_size: Sequence[float], lift: float = 0.0) -> np.ndarray:
    """Closed outline (5, 3) of an axis-aligned sole of ``half_size`` (half length, half width) centred at
    ``center``, ``lift`` above it [m]."""
    hx, hy = (float(v) for v in half_size[:2])
    return region_outline(center[:2], (-hx, hx, -hy, hy), float(center[2]) + lift)


def support_bounds(sole_pos: np.ndarray, in_contact: np.ndarray, half: np.ndarray) -> np.ndarray:
    """Axis-aligned bounds (n, 4: x_min, x_max, y_min, y_max) of the soles in contact (sole yaw ignored) [m].

    Args:
        sole_pos: (n, 2, 3) sole centres [m].
        in_contact: (n, 2) contact flags.
        half: (2, 2) half length and half width of each sole [m].

    NaN where no foot is in contact.
    """
    contact = np.asarray(in_contact, dtype=bool)
    lo = sole_pos[:, :, :2] - half[None]
    hi = sole_pos[:, :, :2] + half[None]
    mask = contact[:, :, None]
    x_lo = np.where(mask, lo, np.inf).min(axis=1)
    x_hi = np.where(mask, hi, -np.inf).max(axis=1)
    out = np.column_stack([x_lo[:, 0], x_hi[:, 0], x_lo[:, 1], x_hi[:, 1]])
    out[~np.any(contact, axis=1)] = np.nan
    return out


def support_height(sole_pos: np.ndarray, in_contact: np.ndarray) -> np.ndarray:
    """(n,) height of the supporting soles: the mean over the feet in contact, the lower sole when none is [m]."""
    z = sole_pos[:, :, 2]
    contact = np.asarray(in_contact, dtype=bool)
    count = contact.sum(axis=1)
    return np.where(count > 0, (z * contact).sum(axis=1) / np.maximum(count, 1), z.min(axis=1))


def terrain_boxes_from_footholds(footholds: np.ndarray, half_size: Sequence[float]
                                 ) -> tuple[np.ndarray, np.ndarray]:
    """Stair boxes (centres, half sizes; (k, 3) each, m) under the raised footholds of an IPF run.

    Consecutive footholds at the same height form one tread; a tread spans from halfway to the previous
    foothold at another height to halfway to the next one (the last one to its foothold plus a sole length of
    ``2 * half_size[0]``), and covers every foothold laterally (plus the half width ``half_size[1]``). Footholds at
    height <= 0 stand on the floor and draw nothing.
    """
    footholds = np.asarray(footholds, dtype=float).reshape(-1, 3)
    n = footholds.shape[0]
    if n == 0:
        return np.zeros((0, 3)), np.zeros((0, 3))
    y_lo = footholds[:, 1].min() - half_size[1]
    y_hi = footholds[:, 1].max() + half_size[1]
    centers, halves = [], []
    start = 0
    while start < n:
        end = start
        while end + 1 < n and math.isclose(footholds[end + 1, 2], footholds[start, 2], abs_tol=SAME_HEIGHT_TOLERANCE_M):
            end += 1
        z = footholds[start, 2]
        if z > 0.0:
            x_lo = 0.5 * (footholds[start - 1, 0] + footholds[start, 0]) if start > 0 else footholds[start, 0] - half_size[0]
            x_hi = 0.5 * (footholds[end, 0] + footholds[end + 1, 0]) if end + 1 < n else footholds[end, 0] + 2 * half_size[0]
            centers.append([0.5 * (x_lo + x_hi), 0.5 * (y_lo + y_hi), 0.5 * z])
            halves.append([0.5 * abs(x_hi - x_lo), 0.5 * (y_hi - y_lo), 0.5 * z])
        start = end + 1
    return np.array(centers).reshape(-1, 3), np.array(halves).reshape(-1, 3)


def contact_intervals(in_contact: np.ndarray) -> list[tuple[int, int, int]]:
    """(foot, first sample, last sample) of every contact interval of the (n, 2) contact flags."""
    out = []
    for foot in range(in_contact.shape[1]):
        flags = np.asarray(in_contact[:, foot], dtype=int)
        edges = np.diff(np.concatenate([[0], flags, [0]]))
        for start, stop in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
            out.append((foot, int(start), int(stop) - 1))
    return out


def last_of_each_step(support_side: Sequence[str]) -> np.ndarray:
    """Indices of the last NMPC update of every step (steps told apart by the stance side changing)."""
    if not support_side:
        return np.zeros(0, dtype=int)
    changed = np.array([a != b for a, b in zip(support_side[:-1], support_side[1:])], dtype=bool)
    return np.append(np.flatnonzero(changed), len(support_side) - 1).astype(int)


def active_interval(t: np.ndarray, force: np.ndarray) -> tuple[float, float] | None:
    """(first, last) sample time at which the (n, 3) ``force`` is non-zero, None when it never is [s]."""
    active = np.flatnonzero(np.linalg.norm(force, axis=1) > 0.0)
    return (float(t[active[0]]), float(t[active[-1]])) if active.size else None
