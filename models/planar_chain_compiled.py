"""Compiled (numba) eq 18 for a planar chain of revolute joints, the scalar twin of
:func:`jacobian_ik.models.planar_chain.planar_fk_jacobian` (kept apart so that importing the
numpy models does not import numba). Every planar arm's spec names this module
(``planar_chain.COMPILED``)."""

from __future__ import annotations

from typing import Any

import numpy as np

from .jit import FKJ_SIG, lazy_njit, nb
from .planar_chain import chain_lengths
from .robot import Robot

__all__ = ["kernel", "planar_angle_fkj", "planar_fkj"]


@nb.njit(cache=True, fastmath=False)
def _chain(par, q, x, J):
    """Rows x, y of eq 18 into ``x[:2]``, ``J[:2]``; returns ``Theta = q_1 + ... + q_n``."""
    n = q.shape[0]
    phi = 0.0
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
    x[0] = J[1, 0]
    x[1] = -J[0, 0]
    return phi


@lazy_njit(FKJ_SIG, cache=True, fastmath=False)
def planar_fkj(par, q, x, J):
    """Task (x, y) of eq 18; ``par`` holds the link lengths l_1..l_n [m]."""
    _chain(par, q, x, J)


@lazy_njit(FKJ_SIG, cache=True, fastmath=False)
def planar_angle_fkj(par, q, x, J):
    """Task (x, y, Theta) of eq 18; ``par`` holds the link lengths l_1..l_n [m]."""
    x[2] = _chain(par, q, x, J)
    for j in range(q.shape[0]):
        J[2, j] = 1.0


def kernel(robot: Robot) -> tuple[Any, np.ndarray]:
    """``(fkj, link lengths l_1..l_n [m])`` of any planar chain: (x, y), or (x, y, Theta) when
    the robot has a third task row."""
    fkj = planar_angle_fkj if robot.m == 3 else planar_fkj
    return fkj, np.array(chain_lengths(robot.spec), dtype=float)
