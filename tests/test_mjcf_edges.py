"""The edges of user robot files: every number the chain reads is checked at load, includes
resolve only to regular files, the home keyframe, the site messages, the reach scale, the
quaternion sign at 180 degrees, robots built from a compiled model (the file read once), and
the methods that cannot run with fewer joints than task rows."""

from __future__ import annotations

import os
import pickle
import threading
from pathlib import Path

import mujoco
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from jacobian_ik.envs.reach.env import ReachEnv
from jacobian_ik.models import InvalidInputError, load
from jacobian_ik.models.mjcf import robot_from_model
from jacobian_ik.models.mujoco_backend import MujocoRobot
from jacobian_ik.models.robot import rotation_error
from jacobian_ik.solvers import solve

#: A two-link arm whose numbers the tests replace one at a time.
ARM = """<mujoco model="edge">
  <compiler angle="radian"/>
  <worldbody>
    <body name="link1" pos="{body_pos}" quat="{body_quat}">
      <joint name="j1" type="hinge" axis="{axis}" pos="{joint_pos}" limited="true"
             range="{range}" ref="{ref}"/>
      <geom type="sphere" size="0.02"/>
      <body name="link2" pos="0.15 0 0">
        <joint name="j2" type="{j2_type}" axis="0 0 1" {j2_range}/>
        <geom type="sphere" size="0.02"/>
        <site name="tip" pos="{site_pos}" quat="{site_quat}"/>
      </body>
    </body>
  </worldbody>
  <keyframe><key name="home" qpos="{key} 0"/></keyframe>
</mujoco>
"""

GOOD = {
    "body_pos": "0 0 0.1", "body_quat": "1 0 0 0", "axis": "0 0 1", "joint_pos": "0 0 0",
    "range": "-2 2", "ref": "0", "j2_type": "hinge", "j2_range": "", "site_pos": "0.15 0 0",
    "site_quat": "1 0 0 0", "key": "0.5",
}  # fmt: skip


def arm_file(tmp_path: Path, **changes: str) -> Path:
    path = tmp_path / "edge.xml"
    path.write_text(ARM.format(**{**GOOD, **changes}))
    return path


#: (attribute, bad value, what the message must name).
BAD = [
    ("body_pos", "nan 0 0.1", r"body 'link1': `pos` must be finite"),
    ("body_pos", "1e12 0 0", r"body 'link1': `pos` must be finite and within \+-1e\+06 m"),
    ("body_quat", "nan 0 0 1", r"body 'link1': its orientation"),
    ("axis", "0 nan 1", r"joint 'j1': `axis`"),
    ("joint_pos", "inf 0 0", r"joint 'j1': `pos`"),
    ("range", "-inf inf", r"joint 'j1': `range`"),
    ("range", "nan 1", r"joint 'j1': `range`"),
    ("range", "-1e10 1e10", r"joint 'j1': `range` must be finite and within \+-1e\+09 rad"),
    ("ref", "nan", r"joint 'j1': `ref`"),
    ("key", "nan", r"keyframe 'home': `qpos` of joint 'j1'"),
    ("key", "-inf", r"keyframe 'home': `qpos` of joint 'j1'"),
    ("site_pos", "0.15 nan 0", r"site 'tip': `pos`"),
    ("site_pos", "2e6 0 0", r"site 'tip': `pos` must be finite and within"),
    ("site_quat", "1 0 inf 0", r"site 'tip': its orientation"),
]


@pytest.mark.parametrize(("attr", "value", "message"), BAD)
@pytest.mark.filterwarnings("ignore")
def test_a_non_finite_or_huge_number_on_the_chain_is_refused_naming_it(
    tmp_path, attr, value, message
):
    """NaN, inf or out-of-bound numbers that the chain reads are refused at load, naming the
    element and attribute (no OverflowError, no robot whose fk is NaN)."""
    with pytest.raises(InvalidInputError, match=message):
        load(arm_file(tmp_path, **{attr: value}), task="pose")


def test_a_huge_slide_range_is_refused_as_a_length(tmp_path):
    """A slide joint's range is a length: beyond 1e6 m it is refused naming the joint."""
    path = arm_file(tmp_path, j2_type="slide", j2_range='limited="true" range="-1e7 1"')
    with pytest.raises(InvalidInputError, match=r"joint 'j2': `range` .*1e\+06 m"):
        load(path)
    assert load(arm_file(tmp_path, j2_type="slide", j2_range='limited="true" range="-1 1"')).n == 2


def test_the_good_arm_loads_and_its_kinematics_are_finite(tmp_path):
    """The unchanged template loads (so each refusal above is due to its one bad number)."""
    robot = load(arm_file(tmp_path), task="pose")
    assert np.isfinite(robot.fk_jacobian(robot.home)[1]).all() and robot.home[0] == 0.5


def test_a_jacobian_that_disagrees_with_fk_is_refused(tmp_path):
    """A far-away geom on a branch of the chain's tree makes MuJoCo's Jacobian lose its digits
    (finite, but wrong): load with the MuJoCo backend compares it with differences of fk at home
    and refuses; the compiled chain, which reads no geom, gets it right."""
    xml = ARM.format(**GOOD).replace(
        '<body name="link2"',
        '<body name="far"><geom type="sphere" size="0.02" pos="1e300 0 0"/></body>\n'
        '      <body name="link2"',
    )
    path = tmp_path / "far.xml"
    path.write_text(xml)
    with pytest.raises(InvalidInputError, match="differs from the differences"):
        load(path, site="tip", backend="mujoco")
    chain = load(path, site="tip")
    q, h = chain.home, 1e-6
    diffs = [(chain.fk(q + h * ej) - chain.fk(q - h * ej)) / (2 * h) for ej in np.eye(chain.n)]
    np.testing.assert_allclose(chain.jacobian(q), np.stack(diffs, axis=-1), atol=1e-8)


def test_an_unnamed_only_site_is_refused_with_a_message(tmp_path):
    """The only site without a name: InvalidInputError asking for a name (not AssertionError)."""
    path = tmp_path / "unnamed.xml"
    path.write_text(ARM.format(**GOOD).replace('name="tip" ', ""))
    with pytest.raises(InvalidInputError, match="only site has no name"):
        load(path)


def test_naming_a_site_on_a_model_without_sites_says_so(tmp_path):
    """A site asked of a model with none: the message says the model has no sites."""
    path = tmp_path / "nosite.xml"
    path.write_text(
        ARM.format(**GOOD).replace('<site name="tip" pos="0.15 0 0" quat="1 0 0 0"/>', "")
    )
    with pytest.raises(InvalidInputError, match="the model has no sites: add a <site>"):
        load(path, site="tip")
    with pytest.raises(InvalidInputError, match=r"the model has tip$"):
        load(arm_file(tmp_path), site="tool")


def test_home_of_an_unlimited_hinge_is_kept_and_a_limited_one_clipped(tmp_path):
    """The home keyframe on an unlimited hinge is not clipped to +-pi; a limited joint's is
    clipped into its range."""
    path = tmp_path / "home.xml"
    path.write_text(ARM.format(**GOOD).replace('qpos="0.5 0"', 'qpos="3 4.5"'))
    robot = load(path)
    assert not robot.limited[1] and robot.home[1] == 4.5
    assert robot.limited[0] and robot.home[0] == 2.0


def _load_in_thread(path: Path, fifo: Path) -> BaseException | None:
    """Run load(path) in a thread; if it blocks on the FIFO, release it by opening the FIFO's
    write end (so a regression fails instead of hanging the suite)."""
    box: list[BaseException | None] = [None]

    def run() -> None:
        try:
            load(path)
        except BaseException as exc:  # handed to the test
            box[0] = exc

    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    thread.join(timeout=300.0)  # (loading may compile kernels first on a cold numba cache)
    blocked = thread.is_alive()
    if blocked:  # a reader waits on the FIFO: give it a writer, then EOF
        os.close(os.open(fifo, os.O_WRONLY | os.O_NONBLOCK))
        thread.join()
    assert not blocked, "load() blocked on the FIFO"
    return box[0]


@pytest.mark.parametrize("nested", [False, True])
def test_an_include_naming_a_fifo_is_refused_before_mujoco_opens_it(tmp_path, nested):
    """<include file=FIFO> (directly, or in an included file) is refused at once naming the
    file, before MuJoCo would open it and wait forever."""
    fifo = tmp_path / "parts.xml"
    os.mkfifo(fifo)
    main = tmp_path / "main.xml"
    if nested:
        (tmp_path / "middle.xml").write_text('<mujoco><include file="parts.xml"/></mujoco>')
        main.write_text('<mujoco><include file="middle.xml"/></mujoco>')
    else:
        main.write_text('<mujoco><include file="parts.xml"/></mujoco>')
    error = _load_in_thread(main, fifo)
    assert isinstance(error, InvalidInputError) and "not a regular file" in str(error)
    assert "parts.xml" in str(error)


def test_an_include_naming_a_folder_is_refused(tmp_path):
    """<include file=FOLDER> is refused as not a regular file."""
    (tmp_path / "sub").mkdir()
    main = tmp_path / "main.xml"
    main.write_text('<mujoco><include file="sub"/></mujoco>')
    with pytest.raises(InvalidInputError, match="not a regular file"):
        load(main)


def test_includes_of_regular_files_still_load(tmp_path):
    """An arm split over a main file and an include in a subfolder loads as one file would."""
    (tmp_path / "sub").mkdir()
    body = ARM.format(**GOOD).replace('<mujoco model="edge">', "<mujoco>")
    (tmp_path / "sub" / "arm.xml").write_text(body)
    main = tmp_path / "main.xml"
    main.write_text('<mujoco model="split"><include file="sub/arm.xml"/></mujoco>')
    np.testing.assert_array_equal(
        load(main).fk([0.3, 0.2]), load(arm_file(tmp_path)).fk([0.3, 0.2])
    )


def test_a_short_arms_pose_defaults_scale_with_its_position_reach(tmp_path):
    """A 0.3 m arm: the pose task's tolerance, goal distances and workspace equal the position
    task's (the reach is measured on positions, not on the quaternion)."""
    path = arm_file(tmp_path)
    pos, pose = load(path).spec.reach, load(path, task="pose").spec.reach
    assert pos is not None and pose is not None
    assert pose.tolerance == pos.tolerance < 0.002 * 0.5
    assert (pose.goal_distance, pose.workspace) == (pos.goal_distance, pos.workspace)


unit = st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(
    lambda v: 0.1 < np.linalg.norm(v)
)


@st.composite
def quaternions(draw: st.DrawFn) -> np.ndarray:
    """Unit quaternions, a third of them with w == 0 exactly (a half turn)."""
    v = np.array(draw(unit))
    if draw(st.integers(0, 2)) == 0:
        v[0] = 0.0
        if not np.linalg.norm(v[1:]) > 0.1:
            v[1:] = (1.0, 0.0, 0.0)
    return v / np.linalg.norm(v)


@given(quaternions(), quaternions(), st.booleans())
def test_rotation_error_does_not_depend_on_either_quaternions_sign(goal, q, identity):
    """For all unit quaternions (w == 0 exactly included, and half turns against the identity):
    rotation_error(g, q) == rotation_error(-g, q) == rotation_error(g, -q), bit for bit."""
    if identity:
        q = np.array([1.0, 0.0, 0.0, 0.0])
    ref = rotation_error(goal, q)
    assert np.array_equal(rotation_error(-goal, q), ref)
    assert np.array_equal(rotation_error(goal, -q), ref)
    assert np.array_equal(rotation_error(-goal, -q), ref)


def test_a_half_turn_follows_the_stated_rule():
    """At exactly 180 degrees the axis is the one whose first nonzero entry is positive."""
    for v in ([0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -0.6, 0.8], [0.0, 0.0, 0.0, -1.0]):
        err = rotation_error(np.array(v), np.array([1.0, 0.0, 0.0, 0.0]))
        first = err[np.flatnonzero(err)[0]]
        assert first > 0 and np.isclose(np.linalg.norm(err), np.pi)


def test_a_robot_from_a_compiled_model_needs_no_file(tmp_path):
    """robot_from_model and MujocoRobot(spec, model=...) build the arm of an MjModel compiled
    from a string (no file anywhere), and it pickles with its model."""
    model = mujoco.MjModel.from_xml_string(ARM.format(**GOOD))
    robot = robot_from_model(model, name="edge", source="edge.xml", task="pose")
    reference = load(arm_file(tmp_path), task="pose")
    q = reference.random_q(np.random.default_rng(0), 5)
    np.testing.assert_array_equal(robot.fk(q), reference.fk(q))
    again = MujocoRobot(robot.spec, model=model)
    assert again.model is model and again.spec.model is model
    copy = pickle.loads(pickle.dumps(robot))
    np.testing.assert_array_equal(copy.fk_jacobian(q)[1], robot.fk_jacobian(q)[1])


def test_load_builds_the_robot_from_the_model_it_compiled(tmp_path):
    """The loaded robot's spec carries the model the robot evaluates (one compile, no second
    read of the file)."""
    robot = load(arm_file(tmp_path))
    assert robot.spec.model is robot.model and robot.spec.scene is not None


@pytest.mark.parametrize("change", ["delete", "rewrite"])
def test_an_env_keeps_the_loaded_arm_when_its_file_changes(tmp_path, change):
    """Load an arm, delete or rewrite its file, then make the reach env on its spec: reset,
    step and render(rgb_array) work, on the loaded robot (same fk), not on the file."""
    path = arm_file(tmp_path)
    robot = load(path, backend="mujoco")
    if change == "delete":
        path.unlink()
    else:
        path.write_text(ARM.format(**{**GOOD, "site_pos": "0.4 0 0", "body_pos": "0 0 0.3"}))
    env = ReachEnv(robot=robot.spec, backend="mujoco", render_mode="rgb_array", width=64, height=64)
    try:
        env.reset(seed=0)
        env.step(env.action_space.sample())
        frame = env.render()
        assert frame is not None and frame.shape == (64, 64, 3) and frame.any()
        q = robot.random_q(np.random.default_rng(1), 4)
        np.testing.assert_array_equal(env.robot.fk(q), robot.fk(q))
        goal = env.unwrapped.goal
        assert env.unwrapped._renderer.goal_pixels(env.unwrapped.q, goal) >= 0
    finally:
        env.close()


def five_joint_pose_arm(tmp_path: Path):
    arm = Path(__file__).resolve().parents[1] / "models" / "examples" / "arm6.xml"
    return load(arm, site="tool", task="pose", joints=[f"joint{i}" for i in range(1, 6)])


@pytest.mark.parametrize("method", ["pinv", "adjoint"])
def test_full_rank_methods_are_refused_with_fewer_joints_than_task_rows(tmp_path, method):
    """pinv and adjoint on the pose task of a 5-joint arm (M = J J^T 6 x 6 of rank 5): solve
    raises before any work naming the method and the reason."""
    robot = five_joint_pose_arm(tmp_path)
    goal = robot.fk(robot.home)
    with pytest.raises(
        InvalidInputError, match=rf"`method` '{method}' needs M = J J\^T invertible"
    ):
        solve(robot, robot.home, goal, method=method)


@pytest.mark.parametrize("method", ["levenberg", "lm", "mlm", "transpose", "approx1", "approx2"])
def test_other_methods_still_run_with_fewer_joints_than_task_rows(tmp_path, method):
    """The methods that need no invertible M run on the 5-joint pose arm (a goal at the start
    converges at once)."""
    robot = five_joint_pose_arm(tmp_path)
    result = solve(robot, robot.home, robot.fk(robot.home), method=method, max_iter=5)
    assert result.status == "converged"
