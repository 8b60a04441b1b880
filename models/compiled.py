"""Compiled (numba) forward kinematics and Jacobians of the four robots (eqs 18-20).

The same formulas as the numpy ``models/*/kinematics.py`` (which stay the reference; the tests
compare both), as scalar code for the compiled solver (:mod:`jacobian_ik.solvers.fast`) and the
compiled environment step (:mod:`jacobian_ik.envs.fast`). ``fkj(kind, params, q, x, J)`` writes
``k(q)`` into ``x (m,)`` and ``J(q)`` into ``J (m, n)``; :func:`kernel_spec` gives a robot's
``(kind, params)``.
"""

from __future__ import annotations

import os

import numpy as np

from .robot import Robot

__all__ = ["AVAILABLE", "PLANAR", "PLANAR_ANGLE", "PUMA", "SCARA_XY", "SCARA_XZ", "kernel_spec"]

try:  # numba is a regular dependency, but the numpy paths must keep working without it
    import numba as nb

    #: True when the compiled paths can be used (set JACOBIAN_IK_DISABLE_NUMBA=1 to turn them off).
    AVAILABLE = os.environ.get("JACOBIAN_IK_DISABLE_NUMBA", "") == ""
except ImportError:  # pragma: no cover - exercised only where numba is missing
    nb = None  # type: ignore[assignment]
    AVAILABLE = False

PLANAR, PLANAR_ANGLE, SCARA_XZ, SCARA_XY, PUMA = 0, 1, 2, 3, 4


def kernel_spec(robot: Robot) -> tuple[int, np.ndarray] | None:
    """``(kind, params)`` of the compiled kinematics for ``robot``, or None if there is none."""
    cached = robot.__dict__.get("_kernel_spec", False)
    if cached is not False:
        return cached
    spec = _kernel_spec(robot)
    robot.__dict__["_kernel_spec"] = spec
    return spec


def _kernel_spec(robot: Robot) -> tuple[int, np.ndarray] | None:
    if robot.backend != "analytic":
        return None
    p = robot.spec.params
    if robot.name in ("planar3", "planar4"):
        lengths = np.array([p[f"l{i + 1}"] for i in range(robot.n)], dtype=float)
        return (PLANAR_ANGLE if robot.m == 3 else PLANAR), lengths
    if robot.name == "scara":
        kind = SCARA_XZ if getattr(robot, "task", "xzphi") == "xzphi" else SCARA_XY
        return kind, np.array([p["d1"], p["a1"], p["a2"]], dtype=float)
    if robot.name == "puma":
        return PUMA, np.array([p["a2"], p["d2"], p["d4"], p["d6"]], dtype=float)
    return None


if nb is not None:

    @nb.njit(cache=True, fastmath=False)
    def fkj(kind, par, q, x, J):
        """k(q) into x (m,) and J(q) into J (m, n), eqs 18-20 (as models/*/kinematics.py)."""
        n = q.shape[0]
        if kind == PLANAR or kind == PLANAR_ANGLE:
            phi = 0.0
            px = 0.0
            py = 0.0
            for j in range(n):
                phi += q[j]
                J[0, j] = par[j] * np.cos(phi)  # temporarily l_j cos(phi_j)
                J[1, j] = par[j] * np.sin(phi)
            tc = 0.0
            ts = 0.0
            for j in range(n - 1, -1, -1):
                tc += J[0, j]
                ts += J[1, j]
                J[0, j] = -ts
                J[1, j] = tc
            px, py = J[1, 0], -J[0, 0]
            x[0] = px
            x[1] = py
            if kind == PLANAR_ANGLE:
                x[2] = phi
                for j in range(n):
                    J[2, j] = 1.0
        elif kind == SCARA_XZ or kind == SCARA_XY:
            d1, a1, a2 = par[0], par[1], par[2]
            s1, c1 = np.sin(q[0]), np.cos(q[0])
            s12, c12 = np.sin(q[0] + q[1]), np.cos(q[0] + q[1])
            x[0] = a1 * c1 + a2 * c12
            x[2] = q[0] + q[1] + q[3]
            J[0, 0] = -a1 * s1 - a2 * s12
            J[0, 1] = -a2 * s12
            J[0, 2] = 0.0
            J[0, 3] = 0.0
            J[2, 0] = 1.0
            J[2, 1] = 1.0
            J[2, 2] = 0.0
            J[2, 3] = 1.0
            if kind == SCARA_XZ:
                x[1] = d1 + q[2]
                J[1, 0] = 0.0
                J[1, 1] = 0.0
                J[1, 2] = 1.0
                J[1, 3] = 0.0
            else:
                x[1] = a1 * s1 + a2 * s12
                J[1, 0] = a1 * c1 + a2 * c12
                J[1, 1] = a2 * c12
                J[1, 2] = 0.0
                J[1, 3] = 0.0
        else:  # PUMA
            a2, d2, d4, d6 = par[0], par[1], par[2], par[3]
            s1, c1 = np.sin(q[0]), np.cos(q[0])
            s2, c2 = np.sin(q[1]), np.cos(q[1])
            s23, c23 = np.sin(q[1] + q[2]), np.cos(q[1] + q[2])
            s4, c4 = np.sin(q[3]), np.cos(q[3])
            s5, c5 = np.sin(q[4]), np.cos(q[4])
            a = a2 * c2 + d4 * s23 + d6 * (c4 * s5 * c23 + c5 * s23)
            p = d2 + d6 * s4 * s5
            xx = c1 * a - s1 * p
            yy = s1 * a + c1 * p
            zz = -a2 * s2 + d4 * c23 + d6 * (c5 * c23 - c4 * s5 * s23)
            x[0], x[1], x[2] = xx, yy, zz
            da1, da2 = zz, zz + a2 * s2
            da3, da4 = -d6 * s4 * s5 * c23, d6 * (c4 * c5 * c23 - s5 * s23)
            dp3, dp4 = d6 * c4 * s5, d6 * s4 * c5
            J[0, 0] = -yy
            J[0, 1] = c1 * da1
            J[0, 2] = c1 * da2
            J[0, 3] = c1 * da3 - s1 * dp3
            J[0, 4] = c1 * da4 - s1 * dp4
            J[1, 0] = xx
            J[1, 1] = s1 * da1
            J[1, 2] = s1 * da2
            J[1, 3] = s1 * da3 + c1 * dp3
            J[1, 4] = s1 * da4 + c1 * dp4
            J[2, 0] = 0.0
            J[2, 1] = -a
            J[2, 2] = -(a - a2 * c2)
            J[2, 3] = d6 * s4 * s5 * s23
            J[2, 4] = -d6 * (s5 * c23 + c4 * c5 * s23)

    @nb.njit(cache=True)
    def fk_rows(kind, par, q, m):
        """k(q) ``(N, m)`` for configurations ``q (N, n)`` (each row through :func:`fkj`)."""
        k, n = q.shape
        out = np.empty((k, m))
        jac = np.empty((m, n))
        for i in range(k):
            fkj(kind, par, q[i], out[i], jac)
        return out
