"""Regressions of issue 11 in the envs and the MuJoCo backend: each call succeeds or changes
nothing and says why."""

from __future__ import annotations

import pickle
import threading

import gymnasium as gym
import numpy as np
import pytest

import jacobian_ik.envs
from jacobian_ik.envs import (
    ENV_IDS,
    GatePolicy,
    JacobianPolicy,
    MethodSelectEnv,
    ReachEnv,
    ReachVectorEnv,
)
from jacobian_ik.models import ROBOTS, InvalidInputError, load
from jacobian_ik.models.robot import MAX_ABS

gym.register_envs(jacobian_ik.envs)

#: Robots with at least one unlimited joint (where |q| is bounded by nothing but MAX_ABS).
FREE_JOINT_ROBOTS = tuple(name for name in ROBOTS if not load(name).limited.all())


def _state(env: object) -> bytes:
    """Everything the env holds (arrays, generators, trails, counters), as bytes."""
    # a reset that raises also ends the episode (its flag `_started`: tests/test_env_edges.py);
    # compute_reward is a bound method of the env (it would pickle the flag too)
    skip = ("_started", "compute_reward")
    return pickle.dumps({key: v for key, v in vars(env).items() if key not in skip})


def _raises_and_keeps(env: object, call, match: str | None = None) -> None:
    """``call()`` raises InvalidInputError (matching ``match``) and ``env`` is unchanged."""
    before = _state(env)
    with pytest.raises(InvalidInputError, match=match):
        call()
    assert _state(env) == before


def _vector(robot: str, k: int = 4, **kwargs) -> ReachVectorEnv:
    vec = ReachVectorEnv(k, max_episode_steps=20, robot=robot, **kwargs)
    vec.reset(seed=0)
    for _ in range(3):
        vec.step(vec.action_space.sample())
    return vec


@pytest.mark.parametrize("engine", ["numpy", "auto"])
def test_vector_reset_with_one_bad_row_changes_no_row(robot_name: str, engine: str):
    """A vector reset whose q0 or goal is bad in one row raises before any row is reset."""
    vec = _vector(robot_name, engine=engine)
    robot, k = vec.robot, vec.num_envs
    q0 = robot.random_q(np.random.default_rng(1), k)
    goal = robot.fk(q0)
    for bad_q0 in (np.nan, np.inf, robot.upper[0] + 1.0 if robot.limited[0] else 2 * MAX_ABS):
        q = q0.copy()
        q[2, 0] = bad_q0
        _raises_and_keeps(vec, lambda q=q: vec.reset(seed=5, options={"q0": q}), "q0")
    g = goal.copy()
    g[3, 0] = np.nan
    _raises_and_keeps(vec, lambda: vec.reset(seed=5, options={"q0": q0, "goal": g}), "goal")
    mask = np.array([True, False, True, True])
    _raises_and_keeps(vec, lambda: vec.reset(options={"q0": q0[:3], "reset_mask": mask}), "q0")
    _raises_and_keeps(vec, lambda: vec.reset(seed=[1, 2, -3, 4]), "seed")
    obs, _ = vec.reset(seed=5, options={"q0": q0, "goal": goal})  # the valid call still works
    np.testing.assert_array_equal(vec.q, robot.clip(q0))
    assert np.all(vec.elapsed == 0) and np.all(np.isfinite(obs))


@pytest.mark.parametrize("kind", ["single", "vector", "selector"])
def test_reset_that_cannot_draw_a_goal_changes_nothing(kind: str):
    """A goal range no candidate reaches raises InvalidInputError naming goal_distance and
    leaves env and generator as they were (the seed is not applied)."""
    far = {"goal_distance": (1.0, 2.0), "goal_spread": 1e-6}  # goals within 1e-6 rad of q0
    if kind == "vector":
        env: object = ReachVectorEnv(2, robot="planar3", **far)
    elif kind == "single":
        env = ReachEnv("planar3", **far)
    else:
        env = MethodSelectEnv("planar3", **far)
    before = _state(env)
    with pytest.raises(InvalidInputError, match=r"no goal.*`goal_distance`"):
        env.reset(seed=3)  # type: ignore[attr-defined]
    assert _state(env) == before


@pytest.mark.parametrize(
    "action",
    [
        1.5,
        2.0,
        1.0,
        np.float32(1.0),
        np.array(1.0),
        True,
        np.bool_(False),
        [1],
        np.array([0]),
        -1,
        2,
        np.int64(7),
        "1",
        None,
        1 + 0j,
        np.array([[1]]),
    ],
)
def test_selector_rejects_non_integer_and_out_of_range_actions(action):
    """Floats (integral ones too), bools, strings, non-scalar shapes and values outside [0, k)
    raise naming `action`; the env is unchanged."""
    env = MethodSelectEnv("scara")
    env.reset(seed=0)
    env.step(1)
    _raises_and_keeps(env, lambda: env.step(action), "`action`")


@pytest.mark.parametrize("action", [1, np.int64(1), np.int32(0), np.uint8(1), np.array(1)])
def test_selector_accepts_integer_actions(action):
    """Python and numpy integers of shape () are actions; each applies its method."""
    env = MethodSelectEnv("scara")
    env.reset(seed=0)
    _, _, _, _, info = env.step(action)
    assert info["method"] == env.methods[int(action)]


def _reach_envs(robot: str) -> dict[str, object]:
    envs: dict[str, object] = {
        "numpy": ReachEnv(robot, engine="numpy"),
        "auto": ReachEnv(robot),
        "mujoco": ReachEnv(robot, backend="mujoco"),
        "goal_conditioned": ReachEnv(robot, goal_conditioned=True),
        "selector": MethodSelectEnv(robot),
        "vector": ReachVectorEnv(3, robot=robot),
    }
    for env in envs.values():
        env.reset(seed=1)  # type: ignore[attr-defined]
    return envs


@pytest.mark.parametrize("key", ["goals", "Q0", "reset_mask_", "seed"])
def test_unknown_reset_option_keys_raise_listing_the_known(robot_name: str, key: str):
    """A typo'd reset option raises, listing the known keys, and nothing is reseeded."""
    for name, env in _reach_envs(robot_name).items():
        known = "q0, goal, reset_mask" if name == "vector" else "q0, goal"
        goal = np.zeros(env.robot.m)  # type: ignore[attr-defined]
        _raises_and_keeps(
            env,
            lambda env=env, goal=goal: env.reset(seed=9, options={key: goal}),  # type: ignore[attr-defined]
            f"known: {known}$",
        )
    vec = ReachVectorEnv(2, robot=robot_name)
    with pytest.raises(InvalidInputError, match="options"):
        vec.reset(options=[("q0", None)])  # type: ignore[arg-type]


def test_complex_values_are_rejected(robot_name: str):
    """Complex q0, goal, actions and compute_reward goals raise naming the parameter."""
    for name, env in _reach_envs(robot_name).items():
        robot = env.robot  # type: ignore[attr-defined]
        rows = (3,) if name == "vector" else ()
        q0 = robot.clip(robot.home) + 0j
        goal = robot.fk(robot.home) + 1e-3j
        _raises_and_keeps(
            env, lambda env=env, q0=q0: env.reset(options={"q0": q0}), "`q0`.*complex"
        )
        _raises_and_keeps(env, lambda env=env, g=goal: env.reset(options={"goal": g}), "`goal`")
        env.reset(seed=1)  # type: ignore[attr-defined]  # (a reset that raised ended the episode)
        if name == "selector":
            _raises_and_keeps(env, lambda env=env: env.step(1 + 0j), "`action`")
            continue
        act = np.zeros((*rows, robot.n), dtype=complex)
        _raises_and_keeps(env, lambda env=env, act=act: env.step(act), "`action`.*complex")
        _raises_and_keeps(env, lambda env=env, act=act: env.step(act.real.astype(bool)), "`action`")
        reward = getattr(env, "compute_reward", None) or env.goal_reward  # type: ignore[attr-defined]
        x = np.zeros(robot.m)
        for a, b in ((x + 0j, x), (x, x + 1j), (x * np.nan, x), (x, x[:-1])):
            _raises_and_keeps(env, lambda a=a, b=b, f=reward: f(a, b, {}), "goal")


def test_vector_env_pickles_after_render():
    """The native vector env pickles after render(); the copy continues and renders alike."""
    vec = ReachVectorEnv(2, render_mode="rgb_array", robot="planar3", width=64, height=48)
    vec.reset(seed=0)
    vec.step(vec.action_space.sample())
    frames = vec.render()
    assert frames is not None and frames[0].shape == (48, 64, 3)
    copy = pickle.loads(pickle.dumps(vec))
    assert copy._renderer is None and vec._renderer is not None
    act = np.full(vec.action_space.shape, 0.5, dtype=np.float32)
    np.testing.assert_array_equal(vec.step(act)[0], copy.step(act)[0])
    again = copy.render()
    assert again is not None
    np.testing.assert_array_equal(again[0], vec.render()[0])  # type: ignore[index]
    vec.close()
    copy.close()


@pytest.mark.parametrize("robot_name", FREE_JOINT_ROBOTS)
def test_joint_values_beyond_the_bound_raise_before_any_change(robot_name: str):
    """q0 entries beyond MAX_ABS / 2 or goal entries beyond MAX_ABS (1e308 overflowed the
    analytic FK) raise; at the bound every observation is finite."""
    free = int(np.flatnonzero(~load(robot_name).limited)[0])
    for env in _reach_envs(robot_name).values():
        robot = env.robot  # type: ignore[attr-defined]
        for big in (1e308, -1e300, np.nextafter(MAX_ABS / 2, np.inf)):
            q0 = robot.home.copy()
            q0[free] = big
            _raises_and_keeps(env, lambda env=env, q0=q0: env.reset(options={"q0": q0}), "q0")
            goal = np.zeros(robot.m)
            goal[-1] = max(big, np.nextafter(MAX_ABS, np.inf))
            _raises_and_keeps(env, lambda env=env, g=goal: env.reset(options={"goal": g}), "goal")
        q0 = robot.home.copy()
        q0[free] = MAX_ABS / 2
        obs, info = env.reset(seed=0, options={"q0": q0})  # type: ignore[attr-defined]
        flat = np.concatenate([np.ravel(v) for v in obs.values()]) if isinstance(obs, dict) else obs
        assert np.all(np.isfinite(flat)) and np.all(np.isfinite(info["distance"]))


def test_q0_inside_the_slack_is_clipped_onto_the_limit():
    """A q0 within the accepted 1e-12 outside a limit starts exactly at the limit."""
    robot = load("puma")
    q0 = robot.home.copy()
    q0[1] = robot.upper[1] + 5e-13
    for env in (ReachEnv("puma"), MethodSelectEnv("puma")):
        _, info = env.reset(seed=0, options={"q0": q0})
        assert info["q"][1] == robot.upper[1] and robot.within_limits(info["q"])


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"tolerance": "1e-3"}, "tolerance"),
        ({"step_size": True}, "step_size"),
        ({"step_size": 1e300}, "step_size"),
        ({"goal_spread": 0.1 + 0j}, "goal_spread"),
        ({"goal_distance": ("0.1", 0.3)}, "goal_distance"),
        ({"goal_distance": 0.3}, "goal_distance"),
        ({"goal_conditioned": "no"}, "goal_conditioned"),
        ({"width": 64.5}, "width"),
        ({"height": 0}, "height"),
        ({"backend": ["mujoco"]}, "backend"),
    ],
)
def test_constructor_arguments_are_checked_values(kwargs: dict, name: str):
    """Strings, bools, complex and non-integral numbers are rejected by name, not coerced."""
    with pytest.raises(InvalidInputError, match=name):
        ReachEnv("planar3", **kwargs)
    if name not in ("step_size", "goal_conditioned"):
        with pytest.raises(InvalidInputError, match=name):
            MethodSelectEnv("planar3", **kwargs)


@pytest.mark.parametrize("seed", [-1, 1.5, True, "3", [1]])
def test_bad_seeds_raise_before_reseeding(seed):
    """Negative, non-integer and bool seeds raise naming `seed`; the generator is kept."""
    for env in (ReachEnv("scara"), MethodSelectEnv("scara")):
        env.reset(seed=0)
        _raises_and_keeps(env, lambda env=env: env.reset(seed=seed), "seed")
    for bad in ({"num_envs": 2.0}, {"num_envs": 0}, {"max_episode_steps": 0.5}):
        with pytest.raises(InvalidInputError, match=next(iter(bad))):
            ReachVectorEnv(robot="scara", **bad)


def test_policies_reject_bad_observations():
    """JacobianPolicy and GatePolicy raise on NaN, complex, too large, mis-shaped and
    mis-keyed observations instead of returning NaN actions."""
    env = gym.make(ENV_IDS["planar4"])
    obs, _ = env.reset(seed=0)
    policy = JacobianPolicy(env, "mlm")
    for bad in (obs * np.nan, obs + 0j, np.full_like(obs, 2 * MAX_ABS), obs[:-1], "obs"):
        with pytest.raises(InvalidInputError, match="observation"):
            policy.predict(bad)
    denv = gym.make(ENV_IDS["planar4"], goal_conditioned=True)
    dobs, _ = denv.reset(seed=0)
    for bad in ({**dobs, "extra": 0}, {k: v for k, v in dobs.items() if k != "desired_goal"}):
        with pytest.raises(InvalidInputError, match="observation"):
            policy.predict(bad)
    sel = MethodSelectEnv("planar4")
    sobs, _ = sel.reset(seed=0)
    for rule in ("paper_gate", "mlm"):
        gate = GatePolicy.for_env(sel, rule)
        for bad in (sobs * np.nan, sobs[:-1], sobs + 1j):
            with pytest.raises(InvalidInputError, match="observation"):
                gate.predict(bad)
    with pytest.raises(InvalidInputError, match="layout"):
        GatePolicy(("transpose", "mlm", "pinv"), sel.layout, "safeguard")


def _batches(robot, threads: int, size: int) -> list[np.ndarray]:
    return [robot.random_q(np.random.default_rng(100 + t), size) for t in range(threads)]


@pytest.mark.parametrize("robot_name", ROBOTS)
def test_mujoco_robot_shared_by_threads_gives_the_single_threaded_results(robot_name: str):
    """Four threads evaluating different seeded batches on one MujocoRobot at once get exactly
    the single-threaded k(q) and J(q)."""
    robot = load(robot_name, backend="mujoco")
    batches = _batches(robot, 4, 300)
    expected = [robot.fk_jacobian(q) for q in batches]
    results: list[list[tuple[np.ndarray, np.ndarray]]] = [[] for _ in batches]
    start = threading.Barrier(len(batches))

    def work(t: int) -> None:
        start.wait()
        for _ in range(5):  # several rounds, one configuration per call, to interleave
            x = np.array([robot.fk_jacobian(q)[0] for q in batches[t]])
            j = np.array([robot.fk_jacobian(q)[1] for q in batches[t]])
            results[t].append((x, j))

    threads = [threading.Thread(target=work, args=(t,)) for t in range(len(batches))]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    for (x0, j0), rounds in zip(expected, results):
        assert len(rounds) == 5
        for x, j in rounds:
            np.testing.assert_array_equal(x, x0)
            np.testing.assert_array_equal(j, j0)


def test_mujoco_robot_pickles_and_its_copy_matches():
    """A MujocoRobot pickles after use (its per-thread MjData is made again) and agrees."""
    robot = load("planar4", backend="mujoco")
    q = robot.random_q(np.random.default_rng(0), 50)
    x, j = robot.fk_jacobian(q)
    copy = pickle.loads(pickle.dumps(robot))
    x2, j2 = copy.fk_jacobian(q)
    np.testing.assert_array_equal(x, x2)
    np.testing.assert_array_equal(j, j2)


@pytest.mark.parametrize("vector", [False, True])
def test_compiled_step_with_a_nan_action_changes_nothing(robot_name: str, vector: bool):
    """A NaN action on the compiled step raises and leaves q and x as they were (the
    kernel's unwritten x buffer used to be stored; found by the property suite)."""
    env: object = ReachVectorEnv(3, robot=robot_name) if vector else ReachEnv(robot_name)
    assert env.kernel is not None  # type: ignore[attr-defined]
    env.reset(seed=2)  # type: ignore[attr-defined]
    shape = (3, load(robot_name).n) if vector else (load(robot_name).n,)
    action = np.zeros(shape, dtype=np.float32)
    action[(0,) * len(shape)] = np.nan
    _raises_and_keeps(env, lambda: env.step(action), "finite")  # type: ignore[attr-defined]
