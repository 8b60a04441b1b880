"""The reach batch core at N against N single envs, and the lockstep vector-env base's autoreset
bookkeeping (step counters, autoreset flags, generators, reset masks) in both vector envs."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

import jacobian_ik.envs  # noqa: F401  (registers the ids)
from jacobian_ik.envs import (
    ENV_IDS,
    SELECT_IDS,
    MethodSelectVectorEnv,
    ReachCore,
    ReachEnv,
    ReachVectorEnv,
)
from jacobian_ik.envs.common.vector import LockstepVectorEnv
from jacobian_ik.models import InvalidInputError

#: (control, engine, reward_type, extra kwargs): the numpy and the compiled step, both controls.
CASES = [
    ("joint", "numpy", "log", {}),
    ("joint", "numba", "sparse", {}),
    ("task", "auto", "dense", {"task_step": 0.2}),
]


def _vector(family: str, k: int, steps: int) -> LockstepVectorEnv:
    eid = ENV_IDS["planar3"] if family == "reach" else SELECT_IDS["planar3"]
    vec = gym.make_vec(eid, k, vectorization_mode="vector_entry_point").unwrapped
    vec.max_episode_steps = steps
    assert isinstance(vec, LockstepVectorEnv)
    return vec


def _actions(vec: LockstepVectorEnv, rng: np.random.Generator) -> np.ndarray:
    if isinstance(vec, ReachVectorEnv):
        return rng.uniform(-1, 1, vec.action_space.shape).astype(np.float32)
    return rng.integers(0, vec.single_action_space.n, vec.num_envs)  # type: ignore[attr-defined]


@pytest.mark.parametrize(("control", "engine", "reward_type", "extra"), CASES)
def test_reach_core_at_n_gives_the_episodes_of_n_single_envs(control, engine, reward_type, extra):
    """ReachVectorEnv (the core at N) replays N single ReachEnvs (the core at N = 1) step by
    step: observations, rewards, episode ends, infos and autoreset."""
    kwargs = {"control": control, "engine": engine, "reward_type": reward_type, **extra}
    k, seed, limit = 3, 7, 12
    vec = ReachVectorEnv(k, max_episode_steps=limit, robot="planar3", **kwargs)
    singles = [gym.make(ENV_IDS["planar3"], max_episode_steps=limit, **kwargs) for _ in range(k)]
    assert isinstance(vec.core, ReachCore) and vec.core.n_tasks == k
    assert all(isinstance(s.unwrapped, ReachEnv) and s.unwrapped.core.n_tasks == 1 for s in singles)
    vo, vinfo = vec.reset(seed=seed)
    outs = [s.reset(seed=seed + i) for i, s in enumerate(singles)]
    for i, (o, info) in enumerate(outs):
        np.testing.assert_array_equal(o, vo[i])
        assert info["distance"] == vinfo["distance"][i]
    rng, done, ends = np.random.default_rng(1), [False] * k, 0
    for _ in range(40):
        acts = rng.uniform(-1, 1, vec.action_space.shape).astype(np.float32)
        vo, vr, vterm, vtrunc, vinfo = vec.step(acts)
        for i, env in enumerate(singles):
            if done[i]:
                o, r, term, trunc = env.reset()[0], 0.0, False, False
            else:
                o, r, term, trunc, info = env.step(acts[i])
                np.testing.assert_array_equal(info["q"], vinfo["q"][i])
                assert info["is_success"] == vinfo["is_success"][i]
            done[i] = term or trunc
            ends += done[i]
            np.testing.assert_array_equal(o, vo[i])
            assert (r, term, trunc) == (vr[i], vterm[i], vtrunc[i])
    assert ends > 0  # the autoreset ran


@pytest.mark.parametrize("family", ["reach", "select"])
def test_step_before_reset_raises(family: str):
    """A vector env refuses step() until its first reset."""
    vec = _vector(family, 2, 5)
    with pytest.raises(InvalidInputError, match="reset"):
        vec.step(_actions(vec, np.random.default_rng(0)))


@pytest.mark.parametrize("family", ["reach", "select"])
def test_truncation_then_autoreset_next_step(family: str):
    """At the step limit every sub-env is truncated; the next step resets it (reward 0, not
    terminated or truncated, counter back to 0) instead of moving it."""
    limit = 3
    vec = _vector(family, 4, limit)
    vec.reset(seed=0, options={"goal": _far_goal(vec)})
    rng = np.random.default_rng(0)
    for t in range(1, limit + 1):
        _, _, term, trunc, _ = vec.step(_actions(vec, rng))
        assert not term.any()
        np.testing.assert_array_equal(vec.elapsed, t)
    assert trunc.all()
    q_before = vec.core.q.copy()  # type: ignore[attr-defined]
    _, reward, term, trunc, _ = vec.step(_actions(vec, rng))
    np.testing.assert_array_equal(reward, 0.0)
    assert not term.any() and not trunc.any()
    np.testing.assert_array_equal(vec.elapsed, 0)
    assert not np.array_equal(vec.core.q, q_before)  # type: ignore[attr-defined]  (new tasks)
    vec.step(_actions(vec, rng))
    np.testing.assert_array_equal(vec.elapsed, 1)


@pytest.mark.parametrize("family", ["reach", "select"])
def test_reset_mask_restarts_only_the_masked_sub_envs(family: str):
    """reset(options={"reset_mask": m}) zeroes the counters and clears the pending autoreset of
    the masked sub-envs only; the others keep their task, counter and flag."""
    vec = _vector(family, 3, 2)
    vec.reset(seed=0, options={"goal": _far_goal(vec)})
    rng = np.random.default_rng(0)
    vec.step(_actions(vec, rng))
    vec.step(_actions(vec, rng))  # every sub-env truncated: autoreset pending
    assert vec._autoreset.all()
    q_before = vec.core.q.copy()  # type: ignore[attr-defined]
    mask = np.array([True, False, True])
    vec.reset(options={"reset_mask": mask})
    np.testing.assert_array_equal(vec.elapsed, [0, 2, 0])
    np.testing.assert_array_equal(vec._autoreset, ~mask)
    np.testing.assert_array_equal(vec.core.q[1], q_before[1])  # type: ignore[attr-defined]
    _, reward, _, _, _ = vec.step(_actions(vec, rng))
    assert reward[1] == 0.0 and vec.elapsed[1] == 0  # sub-env 1 is reset by this step
    np.testing.assert_array_equal(vec.elapsed[mask], 1)


@pytest.mark.parametrize("family", ["reach", "select"])
def test_a_reset_that_raises_keeps_the_bookkeeping(family: str):
    """A reset refused for its options leaves counters, flags and generators as they were."""
    vec = _vector(family, 2, 2)
    vec.reset(seed=0, options={"goal": _far_goal(vec)})
    rng = np.random.default_rng(0)
    vec.step(_actions(vec, rng))
    vec.step(_actions(vec, rng))
    elapsed, flags = vec.elapsed.copy(), vec._autoreset.copy()
    assert vec._rngs is not None
    states = [g.bit_generator.state for g in vec._rngs]
    with pytest.raises(InvalidInputError, match="reset_mask"):
        vec.reset(seed=5, options={"reset_mask": [1, 0]})
    np.testing.assert_array_equal(vec.elapsed, elapsed)
    np.testing.assert_array_equal(vec._autoreset, flags)
    assert [g.bit_generator.state for g in vec._rngs] == states


@pytest.mark.parametrize("cls", [ReachVectorEnv, MethodSelectVectorEnv])
def test_constructor_numbers_are_checked_first(cls: type):
    """num_envs and max_episode_steps are checked before the template env is made (an unknown
    robot is not what the error names)."""
    with pytest.raises(InvalidInputError, match="num_envs"):
        cls(num_envs=0, robot="no-such-robot")
    with pytest.raises(InvalidInputError, match="max_episode_steps"):
        cls(num_envs=1, max_episode_steps=0, robot="no-such-robot")


def _far_goal(vec: LockstepVectorEnv) -> np.ndarray:
    """A goal of every sub-env that no short episode reaches (so episodes end by truncation)."""
    robot = vec.robot
    goal = robot.fk(robot.home)
    far = np.array(goal, dtype=float)
    far[0] = -far[0] if abs(far[0]) > 0.5 else far[0] + 1.0
    return far
