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

Several models (the seeds of a sweep): the ``agent`` row pools every seed's tasks and gains
``seeds``, ``success_ci`` and ``mean_iterations_ci`` (95 % percentile bootstrap,
``scipy.stats.bootstrap`` with the seeds and the tasks resampled independently, 2000 resamples,
seeded) and ``iqm_iterations`` (interquartile mean over seeds x tasks). The ``oracle`` row is, per
task, the better of pure transpose and pure mLM with hindsight (solved if either solves; iterations
the smaller, failures at the budget); the ``search`` row is the best transpose/mLM sequence a beam
search finds per task (:mod:`jacobian_ik.train.search`, beam 64), the reference for any gate
between the two (not a proven ceiling); the ``distilled`` row (given the models' distilled gates,
:mod:`jacobian_ik.train.distill`) is pooled like the agent's and its ``network_flops_per_step`` is
the tree's decision cost. ``agent_only`` / ``other_only`` count the (seed, task) pairs that only
the agent / only the best single rule (``compared_with``, the most successful of transpose, mLM,
paper gate, safeguard) solves; ``success_diff`` and ``success_diff_ci`` are the mean paired
difference of success (agent minus that rule, task by task) and its 95 % interval, bootstrapped
like the others (one model: over the tasks alone). A difference whose interval contains 0 is no
difference.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..envs import SELECT_DEFAULTS, GatePolicy, MethodSelectEnv
from ..envs.defaults import DEFAULT_METHODS
from ..models import InvalidInputError
from .progress import progress_bar
from .search import DEFAULT_BEAM, beam_search

__all__ = [
    "BASELINES",
    "COMPARED",
    "DEFAULT_EVAL_SEED",
    "SelectorRow",
    "evaluate_selector",
    "held_out_tasks",
    "rollout",
    "shipped_model",
]

#: The baselines, in table order (pinv runs in an env whose only action is pinv).
BASELINES = ("transpose", "mlm", "paper_gate", "safeguard", "greedy", "pinv")

#: The single rules the agent is compared with (its paired counts; the summary line).
COMPARED = ("transpose", "mlm", "paper_gate", "safeguard")

#: Bootstrap resamples of the intervals over seeds and tasks.
RESAMPLES = 2000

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
    seeds: int = 0
    success_ci: tuple[float, float] | None = None
    mean_iterations_ci: tuple[float, float] | None = None
    iqm_iterations: float | None = None
    agent_only: int | None = None
    other_only: int | None = None
    compared_with: str | None = None
    success_diff: float | None = None
    success_diff_ci: tuple[float, float] | None = None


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
    seen: list[np.ndarray] | None = None,
) -> dict[str, np.ndarray]:
    """Run ``policy`` on every task in lockstep; per-task arrays.

    Args:
        env: A selector env (its robot, action set, step rule and tolerance are used).
        policy: Anything with SB3's ``predict(obs, deterministic=True)``.
        tasks: ``(q0, goal)`` from :func:`held_out_tasks`.
        max_steps: Iteration budget.
        evaluates: What the policy computes per step: ``"chosen"`` (the chosen method),
            ``"all"`` (every candidate) or ``"safeguard"`` (mLM, plus the transpose when taken).
        seen: If a list, the observations of the unfinished tasks before each step are
            appended to it (the states the policy visits).

    Returns:
        ``success``, ``iterations``, ``ops``, ``ascents`` and ``mlm_steps``.
    """
    core = env.core.like()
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
        obs = core.observe()
        if seen is not None:
            seen.append(obs[active])
        actions = np.asarray(policy.predict(obs, deterministic=True)[0]).reshape(-1)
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


def load_model(path: str | Path, env: Any = None) -> tuple[Any, dict[str, Any]]:
    """An SB3 model and its training config (``config.json`` next to it, if present).

    ``env``: passed to SB3's ``load`` (needed for a model trained with HER's replay buffer).
    """
    from .training import algo_class

    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"`model` must be a saved SB3 model (.zip), not found: {path}")
    config_path = path.with_name("config.json")
    config = json.loads(config_path.read_text()) if config_path.is_file() else {}
    algo = config.get("algo", "ppo")
    try:
        cls = algo_class(algo)
    except InvalidInputError:
        raise InvalidInputError(f"unknown algo {algo!r} in {config_path}") from None
    return cls.load(str(path), env=env, device="cpu"), config


def _pooled(outs: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Several rollouts' per-task arrays, concatenated."""
    return {key: np.concatenate([out[key] for out in outs]) for key in outs[0]}


def _interval(matrix: np.ndarray) -> tuple[float, float] | None:
    """95 % percentile bootstrap of the mean of ``matrix (seeds, tasks)``, seeds and tasks
    resampled independently (``scipy.stats.bootstrap``); one seed: the tasks alone. None for a
    single task (nothing to resample)."""
    from scipy import stats

    if matrix.shape[1] < 2:
        return None
    if np.all(matrix == matrix.flat[0]):  # no spread: the interval is the value (not NaN)
        return float(matrix.flat[0]), float(matrix.flat[0])
    one_seed = matrix.shape[0] == 1
    tasks = np.arange(matrix.shape[1])
    samples = (tasks,) if one_seed else (np.arange(matrix.shape[0]), tasks)

    def mean(*index: np.ndarray) -> float:  # (seeds, tasks), or (tasks,) for one seed
        seeds = np.zeros(1, dtype=int) if one_seed else index[0].astype(int)
        return float(matrix[np.ix_(seeds, index[-1].astype(int))].mean())

    res = stats.bootstrap(
        samples,
        mean,
        paired=False,
        vectorized=False,
        n_resamples=RESAMPLES,
        method="percentile",
        rng=np.random.default_rng(0),
    )
    low, high = res.confidence_interval
    return float(low), float(high)


def _agent_row(
    outs: list[dict[str, np.ndarray]],
    flops: int,
    baselines: dict[str, dict[str, np.ndarray]],
    name: str = "agent",
) -> SelectorRow:
    """The agent (or distilled) row: pooled over seeds; intervals and paired counts with
    several seeds."""
    row = _row(name, _pooled(outs), flops)
    extra: dict[str, Any] = {"seeds": len(outs)}
    compared = [name for name in COMPARED if name in baselines]
    if compared:
        best = max(compared, key=lambda name: baselines[name]["success"].mean())
        other = baselines[best]["success"]
        extra["compared_with"] = best
        extra["agent_only"] = int(sum(np.sum(o["success"] & ~other) for o in outs))
        extra["other_only"] = int(sum(np.sum(~o["success"] & other) for o in outs))
        # the paired difference, task by task (the rule is deterministic: one column per task)
        diff = np.array([o["success"].astype(float) - other for o in outs])
        extra["success_diff"] = float(diff.mean())
        extra["success_diff_ci"] = _interval(diff)
    if len(outs) > 1:
        from scipy import stats

        success = np.array([o["success"] for o in outs], dtype=float)
        iterations = np.array([o["iterations"] for o in outs], dtype=float)
        extra["success_ci"] = _interval(success)
        extra["mean_iterations_ci"] = _interval(iterations)
        extra["iqm_iterations"] = float(stats.trim_mean(iterations.ravel(), 0.25))
    return replace(row, **extra)


def _oracle(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """Per task the better of two rollouts with hindsight (solved first, then iterations)."""
    pick_b = (b["success"] & ~a["success"]) | (
        (b["success"] == a["success"]) & (b["iterations"] < a["iterations"])
    )
    return {key: np.where(pick_b, b[key], a[key]) for key in a}


def evaluate_selector(
    robot: str,
    model: Any = None,
    episodes: int = 500,
    seed: int = DEFAULT_EVAL_SEED,
    env_kwargs: dict[str, Any] | None = None,
    baselines: tuple[str, ...] = BASELINES,
    beam: int = DEFAULT_BEAM,
    distilled: list[Any] | None = None,
    progress: bool = False,
) -> list[SelectorRow]:
    """The agent (if given), its distilled gates (if given), the oracle, the search ceiling and
    the baselines on ``episodes`` held-out tasks.

    Args:
        robot: Robot name.
        model: An SB3 model (or anything with ``predict``), a list of them (the seeds of a
            sweep: one pooled ``agent`` row with intervals), or None for the baselines only.
        episodes: Number of tasks.
        seed: Task ``i`` is drawn as ``env.reset(seed=seed + i)``.
        env_kwargs: Options of :class:`MethodSelectEnv` (the model's training config).
        baselines: Which baselines to run (``oracle`` needs transpose and mLM).
        beam: Beam width of the ``search`` row (:func:`jacobian_ik.train.search.beam_search`
            over transpose and mLM); 0 leaves the row out.
        distilled: :class:`jacobian_ik.train.distill.DistilledGate` of the models (one per
            model, or None): a ``distilled`` row, pooled like the agent's, whose
            ``network_flops_per_step`` is the tree's decision cost (the largest of them).
        progress: A progress bar on stderr (one step per rollout; silent off a terminal).
    """
    if int(episodes) < 1:
        raise InvalidInputError(f"`episodes` must be >= 1, got {episodes!r}")
    kwargs = dict(env_kwargs or {})
    kwargs["robot"] = robot
    env = MethodSelectEnv(**kwargs)
    limit = SELECT_DEFAULTS[robot].max_episode_steps
    tasks = held_out_tasks(env, int(episodes), int(seed))
    gate_env = MethodSelectEnv(**dict(kwargs, methods=DEFAULT_METHODS))
    models = [] if model is None else list(model) if isinstance(model, list | tuple) else [model]
    total = len(baselines) + len(models) + len(distilled or []) + (beam > 0)
    with progress_bar(total, "evaluate-selector", unit="rollout", enabled=progress) as bar:
        outs: dict[str, dict[str, np.ndarray]] = {}
        for name in baselines:
            outs[name] = _baseline(name, kwargs, gate_env, tasks, limit)
            bar.update()
        rows = []
        if models:
            agent = []
            for m in models:
                agent.append(rollout(env, m, tasks, limit, "all"))
                bar.update()
            flops = network_flops(models[0]) if hasattr(models[0], "policy") else 0
            rows.append(_agent_row(agent, flops, outs))
        if distilled:
            gates = []
            for gate in distilled:
                gates.append(rollout(env, gate, tasks, limit, "all"))
                bar.update()
            rows.append(_agent_row(gates, max(g.ops for g in distilled), outs, "distilled"))
        if "transpose" in outs and "mlm" in outs:
            rows.append(_row("oracle", _oracle(outs["transpose"], outs["mlm"])))
        if beam > 0:
            rows.append(_row("search", beam_search(gate_env, tasks, limit, beam)))
            bar.update()
    rows += [_row(name, out) for name, out in outs.items()]
    return rows


def _baseline(
    name: str, kwargs: dict[str, Any], gate_env: Any, tasks: Any, limit: int
) -> dict[str, np.ndarray]:
    """One baseline's rollout (pinv on its own one-method env, the gates on ``gate_env``)."""
    if name == "pinv":
        pinv_env = MethodSelectEnv(**dict(kwargs, methods=("pinv",)))
        return rollout(pinv_env, GatePolicy.for_env(pinv_env, "pinv"), tasks, limit)
    policy = GatePolicy.for_env(gate_env, name)
    evaluates = {"greedy": "all", "safeguard": "safeguard"}.get(name, "chosen")
    return rollout(gate_env, policy, tasks, limit, evaluates)
