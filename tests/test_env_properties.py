"""Properties of the envs' public entry points for all inputs (hypothesis), every robot.

Entry points: ``ReachEnv`` (analytic compiled and numpy steps, MuJoCo backend, goal-conditioned),
``ReachVectorEnv``, ``MethodSelectEnv``, ``JacobianPolicy.predict`` and ``GatePolicy.predict``.
Invariants: nothing returned is NaN or inf; observations lie in their spaces; q stays within
the joint limits; ``is_success`` only when the task distance recomputed with the robot's FK
(angular rows wrapped) is within the tolerance; one seed gives identical outputs on two env
instances; a call that raises leaves the env's state (pickled) unchanged.

The number of cases is the hypothesis profile's (``fast`` in CI, ``long``: 10 000 per property
and robot); ``@settings`` only lowers it for the expensive properties.
"""

from __future__ import annotations

import functools
import pickle
from typing import Any

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from jacobian_ik.envs import (
    GATES,
    GatePolicy,
    JacobianPolicy,
    MethodSelectEnv,
    ReachEnv,
    ReachVectorEnv,
)
from jacobian_ik.models import ROBOTS, InvalidInputError, load

ROBOT_LIST = tuple(ROBOTS)

#: Reach env variants: constructor keyword arguments (the big step drives joints into limits).
REACH_VARIANTS = {
    "compiled": {},
    "numpy": {"engine": "numpy"},
    "mujoco": {"backend": "mujoco"},
    "goal_conditioned": {"goal_conditioned": True},
    "big_step": {"step_size": 0.6},
}

#: Absolute slack of the recomputed distance against the tolerance (kernel vs numpy FK ulps).
SLACK = 1e-12

seeds = st.integers(0, 2**32 - 1)


@functools.cache
def _reach(robot: str, variant: str, twin: int = 0) -> ReachEnv:
    return ReachEnv(robot, **REACH_VARIANTS[variant])


@functools.cache
def _vector(robot: str, k: int, variant: str, twin: int = 0) -> ReachVectorEnv:
    return ReachVectorEnv(k, max_episode_steps=6, **REACH_VARIANTS[variant], robot=robot)


@functools.cache
def _select(robot: str, methods: tuple[str, ...], twin: int = 0) -> MethodSelectEnv:
    return MethodSelectEnv(robot, methods=methods)


@functools.cache
def _fk_robot(robot: str):
    return load(robot)  # analytic, independent of the env's instance


def _wrapped_distance(robot: str, q: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """|goal - k(q)| with angular rows wrapped into [-pi, pi), recomputed from scratch."""
    r = _fk_robot(robot)
    e = np.asarray(goal, float) - r.fk(q)
    e = np.where(r.angular_task, (e + np.pi) % (2 * np.pi) - np.pi, e)
    return np.sqrt(np.sum(e * e, axis=-1))


def _flat(obs: Any) -> np.ndarray:
    if isinstance(obs, dict):
        return np.concatenate([np.ravel(v) for v in obs.values()])
    return np.ravel(obs)


def _state(env: Any) -> bytes:
    # a reset that raises also ends the episode (its flag `_started`: tests/test_env_edges.py);
    # compute_reward is a bound method of the env (it would pickle the flag too)
    skip = ("_started", "compute_reward")
    return pickle.dumps({key: v for key, v in vars(env).items() if key not in skip})


def _q_inside(robot, q: np.ndarray) -> bool:
    q = np.asarray(q)
    ok = (q >= robot.lower) & (q <= robot.upper)
    return bool(np.all(ok | ~robot.limited))


@st.composite
def joint_configs(draw, robot_name: str) -> np.ndarray:
    """A configuration within the limits, each joint at a limit with probability ~1/3."""
    r = _fk_robot(robot_name)
    out = [
        draw(st.one_of(st.floats(lo, hi), st.sampled_from([lo, hi])))
        for lo, hi in zip(r.lower, r.upper)
    ]
    return np.array(out)


def actions(shape: tuple[int, ...]) -> st.SearchStrategy[np.ndarray]:
    """Continuous actions, including values beyond the box (clipped) and its corners."""
    elems = st.one_of(st.floats(-3.0, 3.0), st.sampled_from([-1.0, 0.0, 1.0]))
    return hnp.arrays(np.float32, shape, elements=elems)


def _check_reach_step(env: ReachEnv, robot: str, obs, reward, info) -> None:
    """The invariants of one reach transition."""
    assert env.observation_space.contains(obs)
    assert np.all(np.isfinite(_flat(obs))) and np.isfinite(reward)
    assert np.isfinite(info["distance"]) and np.all(np.isfinite(info["q"]))
    assert _q_inside(env.robot, info["q"])
    dist = float(_wrapped_distance(robot, info["q"], env.goal))
    assert abs(dist - info["distance"]) <= 1e-9
    if info["is_success"]:
        assert dist <= env.tolerance + SLACK


def _reach_episode(env: ReachEnv, robot: str, seed: int, q0, acts) -> list:
    options = None if q0 is None else {"q0": q0}
    obs, info = env.reset(seed=seed, options=options)
    _check_reach_step(env, robot, obs, 0.0, info)
    trace = [(_flat(obs), info["q"])]
    for a in acts:
        obs, reward, term, trunc, info = env.step(a)
        _check_reach_step(env, robot, obs, reward, info)
        assert term == info["is_success"] and trunc is False
        if np.any(
            env.robot.limited & ((info["q"] == env.robot.lower) | (info["q"] == env.robot.upper))
        ):
            event("a joint at its limit")
        trace.append((_flat(obs), reward, term, info["q"]))
    return trace


def _same(a: list, b: list) -> None:
    assert len(a) == len(b)
    for u, v in zip(a, b):
        for x, y in zip(u, v):
            np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("variant", list(REACH_VARIANTS))
@pytest.mark.parametrize("robot", ROBOT_LIST)
@given(data=st.data(), seed=seeds)
def test_reach_env_steps_are_finite_bounded_honest_and_reproducible(robot, variant, data, seed):
    """Reach env: finite observations inside the space, q within the limits, success only
    within tolerance of the recomputed FK distance; a second instance with the seed agrees."""
    n = _fk_robot(robot).n
    q0 = data.draw(st.none() | joint_configs(robot), label="q0")
    acts = data.draw(st.lists(actions((n,)), max_size=12), label="actions")
    first = _reach_episode(_reach(robot, variant), robot, seed, q0, acts)
    second = _reach_episode(_reach(robot, variant, twin=1), robot, seed, q0, acts)
    _same(first, second)


def _bad_reach_calls(robot_name: str, rows: int | None) -> st.SearchStrategy:
    """(kind, argument) pairs of calls that must raise: bad options, actions, goals."""
    r = _fk_robot(robot_name)
    lead = () if rows is None else (rows,)
    bad_value = st.sampled_from([np.nan, np.inf, -np.inf, 1e10, 1e308])
    q_shape = st.sampled_from([(r.n + 1,), (r.n - 1,), (2, 2, r.n), ()])

    @st.composite
    def nan_row(draw, size: int, name: str):
        arr = np.zeros((*lead, size)) if name == "goal" else np.tile(r.clip(r.home), (*lead, 1))
        idx = tuple(draw(st.integers(0, s - 1)) for s in arr.shape)
        arr[idx] = draw(bad_value)
        return ("reset", {name: arr})

    return st.one_of(
        nan_row(r.n, "q0"),
        nan_row(r.m, "goal"),
        q_shape.map(lambda s: ("reset", {"q0": np.zeros(s)})),
        st.sampled_from(["goals", "Q0", "q_0", "seed", "mask"]).map(
            lambda k: ("reset", {k: np.zeros(r.n)})
        ),
        st.just(("reset", {"q0": r.clip(r.home) + 0j})),
        st.just(("reset", {"goal": ["a"] * r.m})),
        st.just(("seed", -1)),
        q_shape.map(lambda s: ("step", np.zeros((*lead, *s)))),
        st.just(("step", np.full((*lead, r.n), np.nan))),
        st.just(("step", np.zeros((*lead, r.n), dtype=complex))),
        st.just(("step", "forward")),
    )


def _call(env: Any, kind: str, arg: Any) -> None:
    if kind == "reset":
        env.reset(seed=3, options=arg)
    elif kind == "seed":
        env.reset(seed=arg)
    else:
        env.step(arg)


@pytest.mark.parametrize("variant", ["compiled", "numpy", "goal_conditioned"])
@pytest.mark.parametrize("robot", ROBOT_LIST)
@given(data=st.data(), seed=seeds)
def test_reach_env_bad_calls_raise_and_change_nothing(robot, variant, data, seed):
    """Bad options (NaN rows, wrong shapes, unknown keys, complex), seeds and actions raise
    InvalidInputError and leave the reach env exactly as it was."""
    env = _reach(robot, variant)
    env.reset(seed=seed)
    env.step(np.full(env.robot.n, 0.5, dtype=np.float32))
    kind, arg = data.draw(_bad_reach_calls(robot, None), label="call")
    before = _state(env)
    with pytest.raises(InvalidInputError):
        _call(env, kind, arg)
    assert _state(env) == before


def _check_vector(vec: ReachVectorEnv, robot: str, obs, rewards, infos) -> None:
    assert vec.observation_space.contains(obs)
    assert np.all(np.isfinite(_flat(obs))) and np.all(np.isfinite(rewards))
    assert all(_q_inside(vec.robot, q) for q in infos["q"])
    dist = _wrapped_distance(robot, infos["q"], vec.goal)
    np.testing.assert_allclose(dist, infos["distance"], rtol=0, atol=1e-9)
    assert np.all(dist[infos["is_success"]] <= vec.tolerance + SLACK)


def _vector_episode(vec: ReachVectorEnv, robot: str, seed: int, options, acts) -> list:
    obs, infos = vec.reset(seed=seed, options=options)
    _check_vector(vec, robot, obs, np.zeros(vec.num_envs), infos)
    trace = [(_flat(obs), infos["q"])]
    for a in acts:
        obs, rewards, term, trunc, infos = vec.step(a)
        _check_vector(vec, robot, obs, rewards, infos)
        trace.append((_flat(obs), rewards, term, trunc, infos["q"], vec.elapsed.copy()))
    return trace


@pytest.mark.parametrize("variant", ["compiled", "numpy", "mujoco", "big_step"])
@pytest.mark.parametrize("robot", ROBOT_LIST)
@settings(max_examples=max(1, settings().max_examples // 2))
@given(data=st.data(), seed=seeds, k=st.integers(1, 3))
def test_vector_env_steps_are_finite_bounded_honest_and_reproducible(robot, variant, data, seed, k):
    """Vector env: per row as the single env (autoreset included); a twin agrees."""
    n = _fk_robot(robot).n
    q0 = data.draw(st.none() | st.lists(joint_configs(robot), min_size=k, max_size=k))
    options = None if q0 is None else {"q0": np.array(q0)}
    acts = data.draw(st.lists(actions((k, n)), max_size=10), label="actions")
    first = _vector_episode(_vector(robot, k, variant), robot, seed, options, acts)
    second = _vector_episode(_vector(robot, k, variant, twin=1), robot, seed, options, acts)
    _same(first, second)


@pytest.mark.parametrize("variant", ["compiled", "numpy"])
@pytest.mark.parametrize("robot", ROBOT_LIST)
@given(data=st.data(), seed=seeds)
def test_vector_env_bad_calls_raise_and_change_nothing(robot, variant, data, seed):
    """A NaN in one row of q0/goal, a bad mask, unknown keys or a bad action raise
    InvalidInputError and leave every row of the vector env as it was."""
    k = 3
    vec = _vector(robot, k, variant)
    vec.reset(seed=seed)
    vec.step(np.full((k, vec.robot.n), 0.5, dtype=np.float32))
    calls = st.one_of(
        _bad_reach_calls(robot, k),
        st.sampled_from([[True, False], [1, 0, 1], "all"]).map(
            lambda m: ("reset", {"reset_mask": m})
        ),
        st.just(("seed", [0, 1])),
    )
    kind, arg = data.draw(calls, label="call")
    before = _state(vec)
    with pytest.raises(InvalidInputError):
        _call(vec, kind, arg)
    assert _state(vec) == before


ACTION_SETS = (("transpose", "mlm"), ("pinv", "approx2", "levenberg", "mlm"))


def _check_select(env: MethodSelectEnv, robot: str, obs, reward, info) -> None:
    assert env.observation_space.contains(obs)
    assert np.all(np.isfinite(obs)) and np.isfinite(reward)
    assert _q_inside(env.robot, info["q"])
    dist = float(_wrapped_distance(robot, info["q"], env.core.goal[0]))
    assert abs(dist - info["distance"]) <= 1e-9
    if info["is_success"]:
        assert dist <= env.tolerance + SLACK


def _select_episode(env: MethodSelectEnv, robot: str, seed: int, q0, acts) -> list:
    obs, info = env.reset(seed=seed, options=None if q0 is None else {"q0": q0})
    _check_select(env, robot, obs, 0.0, info)
    trace = [(obs, info["q"])]
    for a in acts:
        obs, reward, term, _, info = env.step(a)
        _check_select(env, robot, obs, reward, info)
        assert term == info["is_success"]
        trace.append((obs, reward, term, info["q"]))
    return trace


@pytest.mark.parametrize("methods", ACTION_SETS, ids=len)
@pytest.mark.parametrize("robot", ROBOT_LIST)
@settings(max_examples=max(1, settings().max_examples // 2))
@given(data=st.data(), seed=seeds)
def test_selector_steps_are_finite_bounded_honest_and_reproducible(robot, methods, data, seed):
    """Selector env: observations in the space, finite rewards, q within limits, honest
    success; a twin with the seed agrees."""
    q0 = data.draw(st.none() | joint_configs(robot), label="q0")
    acts = data.draw(st.lists(st.integers(0, len(methods) - 1), max_size=15), label="actions")
    first = _select_episode(_select(robot, methods), robot, seed, q0, acts)
    second = _select_episode(_select(robot, methods, twin=1), robot, seed, q0, acts)
    _same(first, second)


@pytest.mark.parametrize("robot", ROBOT_LIST)
@given(data=st.data(), seed=seeds)
def test_selector_bad_calls_raise_and_change_nothing(robot, data, seed):
    """Non-integral, bool, out-of-range and mis-shaped actions, and bad reset options, raise
    InvalidInputError and leave the selector env as it was."""
    env = _select(robot, ACTION_SETS[0])
    env.reset(seed=seed)
    env.step(1)
    k = len(ACTION_SETS[0])
    bad_actions = st.one_of(
        st.floats(allow_nan=True, allow_infinity=True),
        st.integers().filter(lambda a: not 0 <= a < k),
        st.booleans(),
        st.sampled_from([np.float32(1.0), np.array([1]), np.array([[0]]), "1", None, 1j]),
    )
    calls = st.one_of(
        bad_actions.map(lambda a: ("step", a)),
        _bad_reach_calls(robot, None).filter(lambda c: c[0] != "step"),
    )
    kind, arg = data.draw(calls, label="call")
    before = _state(env)
    with pytest.raises(InvalidInputError):
        _call(env, kind, arg)
    assert _state(env) == before


POLICY_METHODS = ("pinv", "transpose", "mlm", "approx1", "levenberg")


def _in_space(space) -> st.SearchStrategy[np.ndarray]:
    """Points of a Box observation space, its bounds included (cos/sin need not agree)."""
    low, high = space.low.astype(float), space.high.astype(float)
    frac = st.one_of(st.floats(0.0, 1.0), st.sampled_from([0.0, 0.5, 1.0]))
    return hnp.arrays(np.float64, low.shape, elements=frac).map(
        lambda f: np.clip(low + f * (high - low), low, high).astype(np.float32)
    )


@pytest.mark.parametrize("method", POLICY_METHODS)
@pytest.mark.parametrize("robot", ROBOT_LIST)
@given(data=st.data())
def test_jacobian_policy_gives_finite_actions_in_the_box(robot, method, data):
    """JacobianPolicy.predict maps any observation of the space (batched or not, flat or
    goal-conditioned) to finite actions in [-1, 1] of the right shape, deterministically."""
    env = _reach(robot, "compiled")
    policy = _policy(robot, method)
    batch = data.draw(st.integers(0, 3), label="batch")
    obs = np.stack([data.draw(_in_space(env.observation_space)) for _ in range(max(batch, 1))])
    obs = obs if batch else obs[0]
    action, state = policy.predict(obs)
    assert action.shape == (*obs.shape[:-1], env.robot.n) and state is None
    assert np.all(np.isfinite(action)) and np.all(np.abs(action) <= 1)
    np.testing.assert_array_equal(policy.predict(obs.copy())[0], action)
    lay = env.layout
    as_dict = {
        "observation": obs[..., : lay.n_joint],
        "achieved_goal": obs[..., lay.n_joint : lay.n_joint + env.robot.m],
        "desired_goal": obs[..., lay.n_joint + env.robot.m : lay.n_joint + 2 * env.robot.m],
    }
    d_action = policy.predict(as_dict)[0]
    assert d_action.shape == action.shape and np.all(np.isfinite(d_action))
    assert np.all(np.abs(d_action) <= 1)


@functools.cache
def _policy(robot: str, method: str) -> JacobianPolicy:
    return JacobianPolicy(_reach(robot, "compiled"), method)


@pytest.mark.parametrize("robot", ROBOT_LIST)
@given(data=st.data())
def test_jacobian_policy_rejects_bad_observations(robot, data):
    """NaN, inf, too large, complex or mis-shaped observations raise InvalidInputError."""
    env = _reach(robot, "compiled")
    obs = data.draw(_in_space(env.observation_space)).astype(float)
    i = data.draw(st.integers(0, obs.size - 1))
    bad = data.draw(
        st.sampled_from(["nan", "inf", "big", "complex", "short", "long", "scalar"]), label="bad"
    )
    if bad in ("nan", "inf", "big"):
        obs[i] = {"nan": np.nan, "inf": -np.inf, "big": 1e10}[bad]
    elif bad == "complex":
        obs = obs + 1j
    else:
        obs = {"short": obs[:-1], "long": np.append(obs, 0.0), "scalar": obs[0]}[bad]
    with pytest.raises(InvalidInputError, match="observation"):
        _policy(robot, "mlm").predict(obs)


@pytest.mark.parametrize("rule", (*GATES, "transpose", "mlm"))
@pytest.mark.parametrize("robot", ROBOT_LIST)
@given(data=st.data())
def test_gate_policy_gives_valid_actions(robot, rule, data):
    """GatePolicy.predict maps any observation of the space to int actions in [0, k), and
    rejects NaN or mis-shaped observations."""
    env = _select(robot, ACTION_SETS[0])
    gate = GatePolicy.for_env(env, rule)
    batch = data.draw(st.integers(0, 3), label="batch")
    obs = np.stack([data.draw(_in_space(env.observation_space)) for _ in range(max(batch, 1))])
    obs = obs if batch else obs[0]
    action, _ = gate.predict(obs)
    assert action.shape == obs.shape[:-1] and action.dtype == np.int64
    assert np.all((action >= 0) & (action < env.action_space.n))
    bad = obs.astype(float)
    bad[..., data.draw(st.integers(0, obs.shape[-1] - 1))] = np.nan
    for wrong in (bad, obs[..., :-1]):
        with pytest.raises(InvalidInputError):
            gate.predict(wrong)
