"""mink: differential IK (``solve_ik``, a QP with ``ConfigurationLimit``) integrated to
convergence, on the paper's PUMA (:func:`puma_variants`) and on any arm's MuJoCo model
(:func:`chain_solver`)."""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np
import peer_chain as pc

from jacobian_ik.models import Robot

from . import Variant


def puma_variants(robot: Robot, tol: float, cap: int) -> list[Variant]:
    """mink: differential IK (QP with joint limits) integrated to convergence."""
    import mink
    import mujoco

    logging.getLogger("mink").setLevel(logging.ERROR)
    model = mujoco.MjModel.from_xml_path(str(robot.spec.xml_path()))
    cfg = mink.Configuration(model)
    site = model.site("end_effector").id
    task = mink.FrameTask("end_effector", "site", position_cost=1.0, orientation_cost=0.0)
    limits = [mink.ConfigurationLimit(model)]
    solver = "daqp"
    # mink's default damping 1e-12 lets daqp fail on ~1 % of these rank-3 (position-only) QPs
    damping = 1e-9

    def fk(q: np.ndarray) -> np.ndarray:
        cfg.update(q)
        return cfg.data.site_xpos[site].copy()

    def one(q: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, int | None]:
        cfg.update(q)
        task.set_target(mink.SE3.from_translation(g))  # orientation target unused (cost 0)
        for it in range(cap + 1):
            if it == cap or np.linalg.norm(cfg.data.site_xpos[site] - g) <= tol:
                break
            try:
                v = mink.solve_ik(cfg, [task], 1.0, solver, damping=damping, limits=limits)
            except mink.exceptions.NoSolutionFound:
                break
            cfg.integrate_inplace(v, 1.0)  # gain 1, dt 1: the full QP step
        return cfg.q.copy(), it

    return [
        Variant(
            "mink solve_ik",
            one,
            fk,
            f"FrameTask position only, {solver}, damping {damping:g}, ConfigurationLimit,"
            f" cap {cap}",
        )
    ]


def chain_solver(
    arm: Any, kind: str, settings: tuple[float, int, float]
) -> tuple[Callable[..., Any], Callable[[np.ndarray], np.ndarray]]:
    """mink's example loop on ``arm``; ``settings`` = ``(tol, cap, damping)``: ``(one(tasks, i),
    fk)``, ``fk(q)`` the model's 4x4 pose (for the model check)."""
    tol, cap, damping = settings
    import mink

    logging.getLogger("mink").setLevel(logging.ERROR)
    model = mujoco.MjModel.from_xml_path(str(arm.path))  # mink's own copy
    cfg = mink.Configuration(model)
    site = model.site(arm.site).id
    adr = np.array([j.qpos_adr for j in arm.chain.joints])
    cost = 1.0 if kind == "pose" else 0.0
    task = mink.FrameTask(
        arm.site, "site", position_cost=1.0, orientation_cost=cost, lm_damping=1.0
    )
    limits = [mink.ConfigurationLimit(model)]

    def pose(q: np.ndarray) -> np.ndarray:
        full = cfg.q.copy()
        full[adr] = q
        cfg.update(full)
        return pc.transform(cfg.data.site_xpos[site], cfg.data.site_xmat[site].reshape(3, 3))

    def done(tasks: Any, i: int) -> bool:
        p, r = cfg.data.site_xpos[site], cfg.data.site_xmat[site].reshape(1, 3, 3)
        ok = bool(np.all(np.abs(p - tasks.pos[i]) <= tol))
        return ok and (kind != "pose" or pc.rotation_angle(tasks.rot[i : i + 1], r)[0] <= tol)

    def one(tasks: Any, i: int) -> tuple[np.ndarray, bool, int]:
        pose(arm.nominal)
        t = pc.transform(tasks.pos[i], tasks.rot[i])
        task.set_target(mink.SE3.from_matrix(t))
        it = 0
        while not (ok := done(tasks, i)) and it < cap:
            try:
                v = mink.solve_ik(cfg, [task], 1.0, "daqp", damping=damping, limits=limits)
            except mink.exceptions.NoSolutionFound:
                break
            cfg.integrate_inplace(v, 1.0)
            it += 1
        return cfg.q[adr].copy(), ok, it

    return one, pose
