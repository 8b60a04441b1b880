"""Wrappers that put the scripted policy's method into ``info["method"]``.

A policy does not write into the env it drives: what steps the env decides what its ``info``
reports. Wrap the env in :class:`RecordMethod` (or a native vector env in
:class:`VectorRecordMethod`) with the policy's label:

>>> import gymnasium as gym, jacobian_ik.envs
>>> from jacobian_ik.envs import JacobianPolicy, RecordMethod
>>> env = gym.make("jacobian_ik/Reach-Puma-v0")
>>> policy = JacobianPolicy(env, "mlm")
>>> env = RecordMethod(env, policy.label)
>>> obs, info = env.reset(seed=0)
>>> info["method"]
'mlm'

For an SB3 VecEnv, wrap each sub-env: ``make_vec_env(id, wrapper_class=RecordMethod,
wrapper_kwargs={"method": policy.label})``.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import VectorEnv, VectorWrapper

__all__ = ["RecordMethod", "VectorRecordMethod"]


class RecordMethod(gym.Wrapper):
    """Add ``info["method"] = method`` to the infos of ``reset`` and ``step``.

    Observations, rewards and episode ends pass through unchanged.

    Args:
        env: The env driven by the policy.
        method: What to report, e.g. :attr:`jacobian_ik.envs.JacobianPolicy.label`.
    """

    def __init__(self, env: gym.Env, method: str) -> None:
        super().__init__(env)
        self.method = str(method)

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        """Reset the env; its info gains ``method``."""
        obs, info = self.env.reset(**kwargs)
        return obs, {**info, "method": self.method}

    def step(self, action: Any) -> tuple[Any, Any, bool, bool, dict[str, Any]]:
        """Step the env; its info gains ``method``."""
        obs, reward, terminated, truncated, info = self.env.step(action)
        return obs, reward, terminated, truncated, {**info, "method": self.method}


class VectorRecordMethod(VectorWrapper):
    """Add ``infos["method"]`` (one entry per sub-env, object dtype) and its ``_method`` mask.

    Args:
        env: The vector env driven by the policy.
        method: What to report, e.g. :attr:`jacobian_ik.envs.JacobianPolicy.label`.
    """

    def __init__(self, env: VectorEnv, method: str) -> None:
        super().__init__(env)
        self.method = str(method)

    def _add(self, infos: dict[str, Any]) -> dict[str, Any]:
        k = self.num_envs
        extra = {"method": np.full(k, self.method, dtype=object), "_method": np.ones(k, bool)}
        return {**infos, **extra}

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        """Reset the env; its infos gain ``method``."""
        obs, infos = self.env.reset(**kwargs)
        return obs, self._add(infos)

    def step(self, actions: Any) -> tuple[Any, Any, Any, Any, dict[str, Any]]:
        """Step the env; its infos gain ``method``."""
        obs, rewards, terminated, truncated, infos = self.env.step(actions)
        return obs, rewards, terminated, truncated, self._add(infos)
