"""The compiled selector (kernel = numpy core, bit for bit) and its native vector env."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import jacobian_ik.envs
from jacobian_ik.envs import SELECT_DEFAULTS, SELECT_IDS, MethodSelectVectorEnv, SelectCore
from jacobian_ik.models import InvalidInputError, load

gym.register_envs(jacobian_ik.envs)

STEP_RULES = {"task": None, "joint": 0.05, "full": "full"}


def _core_pair(name: str, rule: str, observation: str = "robot") -> tuple[SelectCore, SelectCore]:
    robot, sd = load(name), SELECT_DEFAULTS[name]
    step = {"task": sd.step, "joint": 0.05, "full": None}[rule]
    space = "joint" if rule == "joint" else "task"
    return tuple(  # type: ignore[return-value]
        SelectCore(
            robot,
            ("transpose", "mlm"),
            step,
            space,
            sd.tolerance,
            engine=engine,
            observation=observation,
        )
        for engine in ("numba", "numpy")
    )


@pytest.mark.parametrize("observation", ["robot", "agnostic"])
@pytest.mark.parametrize("rule", list(STEP_RULES))
def test_kernel_equals_the_numpy_core_bit_for_bit(
    robot_name: str, rule: str, observation: str
) -> None:
    """Long seeded rollouts of 48 tasks (random and mLM-heavy actions, some tasks idle, rows
    restarted every 40 steps): every state array, observation and step fact is identical, for
    both observations. The rollouts reach joint limits and uphill directions (checked, so the
    test covers them)."""
    fast, ref = _core_pair(robot_name, rule, observation)
    assert fast.kernel is not None and ref.kernel is None
    robot = fast.robot
    rng = np.random.default_rng(7)
    q0 = robot.random_q(rng, 48)
    goal = robot.fk(robot.clip(q0 + rng.normal(0.0, 1.0, q0.shape)))
    for core in (fast, ref):
        core.set_tasks(q0, goal)
    at_limit = uphill = 0
    for t in range(240):
        a = rng.integers(0, 2, 48) if t % 3 else np.ones(48, dtype=int)
        active = rng.random(48) < 0.9
        facts = [core.step(a, active) for core in (fast, ref)]
        for key in facts[1]:
            np.testing.assert_array_equal(facts[0][key], facts[1][key], err_msg=key)
        np.testing.assert_array_equal(fast.observe(), ref.observe())
        for attr in ("q", "x", "e", "dist", "M", "d", "u", "xi", "blocks", "t", "trend"):
            np.testing.assert_array_equal(getattr(fast, attr), getattr(ref, attr), err_msg=attr)
        at_limit += int(np.sum(robot.limited & ((ref.q <= robot.lower) | (ref.q >= robot.upper))))
        uphill += int(facts[1]["predicted_ascent"].sum())
        if t % 40 == 39:
            rows = rng.choice(48, 12, replace=False)
            q_new = robot.random_q(rng, 12)
            g_new = robot.fk(robot.random_q(rng, 12))
            for core in (fast, ref):
                core.reset_rows(rows, q_new, g_new)
    if robot.limited.any():
        assert at_limit > 0
    assert uphill > 0


def _sync(env_id: str, k: int, **kwargs) -> gym.vector.SyncVectorEnv:
    return gym.vector.SyncVectorEnv([lambda: gym.make(env_id, **kwargs) for _ in range(k)])


@pytest.mark.parametrize("engine", ["numba", "numpy"])
def test_vector_env_equals_sync_vector_env(robot_name: str, engine: str) -> None:
    """The native vector env gives SyncVectorEnv's observations, rewards, terminations,
    truncations and infos bit for bit, through autoresets (short episodes)."""
    env_id, k = SELECT_IDS[robot_name], 6
    kwargs = {"engine": engine}
    native = gym.make_vec(env_id, k, vectorization_mode="vector_entry_point", **kwargs)
    sync = _sync(env_id, k, max_episode_steps=25, **kwargs)
    native.unwrapped.max_episode_steps = 25
    rng = np.random.default_rng(3)
    for a, b in zip(native.reset(seed=11), sync.reset(seed=11)):
        if isinstance(a, dict):
            np.testing.assert_array_equal(a["distance"], b["distance"])
        else:
            np.testing.assert_array_equal(a, b)
    ends = 0
    for _ in range(120):
        action = rng.integers(0, 2, k)
        a, b = native.step(action), sync.step(action)
        for x, y in zip(a[:4], b[:4]):
            np.testing.assert_array_equal(x, y)
        assert sorted(a[4]) == sorted(b[4])
        for key in b[4]:
            np.testing.assert_array_equal(a[4][key], b[4][key], err_msg=key)
        ends += int(np.sum(a[2] | a[3]))
    assert ends >= k  # autoresets happened


def test_vector_env_bad_calls_raise_and_change_nothing() -> None:
    """A bad action or reset option raises naming it; no sub-env changes."""
    env = MethodSelectVectorEnv(4, robot="puma")
    env.reset(seed=0)
    env.step(np.array([0, 1, 1, 0]))
    before = (env.core.q.copy(), env.core.goal.copy(), env.elapsed.copy(), env.core.observe())
    states = [rng.bit_generator.state for rng in env._rngs]
    bad_actions = (np.array([0, 1, 2, 0]), np.array([0.0, 1.0, 1.0, 0.0]), [0, 1], "x")
    for bad in bad_actions:
        with pytest.raises(InvalidInputError, match="action"):
            env.step(bad)
    q0 = np.tile(env.robot.home, (4, 1))
    q0[2, 1] = np.nan
    for opts, word in (({"q0": q0}, "q0"), ({"goals": 1}, "goals"), ({"reset_mask": [1]}, "mask")):
        with pytest.raises(InvalidInputError, match=word):
            env.reset(options=opts)
    after = (env.core.q, env.core.goal, env.elapsed, env.core.observe())
    for x, y in zip(before, after):
        np.testing.assert_array_equal(x, y)
    assert [rng.bit_generator.state for rng in env._rngs] == states
    with pytest.raises(InvalidInputError, match="render"):
        MethodSelectVectorEnv(2, robot="puma", render_mode="rgb_array")


def test_engine_choice_is_checked() -> None:
    """engine="numba" is refused, naming why, where the kernel does not apply; "auto" then
    runs the numpy core (other methods, the MuJoCo backend)."""
    with pytest.raises(InvalidInputError, match="pinv"):
        gym.make(SELECT_IDS["puma"], methods=("pinv", "mlm"), engine="numba")
    with pytest.raises(InvalidInputError, match="mujoco"):
        gym.make(SELECT_IDS["puma"], backend="mujoco", engine="numba")
    with pytest.raises(InvalidInputError, match="engine"):
        gym.make(SELECT_IDS["puma"], engine="fast")
    assert gym.make(SELECT_IDS["puma"], methods=("pinv", "mlm")).unwrapped.core.kernel is None
    assert gym.make(SELECT_IDS["puma"], backend="mujoco").unwrapped.core.kernel is None
    assert gym.make(SELECT_IDS["puma"]).unwrapped.core.kernel is not None


def test_sb3_adapter_equals_dummy_vec_env() -> None:
    """SB3VecEnv over the native vector env = SB3's DummyVecEnv of single envs (make_vec_env):
    observations, rewards, dones, terminal observations, TimeLimit flags and episode stats."""
    from stable_baselines3.common.env_util import make_vec_env

    from jacobian_ik.train.vec_env import make_vec

    env_id, k = SELECT_IDS["puma"], 5
    kwargs = {"goal_spread": 0.3}
    ours = make_vec(env_id, k, seed=4, env_kwargs=kwargs)
    ref = make_vec_env(env_id, n_envs=k, seed=4, env_kwargs=kwargs)
    np.testing.assert_array_equal(ours.reset(), ref.reset())
    rng = np.random.default_rng(0)
    episodes = 0
    for _ in range(700):
        action = rng.integers(0, 2, k)
        a, b = ours.step(action), ref.step(action)
        for x, y in zip(a[:3], b[:3]):
            np.testing.assert_array_equal(x, y)
        for mine, theirs in zip(a[3], b[3]):
            for key in ("distance", "is_success", "method", "TimeLimit.truncated"):
                assert mine[key] == theirs[key], key
            assert ("terminal_observation" in mine) == ("terminal_observation" in theirs)
            if "terminal_observation" in theirs:
                np.testing.assert_array_equal(
                    mine["terminal_observation"], theirs["terminal_observation"]
                )
                assert mine["episode"]["r"] == pytest.approx(theirs["episode"]["r"], abs=1e-5)
                assert mine["episode"]["l"] == theirs["episode"]["l"]
                episodes += 1
    assert episodes >= 2 * k
    assert ours.get_attr("robot_name") == ["puma"] * k


def test_both_engines_draw_the_same_tasks(robot_name: str) -> None:
    """The resets sample goals with the kernel's compiled kinematics or the numpy model:
    the same starts, goals and first observations for every seed."""
    env_id = SELECT_IDS[robot_name]
    fast, ref = (gym.make(env_id, engine=e).unwrapped for e in ("numba", "numpy"))
    for seed in range(25):
        np.testing.assert_array_equal(fast.reset(seed=seed)[0], ref.reset(seed=seed)[0])
        np.testing.assert_array_equal(fast.core.goal, ref.core.goal)


def test_core_step_refuses_bad_actions_before_anything_moves() -> None:
    """Out-of-range, float or mis-shaped actions raise (the kernel does no bounds checks)."""
    fast, _ = _core_pair("puma", "task")
    q = fast.q.copy()
    for bad in (np.array([2]), np.array([-1]), np.array([0.0]), np.array([0, 1])):
        with pytest.raises(InvalidInputError, match="actions"):
            fast.step(bad)
    with pytest.raises(InvalidInputError, match="active"):
        fast.step(np.array([0]), np.array([True, False]))
    np.testing.assert_array_equal(fast.q, q)


def test_core_step_takes_strided_actions_and_masks() -> None:
    """Views (every other entry) are accepted by the compiled engine as by the numpy one."""
    fast, ref = _core_pair("puma", "task")
    rng = np.random.default_rng(1)
    q0 = fast.robot.random_q(rng, 4)
    goal = fast.robot.fk(fast.robot.random_q(rng, 4))
    actions, active = np.array([0, 9, 1, 9, 1, 9, 0, 9])[::2], np.ones(8, bool)[::2]
    for core in (fast, ref):
        core.set_tasks(q0, goal)
        core.step(actions, active)
    np.testing.assert_array_equal(fast.q, ref.q)
