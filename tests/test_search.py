"""The search ceiling (beam search over transpose and mLM) against the pure rollouts."""

from __future__ import annotations

import numpy as np
import pytest

from jacobian_ik.envs import SELECT_DEFAULTS, GatePolicy, MethodSelectEnv
from jacobian_ik.train.rollout import held_out_tasks, rollout
from jacobian_ik.train.search import beam_search
from jacobian_ik.train.selector import _oracle


@pytest.mark.parametrize("robot", ["planar3", "scara"])
def test_beam_search_is_never_worse_than_the_oracle(robot: str) -> None:
    """Beam 2 holds only the two pure sequences: it equals the oracle task by task (computed
    from the pure rollouts). A wider beam solves every task the oracle solves, no later."""
    env = MethodSelectEnv(robot=robot)
    limit = SELECT_DEFAULTS[robot].max_episode_steps
    tasks = held_out_tasks(env, 40, 4242)
    pure = [rollout(env, GatePolicy.for_env(env, name), tasks, limit) for name in env.methods]
    oracle = _oracle(*pure)
    narrow = beam_search(env, tasks, limit, beam=2)
    np.testing.assert_array_equal(narrow["success"], oracle["success"])
    np.testing.assert_array_equal(narrow["iterations"], oracle["iterations"])
    wide = beam_search(env, tasks, limit, beam=16)
    assert np.all(wide["success"] >= oracle["success"])
    assert np.all(wide["iterations"][oracle["success"]] <= oracle["iterations"][oracle["success"]])
    assert wide["iterations"].mean() < oracle["iterations"].mean()  # the search finds better
