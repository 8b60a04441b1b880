"""The paper's Jacobian methods as scripted policies with Stable-Baselines3's ``predict``."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import ArrayLike

from ...models import InvalidInputError, Robot
from ...solvers import adaptive_damping, get_method, limited_direction, step_coefficient
from ..common.checks import (
    check_alpha,
    check_dict_observation,
    check_observation,
    check_positive,
)

__all__ = ["JacobianPolicy", "jacobian_step"]

#: A limited joint within this of a limit counts as at the limit (observations are float32).
LIMIT_ATOL = 1e-5


def jacobian_step(
    robot: Robot,
    q: np.ndarray,
    e: np.ndarray,
    method: str,
    step_size: float,
    alpha: str | float = "a1",
    damping: float | None = None,
) -> np.ndarray:
    """Actions ``(N, n)`` in [-1, 1] of one Jacobian step ``dq = xi J^T B e`` (eq 16).

    ``xi`` is the solver's full step (:func:`jacobian_ik.solvers.step_coefficient` with
    ``step=None``: the method's natural scale, capped by the minimiser ``xi*`` of the linearised
    error, so a goal closer than one step is not overshot), then shrunk so that the largest joint
    step is at most ``step_size``: ``action = dq / step_size`` with ``max |action| <= 1`` (the
    infinity norm matches the action box, so a bounded step uses the box fully). Joints at a limit
    that the step would push further are locked (their Jacobian column zeroed, the direction
    recomputed), as in :func:`jacobian_ik.solvers.solve`.

    Args:
        robot: Kinematics.
        q: Configurations ``(N, n)``.
        e: Task errors ``(N, m)``.
        method: A method of :data:`jacobian_ik.solvers.METHODS`.
        step_size: The env's joint step bound.
        alpha: ``"a1"``..``"a5"`` or a number (approx1/approx2).
        damping: lambda of levenberg/lm; None: error-scaled ``0.1 |e|^2`` (as ``solve()``).
    """
    meth = get_method(method)
    J = robot.jacobian(q)  # (N, m, n)
    lam = adaptive_damping(np.linalg.norm(e, axis=-1)) if damping is None else damping
    mm, ok, d, u, _ = limited_direction(meth, robot, q, J, e, alpha, lam, atol=LIMIT_ATOL)
    xi = step_coefficient(e, d, u, meth.scale(mm, alpha), None, "joint")
    dq = np.where(ok[:, None], xi[:, None] * d, 0.0)
    big = np.max(np.abs(dq), axis=-1)
    shrink = np.where(big > step_size, step_size / np.maximum(big, 1e-300), 1.0)
    return np.clip(dq * shrink[:, None] / step_size, -1.0, 1.0)


def _env_attr(env: Any, name: str) -> Any:
    """Read attribute ``name`` of a reach env (wrapped or not) or of a vector env's first env."""
    if isinstance(env, gym.Env):  # an env or a wrapper of one
        try:
            return env.get_wrapper_attr(name)
        except AttributeError:
            pass
    else:
        base = getattr(env, "unwrapped", env)  # the native vector env, wrapped or not
        if hasattr(base, name):
            return getattr(base, name)
        if hasattr(env, "get_attr"):
            try:  # Stable-Baselines3 VecEnv
                return env.get_attr(name, indices=[0])[0]
            except TypeError:  # gymnasium VectorEnv of single envs
                return env.get_attr(name)[0]
    raise InvalidInputError(f"{env!r} is not a jacobian_ik reach environment (no {name!r})")


def _env_attr_or(env: Any, name: str, default: Any) -> Any:
    """:func:`_env_attr`, or ``default`` where the env has no such attribute."""
    try:
        return _env_attr(env, name)
    except InvalidInputError:
        return default


class JacobianPolicy:
    """A scripted policy: one step of a Jacobian IK method per env step.

    The policy is a function of the observation alone: it reads ``q`` (cos/sin of the revolute
    joints, the raw limited joints) and the task error from the observation
    (:meth:`jacobian_ik.envs.ObsLayout.decode`), so it runs on single envs, Gymnasium
    vector envs and SB3 VecEnvs, and inside
    :func:`stable_baselines3.common.evaluation.evaluate_policy`. On construction it only reads
    the env (robot, backend, step size); it never writes into it. To have ``info["method"]``,
    wrap the env in :class:`jacobian_ik.envs.RecordMethod` with :attr:`label`.

    >>> import gymnasium as gym, jacobian_ik.envs
    >>> env = gym.make("jacobian_ik/Reach-Puma-v0")
    >>> policy = JacobianPolicy(env, "pinv")
    >>> obs, _ = env.reset(seed=0)
    >>> action, _ = policy.predict(obs)

    Args:
        env: A reach env (``gym.make`` of a ``jacobian_ik/Reach-*`` id), its vector version,
            or an SB3 VecEnv of them.
        method: One of :data:`jacobian_ik.solvers.METHODS`.
        alpha: ``"a1"``..``"a5"`` or a positive number, approx1/approx2 only (default ``"a1"``).
        damping: lambda of levenberg/lm (default: error-scaled, ``0.1 |e|^2``, as ``solve()``).
    """

    def __init__(
        self,
        env: Any,
        method: str = "mlm",
        alpha: str | float | None = None,
        damping: float | None = None,
    ) -> None:
        meth = get_method(method)
        if alpha is not None and not meth.uses_alpha:
            raise InvalidInputError(f"`alpha` applies to approx1/approx2 only, not {method!r}")
        self.method = method
        self.alpha: str | float = "a1" if alpha is None else check_alpha(alpha)
        self.damping = None if damping is None else check_positive("damping", damping)
        control = _env_attr_or(env, "control", "joint")
        if control != "joint":
            raise InvalidInputError(
                "a scripted Jacobian policy acts in joint space; this env has control="
                f"{control!r} (there the env's `controller` is the Jacobian method)"
            )
        self.robot = _env_attr(env, "robot")  # the env's own kinematics (any robot, any file)
        self.step_size = float(_env_attr(env, "step_size"))
        self.layout = _env_attr(env, "layout")
        #: The method as reported: its name, with alpha for approx1/approx2 (``"approx1(a1)"``).
        self.label = method if not meth.uses_alpha else f"{method}({self.alpha})"

    def __repr__(self) -> str:
        return f"JacobianPolicy({self.robot.name!r}, {self.label!r})"

    def _check_observation(self, observation: Any) -> np.ndarray | dict[str, Any]:
        """The observation validated and as float64 (flat or goal-conditioned dict)."""
        lay = self.layout
        if isinstance(observation, Mapping):
            sizes = {"observation": lay.n_joint, "achieved_goal": lay.robot.goal_dim}
            sizes["desired_goal"] = lay.robot.goal_dim
            return check_dict_observation(observation, sizes)
        return check_observation("observation", observation, lay.size)

    def predict(
        self,
        observation: ArrayLike | dict[str, ArrayLike],
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Action(s) for observation(s), SB3 style: returns ``(action, state)``.

        The observation is validated first (real, finite, within ``+-1e9``, shape
        ``(..., size)``, or a dict with exactly the goal-conditioned keys), else
        :class:`jacobian_ik.models.InvalidInputError`; any accepted observation gives finite
        actions.

        Args:
            observation: One observation or a batch (flat or dict).
            state: Passed through (the policy is memoryless).
            episode_start: Ignored.
            deterministic: Ignored (the policy is deterministic).

        Returns:
            float32 actions ``(..., n)`` in [-1, 1] and ``state``.
        """
        q, e = self.layout.decode(self._check_observation(observation))
        lead = q.shape[:-1]
        act = jacobian_step(
            self.robot,
            q.reshape(-1, self.robot.n),
            e.reshape(-1, self.robot.m),
            self.method,
            self.step_size,
            self.alpha,
            self.damping,
        )
        return act.reshape(*lead, self.robot.n).astype(np.float32), state
