"""The static description of a robot: one frozen :class:`RobotSpec` per robot folder.

A robot is one folder under ``models/`` (MJCF, scene, kinematics and this spec); the registry
(:mod:`jacobian_ik.models.registry`) lists the folders. Every number about a robot is typed once,
in its spec: joint limits, the home pose, the link parameters its kinematics read, the reach and
selector env defaults, and the paper's goal grid where it has one. The MJCF repeats the
geometry for MuJoCo; ``tests/test_models.py`` checks it against the spec.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from .errors import InvalidInputError

if TYPE_CHECKING:
    import mujoco

    from .robot import Robot

__all__ = ["ReachDefaults", "RobotSpec", "SelectDefaults", "TaskRow"]


@dataclass(frozen=True)
class TaskRow:
    """One task coordinate, as the MuJoCo backend reads it off the end-effector site.

    Attributes:
        name: Coordinate name, e.g. ``"x"`` or ``"theta"``.
        kind: ``"pos"`` for a Cartesian position [m], ``"rotvec"`` for a component of the
            world-frame rotation error of a full-pose task [rad] (the goal then holds the unit
            quaternion (w, x, y, z) after the position: see :attr:`Robot.goal_dim`), or
            ``"rot"`` for the rotation angle
            about a world axis [rad].
        axis: World axis index, 0 = x, 1 = y, 2 = z.
    """

    name: str
    kind: str
    axis: int


@dataclass(frozen=True)
class ReachDefaults:
    """Per-robot defaults of a reach task (``jacobian_ik/Reach-*``).

    Attributes:
        step_size: Joint step bound per env step [rad or m]; ``dq = step_size * action``.
        tolerance: Success when the task distance ``|e|`` is at most this [task units].
        goal_distance: Random goals lie at a task distance in ``[low, high]`` from the start.
        goal_spread: Random goal configurations lie within this of the start, per joint [rad, m].
        max_episode_steps: Episode limit (TimeLimit truncation).
        workspace: Bound on ``|x_i|`` of the positional task coordinates [m] (observation bounds).
        task_step: ``control="task"``: the task-space displacement of a full action, per task
            coordinate [m or rad]; ``dx = task_step * action`` (None: the robot has no task
            control default, pass ``task_step``).
        rl_tolerance: ``tolerance="rl"``: the success threshold for RL, about the reach of one
            action (as Fetch's and panda-gym's 5 cm at 5 cm per step) [task units] (None: no
            RL preset).
        rl_episode_steps: The episode length of the RL baselines (``jacobian-ik train-reach``'s
            default ``--episode-steps``): the shortest of 50, 100, 150 and 200 steps at which the
            scripted straight-line task policy reaches >= 99 % of goals at ``rl_tolerance``
            (tested; as Fetch's and panda-gym's 50 steps where that suffices) so that the limit
            caps no policy by more than a point (None: 50).
    """

    step_size: float
    tolerance: float
    goal_distance: tuple[float, float]
    goal_spread: float
    max_episode_steps: int
    workspace: float
    task_step: tuple[float, ...] | None = None
    rl_tolerance: float | None = None
    rl_episode_steps: int | None = None


@dataclass(frozen=True)
class SelectDefaults:
    """Per-robot defaults of the selector env (task sampling is that of the reach env).

    Attributes:
        step: Bound ``h`` on the predicted task motion ``|xi u|`` per iteration [task units].
        tolerance: Success when ``|e| <= tolerance`` [task units].
        max_episode_steps: Iteration budget (TimeLimit truncation).
        learning_rate: PPO's learning rate for this robot's selector (``jacobian-ik train``),
            where one was chosen for it on validation tasks; None: training's default (1e-4).
    """

    step: float
    tolerance: float
    max_episode_steps: int
    learning_rate: float | None = None


#: A goal grid of the paper (eqs 22-24): ``grid(radius, step, angle_scale) -> (G, m)``.
GoalGrid = Callable[[float, float, float], np.ndarray]


@dataclass(frozen=True)
class RobotSpec:
    """Static description of one manipulator.

    Attributes:
        name: Registry name, lower case (the env ids capitalise it: ``Reach-Puma-v0``).
        title: Human-readable name.
        equation: The paper's equation number of its forward kinematics ("" if none).
        joint_types: ``"revolute"`` or ``"prismatic"`` per joint.
        lower: Lower joint limits [rad or m]; ``-pi`` where the robot sets none.
        upper: Upper joint limits [rad or m]; ``+pi`` where the robot sets none.
        limited: True for joints whose range is restricted.
        task: The task coordinates, in order (the default task variant).
        home: The ``home`` keyframe configuration.
        package: Package holding the MJCF files (the robot's folder).
        xml: File name of the robot's MJCF inside ``package``.
        site: Name of the end-effector site in the MJCF.
        params: The link parameters the analytic kinematics read [m] (typed only here).
        analytic: The analytic kinematics class (constructed with the spec), or None.
        compiled: Dotted name of the module whose ``kernel(robot)`` gives the compiled
            kinematics, or None.
        tasks: Named task variants (the first is the default); empty for a single task.
        task_name: Name of the variant in ``task`` ("" for a robot with one task).
        reach: Defaults of the reach env.
        select: Defaults of the method-selector env.
        goal_grid: The paper's goal offsets for Tables 2-4 (eqs 22-24), or None.
        joints: The moving joints by name, for a robot loaded from an MJCF file whose model
            has others (held at ``qpos0``); empty: every joint of the model moves.
        model: The compiled :class:`mujoco.MjModel` of a robot loaded from a file (the MuJoCo
            kinematics and the envs use it; the file is not read again), or None: the model is
            compiled from :meth:`xml_path`. Not compared; pickled with the spec.
        wraps: Whether the solver treats a limited hinge whose range is wider than a turn
            modulo 2 pi (:mod:`jacobian_ik.solvers.limits`): True for an arm loaded from a file,
            False for the paper's robots (so the PUMA's +-266 deg wrist blocks at its limits as
            in the paper and every reproduced number stays as it was).
        scene: The render scene of a robot loaded from a file (its model with a light and the
            goal marker, a mocap body ``goal``), or None: the envs build it from the file.
    """

    name: str
    title: str
    equation: str
    joint_types: tuple[str, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]
    limited: tuple[bool, ...]
    task: tuple[TaskRow, ...]
    home: tuple[float, ...]
    package: str
    xml: str
    site: str = "end_effector"
    params: Mapping[str, float] = field(default_factory=dict)
    analytic: Callable[[RobotSpec], Robot] | None = None
    compiled: str | None = None
    tasks: Mapping[str, tuple[TaskRow, ...]] = field(default_factory=dict)
    task_name: str = ""
    reach: ReachDefaults | None = None
    select: SelectDefaults | None = None
    goal_grid: GoalGrid | None = None
    joints: tuple[str, ...] = ()
    model: mujoco.MjModel | None = field(default=None, compare=False, repr=False)
    scene: mujoco.MjModel | None = field(default=None, compare=False, repr=False)
    wraps: bool = False

    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joint_types)

    @property
    def m(self) -> int:
        """Number of task coordinates."""
        return len(self.task)

    def xml_path(self, scene: bool = False) -> Path:
        """Path of the robot's MJCF (or of its ``scene.xml`` when ``scene``); a robot loaded
        from a file (no ``package``) has ``xml`` as its path and no scene of its own."""
        if not self.package:
            return Path(self.xml)
        ref = resources.files(self.package).joinpath("scene.xml" if scene else self.xml)
        return Path(str(ref))

    def with_task(self, task: str | None) -> RobotSpec:
        """This spec with task variant ``task`` (None: the default variant).

        Raises:
            InvalidInputError: ``task`` is not one of :attr:`tasks`.
        """
        if task is None or task == self.task_name:
            return self
        if not self.tasks:
            raise InvalidInputError(
                f"`task` is not an option of {self.name!r}: it has one task "
                f"({', '.join(r.name for r in self.task)})"
            )
        if task not in self.tasks:
            raise InvalidInputError(
                f"unknown task {task!r} for {self.name!r}; known: {', '.join(self.tasks)}"
            )
        return dataclasses.replace(self, task=self.tasks[task], task_name=task)
