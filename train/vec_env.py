"""A Gymnasium vector env behind Stable-Baselines3's ``VecEnv`` interface (:class:`SB3VecEnv`).

SB3 does not take Gymnasium vector envs: it wants ``reset() -> obs``, ``step_async`` /
``step_wait`` with SB3's same-step autoreset (the returned observation of a finished sub-env is
already its next episode's first one, the last one is in ``infos[i]["terminal_observation"]``),
a list of info dicts and ``seed()`` for the next reset. This adapter gives the native vector envs
of this package (one compiled call per step for all sub-envs) to SB3, with the semantics of
``DummyVecEnv([gym.make(id) for _ in range(n)])`` (the tests compare both step by step).

It needs a vector env whose ``reset`` takes ``options={"reset_mask": mask}`` (Gymnasium's
convention, which :class:`jacobian_ik.envs.MethodSelectVectorEnv` and
:class:`jacobian_ik.envs.ReachVectorEnv` follow): a finished sub-env is reset in the same step,
so the vector env's own next-step autoreset never fires.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

__all__ = ["SB3VecEnv", "make_vec"]


def _split(info: dict[str, Any], k: int) -> list[dict[str, Any]]:
    """Gymnasium's batched infos (arrays with ``_key`` masks) as ``k`` dicts."""
    out: list[dict[str, Any]] = [{} for _ in range(k)]
    for key, value in info.items():
        if key.startswith("_"):
            continue
        mask = info.get(f"_{key}", np.ones(k, dtype=bool))
        for i in np.flatnonzero(mask):
            out[i][key] = value[i]
    return out


class SB3VecEnv(VecEnv):
    """SB3's ``VecEnv`` over a Gymnasium ``VectorEnv`` (see the module docstring).

    Args:
        venv: The vector env (its ``reset`` must accept ``options={"reset_mask": ...}``).
    """

    def __init__(self, venv: gym.vector.VectorEnv) -> None:
        self.venv = venv
        super().__init__(venv.num_envs, venv.single_observation_space, venv.single_action_space)
        self.metadata = dict(venv.metadata)
        self._actions: np.ndarray | None = None

    def reset(self) -> np.ndarray:
        """Reset every sub-env (with the seeds of :meth:`seed`, used once)."""
        seeds = self._seeds if any(s is not None for s in self._seeds) else None
        options = self._options[0] if self._options and self._options[0] else None
        if any(opt != self._options[0] for opt in self._options):
            raise ValueError("SB3VecEnv: per-sub-env reset options differ; give one dict")
        obs, info = self.venv.reset(seed=seeds, options=options)  # type: ignore[arg-type]
        self.reset_infos = _split(info, self.num_envs)
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """Step; finished sub-envs are reset at once (their last observation in ``infos``)."""
        obs, reward, terminated, truncated, info = self.venv.step(self._actions)
        dones = np.asarray(terminated | truncated, dtype=bool)
        infos = _split(info, self.num_envs)
        for i, item in enumerate(infos):
            item["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        if dones.any():
            for j in np.flatnonzero(dones):
                infos[j]["terminal_observation"] = obs[j].copy()
            obs, reset_info = self.venv.reset(options={"reset_mask": dones})
            for i, item in enumerate(_split(reset_info, self.num_envs)):
                if dones[i]:
                    self.reset_infos[i] = item
        return obs, np.asarray(reward, dtype=np.float32), dones, infos

    def close(self) -> None:
        self.venv.close()

    def _indices(self, indices: VecEnvIndices) -> Iterable[int]:
        return self._get_indices(indices)

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        """The vector env's attribute, once per requested sub-env (they share it)."""
        value = getattr(self.venv.unwrapped, attr_name)
        return [value for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        """Set an attribute of the vector env (shared by all sub-envs)."""
        setattr(self.venv.unwrapped, attr_name, value)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        """Call a method of the vector env once per requested sub-env."""
        method = getattr(self.venv.unwrapped, method_name)
        return [method(*method_args, **kwargs) for _ in self._indices(indices)]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        """Sub-envs are not Gymnasium-wrapped (use SB3's ``VecMonitor`` for episode stats)."""
        return [False for _ in self._indices(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [None for _ in range(self.num_envs)]


def make_vec(env_id: str, n_envs: int, seed: int, env_kwargs: dict[str, Any]) -> VecEnv:
    """``VecMonitor(SB3VecEnv(gym.make_vec(env_id, n_envs, "vector_entry_point")))``, seeded
    as SB3's ``make_vec_env(env_id, n_envs, seed=seed)`` seeds its DummyVecEnv (``seed + i``)."""
    from stable_baselines3.common.vec_env import VecMonitor

    venv = gym.make_vec(env_id, n_envs, vectorization_mode="vector_entry_point", **env_kwargs)
    env = VecMonitor(SB3VecEnv(venv))
    env.seed(seed)
    return env
