"""MuJoCo backend: k(q) and J(q) read off the MJCF end-effector site with ``mj_jacSite``."""

from __future__ import annotations

import dataclasses
import threading
from typing import Any

import mujoco
import numpy as np

from .errors import InvalidInputError
from .robot import Robot, RobotSpec

__all__ = ["MujocoRobot"]


class _Workspace(threading.local):
    """One thread's :class:`mujoco.MjData` and Jacobian buffers, made on its first call."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.data = mujoco.MjData(model)
        self.jacp = np.zeros((3, model.nv))
        self.jacr = np.zeros((3, model.nv))


class MujocoRobot(Robot):
    """Kinematics computed by MuJoCo from the robot's MJCF.

    For each configuration: ``mj_kinematics``, then ``mj_comPos`` (without it ``mj_jacSite``
    returns a stale Jacobian), then ``mj_jacSite`` on the ``end_effector`` site. Position rows come
    from the site position and the translational Jacobian; an angular row (rotation about a
    world axis) comes from the rotational Jacobian, and its value from the site frame via
    ``atan2``. That angle is defined only modulo 2 pi: the branch is chosen nearest to the sum of
    the joint angles about that axis, so the value equals the paper's unwrapped sum (eqs 18-19)
    and both backends give identical task errors.

    Thread safety: the :class:`mujoco.MjModel` is shared read-only; every thread evaluates in
    its own :class:`mujoco.MjData` (a ``threading.local``, created on the thread's first call),
    so one ``MujocoRobot`` may be used by several threads at once. Pickling keeps the model and
    drops the per-thread data (it is made again on the next call). Batched inputs are evaluated
    one configuration at a time.

    Args:
        spec: The robot's spec.
        model: An already compiled model (e.g. by a loader of another file format, see
            :func:`jacobian_ik.models.mjcf.robot_from_model`); it is kept in ``spec.model``.
            None: ``spec.model``, else the model compiled from ``spec.xml_path()``.

    Raises:
        InvalidInputError: ``model`` has no site ``spec.site`` or no joint of ``spec.joints``.
    """

    backend = "mujoco"

    def __init__(self, spec: RobotSpec, model: mujoco.MjModel | None = None) -> None:
        if model is None:
            model = spec.model
        elif spec.model is not model:
            spec = dataclasses.replace(spec, model=model)
        super().__init__(spec)
        if model is None:
            model = mujoco.MjModel.from_xml_path(str(spec.xml_path()))
        self.model = model
        #: qpos / dof addresses of the moving joints: None when they are all of the model's
        #: (the built-in robots); an arm loaded from a file holds its other joints at ``qpos0``.
        self.qpos_adr: np.ndarray | None = None
        self.dof_adr: np.ndarray | None = None
        if spec.joints:
            ids = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in spec.joints]
            if min(ids) < 0:
                missing = [j for j, i in zip(spec.joints, ids) if i < 0]
                raise InvalidInputError(f"`model` has no joint {', '.join(map(repr, missing))}")
            self.qpos_adr = np.array([int(self.model.jnt_qposadr[j]) for j in ids])
            self.dof_adr = np.array([int(self.model.jnt_dofadr[j]) for j in ids])
        else:
            assert self.model.nq == self.n, (self.model.nq, self.n)
        self.site_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, spec.site)
        if self.site_id < 0:
            raise InvalidInputError(f"`model` has no site {spec.site!r} (`spec.site`)")
        self._pos_rows = [(i, r.axis) for i, r in enumerate(spec.task) if r.kind == "pos"]
        self._rot_rows = [(i, r.axis) for i, r in enumerate(spec.task) if r.kind == "rot"]
        self._rotvec_rows = [(i, r.axis) for i, r in enumerate(spec.task) if r.kind == "rotvec"]
        # joint axes in world frame are configuration dependent in general; for the winding
        # number of a planar rotation we use the joints that rotate about that world axis.
        self._is_hinge = np.array([t == "revolute" for t in spec.joint_types])
        self._local = _Workspace(self.model)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The moving joints of the model, in the order of ``q``."""
        if self.spec.joints:
            return self.spec.joints
        return tuple(
            mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_JOINT, j) or f"#{j}"
            for j in range(self.model.njnt)
        )

    @property
    def data(self) -> mujoco.MjData:
        """The calling thread's :class:`mujoco.MjData`."""
        return self._local.data

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        del state["_local"]  # a threading.local does not pickle; each thread makes its own
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._local = _Workspace(self.model)

    def _one(
        self,
        q: np.ndarray,
        x_out: np.ndarray,
        j_out: np.ndarray,
        work: tuple[mujoco.MjData, np.ndarray, np.ndarray],
    ) -> None:
        model = self.model
        data, jacp, jacr = work
        if self.qpos_adr is None:
            data.qpos[:] = q
        else:
            data.qpos[:] = model.qpos0
            data.qpos[self.qpos_adr] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        mujoco.mj_jacSite(model, data, jacp, jacr, self.site_id)
        if self.dof_adr is not None:
            jacp = jacp[:, self.dof_adr]
            jacr = jacr[:, self.dof_adr]
        pos = data.site_xpos[self.site_id]
        for row, axis in self._pos_rows:
            x_out[row] = pos[axis]
            j_out[row] = jacp[axis]
        if self._rotvec_rows:  # a pose: x = (position, quaternion w x y z), J's angular rows
            quat = np.empty(4)  # (per call: the robot is shared by threads)
            mujoco.mju_mat2Quat(quat, data.site_xmat[self.site_id])
            x_out[3:7] = quat
            for row, axis in self._rotvec_rows:
                j_out[row] = jacr[axis]
        if self._rot_rows:
            mat = data.site_xmat[self.site_id].reshape(3, 3)
            for row, axis in self._rot_rows:
                assert axis == 2, "only rotations about the world z axis are used"
                angle = np.arctan2(mat[1, 0], mat[0, 0])
                jr = jacr[axis]
                # winding number from the hinges that turn the site about z (J_rot,z = 1)
                turns = float(np.dot(np.where(self._is_hinge, np.round(jr), 0.0), q))
                x_out[row] = angle + 2.0 * np.pi * np.round((turns - angle) / (2.0 * np.pi))
                j_out[row] = jr

    def _fk_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        flat = q.reshape(-1, self.n)
        xs = np.empty((flat.shape[0], self.goal_dim))
        js = np.empty((flat.shape[0], self.m, self.n))
        ws = self._local  # this thread's MjData and buffers, looked up once per call
        work = (ws.data, ws.jacp, ws.jacr)
        for k in range(flat.shape[0]):
            self._one(flat[k], xs[k], js[k], work)
        lead = q.shape[:-1]
        return xs.reshape(*lead, self.goal_dim), js.reshape(*lead, self.m, self.n)
