"""Compiled (numba) step of the reach environments: joint update, kinematics and observation.

One call does what :meth:`jacobian_ik.envs.ReachCore.step` does in numpy (clip the action to
[-1, 1], ``q += step_size * a``, clip the limited joints, ``x = k(q)``, the flat observation of
:class:`jacobian_ik.envs.ObsLayout` and the wrapped task distance), so a single env step (the
core at N = 1) costs one compiled call instead of ~40 numpy calls on arrays of 3-5 numbers.
The numpy code stays the reference (``engine="numpy"``); the tests compare both step by step.

It applies to compiled kinematics (the analytic robots and a file arm's chain), position and
pose tasks (a pose's error, the rotation vector, is the solver kernel's arithmetic), with flat
observations; the MuJoCo backend and ``goal_conditioned=True`` run the numpy path.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...models.jit import AVAILABLE, kernel_spec, nb

__all__ = ["AVAILABLE", "StepKernel"]

if nb is not None:
    from numba import types

    from ...models.jit import FKJ_ADDRESS, address, as_fkj, fk_rows, lazy_njit
    from ...solvers.kernel_methods import rotation_residual

    def _ro(dtype: types.Type) -> types.Array:  # read-only accepts writable arrays too
        return types.Array(dtype, 1, "C", readonly=True)

    _F, _B, _I = types.float64, types.boolean, types.int64
    #: Numba type of :attr:`StepKernel.consts` (explicit signatures keep the cache valid; flat,
    #: as a parallel loop cannot take a nested tuple).
    _CONSTS = types.Tuple(
        (*FKJ_ADDRESS, _F[::1], _ro(_F), _ro(_F), _ro(_B), _ro(_B), _ro(_I), _ro(_I), _I)
    )

    @nb.njit(cache=True)
    def _step_one(consts, q, a, step, goal, obs, x, jac, e):
        """Update q in place, write the observation row, return the distance (-1: bad action).

        ``consts`` is :attr:`StepKernel.consts`; ``x`` and ``goal`` have ``goal_dim`` entries,
        ``jac`` and ``e`` the task's m rows.
        """
        fk_c, fk_jit, par, lower, upper, limited, angular, rev, lim, _ = consts
        n = q.shape[0]
        for j in range(n):
            if not np.isfinite(a[j]):
                return -1.0
        for j in range(n):
            v = q[j] + step * min(max(a[j], -1.0), 1.0)
            if limited[j]:
                v = min(max(v, lower[j]), upper[j])
            q[j] = v
        as_fkj((fk_c, fk_jit))(par, q, x, jac)
        return _observe(q, x, goal, angular, rev, lim, obs, e)

    @nb.njit(cache=True)
    def _observe(q, x, goal, angular, rev, lim, obs, e):
        """The flat observation (:class:`ObsLayout`: joints, x, goal, error) into ``obs``;
        returns ``|e|``. A pose (``x`` and ``goal`` of 7 entries, ``e`` of 6) is observed as it
        is, its error the position difference and the rotation vector
        (:func:`jacobian_ik.models.robot.rotation_error`'s arithmetic); a position task's angular
        rows are wrapped into [-pi, pi)."""
        g, m = goal.shape[0], e.shape[0]
        nr = rev.shape[0]
        k = 0
        for i in range(nr):
            obs[k] = np.cos(q[rev[i]])
            k += 1
        for i in range(nr):
            obs[k] = np.sin(q[rev[i]])
            k += 1
        for i in range(lim.shape[0]):
            obs[k] = q[lim[i]]
            k += 1
        if g != m:  # a pose: position and quaternion
            for i in range(g):
                obs[k + i] = x[i]
                obs[k + g + i] = goal[i]
            for i in range(3):
                e[i] = goal[i] - x[i]
            rotation_residual(goal, x, e)
        else:
            two_pi = 2.0 * np.pi
            for i in range(m):
                v = x[i]
                if angular[i]:
                    v = ((v + np.pi) % two_pi) - np.pi
                obs[k + i] = v
                obs[k + m + i] = goal[i]
                d = goal[i] - x[i]
                if angular[i]:
                    d = ((d + np.pi) % two_pi) - np.pi
                e[i] = d
        s = 0.0
        for i in range(m):
            obs[k + 2 * g + i] = e[i]
            s += e[i] * e[i]
        return np.sqrt(s)

    @lazy_njit((_CONSTS, _F[::1], _F[:], _F, _F[:], _I), cache=True)
    def _step_single(consts, q, a, step, goal, size):
        g, n, m = goal.shape[0], q.shape[0], consts[-1]
        obs = np.empty(size)
        x = np.empty(g)
        jac = np.empty((m, n))
        e = np.empty(m)
        dist = _step_one(consts, q, a, step, goal, obs, x, jac, e)
        return obs.astype(np.float32), x, dist

    @lazy_njit((_CONSTS, _F[:, ::1], _F[:, :], _B[:], _F, _F[:, :], _I), cache=True, parallel=True)
    def _step_batch(consts, q, a, moving, step, goal, size):
        k, n = q.shape
        g, m = goal.shape[1], consts[-1]
        obs = np.empty((k, size), dtype=np.float32)
        xs = np.empty((k, g))
        dist = np.empty(k)
        for i in range(k):  # validate every row first: nothing moves on a bad action
            for j in range(n):
                if not np.isfinite(a[i, j]):
                    return obs, xs, dist, i
        for i in nb.prange(k):
            row = np.empty(size)
            jac = np.empty((m, n))
            e = np.empty(m)
            act = a[i] if moving[i] else np.zeros(n)
            dist[i] = _step_one(consts, q[i], act, step, goal[i], row, xs[i], jac, e)
            for j in range(size):
                obs[i, j] = row[j]
        return obs, xs, dist, -1


class StepKernel:
    """The compiled step for one env's robot and layout (None-like when it does not apply).

    Args:
        robot: The env's robot.
        layout: The env's :class:`jacobian_ik.envs.ObsLayout`.
    """

    def __init__(self, robot: Any, layout: Any) -> None:
        self._args = (robot, layout)
        spec = kernel_spec(robot) if AVAILABLE else None
        self.ok = spec is not None
        if spec is None:
            return
        self.fkj, self.par = spec
        #: The kernels' constant arguments: kinematics (the two addresses of the robot's
        #: compiled ``fkj``, see :mod:`jacobian_ik.models.jit`, and its parameters),
        #: limits, angular rows, observation slots.
        self.consts = (
            *address(self.fkj),
            self.par,
            np.ascontiguousarray(robot.lower),
            np.ascontiguousarray(robot.upper),
            np.ascontiguousarray(robot.limited),
            np.ascontiguousarray(robot.angular_task),
            np.ascontiguousarray(layout.rev, dtype=np.int64),
            np.ascontiguousarray(layout.lim, dtype=np.int64),
            int(robot.m),
        )
        self.size = int(layout.size)
        #: Entries of k(q) and of a goal (m, or 7 for a pose).
        self.goal_dim = int(robot.goal_dim)

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        """Pickled as its arguments: the machine addresses in :attr:`consts` belong to this
        process, and the compiled ``fkj`` is rebuilt where it is unpickled."""
        return StepKernel, self._args

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Compiled ``k(q)`` for ``q (..., n)`` (the reset path's kinematics)."""
        q = np.asarray(q, dtype=float)
        flat = np.ascontiguousarray(q.reshape(-1, q.shape[-1]))
        x = fk_rows(address(self.fkj), self.par, flat, self.goal_dim)
        return x.reshape(*q.shape[:-1], self.goal_dim)

    def single(
        self, q: np.ndarray, a: np.ndarray, step: float, goal: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, float]:
        """One task (the core at N = 1, serial: no thread pool for one row): updates ``q (n,)``
        in place; returns obs float32 ``(size,)``, x and the distance (-1: a non-finite action,
        q untouched)."""
        return _step_single(self.consts, q, a, step, goal, self.size)

    def batch(
        self, q: np.ndarray, a: np.ndarray, moving: np.ndarray, step: float, goal: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """``k`` envs (rows with ``moving`` False keep q); returns obs, x, dist, bad row or -1."""
        return _step_batch(self.consts, q, a, moving, step, goal, self.size)
