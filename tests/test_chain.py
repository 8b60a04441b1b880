"""The compiled serial chain of a file arm (models/chain.py) and the solver on it.

Independent computations: MuJoCo's ``mj_kinematics`` + ``mj_comPos`` + ``mj_jacSite`` on a fresh
model, central differences of fk, the numpy reference loop against the compiled kernel.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import mujoco
import numpy as np
import pytest

from jacobian_ik.models import InvalidInputError, load
from jacobian_ik.models.chain import ChainRobot, fk_jacobian_numpy
from jacobian_ik.models.jit import kernel_spec
from jacobian_ik.solvers import solve
from jacobian_ik.solvers.limits import into_limits, wrapping

EXAMPLES = Path(__file__).resolve().parents[1] / "models" / "examples"
ARMS = sorted(p.stem for p in EXAMPLES.glob("*.xml"))
SITES = {"arm7": "flange"}

#: A chain with what a DH table does not have: an off-axis and a reversed hinge, anchors off the
#: body origin, a slide, nonzero refs, a joint held still (not in ``joints``) and a turned site.
ODD = """
<mujoco>
  <worldbody>
    <body name="b1" pos="0.1 0 0.2" quat="0.9 0.1 0.3 0.2">
      <joint name="j1" type="hinge" axis="0.3 -0.5 0.8" pos="0.05 0.02 0" ref="0.3"
             range="-2 2" limited="true"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03"/>
      <body name="b2" pos="0.3 0 0" euler="0.4 -0.2 1.0">
        <joint name="j2" type="slide" axis="1 1 0" ref="0.1" range="-0.2 0.3" limited="true"/>
        <joint name="held" type="hinge" axis="0 1 0" range="-1 1" limited="true"/>
        <geom type="capsule" fromto="0 0 0 0 0.3 0" size="0.03"/>
        <body name="b3" pos="0 0.3 0.05">
          <joint name="j3" type="hinge" axis="0 0 -1" pos="0 0.01 0.02"/>
          <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02"/>
          <body name="b4" pos="0.2 0 0" quat="0.5 0.5 -0.5 0.5">
            <joint name="j4" type="hinge" axis="1 0 0" range="-7 7" limited="true"/>
            <geom type="sphere" size="0.02"/>
            <site name="tip" pos="0.03 0.02 0.1" euler="0.3 0.2 0.1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def _arm(name: str, task: str = "pose", backend: str | None = None):
    return load(EXAMPLES / f"{name}.xml", site=SITES.get(name, "tool"), task=task, backend=backend)


def _mujoco(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Site position, rotation matrix and the 6 x n Jacobian from a fresh MjModel."""
    model = mujoco.MjModel.from_xml_path(robot.spec.xml) if robot.spec.model is None else None
    model = robot.spec.model if model is None else model
    data = mujoco.MjData(model)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in robot.spec.joints]
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, robot.spec.site)
    data.qpos[:] = model.qpos0
    data.qpos[model.jnt_qposadr[ids]] = q
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, jacr, site)
    dof = model.jnt_dofadr[ids]
    pose = np.concatenate([data.site_xpos[site], data.site_xmat[site]])
    return pose, np.vstack([jacp[:, dof], jacr[:, dof]])


def _quat_matrix(quat: np.ndarray) -> np.ndarray:
    mat = np.empty(9)
    mujoco.mju_quat2Mat(mat, quat)
    return mat


def _assert_equals_mujoco(robot, q: np.ndarray, x: np.ndarray, J: np.ndarray) -> None:
    """The chain's pose ``x`` and Jacobian ``J`` at each row of ``q`` equal a fresh MuJoCo
    model's (position, rotation matrix, 6 x n Jacobian) within 1e-12."""
    for k in range(len(q)):
        pose, jac = _mujoco(robot, q[k])
        np.testing.assert_allclose(x[k, :3], pose[:3], atol=1e-12)
        np.testing.assert_allclose(_quat_matrix(x[k, 3:]), pose[3:], atol=1e-12)
        np.testing.assert_allclose(J[k], jac, atol=1e-12)


@pytest.mark.parametrize("name", ARMS)
def test_chain_equals_mujoco_on_every_example_arm(name):
    """FK (position and rotation) and the world-frame 6 x n Jacobian of the compiled chain equal
    MuJoCo's on a fresh model within 1e-12 at 40 random configurations; its numpy twin equals
    the compiled one within 1e-13."""
    robot = _arm(name)
    assert isinstance(robot, ChainRobot) and kernel_spec(robot) is not None
    q = robot.random_q(np.random.default_rng(7), 40)
    x, J = robot.fk_jacobian(q)
    xn, Jn = fk_jacobian_numpy(robot.chain_params, q, pose=True)
    np.testing.assert_allclose(xn, x, atol=1e-13)
    np.testing.assert_allclose(Jn, J, atol=1e-13)
    _assert_equals_mujoco(robot, q, x, J)


def test_chain_of_an_odd_arm_equals_mujoco_and_differences(tmp_path):
    """Off-axis, reversed, offset and slide joints, refs, a held joint and a turned site: the
    chain's pose and Jacobian equal MuJoCo's (1e-12) and central differences of fk (1e-7)."""
    path = tmp_path / "odd.xml"
    path.write_text(ODD)
    robot = load(path, site="tip", task="pose", joints=["j1", "j2", "j3", "j4"])
    mj = load(path, site="tip", task="pose", joints=["j1", "j2", "j3", "j4"], backend="mujoco")
    q = robot.random_q(np.random.default_rng(3), 30)
    x, J = robot.fk_jacobian(q)
    xm, Jm = mj.fk_jacobian(q)
    np.testing.assert_allclose(x[:, :3], xm[:, :3], atol=1e-12)
    np.testing.assert_allclose(J, Jm, atol=1e-12)
    np.testing.assert_allclose(robot.task_error(x, xm), 0.0, atol=1e-12)  # the same rotation
    h = 1e-6
    for k in range(5):
        cols = []
        for j in range(robot.n):
            dq = np.zeros(robot.n)
            dq[j] = h
            # the rotation rows by the rotation vector between the two poses
            e = robot.task_error(robot.fk(q[k] - dq), robot.fk(q[k] + dq)) / (2 * h)
            cols.append(e)
        np.testing.assert_allclose(np.stack(cols, axis=-1), J[k], atol=1e-7)


@pytest.mark.parametrize("name", ["ur5e", "panda", "youbot"])
@pytest.mark.parametrize("task", ["position", "pose"])
def test_engines_agree_on_file_arms(name, task):
    """On file arms (m = 3 and the pose's m = 6) the compiled kernel and the numpy loop give
    the same status on every task for levenberg and lm (the default's family), and on all but
    1 % of the tasks for the other methods the kernel runs (their slow creeping ends decide
    between ``limit``, ``stalled`` and ``max_iter`` at rounding level: the kernel inverts by
    Gauss-Jordan, numpy by LAPACK), with and without joint limits and restarts; converged tasks
    are within tol by an independent MuJoCo FK, and q within the limits."""
    robot = _arm(name, task)
    mj = _arm(name, task, backend="mujoco")
    rng = np.random.default_rng(11)
    q0, goal = robot.random_q(rng, 40), robot.fk(robot.random_q(rng, 40))
    methods = ["levenberg", "lm", "pinv", "transpose", "mlm", "approx1", "approx2"]
    if robot.n < robot.m:
        methods.remove("pinv")  # refused: M is singular by construction
    grid = itertools.product(methods, (True, False), (0, 3))
    mismatched = total = 0
    for method, limits, restarts in grid:
        kw = dict(tol=1e-6, joint_limits=limits, restarts=restarts, seed=2, max_iter=60)
        ref = solve(robot, q0, goal, method, engine="numpy", **kw)
        out = solve(robot, q0, goal, method, engine="numba", **kw)
        if method in ("levenberg", "lm"):
            np.testing.assert_array_equal(out.status, ref.status, err_msg=f"{method} {kw}")
        else:
            mismatched += int(np.sum(out.status != ref.status))
            total += out.status.size
        err = np.linalg.norm(mj.task_error(mj.fk(out.q), goal), axis=-1)
        assert np.all(err[out.converged] <= 1e-6 * (1 + 1e-9)), (method, kw)
        if limits:
            assert np.all(robot.within_limits(out.q, atol=1e-12)), (method, kw)
    assert mismatched <= 0.01 * total, (mismatched, total)


def test_the_parts_test_in_both_engines():
    """tol_pos / tol_rot: converged tasks have their position error within tol_pos and their
    rotation angle within tol_rot by an independent MuJoCo FK, in both engines, with equal
    statuses; giving tol with them, or tol_rot on a position task, is refused by name."""
    robot, mj = _arm("iiwa14"), _arm("iiwa14", backend="mujoco")
    rng = np.random.default_rng(5)
    q0, goal = robot.random_q(rng, 60), robot.fk(robot.random_q(rng, 60))
    kw = dict(tol_pos=1e-4, tol_rot=1e-2, restarts=5, seed=1)
    a = solve(robot, q0, goal, **kw)
    b = solve(robot, q0, goal, engine="numpy", **kw)
    np.testing.assert_array_equal(a.status, b.status)
    assert a.test == "parts" and a.converged.mean() > 0.9
    e = mj.task_error(mj.fk(a.q), goal)
    assert np.all(np.linalg.norm(e[a.converged, :3], axis=-1) <= 1e-4)
    assert np.all(np.linalg.norm(e[a.converged, 3:], axis=-1) <= 1e-2)
    assert np.any(np.linalg.norm(e[a.converged, 3:], axis=-1) > 1e-4)  # a loose rotation bound
    np.testing.assert_allclose(a.position_error, np.linalg.norm(e[:, :3], axis=-1), atol=1e-12)
    with pytest.raises(InvalidInputError, match="tol_pos"):
        solve(robot, q0, goal, tol=1e-6, tol_pos=1e-4)
    with pytest.raises(InvalidInputError, match="tol_rot"):
        solve(_arm("iiwa14", "position"), q0, goal[:, :3], tol_rot=1e-3)


def test_pose_goals_as_homogeneous_transforms():
    """(N, 4, 4) transforms solve as the same poses given as position + quaternion (within
    rounding of the conversion), and a transform that is not one is refused."""
    robot = _arm("ur5e")
    rng = np.random.default_rng(2)
    x = robot.fk(robot.random_q(rng, 50))
    T = np.zeros((50, 4, 4))
    T[:, 3, 3] = 1.0
    T[:, :3, 3] = x[:, :3]
    T[:, :3, :3] = np.stack([_quat_matrix(v).reshape(3, 3) for v in x[:, 3:]])
    q0 = np.broadcast_to((robot.lower + robot.upper) / 2, (50, robot.n))
    a = solve(robot, q0, T, restarts=10, seed=0)
    assert a.converged.all()
    np.testing.assert_allclose(robot.task_error(robot.fk(a.q), x), 0.0, atol=2e-6)
    bad = T.copy()
    bad[:, :3, :3] *= 1.1
    with pytest.raises(InvalidInputError, match="homogeneous"):
        solve(robot, q0, bad)


def test_joints_wider_than_a_turn_wrap():
    """On a UR5e (every joint +-2 pi) the solver steps modulo 2 pi: the returned q lies within
    the limits, no task ends ``limit``, and more tasks converge than with the same arm's limits
    blocking (the measured effect); into_limits moves a joint by whole turns only."""
    robot = _arm("ur5e", "position")
    assert wrapping(robot).all()
    rng = np.random.default_rng(0)
    q0, goal = robot.random_q(rng, 400), robot.fk(robot.random_q(rng, 400))
    wrap = solve(robot, q0, goal, tol=1e-6)
    spec = robot.spec.__class__(**{**robot.spec.__dict__, "wraps": False})
    blocked = solve(ChainRobot(spec), q0, goal, tol=1e-6)
    assert np.all(robot.within_limits(wrap.q))
    assert not np.any(wrap.status == "limit")
    assert np.any(blocked.status == "limit")
    assert wrap.converged.sum() > blocked.converged.sum()
    q = np.array([[7.0, -7.0, 6.0, -6.0, 20.0, 0.5]])
    moved = into_limits(robot, q)
    turns = (moved - q) / (2 * np.pi)
    np.testing.assert_allclose(turns, np.round(turns), atol=1e-12)
    assert robot.within_limits(moved).all()


def test_the_papers_robots_keep_blocking_limits():
    """The built-in PUMA (its +-266 deg wrist is wider than a turn) keeps the paper's blocking
    limits: no joint wraps."""
    assert not wrapping(load("puma")).any()


def test_a_urdf_arm_is_the_same_chain_as_its_mjcf():
    """ur5e.urdf (tool0) through load(body=...) has the same kinematics as ur5e.xml's tool site
    and runs on the compiled kernel; a URDF named without `body` is refused."""
    urdf = load(EXAMPLES / "ur5e.urdf", body="tool0", task="pose")
    xml = _arm("ur5e")
    assert isinstance(urdf, ChainRobot) and kernel_spec(urdf) is not None
    q = xml.random_q(np.random.default_rng(1), 30)
    np.testing.assert_allclose(urdf.task_error(urdf.fk(q), xml.fk(q)), 0.0, atol=1e-12)
    np.testing.assert_allclose(urdf.jacobian(q), xml.jacobian(q), atol=1e-12)
    with pytest.raises(InvalidInputError, match="body"):
        load(EXAMPLES / "ur5e.urdf")


#: A site MuJoCo's compiler takes as its body's frame (a quaternion 6e-8 from the identity:
#: ``site_sameframe`` BODY), one at its body's inertial frame (INERTIA), and one with the body's
#: rotation but its own offset (BODYROT), under a body turned half a turn.
SAMEFRAME = """<mujoco><worldbody>
  <body name="a" pos="0 0 1" quat="0 0 0 1"><joint name="j1" type="hinge" axis="0 0 1"/>
    <geom type="sphere" size="0.05" pos="0.2 0.1 0.3" mass="1"/>
    <body name="b" pos="0.4 0 0" quat="0.9 0.1 0.3 0.2"><joint name="j2" type="hinge" axis="0 1 0"/>
      <inertial pos="0.1 0.05 0" quat="0.8 0.2 0.1 0.3" mass="1" diaginertia="1 1 1"/>
      <site name="body" pos="0 0 0" quat="1 5.960464477539063e-08 0 0"/>
      <site name="inertia" pos="0.1 0.05 0" quat="0.8 0.2 0.1 0.3"/>
      <site name="bodyrot" pos="0.3 0.2 0.1" quat="1 1e-9 0 0"/>
      <site name="own" pos="0.3 0.2 0.1" quat="0.7 0.1 0.7 0.1"/>
    </body>
  </body></worldbody></mujoco>"""


@pytest.mark.parametrize("site", ["body", "inertia", "bodyrot", "own"])
def test_a_site_is_where_mujoco_puts_it(tmp_path, site):
    """MuJoCo places a site whose frame its compiler found equal to the body's (or the body's
    inertial frame) at that frame, not at its own pos/quat (found by the hypothesis campaign:
    a site quaternion 6e-8 from the identity was a 1e-7 rad difference): the chain follows."""
    path = tmp_path / "sameframe.xml"
    path.write_text(SAMEFRAME)
    robot = load(path, site=site, task="pose")
    model = robot.spec.model
    kinds = {
        "body": mujoco.mjtSameFrame.mjSAMEFRAME_BODY,
        "inertia": mujoco.mjtSameFrame.mjSAMEFRAME_INERTIA,
        "bodyrot": mujoco.mjtSameFrame.mjSAMEFRAME_BODYROT,
        "own": mujoco.mjtSameFrame.mjSAMEFRAME_NONE,
    }
    sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, site)
    assert int(model.site_sameframe[sid]) == int(kinds[site])  # the case this checks
    q = robot.random_q(np.random.default_rng(5), 20)
    x, J = robot.fk_jacobian(q)
    _assert_equals_mujoco(robot, q, x, J)


def test_an_arm_whose_site_only_turns_loads_with_positive_defaults(tmp_path):
    """A site on the joint axis at the origin never moves (reach 0): the arm loads, its pose
    task solves, and the env defaults are scaled by the 1 cm floor (MuJoCo refused the render
    scene's marker of size 0 before)."""
    from jacobian_ik.models.mjcf import MIN_REACH

    path = tmp_path / "turn.xml"
    path.write_text(
        '<mujoco><worldbody><body name="a"><joint name="j" type="hinge" axis="0 0 1"/>'
        '<geom type="sphere" size="0.05"/><site name="tip"/></body></worldbody></mujoco>'
    )
    robot = load(path, site="tip", task="pose")
    assert robot.spec.reach.tolerance > 0 and robot.spec.reach.workspace >= MIN_REACH
    goal = robot.fk(np.array([0.7]))
    assert solve(robot, np.array([0.0]), goal, tol=1e-9).status == "converged"
