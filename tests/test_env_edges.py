"""The envs' edges under ``gym.make``: a reset that raises, goal ranges no goal reaches, the
checkers headless, and what the docs say the env helpers return."""

from __future__ import annotations

import inspect
import warnings
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.spaces import Discrete
from gymnasium.utils.env_checker import check_env

import jacobian_ik.envs
from jacobian_ik.envs import (
    DEFAULTS,
    MethodSelectEnv,
    MethodSelectVectorEnv,
    ReachEnv,
    ReachVectorEnv,
)
from jacobian_ik.envs.common.layout import error_bounds
from jacobian_ik.envs.common.sampling import task_distance
from jacobian_ik.models import InvalidInputError, load

gym.register_envs(jacobian_ik.envs)

#: Every registered id of the package (per robot, and the any-robot ones).
ENV_IDS = sorted(key for key in gym.registry if key.startswith("jacobian_ik/"))

#: Resets that raise InvalidInputError on every env: an unknown key, a bad seed, a bad q0.
BAD_RESETS: tuple[dict[str, Any], ...] = (
    {"options": {"goals": None}},
    {"seed": -1},
    {"options": {"q0": [np.nan]}},
)

#: A goal range no draw reaches: 1-2 task units away, within 1e-6 rad of the start per joint.
UNDRAWABLE = {"goal_distance": (1.0, 2.0), "goal_spread": 1e-6}

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _still(env: Any) -> Any:
    """An action that leaves the reach env where it is (zero step); action 0 of a selector."""
    space = env.action_space
    return 0 if isinstance(space, Discrete) else np.zeros(space.shape, dtype=np.float32)


def _episode_length(env: Any, cap: int) -> tuple[int, bool]:
    """Steps until the episode ends (at most ``cap``) and whether it was truncated."""
    for t in range(1, cap + 1):
        _, _, terminated, truncated, _ = env.step(_still(env))
        if terminated or truncated:
            return t, bool(truncated)
    return cap, False


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_failed_reset_under_make_never_lets_an_episode_run_past_its_limit(env_id: str):
    """Under gym.make, after a reset that raises (its TimeLimit already zeroed), step() raises
    ResetNeeded until a reset succeeds, and the next episode ends by max_episode_steps."""
    env = gym.make(env_id)
    assert env.spec is not None and env.spec.max_episode_steps is not None
    limit = env.spec.max_episode_steps
    env.reset(seed=0)
    for _ in range(limit - 1):  # the case: one step before the limit
        env.step(_still(env))
    for bad in BAD_RESETS:
        with pytest.raises(InvalidInputError):
            env.reset(**bad)
        with pytest.raises(gym.error.ResetNeeded):
            env.step(_still(env))
    env.reset(seed=1)
    length, truncated = _episode_length(env, 2 * limit)
    assert length <= limit
    if not isinstance(env.action_space, Discrete):  # a reach env that does not move: the limit
        assert (length, truncated) == (limit, True)


@pytest.mark.parametrize("make", [ReachEnv, MethodSelectEnv], ids=["reach", "selector"])
def test_a_failed_step_keeps_the_episode_and_a_failed_reset_ends_it(make):
    """A step that raises leaves the episode running; a reset that raises ends it (step raises
    ResetNeeded) and the next reset starts a normal episode."""
    env = make("scara")
    env.reset(seed=0)
    bad_action = 7 if isinstance(env.action_space, Discrete) else np.full(4, np.nan)
    with pytest.raises(InvalidInputError):
        env.step(bad_action)
    env.step(_still(env))  # still running
    with pytest.raises(InvalidInputError):
        env.reset(options={"goals": None})
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        env.step(_still(env))
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    env.step(_still(env))


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_an_unreachable_goal_distance_is_refused_when_the_env_is_made(env_id: str):
    """A goal_distance farther than any two task positions raises InvalidInputError naming
    goal_distance from gym.make (not a RuntimeError at reset)."""
    with pytest.raises(InvalidInputError, match=r"`goal_distance`.*unreachable"):
        gym.make(env_id, goal_distance=(1e6, 2e6))


@pytest.mark.parametrize(
    "make",
    [
        lambda: ReachEnv("planar3", **UNDRAWABLE),
        lambda: MethodSelectEnv("planar3", **UNDRAWABLE),
        lambda: ReachVectorEnv(2, robot="planar3", **UNDRAWABLE),
        lambda: MethodSelectVectorEnv(2, robot="planar3", **UNDRAWABLE),
    ],
    ids=["reach", "selector", "reach-vector", "selector-vector"],
)
def test_a_goal_range_no_draw_reaches_raises_naming_it_at_reset(make):
    """A goal range that passes the construction check but that no draw reaches raises
    InvalidInputError (a ValueError) naming goal_distance and goal_spread at reset."""
    env = make()
    with pytest.raises(InvalidInputError, match=r"`goal_distance`.*`goal_spread`"):
        env.reset(seed=0)


def test_the_reachability_bound_is_sound(robot_name: str):
    """No two configurations of a robot are farther apart in task space than the bound past
    which check_reachable refuses a goal_distance (it never refuses a reachable range)."""
    env = ReachEnv(robot_name)
    robot, rng = env.robot, np.random.default_rng(0)
    x = robot.fk(robot.random_q(rng, 4000))
    largest = float(np.linalg.norm(error_bounds(robot, DEFAULTS[robot_name].workspace)))
    assert np.max(task_distance(x[:2000], x[2000:], robot)) <= largest
    ReachEnv(robot_name, goal_distance=(0.99 * largest, largest))  # made: not refused


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_gymnasium_checker_passes_headless_with_its_render_check(env_id: str, monkeypatch):
    """Without a display, check_env(env.unwrapped) passes with the render check on (every
    warning an error): "human" is listed only where a display exists."""
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    env = gym.make(env_id)
    assert "human" not in env.metadata["render_modes"]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped)
    env.close()


def test_human_rendering_needs_a_display(monkeypatch):
    """Headless, render_mode="human" is refused when the reach env is made, naming the display;
    with a display the instance lists it (the class always does)."""
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    with pytest.raises(InvalidInputError, match="display"):
        gym.make("jacobian_ik/Reach-Planar3-v0", render_mode="human")
    assert ReachEnv("planar3").metadata["render_modes"] == ["rgb_array"]
    monkeypatch.setenv("DISPLAY", ":0")
    assert ReachEnv("planar3").metadata["render_modes"] == ["human", "rgb_array"]
    assert ReachEnv.metadata["render_modes"] == ["human", "rgb_array"]


def test_docs_say_what_load_reach_agent_returns():
    """docs/environments.md says load_reach_agent returns the pair its signature returns."""
    from jacobian_ik.train.reach_training import load_reach_agent

    returns = str(inspect.signature(load_reach_agent).return_annotation)
    assert returns.startswith("tuple[") and returns.count(",") >= 1
    text = " ".join((DOCS / "environments.md").read_text().split())
    assert "load_reach_agent(path)` returns `(agent, config)`" in text


def test_a_robot_loaded_from_a_file_gets_the_same_edges():
    """Reach-v1 on an MJCF arm: an unreachable goal_distance is refused at make, and a failed
    reset ends the episode."""
    path = ROOT / "models" / "examples" / "arm6.xml"
    with pytest.raises(InvalidInputError, match="`goal_distance`"):
        gym.make("jacobian_ik/Reach-v1", robot=str(path), goal_distance=(1e6, 2e6))
    env = gym.make("jacobian_ik/Reach-v1", robot=str(path))
    env.reset(seed=0)
    with pytest.raises(InvalidInputError):
        env.reset(seed=-1)
    with pytest.raises(gym.error.ResetNeeded):
        env.step(_still(env))
    assert load(str(path)).n == env.unwrapped.robot.n


def test_the_any_arm_ids_are_v1_and_v0_names_its_successor():
    """Reach-v1 and MethodSelect-v1 (file arms: compiled chain, wrapping hinges, pose defaults
    by position reach) replaced the v0 ids of 0.3.0: asking for v0 names the current version
    (MethodSelect: v2, the observation option)."""
    import gymnasium as gym

    import jacobian_ik.envs  # noqa: F401

    for name, now in (("jacobian_ik/Reach", 1), ("jacobian_ik/MethodSelect", 2)):
        assert f"{name}-v{now}" in gym.registry and f"{name}-v0" not in gym.registry
        with pytest.raises(gym.error.DeprecatedEnv, match=f"{name}-v{now}"):
            gym.make(f"{name}-v0", robot="puma")


def test_the_selector_ids_are_v2_and_v1_names_its_successor():
    """MethodSelect-v2 and MethodSelect-<Robot>-v2 (the observation option) replaced the v1 ids:
    asking for a v1 name raises Gymnasium's DeprecatedEnv naming its v2."""
    import gymnasium as gym

    from jacobian_ik.envs import ANY_SELECT_ID, SELECT_IDS, VERSIONS

    assert VERSIONS["MethodSelect"] == 2
    for new in (ANY_SELECT_ID, *SELECT_IDS.values()):
        assert new.endswith("-v2") and new in gym.registry
        old = new[: -len("v2")] + "v1"
        assert old not in gym.registry
        with pytest.raises(gym.error.DeprecatedEnv, match=new):
            gym.make(old)
