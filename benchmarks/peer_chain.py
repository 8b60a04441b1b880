"""Peer IK models built from a compiled MuJoCo model, and an independent MuJoCo pose checker.

Not part of the package: the benchmarks' side (``benchmarks/real_arms.py``) of "the same arm in
every library". Nothing here calls jacobian-ik.

* :func:`serial_chain` reads, from a compiled ``mujoco.MjModel``, the chain from the world to a
  site: every body's ``body_pos``/``body_quat`` (constant, in its parent), every hinge or slide
  joint's ``jnt_pos`` (anchor) and ``jnt_axis`` in its body, the reference ``qpos0``, and the
  site's ``site_pos``/``site_quat``. MuJoCo moves a hinge as a rotation by ``q - qpos0`` about
  the axis through the anchor (``mj_kinematics``), so each joint becomes
  ``T(anchor) R(axis, q - qpos0) T(-anchor)`` between constant transforms.
* The peers' models are built from it by their adapters: ``adapters.rtb.ets`` (a roboticstoolbox
  ``ETS``; an unlimited hinge gets the qlim :data:`UNLIMITED_QLIM`), ``adapters.pinocchio``
  (``chain_model``, built joint by joint, and ``mjcf_model``, pinocchio's own MJCF import).
* :class:`MujocoChecker` is a fresh ``MjModel.from_xml_path`` of the arm's file with its own
  ``MjData``: ``mj_kinematics``, then ``site_xpos``/``site_xmat``, the reference every answer
  and every peer model is measured against.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

#: qlim given to rtb for an unlimited hinge: its random searches draw from qlim, and rtb
#: rejects an answer outside qlim, so a range that holds every angle twice over.
UNLIMITED_QLIM = (-2.0 * np.pi, 2.0 * np.pi)

_HINGE, _SLIDE = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)


@dataclass(frozen=True)
class ChainJoint:
    """One joint of a serial chain: ``T_before`` (constant, from the previous joint's moving
    frame, anchor shifts included), then the motion by ``q - qpos0`` about or along ``axis``."""

    name: str
    kind: str  # "hinge" or "slide"
    axis: np.ndarray  # (3,) unit, in the frame after T_before
    qpos0: float
    qpos_adr: int
    limited: bool
    lower: float
    upper: float
    before: np.ndarray  # (4, 4)


@dataclass(frozen=True)
class SerialChain:
    """The chain world -> site: its joints in order and the constant transform after the last."""

    joints: tuple[ChainJoint, ...]
    after: np.ndarray  # (4, 4): last joint's moving frame -> site frame
    site: str

    @property
    def names(self) -> tuple[str, ...]:
        """The joint names, world to site."""
        return tuple(j.name for j in self.joints)

    @property
    def lower(self) -> np.ndarray:
        """Lower limits (``-inf`` where unlimited) [rad, m]."""
        return np.array([j.lower if j.limited else -np.inf for j in self.joints])

    @property
    def upper(self) -> np.ndarray:
        """Upper limits (``+inf`` where unlimited) [rad, m]."""
        return np.array([j.upper if j.limited else np.inf for j in self.joints])

    def fk(self, q: np.ndarray) -> np.ndarray:
        """The site's world pose (4, 4) at one configuration, in numpy (the chain's own
        arithmetic, to check that it was read right)."""
        t = np.eye(4)
        for joint, value in zip(self.joints, np.asarray(q, dtype=float)):
            t = t @ joint.before @ motion(joint.kind, joint.axis, value - joint.qpos0)
        return t @ self.after


# ------------------------------------------------------------------------------ transforms
def quat_matrix(quat: np.ndarray) -> np.ndarray:
    """Rotation matrix of a unit quaternion (w, x, y, z)."""
    w, x, y, z = np.asarray(quat, dtype=float) / np.linalg.norm(quat)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def transform(pos: np.ndarray | None = None, rot: np.ndarray | None = None) -> np.ndarray:
    """Homogeneous (4, 4) transform from a translation and a rotation matrix."""
    t = np.eye(4)
    if rot is not None:
        t[:3, :3] = rot
    if pos is not None:
        t[:3, 3] = pos
    return t


def axis_angle(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix of ``angle`` [rad] about the unit ``axis`` (Rodrigues)."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)


def motion(kind: str, axis: np.ndarray, value: float) -> np.ndarray:
    if kind == "hinge":
        return transform(rot=axis_angle(axis, value))
    return transform(pos=axis * value)


def align_z(axis: np.ndarray) -> np.ndarray:
    """A rotation matrix whose z column is the unit ``axis`` (so ``R Rz(q) R^T`` turns about
    ``axis``)."""
    z = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


# ------------------------------------------------------------------------------ the chain
def _body_path(model: Any, body: int) -> list[int]:
    path = []
    while body != 0:
        path.append(body)
        body = int(model.body_parentid[body])
    return path[::-1]


def serial_chain(model: Any, site: str) -> SerialChain:
    """The serial chain from the world to ``site`` of a compiled ``MjModel``.

    Raises:
        ValueError: a ball or free joint on the path.
    """
    site_id = model.site(site).id
    joints: list[ChainJoint] = []
    pending = np.eye(4)
    for body in _body_path(model, int(model.site_bodyid[site_id])):
        pending = pending @ transform(model.body_pos[body], quat_matrix(model.body_quat[body]))
        start, count = int(model.body_jntadr[body]), int(model.body_jntnum[body])
        for j in range(start, start + count):
            kind = int(model.jnt_type[j])
            if kind not in (_HINGE, _SLIDE):
                raise ValueError(f"joint {model.joint(j).name!r}: only hinge and slide joints")
            anchor = np.array(model.jnt_pos[j], dtype=float)
            adr = int(model.jnt_qposadr[j])
            lo, hi = (float(v) for v in model.jnt_range[j])
            joints.append(
                ChainJoint(
                    name=model.joint(j).name,
                    kind="hinge" if kind == _HINGE else "slide",
                    axis=np.array(model.jnt_axis[j], dtype=float),
                    qpos0=float(model.qpos0[adr]),
                    qpos_adr=adr,
                    limited=bool(model.jnt_limited[j]),
                    lower=lo,
                    upper=hi,
                    before=pending @ transform(anchor),
                )
            )
            pending = transform(-anchor)
    site_t = transform(model.site_pos[site_id], quat_matrix(model.site_quat[site_id]))
    return SerialChain(tuple(joints), pending @ site_t, site)


# ------------------------------------------------------------------------------ the checker
class MujocoChecker:
    """A fresh MuJoCo model of the arm's file: the site's world pose at given configurations.

    Args:
        path: The MJCF (or URDF) file.
        site: The end-effector site.
        joints: The chain's joint names, in the order of q.
    """

    def __init__(self, path: str | Path, site: str, joints: tuple[str, ...]) -> None:
        self.model = mujoco.MjModel.from_xml_path(str(path))
        self.data = mujoco.MjData(self.model)
        self.site = self.model.site(site).id
        self.adr = np.array([self.model.jnt_qposadr[self.model.joint(n).id] for n in joints])

    def poses(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Site positions ``(N, 3)`` [m] and rotation matrices ``(N, 3, 3)`` at ``q (N, n)``."""
        q = np.atleast_2d(np.asarray(q, dtype=float))
        pos, rot = np.empty((len(q), 3)), np.empty((len(q), 3, 3))
        for i, qi in enumerate(q):
            self.data.qpos[self.adr] = qi
            mujoco.mj_kinematics(self.model, self.data)
            pos[i] = self.data.site_xpos[self.site]
            rot[i] = self.data.site_xmat[self.site].reshape(3, 3)
        return pos, rot

    def pose_matrix(self, q: np.ndarray) -> np.ndarray:
        """The site's world poses as ``(N, 4, 4)`` homogeneous transforms."""
        pos, rot = self.poses(q)
        t = np.tile(np.eye(4), (len(pos), 1, 1))
        t[:, :3, :3], t[:, :3, 3] = rot, pos
        return t


def rotation_angle(r_goal: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Angle [rad] of ``R_goal R^T`` for ``(..., 3, 3)`` rotations, accurate near 0 (atan2 of
    the skew part's norm and the trace, not arccos)."""
    d = r_goal @ np.swapaxes(r, -1, -2)
    skew = np.stack(
        [d[..., 2, 1] - d[..., 1, 2], d[..., 0, 2] - d[..., 2, 0], d[..., 1, 0] - d[..., 0, 1]],
        axis=-1,
    )
    trace = d[..., 0, 0] + d[..., 1, 1] + d[..., 2, 2]
    return np.arctan2(0.5 * np.linalg.norm(skew, axis=-1), 0.5 * (trace - 1.0))


def matrix_quat(rot: np.ndarray) -> np.ndarray:
    """Unit quaternions (w, x, y, z) ``(N, 4)`` of rotation matrices ``(N, 3, 3)``
    (``mju_mat2Quat``)."""
    out = np.empty((len(rot), 4))
    for i, r in enumerate(rot):
        mujoco.mju_mat2Quat(out[i], np.ascontiguousarray(r).reshape(9))
    return out
