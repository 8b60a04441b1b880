"""Compiled kinematics of the SCARA, task (x, z, phi) of eq 19 or (x, y, phi) (see
:mod:`..compiled`)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..jit import FKJ_SIG, lazy_njit, nb
from ..robot import Robot

__all__ = ["fkj_xyphi", "fkj_xzphi", "kernel"]


@nb.njit(cache=True, fastmath=False)
def _arm(par, q, x, J):
    """The rows x and phi, shared by both tasks; ``par`` is (d1, a1, a2) [m].

    Returns ``(s1, c1, s12, c12)`` for the second row.
    """
    a1, a2 = par[1], par[2]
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
    return s1, c1, s12, c12


@lazy_njit(FKJ_SIG, cache=True, fastmath=False)
def fkj_xzphi(par, q, x, J):
    """Eq 19: ``x = a1 c1 + a2 c12``, ``z = d1 + q3``, ``phi = q1 + q2 + q4``."""
    _arm(par, q, x, J)
    x[1] = par[0] + q[2]
    J[1, 0] = 0.0
    J[1, 1] = 0.0
    J[1, 2] = 1.0
    J[1, 3] = 0.0


@lazy_njit(FKJ_SIG, cache=True, fastmath=False)
def fkj_xyphi(par, q, x, J):
    """Eq 23's coordinates: ``y = a1 s1 + a2 s12`` in place of z."""
    s1, c1, s12, c12 = _arm(par, q, x, J)
    a1, a2 = par[1], par[2]
    x[1] = a1 * s1 + a2 * s12
    J[1, 0] = a1 * c1 + a2 * c12
    J[1, 1] = a2 * c12
    J[1, 2] = 0.0
    J[1, 3] = 0.0


_FKJ = {"xzphi": fkj_xzphi, "xyphi": fkj_xyphi}


def kernel(robot: Robot) -> tuple[Any, np.ndarray]:
    """``(fkj of the robot's task, (d1, a1, a2) [m])`` from the robot's spec."""
    p = robot.spec.params
    return _FKJ[getattr(robot, "task", "xzphi")], np.array([p["d1"], p["a1"], p["a2"]])
