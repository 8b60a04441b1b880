"""Properties of arms loaded from generated MJCF files and of pose goals (hypothesis).

Profiles as ``tests/conftest.py`` (``--hypothesis-profile=long``: 10 000 cases per property).
Every generated chain is checked against MuJoCo evaluating the same model (an independent
computation), and every answer of the solver against MuJoCo's FK.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from jacobian_ik.models import InvalidInputError, load
from jacobian_ik.solvers import solve

EXAMPLES = Path(__file__).resolve().parents[1] / "models" / "examples"

finite = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
vec3 = st.tuples(finite, finite, finite)
axis = vec3.filter(lambda v: math.sqrt(sum(c * c for c in v)) > 1e-3)
quat = st.tuples(finite, finite, finite, finite).filter(
    lambda v: math.sqrt(sum(c * c for c in v)) > 1e-3
)
joint = st.fixed_dictionaries(
    {
        "kind": st.sampled_from(["hinge", "hinge", "slide"]),
        "axis": axis,
        "pos": vec3,
        "ref": st.floats(-0.5, 0.5),
        "low": st.floats(-8.0, -0.1),
        "high": st.floats(0.1, 8.0),
        "limited": st.booleans(),
    }
)
link = st.fixed_dictionaries(
    {"pos": vec3, "quat": quat, "joints": st.lists(joint, min_size=0, max_size=2)}
)


def _fmt(values) -> str:
    return " ".join(repr(float(v)) for v in values)


def _mjcf(links: list[dict], site_pos, site_quat) -> str:
    """A serial chain of ``links`` (each a body with up to two joints) ending in site "tip"."""
    body, close, count = "", "", 0
    for i, lk in enumerate(links):
        body += f'<body name="b{i}" pos="{_fmt(lk["pos"])}" quat="{_fmt(lk["quat"])}">'
        body += '<geom type="sphere" size="0.02" mass="0.1"/>'
        for jt in lk["joints"]:
            limited = jt["limited"] or jt["kind"] == "slide"
            span = f'limited="true" range="{jt["low"]!r} {jt["high"]!r}"' if limited else ""
            body += (
                f'<joint name="j{count}" type="{jt["kind"]}" axis="{_fmt(jt["axis"])}" '
                f'pos="{_fmt(jt["pos"])}" ref="{jt["ref"]!r}" armature="0.01" {span}/>'
            )
            count += 1
        close += "</body>"
    site = f'<site name="tip" pos="{_fmt(site_pos)}" quat="{_fmt(site_quat)}"/>'
    return f"<mujoco><worldbody>{body}{site}{close}</worldbody></mujoco>", count


@given(
    links=st.lists(link, min_size=1, max_size=5),
    site_pos=vec3,
    site_quat=quat,
    seed=st.integers(0, 2**31),
)
def test_a_generated_chain_equals_mujoco(tmp_path_factory, links, site_pos, site_quat, seed):
    """Any generated serial chain with a joint loads; its compiled chain's pose and Jacobian
    equal MuJoCo's on the same model within 1e-9 at random configurations, and both are
    finite."""
    xml, count = _mjcf(links, site_pos, site_quat)
    path = tmp_path_factory.mktemp("chain") / "arm.xml"
    path.write_text(xml)
    if count == 0:
        with pytest.raises(InvalidInputError, match="no joint"):
            load(path, site="tip")
        return
    robot = load(path, site="tip", task="pose")
    mj = load(path, site="tip", task="pose", backend="mujoco")
    q = robot.random_q(np.random.default_rng(seed), 8)
    x, J = robot.fk_jacobian(q)
    xm, Jm = mj.fk_jacobian(q)
    assert np.isfinite(x).all() and np.isfinite(J).all()
    np.testing.assert_allclose(x[:, :3], xm[:, :3], atol=1e-9)
    np.testing.assert_allclose(robot.task_error(x, xm), 0.0, atol=1e-9)
    np.testing.assert_allclose(J, Jm, atol=1e-9)


@given(
    links=st.lists(link, min_size=1, max_size=4),
    where=st.sampled_from(["pos", "quat", "axis"]),
    bad=st.sampled_from([math.nan, math.inf, -math.inf, 1e12]),
    index=st.integers(0, 3),
)
def test_a_bad_number_in_a_generated_chain_is_refused(tmp_path_factory, links, where, bad, index):
    """A NaN, an infinity or a length beyond the package's bound in a body position, a body
    orientation or a joint axis on the chain is refused at load (InvalidInputError), never
    loaded into NaN kinematics."""
    links = [dict(lk, joints=lk["joints"] or [dict(JOINT)]) for lk in links]
    target = links[index % len(links)]
    if where == "axis":
        jt = dict(target["joints"][0])
        jt["axis"] = (bad, 0.0, 1.0)
        target["joints"] = [jt, *target["joints"][1:]]
    elif where == "quat":
        target["quat"] = (bad, 0.0, 0.0, 1.0)
    else:
        target["pos"] = (bad, 0.0, 0.0)
    if where != "pos" and math.isfinite(bad):
        return  # a large axis or quaternion entry is only normalised: a valid model
    xml, _ = _mjcf(links, (0.1, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0))
    path = tmp_path_factory.mktemp("bad") / "arm.xml"
    path.write_text(xml)
    with pytest.raises(InvalidInputError):
        load(path, site="tip")


JOINT = {"kind": "hinge", "axis": (0.0, 0.0, 1.0), "pos": (0.0, 0.0, 0.0), "ref": 0.0,
         "low": -1.0, "high": 1.0, "limited": True}  # fmt: skip

_ARMS = {name: load(EXAMPLES / f"{name}.xml", site="tool", task="pose")
         for name in ("ur5e", "panda", "gen3", "youbot")}  # fmt: skip


@given(name=st.sampled_from(sorted(_ARMS)), seed=st.integers(0, 2**31), far=st.booleans())
def test_pose_goals_converge_only_where_they_hold(name, seed, far):
    """Pose goals (reachable: FK of a configuration; or pushed 10 m away): every task reported
    converged is within tol of its goal by MuJoCo's FK on the same model and within the joint
    limits; nothing returned is NaN; a goal 10 m away never converges."""
    robot = _ARMS[name]
    rng = np.random.default_rng(seed)
    goal = robot.fk(robot.random_q(rng, 4))
    if far:
        goal[:, :3] += 10.0
    q0 = robot.random_q(rng, 4)
    res = solve(robot, q0, goal, tol=1e-6, restarts=3, seed=seed)
    mj = load(robot.spec.xml, site="tool", task="pose", backend="mujoco")
    err = np.linalg.norm(mj.task_error(mj.fk(res.q), goal), axis=-1)
    assert np.isfinite(res.q).all() and np.isfinite(res.error).all()
    assert np.all(err[res.converged] <= 1e-6 * (1 + 1e-9))
    assert np.all(robot.within_limits(res.q, atol=1e-12))
    if far:
        assert not res.converged.any()
