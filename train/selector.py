"""A trained selector against every baseline on held-out tasks (``jacobian-ik evaluate-selector``).

All policies solve the same tasks: task ``i`` is what ``env.reset(seed=seed + i)`` of the selector
env draws (start and goal), so the numbers compare like with like. All tasks run in lockstep
through :class:`jacobian_ik.envs.SelectCore` (the arithmetic of the env itself), with the
policies' ``predict`` called on the whole batch.

Counting:

* ``iterations``: steps until ``|e| <= tolerance``; a task not solved within the episode
  budget counts the whole budget (so ``mean_iterations`` penalises failures; the mean over the
  solved tasks only is reported as ``mean_iterations_solved``).
* ``flops`` / ``flops_total``: arithmetic operations per task (mean) / over all tasks
  (:func:`jacobian_ik.solvers.paper.complexity.iteration_ops`)
  of what the policy must compute per iteration: the chosen method (pure methods, the paper's
  gate), mLM plus the transpose where it switches (safeguard), every candidate (greedy, and the
  agent, whose observation holds every candidate's predicted motion). The agent's network is
  extra and reported separately (``network_flops_per_step``).
* ``ascending``: fraction of steps that increased the distance.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..envs import SELECT_DEFAULTS, GatePolicy, MethodSelectEnv, SelectCore
from ..envs.defaults import DEFAULT_METHODS
from ..models import InvalidInputError

__all__ = [
    "BASELINES",
    "DEFAULT_EVAL_SEED",
    "SelectorRow",
    "evaluate_selector",
    "held_out_tasks",
    "rollout",
    "shipped_model",
]

#: The baselines, in table order (pinv runs in an env whose only action is pinv).
BASELINES = ("transpose", "mlm", "paper_gate", "safeguard", "greedy", "pinv")

#: Default first seed of the held-out tasks; training uses seeds far below it.
DEFAULT_EVAL_SEED = 1_000_000


@dataclass(frozen=True)
class SelectorRow:
    """One policy's outcome over the held-out tasks (see the module docstring)."""

    policy: str
    success: float
    mean_iterations: float
    median_iterations: float
    mean_iterations_solved: float
    flops: float
    flops_total: float
    ascending: float
    mlm_share: float
    network_flops_per_step: int = 0


def held_out_tasks(env: MethodSelectEnv, episodes: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """``q0 (episodes, n)``, goals ``(episodes, m)``: task ``i`` is ``env.reset(seed=seed + i)``."""
    q0, goal = [], []
    for i in range(episodes):
        env.reset(seed=seed + i)
        q0.append(env.core.q[0].copy())
        goal.append(env.core.goal[0].copy())
    return np.array(q0), np.array(goal)


def rollout(
    env: MethodSelectEnv,
    policy: Any,
    tasks: tuple[np.ndarray, np.ndarray],
    max_steps: int,
    evaluates: str = "chosen",
) -> dict[str, np.ndarray]:
    """Run ``policy`` on every task in lockstep; per-task arrays.

    Args:
        env: A selector env (its robot, action set, step rule and tolerance are used).
        policy: Anything with SB3's ``predict(obs, deterministic=True)``.
        tasks: ``(q0, goal)`` from :func:`held_out_tasks`.
        max_steps: Iteration budget.
        evaluates: What the policy computes per step: ``"chosen"`` (the chosen method),
            ``"all"`` (every candidate) or ``"safeguard"`` (mLM, plus the transpose when taken).

    Returns:
        ``success``, ``iterations``, ``ops``, ``ascents`` and ``mlm_steps``.
    """
    core = SelectCore(
        env.robot, env.methods, env.core.h, env.core.step_space, env.tolerance, env.core.alpha
    )
    core.set_tasks(*tasks)
    n_tasks = core.q.shape[0]
    done = core.dist <= env.tolerance
    iterations = np.zeros(n_tasks, dtype=int)
    ops = np.zeros(n_tasks)
    ascents = np.zeros(n_tasks, dtype=int)
    mlm_steps = np.zeros(n_tasks, dtype=int)
    mlm = env.methods.index("mlm") if "mlm" in env.methods else -1
    all_ops = float(core.ops.sum())
    for _ in range(max_steps):
        if done.all():
            break
        active = ~done
        actions = np.asarray(policy.predict(core.observe(), deterministic=True)[0]).reshape(-1)
        facts = core.step(actions, active)
        if evaluates == "all":
            step_ops = np.full(n_tasks, all_ops)
        elif evaluates == "safeguard":
            step_ops = core.ops[mlm] + np.where(actions == mlm, 0.0, facts["ops"])
        else:
            step_ops = facts["ops"].astype(float)
        iterations += active
        ops += np.where(active, step_ops, 0.0)
        ascents += active & facts["ascended"]
        mlm_steps += active & (actions == mlm)
        done |= core.dist <= env.tolerance
    success = core.dist <= env.tolerance
    return {
        "success": success,
        "iterations": iterations,
        "ops": ops,
        "ascents": ascents,
        "mlm_steps": mlm_steps,
    }


def _row(name: str, out: dict[str, np.ndarray], network_flops: int = 0) -> SelectorRow:
    it, ok = out["iterations"], out["success"]
    steps = max(int(it.sum()), 1)
    return SelectorRow(
        policy=name,
        success=float(ok.mean()),
        mean_iterations=float(it.mean()),
        median_iterations=float(np.median(it)),
        mean_iterations_solved=float(it[ok].mean()) if ok.any() else 0.0,
        flops=float(out["ops"].mean()),
        flops_total=float(out["ops"].sum()),
        ascending=float(out["ascents"].sum() / steps),
        mlm_share=float(out["mlm_steps"].sum() / steps),
        network_flops_per_step=int(network_flops),
    )


def network_flops(model: Any) -> int:
    """Multiply-adds x 2 of one forward pass of an SB3 model's action network."""
    import torch

    total = 0
    net = getattr(model.policy, "q_net", None) or model.policy
    for module in net.modules():
        if isinstance(module, torch.nn.Linear):
            total += 2 * module.in_features * module.out_features
    if hasattr(model.policy, "value_net"):  # PPO: the value head is not needed to act
        v = model.policy.value_net
        total -= 2 * v.in_features * v.out_features
        for module in model.policy.mlp_extractor.value_net.modules():
            if isinstance(module, torch.nn.Linear):
                total -= 2 * module.in_features * module.out_features
    return total


def shipped_model(robot: str) -> Path:
    """Path of the trained selector shipped for ``robot`` (``train/models/<robot>/model.zip``)."""
    root = resources.files("jacobian_ik.train")
    path = Path(str(root.joinpath("models").joinpath(robot).joinpath("model.zip")))
    if not path.is_file():
        raise InvalidInputError(f"no shipped selector model for {robot!r} (looked at {path})")
    return path


def load_model(path: str | Path) -> tuple[Any, dict[str, Any]]:
    """An SB3 model and its training config (``config.json`` next to it, if present)."""
    from stable_baselines3 import DQN, PPO

    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"`model` must be a saved SB3 model (.zip), not found: {path}")
    config_path = path.with_name("config.json")
    config = json.loads(config_path.read_text()) if config_path.is_file() else {}
    algo = config.get("algo", "ppo")
    cls: Any = {"ppo": PPO, "dqn": DQN}.get(algo)
    if cls is None:
        raise InvalidInputError(f"unknown algo {algo!r} in {config_path}")
    return cls.load(str(path), device="cpu"), config


def evaluate_selector(
    robot: str,
    model: Any = None,
    episodes: int = 500,
    seed: int = DEFAULT_EVAL_SEED,
    env_kwargs: dict[str, Any] | None = None,
    baselines: tuple[str, ...] = BASELINES,
) -> list[SelectorRow]:
    """The agent (if given) and the baselines on ``episodes`` held-out tasks.

    Args:
        robot: Robot name.
        model: An SB3 model (or anything with ``predict``), or None for the baselines only.
        episodes: Number of tasks.
        seed: Task ``i`` is drawn as ``env.reset(seed=seed + i)``.
        env_kwargs: Options of :class:`MethodSelectEnv` (the model's training config).
        baselines: Which baselines to run.
    """
    if int(episodes) < 1:
        raise InvalidInputError(f"`episodes` must be >= 1, got {episodes!r}")
    kwargs = dict(env_kwargs or {})
    kwargs["robot"] = robot
    env = MethodSelectEnv(**kwargs)
    limit = SELECT_DEFAULTS[robot].max_episode_steps
    tasks = held_out_tasks(env, int(episodes), int(seed))
    rows = []
    if model is not None:
        flops = network_flops(model) if hasattr(model, "policy") else 0
        rows.append(_row("agent", rollout(env, model, tasks, limit, "all"), flops))
    gate_kwargs = dict(kwargs, methods=DEFAULT_METHODS)
    gate_env = MethodSelectEnv(**gate_kwargs)
    for name in baselines:
        if name == "pinv":
            pinv_env = MethodSelectEnv(**dict(kwargs, methods=("pinv",)))
            policy = GatePolicy.for_env(pinv_env, "pinv")
            rows.append(_row(name, rollout(pinv_env, policy, tasks, limit)))
            continue
        policy = GatePolicy.for_env(gate_env, name)
        evaluates = {"greedy": "all", "safeguard": "safeguard"}.get(name, "chosen")
        rows.append(_row(name, rollout(gate_env, policy, tasks, limit, evaluates)))
    return rows
