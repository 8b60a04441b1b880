"""Any serial arm from an MJCF file (``load(path, site=...)``, issue 16): the example arms'
kinematics against independent DH computations and finite differences, joint subsets, the
solver on them, and every refusal."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from support import check_both, rx, rz, solved, tr

from jacobian_ik.models import InvalidInputError, load
from jacobian_ik.solvers import solve

EXAMPLES = Path(__file__).resolve().parents[1] / "models" / "examples"
ARM6, ARM7 = EXAMPLES / "arm6.xml", EXAMPLES / "arm7.xml"

#: UR5 standard DH (d, a, alpha) and Panda modified DH (a_{i-1}, d_i, alpha_{i-1}), as published.
UR5 = [(0.089159, 0, np.pi / 2), (0, -0.425, 0), (0, -0.39225, 0),
       (0.10915, 0, np.pi / 2), (0.09465, 0, -np.pi / 2), (0.0823, 0, 0)]  # fmt: skip
PANDA = [(0, 0.333, 0), (0, 0, -np.pi / 2), (0, 0.316, np.pi / 2), (0.0825, 0, np.pi / 2),
         (-0.0825, 0.384, -np.pi / 2), (0, 0, np.pi / 2), (0.088, 0, np.pi / 2)]  # fmt: skip


def ur5_frame(q):
    """Standard DH: T = prod Rz(q_i) Tz(d_i) Tx(a_i) Rx(alpha_i)."""
    T = np.eye(4)
    for qi, (d, a, alpha) in zip(q, UR5):
        T = T @ rz(qi) @ tr(0, 0, d) @ tr(a, 0, 0) @ rx(alpha)
    return T


def panda_frame(q):
    """Modified DH: T = prod Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q_i) Tz(d_i), then the flange."""
    T = np.eye(4)
    for qi, (a, d, alpha) in zip(q, PANDA):
        T = T @ rx(alpha) @ tr(a, 0, 0) @ rz(qi) @ tr(0, 0, d)
    return T @ tr(0, 0, 0.107)


def ur5_fk(q):
    return ur5_frame(q)[:3, 3]


def panda_fk(q):
    return panda_frame(q)[:3, 3]


@pytest.mark.parametrize(
    ("path", "site", "dh"), [(ARM6, "tool", ur5_fk), (ARM7, "flange", panda_fk)]
)
def test_example_arms_match_their_published_dh_kinematics(path, site, dh, rng):
    """FK equals an independent DH product, and J equals central differences of FK, at random
    configurations within the limits."""
    robot = load(path, site=site)
    assert robot.m == 3 and robot.n == len(UR5 if dh is ur5_fk else PANDA)
    q = robot.random_q(rng, 20)
    np.testing.assert_allclose(robot.fk(q), np.array([dh(v) for v in q]), atol=1e-12)
    h = 1e-6
    for v in q[:5]:
        fd = np.stack([(dh(v + h * e) - dh(v - h * e)) / (2 * h) for e in np.eye(robot.n)], axis=-1)
        np.testing.assert_allclose(robot.jacobian(v), fd, atol=1e-8)
    assert robot.jacobian(q).shape == (20, 3, robot.n)  # batch-first


def test_limits_home_and_joint_subsets():
    """Limits from jnt_range, home from the keyframe; with ``joints`` the others stay at their
    reference (0), so the subset's FK is the full FK with zeros there."""
    arm7 = load(ARM7, site="flange")
    np.testing.assert_allclose(arm7.lower[3], -3.0718)
    np.testing.assert_allclose(arm7.upper[5], 3.7525)
    assert arm7.limited.all() and arm7.within_limits(arm7.home)
    np.testing.assert_allclose(arm7.fk(arm7.home), [0.30689, 0.0, 0.59028], atol=1e-5)
    sub = load(ARM7, site="flange", joints=["joint6", "joint2", "joint4"])
    assert sub.n == 3 and sub.joint_names == ("joint2", "joint4", "joint6")  # base outwards
    q = np.array([0.3, -1.2, 2.0])
    full = np.zeros(7)
    full[[1, 3, 5]] = q
    np.testing.assert_allclose(sub.fk(q), panda_fk(full), atol=1e-12)
    np.testing.assert_allclose(sub.jacobian(q), arm7.jacobian(full)[:, [1, 3, 5]], atol=1e-12)


@pytest.mark.parametrize(("path", "site"), [(ARM6, "tool"), (ARM7, "flange")])
def test_solve_reaches_random_position_goals_with_restarts(path, site):
    """``solve`` with restarts=20 reaches >= 99 % of 200 random reachable goals (FK of random
    configurations within the limits), every answer within the limits."""
    robot = load(path, site=site)
    rng = np.random.default_rng(16)
    goals = robot.fk(robot.random_q(rng, 200))
    q0 = robot.random_q(rng, 200)
    res = solve(robot, q0, goals, tol=1e-6, restarts=20, seed=5)
    ok = np.asarray(res.status) == "converged"
    assert ok.mean() >= 0.99
    assert np.all(np.linalg.norm(robot.fk(res.q[ok]) - goals[ok], axis=-1) <= 1e-6)
    assert robot.within_limits(res.q, atol=1e-12).all()


BRANCHED = """<mujoco><worldbody>
  <body name="a"><joint name="j1" type="hinge" axis="0 0 1"/><geom size="0.1"/>
    <body name="b" pos="1 0 0"><joint name="j2" type="hinge" axis="0 0 1"/><geom size="0.1"/>
      <site name="tip" pos="1 0 0"/></body>
    <body name="c" pos="0 1 0"><joint name="j3" type="hinge" axis="0 0 1"/><geom size="0.1"/>
      <site name="other"/></body>
    <body name="d" pos="0 0 1"><joint name="ball" type="ball"/><geom size="0.1"/>
      <site name="on_ball"/></body>
    <body name="e" pos="0 0 -1"><joint name="rail" type="slide" axis="1 0 0"/><geom size="0.1"/>
      <site name="on_rail"/></body>
  </body></worldbody></mujoco>"""


@pytest.mark.parametrize(
    ("kwargs", "named"),
    [
        ({"site": "nope"}, "no site 'nope'"),
        ({}, "4 sites"),
        ({"site": "tip", "joints": ["j3"]}, "not on the chain"),
        ({"site": "tip", "joints": ["j9"]}, "no joint 'j9'"),
        ({"site": "tip", "joints": "j1"}, "list of joint names"),
        ({"site": "on_ball"}, "ball joint"),
        ({"site": "on_rail"}, "has no range"),
        ({"site": "tip", "task": "pose6"}, "`task`"),
        ({"site": "tip", "backend": "analytic"}, "mujoco"),
    ],
)
def test_bad_files_and_options_are_refused_by_name(tmp_path, kwargs, named):
    path = tmp_path / "branched.xml"
    path.write_text(BRANCHED)
    with pytest.raises(InvalidInputError, match=named):
        load(path, **kwargs)


def test_a_branch_is_fine_when_the_chain_is_serial(tmp_path):
    """The model may branch; the site's own chain (j1, j2) is what moves."""
    path = tmp_path / "branched.xml"
    path.write_text(BRANCHED)
    robot = load(str(path), site="tip")
    assert robot.joint_names == ("j1", "j2") and not robot.limited.any()
    np.testing.assert_allclose(robot.fk([0.0, np.pi / 2]), [1.0, 1.0, 0.0], atol=1e-12)


def test_missing_and_broken_files(tmp_path):
    with pytest.raises(InvalidInputError, match="no MJCF file"):
        load(tmp_path / "absent.xml")
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(InvalidInputError, match="MuJoCo cannot load"):
        load(broken)
    with pytest.raises(InvalidInputError, match="registered robot"):
        load("puma", site="tip")


@pytest.mark.parametrize(("path", "site"), [(ARM6, "tool"), (ARM7, "flange")])
def test_reach_v0_on_a_file_arm_passes_both_checkers_and_pinv_reaches_its_goals(path, site):
    """``gym.make("jacobian_ik/Reach-v1", robot=path, site=...)``: Gymnasium's and SB3's
    checkers pass with every warning an error, in joint and task control; the pinv policy
    reaches >= 90 % of 60 seeded goals within the 200-step limit."""
    import gymnasium as gym

    import jacobian_ik.envs
    from jacobian_ik.envs import ANY_REACH_ID, JacobianPolicy

    gym.register_envs(jacobian_ik.envs)
    for control in ("joint", "task"):
        env = gym.make(ANY_REACH_ID, robot=str(path), site=site, control=control)
        check_both(env)
    env = gym.make(ANY_REACH_ID, robot=path, site=site)
    assert env.unwrapped.robot.n == (6 if path == ARM6 else 7)
    policy = JacobianPolicy(env, "pinv")
    assert solved(env, lambda obs: policy.predict(obs)[0], range(60)) >= 54


def test_reach_v0_renders_a_file_arm_with_its_goal_in_view():
    """rgb_array frames of a file arm (its MJCF plus a goal marker): the marker is visible
    (MuJoCo segmentation) in >= 90 % of 40 seeded resets."""
    import gymnasium as gym

    from jacobian_ik.envs import ANY_REACH_ID

    env = gym.make(ANY_REACH_ID, robot=ARM7, site="flange", render_mode="rgb_array", width=240,
                   height=240)  # fmt: skip
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (240, 240, 3) and frame.std() > 5
    seen = 0
    for seed in range(40):
        env.reset(seed=100 + seed)
        seen += env.unwrapped._renderer.goal_pixels(env.unwrapped.q, env.unwrapped.goal) > 0
    assert seen >= 36


def test_reach_v0_takes_a_registered_robot_by_name():
    import gymnasium as gym

    from jacobian_ik.envs import ANY_REACH_ID

    env = gym.make(ANY_REACH_ID, robot="scara")
    assert env.unwrapped.robot.name == "scara" and env.unwrapped.backend == "analytic"
    with pytest.raises(InvalidInputError, match="mujoco"):
        gym.make(ANY_REACH_ID, robot=ARM6, site="tool", backend="analytic")


# ------------------------------------------------------------------ full-pose tasks (m = 6)
def test_rotation_error_is_the_log_map_of_r_goal_r_transposed(rng):
    """rotation_error(q_goal, q) equals scipy's rotation vector of R_goal R^T (an independent
    construction), whatever the quaternions' signs, for random rotations and near-identity and
    near-pi ones."""
    from scipy.spatial.transform import Rotation

    from jacobian_ik.models.robot import rotation_error

    a = Rotation.random(200, random_state=1)
    b = Rotation.random(200, random_state=2)
    small = a * Rotation.from_rotvec(1e-9 * rng.normal(size=(200, 3)))
    half_turn = a * Rotation.from_rotvec(np.pi * (1 - 1e-9) * _unit(rng.normal(size=(200, 3))))
    for goal in (b, small, half_turn):
        want = (goal * a.inv()).as_rotvec()
        qg = np.roll(goal.as_quat(), 1, axis=-1)  # scipy: (x, y, z, w)
        q = np.roll(a.as_quat(), 1, axis=-1)
        signs = np.where(rng.random((200, 1)) < 0.5, -1.0, 1.0)
        got = rotation_error(signs * qg, q)
        np.testing.assert_allclose(got, want, atol=1e-8)


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


@pytest.mark.parametrize(
    ("path", "site", "frame"), [(ARM6, "tool", ur5_frame), (ARM7, "flange", panda_frame)]
)
def test_pose_task_fk_and_jacobian(path, site, frame, rng):
    """task="pose": fk is position + unit quaternion (7 entries) whose rotation is the DH
    frame's (an independent product), the Jacobian 6 x n; near q0 the task error towards k(q0)
    changes by -J dq (finite differences of the error)."""
    from scipy.spatial.transform import Rotation

    robot = load(path, site=site, task="pose")
    q = robot.random_q(rng, 10)
    quat = np.roll(Rotation.from_matrix([frame(v)[:3, :3] for v in q]).as_quat(), 1, axis=-1)
    got = robot.fk(q)[:, 3:]
    np.testing.assert_allclose(np.abs(np.sum(got * quat, axis=-1)), 1.0, atol=1e-10)
    assert (robot.m, robot.goal_dim) == (6, 7) and robot.task_names[3:] == ("rx", "ry", "rz")
    q0 = robot.random_q(rng, 5)
    x0 = robot.fk(q0)
    np.testing.assert_allclose(robot.fk(q0)[:, :3], load(path, site=site).fk(q0), atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(x0[:, 3:], axis=-1), 1.0, atol=1e-12)
    h = 1e-6
    for q, x in zip(q0, x0):
        J = robot.jacobian(q)
        for j in range(robot.n):
            dq = h * np.eye(robot.n)[j]
            de = robot.task_error(robot.fk(q + dq), x) - robot.task_error(robot.fk(q - dq), x)
            np.testing.assert_allclose(-de / (2 * h), J[:, j], atol=1e-7)


@pytest.mark.parametrize(("path", "site"), [(ARM6, "tool"), (ARM7, "flange")])
def test_solve_reaches_random_pose_goals_with_restarts(path, site):
    """``solve`` computes the error through the robot (position difference and rotation
    vector): >= 99 % of 200 random reachable poses with restarts=20, each a real solution."""
    robot = load(path, site=site, task="pose")
    rng = np.random.default_rng(17)
    goals = robot.fk(robot.random_q(rng, 200))
    res = solve(robot, robot.random_q(rng, 200), goals, tol=1e-6, restarts=20, seed=3)
    ok = np.asarray(res.status) == "converged"
    assert ok.mean() >= 0.99
    err = np.linalg.norm(robot.task_error(robot.fk(res.q[ok]), goals[ok]), axis=-1)
    assert err.max() <= 1e-6 and robot.within_limits(res.q, atol=1e-12).all()


def test_pose_goals_are_checked():
    robot = load(ARM6, site="tool", task="pose")
    with pytest.raises(InvalidInputError, match=r"shape \(\.\.\., 7\)"):
        solve(robot, robot.home, [0.3, 0.1, 0.2])
    with pytest.raises(InvalidInputError, match="unit"):
        solve(robot, robot.home, [0.3, 0.1, 0.2, 1.0, 0.5, 0.0, 0.0])
    import gymnasium as gym

    env = gym.make("jacobian_ik/MethodSelect-v2", robot=ARM6, site="tool", task="pose")
    with pytest.raises(InvalidInputError, match="goal"):
        env.reset(options={"goal": [0.3, 0.1, 0.2]})


def test_the_measures_run_on_a_pose_task(rng):
    """Eq 15 and the task-space angle on the 6-joint arm's pose task (m = 6): equal to the
    angles computed here from their definitions, for every method."""
    from jacobian_ik.solvers import METHODS, method_matrix
    from jacobian_ik.solvers.paper.measures import angle_15, task_angle

    robot = load(ARM6, site="tool", task="pose")
    q = robot.random_q(rng, 50)
    goal = robot.fk(robot.random_q(rng, 50))
    e = robot.task_error(robot.fk(q), goal)
    J = robot.jacobian(q)
    M = J @ np.swapaxes(J, -1, -2)
    for name in METHODS:
        B = method_matrix(name, M, **({"alpha": "a1"} if METHODS[name].uses_alpha else {}))
        a, b = np.linalg.solve(M, e[..., None])[..., 0], (B @ e[..., None])[..., 0]
        cos15 = np.sum(a * b, -1) / np.linalg.norm(a, axis=-1) / np.linalg.norm(b, axis=-1)
        np.testing.assert_allclose(angle_15(M, B, e), np.arccos(np.clip(cos15, -1, 1)), atol=1e-6)
        u = (M @ b[..., None])[..., 0]
        cos_t = np.sum(e * u, -1) / np.linalg.norm(e, axis=-1) / np.linalg.norm(u, axis=-1)
        np.testing.assert_allclose(task_angle(M, B, e), np.arccos(np.clip(cos_t, -1, 1)), atol=1e-6)


def test_the_selector_env_on_a_file_arm():
    """``gym.make("jacobian_ik/MethodSelect-v2", robot=path, site=...)``: both checkers pass;
    the transpose gate solves most of 30 seeded tasks within the budget (each step a real
    MuJoCo iteration of the chosen method); a registered name still works."""
    import gymnasium as gym

    from jacobian_ik.envs import ANY_SELECT_ID, GatePolicy

    env = gym.make(ANY_SELECT_ID, robot=ARM6, site="tool")
    check_both(env)
    policy = GatePolicy.for_env(env.unwrapped, "transpose")
    n_solved = 0
    for seed in range(30):
        obs, _ = env.reset(seed=seed)
        done = False
        while not done:
            obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
            done = terminated or truncated
        n_solved += bool(terminated)
        assert info["distance"] >= 0 and np.isfinite(info["distance"])
    assert n_solved >= 24
    assert gym.make(ANY_SELECT_ID, robot="puma").unwrapped.robot.name == "puma"


def test_reach_v0_passes_a_registered_robots_task_variant_on():
    """robot="scara", task="xyphi": the env's kinematics are that variant (eq 23's
    coordinates), on the analytic backend."""
    import gymnasium as gym

    from jacobian_ik.envs import ANY_REACH_ID

    env = gym.make(ANY_REACH_ID, robot="scara", task="xyphi")
    assert env.unwrapped.robot.task_names == ("x", "y", "phi")
    assert env.unwrapped.robot.backend == "analytic"
    reference = gym.make(ANY_REACH_ID, robot="scara", task="xyphi", engine="numpy")
    obs, _ = env.reset(seed=0)
    ref, _ = reference.reset(seed=0)
    for _ in range(10):  # the compiled step follows the variant too
        action = env.action_space.sample()
        obs, reward, *_ = env.step(action)
        ref, ref_reward, *_ = reference.step(action)
        np.testing.assert_array_equal(obs, ref)
        assert reward == ref_reward


@pytest.mark.parametrize(("path", "site"), [(ARM6, "tool"), (ARM7, "flange")])
def test_reach_v0_on_a_pose_task(path, site):
    """task="pose" in the reach env: observations hold the position and quaternion of the site
    and of the goal and the 6-row error; both checkers pass in joint and task control, flat and
    goal-conditioned; the pinv policy reaches >= 90 % of 40 pose goals, and task-space control
    (a position displacement plus a rotation vector) driven along the error reaches them all."""
    import gymnasium as gym

    from jacobian_ik.envs import ANY_REACH_ID, JacobianPolicy

    for control in ("joint", "task"):
        for goal_conditioned in (False, True):
            env = gym.make(ANY_REACH_ID, robot=path, site=site, task="pose", control=control,
                           goal_conditioned=goal_conditioned)  # fmt: skip
            check_both(env)
    env = gym.make(ANY_REACH_ID, robot=path, site=site, task="pose")
    robot = env.unwrapped.robot
    obs, _ = env.reset(seed=0)
    np.testing.assert_allclose(obs[-6:], robot.task_error(env.unwrapped.x, env.unwrapped.goal),
                               rtol=1e-6, atol=1e-6)  # fmt: skip
    policy = JacobianPolicy(env, "pinv")
    task = gym.make(ANY_REACH_ID, robot=path, site=site, task="pose", control="task")
    step = task.unwrapped.task_step
    assert solved(env, lambda o: policy.predict(o)[0], range(40)) >= 36
    assert solved(task, lambda o: np.clip(o[-6:] / step, -1, 1), range(40)) == 40


def test_evaluate_runs_the_scripted_policies_on_a_file_arm(tmp_path, capsys):
    """``jacobian-ik evaluate --mjcf PATH --site S [--task pose]`` runs every scripted policy on
    the file's arm (its compiled chain; ``--backend mujoco`` MuJoCo's kinematics, the same
    results); --site without --mjcf and --mjcf with --agent are refused."""
    import json

    from jacobian_ik.envs.reach.evaluate import POLICIES
    from jacobian_ik.train.cli import main

    out = tmp_path / "e.json"
    argv = ["evaluate", "--mjcf", str(ARM6), "--site", "tool", "--task", "pose", "--episodes", "8"]
    assert main([*argv, "--json", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["backend"] == "chain" and doc["robot"].startswith("arm6")
    assert len(doc["rows"]) == len(POLICIES)
    assert main([*argv, "--backend", "mujoco", "--json", str(out)]) == 0
    cross = json.loads(out.read_text())
    assert cross["backend"] == "mujoco"
    for ours, theirs in zip(doc["rows"], cross["rows"]):
        assert ours["policy"] == theirs["policy"] and ours["success"] == theirs["success"]
    lev = next(r for r in doc["rows"] if r["policy"] == "levenberg")
    assert lev["success"] >= 0.75
    assert main(["evaluate", "--site", "tool"]) == 2
    assert "--mjcf" in capsys.readouterr().err
    assert main(["evaluate", "--mjcf", str(ARM6), "--agent"]) == 2
    assert main(["evaluate", "--mjcf", str(tmp_path / "none.xml")]) == 2


def _users_arm(path: Path) -> None:
    """An arm no file of the package describes: six hinges about z, y, y, z, y, z (a wrist
    offset, a slide-free chain), links of 0.12-0.35 m, limits of +-170 deg, a tool site."""
    rng = np.random.default_rng(11)
    axes = ["0 0 1", "0 1 0", "0 1 0", "0 0 1", "0 1 0", "0 0 1"]
    body, close = [], []
    for i, axis in enumerate(axes):
        off = rng.uniform(0.12, 0.35)
        pos = "0 0 0.1" if i == 0 else (f"{off:.3f} 0 0" if i in (2, 3) else f"0 0 {off:.3f}")
        body.append(f'<body name="b{i}" pos="{pos}"><joint name="q{i}" type="hinge" '
                    f'axis="{axis}" range="-2.967 2.967"/><geom size="0.03"/>')  # fmt: skip
        close.append("</body>")
    tool = '<site name="tool" pos="0.05 0.02 0.1"/>'
    path.write_text(
        '<mujoco><compiler angle="radian" autolimits="true"/><worldbody>'
        + "".join(body) + tool + "".join(close) + "</worldbody></mujoco>"
    )  # fmt: skip


def test_issue_16_acceptance_on_a_users_own_arm(tmp_path):
    """A user's own MJCF (written here, shipped nowhere): loads for position and pose, solve
    with restarts=20 reaches >= 99 % of random reachable position and pose goals, Reach-v1
    passes both checkers and its pinv policy reaches >= 90 % of its goals."""
    import gymnasium as gym

    from jacobian_ik.envs import ANY_REACH_ID, JacobianPolicy

    path = tmp_path / "my_arm.xml"
    _users_arm(path)
    rng = np.random.default_rng(5)
    for task in ("position", "pose"):
        robot = load(path, site="tool", task=task)
        assert robot.n == 6 and robot.m == (3 if task == "position" else 6)
        goals = robot.fk(robot.random_q(rng, 200))
        res = solve(robot, robot.random_q(rng, 200), goals, tol=1e-6, restarts=20, seed=1)
        assert np.mean(np.asarray(res.status) == "converged") >= 0.99
    env = gym.make(ANY_REACH_ID, robot=str(path), site="tool")
    check_both(env)
    policy = JacobianPolicy(env, "pinv")
    assert solved(env, lambda obs: policy.predict(obs)[0], range(50)) >= 45
