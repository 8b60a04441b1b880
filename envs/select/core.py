"""The selector's arithmetic, batch-first: ``N`` IK tasks stepped in lockstep (:class:`SelectCore`).

The single env (:class:`jacobian_ik.envs.MethodSelectEnv`) runs it with one task, the evaluator
(``jacobian-ik evaluate-selector``) with all held-out tasks at once, so both run exactly the same
numbers.

Step rule (the same :func:`jacobian_ik.solvers.step_coefficient` as ``solve()``): the chosen
method's direction ``d = J^T B e`` (joints at a limit locked, as in ``solve()``) is scaled by
``xi = min(h / |u|, xi*)`` with ``u = M B e`` the predicted task motion and ``xi* = <e, u> / |u|^2``
the minimiser of the linearised error. So every method moves the end effector (to first order)
by the same length ``h`` per iteration, never past the linearised goal, and not at all when its
direction points uphill (``<e, u> <= 0``: ``xi* = 0``). Bounding the *task* motion instead of
``|dq|`` makes the comparison about the direction alone: with a joint-space bound the transpose
and mLM move the end effector by very different lengths (their ``|u| / |d|`` differ by up to the
ratio of the singular values), and on the planar arms, whose Jacobian scale changes by an order of
magnitude across the workspace, a fixed joint step is either far too short or overshoots.
``step_space="joint"`` and ``step=None`` (the full step of ``solve()``) are kept as options.

Engines: the numpy code here is the reference; :mod:`.kernel` runs the same arithmetic
compiled (the transpose and mLM; compiled kinematics, position and pose tasks) and the tests
require both to agree bit for bit. Every product is summed in index order for that reason
(:func:`jacobian_ik.solvers.direction.gram`, ``dot``); the logarithms are numpy's in both.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ...models import MAX_ABS, InvalidInputError, Robot
from ...solvers import adaptive_damping, get_method, limited_direction, step_coefficient
from ...solvers.complexity import iteration_ops
from ...solvers.direction import dot, gram
from ...solvers.step import check_step
from ..common.checks import check_choice, check_int
from ..common.engine import ENGINES, use_kernel
from ..common.rewards import log_progress
from ..common.sampling import task_error
from .kernel import SelectKernel, supported
from .layout import OBSERVATIONS, select_layout

__all__ = ["LIMIT_ATOL", "TREND_WEIGHT", "SelectCore"]

#: A limited joint within this of a limit counts as at the limit.
LIMIT_ATOL = 1e-9

#: Weight of the newest progress in the agnostic observation's ``trend`` (a running mean).
TREND_WEIGHT = 0.25

#: The error-scaled damping of the levenberg/lm candidates, ``lambda = 0.5 |e|^2``: part of the
#: ``MethodSelect-*`` dynamics (v1, v2), so it stays at the value v1 was defined with when the
#: solver's default (``rules.DAMPING_SCALE``) changed to 0.1.
V1_DAMPING_SCALE = 0.5


class SelectCore:
    """Batched state and arithmetic of the selector: ``N`` IK tasks stepped in lockstep.

    Args:
        robot: Kinematics.
        methods: The action set (method names of :data:`jacobian_ik.solvers.METHODS`).
        step: Bound ``h`` of the step rule, or None for the full step of ``solve()``.
        step_space: ``"task"`` (bound ``|xi u|``) or ``"joint"`` (bound ``|xi d|``).
        tolerance: Success threshold on ``|e|``.
        alpha: alpha of approx1/approx2 in the action set.
        engine: ``"auto"``, ``"numpy"`` or ``"numba"``
            (:data:`jacobian_ik.envs.common.engine.ENGINES`).
        observation: ``"robot"`` (:class:`SelectLayout`, the default) or ``"agnostic"``
            (:class:`AgnosticLayout`, the same size on every arm).
        horizon: The iteration budget ``T`` of the agnostic ``iteration`` entry ``t / T``
            (default: the robot's ``max_episode_steps``; settable as :attr:`horizon`).

    State (arrays over the ``N`` tasks): ``q``, ``goal``, ``x``, ``e``, ``dist``, ``M`` and each
    method's direction ``d (N, k, n)``, predicted motion ``u (N, k, m)`` and coefficient
    ``xi (N, k)``; each task's iteration count ``t`` and, for the agnostic observation,
    the running mean ``trend`` of its progress.
    """

    def __init__(
        self,
        robot: Robot,
        methods: Sequence[str],
        step: float | None,
        step_space: str,
        tolerance: float,
        alpha: str | float = "a1",
        engine: str = "auto",
        observation: str = "robot",
        horizon: int | None = None,
    ) -> None:
        check_choice("observation", observation, OBSERVATIONS)
        self.observation = observation
        self.robot = robot
        self.methods = tuple(methods)
        self.meths = [get_method(name) for name in self.methods]
        check_step(step, step_space)
        check_choice("engine", engine, ENGINES)
        self.engine = engine
        self.h, self.step_space = step, step_space
        self.tolerance = tolerance
        self.alpha = alpha
        self.k = len(self.methods)
        self.layout = select_layout(robot, self.k, observation)
        self.agnostic = observation == "agnostic"
        #: The iteration budget ``T`` of the agnostic ``iteration`` entry.
        default = robot.spec.select.max_episode_steps if robot.spec.select is not None else 300
        self.horizon = default if horizon is None else check_int("horizon", horizon, 1)
        self._low = self.layout.space.low.astype(np.float64)
        self._high = self.layout.space.high.astype(np.float64)
        self.ops = np.array([iteration_ops(name, robot.n, robot.m) for name in self.methods])
        #: Reference cost of one iteration (the cheapest method in the set).
        self.ops_ref = float(self.ops.min())
        missing = supported(robot, self.methods) if engine != "numpy" else []
        refusal = f'`engine`="numba" cannot run: {"; ".join(missing)}'
        #: The compiled arithmetic, or None (the numpy reference runs).
        self.kernel = (
            SelectKernel(robot, self.methods, step, step_space, self.layout, LIMIT_ATOL)
            if use_kernel(engine, missing, refusal)
            else None
        )
        self.set_tasks(robot.home[None], robot.fk(robot.home[None]))

    def like(self) -> SelectCore:
        """A new core with this one's robot, action set, step rule, tolerance, alpha and engine
        (its own tasks and buffers: the batch rollouts, the search and the vector env)."""
        return SelectCore(
            self.robot, self.methods, self.h, self.step_space, self.tolerance, self.alpha,
            self.engine, self.observation, self.horizon,
        )  # fmt: skip

    def fk(self, q: np.ndarray) -> np.ndarray:
        """``k(q)``: the kernel's compiled kinematics where it runs, else the robot's."""
        return self.robot.fk(q) if self.kernel is None else self.kernel.fk(q)

    def set_tasks(self, q0: np.ndarray, goal: np.ndarray) -> None:
        """Start ``N`` tasks: ``q0 (N, n)`` and ``goal (N, goal_dim)`` (a pose: position and
        unit quaternion)."""
        robot = self.robot
        self.q = np.array(q0, dtype=float).reshape(-1, robot.n)
        self.goal = np.array(goal, dtype=float).reshape(-1, robot.goal_dim)
        n_tasks = self.q.shape[0]
        self.x = np.zeros((n_tasks, robot.goal_dim))
        self.e = np.zeros((n_tasks, robot.m))
        self.dist = np.zeros(n_tasks)
        self.M = np.zeros((n_tasks, robot.m, robot.m))
        self.d = np.zeros((n_tasks, self.k, robot.n))
        self.u = np.zeros((n_tasks, self.k, robot.m))
        self.xi = np.zeros((n_tasks, self.k))
        #: The observation blocks that need no logarithm (float64, before clipping).
        self.blocks = np.zeros((n_tasks, self.layout.size))
        self.last_action = np.full(n_tasks, -1)
        self.last_progress = np.zeros(n_tasks)
        self.t = np.zeros(n_tasks, dtype=np.int64)
        self.trend = np.zeros(n_tasks)
        self._evaluate()

    def reset_rows(self, rows: np.ndarray, q0: np.ndarray, goal: np.ndarray) -> None:
        """Start new tasks in ``rows`` (``q0 (r, n)``, ``goal (r, goal_dim)``); the others keep
        theirs."""
        rows = np.asarray(rows, dtype=np.int64)
        self.q[rows], self.goal[rows] = q0, goal
        self.last_action[rows] = -1
        self.last_progress[rows] = 0.0
        self.t[rows] = 0
        self.trend[rows] = 0.0
        self._evaluate(rows)

    def _state(self) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...]]:
        return (self.q, self.goal, self.x, self.e, self.dist, self.M), (
            self.d,
            self.u,
            self.xi,
            self.blocks,
        )

    def _evaluate(self, rows: np.ndarray | None = None) -> None:
        """Kinematics at ``q`` and every method's candidate step (of ``rows``; all if None)."""
        if self.kernel is not None:
            todo = np.arange(self.q.shape[0]) if rows is None else rows
            self.kernel.evaluate(todo, *self._state())
            return
        robot, n_tasks = self.robot, self.q.shape[0]  # numpy: every row (the same numbers)
        x, jac = robot.fk_jacobian(self.q)
        self.x[:] = x
        self.e[:] = task_error(x, self.goal, robot)
        self.dist[:] = np.sqrt(dot(self.e, self.e))
        lam = adaptive_damping(self.dist, V1_DAMPING_SCALE)  # levenberg/lm candidates
        self.M[:] = gram(jac)
        for i, meth in enumerate(self.meths):
            mm, ok, d, u, _ = limited_direction(
                meth, robot, self.q, jac, self.e, self.alpha, lam, atol=LIMIT_ATOL, M=self.M
            )
            scale = meth.scale(mm, self.alpha) if self.h is None else None
            xi = step_coefficient(self.e, d, u, scale, self.h, self.step_space)
            self.d[:, i], self.u[:, i] = d, u
            self.xi[:, i] = np.where(ok, xi, 0.0)
        self._numpy_blocks(np.arange(n_tasks))

    def _numpy_blocks(self, rows: np.ndarray) -> None:
        """The log-free observation blocks (the reference of the kernel's ``_blocks``)."""
        lay = self.layout
        obs = np.zeros((rows.size, lay.size))
        e, u, xi, q = self.e[rows], self.u[rows], self.xi[rows], self.q[rows]
        dist = np.maximum(self.dist[rows], 1e-300)
        eu = dot(e[:, None, :], u)
        unorm = np.sqrt(dot(u, u))
        good = unorm > 1e-300
        obs[:, lay.slices["cosine"]] = np.where(
            good, eu / np.maximum(unorm * dist[:, None], 1e-300), 0.0
        )
        rem = e[:, None, :] - xi[..., None] * u
        obs[:, lay.slices["remaining"]] = np.sqrt(dot(rem, rem)) / dist[:, None]
        obs[:, lay.slices["uphill"]] = eu <= 0.0
        if self.agnostic:
            self._agnostic_blocks(obs, q, xi, self.d[rows])
        else:
            self._robot_blocks(obs, q, e, dist, self.M[rows])
        self.blocks[rows] = obs

    def _robot_blocks(
        self, obs: np.ndarray, q: np.ndarray, e: np.ndarray, dist: np.ndarray, M: np.ndarray
    ) -> None:
        """:class:`SelectLayout`'s blocks of the arm's own shape (direction, M, joints)."""
        lay, robot = self.layout, self.robot
        obs[:, lay.slices["direction"]] = e / dist[:, None]
        trs = np.maximum(np.trace(M, axis1=-2, axis2=-1), 1e-300)[:, None]
        obs[:, lay.slices["diag"]] = np.diagonal(M, axis1=-2, axis2=-1) / trs
        obs[:, lay.slices["offdiag"]] = M[:, lay.iu[0], lay.iu[1]] / trs
        qr = q[:, lay.rev]
        obs[:, lay.slices["cos"]] = np.cos(qr)
        obs[:, lay.slices["sin"]] = np.sin(qr)
        lo, hi = robot.lower[lay.lim], robot.upper[lay.lim]
        obs[:, lay.slices["limited"]] = 2.0 * (q[:, lay.lim] - lo) / (hi - lo) - 1.0

    def _agnostic_blocks(
        self, obs: np.ndarray, q: np.ndarray, xi: np.ndarray, d: np.ndarray
    ) -> None:
        """:class:`AgnosticLayout`'s log-free blocks of its own (joint share, limits)."""
        lay, robot = self.layout, self.robot
        motion = np.abs(xi) * np.sqrt(dot(d, d))  # (r, k) |xi_k d_k|
        total = motion[:, 0].copy()
        for c in range(1, self.k):  # summed in index order, as the kernel
            total += motion[:, c]
        obs[:, lay.slices["joint_share"]] = np.where(
            total[:, None] > 1e-300, motion / np.maximum(total, 1e-300)[:, None], 0.0
        )
        if lay.lim.size == 0:
            obs[:, lay.slices["limit_margin"]] = 1.0
            return
        lo, hi = robot.lower[lay.lim], robot.upper[lay.lim]
        ql = q[:, lay.lim]
        below, above = ql - lo, hi - ql
        at = (below <= LIMIT_ATOL) | (above <= LIMIT_ATOL)
        obs[:, lay.slices["at_limit"]] = (at.sum(axis=-1) / lay.lim.size)[:, None]
        margin = 2.0 * np.minimum(below, above) / (hi - lo)
        obs[:, lay.slices["limit_margin"]] = margin.min(axis=-1)[:, None]

    def predicted_ascent(self) -> np.ndarray:
        """``(N, k)`` True where method k's direction points uphill: ``<e, u_k> <= 0``."""
        return dot(self.e[:, None, :], self.u) <= 0.0

    def observe(self) -> np.ndarray:
        """Observations ``(N, size)`` float32 (:class:`SelectLayout` or :class:`AgnosticLayout`)."""
        lay = self.layout
        obs = self.blocks.copy()  # its last_action block is zero
        log_error = np.log10(np.maximum(self.dist, 1e-300) / self.tolerance)
        obs[:, lay.slices["log_error"].start] = log_error
        if self.agnostic:
            obs[:, lay.slices["trend"].start] = self.trend
            obs[:, lay.slices["iteration"].start] = self.t / self.horizon
        else:
            tr = np.trace(self.M, axis1=-2, axis2=-1)
            obs[:, lay.slices["log_trace"].start] = np.log10(np.maximum(tr, 1e-8))
        started = np.flatnonzero(self.last_action >= 0)
        obs[started, lay.slices["last_action"].start + self.last_action[started]] = 1.0
        obs[:, lay.slices["last_progress"].start] = self.last_progress
        no_progress = (self.last_action >= 0) & (self.last_progress <= 0.0)
        obs[:, lay.slices["no_progress"].start] = no_progress
        # every block clipped to its bounds (log_error [-2, 6], log_trace [-8, 8], ...)
        np.minimum(np.maximum(obs, self._low, out=obs), self._high, out=obs)
        return obs.astype(np.float32)

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Apply method ``actions[i]`` to task ``i`` (only where ``active``); returns step facts.

        Returns:
            ``progress`` (``log(|e_prev| / |e|)`` with both clamped at ``tolerance / 10``),
            ``ascended`` (the distance grew), ``predicted_ascent`` (``<e, u> <= 0`` for the
            chosen method before the step) and ``ops`` (:func:`iteration_ops`).
        """
        n_tasks = self.q.shape[0]
        a = np.asarray(actions).reshape(-1)
        if a.shape != (n_tasks,) or a.dtype.kind not in "iu" or np.any((a < 0) | (a >= self.k)):
            raise InvalidInputError(
                f"`actions` must be {n_tasks} integers in [0, {self.k}), got {actions!r}"
            )
        a = a.astype(np.int64)
        on = np.ones(n_tasks, dtype=bool) if active is None else np.asarray(active, dtype=bool)
        if on.shape != (n_tasks,):
            raise InvalidInputError(f"`active` must have shape ({n_tasks},), got {on.shape}")
        prev = self.dist.copy()
        if self.kernel is not None:
            uphill = self.kernel.step(a, np.ascontiguousarray(on), *self._state())
        else:
            rows = np.arange(n_tasks)
            uphill = self.predicted_ascent()[rows, a]
            dq = np.where(on[:, None], self.xi[rows, a, None] * self.d[rows, a], 0.0)
            q_new = self.robot.clip(self.q + dq)
            # a near-singular method's joint motion beyond MAX_ABS is not taken (as in solve())
            wild = ~np.all(np.abs(q_new) <= MAX_ABS, axis=-1)
            self.q[:] = np.where(wild[:, None], self.q, q_new)
            self._evaluate()
        progress = log_progress(prev, self.dist, self.tolerance)
        self.last_action = a.copy()
        self.last_progress = progress
        self.t += on
        if self.agnostic:
            w = TREND_WEIGHT
            self.trend = (1.0 - w) * self.trend + w * np.clip(progress, -1.0, 1.0)
        return {
            "progress": progress,
            "ascended": self.dist > prev,
            "predicted_ascent": uphill,
            "ops": self.ops[a],
        }
