"""The env kernels on arms from files (compiled chain), position and full-pose tasks: the reach
step (:mod:`jacobian_ik.envs.reach.kernel`) and the selector's kernel
(:mod:`jacobian_ik.envs.select.kernel`) equal their numpy references bit for bit, step by step."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import jacobian_ik.envs
from jacobian_ik.envs import MethodSelectVectorEnv, ReachVectorEnv, SelectCore
from jacobian_ik.envs.common.defaults import any_robot
from jacobian_ik.models import load

gym.register_envs(jacobian_ik.envs)

EXAMPLES = Path(__file__).resolve().parents[1] / "models" / "examples"
#: Every example MJCF arm with its end-effector site ("tool"; arm7 names its only site flange).
ARMS = {path.stem: str(path) for path in sorted(EXAMPLES.glob("*.xml"))}
TASKS = ("position", "pose")


def _site(name: str) -> str | None:
    return None if name == "arm7" else "tool"


def _robot(name: str, task: str):
    return load(ARMS[name], site=_site(name), task=task)


def _make(env_id: str, name: str, task: str, engine: str, **kw: str) -> gym.Env:
    return gym.make(env_id, robot=ARMS[name], site=_site(name), task=task, engine=engine, **kw)


def test_file_arm_envs_run_the_compiled_chain_by_default():
    """Reach-v1 and MethodSelect-v2 with robot=path use the chain backend and their kernels
    (engine="auto"), for position and pose tasks; backend="mujoco" keeps the numpy path."""
    for task in TASKS:
        reach = gym.make("jacobian_ik/Reach-v1", robot=ARMS["panda"], site="tool", task=task)
        select = gym.make(
            "jacobian_ik/MethodSelect-v2", robot=ARMS["panda"], site="tool", task=task
        )
        assert reach.unwrapped.robot.backend == select.unwrapped.robot.backend == "chain"
        assert reach.unwrapped.kernel is not None and select.unwrapped.core.kernel is not None
        assert reach.unwrapped.robot.pose == select.unwrapped.robot.pose == (task == "pose")
    ref = gym.make(
        "jacobian_ik/Reach-v1", robot=ARMS["panda"], site="tool", task="pose", backend="mujoco"
    )
    assert ref.unwrapped.robot.backend == "mujoco" and ref.unwrapped.kernel is None


@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("name", list(ARMS))
def test_reach_kernel_equals_the_numpy_step(name: str, task: str):
    """Reach-v1 on a file arm: the compiled step gives the numpy step's observations, rewards,
    terminations and q bit for bit over seeded rollouts (actions also outside the box), and a
    pose goal given with its quaternion negated (the same rotation) observes the same error."""
    fast, ref = (_make("jacobian_ik/Reach-v1", name, task, e) for e in ("numba", "numpy"))
    assert fast.unwrapped.kernel is not None and ref.unwrapped.kernel is None
    n = fast.unwrapped.robot.n
    rng = np.random.default_rng(3)
    for env in (fast, ref):
        env.reset(seed=11)
    for t in range(120):
        action = rng.uniform(-1.5, 1.5, n).astype(np.float32)
        a, b = fast.step(action), ref.step(action)
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1:4] == b[1:4]
        np.testing.assert_array_equal(a[4]["q"], b[4]["q"])
        if t % 40 == 39:
            for env in (fast, ref):
                env.reset()
    robot = fast.unwrapped.robot
    goal = robot.fk(robot.random_q(rng))
    if robot.pose:
        goal[3:] = -goal[3:]
    q0 = robot.random_q(rng)
    obs = [env.reset(options={"q0": q0, "goal": goal})[0] for env in (fast, ref)]
    action = rng.uniform(-1.0, 1.0, n)
    steps = [env.step(action)[0] for env in (fast, ref)]
    np.testing.assert_array_equal(obs[0], obs[1])
    np.testing.assert_array_equal(steps[0], steps[1])


@pytest.mark.parametrize("task", TASKS)
def test_reach_vector_kernel_equals_the_numpy_step(task: str):
    """The native reach vector env on file arms (a 6- and a 7-joint arm): the compiled batch
    step equals the numpy one bit for bit, autoresets included."""
    for name in ("ur5e", "gen3"):
        spec, backend = any_robot(ARMS[name], _site(name), task, None)
        vec = {
            e: ReachVectorEnv(8, robot=spec, backend=backend, engine=e) for e in ("numba", "numpy")
        }
        assert vec["numba"].kernel is not None and vec["numpy"].kernel is None
        obs = {e: v.reset(seed=2)[0] for e, v in vec.items()}
        np.testing.assert_array_equal(obs["numba"], obs["numpy"])
        rng = np.random.default_rng(5)
        for _ in range(120):
            action = rng.uniform(-1, 1, (8, spec.n))
            a, b = vec["numba"].step(action), vec["numpy"].step(action)
            for x, y in zip(a[:4], b[:4]):
                np.testing.assert_array_equal(x, y)


def _core_pair(
    name: str, task: str, rule: str, observation: str = "robot"
) -> tuple[SelectCore, SelectCore]:
    robot = _robot(name, task)
    step, space = {"task": (0.03, "task"), "joint": (0.05, "joint"), "full": (None, "task")}[rule]
    return tuple(  # type: ignore[return-value]
        SelectCore(
            robot, ("transpose", "mlm"), step, space, 1e-3, engine=engine, observation=observation
        )
        for engine in ("numba", "numpy")
    )


def _compare(fast: SelectCore, ref: SelectCore, facts: list[dict]) -> None:
    for key in facts[1]:
        np.testing.assert_array_equal(facts[0][key], facts[1][key], err_msg=key)
    np.testing.assert_array_equal(fast.observe(), ref.observe())
    for attr in ("q", "goal", "x", "e", "dist", "M", "d", "u", "xi", "blocks", "t", "trend"):
        np.testing.assert_array_equal(getattr(fast, attr), getattr(ref, attr), err_msg=attr)


@pytest.mark.parametrize("observation", ["robot", "agnostic"])
@pytest.mark.parametrize("rule", ["task", "joint", "full"])
@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("name", list(ARMS))
def test_select_kernel_equals_the_numpy_core(name: str, task: str, rule: str, observation: str):
    """The selector's kernel on a file arm (position and pose, every step rule, both
    observations): seeded rollouts of 24 tasks (random and mLM-heavy actions, some idle, rows
    restarted) give the numpy core's state, observations and step facts bit for bit; mLM is
    undefined or a joint locked on some steps of the position rollouts (checked, so the
    comparison covers them)."""
    fast, ref = _core_pair(name, task, rule, observation)
    assert fast.kernel is not None and ref.kernel is None
    robot = fast.robot
    rng = np.random.default_rng(7)
    q0 = robot.random_q(rng, 24)
    goal = robot.fk(robot.clip(q0 + rng.normal(0.0, 1.0, q0.shape)))
    for core in (fast, ref):
        core.set_tasks(q0, goal)
    at_limit = 0
    for t in range(100):
        a = rng.integers(0, 2, 24) if t % 3 else np.ones(24, dtype=int)
        active = rng.random(24) < 0.9
        facts = [core.step(a, active) for core in (fast, ref)]
        _compare(fast, ref, facts)
        low, high = ref.q <= robot.lower, ref.q >= robot.upper
        at_limit += int(np.sum(robot.limited & (low | high)))
        if t % 40 == 39:
            rows = rng.choice(24, 6, replace=False)
            q_new, g_new = robot.random_q(rng, 6), robot.fk(robot.random_q(rng, 6))
            for core in (fast, ref):
                core.reset_rows(rows, q_new, g_new)
    if rule == "joint":
        assert at_limit > 0


@pytest.mark.parametrize("observation", ["robot", "agnostic"])
@pytest.mark.parametrize("task", TASKS)
def test_select_env_kernel_equals_the_numpy_env(task: str, observation: str):
    """MethodSelect-v2 on file arms (position and pose, both observations): the compiled env's
    observations, rewards, terminations and infos equal the numpy env's step by step, single
    and vector."""
    for name in ("panda", "ur5e"):
        fast, ref = (
            _make("jacobian_ik/MethodSelect-v2", name, task, e, observation=observation)
            for e in ("numba", "numpy")
        )
        rng = np.random.default_rng(1)
        a, b = fast.reset(seed=4), ref.reset(seed=4)
        np.testing.assert_array_equal(a[0], b[0])
        for _ in range(80):
            action = int(rng.integers(0, 2))
            a, b = fast.step(action), ref.step(action)
            np.testing.assert_array_equal(a[0], b[0])
            assert a[1:4] == b[1:4]
            np.testing.assert_array_equal(a[4].pop("q"), b[4].pop("q"))
            assert a[4] == b[4]
            if a[2]:
                fast.reset()
                ref.reset()
        spec, backend = any_robot(ARMS[name], _site(name), task, None)
        vec = [
            MethodSelectVectorEnv(6, robot=spec, backend=backend, engine=e, observation=observation)
            for e in ("numba", "numpy")
        ]
        obs = [v.reset(seed=9)[0] for v in vec]
        np.testing.assert_array_equal(obs[0], obs[1])
        for _ in range(60):
            actions = rng.integers(0, 2, 6)
            out = [v.step(actions) for v in vec]
            for x, y in zip(out[0][:4], out[1][:4]):
                np.testing.assert_array_equal(x, y)
