"""Helpers shared by the test modules (imported as ``support``: pytest puts ``tests/`` on the
path): both env checkers, counting solved episodes, homogeneous transforms for DH products."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np


def check_both(env: Any) -> None:
    """Gymnasium's and SB3's env checkers on ``env.unwrapped``, every warning an error."""
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)
        sb3_check_env(env.unwrapped, warn=True)


def solved(env: Any, act: Callable[[Any], Any], seeds: Iterable[int]) -> int:
    """Episodes of ``env`` (one per seed, run to their end under ``act``) that terminated."""
    count = 0
    for seed in seeds:
        obs, _ = env.reset(seed=seed)
        done = terminated = False
        while not done:
            obs, _, terminated, truncated, _ = env.step(act(obs))
            done = terminated or truncated
        count += bool(terminated)
    return count


def forget_robot(name: str) -> None:
    """Undo a test's registration of robot ``name``: the registry entry, the envs' id records
    and the Gymnasium ids (``unregister`` alone keeps the ids, as documented)."""
    import sys

    import gymnasium as gym

    from jacobian_ik.models import ROBOTS

    ROBOTS.pop(name, None)
    envs = sys.modules.get("jacobian_ik.envs")
    if envs is not None:
        envs.ENV_IDS.pop(name, None)
        envs.SELECT_IDS.pop(name, None)
    for env_id in [k for k in gym.registry if f"-{name.capitalize()}-" in k]:
        del gym.registry[env_id]


def rz(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def rx(t: float) -> np.ndarray:
    c, s = np.cos(t), np.sin(t)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def tr(x: float, y: float, z: float) -> np.ndarray:
    out = np.eye(4)
    out[:3, 3] = (x, y, z)
    return out
