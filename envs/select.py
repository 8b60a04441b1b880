"""The method-selector environment: at every IK iteration, choose which Jacobian method to apply.

The paper's conclusion (section 3) is that modified Levenberg-Marquardt (mLM, eq 8) is usually
far better than the Jacobian transpose (eq 7) but occasionally loses convergence, and it advises
one transpose step whenever that happens. :class:`MethodSelectEnv` turns the choice into an
episodic decision problem that an agent (``jacobian-ik train``) or a hand-written gate
(:mod:`jacobian_ik.envs.gates`) can solve.

The arithmetic lives in :class:`SelectCore`, which is batch-first: the single env runs it with
one task, the evaluator (``jacobian-ik evaluate-selector``) with all held-out tasks at once, so
both run exactly the same numbers.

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
"""

from __future__ import annotations

from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..models import BACKENDS, InvalidInputError, Robot, load
from ..solvers import (
    ALPHAS,
    METHODS,
    adaptive_damping,
    get_method,
    limited_direction,
    step_coefficient,
)
from ..solvers.paper.complexity import counted_ops, formula17
from ..solvers.step import check_step
from .core import (
    TrailRendering,
    check_choice,
    check_distance,
    check_positive,
    robot_defaults,
    sample_goal,
    task_error,
)
from .reach import TRAIL_LENGTH, check_task_options

__all__ = [
    "COSTS",
    "DEFAULT_METHODS",
    "SELECT_DEFAULTS",
    "MethodSelectEnv",
    "SelectCore",
    "SelectDefaults",
    "SelectLayout",
    "iteration_ops",
]

#: The default action set: action 0 is the transpose, action 1 mLM.
DEFAULT_METHODS: tuple[str, ...] = ("transpose", "mlm")

#: Per-step cost models of the reward.
COSTS = ("iterations", "flops")

#: A limited joint within this of a limit counts as at the limit.
LIMIT_ATOL = 1e-9


@dataclass(frozen=True)
class SelectDefaults:
    """Per-robot defaults of the selector env (task sampling is that of the reach env).

    Attributes:
        step: Bound ``h`` on the predicted task motion ``|xi u|`` per iteration [task units].
        tolerance: Success when ``|e| <= tolerance`` [task units].
        max_episode_steps: Iteration budget (TimeLimit truncation).
    """

    step: float
    tolerance: float
    max_episode_steps: int


#: Defaults by robot: goals 0.5-4 m away for the planar arms (reach 6 and 9 m) get h = 0.2 m;
#: the SCARA (goals 0.1-1 away) and the PUMA (0.05-0.5 m) get h = 0.05; tolerances as the
#: reach envs.
SELECT_DEFAULTS: dict[str, SelectDefaults] = {
    "planar3": SelectDefaults(0.2, 1e-2, 200),
    "planar4": SelectDefaults(0.2, 1e-2, 200),
    "scara": SelectDefaults(0.05, 2e-3, 200),
    "puma": SelectDefaults(0.05, 2e-3, 300),
}


def iteration_ops(method: str, n: int, m: int) -> int:
    """Arithmetic operations (additions + multiplications) of one iteration of ``method``.

    Table 1's count of ``B`` from ``M`` (formula 17; :func:`jacobian_ik.solvers.counted_ops` for
    the methods Table 1 omits) plus the work every method shares: ``M = J J^T`` where ``B`` needs
    it (``m(m+1)/2`` entries of ``n`` multiply-adds; only the diagonal for mLM, only the trace for
    the transpose), ``B e``, ``d = J^T B e`` and ``u = J d`` (``2 n m`` multiply-adds each
    product) and the step length ``|u|``, ``<e, u>`` (``4 m``). The forward kinematics and
    Jacobian are excluded (the same for every method).
    """
    try:
        adds, muls = formula17(method, m)
    except ValueError:
        adds, muls = counted_ops(method, m)
    if method == "transpose":
        gram, apply_b = 2 * n * m, 0  # tr M = sum of J_ij^2
    elif method == "mlm":
        gram, apply_b = 2 * n * m, m  # diag(M), then a diagonal B
    else:
        gram, apply_b = 2 * n * m * (m + 1) // 2, 2 * m * m
    return int(adds + muls + gram + apply_b + 4 * n * m + 4 * m)


class SelectLayout:
    """The selector observation and how to read it back (all entries float32, bounded).

    With ``k`` methods, ``m`` task coordinates, ``n_r`` revolute and ``n_l`` limited joints:

    =================  ============  ============================================================
    slice              size          content
    =================  ============  ============================================================
    ``direction``      m             ``e / |e|``
    ``log_error``      1             ``log10(|e| / tolerance)`` clipped to [-2, 6]
    ``diag``           m             ``diag(M) / tr M``
    ``offdiag``        m(m-1)/2      upper off-diagonal of ``M / tr M``
    ``log_trace``      1             ``log10(tr M)`` clipped to [-8, 8]
    ``cosine``         k             cosine between ``e`` and method k's predicted motion ``u_k``
    ``remaining``      k             ``|e - xi_k u_k| / |e|``, method k's linearised outcome
    ``uphill``         k             1 where ``<e, u_k> <= 0`` (method k would not move), else 0
    ``cos``, ``sin``   n_r each      of the revolute joints
    ``limited``        n_l           limited joints scaled to [-1, 1] over their range
    ``last_action``    k             one-hot of the previous action (zeros at the start)
    ``last_progress``  1             ``log(|e_prev| / |e|)`` of the previous step, clipped [-1, 1]
    ``no_progress``    1             1 if the previous step did not shorten the distance, else 0
    =================  ============  ============================================================

    The two flags repeat, as exact 0/1, what the ``cosine`` and ``last_progress`` signs say: a
    stalled step (an uphill method gets ``xi = 0``) leaves the rest of the observation unchanged,
    and without an unmistakable input a deterministic policy that chose the stalling method once
    chooses it forever.

    Everything is cheaper than the pseudo-inverse: ``M`` (which the pseudo-inverse needs too) and
    ``O(m^2)`` products per method; no inverse, determinant or eigenvalue.
    """

    def __init__(self, robot: Robot, k: int) -> None:
        m = robot.m
        #: Bounds of goals passed as reset options (the reach env's observation bounds).
        self.task_high = np.where(robot.angular_task, np.pi, robot_defaults(robot.name).workspace)
        self.rev = np.flatnonzero(robot.revolute)
        self.lim = np.flatnonzero(robot.limited)
        if np.any(~robot.revolute & ~robot.limited):
            raise InvalidInputError("unlimited prismatic joints have no bounded observation")
        self.iu = np.triu_indices(m, 1)
        sizes = {
            "direction": m,
            "log_error": 1,
            "diag": m,
            "offdiag": len(self.iu[0]),
            "log_trace": 1,
            "cosine": k,
            "remaining": k,
            "uphill": k,
            "cos": self.rev.size,
            "sin": self.rev.size,
            "limited": self.lim.size,
            "last_action": k,
            "last_progress": 1,
            "no_progress": 1,
        }
        lows = {
            "log_error": -2.0,
            "diag": 0.0,
            "log_trace": -8.0,
            "remaining": 0.0,
            "uphill": 0.0,
            "no_progress": 0.0,
        }
        highs = {"log_error": 6.0, "log_trace": 8.0}
        self.slices: dict[str, slice] = {}
        low, high = [], []
        start = 0
        for name, size in sizes.items():
            self.slices[name] = slice(start, start + size)
            start += size
            low += [lows.get(name, -1.0)] * size
            high += [highs.get(name, 1.0)] * size
        self.size = start
        self.space = spaces.Box(
            np.array(low, dtype=np.float32), np.array(high, dtype=np.float32), dtype=np.float32
        )

    def read(self, obs: Any, name: str) -> np.ndarray:
        """The block ``name`` of observation(s) ``(..., size)`` as float64."""
        arr = np.asarray(obs, dtype=float)
        if arr.shape[-1] != self.size:
            raise InvalidInputError(f"`obs` must have shape (..., {self.size}), got {arr.shape}")
        return arr[..., self.slices[name]]


class SelectCore:
    """Batched state and arithmetic of the selector: ``N`` IK tasks stepped in lockstep.

    Args:
        robot: Kinematics.
        methods: The action set (method names of :data:`jacobian_ik.solvers.METHODS`).
        step: Bound ``h`` of the step rule, or None for the full step of ``solve()``.
        step_space: ``"task"`` (bound ``|xi u|``) or ``"joint"`` (bound ``|xi d|``).
        tolerance: Success threshold on ``|e|``.
        alpha: alpha of approx1/approx2 in the action set.
    """

    def __init__(
        self,
        robot: Robot,
        methods: Sequence[str],
        step: float | None,
        step_space: str,
        tolerance: float,
        alpha: str | float = "a1",
    ) -> None:
        self.robot = robot
        self.methods = tuple(methods)
        self.meths = [get_method(name) for name in self.methods]
        check_step(step, step_space)
        self.h, self.step_space = step, step_space
        self.tolerance = tolerance
        self.alpha = alpha
        self.k = len(self.methods)
        self.layout = SelectLayout(robot, self.k)
        self.ops = np.array([iteration_ops(name, robot.n, robot.m) for name in self.methods])
        #: Reference cost of one iteration (the cheapest method in the set).
        self.ops_ref = float(self.ops.min())
        self.set_tasks(robot.home[None], robot.fk(robot.home[None]))

    def set_tasks(self, q0: np.ndarray, goal: np.ndarray) -> None:
        """Start ``N`` tasks: ``q0 (N, n)`` and ``goal (N, m)``."""
        self.q = np.array(q0, dtype=float).reshape(-1, self.robot.n)
        self.goal = np.array(goal, dtype=float).reshape(-1, self.robot.m)
        self.last_action = np.full(self.q.shape[0], -1)
        self.last_progress = np.zeros(self.q.shape[0])
        self._evaluate()

    def _evaluate(self) -> None:
        """Kinematics at ``q`` and every method's candidate step."""
        robot, n_tasks = self.robot, self.q.shape[0]
        x, jac = robot.fk_jacobian(self.q)
        self.x = x
        self.e = task_error(x, self.goal, robot.angular_task)
        self.dist = np.sqrt(np.sum(self.e * self.e, axis=-1))
        lam = adaptive_damping(self.dist)  # levenberg/lm: as solve()
        self.d = np.zeros((n_tasks, self.k, robot.n))
        self.u = np.zeros((n_tasks, self.k, robot.m))
        self.xi = np.zeros((n_tasks, self.k))
        self.M = jac @ np.swapaxes(jac, -1, -2)
        for i, meth in enumerate(self.meths):
            mm, ok, d, u, _ = limited_direction(
                meth, robot, self.q, jac, self.e, self.alpha, lam, atol=LIMIT_ATOL, M=self.M
            )
            scale = meth.scale(mm, self.alpha) if self.h is None else None
            xi = step_coefficient(self.e, d, u, scale, self.h, self.step_space)
            self.d[:, i], self.u[:, i] = d, u
            self.xi[:, i] = np.where(ok, xi, 0.0)

    def predicted_ascent(self) -> np.ndarray:
        """``(N, k)`` True where method k's direction points uphill: ``<e, u_k> <= 0``."""
        return np.einsum("nj,nkj->nk", self.e, self.u) <= 0.0

    def observe(self) -> np.ndarray:
        """Observations ``(N, size)`` float32 (see :class:`SelectLayout`)."""
        lay, robot = self.layout, self.robot
        n_tasks = self.q.shape[0]
        obs = np.zeros((n_tasks, lay.size))
        dist = np.maximum(self.dist, 1e-300)
        obs[:, lay.slices["direction"]] = self.e / dist[:, None]
        obs[:, lay.slices["log_error"]] = np.clip(np.log10(dist / self.tolerance), -2.0, 6.0)[
            :, None
        ]
        tr = np.trace(self.M, axis1=-2, axis2=-1)
        trs = np.maximum(tr, 1e-300)[:, None]
        obs[:, lay.slices["diag"]] = np.diagonal(self.M, axis1=-2, axis2=-1) / trs
        obs[:, lay.slices["offdiag"]] = self.M[:, lay.iu[0], lay.iu[1]] / trs
        obs[:, lay.slices["log_trace"]] = np.clip(np.log10(np.maximum(tr, 1e-8)), -8.0, 8.0)[
            :, None
        ]
        eu = np.einsum("nj,nkj->nk", self.e, self.u)
        unorm = np.linalg.norm(self.u, axis=-1)
        good = unorm > 1e-300
        obs[:, lay.slices["cosine"]] = np.where(
            good, eu / np.maximum(unorm * dist[:, None], 1e-300), 0.0
        )
        rem = self.e[:, None, :] - self.xi[..., None] * self.u
        obs[:, lay.slices["remaining"]] = np.linalg.norm(rem, axis=-1) / dist[:, None]
        obs[:, lay.slices["uphill"]] = eu <= 0.0
        qr = self.q[:, lay.rev]
        obs[:, lay.slices["cos"]] = np.cos(qr)
        obs[:, lay.slices["sin"]] = np.sin(qr)
        lo, hi = robot.lower[lay.lim], robot.upper[lay.lim]
        obs[:, lay.slices["limited"]] = 2.0 * (self.q[:, lay.lim] - lo) / (hi - lo) - 1.0
        onehot = np.zeros((n_tasks, self.k))
        started = self.last_action >= 0
        onehot[np.flatnonzero(started), self.last_action[started]] = 1.0
        obs[:, lay.slices["last_action"]] = onehot
        obs[:, lay.slices["last_progress"]] = np.clip(self.last_progress, -1.0, 1.0)[:, None]
        obs[:, lay.slices["no_progress"]] = (started & (self.last_progress <= 0.0))[:, None]
        return np.clip(obs, lay.space.low, lay.space.high).astype(np.float32)

    def step(self, actions: np.ndarray, active: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Apply method ``actions[i]`` to task ``i`` (only where ``active``); returns step facts.

        Returns:
            ``progress`` (``log(|e_prev| / |e|)`` with both clamped at ``tolerance / 10``),
            ``ascended`` (the distance grew), ``predicted_ascent`` (``<e, u> <= 0`` for the
            chosen method before the step) and ``ops`` (:func:`iteration_ops`).
        """
        rows = np.arange(self.q.shape[0])
        a = np.asarray(actions, dtype=int).reshape(-1)
        uphill = self.predicted_ascent()[rows, a]
        dq = self.xi[rows, a, None] * self.d[rows, a]
        if active is not None:
            dq = np.where(np.asarray(active, dtype=bool)[:, None], dq, 0.0)
        prev = self.dist
        self.q = self.robot.clip(self.q + dq)
        self._evaluate()
        floor = 0.1 * self.tolerance
        progress = np.log(np.maximum(prev, floor) / np.maximum(self.dist, floor))
        self.last_action = a.copy()
        self.last_progress = progress
        return {
            "progress": progress,
            "ascended": self.dist > prev,
            "predicted_ascent": uphill,
            "ops": self.ops[a],
        }


class MethodSelectEnv(TrailRendering, gym.Env):
    """Choose, at every IK iteration, which of the paper's methods to apply.

    An episode is one IK task drawn as in the reach env (start uniform within the joint limits,
    a reachable goal at the reach env's distances). Each step applies the chosen method's update
    ``dq = xi J^T B e`` with the step rule of the module docstring and measures the new error.

    ## Action space

    ``Discrete(k)``: index into ``methods`` (default ``("transpose", "mlm")``: 0 = transpose,
    1 = mLM).

    ## Observation space

    ``Box(float32)`` of :class:`SelectLayout` (sizes with the default two methods: planar3 23,
    planar4 29, SCARA 28, PUMA 36).

    ## Reward

    ``progress - cost_weight * cost``: ``progress = log(|e_prev| / |e|)`` (distances clamped at
    ``tolerance / 10``; a potential-based shaping term whose sum over a successful episode is
    nearly fixed, so it guides learning without changing which policy is best), ``cost = 1`` per
    step (``cost="iterations"``) or the step's operation count relative to the cheapest method
    in the set (``cost="flops"``, :func:`iteration_ops`: transpose 1, mLM 1.05 on the PUMA,
    pinv 2.2 on the planar3...).

    ## Episode end

    Terminated when ``|e| <= tolerance``; truncated after ``max_episode_steps`` (TimeLimit of the
    registered id). ``info``: ``distance``, ``is_success``, ``method`` (the method applied),
    ``ascended``, ``predicted_ascent``, ``ops`` and ``q``.

    Args:
        robot: ``"planar3"``, ``"planar4"``, ``"scara"`` or ``"puma"``.
        methods: The action set, 1 to 8 distinct method names.
        backend: ``"analytic"`` or ``"mujoco"``.
        step: Bound ``h`` (default per robot, :data:`SELECT_DEFAULTS`); ``"full"``: full step.
        step_space: ``"task"`` (default) or ``"joint"``.
        tolerance: Success threshold (default per robot).
        cost: ``"iterations"`` or ``"flops"``.
        cost_weight: Weight of the cost in the reward (default 0.05).
        alpha: alpha of approx1/approx2 in ``methods`` (default ``"a1"``).
        goal_distance: Task distance range of the goals (default: the reach env's).
        goal_spread: Goal configurations within this of the start per joint (reach env's).
        render_mode: None or ``"rgb_array"`` (the reach env's MuJoCo frame with the trail).
        width: Frame width [px].
        height: Frame height [px].
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 30}  # type: ignore[misc]

    def __init__(
        self,
        robot: str = "puma",
        methods: Sequence[str] = DEFAULT_METHODS,
        backend: str = "analytic",
        step: float | str | None = None,
        step_space: str = "task",
        tolerance: float | None = None,
        cost: str = "iterations",
        cost_weight: float = 0.05,
        alpha: str | float = "a1",
        goal_distance: tuple[float, float] | None = None,
        goal_spread: float | None = None,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
    ) -> None:
        reach = robot_defaults(robot)
        defaults = SELECT_DEFAULTS[robot]
        check_choice("backend", backend, BACKENDS)
        methods = tuple(methods) if not isinstance(methods, str) else (methods,)
        if not methods or len(set(methods)) != len(methods):
            raise InvalidInputError(f"`methods` must be distinct method names, got {methods!r}")
        for name in methods:
            check_choice("method", name, tuple(METHODS))
        if isinstance(alpha, str):
            check_choice("alpha", alpha, ALPHAS)
        else:
            alpha = check_positive("alpha", alpha)
        if step == "full":
            step_value: float | None = None
        else:
            step_value = check_positive("step", defaults.step if step is None else step)  # type: ignore[arg-type]
        self.robot_name = robot
        self.backend = backend
        self.methods = methods
        self.cost = check_choice("cost", cost, COSTS)
        self.cost_weight = float(cost_weight)
        if not np.isfinite(self.cost_weight) or self.cost_weight < 0:
            raise InvalidInputError(f"`cost_weight` must be >= 0, got {cost_weight!r}")
        self.tolerance = check_positive(
            "tolerance", defaults.tolerance if tolerance is None else tolerance
        )
        self.goal_distance = check_distance(
            reach.goal_distance if goal_distance is None else goal_distance
        )
        self.goal_spread = check_positive(
            "goal_spread", reach.goal_spread if goal_spread is None else goal_spread
        )
        self.robot = load(robot, backend=backend)
        self.core = SelectCore(self.robot, methods, step_value, step_space, self.tolerance, alpha)
        self.layout = self.core.layout
        self.observation_space = self.layout.space
        self.action_space = spaces.Discrete(len(methods))
        self._started = False
        if render_mode is not None:
            check_choice("render_mode", render_mode, tuple(self.metadata["render_modes"]))
        self.render_mode = render_mode
        self.width, self.height = int(width), int(height)
        self.trail: deque[np.ndarray] = deque(maxlen=TRAIL_LENGTH)
        self._renderer: Any = None

    def step_costs(self) -> np.ndarray:
        """The cost of each action ``(k,)`` before ``cost_weight``."""
        if self.cost == "iterations":
            return np.ones(self.core.k)
        return self.core.ops / self.core.ops_ref

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; ``options`` may hold ``q0`` (n,) and ``goal`` (m,)."""
        super().reset(seed=seed)
        q0, goal = check_task_options(self, options)
        if q0 is None:
            q0 = self.robot.random_q(self.np_random)
        if goal is None:
            goal = sample_goal(
                self.robot,
                self.np_random,
                q0,
                self.robot.fk(q0),
                self.goal_distance,
                self.goal_spread,
            )
        self.core.set_tasks(q0[None], goal[None])
        self._started = True
        self.trail.clear()
        self.trail.append(self.core.q[0].copy())
        return self.core.observe()[0], self._info()

    def _info(self) -> dict[str, Any]:
        dist = float(self.core.dist[0])
        return {"distance": dist, "is_success": dist <= self.tolerance, "q": self.core.q[0].copy()}

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Apply method ``methods[action]`` for one iteration."""
        if not self._started:
            raise gym.error.ResetNeeded("call reset() before step()")
        try:
            a = int(np.asarray(action).reshape(()))
        except (TypeError, ValueError):
            raise InvalidInputError(f"`action` must be an integer, got {action!r}") from None
        if not 0 <= a < self.core.k:
            raise InvalidInputError(f"`action` must be in [0, {self.core.k}), got {action!r}")
        facts = self.core.step(np.array([a]))
        if self.render_mode is not None:
            self.trail.append(self.core.q[0].copy())
        cost = float(self.step_costs()[a])
        reward = float(facts["progress"][0]) - self.cost_weight * cost
        info = self._info()
        info.update(
            method=self.methods[a],
            ascended=bool(facts["ascended"][0]),
            predicted_ascent=bool(facts["predicted_ascent"][0]),
            ops=int(facts["ops"][0]),
        )
        return self.core.observe()[0], reward, bool(info["is_success"]), False, info

    def _render_state(self) -> tuple[np.ndarray, np.ndarray, Any]:
        return self.core.q[0], self.core.goal[0], self.trail
