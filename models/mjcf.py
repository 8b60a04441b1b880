"""Any serial arm from an MJCF file: :func:`load_mjcf` (``jacobian_ik.models.load(path, ...)``).

The kinematics come from MuJoCo (a :class:`~jacobian_ik.models.mujoco_backend.MujocoRobot` on the
user's model, its spec naming the moving joints):
the chosen joints (hinge or slide) of the chain from the world to the end-effector site move, every
other joint of the model stays at its reference position (``qpos0``). Limits and the home pose are
read from the model: ``jnt_range`` where ``jnt_limited`` (an unlimited hinge gets
``[-pi, pi]`` for sampling and counts as unlimited, as the paper's free joints), the ``home``
keyframe if there is one, else ``qpos0`` clipped into the limits. The task is the site's position
(x, y, z) in the world frame, or its full pose (``task="pose"``: position and orientation).
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from .errors import InvalidInputError
from .mujoco_backend import MujocoRobot
from .robot import Robot
from .robot_spec import ReachDefaults, RobotSpec, SelectDefaults, TaskRow

__all__ = ["MJCF_TASKS", "load_mjcf", "reach_defaults_for", "select_defaults_for"]

#: Task variants of a loaded MJCF arm.
MJCF_TASKS = ("position", "pose")

_POSITION = (TaskRow("x", "pos", 0), TaskRow("y", "pos", 1), TaskRow("z", "pos", 2))
_POSE = (*_POSITION, *(TaskRow(f"r{a}", "rotvec", i) for i, a in enumerate("xyz")))
_KINDS = {
    int(mujoco.mjtJoint.mjJNT_HINGE): "revolute",
    int(mujoco.mjtJoint.mjJNT_SLIDE): "prismatic",
}
_TYPE_NAMES = {
    int(getattr(mujoco.mjtJoint, f"mjJNT_{kind.upper()}")): kind
    for kind in ("free", "ball", "slide", "hinge")
}


def _model(path: str | os.PathLike[str]) -> mujoco.MjModel:
    """The compiled MJCF, or InvalidInputError with MuJoCo's own message."""
    file = Path(path)
    if not file.is_file():
        raise InvalidInputError(f"`path`: no MJCF file at {file}")
    try:
        return mujoco.MjModel.from_xml_path(str(file))
    except ValueError as exc:  # MuJoCo's parse and compile errors
        raise InvalidInputError(f"`path`: MuJoCo cannot load {file}: {exc}") from None


def _name(model: mujoco.MjModel, kind: mujoco.mjtObj, index: int) -> str:
    return mujoco.mj_id2name(model, kind, index) or f"#{index}"


def _site(model: mujoco.MjModel, site: str | None) -> int:
    """The site's id; without a name, the model's only site."""
    names = [_name(model, mujoco.mjtObj.mjOBJ_SITE, i) for i in range(model.nsite)]
    if site is None:
        if model.nsite != 1:
            raise InvalidInputError(
                f"`site`: the model has {model.nsite} sites; name the end effector "
                f"({', '.join(names) or 'none: add a <site> to the end-effector body'})"
            )
        return 0
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
    if index < 0:
        raise InvalidInputError(f"`site`: no site {site!r}; the model has: {', '.join(names)}")
    return int(index)


def _chain(model: mujoco.MjModel, body: int) -> list[int]:
    """The joints that move ``body``, from the world outwards (its ancestors' joints)."""
    bodies = []
    while body > 0:
        bodies.append(body)
        body = int(model.body_parentid[body])
    joints: list[int] = []
    for b in reversed(bodies):
        start, count = int(model.body_jntadr[b]), int(model.body_jntnum[b])
        joints.extend(range(start, start + count) if start >= 0 else [])
    return joints


def _joints(model: mujoco.MjModel, chain: list[int], names: Any, site: str) -> list[int]:
    """The moving joints: ``names`` (all of the chain when None), each a hinge or slide joint
    on the chain to the site."""
    if names is None:
        picked = chain
    else:
        if isinstance(names, str) or not hasattr(names, "__iter__"):
            raise InvalidInputError(f"`joints` must be a list of joint names, got {names!r}")
        picked = []
        for name in names:
            index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, str(name))
            if index < 0:
                raise InvalidInputError(f"`joints`: no joint {name!r} in the model")
            if index not in chain:
                raise InvalidInputError(
                    f"`joints`: {name!r} does not move site {site!r} (it is not on the chain "
                    "from the world to the site: the arm must be serial)"
                )
            if index in picked:
                raise InvalidInputError(f"`joints`: {name!r} is named twice")
            picked.append(int(index))
        picked.sort(key=chain.index)
    for j in picked:
        kind = int(model.jnt_type[j])
        if kind not in _KINDS:
            raise InvalidInputError(
                f"joint {_name(model, mujoco.mjtObj.mjOBJ_JOINT, j)!r} is a {_TYPE_NAMES[kind]} "
                "joint: only hinge and slide joints are supported (pass `joints` to move others "
                "and hold it at its reference)"
            )
    if not picked:
        raise InvalidInputError(f"no joint moves site {site!r}")
    return picked


def _limits(
    model: mujoco.MjModel, joints: list[int]
) -> tuple[list[float], list[float], list[bool]]:
    """Lower and upper limits and whether each joint is limited."""
    lower, upper, limited = [], [], []
    for j in joints:
        is_limited = bool(model.jnt_limited[j])
        if not is_limited and int(model.jnt_type[j]) != int(mujoco.mjtJoint.mjJNT_HINGE):
            raise InvalidInputError(
                f"slide joint {_name(model, mujoco.mjtObj.mjOBJ_JOINT, j)!r} has no range: give "
                'it limited="true" and a range in the MJCF'
            )
        lo, hi = model.jnt_range[j] if is_limited else (-np.pi, np.pi)
        lower.append(float(lo))
        upper.append(float(hi))
        limited.append(is_limited)
    return lower, upper, limited


def _home(
    model: mujoco.MjModel, qadr: np.ndarray, lower: list[float], upper: list[float]
) -> list[float]:
    """The ``home`` keyframe's values, else ``qpos0``; clipped into the limits."""
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    qpos = model.key_qpos[key] if key >= 0 else model.qpos0
    return [float(v) for v in np.clip(qpos[qadr], lower, upper)]


def reach_defaults_for(robot: Robot, samples: int = 4000) -> ReachDefaults:
    """Reach-env defaults for an arm without its own, scaled by its reach ``r`` (the largest
    ``|k(q)|`` over ``samples`` configurations within the limits, seed 0), as the PUMA's are to
    its 1 m: joint steps of 0.05 rad or m; IK tolerance ``0.002 r``; goals ``0.05 r .. 0.5 r``
    away, drawn within 0.5 rad (or m) of the start per joint; workspace bound ``1.2 r``;
    task-space steps of ``0.03 r`` (0.1 rad on a pose's rotation rows) and the RL tolerance
    ``0.03 r``; 50-step RL episodes."""
    x = robot.fk(robot.random_q(np.random.default_rng(0), samples))
    reach = float(np.max(np.abs(x)))
    step = round(0.03 * reach, 4)
    return ReachDefaults(
        step_size=0.05,
        tolerance=round(0.002 * reach, 5),
        goal_distance=(round(0.05 * reach, 4), round(0.5 * reach, 4)),
        goal_spread=0.5,
        max_episode_steps=200,
        workspace=round(1.2 * reach, 3),
        task_step=tuple(0.1 if row.kind == "rotvec" else step for row in robot.spec.task),
        rl_tolerance=step,
        rl_episode_steps=50,
    )


def select_defaults_for(robot: Robot) -> SelectDefaults:
    """Method-selector defaults scaled by the reach ``r`` as the PUMA's: task-space step bound
    ``0.05 r`` per iteration, tolerance ``0.002 r``, 300 iterations."""
    reach = robot.spec.reach.workspace / 1.2 if robot.spec.reach is not None else 1.0
    return SelectDefaults(step=round(0.05 * reach, 4), tolerance=round(0.002 * reach, 5),
                          max_episode_steps=300)  # fmt: skip


def load_mjcf(
    path: str | os.PathLike[str],
    site: str | None = None,
    task: str | None = "position",
    joints: Any = None,
) -> MujocoRobot:
    """Any serial-chain arm of an MJCF file, with the :class:`Robot` interface of the built-in
    robots (n, m, task names, limits, home, batch-first ``fk`` and ``jacobian``).

    Args:
        path: The MJCF file.
        site: The end-effector site (None: the model's only site).
        task: ``"position"`` (the site's x, y, z; the default) or ``"pose"`` (position and
            orientation: ``fk`` gives x, y, z and the unit quaternion (w, x, y, z) of the site
            frame, 7 entries; the task error is the position difference and the world-frame
            rotation vector of ``R_goal R^T``, and the Jacobian stacks the site's linear and
            angular Jacobians, 6 rows).
        joints: Names of the moving joints (None: every joint on the chain from the world to
            the site); each must be a hinge or slide joint on that chain. The model's other
            joints stay at their reference (``qpos0``).

    Raises:
        InvalidInputError: a missing or unloadable file, an unknown site, task or joint, a
            joint off the site's chain (not serial), a joint type other than hinge or slide, or
            a slide joint without a range.
    """
    task = "position" if task is None else task
    if task not in MJCF_TASKS:
        raise InvalidInputError(f"`task` must be one of {', '.join(MJCF_TASKS)}, got {task!r}")
    file = Path(path)
    model = _model(file)
    site_id = _site(model, site)
    site_name = _name(model, mujoco.mjtObj.mjOBJ_SITE, site_id)
    chain = _chain(model, int(model.site_bodyid[site_id]))
    picked = _joints(model, chain, joints, site_name)
    lower, upper, limited = _limits(model, picked)
    qadr = np.array([int(model.jnt_qposadr[j]) for j in picked])
    spec = RobotSpec(
        name=file.stem.lower(),
        title=f"{file.name} ({site_name})",
        equation="",
        joint_types=tuple(_KINDS[int(model.jnt_type[j])] for j in picked),
        lower=tuple(lower),
        upper=tuple(upper),
        limited=tuple(limited),
        task=_POSE if task == "pose" else _POSITION,
        home=tuple(_home(model, qadr, lower, upper)),
        package="",
        xml=str(file.resolve()),
        site=site_name,
        task_name=task,
        joints=tuple(_name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in picked),
    )
    robot = MujocoRobot(spec)
    robot.spec = dataclasses.replace(spec, reach=reach_defaults_for(robot))
    robot.spec = dataclasses.replace(robot.spec, select=select_defaults_for(robot))
    return robot
