"""Gymnasium reach environments for the paper's manipulators, and scripted Jacobian policies.

Importing this module registers ``jacobian_ik/Reach-Planar3-v0``, ``-Planar4-v0``,
``-Scara-v0`` and ``-Puma-v0`` (each with ``max_episode_steps`` and a native vector entry point),
and the method-selector envs ``jacobian_ik/MethodSelect-{Planar3,Planar4,Scara,Puma}-v0``
(:mod:`jacobian_ik.envs.select`, baselines in :mod:`jacobian_ik.envs.gates`):

>>> import gymnasium as gym
>>> import jacobian_ik.envs
>>> env = gym.make("jacobian_ik/Reach-Puma-v0")
>>> envs = gym.make_vec("jacobian_ik/Reach-Puma-v0", 8, vectorization_mode="vector_entry_point")
"""

from __future__ import annotations

import gymnasium as gym

from .core import DEFAULTS, ObsLayout, ReachDefaults
from .gates import GATES, GatePolicy
from .policy import JacobianPolicy, jacobian_step
from .reach import ReachEnv
from .select import SELECT_DEFAULTS, MethodSelectEnv, SelectCore, SelectLayout
from .vector import ReachVectorEnv

__all__ = [
    "DEFAULTS",
    "ENV_IDS",
    "GATES",
    "SELECT_DEFAULTS",
    "SELECT_IDS",
    "GatePolicy",
    "JacobianPolicy",
    "MethodSelectEnv",
    "ObsLayout",
    "ReachDefaults",
    "ReachEnv",
    "ReachVectorEnv",
    "SelectCore",
    "SelectLayout",
    "jacobian_step",
]

#: Registered ids by robot name.
ENV_IDS: dict[str, str] = {
    "planar3": "jacobian_ik/Reach-Planar3-v0",
    "planar4": "jacobian_ik/Reach-Planar4-v0",
    "scara": "jacobian_ik/Reach-Scara-v0",
    "puma": "jacobian_ik/Reach-Puma-v0",
}

#: Registered method-selector ids by robot name.
SELECT_IDS: dict[str, str] = {
    name: env_id.replace("Reach-", "MethodSelect-") for name, env_id in ENV_IDS.items()
}

for _robot, _id in SELECT_IDS.items():
    if _id not in gym.registry:
        gym.register(
            id=_id,
            entry_point="jacobian_ik.envs.select:MethodSelectEnv",
            max_episode_steps=SELECT_DEFAULTS[_robot].max_episode_steps,
            kwargs={"robot": _robot},
        )

for _robot, _id in ENV_IDS.items():
    if _id not in gym.registry:
        gym.register(
            id=_id,
            entry_point="jacobian_ik.envs.reach:ReachEnv",
            vector_entry_point="jacobian_ik.envs.vector:ReachVectorEnv",
            max_episode_steps=DEFAULTS[_robot].max_episode_steps,
            kwargs={"robot": _robot},
        )
