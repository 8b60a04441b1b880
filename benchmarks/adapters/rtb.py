"""roboticstoolbox-python: ``ETS.ik_LM`` (C++, Chan damping), on a DH model of the paper's PUMA
(:func:`puma_variants`) and on an ``ETS`` read from any arm's compiled MuJoCo model
(:func:`ets`, :func:`chain_solver`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import peer_chain as pc

from jacobian_ik.models import Robot

from . import PUMA_DH, SolveOne, Variant


def puma_variants(robot: Robot, tol: float) -> list[Variant]:
    """roboticstoolbox-python: the C++ ``ETS.ik_LM`` (Chan damping) on the DH chain."""
    import roboticstoolbox as rtb
    from spatialmath import SE3

    links = [
        rtb.RevoluteDH(d=PUMA_DH.d[i], a=PUMA_DH.a[i], alpha=PUMA_DH.alpha[i], qlim=[lo, hi])
        for i, (lo, hi) in enumerate(zip(robot.lower, robot.upper))
    ]
    # .ets() folds the tool into the ETS; ETS.ik_LM then applies it once (DHRobot.ik_LM with a
    # tool applies it twice in rtb 1.5.0)
    ets = rtb.DHRobot(links, tool=SE3.Tz(PUMA_DH.tool_d6), name="puma5").ets()
    mask = np.array([1.0, 1.0, 1.0, 0.0, 0.0, 0.0])  # position only
    rtb_tol = 0.5 * tol**2  # rtb stops on E = 0.5 e^T W e <= rtb_tol, i.e. |e| <= tol

    def fk(q: np.ndarray) -> np.ndarray:
        return np.asarray(ets.eval(q))[:3, 3]

    def make(ilimit: int, slimit: int, joint_limits: bool) -> SolveOne:
        def one(q: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, int | None]:
            tep = np.eye(4)
            tep[:3, 3] = g
            sol = ets.ik_LM(
                tep,
                q0=q,
                ilimit=ilimit,
                slimit=slimit,
                tol=rtb_tol,
                mask=mask,
                joint_limits=joint_limits,
            )
            return sol.q, int(sol.iterations)

        return one

    return [
        Variant(
            "rtb ik_LM 1 search",
            make(500, 1, True),
            fk,
            "ilimit=500 slimit=1 from q0; rejects (does not clip) a solution past a limit",
        ),
        Variant(
            "rtb ik_LM 1 search, no lim",
            make(500, 1, False),
            fk,
            "ilimit=500 slimit=1 joint_limits=False: limits ignored",
        ),
        Variant(
            "rtb ik_LM default restarts",
            make(30, 100, True),
            fk,
            "ilimit=30 slimit=100 (defaults): restarts from random q",
        ),
    ]


def _joint(joint: pc.ChainJoint) -> list[Any]:
    """ETs for one joint's motion by q (qpos0 and an off-axis direction as constants)."""
    from roboticstoolbox import ET

    qlim = [joint.lower, joint.upper] if joint.limited else list(pc.UNLIMITED_QLIM)
    axis = joint.axis
    hits = np.flatnonzero(np.isclose(np.abs(axis), 1.0, rtol=0, atol=1e-15))
    offset = pc.transform() if joint.qpos0 == 0 else pc.motion(joint.kind, axis, -joint.qpos0)
    if hits.size == 1:
        i = int(hits[0])
        make = (ET.Rx, ET.Ry, ET.Rz)[i] if joint.kind == "hinge" else (ET.tx, ET.ty, ET.tz)[i]
        return [ET.SE3(offset), make(qlim=qlim, flip=bool(axis[i] < 0))]
    r = pc.transform(rot=pc.align_z(axis))
    make = ET.Rz if joint.kind == "hinge" else ET.tz
    return [ET.SE3(offset @ r), make(qlim=qlim), ET.SE3(r.T)]


def ets(chain: pc.SerialChain) -> Any:
    """The chain as a roboticstoolbox ``ETS`` whose ``eval(q)`` is the site's world pose."""
    import roboticstoolbox as rtb
    from roboticstoolbox import ET

    ets: list[Any] = []
    for joint in chain.joints:
        ets += [ET.SE3(joint.before), *_joint(joint)]
    ets.append(ET.SE3(chain.after))
    make: Any = rtb.ETS  # (mypy sees the module roboticstoolbox.robot.ETS here)
    return make(ets)


def chain_solver(arm: Any, kind: str, tol: float) -> tuple[Callable[..., Any], Callable[..., Any]]:
    """rtb's ``ik_LM`` with its defaults on ``arm`` (a ``real_arms.Arm``): ``(one(tasks, i),
    fk)``, ``fk(q)`` the model's 4x4 pose (for the model check)."""
    model = ets(arm.chain)
    mask = np.array([1.0, 1, 1, 1, 1, 1]) if kind == "pose" else np.array([1.0, 1, 1, 0, 0, 0])
    rtb_tol = 0.5 * tol**2  # rtb stops on E = 0.5 e^T W e <= rtb_tol: |e| <= tol

    def one(tasks: Any, i: int) -> tuple[np.ndarray, bool, int]:
        tep = np.eye(4)
        tep[:3, :3], tep[:3, 3] = tasks.rot[i], tasks.pos[i]
        sol = model.ik_LM(tep, q0=arm.nominal.copy(), tol=rtb_tol, mask=mask)
        return sol.q, bool(sol.success), int(sol.iterations)

    return one, model.eval
