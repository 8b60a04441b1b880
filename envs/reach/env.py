"""The reach environment: move a manipulator's end effector to a goal in task space."""

from __future__ import annotations

import os
from collections import deque
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from ...models import BACKENDS, FILE_BACKENDS, InvalidInputError, RobotSpec
from ...solvers import METHODS
from ..common.checks import (
    check_bool,
    check_choice,
    check_distance,
    check_options,
    check_positive,
    check_reachable,
    check_render,
    check_seed,
    check_task_options,
    real_copy,
)
from ..common.defaults import DEFAULT_ROBOT, any_robot, reach_defaults, robot_of
from ..common.engine import ENGINES, RESET_OPTIONS
from ..common.rewards import REWARD_TYPES, step_reward
from ..common.sampling import GOAL_MODES, rng_rollback
from ..common.trail import TRAIL_LENGTH, TrailRendering
from .core import ReachCore, ReachRules
from .layout import ObsLayout

__all__ = [
    "CONTROLS",
    "TOLERANCES",
    "ReachEnv",
    "make_reach",
    "render_modes",
    "resolve_tolerance",
]

#: ``control`` values: the action is a joint step or a task-space displacement.
CONTROLS = ("joint", "task")

#: ``tolerance`` presets: ``"ik"`` the IK-precision default, ``"rl"`` about one action's reach.
TOLERANCES = ("ik", "rl")


def render_modes() -> list[str]:
    """The reach env's render modes on this machine: ``"rgb_array"`` always (headless with
    ``MUJOCO_GL=egl``), ``"human"`` (the MuJoCo viewer) only where an X11 or Wayland display
    exists, so that Gymnasium's ``check_env``, which makes the env in every listed mode, passes
    headless."""
    display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    return ["human", "rgb_array"] if display else ["rgb_array"]


class ReachEnv(TrailRendering, gym.Env):
    """Reach a task-space goal with one of the paper's manipulators by joint or task steps.

    Each step moves the joints (limited joints are then clipped into their range) and measures
    the task error ``e = x_f - k(q)`` (angular rows wrapped into ``[-pi, pi)``). The episode
    terminates when ``|e| <= tolerance`` and is truncated by the TimeLimit of the registered id.

    ## Action space

    ``control="joint"`` (the default): ``Box(-1, 1, (n,), float32)``, the joint step
    ``dq = step_size * action`` [rad or m].
    ``control="task"``: ``Box(-1, 1, (m,), float32)``, a task-space displacement
    ``dx = task_step * action`` (per task coordinate [m or rad]; the robot's default is
    ``DEFAULTS[robot].task_step``), turned into joint motion by one step of the Jacobian method
    ``controller`` (damped least squares, ``"levenberg"``, by default; any method of
    :data:`jacobian_ik.solvers.METHODS`): ``dq = xi J^T B dx`` with the solver's full-step ``xi``,
    joints at a limit that it pushes further locked, the largest ``|dq_j|`` capped at
    ``step_size`` (:func:`jacobian_ik.envs.jacobian_step`), then clipped into the limits as in
    joint mode. The paper's methods thus act as low-level controllers for an agent.
    Actions outside [-1, 1] are clipped; a wrong shape, NaN/inf, or complex, bool or string values
    raise :class:`jacobian_ik.models.InvalidInputError` (a ``ValueError``).

    ## Observation space

    Flat ``Box(float32)`` (``goal_conditioned=False``), ``n_r`` revolute and ``n_l`` limited joints:

    | block   | size | content                                            | bounds           |
    |---------|------|----------------------------------------------------|------------------|
    | cos     | n_r  | cos q of the revolute joints                       | [-1, 1]          |
    | sin     | n_r  | sin q of the revolute joints                       | [-1, 1]          |
    | raw     | n_l  | q of the limited joints (prismatic or revolute)    | joint limits     |
    | x       | m    | task position k(q), angles wrapped                 | +-workspace, +-pi|
    | goal    | m    | goal x_f, angles wrapped                           | +-workspace, +-pi|
    | error   | m    | x_f - k(q), angles wrapped                         | +-2 workspace, +-pi|

    Size ``2 n_r + n_l + 3 m`` (:class:`jacobian_ik.envs.ObsLayout`).
    ``goal_conditioned=True`` gives a ``Dict`` with ``observation`` (cos, sin, raw),
    ``achieved_goal`` (x) and ``desired_goal`` (goal), and ``compute_reward``
    (= :meth:`goal_reward`) for HER.

    ## Rewards

    ``"dense"``: ``-|e|``; ``"sparse"``: ``-1`` per step until ``|e| <= tolerance``, then 0;
    ``"log"``: ``-log(max(|e|, tolerance) / tolerance)``, 0 within the tolerance, every halving of
    the distance worth the same (shaping for IK-precision tolerances)
    (:mod:`jacobian_ik.envs.common.rewards`).

    ## Starting state and goals

    ``q0`` uniform within the joint limits (``[-pi, pi]`` for free joints). ``goal_mode="random"``:
    ``x_f = k(q_g)`` for ``q_g`` uniform within the limits and within ``goal_spread`` of ``q0``
    per joint, redrawn until its task distance from ``k(q0)`` lies in ``goal_distance`` (so every
    goal is reachable); the per-robot defaults are :data:`jacobian_ik.envs.DEFAULTS`.
    ``goal_mode="fixed"``: the goal passed as ``reset(options={"goal": ...})`` (kept for later
    resets). ``options={"q0": ...}`` sets the start in either mode; e.g. the paper's Task 1 is
    ``reset(options={"q0": np.deg2rad([15, -30, 45, 10]), "goal": [-2, -2, np.pi / 2]})``.

    ## Info

    ``distance`` (``|e|``), ``is_success`` and ``q`` (the unwrapped joint configuration,
    float64). To see which scripted method drives the env, wrap it in
    :class:`jacobian_ik.envs.RecordMethod` (adds ``method``). The goal and the current task
    position are ``env.unwrapped.goal`` and ``env.unwrapped.x``.

    ## Tolerance

    ``tolerance`` is a number, ``"ik"`` (the default: IK precision, ``DEFAULTS[robot].tolerance``,
    e.g. 2 mm on the PUMA) or ``"rl"`` (``DEFAULTS[robot].rl_tolerance``: about the reach of one
    task-space action, as Fetch's and panda-gym's 5 cm at 5 cm per step; 3 cm on the PUMA). An
    RL agent learns the ``"rl"`` task in tens of thousands of steps; the ``"ik"`` one is the hard
    case.

    ## Rendering

    ``render_mode="rgb_array"`` (headless: ``MUJOCO_GL=egl``) or ``"human"`` (the MuJoCo viewer).
    The class's ``metadata`` lists both; an instance's lists the modes this machine has
    (:func:`render_modes`: ``"human"`` only with a display), and ``"human"`` without a display
    is refused when the env is made.

    ## Version History

    * v0: Initial version: joint-step actions, the flat (or goal-conditioned Dict) observation
      above, dense/sparse distance rewards, random reachable goals.
      Later in v0 (the same behaviour for valid input, so still v0) these are rejected, each
      with an InvalidInputError that leaves the env as it was: unknown reset option keys,
      complex, bool or string actions and options, ``q0``/``goal`` entries beyond
      ``|1e9|`` (:data:`jacobian_ik.models.robot.MAX_ABS`), negative or non-integer seeds,
      non-finite or non-real goals in ``compute_reward``, and constructor numbers given as
      strings or bools. A ``q0`` within the accepted ``1e-12`` outside a joint limit is now
      clipped onto the limit (it was kept outside it). A reset that raises (also a goal range
      no candidate reaches) no longer reseeds or advances the generator.
      Later in v0 (opt-in options, the defaults unchanged, so still v0): ``control="task"``
      with ``controller`` and ``task_step``, the ``tolerance`` presets ``"ik"``/``"rl"``, and
      ``reward_type="log"``.
      After 0.3.0 (error paths only, so still v0): a ``reset()`` that raises ends the episode
      (``step()`` raises ``ResetNeeded`` until a reset succeeds; under ``gym.make`` the
      TimeLimit had zeroed its counter, and the old episode ran past its limit); a
      ``goal_distance`` beyond the robot's largest task distance is refused when the env is
      made and a goal range no draw reaches raises InvalidInputError naming
      ``goal_distance`` (was RuntimeError); ``render_mode="human"`` without a display is
      refused when the env is made and the instance's ``metadata`` lists only the modes this
      machine has.

    ``jacobian_ik/Reach-v1`` (any robot, ``robot=<name or MJCF path>``; v0 in 0.3.0): since
    0.4.0 a file's arm runs its compiled chain (the same kinematics as MuJoCo's to ~1e-15, and
    the compiled step), a limited hinge whose range is wider than 2π wraps (stepped modulo 2π,
    never stopped at a bound: the solver's wrap rule) where v0 stopped it at the bound, and a
    pose task's defaults (tolerance, goal distances, workspace bound) are scaled by the arm's
    position reach (v0: by the largest entry of ``fk()``, quaternion included, which inflated
    them on arms shorter than 1 m). The per-robot ``Reach-<Robot>-v0`` ids are unchanged (the
    paper's robots do not wrap).

    Args:
        robot: A robot name of :data:`jacobian_ik.models.ROBOTS`, or a
            :class:`~jacobian_ik.models.RobotSpec` (an arm loaded from a file, or a task
            variant; what ``Reach-v1`` / ``MethodSelect-v2`` pass).
        backend: Kinematics backend, ``"analytic"`` or ``"mujoco"`` (an arm from a file:
            ``"chain"``, what ``Reach-v1`` passes, or ``"mujoco"``).
        step_size: Joint step bound per env step [rad or m] (default per robot).
        tolerance: Success threshold on ``|e|`` [task units], or ``"ik"`` (the default per
            robot) or ``"rl"`` (the RL preset per robot).
        goal_mode: ``"random"`` or ``"fixed"``.
        goal_distance: ``(low, high)`` task distance of random goals from the start.
        goal_spread: Random goal configurations lie within this of the start per joint.
        reward_type: ``"dense"``, ``"sparse"`` or ``"log"``.
        goal_conditioned: Dict observation for goal-conditioned RL (HER).
        render_mode: None, ``"rgb_array"`` or ``"human"``.
        width: Frame width [px].
        height: Frame height [px].
        engine: ``"auto"`` (the compiled step of :mod:`jacobian_ik.envs.reach.kernel` where it
            applies: numba, compiled kinematics, flat observations, joint control),
            ``"numpy"`` (the reference) or ``"numba"`` (raise where the compiled step does not
            apply).
        control: ``"joint"`` or ``"task"`` (the action space above).
        controller: ``control="task"``: the Jacobian method that maps ``dx`` to joint motion.
        task_step: ``control="task"``: ``dx`` of a full action, a number or one per task
            coordinate (default per robot).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["human", "rgb_array"], "render_fps": 30}  # type: ignore[misc]

    def __init__(
        self,
        robot: str | RobotSpec = DEFAULT_ROBOT,
        backend: str = "analytic",
        step_size: float | None = None,
        tolerance: float | None = None,
        goal_mode: str = "random",
        goal_distance: tuple[float, float] | None = None,
        goal_spread: float | None = None,
        reward_type: str = "dense",
        goal_conditioned: bool = False,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
        engine: str = "auto",
        control: str = "joint",
        controller: str = "levenberg",
        task_step: float | ArrayLike | None = None,
    ) -> None:
        defaults = reach_defaults(robot)
        self.control = check_choice("control", control, CONTROLS)
        self.controller = check_controller(controller)
        check_choice("backend", backend, (*BACKENDS, *FILE_BACKENDS))
        self.goal_conditioned = check_bool("goal_conditioned", goal_conditioned)
        self.width, self.height = self._check_render(render_mode, width, height)
        self.robot_name = robot.name if isinstance(robot, RobotSpec) else robot
        self.backend = backend
        self.robot = robot_of(robot, backend)
        self.step_size = check_positive(
            "step_size", defaults.step_size if step_size is None else step_size
        )
        self.tolerance = _tolerance(defaults, tolerance)
        self.goal_mode = check_choice("goal_mode", goal_mode, GOAL_MODES)
        self.goal_distance = check_distance(
            defaults.goal_distance if goal_distance is None else goal_distance
        )
        self.goal_spread = check_positive(
            "goal_spread", defaults.goal_spread if goal_spread is None else goal_spread
        )
        self.reward_type = check_choice("reward_type", reward_type, REWARD_TYPES)
        self.render_mode = render_mode
        self.engine = check_choice("engine", engine, ENGINES)

        #: ``dx`` of a full task-space action ``(m,)`` (the default also in joint mode).
        self.task_step = _task_step(defaults, self.robot.m, task_step, self.control)
        self.layout = ObsLayout(self.robot, defaults.workspace)
        check_reachable(self.goal_distance, self.robot, defaults.workspace)
        rules = ReachRules(
            self.control, self.controller, self.step_size, self.task_step, self.tolerance,
            self.reward_type, self.goal_conditioned, self.goal_mode, self.goal_distance,
            self.goal_spread,
        )  # fmt: skip
        #: The batch core at N = 1: the state ``q``, ``x``, ``goal`` and the step.
        self.core = ReachCore(self.robot, self.layout, rules, engine)
        self.observation_space = self.layout.space(self.goal_conditioned)
        #: Entries of an action: n (joint control) or m (task control).
        self.action_dim = self.robot.n if self.control == "joint" else self.robot.m
        self.action_space = spaces.Box(-1.0, 1.0, (self.action_dim,), dtype=np.float32)
        self._action_shape = (self.action_dim,)
        if self.goal_conditioned:
            # only goal-conditioned envs expose compute_reward: SB3 treats its presence as GoalEnv
            self.compute_reward = self.goal_reward

        #: True from a successful reset() until a reset() raises.
        self._started = False
        self.trail: deque[np.ndarray] = deque(maxlen=TRAIL_LENGTH)
        self._renderer: Any = None

    @property
    def kernel(self) -> Any:
        """The compiled step (the core's), or None for the numpy path (read-only: the
        ``engine`` argument chooses it)."""
        return self.core.kernel

    @property
    def q(self) -> np.ndarray:
        """The joint configuration ``(n,)`` (unwrapped; read-only: ``reset(options={"q0":
        ...})`` sets it)."""
        return self.core.q[0]

    @property
    def x(self) -> np.ndarray:
        """The task position ``k(q)`` ``(goal_dim,)``."""
        return self.core.x[0]

    @property
    def goal(self) -> np.ndarray | None:
        """The episode's goal ``(goal_dim,)``, None before the first goal."""
        goal = self.core.goal[0]
        return None if np.isnan(goal[0]) else goal

    def _check_render(self, render_mode: str | None, width: int, height: int) -> tuple[int, int]:
        """Check the render arguments and set the instance's ``metadata`` to this machine's
        render modes (:func:`render_modes`); the frame size ``(width, height)``."""
        modes = render_modes()
        # the instance's own metadata (the class's lists every mode the env implements)
        self.metadata = {**type(self).metadata, "render_modes": modes}  # type: ignore[misc]
        if render_mode == "human" and "human" not in modes:
            raise InvalidInputError(
                '`render_mode` "human" needs a display (DISPLAY or WAYLAND_DISPLAY); headless, '
                'use render_mode="rgb_array" with MUJOCO_GL=egl'
            )
        return check_render(render_mode, width, height, tuple(modes))

    def move(self, q: np.ndarray, action: np.ndarray) -> np.ndarray:
        """The configurations ``(N, n)`` after the checked, clipped actions ``(N, n or m)`` from
        ``q`` (:meth:`ReachCore.move`)."""
        return self.core.move(q, action)

    # -- gymnasium API ------------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Any, dict[str, Any]]:
        """Start an episode; ``options`` may hold ``q0`` (n,) and ``goal`` (m,) (no other key).

        Everything is validated before the env changes: a raise leaves the robot, goal,
        generator and trail as they were, but ends the episode: ``step()`` raises
        ``ResetNeeded`` until a reset succeeds (a ``TimeLimit`` around the env has already
        zeroed its step counter, so the old episode cannot go on).
        """
        self._started = False  # until this reset succeeds
        seed = check_seed(seed)
        opts = check_options(options, RESET_OPTIONS)
        q0, goal = check_task_options(self.robot, self.layout.task_high, opts)
        core = self.core
        if goal is None and core.missing_goal(0):
            raise InvalidInputError('goal_mode="fixed" needs reset(options={"goal": ...})')
        out = (core.q.copy(), core.x.copy(), core.goal.copy())
        with rng_rollback(self):
            super().reset(seed=seed)
            rows = (None if q0 is None else q0[None], None if goal is None else goal[None])
            core.draw_row(0, self.np_random, *rows, out)
        core.q, core.x, core.goal = out
        self._started = True
        self.trail.clear()
        self.trail.append(self.q.copy())
        obs, dist = core.observe()
        obs = self._single(obs)
        _, info = self._reward_info(obs, float(dist[0]))
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: ArrayLike) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        """Apply the action (``control``'s rule); return obs, reward, terminated, False, info."""
        if not self._started:
            raise gym.error.ResetNeeded(
                "call reset() before step() (and after a reset that raised)"
            )
        core = self.core
        stepped = core.step(action, self._action_shape)
        if self.render_mode is not None:
            self.trail.append(core.q[0].copy())
        if stepped is None:
            obs, dists = core.observe()
            obs, dist = self._single(obs), float(dists[0])
        else:
            obs, dist = stepped
        reward, info = self._reward_info(obs, dist)
        if self.render_mode == "human":
            self.render()
        return obs, reward, bool(info["is_success"]), False, info

    def _single(self, obs: Any) -> Any:
        """The observation of the core's one task (a row, or a dict of rows)."""
        if self.goal_conditioned:
            return {key: value[0] for key, value in obs.items()}
        return obs[0]

    def _reward_info(self, obs: Any, dist: float) -> tuple[float, dict[str, Any]]:
        """The reward and info of the current state, with distance ``dist``."""
        info = {"distance": dist, "is_success": dist <= self.tolerance, "q": self.core.q[0].copy()}
        if self.goal_conditioned:
            reward = float(self.goal_reward(obs["achieved_goal"], obs["desired_goal"], info))
        else:
            reward = step_reward(dist, self.tolerance, self.reward_type)
        return reward, info

    def goal_reward(
        self, achieved_goal: ArrayLike, desired_goal: ArrayLike, info: Any
    ) -> np.ndarray:
        """Vectorised reward for (relabelled) goals ``(..., m)`` -> ``(...)``.

        With ``goal_conditioned=True`` this is also ``compute_reward`` (what SB3's HER calls).
        The goals must be finite, within ``+-1e9`` and broadcast; ``info`` is not read.
        """
        return self.core.goal_reward(achieved_goal, desired_goal)

    # -- rendering ----------------------------------------------------------------------------

    def _render_state(self) -> tuple[np.ndarray, np.ndarray, Any]:
        return self.q, self.x if self.goal is None else self.goal, self.trail


def check_controller(controller: object) -> str:
    """A method name of :data:`jacobian_ik.solvers.METHODS` for ``controller``."""
    return check_choice("controller", controller, tuple(METHODS))


def make_reach(
    robot: str | os.PathLike[str] = DEFAULT_ROBOT,
    site: str | None = None,
    task: str | None = None,
    joints: Any = None,
    **kwargs: Any,
) -> ReachEnv:
    """``jacobian_ik/Reach-v1``: the reach env of a registered robot (by name) or of any serial
    arm of an MJCF file (a path; ``site``, ``task`` and ``joints`` as
    :func:`jacobian_ik.models.load`; its compiled chain, backend ``"chain"``; defaults scaled by
    its reach,
    :func:`jacobian_ik.models.mjcf.reach_defaults_for`). The other options are
    :class:`ReachEnv`'s."""
    target, backend = any_robot(robot, site, task, joints)
    if backend is not None:
        kwargs.setdefault("backend", backend)
    return ReachEnv(robot=target, **kwargs)


def resolve_tolerance(robot: str, tolerance: object) -> float:
    """The success threshold a reach env of ``robot`` uses for ``tolerance`` (None, ``"ik"``,
    ``"rl"`` or a positive number)."""
    return _tolerance(reach_defaults(robot), tolerance)


def _tolerance(defaults: Any, tolerance: object) -> float:
    """The success threshold: a positive number, or a preset of :data:`TOLERANCES`."""
    if tolerance is None:
        return float(defaults.tolerance)
    if isinstance(tolerance, str):
        if check_choice("tolerance", tolerance, TOLERANCES) == "ik":
            return float(defaults.tolerance)
        if defaults.rl_tolerance is None:
            raise InvalidInputError("this robot has no tolerance='rl' preset; pass a number")
        return float(defaults.rl_tolerance)
    return check_positive("tolerance", tolerance)


def _task_step(defaults: Any, m: int, task_step: object, control: str) -> np.ndarray:
    """``dx`` of a full task action ``(m,)``: positive and finite, from ``task_step`` (a number
    or ``m`` numbers) or the robot's default."""
    if task_step is None:
        if defaults.task_step is None:
            if control == "task":
                raise InvalidInputError("this robot has no default task_step; pass task_step")
            return np.ones(m)
        return np.array(defaults.task_step, dtype=float)
    arr = real_copy("task_step", task_step)
    if arr.ndim == 0:
        arr = np.full(m, float(arr))
    if arr.shape != (m,) or not np.all(np.isfinite(arr)) or not np.all(arr > 0):
        raise InvalidInputError(
            f"`task_step` must be a positive number or {m} positive numbers, got {task_step!r}"
        )
    return arr.astype(float)
