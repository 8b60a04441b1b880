"""Pools of arms: what the universal gate trains on and what it is tested on.

A :class:`Pool` names the arms one selector is trained across (``train --pool``, ``sweep
--pool``) and the arms held out from training and from every choice made on validation tasks
(the kept snapshot, the shipped seed, the distilled tree), kept for testing only. The distilled
rule's decision budget covers every arm, the held-out ones too (one rule must fit them all:
:func:`jacobian_ik.train.distill.pool_budget`).
Every arm of a pool runs the selector env with the robot-agnostic observation
(``observation="agnostic"``, :class:`jacobian_ik.envs.AgnosticLayout`), whose size does not
depend on the arm, so one policy acts on all of them.

:data:`UNIVERSAL_POOL` (``--pool universal``) is the shipped universal gate's:

* trained on the paper's four robots (their own selector tasks: planar position, PUMA and SCARA
  as their per-robot ids) and the example arms ``arm6`` (UR5 DH), ``arm7`` (Panda DH),
  ``ur5e``, ``panda`` and ``iiwa14`` on position tasks;
* held out: ``gen3`` (Kinova Gen3, 7 joints, four of them continuous) and ``youbot`` (KUKA
  youBot, 5 joints), the two example arms with no near-twin among the training arms. They were
  chosen before any universal training ran.

Pose tasks are not in the pool: the pose error adds metres and radians, so no observation of it
is free of the arm's size, and the transpose solves only 44-62 % of the example arms' pose tasks
within the budget (docs/selector.md). Example arms are files of ``models/examples/`` (shipped in
the package).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..models import InvalidInputError
from ..models.registry import BUILTIN

__all__ = [
    "POOLS",
    "POOL_OBSERVATION",
    "UNIVERSAL_POOL",
    "Arm",
    "Pool",
    "arm_env_kwargs",
    "pool_of",
]

#: The package folder (that holds ``models/examples/``).
_ROOT = Path(__file__).resolve().parents[1]

#: The observation every arm of a pool runs on.
POOL_OBSERVATION = "agnostic"


@dataclass(frozen=True)
class Arm:
    """One arm of a pool.

    Attributes:
        name: Its short name (the tables' rows).
        robot: A registered robot name, or a model file's path relative to the package folder
            (``models/examples/ur5e.xml``).
        site: The file arm's end-effector site (None: its only one).
        task: ``"position"`` or ``"pose"`` (a file arm; None: position), or a registered
            robot's task variant (None: its own).
    """

    name: str
    robot: str
    site: str | None = None
    task: str | None = None

    @property
    def is_file(self) -> bool:
        """Whether the arm is a model file's (else a registered robot)."""
        return "/" in self.robot

    @property
    def source(self) -> str | Path:
        """What the env is built from: the name, or the file's absolute path."""
        return _ROOT / self.robot if self.is_file else self.robot

    def env_kwargs(self, extra: dict[str, Any] | None = None) -> tuple[dict[str, Any], int]:
        """The arm's selector env options (``extra`` on top, the agnostic observation) and its
        iteration budget (:func:`arm_env_kwargs`)."""
        kwargs = {**(extra or {}), "observation": POOL_OBSERVATION}
        return arm_env_kwargs(self.source, kwargs, self.site, self.task)

    def cli(self) -> str:
        """How ``evaluate-selector`` names the arm (``--robot R`` or ``--mjcf F --site S``)."""
        if not self.is_file:
            return f"--robot {self.robot}"
        site = f" --site {self.site}" if self.site else ""
        return f"--mjcf {self.robot}{site}" + (f" --task {self.task}" if self.task else "")


@dataclass(frozen=True)
class Pool:
    """Arms to train one selector across, and arms held out for testing only.

    Attributes:
        name: The pool's name (``--pool NAME``; the shipped gate's folder).
        train: The training arms (validation tasks, the kept snapshot and every choice are
            theirs too).
        held_out: Arms for testing only.
    """

    name: str
    train: tuple[Arm, ...]
    held_out: tuple[Arm, ...] = ()

    def __post_init__(self) -> None:
        names = [a.name for a in (*self.train, *self.held_out)]
        if len(set(names)) != len(names):
            raise InvalidInputError(f"pool {self.name!r}: an arm is named twice in {names}")
        if not self.train:
            raise InvalidInputError(f"pool {self.name!r}: no training arm")

    @property
    def arms(self) -> tuple[Arm, ...]:
        """Every arm: the training ones, then the held-out ones."""
        return (*self.train, *self.held_out)

    def arm(self, name: str) -> Arm:
        """The arm called ``name``; InvalidInputError naming the pool's arms."""
        for arm in self.arms:
            if arm.name == name:
                return arm
        known = ", ".join(a.name for a in self.arms)
        raise InvalidInputError(f"pool {self.name!r} has no arm {name!r}; its arms: {known}")


def _file(name: str) -> Arm:
    return Arm(name, f"models/examples/{name}.xml", "flange" if name == "arm7" else "tool")


#: The universal gate's pool (see the module docstring).
UNIVERSAL_POOL = Pool(
    "universal",
    train=(
        *(Arm(name, name) for name in BUILTIN),  # the paper's four robots
        *(_file(name) for name in ("arm6", "arm7", "ur5e", "panda", "iiwa14")),
    ),
    held_out=(_file("gen3"), _file("youbot")),
)

#: The pools, by name (``--pool``).
POOLS: dict[str, Pool] = {UNIVERSAL_POOL.name: UNIVERSAL_POOL}


def pool_of(name: str) -> Pool:
    """The pool called ``name``; InvalidInputError naming the known pools."""
    if name not in POOLS:
        raise InvalidInputError(f"unknown pool {name!r}; known: {', '.join(POOLS)}")
    return POOLS[name]


def arm_env_kwargs(
    robot: str | os.PathLike[str],
    env_kwargs: Mapping[str, Any] | None = None,
    site: str | None = None,
    task: str | None = None,
    backend: str | None = None,
) -> tuple[dict[str, Any], int]:
    """The :class:`MethodSelectEnv` options of an arm and its iteration budget.

    Args:
        robot: A registered robot name, or the path of an MJCF file (with ``site``, ``task``
            and ``backend`` as :func:`jacobian_ik.envs.select.env.make_select` takes them).
        env_kwargs: Further env options (a model's training config).
        site: The file arm's end-effector site (default: its only one).
        task: ``"position"`` or ``"pose"`` (a file arm; default position).
        backend: The kinematics (a file arm: ``"chain"``, its default, or ``"mujoco"``); None:
            ``env_kwargs``' or the env's default.

    Returns:
        The options (``robot`` a name or a :class:`~jacobian_ik.models.RobotSpec`) and
        ``max_episode_steps`` of the arm's selector defaults.
    """
    from ..envs.common.defaults import any_robot, select_defaults  # (not at the CLI's start)

    target, default_backend = any_robot(robot, site, task, None)
    kwargs = dict(env_kwargs or {})
    chosen = backend or kwargs.get("backend") or default_backend
    if chosen is not None:
        kwargs["backend"] = chosen
    kwargs["robot"] = target
    return kwargs, select_defaults(target).max_episode_steps
