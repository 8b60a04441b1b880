"""Compiled (numba) arithmetic of the method selector: :class:`SelectCore`'s evaluate and step.

One call does, for ``N`` tasks, what :class:`jacobian_ik.envs.SelectCore` does in numpy: apply
the chosen method's step (``q += xi_a d_a``, limits clipped, a joint motion beyond ``MAX_ABS``
not taken), evaluate ``k(q)``, ``J``, ``e``, ``M = J J^T`` and every method's limited direction
``d``, predicted motion ``u`` and coefficient ``xi``, and write the observation blocks that need
no logarithm. The method arithmetic (B from M, the direction over the free joints with the fill
of the rows a lock leaves without joints, the active set's lock, the step coefficient) is the
solver kernel's, :mod:`jacobian_ik.solvers.kernel_methods`; the task error of a pose (position
and rotation vector) is :func:`jacobian_ik.solvers.kernel_methods.rotation_residual`. What is the
selector's own is the observation.

The numpy core stays the reference (``engine="numpy"``); the tests require both to agree bit for
bit over long rollouts. That is possible because the reference sums every product in index order
(:func:`jacobian_ik.solvers.direction.gram`, ``matvec``, ``dot``), exactly as the loops here
(a sum that starts at 0.0 or at its first term, or that skips a locked column's zero products,
gives the same bits but for the sign of a zero, which no comparison and no later step sees),
because the transpose's and mLM's B need no inverse, and because the logarithms (``log_error``,
``log_trace``, the progress) are taken by numpy for both engines (numba's ``log`` differs from
numpy's in the last bit).

Methods: the transpose and mLM (the paper's pair and the default action set), with any step rule
(task or joint bound, or the full step), on position and pose tasks. Other action sets, the
MuJoCo backend and robots without compiled kinematics run the numpy core.

The two drivers are compiled without numba's reference counting (``_nrt=False``, a flag of the
pinned numba): with it, every array value bound inside the task loop (row views, the constant
arrays of ``consts``, the helpers' arguments after inlining) cost a call into numba's runtime,
about 75 % of the time (measured: 1.38 us per PUMA task with it, 0.35 us without). Nothing here
allocates therefore; the work buffers are :class:`SelectKernel`'s, so one kernel must not step
from two threads at once.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...models import MAX_ABS, Robot
from ...models.jit import AVAILABLE, kernel_spec, nb
from ...solvers.kernel_methods import METHOD_CODES
from ...solvers.limits import blocking
from ...solvers.methods import SINGULAR_RTOL, TINY_TRACE
from ...solvers.rules import LOCK_PUSH_RTOL, TINY

__all__ = ["AVAILABLE", "GATED_METHODS", "SelectKernel"]

#: The methods the selector's kernel can offer as actions: the pair the paper gates between,
#: the transpose and mLM (passed by their code in
#: :data:`jacobian_ik.solvers.kernel_methods.METHOD_CODES`; not the solver kernel's seven
#: ``KERNEL_METHODS``).
GATED_METHODS = ("transpose", "mlm")

if nb is not None:
    from numba import types

    from ...models.jit import FKJ_ADDRESS, address, as_fkj, fk_rows, lazy_njit
    from ...solvers.kernel_methods import (
        direction,
        full_scale,
        gram,
        lock_columns,
        rotation_residual,
        step_xi,
        trace,
    )

    def _ro(dtype: types.Type) -> types.Array:
        return types.Array(dtype, 1, "C", readonly=True)

    _F, _B, _I = types.float64, types.boolean, types.int64
    #: Numba type of :attr:`SelectKernel.consts`: kinematics (0-2), limits (3-4), the joints a
    #: step clips (5) and the active set locks (6), angular rows (7), the joints the observation
    #: encodes (8-9), the method codes (10), the offdiagonal index pairs (11-12), the
    #: observation slots (13; -1 for a block the layout lacks) and the rules (14-20: h, joint,
    #: lock_atol, lock push rtol, the methods' SINGULAR_RTOL and TINY_TRACE, TINY); flat: a
    #: parallel loop cannot take a nested tuple.
    _CONSTS = types.Tuple(
        (
            *FKJ_ADDRESS,
            _F[::1],
            *(_ro(_F), _ro(_F), _ro(_B), _ro(_B), _ro(_B)),
            *(_ro(_I),) * 6,
            *(_F, _B, _F, _F, _F, _F, _F),
        )
    )
    _STATE = (_F[:, ::1], _F[:, ::1], _F[:, ::1], _F[:, ::1], _F[::1], _F[:, :, ::1])
    _CANDIDATES = (_F[:, :, ::1], _F[:, :, ::1], _F[:, ::1], _F[:, ::1])
    #: Numba type of :attr:`SelectKernel._work`: J, then the shared direction's M, F, A, B, T
    #: (m x m) and B e, the observation's remainder, the free columns.
    _WORK = types.Tuple((_F[:, ::1], *(_F[:, ::1],) * 5, _F[::1], _F[::1], _B[::1]))

    @nb.njit(cache=True, inline="always")
    def _dot(a, b):
        s = a[0] * b[0]
        for i in range(1, a.shape[0]):
            s += a[i] * b[i]
        return s

    @nb.njit(cache=True, inline="always")
    def _task_error(angular, goal, x, e):
        """e = the env's task error (:func:`jacobian_ik.envs.common.sampling.task_error`):
        ``goal - x`` with the angular rows wrapped into [-pi, pi), or for a pose (``x`` and
        ``goal`` of 7 entries, ``e`` of 6) the position difference and the rotation vector, with
        :func:`jacobian_ik.models.robot.rotation_error`'s arithmetic; returns ``|e|``."""
        m = e.shape[0]
        if goal.shape[0] != m:  # a pose: position and quaternion
            for i in range(3):
                e[i] = goal[i] - x[i]
            rotation_residual(goal, x, e)
        else:
            two_pi = 2.0 * np.pi
            for i in range(m):
                v = goal[i] - x[i]
                e[i] = ((v + np.pi) % two_pi) - np.pi if angular[i] else v
        return np.sqrt(_dot(e, e))

    @nb.njit(cache=True, inline="always")
    def _candidate(consts, code, q, J, e, d, u, work):
        """The method's limited direction ``d``, motion ``u`` (both 0 where B is undefined) and
        coefficient xi at q (0 where undefined): :func:`jacobian_ik.solvers.limited_direction`
        and :func:`jacobian_ik.solvers.step_coefficient` through the solver kernel's shared
        functions (:func:`direction` with its fill of the rows a lock leaves without joints,
        :func:`lock_columns`, :func:`step_xi`), as the solver kernel's ``_step_direction``."""
        lower, upper, blocking = consts[3], consts[4], consts[6]
        h, joint, lock_atol, push_rtol, rtol, tiny_trace, tiny = consts[14:21]
        _, Mw, F, A, B, T, be, _, cols = work
        buffers = (Mw, F, A, B, T, be, d, u)
        for j in range(cols.shape[0]):
            cols[j] = True
        ok = False
        for attempt in range(2):  # one call site of direction (each inlined copy compiles)
            locked = attempt == 1
            # lock only from a direction that was formed (where B is undefined, d is 0)
            if locked and not (
                ok and lock_columns(q, d, lower, upper, blocking, lock_atol, push_rtol, cols)
            ):
                break
            ok = direction(J, e, 0.0, (code, 0.0, False), cols, locked, buffers, (rtol, tiny_trace))
        if not ok:  # as the numpy methods: B = 0 where it is undefined, so d = u = 0
            for j in range(d.shape[0]):
                d[j] = 0.0
            for i in range(u.shape[0]):
                u[i] = 0.0
            return 0.0
        scale = full_scale(code, Mw, 0.0, False, tiny_trace)  # (the full step's; M as used)
        return step_xi(e, d, u, scale, h, joint, tiny)

    # Not inlined: both drivers call one compiled copy (each inlined copy of direction costs
    # seconds of compilation); without reference counting, as the drivers.
    @nb.njit(cache=True, _nrt=False)
    def _evaluate(consts, t, q, goal, x, e, dist, M, D, U, XI, obs, work):
        """Kinematics, candidates and observation blocks of task t (the numpy ``_evaluate``)."""
        fk_c, fk_jit, par = consts[:3]
        angular, codes = consts[7], consts[10]
        fkj = as_fkj((fk_c, fk_jit))
        J, rem, cols = work[0], work[7], work[8]
        qt, xt, et, Mt = q[t], x[t], e[t], M[t]
        fkj(par, qt, xt, J)
        dt = _task_error(angular, goal[t], xt, et)
        dist[t] = dt
        for j in range(cols.shape[0]):
            cols[j] = True
        gram(J, cols, Mt)
        Dt, Ut, XIt = D[t], U[t], XI[t]
        for c in range(codes.shape[0]):
            XIt[c] = _candidate(consts, codes[c], qt, J, et, Dt[c], Ut[c], work)
        _blocks(consts, qt, et, dt, Mt, Dt, Ut, XIt, obs[t], rem)

    @nb.njit(cache=True, inline="always")
    def _blocks(consts, q, e, dist, M, D, U, XI, obs, rem):
        """The observation blocks of one task without a logarithm, as float64 (see
        :class:`SelectLayout` and :class:`AgnosticLayout`: a block the layout lacks has slot
        -1); every argument is that task's row."""
        slots = consts[13]
        m, k = e.shape[0], U.shape[0]
        d0 = max(dist, 1e-300)
        s_dir, s_cos, s_rem, s_up, s_js = slots[0], slots[3], slots[4], slots[5], slots[9]
        if s_dir >= 0:
            _robot_blocks(consts, q, e, d0, M, obs)
        for c in range(k):
            uc = U[c]
            eu = _dot(e, uc)
            un = np.sqrt(_dot(uc, uc))
            obs[s_cos + c] = eu / max(un * d0, 1e-300) if un > 1e-300 else 0.0
            for i in range(m):
                rem[i] = e[i] - XI[c] * uc[i]
            obs[s_rem + c] = np.sqrt(_dot(rem, rem)) / d0
            obs[s_up + c] = 1.0 if eu <= 0.0 else 0.0
        if s_js >= 0:
            _agnostic_blocks(consts, q, D, XI, obs)

    @nb.njit(cache=True, inline="always")
    def _robot_blocks(consts, q, e, d0, M, obs):
        """:class:`SelectLayout`'s blocks of the arm's own shape (direction, M, joints)."""
        lower, upper = consts[3], consts[4]
        rev, lim, iu0, iu1, slots = consts[8], consts[9], consts[11], consts[12], consts[13]
        m = e.shape[0]
        s_dir, s_diag, s_off = slots[0], slots[1], slots[2]
        s_c, s_s, s_l = slots[6], slots[7], slots[8]
        for i in range(m):
            obs[s_dir + i] = e[i] / d0
        trs = max(trace(M), 1e-300)
        for i in range(m):
            obs[s_diag + i] = M[i, i] / trs
        for p in range(iu0.shape[0]):
            obs[s_off + p] = M[iu0[p], iu1[p]] / trs
        for p in range(rev.shape[0]):
            obs[s_c + p] = np.cos(q[rev[p]])
            obs[s_s + p] = np.sin(q[rev[p]])
        for p in range(lim.shape[0]):
            j = lim[p]
            obs[s_l + p] = 2.0 * (q[j] - lower[j]) / (upper[j] - lower[j]) - 1.0

    @nb.njit(cache=True, inline="always")
    def _agnostic_blocks(consts, q, D, XI, obs):
        """:class:`AgnosticLayout`'s log-free blocks of its own: each method's share of the
        joint motion, the fraction of limited joints at a limit and the smallest margin."""
        lower, upper, lim, slots, atol = consts[3], consts[4], consts[9], consts[13], consts[16]
        s_js, s_at, s_lm = slots[9], slots[10], slots[11]
        k = D.shape[0]
        total = 0.0
        for c in range(k):
            motion = abs(XI[c]) * np.sqrt(_dot(D[c], D[c]))
            obs[s_js + c] = motion
            total = motion if c == 0 else total + motion
        for c in range(k):
            obs[s_js + c] = obs[s_js + c] / max(total, 1e-300) if total > 1e-300 else 0.0
        n_l = lim.shape[0]
        if n_l == 0:
            obs[s_lm] = 1.0
            return
        count = 0
        margin = np.inf
        for p in range(n_l):
            j = lim[p]
            below, above = q[j] - lower[j], upper[j] - q[j]
            if below <= atol or above <= atol:
                count += 1
            margin = min(margin, 2.0 * min(below, above) / (upper[j] - lower[j]))
        obs[s_at] = count / n_l
        obs[s_lm] = margin

    @lazy_njit((_CONSTS, types.int64[::1], *_STATE, *_CANDIDATES, _WORK), cache=True, _nrt=False)
    def _evaluate_rows(consts, rows, q, goal, x, e, dist, M, D, U, XI, obs, work):
        for r in range(rows.shape[0]):
            _evaluate(consts, rows[r], q, goal, x, e, dist, M, D, U, XI, obs, work)

    @lazy_njit(
        (_CONSTS, types.int64[::1], _B[::1], *_STATE, *_CANDIDATES, _B[::1], _WORK, _F[::1]),
        cache=True,
        _nrt=False,
    )
    def _step(consts, actions, active, q, goal, x, e, dist, M, D, U, XI, obs, uphill, work, qn):
        """Apply ``actions`` where ``active``, then evaluate every task (numpy's ``step``)."""
        lower, upper, limited = consts[3], consts[4], consts[5]
        n = q.shape[1]
        for t in range(q.shape[0]):
            a = actions[t]
            qt, Dta = q[t], D[t, a]
            uphill[t] = _dot(e[t], U[t, a]) <= 0.0
            xi = XI[t, a] if active[t] else 0.0
            wild = False
            for j in range(n):
                v = qt[j] + (xi * Dta[j] if active[t] else 0.0)
                if limited[j]:
                    v = min(max(v, lower[j]), upper[j])
                qn[j] = v
                wild = wild or not abs(v) <= MAX_ABS
            if not wild:
                for j in range(n):
                    qt[j] = qn[j]
            _evaluate(consts, t, q, goal, x, e, dist, M, D, U, XI, obs, work)


def supported(robot: Robot, methods: tuple[str, ...]) -> list[str]:
    """What keeps the kernel from running this selector (empty if nothing)."""
    found = []
    if not AVAILABLE:
        found.append("numba is not installed")
    elif kernel_spec(robot) is None:
        found.append(f"backend {robot.backend!r} (no compiled kinematics)")
    unknown = [name for name in methods if name not in GATED_METHODS]
    if unknown:
        found.append(f"methods {unknown} (the kernel runs {', '.join(GATED_METHODS)})")
    return found


class SelectKernel:
    """The compiled arithmetic for one selector's robot, action set, step rule and layout.

    Args:
        robot: Kinematics with compiled ``fkj`` (:func:`supported` is empty).
        methods: The action set (a subset of :data:`GATED_METHODS`).
        step: Bound ``h`` or None (full step).
        step_space: ``"task"`` or ``"joint"``.
        layout: The selector's :class:`jacobian_ik.envs.SelectLayout`.
        lock_atol: The active set's distance to a limit.
    """

    def __init__(
        self,
        robot: Robot,
        methods: tuple[str, ...],
        step: float | None,
        step_space: str,
        layout: Any,
        lock_atol: float,
    ) -> None:
        self._args = (robot, methods, step, step_space, layout, lock_atol)
        spec = kernel_spec(robot)
        assert spec is not None and not supported(robot, methods)
        fkj, par = spec
        self.m = m = int(robot.m)
        #: Entries of k(q) and of a goal (m, or 7 for a pose: position and quaternion).
        self.goal_dim = int(robot.goal_dim)
        n = int(robot.n)
        #: Work buffers of one task's evaluation (J; the shared direction's M, F, A, B, T and
        #: B e; the remainder; the free columns) and of a step (the new q): allocated once, so
        #: that the kernels run without NRT.
        self._work = (
            np.empty((m, n)),
            *(np.empty((m, m)) for _ in range(5)),
            np.empty(m),
            np.empty(m),
            np.ones(n, dtype=bool),
        )
        self._buffers = (self._work, np.empty(n))
        slots = [
            layout.slices[name].start if name in layout.slices else -1
            for name in (
                *("direction", "diag", "offdiag", "cosine", "remaining", "uphill"),
                *("cos", "sin", "limited", "joint_share", "at_limit", "limit_margin"),
            )
        ]

        def ints(values: Any) -> np.ndarray:
            return np.ascontiguousarray(values, dtype=np.int64)

        #: The kernels' constant arguments (see ``_CONSTS``): a step clips every limited joint
        #: (``robot.clip``), the active set locks the blocking ones
        #: (:func:`jacobian_ik.solvers.limits.blocking`, as ``limited_direction``).
        self.consts = (
            *address(fkj),
            par,
            *(np.ascontiguousarray(a) for a in (robot.lower, robot.upper)),
            np.ascontiguousarray(robot.limited),
            np.ascontiguousarray(blocking(robot)),
            np.ascontiguousarray(robot.angular_task),
            ints(layout.rev),
            ints(layout.lim),
            ints([METHOD_CODES.index(name) for name in methods]),
            ints(layout.iu[0]),
            ints(layout.iu[1]),
            ints(slots),
            -1.0 if step is None else float(step),
            step_space == "joint",
            float(lock_atol),
            float(LOCK_PUSH_RTOL),
            float(SINGULAR_RTOL),
            float(TINY_TRACE),
            float(TINY),
        )

    def __reduce__(self) -> tuple[Any, tuple[Any, ...]]:
        """Pickled as its arguments: the machine addresses in :attr:`consts` belong to this
        process (fresh work buffers where it is unpickled)."""
        return SelectKernel, self._args

    def fk(self, q: np.ndarray) -> np.ndarray:
        """Compiled ``k(q)`` for ``q (..., n)`` (the resets' goal sampling; equal to the numpy
        kinematics bit for bit, as the tests check)."""
        q = np.asarray(q, dtype=float)
        flat = np.ascontiguousarray(q.reshape(-1, q.shape[-1]))
        x = fk_rows(self.consts[:2], self.consts[2], flat, self.goal_dim)
        return x.reshape(*q.shape[:-1], self.goal_dim)

    def evaluate(self, rows: np.ndarray, state: tuple, candidates: tuple) -> None:
        """Evaluate tasks ``rows`` in place (``state`` = q, goal, x, e, dist, M;
        ``candidates`` = d, u, xi, blocks)."""
        rows = np.ascontiguousarray(rows, np.int64)
        _evaluate_rows(self.consts, rows, *state, *candidates, self._work)

    def step(
        self, actions: np.ndarray, active: np.ndarray, state: tuple, candidates: tuple
    ) -> np.ndarray:
        """Step and evaluate every task in place; returns ``predicted_ascent`` of the actions."""
        uphill = np.empty(actions.shape[0], dtype=bool)
        _step(self.consts, actions, active, *state, *candidates, uphill, *self._buffers)
        return uphill
