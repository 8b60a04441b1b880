"""A trained selector against every baseline on held-out tasks (``jacobian-ik evaluate-selector``).

All policies solve the same tasks (:func:`jacobian_ik.train.rollout.held_out_tasks`), in lockstep
(:func:`jacobian_ik.train.rollout.rollout`), so the numbers compare like with like.

Any arm: a registered robot by name, or an arm of an MJCF file (its path, with ``site``, ``task``
and ``backend`` as :func:`jacobian_ik.envs.select.env.make_select` takes them; the defaults scaled
by its reach). The baselines run on every arm; an agent only where its observation fits the arm's
env (a per-robot agent fits its own robot; the universal gate, :data:`UNIVERSAL`, trained across
arms on the robot-agnostic observation, fits any). Agents ``beside`` the table's own
(:class:`AgentRows`: the universal gate beside a robot's agent) solve the same tasks in the arm's
env with their own options, and their rows are paired with the baselines as the agent's are.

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
like the others (one model: over the tasks alone). ``paired`` holds the same for the transpose
and the oracle (:data:`PAIRED`), of success and of iterations (agent minus reference: a negative
``iterations_diff`` is fewer iterations). A difference whose interval contains 0 is no
difference.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..envs import GatePolicy, MethodSelectEnv
from ..envs.common.defaults import DEFAULT_METHODS
from ..models import InvalidInputError, RobotSpec
from .pools import arm_env_kwargs
from .progress import progress_bar
from .rollout import bootstrap_interval, held_out_tasks, rollout
from .runs import AGENTS_DIR
from .search import DEFAULT_BEAM, beam_search
from .splits import SELECTOR_TEST

__all__ = [
    "BASELINES",
    "COMPARED",
    "DEFAULT_EVAL_SEED",
    "PAIRED",
    "UNIVERSAL",
    "AgentRows",
    "SelectorRow",
    "arm_description",
    "arm_env_kwargs",
    "evaluate_selector",
    "portable_path",
    "shipped_model",
    "universal_model",
]

#: The baselines, in table order (pinv runs in an env whose only action is pinv).
BASELINES = ("transpose", "mlm", "paper_gate", "safeguard", "greedy", "pinv")

#: The single rules the agent is compared with (its paired counts; the summary line).
COMPARED = ("transpose", "mlm", "paper_gate", "safeguard")

#: Default first seed of the held-out tasks (:data:`jacobian_ik.train.splits.SELECTOR_TEST`).
DEFAULT_EVAL_SEED = SELECTOR_TEST.start

#: The folder of the shipped universal gate (``train/agents/universal/``: one agent for any arm,
#: trained across arms on the robot-agnostic observation).
UNIVERSAL = "universal"

#: The checkout (or installed package) root: the folder that holds ``models/``, ``train/``, ...
_ROOT = Path(__file__).resolve().parents[1]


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
    paired: dict[str, dict[str, Any]] | None = None


#: The references an agent row is paired with task by task (``SelectorRow.paired``).
PAIRED = ("transpose", "oracle")


def _paired(outs: list[dict[str, np.ndarray]], ref: dict[str, np.ndarray]) -> dict[str, Any]:
    """The mean paired differences (agent minus ``ref``, task by task) of success and of
    iterations, with their 95 % intervals (:func:`bootstrap_interval`)."""
    success = np.array([o["success"].astype(float) - ref["success"] for o in outs])
    its = np.array([o["iterations"].astype(float) - ref["iterations"] for o in outs])
    return {
        "success_diff": float(success.mean()),
        "success_diff_ci": bootstrap_interval(success),
        "iterations_diff": float(its.mean()),
        "iterations_diff_ci": bootstrap_interval(its),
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
    """Path of the trained selector shipped for ``robot`` (``train/agents/<robot>/model.zip``)."""
    path = _agents_dir() / robot / "model.zip"
    if not path.is_file():
        raise InvalidInputError(f"no shipped selector model for {robot!r} (looked at {path})")
    return path


def _agents_dir() -> Path:
    return Path(str(resources.files("jacobian_ik.train").joinpath(AGENTS_DIR)))


def universal_model() -> Path | None:
    """Path of the shipped universal gate (``train/agents/universal/model.zip``), or None while
    none is shipped."""
    path = _agents_dir() / UNIVERSAL / "model.zip"
    return path if path.is_file() else None


def portable_path(path: str | os.PathLike[str]) -> str:
    """``path`` relative to the checkout (the folder that holds ``models/``, ``train/``; in an
    installed package the package's folder) where it lies inside it, ``/``-separated; else
    absolute. What a written record names a file by, so it reads the same on any machine."""
    resolved = Path(path).resolve()
    try:
        return resolved.relative_to(_ROOT).as_posix()
    except ValueError:
        return str(resolved)


def arm_description(robot: str | os.PathLike[str], env: MethodSelectEnv) -> dict[str, Any]:
    """What a record says about the arm of ``env``: its name, backend, and for an arm of a
    file the file (:func:`portable_path`), site and task."""
    spec = getattr(env.robot, "spec", None)
    out: dict[str, Any] = {"robot": env.robot_name, "backend": env.backend}
    if isinstance(spec, RobotSpec) and not spec.package:  # an arm of a file
        out["mjcf"] = portable_path(robot)
        out["site"] = spec.site
    out["task"] = getattr(spec, "task_name", None) or None
    return out


@dataclass(frozen=True)
class AgentRows:
    """A trained selector evaluated beside the rest of the table (``evaluate_selector``'s
    ``beside``): its rows are ``name`` and, given distilled gates, ``<name>_distilled``.

    Attributes:
        name: The row's name (``"universal"``: the shipped universal gate).
        models: The models (anything with ``predict``; several: the seeds of a sweep, pooled).
        env_kwargs: Its env options (its training config's); the arm is the table's.
        distilled: One distilled gate per model, or None.
    """

    name: str
    models: Sequence[Any]
    env_kwargs: Mapping[str, Any] = field(default_factory=dict)
    distilled: Sequence[Any] | None = None

    @property
    def distilled_name(self) -> str:
        """The distilled row's name (the table's own agent's is ``distilled``)."""
        return "distilled" if self.name == "agent" else f"{self.name}_distilled"


def _pooled(outs: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Several rollouts' per-task arrays, concatenated."""
    return {key: np.concatenate([out[key] for out in outs]) for key in outs[0]}


def _agent_row(
    outs: list[dict[str, np.ndarray]],
    flops: int,
    baselines: dict[str, dict[str, np.ndarray]],
    name: str = "agent",
    references: dict[str, dict[str, np.ndarray]] | None = None,
) -> SelectorRow:
    """The agent (or distilled) row: pooled over seeds; intervals and paired counts with
    several seeds; paired differences with each of ``references`` (the transpose, the
    oracle)."""
    row = _row(name, _pooled(outs), flops)
    extra: dict[str, Any] = {"seeds": len(outs)}
    if references:
        extra["paired"] = {ref: _paired(outs, out) for ref, out in references.items()}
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
    robot: str | os.PathLike[str],
    model: Any = None,
    episodes: int = 500,
    seed: int = DEFAULT_EVAL_SEED,
    env_kwargs: dict[str, Any] | None = None,
    baselines: tuple[str, ...] = BASELINES,
    beam: int = DEFAULT_BEAM,
    distilled: list[Any] | None = None,
    progress: bool = False,
    *,
    site: str | None = None,
    task: str | None = None,
    backend: str | None = None,
    beside: Sequence[AgentRows] = (),
) -> list[SelectorRow]:
    """The agent (if given), its distilled gates (if given), the agents ``beside`` it, the
    oracle, the search ceiling and the baselines on ``episodes`` held-out tasks of any arm.

    Args:
        robot: A registered robot name, or the path of an MJCF file (an arm of a file, with
            ``site``, ``task`` and ``backend``: :func:`arm_env_kwargs`).
        model: An SB3 model (or anything with ``predict``), a list of them (the seeds of a
            sweep: one pooled ``agent`` row with intervals), or None for the baselines only.
            Its observation must fit the arm's env (checked where it has an
            ``observation_space``).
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
        site: An arm of a file: its end-effector site (default: its only one).
        task: An arm of a file: ``"position"`` (default) or ``"pose"``.
        backend: An arm of a file: ``"chain"`` (default) or ``"mujoco"``.
        beside: Other agents (:class:`AgentRows`, e.g. the universal gate beside a robot's
            own) on the same tasks, each in the arm's env with its own options; their rows
            follow the agent's, paired with the baselines like it.
    """
    if int(episodes) < 1:
        raise InvalidInputError(f"`episodes` must be >= 1, got {episodes!r}")
    kwargs, limit = arm_env_kwargs(robot, env_kwargs, site, task, backend)
    env = MethodSelectEnv(**kwargs)
    tasks = held_out_tasks(env, int(episodes), int(seed))
    models = [] if model is None else list(model) if isinstance(model, list | tuple) else [model]
    agents = [AgentRows("agent", models, {}, distilled)] if models or distilled else []
    runs = [(group, _agent_env(group, kwargs, env)) for group in [*agents, *beside]]
    gate_env = MethodSelectEnv(**dict(kwargs, methods=DEFAULT_METHODS))
    total = len(baselines) + (beam > 0)
    total += sum(len(g.models) + len(g.distilled or []) for g, _ in runs)
    with progress_bar(total, "evaluate-selector", unit="rollout", enabled=progress) as bar:
        outs: dict[str, dict[str, np.ndarray]] = {}
        for name in baselines:
            outs[name] = _baseline(name, kwargs, gate_env, tasks, limit)
            bar.update()
        rows = []
        references = {k: outs[k] for k in PAIRED if k in outs}
        if "transpose" in outs and "mlm" in outs:
            references["oracle"] = _oracle(outs["transpose"], outs["mlm"])
        for group, group_env in runs:
            rows += _group_rows(group, group_env, tasks, limit, outs, bar, references)
        if "oracle" in references:
            rows.append(_row("oracle", references["oracle"]))
        if beam > 0:
            rows.append(_row("search", beam_search(gate_env, tasks, limit, beam)))
            bar.update()
    rows += [_row(name, out) for name, out in outs.items()]
    return rows


def _agent_env(group: AgentRows, kwargs: dict[str, Any], env: MethodSelectEnv) -> MethodSelectEnv:
    """The env a group's models act in (the table's arm with the group's options: the table's
    own env for the agent), each model and gate checked to fit it."""
    own = group.name == "agent" or not group.env_kwargs
    group_env = env if own else MethodSelectEnv(**dict(kwargs, **group.env_kwargs))
    what = "model" if group.name == "agent" else f"{group.name} model"
    want = tuple(group_env.observation_space.shape or ())
    for i, m in enumerate(group.models):
        shape = getattr(getattr(m, "observation_space", None), "shape", None)
        if shape is not None and tuple(shape) != want:
            raise InvalidInputError(
                f"`{what}` {i} observes {int(np.prod(shape))} entries, the selector env of "
                f"{group_env.robot_name} has {int(np.prod(want))}: a model of another arm (or "
                "observation)"
            )
    for i, gate in enumerate(group.distilled or []):
        gate.check_env(group_env, f"distilled gate {i}" if own else f"{what} distilled gate {i}")
    return group_env


def _group_rows(
    group: AgentRows,
    env: MethodSelectEnv,
    tasks: tuple[np.ndarray, np.ndarray],
    limit: int,
    outs: dict[str, dict[str, np.ndarray]],
    bar: Any,
    references: dict[str, dict[str, np.ndarray]],
) -> list[SelectorRow]:
    """The rows of one group: its models pooled, its distilled gates pooled."""
    rows = []
    if group.models:
        agent = []
        for m in group.models:
            agent.append(rollout(env, m, tasks, limit, "all"))
            bar.update()
        first = group.models[0]
        flops = network_flops(first) if hasattr(first, "policy") else 0
        rows.append(_agent_row(agent, flops, outs, group.name, references))
    if group.distilled:
        gates = []
        for gate in group.distilled:
            gates.append(rollout(env, gate, tasks, limit, "all"))
            bar.update()
        ops = max(g.ops for g in group.distilled)
        rows.append(_agent_row(gates, ops, outs, group.distilled_name, references))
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
