"""Compiled kinematics of the PUMA, positional task (x, y, z) of eq 20 (see :mod:`..compiled`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..jit import FKJ_SIG, lazy_njit
from ..robot import Robot

__all__ = ["fkj", "kernel"]


@lazy_njit(FKJ_SIG, cache=True, fastmath=False)
def fkj(par, q, x, J):
    """Eq 20 and its Jacobian (as :class:`Puma`); ``par`` is (a2, d2, d4, d6) [m]."""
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


def kernel(robot: Robot) -> tuple[Any, np.ndarray]:
    """``(fkj, (a2, d2, d4, d6) [m])`` from the robot's spec."""
    p = robot.spec.params
    return fkj, np.array([p["a2"], p["d2"], p["d4"], p["d6"]])
