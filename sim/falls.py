"""Fall detection: the pelvis too low or the torso tilted too far (a non-foot contact is sensed by the contacts)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from controller.robot_description import COMAN
from sim.data_views import DataViews

_ZZ = 8
"""Index of the (z, z) entry in a row-major flattened 3 x 3 rotation matrix (MuJoCo's ``xmat`` rows)."""


@dataclass(frozen=True)
class FallConfig:
    """Thresholds of :class:`FallDetector`.

    Attributes:
        min_pelvis_height: the pelvis (``Waist`` body origin) must stay at least this high (m) above the
            lower of the two sole sites; the nominal crouch has it about 0.48 m above the soles.
        max_torso_tilt: largest angle (rad) between the torso's z axis and the world vertical.
        pelvis_body: body whose origin is the pelvis.
        torso_body: body whose z axis is the torso's.
    """

    min_pelvis_height: float = 0.30
    max_torso_tilt: float = math.radians(45.0)
    pelvis_body: str = COMAN.pelvis
    torso_body: str = COMAN.torso

    def __post_init__(self) -> None:
        if not (math.isfinite(self.min_pelvis_height) and self.min_pelvis_height > 0.0):
            raise ValueError(f"min_pelvis_height must be positive, got {self.min_pelvis_height!r} m")
        if not (0.0 < self.max_torso_tilt < math.pi):
            raise ValueError(f"max_torso_tilt must be in (0, pi), got {self.max_torso_tilt!r} rad")


@dataclass(frozen=True)
class Fall:
    """A detected fall: ``kind`` is ``pelvis_height``, ``non_foot_contact`` or ``torso_tilt``."""

    kind: str
    detail: str

    def __str__(self) -> str:
        return f"{self.kind}: {self.detail}"


class FallDetector:
    """Checks a MuJoCo state for a fall and returns the reason."""

    def __init__(self, model: mujoco.MjModel, config: FallConfig = FallConfig()) -> None:
        self.config = config
        self._pelvis = model.body(config.pelvis_body).id
        self._torso = model.body(config.torso_body).id
        self._soles = [model.site(name).id for name in COMAN.sole_sites]
        self._views = DataViews("site_xpos", "xpos", "xmat")

    def check(self, data: mujoco.MjData) -> Fall | None:
        """Return the first fall reason found in ``data`` (pelvis too low, torso tilted), or None. Contacts of
        robot geoms other than the soles are the other kind of fall: see ``ContactSensor.non_foot_contacts``."""
        site_xpos, xpos, xmat = self._views.of(data)
        sole_height = min(float(site_xpos[site, 2]) for site in self._soles)
        pelvis_height = float(xpos[self._pelvis, 2]) - sole_height
        if pelvis_height < self.config.min_pelvis_height:
            return Fall(
                "pelvis_height",
                f"pelvis {pelvis_height:.3f} m above the lower sole, below {self.config.min_pelvis_height:.3f} m",
            )
        cos_tilt = float(xmat[self._torso, _ZZ])  # the world z of the torso's z axis
        tilt = math.acos(cos_tilt if -1.0 <= cos_tilt <= 1.0 else float(np.clip(cos_tilt, -1.0, 1.0)))
        if tilt > self.config.max_torso_tilt:
            return Fall(
                "torso_tilt",
                f"torso tilted {math.degrees(tilt):.1f} deg, above {math.degrees(self.config.max_torso_tilt):.1f} deg",
            )
        return None
