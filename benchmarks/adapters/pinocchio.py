"""pinocchio: a damped least-squares CLIK loop (its ``examples/inverse-kinematics-3d.py``), on
its MJCF import of the paper's PUMA (:func:`puma_variants`) and on any arm (:func:`chain_solver`:
its MJCF import where that reproduces MuJoCo's FK, else :func:`chain_model`, the chain built
joint by joint)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import peer_chain as pc

from jacobian_ik.models import Robot

from . import SolveOne, Variant


def puma_variants(robot: Robot, tol: float, cap: int) -> list[Variant]:
    """pinocchio: a damped least-squares CLIK loop on its MJCF import of ``puma.xml``."""
    import pinocchio as pin

    model = pin.buildModelFromMJCF(str(robot.spec.xml_path()))
    data = model.createData()
    frame = model.getFrameId("end_effector")  # the MJCF site becomes an operational frame
    eye = np.eye(3)

    def fk(q: np.ndarray) -> np.ndarray:
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[frame].translation.copy()

    def make(dt: float, damp: float) -> SolveOne:
        def one(q: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, int | None]:
            q = np.array(q, dtype=float)
            for it in range(cap + 1):
                pin.framesForwardKinematics(model, data, q)
                err = data.oMf[frame].translation - g
                if it == cap or np.linalg.norm(err) <= tol:
                    break
                jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
                v = -jac.T @ np.linalg.solve(jac @ jac.T + damp * eye, err)
                q = pin.integrate(model, q, v * dt)
            return q, it

        return one

    return [
        Variant(
            "pinocchio CLIK DT=0.1",
            make(0.1, 1e-12),
            fk,
            f"DLS, DT=0.1 damp=1e-12 cap {cap} (pinocchio's example); limits ignored",
        ),
        Variant(
            "pinocchio CLIK DT=1",
            make(1.0, 1e-12),
            fk,
            f"DLS full step, damp=1e-12 cap {cap}; limits ignored",
        ),
    ]


def _joint_model(pin: Any, joint: pc.ChainJoint) -> Any:
    axis = joint.axis
    hits = np.flatnonzero(np.isclose(axis, 1.0, rtol=0, atol=1e-15))
    if hits.size == 1:
        names = ("RX", "RY", "RZ") if joint.kind == "hinge" else ("PX", "PY", "PZ")
        return getattr(pin, "JointModel" + names[int(hits[0])])()
    if joint.kind == "hinge":
        return pin.JointModelRevoluteUnaligned(*axis)
    return pin.JointModelPrismaticUnaligned(*axis)


def chain_model(chain: pc.SerialChain) -> tuple[Any, int]:
    """The chain as a pinocchio ``Model`` built joint by joint; returns it and the site's frame
    id. q is in chain order (one coordinate per joint)."""
    import pinocchio as pin

    model = pin.Model()
    parent = 0
    big = 1e10  # pinocchio bounds of an unlimited joint
    for joint in chain.joints:
        placement = joint.before
        if joint.qpos0 != 0:
            placement = placement @ pc.motion(joint.kind, joint.axis, -joint.qpos0)
        lo, hi = (joint.lower, joint.upper) if joint.limited else (-big, big)
        parent = model.addJoint(
            parent,
            _joint_model(pin, joint),
            pin.SE3(placement[:3, :3].copy(), placement[:3, 3].copy()),
            joint.name,
            np.array([big]),
            np.array([big]),
            np.array([lo]),
            np.array([hi]),
        )
    after = pin.SE3(chain.after[:3, :3].copy(), chain.after[:3, 3].copy())
    frame = model.addFrame(pin.Frame(chain.site, parent, after, pin.FrameType.OP_FRAME))
    return model, int(frame)


def mjcf_model(path: str | Path, chain: pc.SerialChain) -> tuple[Any, int, np.ndarray]:
    """pinocchio's MJCF import of ``path``: the model, the site's frame id and, for each chain
    joint, its index in pinocchio's q.

    Raises:
        ValueError: a chain joint missing or not of one coordinate in pinocchio's model.
    """
    import pinocchio as pin

    model = pin.buildModelFromMJCF(str(path))
    idx = []
    for joint in chain.joints:
        if not model.existJointName(joint.name):
            raise ValueError(f"pinocchio's MJCF import has no joint {joint.name!r}")
        jmodel = model.joints[model.getJointId(joint.name)]
        if jmodel.nq != 1:
            raise ValueError(f"pinocchio's joint {joint.name!r} has nq = {jmodel.nq}")
        idx.append(jmodel.idx_q)
    if model.nq != len(idx):
        raise ValueError(f"pinocchio's model has nq = {model.nq}, the chain {len(idx)} joints")
    return model, int(model.getFrameId(chain.site)), np.asarray(idx)


def build(
    arm: Any, model_error: Callable[[Callable[[np.ndarray], np.ndarray]], float], model_tol: float
) -> tuple[Any, int, np.ndarray, float, str]:
    """pinocchio's MJCF import if it reproduces MuJoCo's FK (``model_error(fk) <= model_tol``),
    else the chain built joint by joint: (model, frame id, q index of each chain joint, model
    error, which)."""
    import pinocchio as pin

    def error(model: Any, frame: int, idx: np.ndarray) -> float:
        data = model.createData()

        def fk(q: np.ndarray) -> np.ndarray:
            full = pin.neutral(model)
            full[idx] = q
            pin.framesForwardKinematics(model, data, full)
            return data.oMf[frame].homogeneous

        return model_error(fk)

    try:
        model, frame, idx = mjcf_model(arm.path, arm.chain)
        err = error(model, frame, idx)
        if err <= model_tol:
            return model, frame, idx, err, "pinocchio's MJCF import"
    except Exception:  # pinocchio's importer refusing a file: build the model instead
        pass
    model, frame = chain_model(arm.chain)
    idx = np.arange(arm.n)
    return model, frame, idx, error(model, frame, idx), "built from the compiled MjModel"


def chain_solver(
    arm: Any,
    kind: str,
    settings: tuple[float, int, float, float],
    model_error: Callable[[Callable[[np.ndarray], np.ndarray]], float],
    model_tol: float,
) -> tuple[Callable[..., Any], float, str]:
    """pinocchio's CLIK example loop (clipped into the limits) on ``arm``; ``settings`` =
    ``(tol, cap, dt, damp)``: ``(one, model error, which)``."""
    import pinocchio as pin

    tol, cap, dt, damp = settings
    model, frame, idx, err, which = build(arm, model_error, model_tol)
    data = model.createData()
    lo, hi = arm.chain.lower, arm.chain.upper
    rows = 6 if kind == "pose" else 3
    eye = np.eye(rows)

    def one(tasks: Any, i: int) -> tuple[np.ndarray, bool, int]:
        goal = pin.SE3(tasks.rot[i].copy(), tasks.pos[i].copy())
        q, full = arm.nominal.copy(), pin.neutral(model)
        for it in range(cap + 1):
            full[idx] = q
            pin.framesForwardKinematics(model, data, full)
            here = data.oMf[frame]
            ok = bool(np.all(np.abs(here.translation - goal.translation) <= tol))
            if kind == "pose":
                ok &= float(np.linalg.norm(pin.log3(goal.rotation.T @ here.rotation))) <= tol
            if ok or it == cap:
                return q, ok, it
            if kind == "pose":
                d_m = goal.actInv(here)
                e = pin.log6(d_m).vector
                jac = pin.computeFrameJacobian(model, data, full, frame)  # LOCAL
                jac = pin.Jlog6(d_m) @ jac
            else:
                e = here.translation - goal.translation
                jac = pin.computeFrameJacobian(model, data, full, frame, pin.LOCAL_WORLD_ALIGNED)
                jac = jac[:3]
            jac = jac[:, idx]
            v = -jac.T @ np.linalg.solve(jac @ jac.T + damp * eye, e)
            q = np.clip(q + dt * v, lo, hi)  # revolute/prismatic: integrate = q + v dt
        return q, False, cap

    return one, err, which
