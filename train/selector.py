"""A trained selector against every baseline on held-out tasks (``jacobian-ik evaluate-selector``).

All policies solve the same tasks (:func:`jacobian_ik.train.rollout.held_out_tasks`), in lockstep
(:func:`jacobian_ik.train.rollout.rollout`), so the numbers compare like with like.

Counting:

* ``iterations``: steps until ``|e| <= tolerance``; a task not solved within the episode
  budget counts the whole budget (so ``mean_iterations`` penalises failures; the mean over the
  solved tasks only is reported as ``mean_iterations_solved``).
* ``flops`` / ``flops_total``: arithmetic operations per task (mean) / over all tasks
  (:func:`jacobian_ik.solvers.complexity.iteration_ops`)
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

from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..envs import SELECT_DEFAULTS, GatePolicy, MethodSelectEnv
from ..envs.common.defaults import DEFAULT_METHODS
from ..models import InvalidInputError
from .progress import progress_bar
from .rollout import bootstrap_interval, held_out_tasks, rollout
from .runs import AGENTS_DIR
from .search import DEFAULT_BEAM, beam_search
from .splits import SELECTOR_TEST

__all__ = [
    "BASELINES",
    "COMPARED",
    "DEFAULT_EVAL_SEED",
    "SelectorRow",
    "evaluate_selector",
    "shipped_model",
]

#: The baselines, in table order (pinv runs in an env whose only action is pinv).
BASELINES = ("transpose", "mlm", "paper_gate", "safeguard", "greedy", "pinv")

#: The single rules the agent is compared with (its paired counts; the summary line).
COMPARED = ("transpose", "mlm", "paper_gate", "safeguard")

#: Default first seed of the held-out tasks (:data:`jacobian_ik.train.splits.SELECTOR_TEST`).
DEFAULT_EVAL_SEED = SELECTOR_TEST.start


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
    """Path of the trained selector shipped for ``robot`` (``train/agents/<robot>/model.zip``)."""
    root = resources.files("jacobian_ik.train")
    path = Path(str(root.joinpath(AGENTS_DIR).joinpath(robot).joinpath("model.zip")))
    if not path.is_file():
        raise InvalidInputError(f"no shipped selector model for {robot!r} (looked at {path})")
    return path


def _pooled(outs: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Several rollouts' per-task arrays, concatenated."""
    return {key: np.concatenate([out[key] for out in outs]) for key in outs[0]}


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
        extra["success_diff_ci"] = bootstrap_interval(diff)
    if len(outs) > 1:
        from scipy import stats

        success = np.array([o["success"] for o in outs], dtype=float)
        iterations = np.array([o["iterations"] for o in outs], dtype=float)
        extra["success_ci"] = bootstrap_interval(success)
        extra["mean_iterations_ci"] = bootstrap_interval(iterations)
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
    for i, gate in enumerate(distilled or []):
        gate.check_env(env, f"distilled gate {i}")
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
