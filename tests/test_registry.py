"""The robot registry: one folder and one registration make a robot work everywhere."""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from support import forget_robot

from jacobian_ik.models import BACKENDS, ROBOTS, InvalidInputError, load, register, unregister
from jacobian_ik.models.registry import BUILTIN
from jacobian_ik.solvers import solve

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = Path(__file__).resolve().parent / "fixtures"


@pytest.fixture
def planar2():
    """The fixture folder's 2-link arm, registered for one test and removed afterwards."""
    sys.path.insert(0, str(FIXTURES))
    try:
        import planar2 as module  # the fixture package

        spec = register(module.SPEC)
        yield spec
    finally:
        sys.path.remove(str(FIXTURES))
        forget_robot("planar2")


def test_builtin_robots_are_registered_in_order() -> None:
    """ROBOTS holds exactly the built-in folders, in the paper's order."""
    assert tuple(ROBOTS) == BUILTIN


def test_fifth_robot_loads_on_both_backends(planar2, rng) -> None:
    """A registered fixture robot loads on both backends, which agree, and its Jacobian equals
    central differences of its FK."""
    analytic, mj = load("planar2"), load("planar2", backend="mujoco")
    q = analytic.random_q(rng, 200)
    xa, ja = analytic.fk_jacobian(q)
    xm, jm = mj.fk_jacobian(q)
    assert np.max(np.abs(xa - xm)) < 1e-12 and np.max(np.abs(ja - jm)) < 1e-12
    # the arm's geometry, typed independently: l = (1.0, 0.6)
    expected = np.stack(
        [np.cos(q[:, 0]) + 0.6 * np.cos(q.sum(-1)), np.sin(q[:, 0]) + 0.6 * np.sin(q.sum(-1))], -1
    )
    assert np.max(np.abs(xa - expected)) < 1e-12


@pytest.mark.parametrize("backend", BACKENDS)
def test_fifth_robot_solves(planar2, backend: str, rng) -> None:
    """solve() converges on random reachable goals of the fixture robot, and every converged
    answer's FK is within tol of its goal."""
    robot = load("planar2", backend=backend)
    goal = robot.fk(robot.random_q(rng, 50))
    res = solve(robot, np.tile(robot.home, (50, 1)), goal, tol=1e-8)
    assert res.success_rate == 1.0
    assert np.max(np.linalg.norm(robot.fk(res.q) - goal, axis=-1)) <= 1e-8


def test_fifth_robot_envs(planar2) -> None:
    """The reach and selector env ids of the fixture robot exist and pass Gymnasium's checker."""
    from gymnasium.utils.env_checker import check_env

    import jacobian_ik.envs  # noqa: F401  (registers the ids of every robot)

    for env_id in ("jacobian_ik/Reach-Planar2-v0", "jacobian_ik/MethodSelect-Planar2-v2"):
        env = gym.make(env_id)
        check_env(env.unwrapped, skip_render_check=True)
        obs, _ = env.reset(seed=0)
        assert env.observation_space.contains(obs)
        env.close()
    vec = gym.make_vec("jacobian_ik/Reach-Planar2-v0", 4, vectorization_mode="vector_entry_point")
    obs, _ = vec.reset(seed=0)
    assert obs.shape[0] == 4
    vec.close()


def test_register_rejects_duplicates_and_bad_names() -> None:
    """A taken name or a malformed one is refused and leaves the registry unchanged."""
    before = dict(ROBOTS)
    with pytest.raises(InvalidInputError, match="already registered"):
        register(ROBOTS["puma"])
    with pytest.raises(InvalidInputError, match="RobotSpec"):
        register("puma")  # type: ignore[arg-type]
    assert ROBOTS == before
    with pytest.raises(InvalidInputError, match="unknown robot"):
        unregister("pumma")


def _string_literals(path: Path) -> list[tuple[int, str]]:
    """String constants of a module that are not docstrings, with their line numbers."""
    tree = ast.parse(path.read_text())
    docstrings = set()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        if isinstance(body, list) and body and isinstance(body[0], ast.Expr):
            if isinstance(body[0].value, ast.Constant):
                docstrings.add(id(body[0].value))
    return [
        (node.lineno, node.value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant)
        and isinstance(node.value, str)
        and id(node) not in docstrings
    ]


def test_robot_names_only_in_their_folder_registry_and_paper_study() -> None:
    """No module outside a robot's folder, the registry and the paper study names a robot."""
    allowed = [ROOT / "models" / name for name in BUILTIN]
    allowed += [ROOT / "models" / "registry.py", ROOT / "solvers" / "paper"]
    found = []
    for folder in ("models", "solvers", "envs", "train"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            if any(path.is_relative_to(a) for a in allowed):
                continue
            found += [
                f"{path.relative_to(ROOT)}:{line}: {value!r}"
                for line, value in _string_literals(path)
                if value.lower() in BUILTIN or any(f"-{n.capitalize()}-" in value for n in BUILTIN)
            ]
    assert not found, "\n".join(found)
