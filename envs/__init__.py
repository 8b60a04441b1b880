"""Gymnasium reach environments for the paper's manipulators, and scripted Jacobian policies.

Importing this module registers, for every robot of :data:`jacobian_ik.models.ROBOTS`, a reach
env ``jacobian_ik/Reach-<Robot>-v0`` (with ``max_episode_steps`` and a native vector entry point)
and a method-selector env ``jacobian_ik/MethodSelect-<Robot>-v2`` (also a native vector entry point)
(:mod:`jacobian_ik.envs.select.env`, baselines in :mod:`jacobian_ik.envs.select.gates`); ``<Robot>``
is the robot's name capitalised:

>>> import gymnasium as gym
>>> import jacobian_ik.envs
>>> env = gym.make("jacobian_ik/Reach-Puma-v0")
>>> envs = gym.make_vec("jacobian_ik/Reach-Puma-v0", 8, vectorization_mode="vector_entry_point")

Layout: two wings over a common hall. :mod:`.common` holds what both families use (argument
checks, per-robot defaults, sampling, rewards, layout helpers, rendering and its trail, the
engine choice and the lockstep vector-env base); :mod:`.reach` the reach family (its batch
core :class:`ReachCore`, the single and vector envs, the compiled step, the observation layout,
the scripted policies, their wrappers and ``evaluate``); :mod:`.select` the method selector
(:class:`SelectCore`, its envs, kernel, layout and gates). The wings import only
:mod:`.common`, never each other.
"""

from __future__ import annotations

import gymnasium as gym

from ..models import RobotSpec, on_register
from .common.defaults import DEFAULTS, SELECT_DEFAULTS, ReachDefaults, SelectDefaults
from .reach.core import ReachCore, ReachRules
from .reach.env import ReachEnv
from .reach.layout import ObsLayout
from .reach.policy import JacobianPolicy, jacobian_step
from .reach.vector import ReachVectorEnv
from .reach.wrappers import RecordMethod, VectorRecordMethod
from .select.core import SelectCore
from .select.env import MethodSelectEnv
from .select.gates import GATES, GatePolicy
from .select.layout import OBSERVATIONS, AgnosticLayout, SelectLayout
from .select.vector import MethodSelectVectorEnv

__all__ = [
    "ANY_REACH_ID",
    "ANY_SELECT_ID",
    "DEFAULTS",
    "ENV_IDS",
    "GATES",
    "OBSERVATIONS",
    "SELECT_DEFAULTS",
    "SELECT_IDS",
    "VERSIONS",
    "AgnosticLayout",
    "GatePolicy",
    "JacobianPolicy",
    "MethodSelectEnv",
    "MethodSelectVectorEnv",
    "ObsLayout",
    "ReachCore",
    "ReachDefaults",
    "ReachEnv",
    "ReachRules",
    "ReachVectorEnv",
    "RecordMethod",
    "SelectCore",
    "SelectDefaults",
    "SelectLayout",
    "VectorRecordMethod",
    "jacobian_step",
]


#: The current version of each env family (its Version History is in the class docstring).
VERSIONS = {"Reach": 0, "MethodSelect": 2}


def _env_id(task: str, robot: str) -> str:
    """The registered id of ``task`` (``"Reach"``, ``"MethodSelect"``) for ``robot``."""
    return f"jacobian_ik/{task}-{robot.capitalize()}-v{VERSIONS[task]}"


#: Registered reach ids by robot name (every robot of the registry, later ones too).
ENV_IDS: dict[str, str] = {}

#: Registered method-selector ids by robot name.
SELECT_IDS: dict[str, str] = {}


def _register(
    ids: dict[str, str],
    task: str,
    robot: str,
    steps: int,
    entry_point: str,
    vector_entry_point: str | None = None,
) -> None:
    """Register ``jacobian_ik/<task>-<Robot>-v<k>`` once and record it in ``ids``."""
    ids[robot] = _env_id(task, robot)
    if ids[robot] not in gym.registry:
        gym.register(
            id=ids[robot],
            entry_point=entry_point,
            vector_entry_point=vector_entry_point,
            max_episode_steps=steps,
            kwargs={"robot": robot},
        )


def _register_ids(robot: RobotSpec) -> None:
    """Register the reach and selector ids of a robot of the registry (listener)."""
    if robot.reach is not None:
        _register(
            ENV_IDS,
            "Reach",
            robot.name,
            robot.reach.max_episode_steps,
            entry_point="jacobian_ik.envs.reach.env:ReachEnv",
            vector_entry_point="jacobian_ik.envs.reach.vector:ReachVectorEnv",
        )
    if robot.select is not None:
        _register(
            SELECT_IDS,
            "MethodSelect",
            robot.name,
            robot.select.max_episode_steps,
            entry_point="jacobian_ik.envs.select.env:MethodSelectEnv",
            vector_entry_point="jacobian_ik.envs.select.vector:MethodSelectVectorEnv",
        )


on_register(_register_ids)

#: The reach env of any robot: ``gym.make(ANY_REACH_ID, robot=<name or MJCF path>, site=...,
#: task=..., joints=...)`` (:func:`jacobian_ik.envs.reach.env.make_reach`; 200 steps per episode;
#: v1 since 0.4.0: file arms on the compiled chain, wrapping hinges, pose defaults by position
#: reach, :class:`~jacobian_ik.envs.reach.env.ReachEnv`'s Version History).
ANY_REACH_ID = "jacobian_ik/Reach-v1"
if ANY_REACH_ID not in gym.registry:
    gym.register(
        id=ANY_REACH_ID, entry_point="jacobian_ik.envs.reach.env:make_reach", max_episode_steps=200
    )

#: The method-selector env of any robot (:func:`jacobian_ik.envs.select.env.make_select`; 300
#: iterations per episode), with the dynamics of the per-robot ``MethodSelect-<Robot>-v2`` ids;
#: v1 since 0.4.0 (file arms: compiled chain, wrapping hinges, pose defaults by position reach),
#: v2 the ``observation`` option (``"agnostic"``; the default unchanged).
ANY_SELECT_ID = "jacobian_ik/MethodSelect-v2"
if ANY_SELECT_ID not in gym.registry:
    gym.register(
        id=ANY_SELECT_ID,
        entry_point="jacobian_ik.envs.select.env:make_select",
        max_episode_steps=300,
    )
