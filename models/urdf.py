"""Serial arms from URDF files through MuJoCo's own URDF import: :func:`urdf_model`.

The URDF is read twice: by :mod:`xml.etree` to check its tree and the chain from the root link
to ``body`` (so that every refusal names a URDF link or joint), and by
:meth:`mujoco.MjSpec.from_file` for the model itself. Three changes make MuJoCo's import fit a
kinematic chain:

- links attached by ``fixed`` joints are kept as bodies (``spec.compiler.fusestatic = False``;
  MuJoCo fuses them into their parent by default, so a ``tool0`` or flange link would vanish);
- a link without mass (no ``<inertial>`` and no geometry, or a zero ``<mass>``) gets a small
  mass and inertia (:data:`FILL_MASS`, :data:`FILL_INERTIA`), so that a kinematics-only URDF
  compiles; kinematics do not depend on masses;
- a site is added at the named link, ``offset`` [m] from its origin in the link's frame (turned
  by ``quat``), so the arm's end effector is any link plus an offset.

MuJoCo's importer turns ``revolute`` and ``prismatic`` joints into limited hinge and slide
joints, ``continuous`` into an unlimited hinge, ``floating`` into a free joint, ``planar`` into
two slides and a hinge, and ``<mimic>`` into a joint equality constraint that kinematics ignore.
So on the chain to ``body`` only ``revolute``, ``continuous``, ``prismatic`` and ``fixed`` joints
are accepted, and no mimic joint.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from .errors import InvalidInputError
from .robot import Robot

__all__ = [
    "CHAIN_JOINT_TYPES",
    "FILL_INERTIA",
    "FILL_MASS",
    "SITE",
    "load_urdf",
    "urdf_model",
    "urdf_spec",
]

#: The default name of the site added at ``body``.
SITE = "ik_site"
#: Mass [kg] and principal inertia [kg m^2] given to a link that has none.
FILL_MASS = 1e-3
FILL_INERTIA = 1e-6
#: URDF joint types accepted on the chain from the root link to ``body``.
CHAIN_JOINT_TYPES = ("revolute", "continuous", "prismatic", "fixed")
_URDF_JOINT_TYPES = (*CHAIN_JOINT_TYPES, "floating", "planar")


@dataclass(frozen=True)
class _Joint:
    """A URDF joint as the tree check needs it."""

    name: str
    kind: str
    parent: str
    child: str
    mimic: str | None
    limited: bool


def _read(file: Path) -> ET.Element:
    """The ``<robot>`` element of the file, or InvalidInputError."""
    if not file.is_file():
        raise InvalidInputError(f"`path`: no URDF file at {file}")
    try:
        root = ET.parse(file).getroot()
    except ET.ParseError as exc:
        raise InvalidInputError(f"`path`: {file} is not well-formed XML: {exc}") from None
    if root.tag != "robot":
        raise InvalidInputError(
            f"`path`: {file} is not a URDF: its root element is <{root.tag}>, expected <robot>"
        )
    return root


def _joint(element: ET.Element, links: set[str]) -> _Joint:
    """One ``<joint>`` element, checked for a name, a known type and existing links."""
    name = element.get("name", "")
    kind = element.get("type", "")
    if kind not in _URDF_JOINT_TYPES:
        raise InvalidInputError(
            f"URDF joint {name!r} has type {kind!r}; URDF joint types are "
            f"{', '.join(_URDF_JOINT_TYPES)} (a ball joint has no URDF type)"
        )
    ends = {}
    for end in ("parent", "child"):
        tag = element.find(end)
        link = "" if tag is None else tag.get("link", "")
        if link not in links:
            raise InvalidInputError(f"URDF joint {name!r}: its {end} link {link!r} is not a link")
        ends[end] = link
    mimic = element.find("mimic")
    return _Joint(
        name=name,
        kind=kind,
        parent=ends["parent"],
        child=ends["child"],
        mimic=None if mimic is None else mimic.get("joint", "?"),
        limited=element.find("limit") is not None,
    )


def _parent_joints(root: ET.Element) -> tuple[set[str], dict[str, _Joint]]:
    """The link names and, for each child link, its one parent joint; refuses a link with two
    parents and a URDF with other than one root link."""
    links = {link.get("name", "") for link in root.findall("link")}
    parents: dict[str, _Joint] = {}
    for element in root.findall("joint"):
        joint = _joint(element, links)
        if joint.child in parents:
            raise InvalidInputError(
                f"URDF link {joint.child!r} has two parent joints, {parents[joint.child].name!r} "
                f"and {joint.name!r}: the links must form a tree"
            )
        parents[joint.child] = joint
    roots = sorted(links - set(parents))
    if len(roots) != 1:
        raise InvalidInputError(
            f"the URDF must have one root link (a link that is no joint's child), it has "
            f"{len(roots)}: {', '.join(roots) or 'none (the joints form a loop)'}"
        )
    return links, parents


def _chain(root: ET.Element, body: str) -> list[_Joint]:
    """The joints from the root link to ``body``, checked: each of a chain type, none a mimic,
    revolute and prismatic ones with a ``<limit>``."""
    links, parents = _parent_joints(root)
    if not isinstance(body, str) or body not in links:
        raise InvalidInputError(
            f"`body`: no URDF link {body!r}; the links are: {', '.join(sorted(links))}"
        )
    chain: list[_Joint] = []
    link = body
    while link in parents:
        joint = parents[link]
        if joint in chain:
            raise InvalidInputError(f"`body`: link {body!r} is not reached from the root link")
        chain.append(joint)
        link = joint.parent
    chain.reverse()
    for joint in chain:
        _check_chain_joint(joint, body)
    return chain


def _check_chain_joint(joint: _Joint, body: str) -> None:
    where = f"URDF joint {joint.name!r} on the chain from the root link to {body!r}"
    if joint.kind not in CHAIN_JOINT_TYPES:
        raise InvalidInputError(
            f"{where} is {joint.kind}: only {', '.join(CHAIN_JOINT_TYPES)} joints are supported "
            "on the chain"
        )
    if joint.mimic is not None:
        raise InvalidInputError(
            f"{where} mimics joint {joint.mimic!r}: a mimic joint is not supported on the chain "
            "(MuJoCo imports it as an equality constraint that kinematics ignore)"
        )
    if joint.kind in ("revolute", "prismatic") and not joint.limited:
        raise InvalidInputError(
            f"{where} is {joint.kind} without a <limit> (URDF requires one; an unlimited hinge "
            'is type="continuous")'
        )


def _vector(value: Sequence[float], size: int, name: str) -> np.ndarray:
    try:
        out = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        out = np.empty(0)
    if out.shape != (size,) or not np.all(np.isfinite(out)):
        raise InvalidInputError(f"`{name}` must be {size} finite numbers, got {value!r}")
    return out


def _massless(body: mujoco.MjsBody) -> bool:
    """Whether MuJoCo would find no mass on the body (no inertial and no geom, or zeros)."""
    if not body.explicitinertial:
        return len(body.geoms) == 0
    full = np.nan_to_num(np.asarray(body.fullinertia, dtype=float))
    inertia = max(float(np.max(body.inertia)), float(np.max(np.abs(full))))
    return body.mass < mujoco.mjMINVAL or inertia < mujoco.mjMINVAL


def _fill_masses(spec: mujoco.MjSpec) -> None:
    for body in spec.bodies[1:]:
        if _massless(body):
            body.explicitinertial = True
            body.mass = FILL_MASS
            body.inertia = [FILL_INERTIA] * 3
            body.fullinertia = [math.nan, 0, 0, 0, 0, 0]


def _drop_geoms(spec: mujoco.MjSpec) -> None:
    for geom in list(spec.geoms):
        spec.delete(geom)
    for mesh in list(spec.meshes):
        spec.delete(mesh)


def urdf_spec(
    path: str | os.PathLike[str],
    body: str,
    offset: Sequence[float] = (0.0, 0.0, 0.0),
    quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
    site: str = SITE,
    geoms: bool = True,
) -> tuple[mujoco.MjSpec, str]:
    """The URDF as a MuJoCo spec, fixed links kept, massless links filled, and a site at
    ``body``; not compiled (see :func:`urdf_model`). Compile it rather than write it out:
    ``spec.to_xml()`` rounds numbers to 6 digits and leaves out the filled inertials.

    Args:
        path: The URDF file.
        body: The end-effector link; the chain from the root link to it must be serial
            (revolute, continuous, prismatic or fixed joints, no mimic joint).
        offset: The site's position in the link's frame [m].
        quat: The site's orientation in the link's frame, a quaternion (w, x, y, z); it is
            normalised.
        site: The added site's name.
        geoms: False drops every geom and mesh (kinematics only; mesh files are then not
            read, e.g. ``package://`` paths MuJoCo cannot resolve).

    Returns:
        The spec and the site's name.

    Raises:
        InvalidInputError: a missing file, a file that is not a URDF or does not parse, a
            ``body`` that is not a link, a link with two parents or other than one root link, a
            floating, planar or mimic joint on the chain, a revolute or prismatic joint on it
            without limits, a bad ``offset``, ``quat`` or ``site``.
    """
    file = Path(path)
    _chain(_read(file), body)
    position = _vector(offset, 3, "offset")
    rotation = _vector(quat, 4, "quat")
    norm = float(np.linalg.norm(rotation))
    if norm < 1e-9:
        raise InvalidInputError(f"`quat` must be a nonzero quaternion (w, x, y, z), got {quat!r}")
    if not isinstance(site, str) or not site:
        raise InvalidInputError(f"`site` must be a nonempty name, got {site!r}")
    try:
        spec = mujoco.MjSpec.from_file(str(file))
    except ValueError as exc:
        raise InvalidInputError(f"`path`: MuJoCo cannot read {file}: {exc}") from None
    spec.compiler.fusestatic = False
    if not geoms:
        _drop_geoms(spec)
    _fill_masses(spec)
    spec.body(body).add_site(name=site, pos=position, quat=rotation / norm, size=[0.01, 0, 0])
    return spec, site


def urdf_model(
    path: str | os.PathLike[str],
    body: str,
    offset: Sequence[float] = (0.0, 0.0, 0.0),
    quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
    site: str = SITE,
    geoms: bool = True,
) -> tuple[mujoco.MjModel, str]:
    """A serial arm of a URDF file as a compiled MuJoCo model with a site at ``body``.

    Every link stays a body (fixed joints are not fused), links without mass get
    :data:`FILL_MASS`, and the site sits ``offset`` [m] from ``body``'s origin. Arguments,
    checks and errors as :func:`urdf_spec`; besides, MuJoCo's compile errors (e.g. a missing
    mesh file: pass ``geoms=False``) raise InvalidInputError with its message.

    Returns:
        The compiled model and the site's name.
    """
    spec, name = urdf_spec(path, body, offset=offset, quat=quat, site=site, geoms=geoms)
    try:
        model = spec.compile()
    except ValueError as exc:
        raise InvalidInputError(f"`path`: MuJoCo cannot compile {Path(path)}: {exc}") from None
    return model, name


def load_urdf(
    path: str | os.PathLike[str],
    body: str,
    offset: Sequence[float] = (0.0, 0.0, 0.0),
    *,
    quat: Sequence[float] = (1.0, 0.0, 0.0, 0.0),
    task: str | None = "position",
    joints: Sequence[str] | None = None,
    backend: str | None = None,
    geoms: bool = True,
) -> Robot:
    """The serial arm of a URDF file from its root link to ``body`` (plus ``offset`` in that
    link's frame), with the interface of every other robot (``jacobian_ik.models.load(path,
    body=..., offset=...)``).

    Args:
        path: The URDF file.
        body: The end-effector link.
        offset: The end effector's position in ``body``'s frame [m].
        quat: Its orientation in that frame (w, x, y, z), for pose tasks.
        task: ``"position"`` or ``"pose"``, as :func:`jacobian_ik.models.mjcf.load_mjcf`.
        joints: The moving joints (None: every joint on the chain).
        backend: ``"chain"`` (default) or ``"mujoco"``, as
            :func:`jacobian_ik.models.mjcf.robot_from_model`.
        geoms: Keep the URDF's geometry (False: drop it, e.g. when its mesh files are absent).

    Raises:
        InvalidInputError: everything :func:`urdf_spec` and
            :func:`jacobian_ik.models.mjcf.robot_from_model` refuse.
    """
    from .mjcf import robot_from_model

    spec, name = urdf_spec(path, body, offset=offset, quat=quat, geoms=geoms)
    try:
        model = spec.compile()
    except ValueError as exc:
        raise InvalidInputError(f"`path`: MuJoCo cannot compile {Path(path)}: {exc}") from None
    file = Path(path)
    return robot_from_model(
        model, name=file.stem.lower(), source=str(file.resolve()),
        title=f"{file.name} ({body})", site=name, task=task, joints=joints, mjspec=spec,
        backend=backend,
    )  # fmt: skip
