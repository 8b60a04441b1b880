"""Any serial arm from an MJCF file: :func:`load_mjcf` (``jacobian_ik.models.load(path, ...)``).

The kinematics come from MuJoCo (a :class:`~jacobian_ik.models.mujoco_backend.MujocoRobot` on the
user's model, its spec naming the moving joints):
the chosen joints (hinge or slide) of the chain from the world to the end-effector site move, every
other joint of the model stays at its reference position (``qpos0``). Limits and the home pose are
read from the model: ``jnt_range`` where ``jnt_limited`` (an unlimited hinge gets
``[-pi, pi]`` for sampling and counts as unlimited, as the paper's free joints), the ``home``
keyframe if there is one, else ``qpos0``, with each limited joint clipped into its range (an
unlimited hinge keeps its value). The task is the site's position (x, y, z) in the world frame,
or its full pose (``task="pose"``: position and orientation).

Every number the site's kinematics read is checked at load (finite; lengths within
:data:`~jacobian_ik.models.checks.MAX_LENGTH`, angles within
:data:`~jacobian_ik.models.checks.MAX_ABS`), and the file is read once: the robot keeps the
compiled model. :func:`robot_from_model` is the part after compiling, for loaders of other
formats that produce a :class:`mujoco.MjModel`.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path
from typing import Any
from xml.etree import ElementTree

import mujoco
import numpy as np

from . import FILE_BACKENDS
from .chain import ChainRobot
from .checks import MAX_ABS, MAX_LENGTH
from .errors import InvalidInputError
from .mujoco_backend import MujocoRobot
from .robot import Robot
from .robot_spec import ReachDefaults, RobotSpec, SelectDefaults, TaskRow

__all__ = [
    "MJCF_TASKS",
    "load_mjcf",
    "reach_defaults_for",
    "robot_from_model",
    "scene_model",
    "select_defaults_for",
]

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


def _model(path: str | os.PathLike[str]) -> tuple[mujoco.MjSpec, mujoco.MjModel]:
    """The parsed and the compiled MJCF, or InvalidInputError with MuJoCo's own message; every
    file it names is checked first (:func:`_check_files`)."""
    file = Path(path)
    if not file.is_file():
        raise InvalidInputError(f"`path`: no MJCF file at {file}")
    _check_files(file)
    try:
        mjspec = mujoco.MjSpec.from_file(str(file))
        return mjspec, mjspec.compile()
    except ValueError as exc:  # MuJoCo's parse and compile errors
        raise InvalidInputError(f"`path`: MuJoCo cannot load {file}: {exc}") from None


def _check_files(main: Path) -> None:
    """Refuse an MJCF whose ``<include>`` (or asset ``file*`` attribute) names something other
    than a regular file: MuJoCo would open it and wait forever on a FIFO or a device. Includes
    are followed (relative to the main file's folder or the including file's, as MuJoCo looks
    them up); a name that exists nowhere, or a file that is not well-formed XML, is left to
    MuJoCo's own message."""
    seen: set[Path] = set()
    todo = [main]
    while todo:
        file = todo.pop()
        if file.resolve() in seen:
            continue
        seen.add(file.resolve())
        try:
            root = ElementTree.parse(file).getroot()
        except (ElementTree.ParseError, OSError):
            continue  # not well-formed: MuJoCo refuses it with its own message
        dirs = [main.parent, file.parent]
        dirs += [main.parent / d for e in root.iter("compiler") for d in _asset_dirs(e)]
        for element in root.iter():
            for attr, value in element.attrib.items():
                if not attr.startswith("file"):
                    continue
                found = _existing(value, dirs)
                for candidate in found:
                    if not candidate.is_file():
                        raise InvalidInputError(
                            f"`path`: <{element.tag} {attr}={value!r}> in {file} names "
                            f"{candidate}, which is not a regular file"
                        )
                if element.tag == "include" and found:
                    todo.append(found[0])


def _asset_dirs(compiler: ElementTree.Element) -> list[str]:
    return [
        compiler.attrib[k] for k in ("meshdir", "texturedir", "assetdir") if k in compiler.attrib
    ]


def _existing(name: str, dirs: list[Path]) -> list[Path]:
    """The paths ``name`` may mean (absolute, or relative to one of ``dirs``) that exist."""
    candidates = [Path(name)] if Path(name).is_absolute() else [d / name for d in dirs]
    return [c for c in dict.fromkeys(candidates) if os.path.lexists(c)]


def _name(model: mujoco.MjModel, kind: mujoco.mjtObj, index: int) -> str:
    return mujoco.mj_id2name(model, kind, index) or f"#{index}"


def _site(model: mujoco.MjModel, site: str | None) -> int:
    """The site's id; without a name, the model's only site (which must have a name)."""
    names = [_name(model, mujoco.mjtObj.mjOBJ_SITE, i) for i in range(model.nsite)]
    listed = ", ".join(names) if names else "no sites: add a <site> to the end-effector body"
    if site is None:
        if model.nsite != 1:
            raise InvalidInputError(
                f"`site`: the model has {model.nsite} sites; name the end effector "
                f"({', '.join(names) or 'none: add a <site> to the end-effector body'})"
            )
        if not mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_SITE, 0):
            raise InvalidInputError(
                "`site`: the model's only site has no name; give it one (<site name=...>)"
            )
        return 0
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
    if index < 0:
        raise InvalidInputError(f"`site`: no site {site!r}; the model has {listed}")
    return int(index)


def _bodies(model: mujoco.MjModel, body: int) -> list[int]:
    """``body`` and its ancestors up to (not including) the world, from the world outwards."""
    bodies = []
    while body > 0:
        bodies.append(body)
        body = int(model.body_parentid[body])
    return bodies[::-1]


def _chain(model: mujoco.MjModel, body: int) -> list[int]:
    """The joints that move ``body``, from the world outwards (its ancestors' joints)."""
    joints: list[int] = []
    for b in _bodies(model, body):
        start, count = int(model.body_jntadr[b]), int(model.body_jntnum[b])
        joints.extend(range(start, start + count) if start >= 0 else [])
    return joints


def _require(values: Any, what: str, bound: float | None = None, unit: str = "") -> None:
    """InvalidInputError naming ``what`` unless every entry is finite (and within ``bound``)."""
    arr = np.atleast_1d(np.asarray(values, dtype=float))
    if not np.isfinite(arr).all() or (bound is not None and not (np.abs(arr) <= bound).all()):
        within = "" if bound is None else f" and within +-{bound:g}{unit}"
        raise InvalidInputError(f"{what} must be finite{within}, got {arr.tolist()}")


def _bound(model: mujoco.MjModel, joint: int) -> tuple[float, str]:
    """The bound on a joint's values: a length for a slide joint, an angle for a hinge."""
    slide = int(model.jnt_type[joint]) == int(mujoco.mjtJoint.mjJNT_SLIDE)
    return (MAX_LENGTH, " m") if slide else (MAX_ABS, " rad")


def _check_values(model: mujoco.MjModel, site: int, chain: list[int], picked: list[int]) -> None:
    """Every number of the compiled model the site's kinematics read is finite and within the
    package's bounds (:data:`~.checks.MAX_LENGTH` for lengths [m], :data:`~.checks.MAX_ABS`
    for angles [rad]), else InvalidInputError naming the element and its attribute: the
    position and orientation of each body from the world to the site and of the site, the
    axis, anchor and reference (``qpos0``) of each joint of that chain, the range of each
    limited moving joint, and the ``home`` keyframe's value of each moving joint."""
    obj, turn = mujoco.mjtObj, "its orientation (`quat`, `euler`, `axisangle`, ...)"
    for b in _bodies(model, int(model.site_bodyid[site])):
        body = f"body {_name(model, obj.mjOBJ_BODY, b)!r}"
        _require(model.body_pos[b], f"{body}: `pos`", MAX_LENGTH, " m")
        _require(model.body_quat[b], f"{body}: {turn}")
        what = f"{body}: its inertial frame (`<inertial pos>`, or its geoms' positions)"
        _require(model.body_ipos[b], what, MAX_LENGTH, " m")
    sname = f"site {_name(model, obj.mjOBJ_SITE, site)!r}"
    _require(model.site_pos[site], f"{sname}: `pos`", MAX_LENGTH, " m")
    _require(model.site_quat[site], f"{sname}: {turn}")
    key = mujoco.mj_name2id(model, obj.mjOBJ_KEY, "home")
    for j in chain:
        joint = f"joint {_name(model, obj.mjOBJ_JOINT, j)!r}"
        adr = int(model.jnt_qposadr[j])
        _require(model.jnt_axis[j], f"{joint}: `axis`")
        _require(model.jnt_pos[j], f"{joint}: `pos`", MAX_LENGTH, " m")
        _require(model.qpos0[adr], f"{joint}: `ref`", *_bound(model, j))
        if j not in picked:
            continue
        if model.jnt_limited[j]:
            _require(model.jnt_range[j], f"{joint}: `range`", *_bound(model, j))
            lo, hi = (float(v) for v in model.jnt_range[j])
            if not lo <= hi:
                raise InvalidInputError(f"{joint}: `range` must be low <= high, got {[lo, hi]}")
        if key >= 0:
            what = f"keyframe 'home': `qpos` of {joint}"
            _require(model.key_qpos[key, adr], what, *_bound(model, j))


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
    model: mujoco.MjModel,
    qadr: np.ndarray,
    lower: list[float],
    upper: list[float],
    limited: list[bool],
) -> list[float]:
    """The ``home`` keyframe's values, else ``qpos0``; each limited joint clipped into its
    range (an unlimited hinge keeps its value, also beyond +-pi)."""
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    qpos = (model.key_qpos[key] if key >= 0 else model.qpos0)[qadr]
    return [float(v) for v in np.where(limited, np.clip(qpos, lower, upper), qpos)]


#: The smallest reach [m] the env defaults are scaled by (1 cm: their rounding keeps them
#: positive).
MIN_REACH = 1e-2


def reach_defaults_for(robot: Robot, samples: int = 4000) -> ReachDefaults:
    """Reach-env defaults for an arm without its own, scaled by its reach ``r`` (the largest
    magnitude of a position coordinate of ``k(q)`` [m] over ``samples`` configurations within
    the limits, seed 0; a pose's quaternion does not count), as the PUMA's are to
    its 1 m: joint steps of 0.05 rad or m; IK tolerance ``0.002 r``; goals ``0.05 r .. 0.5 r``
    away, drawn within 0.5 rad (or m) of the start per joint; workspace bound ``1.2 r``;
    task-space steps of ``0.03 r`` (0.1 rad on a pose's rotation rows) and the RL tolerance
    ``0.03 r``; 50-step RL episodes. ``r`` is at least :data:`MIN_REACH` (an arm whose site
    only turns about the origin still gets positive defaults)."""
    x = robot.fk(robot.random_q(np.random.default_rng(0), samples))
    rows = [i for i, row in enumerate(robot.spec.task) if row.kind == "pos"]
    reach = max(float(np.max(np.abs(x[..., rows]))), MIN_REACH)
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
    backend: str | None = None,
) -> Robot:
    """Any serial-chain arm of an MJCF file, with the :class:`Robot` interface of the built-in
    robots (n, m, task names, limits, home, batch-first ``fk`` and ``jacobian``).

    The file is read once: the robot (and the envs made from its spec) keep the compiled model
    (``robot.model``, ``robot.spec.model``), so a file changed or deleted after ``load`` does
    not change the robot.

    Args:
        path: The MJCF file. Every file it includes or names (``<include file=...>``, asset
            files) must be a regular file.
        site: The end-effector site (None: the model's only site, which must have a name).
        task: ``"position"`` (the site's x, y, z; the default) or ``"pose"`` (position and
            orientation: ``fk`` gives x, y, z and the unit quaternion (w, x, y, z) of the site
            frame, 7 entries; the task error is the position difference and the world-frame
            rotation vector of ``R_goal R^T``, and the Jacobian stacks the site's linear and
            angular Jacobians, 6 rows).
        joints: Names of the moving joints (None: every joint on the chain from the world to
            the site); each must be a hinge or slide joint on that chain. The model's other
            joints stay at their reference (``qpos0``).
        backend: ``"chain"`` (None: the compiled chain, the default) or ``"mujoco"``
            (:func:`robot_from_model`).

    Raises:
        InvalidInputError: a missing or unloadable file, an included or named file that is not
            a regular file (a FIFO, a device, a folder), an unknown site, task or joint, or
            anything :func:`robot_from_model` refuses.
    """
    file = Path(path)
    mjspec, model = _model(file)
    return robot_from_model(
        model, name=file.stem.lower(), source=str(file.resolve()), site=site, task=task,
        joints=joints, mjspec=mjspec, backend=backend,
    )  # fmt: skip


def robot_from_model(
    model: mujoco.MjModel,
    *,
    name: str,
    source: str,
    title: str | None = None,
    site: str | None = None,
    task: str | None = "position",
    joints: Any = None,
    mjspec: mujoco.MjSpec | None = None,
    backend: str | None = None,
) -> Robot:
    """The arm of an already compiled model: what :func:`load_mjcf` does after compiling, for
    any loader that produces a :class:`mujoco.MjModel` (MJCF, URDF, ...). The robot keeps
    ``model`` (nothing is read again from ``source``).

    Args:
        model: The compiled model.
        name: The robot's name (``spec.name``; :func:`load_mjcf`: the file's stem, lower case).
        source: Where the model came from, for messages (``spec.xml``; a file's path).
        title: A human-readable name (None: ``"<source's file name> (<site>)"``).
        site: The end-effector site (None: the model's only site, which must have a name).
        task: ``"position"`` or ``"pose"`` (see :func:`load_mjcf`); None: ``"position"``.
        joints: Names of the moving joints (None: every joint on the chain to the site).
        mjspec: The :class:`mujoco.MjSpec` ``model`` was compiled from, if there is one: the
            render scene (``spec.scene``: the model with a light and the goal marker) is built
            from it now. None: the envs build the scene from ``source`` when they render.
        backend: ``"chain"`` (None, the default: the compiled serial chain read from the model,
            :class:`~jacobian_ik.models.chain.ChainRobot`, which the solver's and the envs'
            kernels run) or ``"mujoco"`` (``mj_kinematics`` + ``mj_jacSite`` on the model, the
            cross-check; the numpy loop).

    Raises:
        InvalidInputError: an unknown site, task or joint, a joint off the site's chain (not
            serial), a joint type other than hinge or slide, a slide joint without a range, or
            a value the site's kinematics read that is NaN, infinite or beyond the package's
            bounds (lengths beyond :data:`~.checks.MAX_LENGTH` m, angles beyond
            :data:`~.checks.MAX_ABS` rad): the message names the body, joint, site or keyframe
            and its attribute.
    """
    task = "position" if task is None else task
    if task not in MJCF_TASKS:
        raise InvalidInputError(f"`task` must be one of {', '.join(MJCF_TASKS)}, got {task!r}")
    backend = "chain" if backend is None else backend
    if backend not in FILE_BACKENDS:
        raise InvalidInputError(
            f"`backend` of a model file must be one of {', '.join(FILE_BACKENDS)}, got {backend!r}"
        )
    site_id = _site(model, site)
    site_name = _name(model, mujoco.mjtObj.mjOBJ_SITE, site_id)
    chain = _chain(model, int(model.site_bodyid[site_id]))
    picked = _joints(model, chain, joints, site_name)
    _check_values(model, site_id, chain, picked)
    lower, upper, limited = _limits(model, picked)
    qadr = np.array([int(model.jnt_qposadr[j]) for j in picked])
    spec = RobotSpec(
        name=name,
        title=f"{Path(source).name} ({site_name})" if title is None else title,
        equation="",
        joint_types=tuple(_KINDS[int(model.jnt_type[j])] for j in picked),
        lower=tuple(lower),
        upper=tuple(upper),
        limited=tuple(limited),
        task=_POSE if task == "pose" else _POSITION,
        home=tuple(_home(model, qadr, lower, upper, limited)),
        package="",
        xml=source,
        site=site_name,
        task_name=task,
        joints=tuple(_name(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in picked),
        compiled="jacobian_ik.models.chain",
        model=model,
        wraps=True,
    )
    robot: Robot = MujocoRobot(spec) if backend == "mujoco" else ChainRobot(spec)
    _check_home(robot)
    reach = reach_defaults_for(robot)
    spec = dataclasses.replace(spec, reach=reach)
    spec = dataclasses.replace(spec, select=select_defaults_for(robot))
    if mjspec is not None:
        spec = dataclasses.replace(spec, scene=scene_model(mjspec, reach.workspace / 1.2))
    robot.spec = spec
    return robot


def _check_home(robot: Robot) -> None:
    """The kinematics at home are finite, within bounds and consistent: the Jacobian equals
    central differences of ``fk`` (what the per-element checks do not cover: e.g. a body's
    inertial frame far away makes MuJoCo's Jacobian lose every digit)."""
    x, jac = robot.fk_jacobian(robot.home)
    for value, what in ((x, "`fk`"), (jac, "the Jacobian")):
        if not (np.abs(value) <= MAX_ABS).all():
            raise InvalidInputError(
                f"{robot.spec.xml}: {what} at home is not finite or beyond +-{MAX_ABS:g}; "
                "check the model's numbers (positions, orientations, masses and inertias)"
            )
    h = 1e-6
    steps = robot.home + h * np.eye(robot.n)  # (n, n): one joint moved per row
    plus, minus = robot.fk(steps), robot.fk(robot.home - h * np.eye(robot.n))
    diff = robot.task_error(minus, plus).T / (2.0 * h)  # (m, n)
    if not np.abs(diff - jac).max() <= 1e-4 * max(1.0, float(np.abs(diff).max())):
        raise InvalidInputError(
            f"{robot.spec.xml}: MuJoCo's Jacobian at home differs from the differences of its "
            "forward kinematics; check the model's numbers (e.g. a body's inertial `pos` or a "
            "geom's position far from the arm)"
        )


def scene_model(mjspec: mujoco.MjSpec, reach: float) -> mujoco.MjModel:
    """The render scene of an arm without a scene of its own: its model (``mjspec``, which is
    changed) with a light above and the goal marker (a mocap body ``goal``, a red sphere of
    2 % of the reach that collides with nothing).

    Args:
        mjspec: The arm's parsed model.
        reach: The arm's reach [m] (:func:`reach_defaults_for`'s ``r``).
    """
    mjspec.worldbody.add_light(pos=[0.0, 0.0, 3.0 * reach], dir=[0.0, 0.0, -1.0])
    goal = mjspec.worldbody.add_body(name="goal", mocap=True)
    goal.add_geom(
        type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.02 * reach, 0, 0], rgba=[0.9, 0.1, 0.1, 0.8],
        contype=0, conaffinity=0,
    )  # fmt: skip
    try:
        return mjspec.compile()
    except ValueError as exc:
        raise InvalidInputError(f"the render scene does not compile: {exc}") from None
