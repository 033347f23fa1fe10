"""MuJoCo side of the stack: scenes, state conversion, contact/CoP measurement, pushes, fall detection.

Importing this package first pins OpenBLAS to one thread (unless the environment says otherwise): the QPs are
small, threads only add overhead, and with several threads the summation order, hence the closed loop, varies
from run to run. It takes effect only if numpy is not imported yet (run_sim.py and the tests import it first).
"""

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from sim.contacts import ContactMeasurement, ContactSensor, FootContact
from sim.falls import Fall, FallConfig, FallDetector
from sim.push import Push, PushSchedule
from sim.scene import FEET_TYPES, MODEL_DIR, ROBOT_XML, SCENES, load_model, load_spec
from sim.state import (
    base_velocity_map,
    mujoco_to_pinocchio,
    pinocchio_to_mujoco,
    quat_to_rotation,
)

__all__ = [
    "ContactMeasurement",
    "ContactSensor",
    "FEET_TYPES",
    "Fall",
    "FallConfig",
    "FallDetector",
    "FootContact",
    "MODEL_DIR",
    "Push",
    "PushSchedule",
    "ROBOT_XML",
    "SCENES",
    "base_velocity_map",
    "load_model",
    "load_spec",
    "mujoco_to_pinocchio",
    "pinocchio_to_mujoco",
    "quat_to_rotation",
]
