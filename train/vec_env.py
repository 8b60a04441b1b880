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

__all__ = ["PooledVecEnv", "SB3VecEnv", "make_pool_vec", "make_vec"]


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


class PooledVecEnv(VecEnv):
    """Several SB3 ``VecEnv`` side by side as one (the arms of a pool): sub-env ``j`` of part
    ``p`` is sub-env ``offset[p] + j``. Every part must have the same spaces (the selector's
    robot-agnostic observation and the same methods, on any arm).

    ``seed(s)`` seeds sub-env ``i`` of the whole with ``s + i``, so the pool replays
    ``DummyVecEnv`` of the same single envs in the same order (the tests compare both).

    Args:
        parts: The vector envs (e.g. :class:`SB3VecEnv` of each arm's native vector env).
    """

    def __init__(self, parts: Sequence[VecEnv]) -> None:
        if not parts:
            raise ValueError("PooledVecEnv: no part")
        first = parts[0]
        for i, part in enumerate(parts[1:], 1):
            if part.observation_space != first.observation_space:
                raise ValueError(
                    f"PooledVecEnv: part {i} observes {part.observation_space}, part 0 "
                    f"{first.observation_space} (a pool needs one observation for every arm)"
                )
            if part.action_space != first.action_space:
                raise ValueError(f"PooledVecEnv: part {i} has another action space")
        self.parts = list(parts)
        self.offsets = np.cumsum([0] + [p.num_envs for p in parts])
        super().__init__(int(self.offsets[-1]), first.observation_space, first.action_space)
        self.metadata = dict(first.metadata)

    def _slices(self) -> list[slice]:
        return [slice(a, b) for a, b in zip(self.offsets[:-1], self.offsets[1:], strict=True)]

    def reset(self) -> np.ndarray:
        """Reset every part (with the seeds of :meth:`seed`, used once)."""
        obs: list[np.ndarray] = []
        infos: list[dict[str, Any]] = []
        for part, sl in zip(self.parts, self._slices(), strict=True):
            part._seeds = list(self._seeds[sl])
            part._options = list(self._options[sl])
            obs.append(np.asarray(part.reset()))
            infos += part.reset_infos
        self.reset_infos = infos
        self._reset_seeds()
        self._reset_options()
        return np.concatenate(obs)

    def step_async(self, actions: np.ndarray) -> None:
        for part, sl in zip(self.parts, self._slices(), strict=True):
            part.step_async(actions[sl])

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        obs: list[np.ndarray] = []
        rewards, dones, infos = [], [], []
        for i, part in enumerate(self.parts):
            o, r, d, info = part.step_wait()
            obs.append(np.asarray(o))
            rewards.append(r)
            dones.append(d)
            infos += info
            for j, item in enumerate(part.reset_infos):
                if d[j]:
                    self.reset_infos[self.offsets[i] + j] = item
        return np.concatenate(obs), np.concatenate(rewards), np.concatenate(dones), infos

    def close(self) -> None:
        for part in self.parts:
            part.close()

    def _where(self, indices: VecEnvIndices) -> list[tuple[int, int]]:
        """(part, index within it) of each requested sub-env."""
        out = []
        for i in self._get_indices(indices):
            p = int(np.searchsorted(self.offsets, i, side="right")) - 1
            out.append((p, i - int(self.offsets[p])))
        return out

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return [self.parts[p].get_attr(attr_name, j)[0] for p, j in self._where(indices)]

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for p, j in self._where(indices):
            self.parts[p].set_attr(attr_name, value, j)

    def env_method(
        self, method_name: str, *method_args: Any, indices: VecEnvIndices = None, **kwargs: Any
    ) -> list[Any]:
        return [
            self.parts[p].env_method(method_name, *method_args, indices=j, **kwargs)[0]
            for p, j in self._where(indices)
        ]

    def env_is_wrapped(
        self, wrapper_class: type[gym.Wrapper], indices: VecEnvIndices = None
    ) -> list[bool]:
        return [self.parts[p].env_is_wrapped(wrapper_class, j)[0] for p, j in self._where(indices)]

    def get_images(self) -> Sequence[np.ndarray | None]:
        return [image for part in self.parts for image in part.get_images()]


def make_pool_vec(
    arms: Sequence[tuple[dict[str, Any], int]], n_envs: int, seed: int, native: bool = True
) -> VecEnv:
    """``VecMonitor`` over ``n_envs`` selector envs of each arm, side by side
    (:class:`PooledVecEnv`), seeded ``seed + i`` over the whole (arm ``a``'s sub-env ``j`` is
    ``i = a n_envs + j``).

    Args:
        arms: Each arm's :class:`~jacobian_ik.envs.MethodSelectEnv` options and its episode
            budget (``max_episode_steps``).
        n_envs: Sub-envs per arm.
        seed: The first sub-env's seed.
        native: Each arm's native vector env (one compiled call per step); False: SB3's
            ``DummyVecEnv`` of single envs in ``TimeLimit``, the same episodes.
    """
    from stable_baselines3.common.vec_env import DummyVecEnv, VecMonitor

    from ..envs import MethodSelectEnv, MethodSelectVectorEnv

    if native:
        parts: list[VecEnv] = [
            SB3VecEnv(MethodSelectVectorEnv(n_envs, max_episode_steps=limit, **kwargs))
            for kwargs, limit in arms
        ]
        env: VecEnv = PooledVecEnv(parts)
    else:

        def single(kwargs: dict[str, Any], limit: int) -> Any:
            return lambda: gym.wrappers.TimeLimit(MethodSelectEnv(**kwargs), limit)

        env = DummyVecEnv([single(kw, limit) for kw, limit in arms for _ in range(n_envs)])
    env = VecMonitor(env)
    env.seed(seed)
    return env
