"""The selector's robot-agnostic observation (``observation="agnostic"``, :class:`AgnosticLayout`):
one size on every arm, inside its space, finite, the same from both engines and single or
vector, refused when misspelt, and free of units (an arm scaled by 10 observes the same)."""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import jacobian_ik.envs
from jacobian_ik.envs import (
    ANY_SELECT_ID,
    OBSERVATIONS,
    SELECT_IDS,
    AgnosticLayout,
    GatePolicy,
    MethodSelectEnv,
    MethodSelectVectorEnv,
    SelectCore,
)
from jacobian_ik.models import InvalidInputError, example_arms, load

gym.register_envs(jacobian_ik.envs)

#: Every example MJCF arm (the URDF twin of ur5e is the same arm) with its site.
ARMS = {name: str(path) for name, path in example_arms().items() if not name.endswith("_urdf")}
TASKS = ("position", "pose")


def _site(name: str) -> str | None:
    return None if name == "arm7" else "tool"


def _rollout(env: gym.Env, seed: int, steps: int) -> np.ndarray:
    """Observations of ``steps`` random-action steps (resetting after an episode ends)."""
    rng = np.random.default_rng(seed)
    obs, _ = env.reset(seed=seed)
    seen = [obs]
    for _ in range(steps):
        obs, _, terminated, truncated, _ = env.step(int(rng.integers(0, 2)))
        seen.append(obs)
        if terminated or truncated:
            obs, _ = env.reset()
            seen.append(obs)
    return np.array(seen)


def _every_env() -> list[tuple[str, dict]]:
    cases = [(SELECT_IDS[name], {}) for name in sorted(SELECT_IDS)]
    for name, path in ARMS.items():
        for task in TASKS:
            cases.append((ANY_SELECT_ID, {"robot": path, "site": _site(name), "task": task}))
    return cases


def test_one_size_inside_the_space_and_finite_on_every_arm():
    """On every paper robot and every example arm (position and pose) the agnostic observation
    has 7 + 5k = 17 entries, float32, finite and inside its (identical) space along rollouts."""
    spaces = set()
    for env_id, kw in _every_env():
        env = gym.make(env_id, observation="agnostic", **kw)
        space = env.observation_space
        spaces.add((space.shape, tuple(space.low), tuple(space.high)))
        assert isinstance(env.unwrapped.layout, AgnosticLayout)
        seen = _rollout(env, 0, 40)
        assert seen.dtype == np.float32 and seen.shape[1] == 17
        assert np.all(np.isfinite(seen))
        assert all(space.contains(o) for o in seen), (env_id, kw)
    assert len(spaces) == 1


def test_default_observation_is_the_robot_layout():
    """observation="robot" is the default: the same observations as before the option."""
    assert OBSERVATIONS == ("robot", "agnostic")
    a = gym.make(SELECT_IDS["puma"], engine="numpy")
    b = gym.make(SELECT_IDS["puma"], engine="numpy", observation="robot")
    assert a.observation_space == b.observation_space and a.observation_space.shape == (36,)
    np.testing.assert_array_equal(_rollout(a, 2, 30), _rollout(b, 2, 30))


def test_bad_observation_or_horizon_is_refused_naming_it():
    """A misspelt observation (or a non-positive horizon) raises InvalidInputError naming the
    parameter, from the env, the vector env and the core; an env made before is unaffected."""
    env = MethodSelectEnv("planar3", engine="numpy", observation="agnostic")
    before = env.reset(seed=1)[0]
    for bad in ("Agnostic", "", None, 1):
        with pytest.raises(InvalidInputError, match="observation"):
            MethodSelectEnv("planar3", observation=bad)
        with pytest.raises(InvalidInputError, match="observation"):
            gym.make(SELECT_IDS["puma"], observation=bad)
        with pytest.raises(InvalidInputError, match="observation"):
            MethodSelectVectorEnv(2, robot="puma", observation=bad)
        with pytest.raises(InvalidInputError, match="observation"):
            SelectCore(env.robot, ("transpose", "mlm"), 0.01, "task", 1e-3, observation=bad)
    for bad in (0, -3, 2.5, True):
        with pytest.raises(InvalidInputError, match="horizon"):
            MethodSelectEnv("planar3", observation="agnostic", horizon=bad)
    np.testing.assert_array_equal(env.core.observe()[0], before)


@pytest.mark.parametrize("env_id", sorted(SELECT_IDS.values()))
def test_checker_passes(env_id: str):
    """Gymnasium's env checker passes on the agnostic observation (rendering tested apart)."""
    check_env(gym.make(env_id, observation="agnostic").unwrapped, skip_render_check=True)


def test_checker_passes_on_a_file_arm():
    """... and on a file arm's pose task."""
    env = gym.make(
        ANY_SELECT_ID, robot=ARMS["panda"], site="tool", task="pose", observation="agnostic"
    )
    check_env(env.unwrapped, skip_render_check=True)


@pytest.mark.parametrize("engine", ["numba", "numpy"])
def test_vector_env_equals_single_envs(engine: str):
    """The native vector env with the agnostic observation gives SyncVectorEnv's observations,
    rewards, terminations and truncations bit for bit, through autoresets."""
    env_id, k = SELECT_IDS["puma"], 5
    kw = {"engine": engine, "observation": "agnostic"}
    native = gym.make_vec(env_id, k, vectorization_mode="vector_entry_point", **kw)
    native.unwrapped.max_episode_steps = 20
    sync = gym.vector.SyncVectorEnv(
        [lambda: gym.make(env_id, max_episode_steps=20, **kw) for _ in range(k)]
    )
    rng = np.random.default_rng(5)
    np.testing.assert_array_equal(native.reset(seed=3)[0], sync.reset(seed=3)[0])
    ends = 0
    for _ in range(70):
        action = rng.integers(0, 2, k)
        a, b = native.step(action), sync.step(action)
        for x, y in zip(a[:4], b[:4]):
            np.testing.assert_array_equal(x, y)
        ends += int(np.sum(a[2] | a[3]))
    assert ends >= k


def test_entries_read_back_as_their_definitions():
    """The blocks are what the table says: the iteration fraction counts steps over the
    horizon, last_action is the one-hot of the action, trend the running mean of the
    progress, joint_share sums to 1, and the gates accept the layout."""
    env = MethodSelectEnv("puma", engine="numpy", observation="agnostic", horizon=40)
    lay = env.layout
    obs, _ = env.reset(seed=4)
    assert lay.read(obs, "iteration")[0] == 0.0 and not lay.read(obs, "last_action").any()
    trend = 0.0
    for t in range(1, 6):
        obs, *_ = env.step(t % 2)
        trend = 0.75 * trend + 0.25 * float(np.clip(env.core.last_progress[0], -1.0, 1.0))
        assert lay.read(obs, "iteration")[0] == pytest.approx(t / 40, rel=1e-6)
        assert lay.read(obs, "last_action").tolist() == [float(t % 2 == 0), float(t % 2 == 1)]
        assert lay.read(obs, "trend")[0] == pytest.approx(trend, abs=1e-6)
        share = lay.read(obs, "joint_share")
        assert share.sum() == pytest.approx(1.0, abs=1e-6) or not share.any()
    gate = GatePolicy.for_env(env, "paper_gate")
    assert gate.predict(obs)[0] in (0, 1)


def _scaled_arm(path: str, scale: float, out: Path) -> str:
    """The MJCF arm with every length (body, joint and site positions, geom segments) times
    ``scale``: the same arm in other units."""
    tree = ET.parse(path)
    for el in tree.iter():
        for attr in ("pos", "fromto"):
            if attr in el.attrib:
                values = [float(v) * scale for v in el.attrib[attr].split()]
                el.attrib[attr] = " ".join(repr(v) for v in values)
    target = out / f"scaled{scale:g}_{Path(path).name}"
    tree.write(target)
    return str(target)


def _cosine_rule_episode(core: SelectCore, q0: np.ndarray, goal: np.ndarray, steps: int):
    """Observations and actions of the rule "mLM when its cosine > 0.9, else the transpose",
    which reads only the agnostic observation."""
    core.set_tasks(q0, goal)
    lay, seen, actions = core.layout, [], []
    for _ in range(steps):
        obs = core.observe()
        a = np.where(lay.read(obs, "cosine")[:, 1] > 0.9, 1, 0)
        seen.append(obs)
        actions.append(a)
        core.step(a, core.dist > core.tolerance)
    return np.array(seen), np.array(actions)


@pytest.mark.parametrize("name", ["panda", "arm6"])
def test_a_scaled_arm_observes_the_same(name: str, tmp_path: Path):
    """An arm scaled by 10 (lengths, goals, step bound and tolerance alike) gives the agnostic
    observations of the original to 1e-5 and the same actions of a policy reading only them,
    over 60 steps of 16 position tasks; the robot layout's log_trace differs (by log10 100)."""
    scale = 10.0
    base = load(ARMS[name], site="tool", task="position")
    big = load(_scaled_arm(ARMS[name], scale, tmp_path), site="tool", task="position")
    rng = np.random.default_rng(11)
    q0 = base.random_q(rng, 16)
    goal = base.fk(base.clip(q0 + rng.normal(0.0, 0.5, q0.shape)))
    np.testing.assert_allclose(big.fk(q0), scale * base.fk(q0), rtol=1e-12, atol=1e-12)
    runs = []
    for robot, s in ((base, 1.0), (big, scale)):
        core = SelectCore(robot, ("transpose", "mlm"), 0.02 * s, "task", 1e-3 * s,
                          observation="agnostic")  # fmt: skip
        runs.append(_cosine_rule_episode(core, q0, s * goal, 60))
    (obs_a, act_a), (obs_b, act_b) = runs
    np.testing.assert_array_equal(act_a, act_b)
    np.testing.assert_allclose(obs_a, obs_b, atol=1e-5)
    assert 0 < act_a.mean() < 1  # the rule used both methods
    robot_layout = [
        SelectCore(r, ("transpose", "mlm"), 0.02 * s, "task", 1e-3 * s)
        for r, s in ((base, 1.0), (big, scale))
    ]
    for core, s in zip(robot_layout, (1.0, scale)):
        core.set_tasks(q0, s * goal)
    traces = [c.layout.read(c.observe(), "log_trace")[:, 0] for c in robot_layout]
    unclipped = (np.abs(traces[0]) < 5) & (np.abs(traces[1]) < 5)
    np.testing.assert_allclose((traces[1] - traces[0])[unclipped], 2.0, atol=1e-5)
