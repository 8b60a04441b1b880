"""URDF arms through MuJoCo's import (``models/urdf.py``): the example UR5e URDF against its MJCF
twin and the published DH product, fixed links kept, kinematics-only files, the site's offset,
MuJoCo's reading of URDF origins and joint types against an independent numpy reading, and
every refusal by name."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest
from support import rx, tr
from test_example_arms import ARMS, EXAMPLES

from jacobian_ik.models.errors import InvalidInputError
from jacobian_ik.models.urdf import FILL_MASS, SITE, urdf_model

UR5E_URDF = EXAMPLES / "ur5e.urdf"
UR5E_JOINTS = ("shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
               "wrist_2_joint", "wrist_3_joint")  # fmt: skip
LIMIT = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'


def _site_frame(model: mujoco.MjModel, site: str, q: np.ndarray) -> np.ndarray:
    data = mujoco.MjData(model)
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    T = np.eye(4)
    T[:3, :3] = data.site(site).xmat.reshape(3, 3)
    T[:3, 3] = data.site(site).xpos
    return T


def _urdf(tmp_path: Path, joints: str, links: str = "base l1 l2 l3", extra: str = "") -> Path:
    """A small URDF file with the named (empty) links and the given joint elements."""
    body = "".join(f'<link name="{name}"/>' for name in links.split())
    path = tmp_path / "arm.urdf"
    path.write_text(f'<robot name="arm">{body}{joints}{extra}</robot>')
    return path


def _joint(name: str, kind: str, parent: str, child: str, inner: str = "") -> str:
    return (
        f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
        f"{inner}</joint>"
    )


def _serial(*kinds: str) -> str:
    """Joints j1..jk of the given types chaining base, l1, l2, ..."""
    links = ["base", "l1", "l2", "l3"]
    inner = {"revolute": LIMIT, "prismatic": LIMIT}
    return "".join(
        _joint(f"j{i + 1}", kind, links[i], links[i + 1], inner.get(kind, ""))
        for i, kind in enumerate(kinds)
    )


def test_ur5e_urdf_site_equals_the_mjcf_twin_and_the_dh_product(rng: np.random.Generator) -> None:
    """At 60 random configurations within the limits, the site at tool0 of ur5e.urdf has the
    pose of ur5e.xml's tool site and of the published DH product (to 1e-9)."""
    model, site = urdf_model(UR5E_URDF, "tool0")
    twin = mujoco.MjModel.from_xml_path(str(EXAMPLES / "ur5e.xml"))
    assert site == SITE and model.nq == twin.nq == 6
    assert [model.joint(j).name for j in range(model.njnt)] == list(UR5E_JOINTS)
    np.testing.assert_allclose(model.jnt_range, twin.jnt_range, rtol=0, atol=1e-12)
    assert np.all(model.jnt_limited)
    for q in rng.uniform(-2 * np.pi, 2 * np.pi, size=(60, 6)):
        pose = _site_frame(model, site, q)
        np.testing.assert_allclose(pose, _site_frame(twin, "tool", q), rtol=0, atol=1e-9)
        np.testing.assert_allclose(pose, ARMS["ur5e"].frame(q), rtol=0, atol=1e-9)


def test_fixed_links_are_kept_and_a_kinematics_only_urdf_loads() -> None:
    """ur5e.urdf has no inertial element, yet it compiles: every link is a body (tool0 and
    base_link are not fused away), each with the filled mass, and the site is on tool0."""
    root = ET.parse(UR5E_URDF).getroot()
    assert root.find(".//inertial") is None
    links = [link.get("name") for link in root.findall("link")]
    model, site = urdf_model(UR5E_URDF, "tool0")
    assert [model.body(b).name for b in range(1, model.nbody)] == links
    np.testing.assert_allclose(model.body_mass[1:], FILL_MASS)
    assert model.site_bodyid[model.site(site).id] == model.body("tool0").id


def test_the_site_sits_at_the_offset_and_rotation_in_the_links_frame(
    rng: np.random.Generator,
) -> None:
    """The site's pose is the link's pose times (offset, quat): the site named ``ik`` at
    wrist_3_link with an offset and a turn equals tool0's DH frame moved by them."""
    offset, angle = np.array([0.01, -0.02, 0.0996 + 0.05]), 0.3
    quat = (np.cos(angle / 2), np.sin(angle / 2), 0.0, 0.0)
    model, site = urdf_model(UR5E_URDF, "wrist_3_link", offset=offset, quat=quat, site="ik")
    assert site == "ik"
    for q in rng.uniform(-np.pi, np.pi, size=(10, 6)):
        flange = ARMS["ur5e"].frame(q) @ tr(0, 0, -0.0996)
        expected = flange @ tr(*offset) @ rx(angle)
        np.testing.assert_allclose(_site_frame(model, site, q), expected, rtol=0, atol=1e-9)


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues' rotation (4 x 4) about a unit axis."""
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    T = np.eye(4)
    T[:3, :3] = np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k
    return T


def _text(values: np.ndarray) -> str:
    return " ".join(repr(float(v)) for v in values)


def _rpy(r: float, p: float, y: float) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw: Rz(y) Ry(p) Rx(r)."""
    return _rotation(np.eye(3)[2], y) @ _rotation(np.eye(3)[1], p) @ _rotation(np.eye(3)[0], r)


def test_mujoco_reads_urdf_origins_axes_and_joint_types_as_urdf_defines_them(
    tmp_path: Path, rng: np.random.Generator
) -> None:
    """A chain with random origins (xyz, rpy), random axes, and revolute, continuous, prismatic
    and fixed joints: the site's pose equals the URDF semantics written in numpy (T = prod
    Trans(xyz) Rz(y) Ry(p) Rx(r) Motion(axis, q))."""
    kinds = ("revolute", "continuous", "prismatic", "fixed", "revolute")
    origins = rng.uniform(-1, 1, size=(len(kinds), 6))
    axes = rng.normal(size=(len(kinds), 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    links = [f"l{i}" for i in range(len(kinds) + 1)]
    joints = "".join(
        _joint(
            f"j{i}", kind, links[i], links[i + 1],
            f'<origin xyz="{_text(o[:3])}" rpy="{_text(o[3:])}"/><axis xyz="{_text(a)}"/>'
            + (LIMIT if kind != "continuous" else ""),
        )
        for i, (kind, o, a) in enumerate(zip(kinds, origins, axes))
    )  # fmt: skip
    model, site = urdf_model(_urdf(tmp_path, joints, " ".join(links)), links[-1])
    assert [bool(v) for v in model.jnt_limited] == [True, False, True, True]
    moving = [k for k in kinds if k != "fixed"]
    for q in rng.uniform(-1, 1, size=(20, len(moving))):
        T, values = np.eye(4), iter(q)
        for kind, o, a in zip(kinds, origins, axes):
            T = T @ tr(*o[:3]) @ _rpy(*o[3:])
            if kind == "prismatic":
                T = T @ tr(*(a * next(values)))
            elif kind != "fixed":
                T = T @ _rotation(a, next(values))
        np.testing.assert_allclose(_site_frame(model, site, q), T, rtol=0, atol=1e-9)


def test_what_off_the_chain_is_allowed(tmp_path: Path) -> None:
    """A branch, a mimic joint and a planar joint off the chain to ``body`` do not stop it from
    loading, and a continuous joint on the chain is an unlimited hinge."""
    joints = (
        _serial("continuous", "revolute")
        + _joint("side", "revolute", "l1", "s1", LIMIT + '<mimic joint="j2"/>')
        + _joint("flat", "planar", "base", "s2", '<axis xyz="0 0 1"/>')
    )
    model, site = urdf_model(_urdf(tmp_path, joints, "base l1 l2 s1 s2"), "l2")
    chain = [model.joint("j1").id, model.joint("j2").id]
    assert [bool(model.jnt_limited[j]) for j in chain] == [False, True]
    assert model.site_bodyid[model.site(site).id] == model.body("l2").id


def test_geoms_false_drops_meshes_that_cannot_be_read(tmp_path: Path) -> None:
    """A link whose mesh file is missing: MuJoCo's compile error is refused by name, and with
    ``geoms=False`` the kinematics load."""
    mesh = (
        '<collision><geometry><mesh filename="package://arm/missing.stl"/></geometry></collision>'
    )
    path = tmp_path / "arm.urdf"
    path.write_text(
        f'<robot name="arm"><link name="base"/><link name="l1">{mesh}</link>'
        f"{_serial('revolute')}</robot>"
    )
    with pytest.raises(InvalidInputError, match="MuJoCo cannot"):
        urdf_model(path, "l1")
    model, _ = urdf_model(path, "l1", geoms=False)
    assert model.ngeom == 0 and model.nq == 1


REFUSALS = {
    "mimic on the chain": (
        _serial("revolute") + _joint("j2", "revolute", "l1", "l2", LIMIT + '<mimic joint="j1"/>'),
        "base l1 l2", "l2", "'j2' on the chain .* mimics joint 'j1'",
    ),
    "floating on the chain": (
        _serial("revolute", "floating"), "base l1 l2", "l2", "'j2' on the chain .* is floating",
    ),
    "planar on the chain": (
        _serial("planar", "revolute"), "base l1 l2", "l2", "'j1' on the chain .* is planar",
    ),
    "ball type": (_serial("revolute", "ball"), "base l1 l2", "l1", "'j2' has type 'ball'"),
    "revolute without limit": (
        _serial("revolute", "fixed").replace(LIMIT, ""), "base l1 l2", "l2",
        "'j1' on the chain .* revolute without a <limit>",
    ),
    "body not a link": (_serial("revolute"), "base l1", "tool0", "`body`: no URDF link 'tool0'"),
    "two parents": (
        _serial("revolute", "revolute") + _joint("j3", "fixed", "base", "l2"), "base l1 l2", "l2",
        "link 'l2' has two parent joints, 'j2' and 'j3'",
    ),
    "two roots": (_serial("revolute"), "base l1 l3", "l1", "one root link .* 2: base, l3"),
    "unknown link": (
        _joint("j1", "revolute", "base", "hand", LIMIT), "base l1", "l1",
        "its child link 'hand' is not a link",
    ),
}  # fmt: skip


@pytest.mark.parametrize(("joints", "links", "body", "named"), REFUSALS.values(), ids=REFUSALS)
def test_refusals_name_the_problem(
    tmp_path: Path, joints: str, links: str, body: str, named: str
) -> None:
    """Each URDF the chain cannot use raises InvalidInputError naming the link or joint."""
    with pytest.raises(InvalidInputError, match=named):
        urdf_model(_urdf(tmp_path, joints, links), body)


def test_a_loop_of_links_away_from_the_root_is_refused(tmp_path: Path) -> None:
    """Links whose parent joints form a loop are not reached from the root link."""
    joints = (
        _serial("revolute") + _joint("a", "fixed", "l2", "l3") + _joint("b", "fixed", "l3", "l2")
    )
    with pytest.raises(InvalidInputError, match="'l3' is not reached from the root link"):
        urdf_model(_urdf(tmp_path, joints), "l3")


def test_files_that_are_not_urdf_and_bad_options_are_refused(tmp_path: Path) -> None:
    """A missing file, broken XML, an MJCF file, and a bad offset, quaternion or site name each
    raise InvalidInputError naming the parameter."""
    broken = tmp_path / "broken.urdf"
    broken.write_text('<robot name="a"><link name="base"></robot>')
    cases = [
        ((tmp_path / "none.urdf", "base"), {}, "`path`: no URDF file"),
        ((broken, "base"), {}, "`path`: .* is not well-formed XML"),
        ((EXAMPLES / "ur5e.xml", "link1"), {}, r"not a URDF: its root element is <mujoco>"),
        ((UR5E_URDF, "tool0"), {"offset": (0, 0)}, "`offset` must be 3 finite numbers"),
        ((UR5E_URDF, "tool0"), {"offset": (0, np.nan, 0)}, "`offset` must be 3 finite"),
        ((UR5E_URDF, "tool0"), {"quat": (0, 0, 0, 0)}, "`quat` must be a nonzero quaternion"),
        ((UR5E_URDF, "tool0"), {"site": ""}, "`site` must be a nonempty name"),
    ]
    for args, kwargs, named in cases:
        with pytest.raises(InvalidInputError, match=named):
            urdf_model(*args, **kwargs)


def test_fixed_links_are_kept_even_when_the_urdf_asks_for_fusing(tmp_path: Path) -> None:
    """A URDF whose <mujoco> extension sets fusestatic="true" still keeps tool0 as a body."""
    path = tmp_path / "arm.urdf"
    text = UR5E_URDF.read_text()
    path.write_text(
        text.replace("</robot>", '<mujoco><compiler fusestatic="true"/></mujoco></robot>')
    )
    assert mujoco.MjSpec.from_file(str(path)).compiler.fusestatic
    model, site = urdf_model(path, "tool0")
    assert model.site_bodyid[model.site(site).id] == model.body("tool0").id
