"""The method-selector environment: at every IK iteration, choose which Jacobian method to apply.

The paper's conclusion (section 3) is that modified Levenberg-Marquardt (mLM, eq 8) is usually
far better than the Jacobian transpose (eq 7) but occasionally loses convergence, and it advises
one transpose step whenever that happens. :class:`MethodSelectEnv` turns the choice into an
episodic decision problem that an agent (``jacobian-ik train``) or a hand-written gate
(:mod:`jacobian_ik.envs.select.gates`) can solve. Its arithmetic and step rule are those of
:class:`jacobian_ik.envs.select.core.SelectCore`.
"""

from __future__ import annotations

import os
from collections import deque
from collections.abc import Sequence
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ...models import BACKENDS, FILE_BACKENDS, RobotSpec
from ...solvers.step import STEP_SPACES
from ..common.checks import (
    check_alpha,
    check_choice,
    check_distance,
    check_index,
    check_methods,
    check_nonnegative,
    check_options,
    check_positive,
    check_reachable,
    check_render,
    check_seed,
    check_task_options,
)
from ..common.defaults import (
    DEFAULT_METHODS,
    DEFAULT_ROBOT,
    any_robot,
    reach_defaults,
    robot_of,
    select_defaults,
)
from ..common.engine import RESET_OPTIONS
from ..common.layout import task_bounds
from ..common.rewards import COSTS, action_costs, select_reward
from ..common.sampling import rng_rollback, sample_goal
from ..common.trail import TRAIL_LENGTH, TrailRendering
from .core import SelectCore
from .layout import OBSERVATIONS

__all__ = ["MethodSelectEnv", "make_select"]


class MethodSelectEnv(TrailRendering, gym.Env):
    """Choose, at every IK iteration, which of the paper's methods to apply.

    An episode is one IK task drawn as in the reach env (start uniform within the joint limits,
    a reachable goal at the reach env's distances). Each step applies the chosen method's update
    ``dq = xi J^T B e`` with the step rule of :mod:`jacobian_ik.envs.select.core` and measures
    the new error.

    ## Action space

    ``Discrete(k)``: index into ``methods`` (default ``("transpose", "mlm")``: 0 = transpose,
    1 = mLM). An action is an integer of shape ``()`` (Python or numpy): floats (``2.0``
    included, as ``Discrete.contains`` rejects them), bools, other shapes and values outside
    ``[0, k)`` raise :class:`jacobian_ik.models.InvalidInputError`.

    ## Observation space

    ``Box(float32)``. ``observation="robot"`` (default): :class:`jacobian_ik.envs.SelectLayout`,
    ``2 m + m(m-1)/2 + 4 k + 2 n_r + n_l + 4`` entries with ``k`` methods, ``m`` task
    coordinates, ``n_r`` revolute and ``n_l`` limited joints (36 on a 5-joint arm with a 3-D task
    and the default two methods). ``observation="agnostic"``:
    :class:`jacobian_ik.envs.AgnosticLayout`, ``7 + 5 k`` entries (17) on every arm, none with
    a unit (cosines, ratios, log error over the tolerance, its recent change, the last action,
    the fraction of the budget used, the joint limits as fractions): one policy for any arm.

    ## Reward

    ``progress - cost_weight * cost`` (:mod:`jacobian_ik.envs.common.rewards`): ``progress =
    log(|e_prev| / |e|)`` (distances clamped at ``tolerance / 10``; a potential-based shaping
    term whose sum over a successful episode is nearly fixed, so it guides learning without
    changing which policy is best), ``cost = 1`` per step (``cost="iterations"``) or the step's
    operation count relative to the cheapest method in the set (``cost="flops"``,
    :func:`jacobian_ik.solvers.complexity.iteration_ops`).

    ## Episode end

    Terminated when ``|e| <= tolerance``; truncated after ``max_episode_steps`` (TimeLimit of the
    registered id). ``info``: ``distance``, ``is_success``, ``method`` (the method applied),
    ``ascended``, ``predicted_ascent``, ``ops`` and ``q``.

    ## Version History

    ``jacobian_ik/MethodSelect-v2`` (any robot, ``robot=<name or MJCF path>``): v2 adds the
    ``observation`` option, as the per-robot v2 below (the default observation unchanged, so
    v1's behaviour). v0 (0.3.0) was
    this class at the per-robot v1 below, an arm from a file on MuJoCo's kinematics. v1 (0.4.0):
    a file's arm runs its compiled chain (the same kinematics to ~1e-15); a limited hinge whose
    range is wider than 2π wraps (stepped modulo 2π, never locked at a bound: the solver's wrap
    rule) where v0 locked it there; a pose task's defaults are scaled by the arm's position reach
    (v0 by the largest entry of ``fk()``, quaternion included, which inflated them on arms shorter
    than 1 m); ``task="pose"`` is accepted. The per-robot ids are unchanged.

    * v2: the ``observation`` option: ``"agnostic"`` (:class:`AgnosticLayout`, a layout whose
      size and entries do not depend on the arm: one policy for every arm) beside ``"robot"``
      (the default, :class:`SelectLayout`, unchanged: with it a v2 env gives v1's observations,
      rewards and episodes bit for bit). Asking for a v1 id raises Gymnasium's
      ``DeprecatedEnv`` naming its v2.
    * v1 (0.3.0): a compiled engine (``engine="auto"``: :mod:`jacobian_ik.envs.select.kernel`
      for the transpose and mLM on the analytic kinematics, the numpy core otherwise) and a
      native vector entry point (:class:`jacobian_ik.envs.MethodSelectVectorEnv`). For both
      engines to agree bit for bit, every product is now summed in index order: observations
      and rewards differ from v0 in the last bits (and so may an episode's length where a step
      sits on a threshold). A lock that leaves a task row without free joints drops that row
      (it made B undefined before: no move). Same spaces, step rule and reward.
      After 0.3.0 (error paths only, so still v1; the any-robot id alike): a ``reset()``
      that raises ends the episode (``step()`` raises ``ResetNeeded`` until a reset succeeds;
      under ``gym.make`` the TimeLimit had zeroed its counter, and the old episode ran past
      its limit); a ``goal_distance`` beyond the robot's largest task distance is refused when
      the env is made and a goal range no draw reaches raises InvalidInputError naming
      ``goal_distance`` (was RuntimeError).
    * v0: Initial version: the paper's methods as a ``Discrete`` action set, the task-space
      bounded step rule, the :class:`SelectLayout` observation and the progress-minus-cost reward.
      Later in v0 (the same behaviour for valid input, so still v0) these are rejected with an
      InvalidInputError that leaves the env as it was: float actions (they were truncated:
      ``1.7`` applied method 1), bool actions, actions of shape ``(1,)``, unknown reset option
      keys, complex/bool/string ``q0`` and ``goal``, entries beyond ``|1e9|``, bad seeds and
      constructor numbers given as strings or bools. A ``q0`` within ``1e-12`` outside a limit
      is clipped onto it; a reset that raises leaves the generator as it was.

    Args:
        robot: A robot name of :data:`jacobian_ik.models.ROBOTS`, or a
            :class:`~jacobian_ik.models.RobotSpec` (an arm loaded from a file, or a task
            variant; what ``Reach-v1`` / ``MethodSelect-v2`` pass).
        methods: The action set, 1 to 8 distinct method names.
        backend: ``"analytic"`` or ``"mujoco"`` (an arm from a file: ``"chain"``, what
            ``MethodSelect-v2`` passes, or ``"mujoco"``).
        step: Bound ``h`` (default per robot, :data:`jacobian_ik.envs.SELECT_DEFAULTS`);
            ``"full"``: the full step of ``solve()``.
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
        engine: ``"auto"`` (compiled where it applies), ``"numba"`` (refused, naming why, where
            it does not) or ``"numpy"`` (the reference).
        observation: ``"robot"`` (default; :class:`SelectLayout`, the arm's own shape) or
            ``"agnostic"`` (:class:`jacobian_ik.envs.AgnosticLayout`: 17 entries with two
            methods on every arm, so that one policy can act on any arm).
        horizon: The budget ``T`` of the agnostic observation's ``iteration`` entry ``t / T``
            (default: the robot's ``max_episode_steps``, :data:`jacobian_ik.envs.SELECT_DEFAULTS`,
            which the per-robot ids truncate at; pass the ``max_episode_steps`` you make the env
            with when it differs). Unused by ``observation="robot"``.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 30}  # type: ignore[misc]

    def __init__(
        self,
        robot: str | RobotSpec = DEFAULT_ROBOT,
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
        engine: str = "auto",
        observation: str = "robot",
        horizon: int | None = None,
    ) -> None:
        reach, defaults = reach_defaults(robot), select_defaults(robot)
        check_choice("observation", observation, OBSERVATIONS)
        check_choice("backend", backend, (*BACKENDS, *FILE_BACKENDS))
        methods = check_methods(methods)
        alpha = check_alpha(alpha)
        step_value = self._check_step(step, defaults.step)
        check_choice("step_space", step_space, STEP_SPACES)
        modes = tuple(self.metadata["render_modes"])
        self.width, self.height = check_render(render_mode, width, height, modes)
        self.robot_name = robot.name if isinstance(robot, RobotSpec) else robot
        self.backend = backend
        self.methods = methods
        self.cost = check_choice("cost", cost, COSTS)
        self.cost_weight = check_nonnegative("cost_weight", cost_weight)
        self.tolerance = check_positive(
            "tolerance", defaults.tolerance if tolerance is None else tolerance
        )
        self.goal_distance = check_distance(
            reach.goal_distance if goal_distance is None else goal_distance
        )
        self.goal_spread = check_positive(
            "goal_spread", reach.goal_spread if goal_spread is None else goal_spread
        )
        self.robot = robot_of(robot, backend)
        #: Bounds of goals passed as reset options (the reach env's observation bounds).
        self.task_high = task_bounds(self.robot, reach.workspace)
        check_reachable(self.goal_distance, self.robot, reach.workspace)
        self.core = SelectCore(
            self.robot, methods, step_value, step_space, self.tolerance, alpha, engine=engine,
            observation=observation,
            horizon=defaults.max_episode_steps if horizon is None else horizon,
        )  # fmt: skip
        self.engine = engine
        self.observation = observation
        self.layout = self.core.layout
        self.observation_space = self.layout.space
        self.action_space = spaces.Discrete(len(methods))
        self._started = False
        self.render_mode = render_mode
        self.trail: deque[np.ndarray] = deque(maxlen=TRAIL_LENGTH)
        self._renderer: Any = None

    @staticmethod
    def _check_step(step: float | str | None, default: float) -> float | None:
        """The bound ``h``: None for ``"full"``, else a positive number (``default`` if None)."""
        if isinstance(step, str) and step == "full":
            return None
        return check_positive("step", default if step is None else step)

    def step_costs(self) -> np.ndarray:
        """The cost of each action ``(k,)`` before ``cost_weight``."""
        return action_costs(self.cost, self.core.ops)

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        """Start an episode; ``options`` may hold ``q0`` (n,) and ``goal`` (m,) (no other key).

        Everything is validated before the env changes: a raise leaves the task, generator and
        trail as they were, but ends the episode: ``step()`` raises ``ResetNeeded`` until a
        reset succeeds (a ``TimeLimit`` around the env has already zeroed its step counter, so
        the old episode cannot go on).
        """
        self._started = False  # until this reset succeeds
        seed = check_seed(seed)
        opts = check_options(options, RESET_OPTIONS)
        q0, goal = check_task_options(self.robot, self.task_high, opts)
        with rng_rollback(self):
            super().reset(seed=seed)
            if q0 is None:
                q0 = self.robot.random_q(self.np_random)
            if goal is None:
                fk = self.core.fk
                goal = sample_goal(
                    self.robot,
                    self.np_random,
                    q0,
                    fk(q0),
                    self.goal_distance,
                    self.goal_spread,
                    fk=fk,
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
            raise gym.error.ResetNeeded(
                "call reset() before step() (and after a reset that raised)"
            )
        a = check_index(action, self.core.k)
        facts = self.core.step(np.array([a]))
        if self.render_mode is not None:
            self.trail.append(self.core.q[0].copy())
        cost = float(self.step_costs()[a])
        reward = select_reward(float(facts["progress"][0]), cost, self.cost_weight)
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


def make_select(
    robot: str | os.PathLike[str] = DEFAULT_ROBOT,
    site: str | None = None,
    task: str | None = None,
    joints: Any = None,
    **kwargs: Any,
) -> MethodSelectEnv:
    """``jacobian_ik/MethodSelect-v2``: the method-selector env of a registered robot (by name)
    or of any serial arm of an MJCF file (a path, with ``site``, ``task`` and ``joints`` as
    :func:`jacobian_ik.models.load`; its compiled chain, backend ``"chain"``; defaults scaled by
    its reach,
    :func:`jacobian_ik.models.mjcf.select_defaults_for`). Its dynamics are those of the
    per-robot ``MethodSelect-<Robot>-v2`` ids; v1 since 0.4.0 (file arms: the compiled chain,
    wrapping hinges, defaults scaled by the position reach), v2 the ``observation`` option (see
    the class's Version History)."""
    target, backend = any_robot(robot, site, task, joints)
    if backend is not None:
        kwargs.setdefault("backend", backend)
    return MethodSelectEnv(robot=target, **kwargs)
