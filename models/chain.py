"""Compiled serial-chain kinematics of any arm read from a compiled :class:`mujoco.MjModel`.

A chain is the path of bodies from the world to an end-effector site. :func:`chain_params`
reads, once, what MuJoCo's ``mj_kinematics`` composes on that path: each body's fixed
``body_pos``/``body_quat``, each moving joint's anchor ``jnt_pos``, axis ``jnt_axis`` and
reference ``qpos0``, and the site's ``site_pos``/``site_quat``. Every fixed transform between two
moving joints is folded into one rotation and offset, and each joint's frame is turned so that
its axis is the frame's z axis, so a joint costs one rotation about z (a hinge) or one
translation along z (a slide):

    T_k = T_{k-1} · P_k · Z_k(q_k - qpos0_k),    the site  T = T_n · S,

with ``P_k`` the fixed transform before joint k and ``Z_k`` a turn about (or a shift along) z.
The world-frame Jacobian's column k is ``(z_k × (p - o_k), z_k)`` for a hinge and ``(z_k, 0)``
for a slide, ``z_k`` and ``o_k`` the axis and origin of joint k's frame (MuJoCo's ``xaxis`` and
``xanchor``). Joints of the model that are not moving (off the chain, or not among ``joints``)
stay at ``qpos0``, where they displace nothing.

Parameters are one flat float64 vector (:data:`LAYOUT`): ``n``, then per joint
``(P_k rotation 3x3 row-major, P_k offset 3, kind, qpos0)``, then ``S`` (rotation, offset).
The compiled ``fkj(par, q, x, J)`` has the package's one kinematics signature
(:data:`jacobian_ik.models.jit.FKJ_SIG`): ``x`` has 3 entries (the site's position) or 7
(position and the unit quaternion w, x, y, z of :func:`mujoco.mju_mat2Quat`, same branch rule,
so the same bits up to rounding), ``J`` 3 or 6 rows. :func:`fk_jacobian_numpy` is its numpy
twin: the same arithmetic in the same order, batch-first (tested equal to ``mj_kinematics`` +
``mj_comPos`` + ``mj_jacSite`` within 1e-12 and to the kernel).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from .errors import InvalidInputError
from .jit import nb
from .robot import Robot
from .robot_spec import RobotSpec

__all__ = [
    "HINGE",
    "LAYOUT",
    "SLIDE",
    "ChainRobot",
    "chain_params",
    "fk_jacobian_numpy",
    "kernel",
    "mat2quat",
]

#: Joint kinds in the parameters.
HINGE, SLIDE = 0.0, 1.0

#: Entries per joint: rotation (9), offset (3), kind, qpos0.
PER_JOINT = 14

#: Where things are in the parameter vector.
LAYOUT = {"header": 1, "per_joint": PER_JOINT, "site": 12}


def _quat_mat(quat: np.ndarray) -> np.ndarray:
    """MuJoCo's rotation matrix of a quaternion (w, x, y, z), normalised as MuJoCo does."""
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=float))
    return mat.reshape(3, 3)


def _align(axis: np.ndarray) -> np.ndarray:
    """A rotation A with A e_z = axis (unit): a turn about e_z x axis (A = I for axis = e_z)."""
    z = np.array([0.0, 0.0, 1.0])
    c = float(np.dot(z, axis))
    v = np.cross(z, axis)
    s = float(np.linalg.norm(v))
    if s < 1e-15:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    k = v / s
    kx = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + s * kx + (1.0 - c) * (kx @ kx)


def _site_frame(model: mujoco.MjModel, site: int) -> tuple[np.ndarray, np.ndarray]:
    """The site's offset and quaternion in its body's frame as ``mj_kinematics`` applies them:
    MuJoCo's compiler marks a site whose frame is within its tolerance of the body's (or of the
    body's inertial frame) as the same frame (``site_sameframe``), and then uses that frame
    instead of the site's own ``pos``/``quat`` (a quaternion 1e-7 from the identity is the
    identity)."""
    same = int(model.site_sameframe[site])
    body = int(model.site_bodyid[site])
    pos = np.asarray(model.site_pos[site], dtype=float)
    quat = np.asarray(model.site_quat[site], dtype=float)
    kinds = mujoco.mjtSameFrame
    identity = np.array([1.0, 0.0, 0.0, 0.0])
    if same == int(kinds.mjSAMEFRAME_BODY):
        return np.zeros(3), identity
    if same == int(kinds.mjSAMEFRAME_BODYROT):
        return pos, identity
    if same == int(kinds.mjSAMEFRAME_INERTIA):
        return np.asarray(model.body_ipos[body], dtype=float), model.body_iquat[body]
    if same == int(kinds.mjSAMEFRAME_INERTIAROT):
        return pos, model.body_iquat[body]
    return pos, quat


def chain_params(model: mujoco.MjModel, joints: list[int], site: int) -> np.ndarray:
    """The flat parameters of the chain from the world to ``site`` moving ``joints``.

    Args:
        model: The compiled model.
        joints: Ids of the moving hinge or slide joints, in chain order (from the world out),
            each on the path from the world to the site's body.
        site: The end-effector site's id.

    Returns:
        The parameter vector of :data:`LAYOUT` (float64).
    """
    bodies = []
    body = int(model.site_bodyid[site])
    while body > 0:
        bodies.append(body)
        body = int(model.body_parentid[body])
    moving = {int(j): k for k, j in enumerate(joints)}
    rot, off = np.eye(3), np.zeros(3)  # the fixed transform since the last moving joint
    rows: list[np.ndarray] = []
    for b in reversed(bodies):
        off = off + rot @ model.body_pos[b]
        rot = rot @ _quat_mat(model.body_quat[b])
        start, count = int(model.body_jntadr[b]), int(model.body_jntnum[b])
        for j in range(start, start + count) if start >= 0 else ():
            if j not in moving:
                continue  # held at qpos0: no displacement
            axis = np.asarray(model.jnt_axis[j], dtype=float)
            axis = axis / np.linalg.norm(axis)
            A = _align(axis)
            hinge = int(model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE)
            anchor = np.asarray(model.jnt_pos[j], dtype=float) if hinge else np.zeros(3)
            pre_off = off + rot @ anchor
            pre_rot = rot @ A
            ref = float(model.qpos0[int(model.jnt_qposadr[j])])
            rows.append(
                np.concatenate([pre_rot.ravel(), pre_off, [HINGE if hinge else SLIDE, ref]])
            )
            rot, off = A.T, -(A.T @ anchor)
    site_pos, site_quat = _site_frame(model, site)
    site_off = off + rot @ site_pos
    site_rot = rot @ _quat_mat(site_quat)
    assert len(rows) == len(joints), "every moving joint lies on the site's chain"
    return np.concatenate([[float(len(joints))], *rows, site_rot.ravel(), site_off])


def mat2quat(mat: np.ndarray) -> np.ndarray:
    """Unit quaternions (w, x, y, z) ``(..., 4)`` of rotation matrices ``(..., 3, 3)`` by
    :func:`mujoco.mju_mat2Quat`'s rule (the largest of w, x, y, z taken from the diagonal): the
    same operations as the compiled :func:`_quat_from`, over a batch."""
    r = np.asarray(mat, dtype=float).reshape(-1, 9).T
    t = r[0] + r[4] + r[8]
    cases = [
        t > 0.0,
        (r[0] > r[4]) & (r[0] > r[8]),
        r[4] > r[8],
    ]
    quat = np.empty((4, r.shape[1]))
    with np.errstate(divide="ignore", invalid="ignore"):  # (the branches not taken)
        big = [
            0.5 * np.sqrt(1.0 + r[0] + r[4] + r[8]),
            0.5 * np.sqrt(1.0 + r[0] - r[4] - r[8]),
            0.5 * np.sqrt(1.0 - r[0] + r[4] - r[8]),
            0.5 * np.sqrt(1.0 - r[0] - r[4] + r[8]),
        ]
        w = [
            (big[0], 0.25 * (r[7] - r[5]) / big[0], 0.25 * (r[2] - r[6]) / big[0],
             0.25 * (r[3] - r[1]) / big[0]),
            (0.25 * (r[7] - r[5]) / big[1], big[1], 0.25 * (r[1] + r[3]) / big[1],
             0.25 * (r[2] + r[6]) / big[1]),
            (0.25 * (r[2] - r[6]) / big[2], 0.25 * (r[1] + r[3]) / big[2], big[2],
             0.25 * (r[5] + r[7]) / big[2]),
            (0.25 * (r[3] - r[1]) / big[3], 0.25 * (r[2] + r[6]) / big[3],
             0.25 * (r[5] + r[7]) / big[3], big[3]),
        ]  # fmt: skip
    for i in range(4):
        quat[i] = np.select(cases, [w[0][i], w[1][i], w[2][i]], w[3][i])
    norm = np.sqrt(quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3])
    return (quat / norm).T.reshape(*np.shape(mat)[:-2], 4)


def _quat_from(r: Any, quat: Any) -> None:
    """``quat`` (w, x, y, z) of the row-major rotation ``r`` (9): mju_mat2Quat's branches."""
    if r[0] + r[4] + r[8] > 0.0:
        quat[0] = 0.5 * np.sqrt(1.0 + r[0] + r[4] + r[8])
        quat[1] = 0.25 * (r[7] - r[5]) / quat[0]
        quat[2] = 0.25 * (r[2] - r[6]) / quat[0]
        quat[3] = 0.25 * (r[3] - r[1]) / quat[0]
    elif r[0] > r[4] and r[0] > r[8]:
        quat[1] = 0.5 * np.sqrt(1.0 + r[0] - r[4] - r[8])
        quat[0] = 0.25 * (r[7] - r[5]) / quat[1]
        quat[2] = 0.25 * (r[1] + r[3]) / quat[1]
        quat[3] = 0.25 * (r[2] + r[6]) / quat[1]
    elif r[4] > r[8]:
        quat[2] = 0.5 * np.sqrt(1.0 - r[0] + r[4] - r[8])
        quat[0] = 0.25 * (r[2] - r[6]) / quat[2]
        quat[1] = 0.25 * (r[1] + r[3]) / quat[2]
        quat[3] = 0.25 * (r[5] + r[7]) / quat[2]
    else:
        quat[3] = 0.5 * np.sqrt(1.0 - r[0] - r[4] + r[8])
        quat[0] = 0.25 * (r[3] - r[1]) / quat[3]
        quat[1] = 0.25 * (r[2] + r[6]) / quat[3]
        quat[2] = 0.25 * (r[5] + r[7]) / quat[3]
    s = np.sqrt(quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3])
    for i in range(4):
        quat[i] = quat[i] / s


def fk_jacobian_numpy(par: np.ndarray, q: np.ndarray, pose: bool) -> tuple[np.ndarray, np.ndarray]:
    """k(q) ``(..., 3 | 7)`` and J(q) ``(..., 3 | 6, n)`` of the chain ``par`` (the numpy twin
    of the compiled ``fkj``: the same products in the same order, over a batch)."""
    n = int(par[0])
    flat = q.reshape(-1, n)
    k = flat.shape[0]
    R = np.broadcast_to(np.eye(3), (k, 3, 3)).copy()
    p = np.zeros((k, 3))
    axes, origins = np.empty((k, n, 3)), np.empty((k, n, 3))
    for j in range(n):
        row = par[1 + PER_JOINT * j : 1 + PER_JOINT * (j + 1)]
        pre_rot, pre_off = row[:9].reshape(3, 3), row[9:12]
        p = p + R @ pre_off
        R = R @ pre_rot
        axes[:, j], origins[:, j] = R[:, :, 2], p
        t = flat[:, j] - row[13]
        if row[12] == HINGE:
            c, s = np.cos(t), np.sin(t)
            c0, c1 = R[:, :, 0].copy(), R[:, :, 1].copy()
            R[:, :, 0] = c[:, None] * c0 + s[:, None] * c1
            R[:, :, 1] = c[:, None] * c1 - s[:, None] * c0
        else:
            p = p + t[:, None] * R[:, :, 2]
    site = par[1 + PER_JOINT * n :]
    p = p + R @ site[9:12]
    R = R @ site[:9].reshape(3, 3)
    hinge = par[1 + 12 : 1 + PER_JOINT * n : PER_JOINT] == HINGE
    lin = np.where(hinge[None, :, None], np.cross(axes, p[:, None, :] - origins), axes)
    J = np.swapaxes(lin, 1, 2)
    if pose:
        ang = np.where(hinge[None, :, None], axes, 0.0)
        J = np.concatenate([J, np.swapaxes(ang, 1, 2)], axis=1)
        x = np.concatenate([p, mat2quat(R)], axis=-1)
    else:
        x = p
    lead = q.shape[:-1]
    return x.reshape(*lead, x.shape[-1]), J.reshape(*lead, J.shape[1], n)


if nb is not None:
    from .jit import FKJ_SIG, lazy_njit

    _quat_compiled = nb.njit(cache=True, inline="always")(_quat_from)

    @nb.njit(cache=True, inline="always")
    def _pre(R, p, par, b):
        """The frame ``(R, p)`` (R row-major, a 9-tuple) times the fixed transform at
        ``par[b:b + 12]`` (rotation, offset)."""
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = R
        o0, o1, o2 = par[b + 9], par[b + 10], par[b + 11]
        p = (
            p[0] + r0 * o0 + r1 * o1 + r2 * o2,
            p[1] + r3 * o0 + r4 * o1 + r5 * o2,
            p[2] + r6 * o0 + r7 * o1 + r8 * o2,
        )
        a0, a1, a2, a3, a4, a5 = par[b], par[b + 1], par[b + 2], par[b + 3], par[b + 4], par[b + 5]
        a6, a7, a8 = par[b + 6], par[b + 7], par[b + 8]
        R = (
            r0 * a0 + r1 * a3 + r2 * a6,
            r0 * a1 + r1 * a4 + r2 * a7,
            r0 * a2 + r1 * a5 + r2 * a8,
            r3 * a0 + r4 * a3 + r5 * a6,
            r3 * a1 + r4 * a4 + r5 * a7,
            r3 * a2 + r4 * a5 + r5 * a8,
            r6 * a0 + r7 * a3 + r8 * a6,
            r6 * a1 + r7 * a4 + r8 * a7,
            r6 * a2 + r7 * a5 + r8 * a8,
        )
        return R, p

    @nb.njit(cache=True, inline="always")
    def _move(R, p, hinge, t, c, s):
        """The frame after joint motion ``t`` about (hinge: cos c, sin s) or along its z."""
        r0, r1, r2, r3, r4, r5, r6, r7, r8 = R
        if hinge:
            R = (
                c * r0 + s * r1, c * r1 - s * r0, r2,
                c * r3 + s * r4, c * r4 - s * r3, r5,
                c * r6 + s * r7, c * r7 - s * r6, r8,
            )  # fmt: skip
            return R, p
        return R, (p[0] + t * r2, p[1] + t * r5, p[2] + t * r8)

    @nb.njit(cache=True, inline="always")
    def _column(J, j, hinge, z, o, ps, pose):
        """Column j of J: ``(z x (p - o), z)`` for a hinge, ``(z, 0)`` for a slide."""
        if hinge:
            d0, d1, d2 = ps[0] - o[0], ps[1] - o[1], ps[2] - o[2]
            J[0, j] = z[1] * d2 - z[2] * d1
            J[1, j] = z[2] * d0 - z[0] * d2
            J[2, j] = z[0] * d1 - z[1] * d0
        else:
            J[0, j], J[1, j], J[2, j] = z
        if pose:
            w = 1.0 if hinge else 0.0
            J[3, j], J[4, j], J[5, j] = w * z[0], w * z[1], w * z[2]

    @lazy_njit(FKJ_SIG, cache=True)
    def fkj(par, q, x, J):
        """k(q) into ``x`` (3: position; 7: position and quaternion) and J(q) into ``J``
        (3 or 6 rows) for the chain ``par`` (:func:`chain_params`). One pass over the joints
        keeps each joint's axis and origin (in J's columns for a pose; the origins in one small
        array for a position task), and the columns are formed once the site is known."""
        n = q.shape[0]
        pose = x.shape[0] == 7
        origins = J if pose else np.empty((3, n))
        axes_row = 3 if pose else 0
        R = (1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0)
        p = (0.0, 0.0, 0.0)
        for j in range(n):
            b = 1 + 14 * j
            R, p = _pre(R, p, par, b)
            J[axes_row, j], J[axes_row + 1, j], J[axes_row + 2, j] = R[2], R[5], R[8]
            origins[0, j], origins[1, j], origins[2, j] = p
            t = q[j] - par[b + 13]
            hinge = par[b + 12] == 0.0
            c, s = (np.cos(t), np.sin(t)) if hinge else (1.0, 0.0)
            R, p = _move(R, p, hinge, t, c, s)
        Rs, ps = _pre(R, p, par, 1 + 14 * n)
        x[0], x[1], x[2] = ps
        for j in range(n):
            hinge = par[1 + 14 * j + 12] == 0.0
            z = (J[axes_row, j], J[axes_row + 1, j], J[axes_row + 2, j])
            o = (origins[0, j], origins[1, j], origins[2, j])
            _column(J, j, hinge, z, o, ps, pose)
        if pose:
            _quat_compiled(Rs, x[3:7])


def kernel(robot: Any) -> tuple[Any, np.ndarray]:
    """``(fkj, params)`` of a chain robot (:attr:`RobotSpec.compiled` names this module)."""
    return fkj, robot.chain_params


class ChainRobot(Robot):
    """A serial arm from a model file, its kinematics the compiled chain (:func:`chain_params`)
    of its model: the default backend of :func:`jacobian_ik.models.load` for a file
    (``backend="chain"``; ``backend="mujoco"`` evaluates the same model with MuJoCo instead,
    the cross-check). The solver's and the envs' compiled kernels run its ``fkj``; batched
    ``fk``/``jacobian`` calls go through the compiled rows where numba is on, else through
    :func:`fk_jacobian_numpy`.

    Attributes:
        model: The compiled :class:`mujoco.MjModel` the chain was read from (rendering, checks).
        chain_params: The flat chain parameters (:data:`LAYOUT`).
    """

    backend = "chain"

    def __init__(self, spec: RobotSpec) -> None:
        super().__init__(spec)
        model = spec.model
        if model is None:
            model = mujoco.MjModel.from_xml_path(str(spec.xml_path()))
        self.model = model
        names = spec.joints or tuple(
            mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in range(model.njnt)
        )
        ids = [int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)) for j in names]
        site = int(mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, spec.site))
        if site < 0 or min(ids, default=-1) < 0:
            raise InvalidInputError(f"`site`/`joints`: not in the model of {spec.name!r}")
        self.chain_params = chain_params(model, ids, site)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The moving joints of the model, in the order of ``q``."""
        return self.spec.joints

    def _fk_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        from .jit import AVAILABLE, address, fkj_rows

        if not AVAILABLE:
            return fk_jacobian_numpy(self.chain_params, q, self.pose)
        flat = np.require(q.reshape(-1, self.n), np.float64, ["C", "W"])  # (the signature's)
        x, J = fkj_rows(address(fkj), self.chain_params, flat, self.goal_dim, self.m)
        lead = q.shape[:-1]
        return x.reshape(*lead, self.goal_dim), J.reshape(*lead, self.m, self.n)
