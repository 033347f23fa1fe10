"""MuJoCo side of the stack, and nothing else: scenes and terrain, state conversion, contact forces and the measured
CoP, pushes, falls, numerical health, and the closed loop that ticks the controller against MuJoCo.

The planner, the scenarios and the outputs live above it (``planner``, ``scenarios``, ``viz``, ``cli``).
"""

from sim.closed_loop import ClosedLoop, Ending, LoopOutcome, Termination
from sim.contacts import ContactMeasurement, ContactSensor, FootContact
from sim.falls import Fall, FallConfig, FallDetector
from sim.health import HealthLimits, HealthMonitor
from sim.push import Push, PushSchedule
from sim.scene import FEET_TYPES, MODEL_DIR, ROBOT_XML, SCENES, RobotFacts, load_model, load_spec, reset_to_keyframe
from sim.state import base_velocity_map, mujoco_to_pinocchio, pinocchio_to_mujoco, quat_to_rotation

__all__ = [
    "ClosedLoop",
    "ContactMeasurement",
    "ContactSensor",
    "Ending",
    "FEET_TYPES",
    "Fall",
    "FallConfig",
    "FallDetector",
    "FootContact",
    "HealthLimits",
    "HealthMonitor",
    "LoopOutcome",
    "MODEL_DIR",
    "Push",
    "PushSchedule",
    "ROBOT_XML",
    "RobotFacts",
    "SCENES",
    "Termination",
    "base_velocity_map",
    "load_model",
    "load_spec",
    "mujoco_to_pinocchio",
    "pinocchio_to_mujoco",
    "quat_to_rotation",
    "reset_to_keyframe",
]
