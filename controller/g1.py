"""The Unitree G1 from example-robot-data as a second robot for the controller (Pinocchio only).

example-robot-data 6.0 ships only the files (``import example_robot_data`` fails), under
``<site-packages>/cmeel.prefix/share/example-robot-data/robots/g1_description``.
"""

from __future__ import annotations

import sys
import sysconfig
from pathlib import Path

from controller.config import WbcConfig
from controller.robot_model import RobotModel, SoleSpec

G1_RELATIVE_URDF = Path("cmeel.prefix/share/example-robot-data/robots/g1_description/urdf/g1_29dof_rev_1_0.urdf")
"""Location of the G1 URDF inside site-packages."""
G1_SOLES = (
    SoleSpec("l_sole", 0.085, 0.025, "left_ankle_roll_link", (0.035, 0.0, -0.035)),
    SoleSpec("r_sole", 0.085, 0.025, "right_ankle_roll_link", (0.035, 0.0, -0.035)),
)
"""G1 soles: the rectangle spanned by the 4 foot collision spheres (x -0.05..0.12, y +-0.025, bottom 0.035 below the ankle roll link) [m]."""
G1_STANCE = {
    f"{side}_{joint}": angle
    for side in ("left", "right")
    for joint, angle in (("hip_pitch_joint", -0.3), ("knee_joint", 0.6), ("ankle_pitch_joint", -0.3))
}
"""A bent-knee double-support stance [rad]."""
G1_WBC_CONFIG = WbcConfig(pelvis_frame="pelvis", torso_frame="torso_link")
"""Controller configuration naming the G1's pelvis and torso frames."""


def g1_urdf_path() -> Path:
    """Path of the G1 URDF shipped by example-robot-data."""
    candidates = [Path(sysconfig.get_paths()["purelib"])] + [Path(p) for p in sys.path if p]
    for base in candidates:
        path = base / G1_RELATIVE_URDF
        if path.is_file():
            return path
    raise FileNotFoundError(f"{G1_RELATIVE_URDF} not found in site-packages (install example-robot-data)")


def g1_robot() -> RobotModel:
    """The G1 RobotModel in the bent-knee stance."""
    return RobotModel.from_urdf(g1_urdf_path(), G1_SOLES, G1_STANCE)
