"""A held robot for the sim-layer tests: joints kept at a pose by a stiff PD plus the gravity bias."""

from __future__ import annotations

import mujoco
import numpy as np

from sim.push import PushSchedule

GRAVITY = 9.81
LEG_STIFFNESS, LEG_DAMPING = 600.0, 30.0  # N m/rad, N m s/rad: legs and waist nearly rigid, ankle rocking damped
ARM_STIFFNESS, ARM_DAMPING = 100.0, 2.0  # lighter arm joints: explicit damping must stay below ~2 * inertia / dt
ARM_JOINT_MARKERS = ("Sh", "Elb")


def pd_gains(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    names = [model.joint(i).name for i in range(1, model.njnt)]
    is_arm = np.array([any(marker in name for marker in ARM_JOINT_MARKERS) for name in names])
    return np.where(is_arm, ARM_STIFFNESS, LEG_STIFFNESS), np.where(is_arm, ARM_DAMPING, LEG_DAMPING)


def hold_pose_step(model: mujoco.MjModel, data: mujoco.MjData, target: np.ndarray) -> None:
    """One step with the joints held at ``target`` (MuJoCo joint order) by a stiff PD plus gravity bias."""
    stiffness, damping = pd_gains(model)
    error = target[7:] - data.qpos[7:]
    torque = stiffness * error - damping * data.qvel[6:] + data.qfrc_bias[6:]
    data.ctrl[:] = np.clip(torque, model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1])
    mujoco.mj_step(model, data)


def settle(model: mujoco.MjModel, seconds: float, push_schedule: PushSchedule | None = None):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_forward(model, data)
    target = data.qpos.copy()
    for _ in range(int(round(seconds / model.opt.timestep))):
        if push_schedule is not None:
            push_schedule.apply(data)
        hold_pose_step(model, data, target)
    mujoco.mj_forward(model, data)
    return data
