"""Names of the robot's bodies and sites that the stack uses, defined once for every layer.

Sizes, masses and limits are not repeated here: they are read from the MJCF (Pinocchio and MuJoCo both load
``models/coman_mjcf/coman.xml``). Only the names that tie code to that file live here.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class RobotDescription:
    """Where the stack finds the robot in the MJCF.

    Attributes:
        pelvis: body of the floating base; the paper pushes it.
        torso: body of the chest, turned through the waist for the hip strategy.
        sole_sites: (left, right) sites at the centre of each sole's bottom face; the sole frames.
        sole_geoms: (left, right) collision geoms of the soles (boxes; their size is the sole's).
        keyframe: the standing keyframe every run starts from.
    """

    pelvis: str = "Waist"
    torso: str = "DWYTorso"
    sole_sites: tuple[str, str] = ("l_sole", "r_sole")
    sole_geoms: tuple[str, str] = ("l_sole_geom", "r_sole_geom")
    keyframe: str = "stand"


COMAN = RobotDescription()
"""The COMAN-like model of ``models/coman_mjcf``."""
