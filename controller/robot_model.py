"""Pinocchio robot model used by the whole-body controller.

One :meth:`RobotModel.update` per controller tick runs ``computeAllTerms`` (mass matrix,
nonlinear effects, joint Jacobians, CoM, centroidal map), a zero-acceleration forward pass
(for the drift terms J_dot v) and the frame placements. Every quantity the QP needs is then
read from cached arrays.

Conventions: Pinocchio configuration ``q = [p_base (world), quat_base (x, y, z, w), q_joints]``;
velocity ``v = [v_base (base frame), omega_base (base frame), v_joints]``. Frame Jacobians are
expressed in ``LOCAL_WORLD_ALIGNED`` (origin at the frame, axes of the world).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from controller.robot_description import COMAN, RobotDescription

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


@dataclass(frozen=True)
class SoleSpec:
    """A sole frame and its support rectangle.

    Attributes:
        name: frame name in the Pinocchio model (e.g. ``l_sole``).
        half_length: half of the sole length along its x axis [m].
        half_width: half of the sole width along its y axis [m].
        parent_frame: for URDF models without sole frames, the frame the sole is attached to.
        offset: sole origin in the parent frame [m] (only with ``parent_frame``).
    """

    name: str
    half_length: float
    half_width: float
    parent_frame: str | None = None
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def corners(self) -> np.ndarray:
        """Sole corners in the sole frame, (4, 3) [m]: front-left, front-right, back-left, back-right."""
        hl, hw = self.half_length, self.half_width
        return np.array([[hl, hw, 0.0], [hl, -hw, 0.0], [-hl, hw, 0.0], [-hl, -hw, 0.0]])


def soles_from_mjcf(path: str | Path, description: RobotDescription = COMAN) -> tuple[SoleSpec, SoleSpec]:
    """Left and right sole specs read from an MJCF: the sole sites of ``description`` and the half length and
    width of their collision boxes (Pinocchio's collision model of the same file)."""
    _, _, collision, _ = pin.buildModelsFromMJCF(str(path))
    boxes = {geometry.name: geometry.geometry for geometry in collision.geometryObjects}
    soles = []
    for site, geom in zip(description.sole_sites, description.sole_geoms):
        box = boxes.get(geom)
        if box is None or not hasattr(box, "halfSide"):
            raise ValueError(f"{path}: no sole box geom {geom!r} (the sole of site {site!r})")
        soles.append(SoleSpec(site, float(box.halfSide[0]), float(box.halfSide[1])))
    return soles[0], soles[1]


class RobotModel:
    """Floating-base robot model (Pinocchio) with two soles.

    Args:
        model: Pinocchio model with a free-flyer root joint.
        soles: (left, right) sole specifications.
        torque_limits: per actuated joint (Pinocchio velocity order, v[6:]) [N m].
        reference_configuration: nominal standing configuration q (Pinocchio convention).
        actuated_joint_names: names of the actuated joints in Pinocchio order.
    """

    def __init__(
        self,
        model: pin.Model,
        soles: tuple[SoleSpec, SoleSpec],
        torque_limits: np.ndarray,
        reference_configuration: np.ndarray | None = None,
    ) -> None:
        if model.joints[1].shortname() != "JointModelFreeFlyer":
            raise ValueError("the root joint must be a free flyer")
        self.model = model
        self.data = model.createData()
        self.soles = soles
        self.nq, self.nv = model.nq, model.nv
        self.na = self.nv - 6
        self.actuated_joint_names: list[str] = [model.names[j] for j in range(2, model.njoints)]
        if any(model.joints[j].nv != 1 for j in range(2, model.njoints)):
            raise ValueError("only 1-dof actuated joints are supported")
        self.torque_limits = np.asarray(torque_limits, dtype=float).copy()
        if self.torque_limits.shape != (self.na,):
            raise ValueError(f"torque_limits must have shape ({self.na},)")
        self.mass = float(sum(inertia.mass for inertia in model.inertias))
        self.gravity = float(-model.gravity.linear[2])
        self.q_reference = (
            pin.neutral(model) if reference_configuration is None else np.asarray(reference_configuration, float).copy()
        )
        self.sole_ids = [model.getFrameId(s.name) for s in soles]
        for s, fid in zip(soles, self.sole_ids):
            if fid >= model.nframes:
                raise ValueError(f"frame {s.name!r} not found")
        self.sole_corners_local = [s.corners() for s in soles]
        self._frame_cache: dict[str, int] = {}
        self._shrunk_corners: dict[tuple[int, float], np.ndarray] = {}
        self.q = pin.neutral(model)
        self.v = np.zeros(self.nv)
        # per-tick caches
        self._sole_jac = [np.zeros((6, self.nv)) for _ in soles]
        self._sole_drift = [np.zeros(6) for _ in soles]
        self._frame_jac: dict[int, np.ndarray] = {}
        self._frame_angular_jac: dict[int, np.ndarray] = {}
        self._frame_drift: dict[int, np.ndarray] = {}
        self._com_drift = np.zeros(3)
        self._centroidal_angular_drift: np.ndarray | None = None
        self._bind_data_views()

    def _bind_data_views(self) -> None:
        """Keep the numpy views of the ``data`` arrays the accessors return: they refer to storage Pinocchio
        rewrites in place (the dimensions never change), and reading a member of ``pin.Data`` makes a new view
        each time (about 1 us in the tick for ``data.com[0]``)."""
        data = self.data
        self._mass_matrix, self._bias_forces = data.M, data.nle
        self._com_pos, self._com_vel, self._com_jacobian = data.com[0], data.vcom[0], data.Jcom
        self._com_acceleration_view = data.acom[0]  # read as the CoM drift after the zero-acceleration pass
        self._centroidal_map = data.Ag
        self._centroidal_momentum = data.hg.vector
        # the placements' rotations and translations are views of data.oMf, which Pinocchio rewrites in place
        self._sole_rotation = [data.oMf[fid].rotation for fid in self.sole_ids]
        self._sole_translation = [data.oMf[fid].translation for fid in self.sole_ids]
        self._frame_rotation: dict[int, np.ndarray] = {}

    def __setstate__(self, state: dict) -> None:
        """A copied or unpickled model binds the views to its own ``data``."""
        self.__dict__.update(state)
        self._bind_data_views()

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_mjcf(
        cls,
        path: str | Path,
        soles: tuple[SoleSpec, SoleSpec] | None = None,
        keyframe: str | None = "stand",
    ) -> "RobotModel":
        """Build from a MuJoCo MJCF file (the robot file, so MuJoCo and Pinocchio share it).

        Torque limits come from the joints' ``actuatorfrcrange`` (Pinocchio reads it into
        ``effortLimit``), the reference configuration from the keyframe ``keyframe`` when present
        (Pinocchio reads keyframes into ``referenceConfigurations``, in its own quaternion order).
        """
        path = str(path)
        model = pin.buildModelFromMJCF(path)
        limits = np.asarray(model.effortLimit[6:], dtype=float).copy()
        if not np.all(np.isfinite(limits)):
            raise ValueError(f"{path}: every actuated joint needs an actuatorfrcrange torque limit")
        q_ref = None
        if keyframe is not None and keyframe in model.referenceConfigurations:
            q_ref = np.asarray(model.referenceConfigurations[keyframe], dtype=float).copy()
        return cls(model, soles if soles is not None else soles_from_mjcf(path), limits, q_ref)

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        sole_frames: tuple[SoleSpec, SoleSpec],
        reference_joint_positions: dict[str, float] | None = None,
    ) -> "RobotModel":
        """Build from a URDF with a free-flyer root, adding the sole frames to their parents.

        Torque limits are the URDF ``effort`` limits. ``reference_joint_positions`` sets the
        joints of the nominal stance (others 0) [rad]; the base height is chosen so the soles touch z = 0.
        """
        model = pin.buildModelFromUrdf(str(path), pin.JointModelFreeFlyer())
        for sole in sole_frames:
            if sole.parent_frame is None:
                continue
            parent = model.frames[model.getFrameId(sole.parent_frame)]
            placement = parent.placement * pin.SE3(np.eye(3), np.asarray(sole.offset, float))
            model.addFrame(pin.Frame(sole.name, parent.parentJoint, placement, pin.FrameType.OP_FRAME))
        q_ref = pin.neutral(model)
        for name, value in (reference_joint_positions or {}).items():
            q_ref[model.joints[model.getJointId(name)].idx_q] = value
        data = model.createData()
        pin.framesForwardKinematics(model, data, q_ref)
        q_ref[2] -= min(data.oMf[model.getFrameId(s.name)].translation[2] for s in sole_frames)
        limits = np.asarray(model.effortLimit[6:], dtype=float)
        return cls(model, sole_frames, limits, q_ref)

    # ------------------------------------------------------------------ per-tick update
    def frame_id(self, name: str) -> int:
        """Frame index of ``name`` (cached)."""
        fid = self._frame_cache.get(name)
        if fid is None:
            fid = self.model.getFrameId(name)
            if fid >= self.model.nframes:
                raise ValueError(f"frame {name!r} not found")
            self._frame_cache[name] = fid
        return fid

    def update(self, q: np.ndarray, v: np.ndarray, extra_frames: tuple[int, ...] = ()) -> None:
        """Compute every dynamic and kinematic quantity for state (q, v).

        Args:
            q: configuration (nq,), Pinocchio convention.
            v: velocity (nv,), Pinocchio convention (base linear velocity in the base frame).
            extra_frames: frame ids whose Jacobian and drift are also cached (pelvis, torso...).
        """
        model, data = self.model, self.data
        self.q, self.v = q, v
        # computeAllTerms also leaves the joints' spatial accelerations at zero v_dot in data.a (its forward pass
        # is RNEA's with a = 0): the drift terms J_dot v of the frames and the CoM are read from them, bit for bit
        # what a forwardKinematics(q, v, 0) pass would give (tests/controller/test_robot_model.py)
        pin.computeAllTerms(model, data, q, v)
        pin.updateFramePlacements(model, data)  # the sole and frame rotations are views of data.oMf: updated
        for k, fid in enumerate(self.sole_ids):
            self._sole_jac[k] = pin.getFrameJacobian(model, data, fid, LWA)
            self._sole_drift[k] = pin.getFrameClassicalAcceleration(model, data, fid, LWA).vector
        frame_rotation = self._frame_rotation
        for fid in extra_frames:
            self._frame_jac[fid] = jac = pin.getFrameJacobian(model, data, fid, LWA)
            self._frame_angular_jac[fid] = jac[3:]
            if fid not in frame_rotation:
                frame_rotation[fid] = data.oMf[fid].rotation
            self._frame_drift[fid] = pin.getFrameClassicalAcceleration(model, data, fid, LWA).angular.copy()
        pin.centerOfMass(model, data, pin.KinematicLevel.ACCELERATION, False)
        self._com_drift = self._com_acceleration_view.copy()
        self._centroidal_angular_drift = None

    # ------------------------------------------------------------------ accessors
    @property
    def mass_matrix(self) -> np.ndarray:
        """Joint-space inertia matrix M(q) (nv, nv) (full symmetric in Pinocchio 4)."""
        return self._mass_matrix

    @property
    def bias_forces(self) -> np.ndarray:
        """Nonlinear effects h(q, v) = C(q, v) v + g(q) (nv,) [N, N m]."""
        return self._bias_forces

    @property
    def com_pos(self) -> np.ndarray:
        """Centre of mass position in the world (3,) [m]."""
        return self._com_pos

    @property
    def com_vel(self) -> np.ndarray:
        """Centre of mass velocity in the world (3,) [m/s]."""
        return self._com_vel

    @property
    def com_jacobian(self) -> np.ndarray:
        """CoM Jacobian (3, nv): c_dot = J_com v."""
        return self._com_jacobian

    @property
    def com_drift(self) -> np.ndarray:
        """CoM acceleration at zero generalized acceleration, J_com_dot v (3,) [m/s^2]."""
        return self._com_drift

    @property
    def centroidal_map(self) -> np.ndarray:
        """Centroidal momentum matrix A_g (6, nv): h_g = A_g v = [linear; angular] about the CoM."""
        return self._centroidal_map

    def centroidal_angular_drift(self) -> np.ndarray:
        """A_g,ang_dot v: the rate of the angular momentum about the CoM at zero generalized acceleration (3,)
        [N m], at the state of the last :meth:`update` (from its zero-acceleration pass, on first use after it)."""
        if self._centroidal_angular_drift is None:
            rate = pin.computeCentroidalMomentumTimeVariation(self.model, self.data)
            self._centroidal_angular_drift = rate.angular.copy()
        return self._centroidal_angular_drift

    @property
    def centroidal_momentum(self) -> np.ndarray:
        """Centroidal momentum [linear (N s); angular (N m s)] (6,), a view rewritten by each :meth:`update`."""
        return self._centroidal_momentum

    def sole_placement(self, k: int) -> pin.SE3:
        """World placement of sole k (0 left, 1 right)."""
        return self.data.oMf[self.sole_ids[k]]

    def sole_rotation(self, k: int) -> np.ndarray:
        """World rotation of sole k at the last :meth:`update` (3, 3)."""
        return self._sole_rotation[k]

    def sole_translation(self, k: int) -> np.ndarray:
        """World position of sole k at the last :meth:`update` (3,) [m]."""
        return self._sole_translation[k]

    def sole_jacobian(self, k: int) -> np.ndarray:
        """6-D sole Jacobian (6, nv) in LOCAL_WORLD_ALIGNED: [linear; angular]."""
        return self._sole_jac[k]

    def sole_drift(self, k: int) -> np.ndarray:
        """Sole classical acceleration at zero v_dot, J_dot v (6,): [linear; angular]."""
        return self._sole_drift[k]

    def sole_velocity(self, k: int) -> np.ndarray:
        """Sole spatial velocity [linear; angular] in LOCAL_WORLD_ALIGNED (6,)."""
        return self._sole_jac[k] @ self.v

    def frame_placement(self, fid: int) -> pin.SE3:
        """World placement of frame ``fid`` (after :meth:`update`)."""
        return self.data.oMf[fid]

    def frame_rotation(self, fid: int) -> np.ndarray:
        """World rotation of frame ``fid`` at the last :meth:`update` (3, 3): a view of its placement, which each
        update rewrites in place, kept from the first call."""
        rotation = self._frame_rotation.get(fid)
        if rotation is None:
            rotation = self._frame_rotation[fid] = self.data.oMf[fid].rotation
        return rotation

    def frame_angular_jacobian(self, fid: int) -> np.ndarray:
        """Angular rows of the frame Jacobian (3, nv), world axes (frame passed in ``extra_frames``)."""
        return self._frame_angular_jac[fid]

    def frame_angular_drift(self, fid: int) -> np.ndarray:
        """Angular acceleration of frame ``fid`` at zero v_dot (3,) [rad/s^2]."""
        return self._frame_drift[fid]

    def corner_offsets_world(self, k: int, margin: float = 0.0) -> np.ndarray:
        """Sole-k corner positions relative to the sole origin, world axes (4, 3) [m].

        ``margin`` [m] moves each corner inwards along x and y (a CoP safety margin).
        """
        key = (k, margin)
        corners = self._shrunk_corners.get(key)
        if corners is None:
            corners = self.sole_corners_local[k] - margin * np.sign(self.sole_corners_local[k])
            self._shrunk_corners[key] = corners
        return corners @ self.data.oMf[self.sole_ids[k]].rotation.T
