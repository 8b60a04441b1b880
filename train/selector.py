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

import json
from dataclasses import dataclass, replace
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..envs import SELECT_DEFAULTS, GatePolicy, MethodSelectEnv
from ..envs.common.defaults import DEFAULT_METHODS
from ..models import InvalidInputError
from .progress import progress_bar
from .search import DEFAULT_BEAM, beam_search

__all__ = [
    "BASELINES",
    "COMPARED",
    "DEFAULT_EVAL_SEED",
    "REBUILT_ENTRIES",
    "SelectorRow",
    "evaluate_selector",
    "held_out_tasks",
    "is_reach_config",
    "load_model",
    "make_select_env",
    "pickled_entries",
    "read_config",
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


#: The pickled (``:serialized:``) entries of an SB3 ``model.zip`` that :func:`load_model` does
#: not unpickle: it rebuilds each from the model's own ``config.json`` and env (the spaces, the
#: policy and buffer classes, the schedules, the training-state leftovers). A file with any other
#: pickled entry is refused.
REBUILT_ENTRIES = (
    "policy_class",
    "observation_space",
    "action_space",
    "_last_obs",
    "_last_original_obs",
    "_last_episode_starts",
    "ep_info_buffer",
    "ep_success_buffer",
    "rollout_buffer_class",
    "replay_buffer_class",
    "lr_schedule",
    "clip_range",
    "clip_range_vf",
    "exploration_schedule",
    "train_freq",
    "target_entropy",
)

#: Largest ``data`` member of a ``model.zip`` read (SB3's JSON of the class parameters; the
#: shipped ones are about 20 kB).
MAX_DATA_BYTES = 16 << 20


def read_config(path: Path) -> dict[str, Any]:
    """The ``config.json`` beside a saved model, a JSON object; InvalidInputError if it is
    missing, malformed or not an object."""
    config_path = path.with_name("config.json")
    if not config_path.is_file():
        raise InvalidInputError(
            f"--model {path}: no config.json beside it (written by `jacobian-ik train` or "
            "`train-reach`): it names the robot and env the model's spaces are rebuilt from"
        )
    try:
        config = json.loads(config_path.read_text())
    except (ValueError, RecursionError, OSError) as exc:  # JSONDecodeError, UnicodeDecodeError
        raise InvalidInputError(f"{config_path}: not a JSON config ({exc})") from None
    if not isinstance(config, dict):
        raise InvalidInputError(f"{config_path}: must hold a JSON object, not {type(config)}")
    return config


def is_reach_config(config: dict[str, Any]) -> bool:
    """Whether a ``config.json`` is a ``train-reach`` run's (it names a control mode)."""
    return "control" in config


def _selector_env(config: dict[str, Any], config_path: Path) -> MethodSelectEnv:
    """The selector env a ``train`` config describes; InvalidInputError naming the field."""
    from .training import ALGOS

    robot, algo = config.get("robot"), config.get("algo", "ppo")
    if robot not in SELECT_DEFAULTS:
        known = ", ".join(SELECT_DEFAULTS)
        raise InvalidInputError(f"{config_path}: `robot` must be one of {known}, got {robot!r}")
    if algo not in ALGOS:
        raise InvalidInputError(f"{config_path}: `algo` must be one of {', '.join(ALGOS)}")
    kwargs = config.get("env_kwargs", {})
    if not isinstance(kwargs, dict):
        raise InvalidInputError(f"{config_path}: `env_kwargs` must be an object, got {kwargs!r}")
    return make_select_env(str(robot), kwargs, f"{config_path}: `env_kwargs`")


def make_select_env(robot: str, kwargs: dict[str, Any], where: str) -> MethodSelectEnv:
    """``MethodSelectEnv(robot, **kwargs)``; an unknown or bad option is an InvalidInputError
    that starts with ``where`` and names the known options."""
    import inspect

    known = [k for k in inspect.signature(MethodSelectEnv.__init__).parameters if k != "self"]
    unknown = sorted(set(kwargs) - set(known) | ({"robot"} & set(kwargs)))
    if unknown:
        raise InvalidInputError(f"{where}: unknown option(s) {unknown}; known: {known[1:]}")
    try:
        return MethodSelectEnv(**dict(kwargs, robot=robot))
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidInputError(f"{where}: {exc}") from None


def _zip_data(path: Path) -> dict[str, Any]:
    """The JSON ``data`` member of an SB3 zip, parsed without unpickling anything."""
    import zipfile

    try:
        with zipfile.ZipFile(path) as archive:
            info = archive.getinfo("data")
            if info.file_size > MAX_DATA_BYTES:
                raise InvalidInputError(f"--model {path}: its data member is too large")
            data = json.loads(archive.read(info).decode())
    except (zipfile.BadZipFile, KeyError, ValueError, RecursionError, OSError) as exc:
        raise InvalidInputError(f"--model {path}: not an SB3 model.zip ({exc})") from None
    if not isinstance(data, dict):
        raise InvalidInputError(f"--model {path}: not an SB3 model.zip (data is not an object)")
    return data


def pickled_entries(path: str | Path) -> list[str]:
    """The entries of an SB3 ``model.zip`` that SB3 would unpickle on load (``:serialized:``)."""
    data = _zip_data(Path(path))
    return [k for k, v in data.items() if isinstance(v, dict) and ":serialized:" in v]


def _check_spaces(path: Path, data: dict[str, Any], obs_space: Any, action_space: Any) -> None:
    """The saved spaces' readable shapes (beside their pickles) match the rebuilt ones."""
    for name, space in (("observation_space", obs_space), ("action_space", action_space)):
        saved = data.get(name)
        if not isinstance(saved, dict):
            raise InvalidInputError(f"--model {path}: no {name} in its data")
        shape, n = saved.get("_shape"), saved.get("n")
        if isinstance(shape, list) and space.shape is not None and shape != list(space.shape):
            raise InvalidInputError(
                f"--model {path}: its {name} has shape {tuple(shape)}, the env of its "
                f"config.json has {tuple(space.shape)} (a model of another env?)"
            )
        if n is not None and str(n) != str(getattr(space, "n", n)):
            raise InvalidInputError(
                f"--model {path}: its {name} has {n} actions, the env of its config.json has "
                f"{getattr(space, 'n', '?')}"
            )


def _rebuilt(cls: Any, data: dict[str, Any], env: Any, config: dict[str, Any]) -> dict[str, Any]:
    """What SB3 would unpickle from ``data``, rebuilt from the model's own env and config
    (SB3's ``custom_objects``); entries that ``_setup_model`` recomputes are None."""
    import collections
    import inspect

    from gymnasium import spaces

    params = inspect.signature(cls.__init__).parameters
    given = config.get("algo_kwargs") or {}

    def setting(name: str) -> Any:
        return given.get(name, params[name].default) if name in params else None

    window = data.get("_stats_window_size", 100)
    window = window if isinstance(window, int) and 0 < window <= 10**6 else 100
    dict_obs = isinstance(env.observation_space, spaces.Dict)
    replay = None
    if dict_obs and config.get("her"):
        from stable_baselines3 import HerReplayBuffer

        replay = HerReplayBuffer
    return {
        "policy_class": cls.policy_aliases["MultiInputPolicy" if dict_obs else "MlpPolicy"],
        "observation_space": env.observation_space,
        "action_space": env.action_space,
        "_last_obs": None,
        "_last_original_obs": None,
        "_last_episode_starts": None,
        "ep_info_buffer": collections.deque(maxlen=window),
        "ep_success_buffer": collections.deque(maxlen=window),
        "rollout_buffer_class": None,  # SB3 picks its own by the space
        "replay_buffer_class": replay,
        "lr_schedule": None,  # recomputed from learning_rate
        "exploration_schedule": None,  # DQN: recomputed
        "clip_range": setting("clip_range"),
        "clip_range_vf": setting("clip_range_vf"),
        "train_freq": setting("train_freq"),
        "target_entropy": _target_entropy(setting("target_entropy"), env.action_space),
    }


def _target_entropy(value: Any, action_space: Any) -> Any:
    """SAC's and TQC's target entropy as their ``_setup_model`` sets it (``"auto"``: minus the
    action dimension, a float32 in TQC's file)."""
    if value != "auto":
        return value
    return -np.prod(action_space.shape).astype(np.float32)


def load_model(
    path: str | Path, env: Any = None, kind: str = "selector", spaces_env: Any = None
) -> tuple[Any, dict[str, Any]]:
    """An SB3 model and its training config (``config.json`` beside it), loaded without
    unpickling the file's pickled entries.

    An SB3 ``model.zip`` stores some entries as pickles (the spaces, the policy class, the
    schedules), which run code when loaded. This function unpickles none of them: each of
    :data:`REBUILT_ENTRIES` is rebuilt from the model's ``config.json`` and env (SB3's
    ``custom_objects``), and a file with another pickled entry is refused. The weights are
    read by ``torch.load(weights_only=True)``. The rest of the zip and ``config.json`` must
    still come from a trusted source (docs/security.md).

    Args:
        path: The ``model.zip``.
        env: Passed to SB3's ``load`` (needed for a model trained with HER's replay buffer).
        kind: ``"selector"`` (a ``jacobian-ik train`` model; a reach agent is refused) or
            ``"reach"`` (a ``train-reach`` agent: ``spaces_env`` gives its spaces).
        spaces_env: The env whose spaces the model acts in (``kind="reach"``); for a selector
            the env of its ``config.json``.

    Raises:
        InvalidInputError: a missing or malformed file or config, a model of another kind,
            spaces that do not match its config's env, an unknown pickled entry.
    """
    from .training import algo_class

    path = Path(path)
    if not path.is_file():
        raise InvalidInputError(f"`model` must be a saved SB3 model (.zip), not found: {path}")
    config = read_config(path)
    config_path = path.with_name("config.json")
    if kind == "selector":
        if is_reach_config(config):
            raise InvalidInputError(
                f"--model {path}: a train-reach agent (its config.json names a control mode), "
                "not a selector; evaluate-selector and distill take a model of `jacobian-ik "
                "train`; evaluate a reach agent with `jacobian-ik evaluate --model`"
            )
        spaces_env = _selector_env(config, config_path)
    elif spaces_env is None:
        raise InvalidInputError(f"load_model(kind={kind!r}) needs spaces_env")
    algo = config.get("algo", "ppo")
    try:
        cls = algo_class(algo)
    except InvalidInputError:
        raise InvalidInputError(f"unknown algo {algo!r} in {config_path}") from None
    data = _zip_data(path)
    pickled = pickled_entries(path)
    unknown = sorted(set(pickled) - set(REBUILT_ENTRIES))
    if unknown:
        raise InvalidInputError(
            f"--model {path}: pickled entries {unknown} are not loaded (a pickle can run code; "
            f"only SB3's own {', '.join(REBUILT_ENTRIES)} are known, and rebuilt)"
        )
    _check_spaces(path, data, spaces_env.observation_space, spaces_env.action_space)
    rebuilt = _rebuilt(cls, data, spaces_env, config)
    rebuilt = {key: value for key, value in rebuilt.items() if key in pickled}
    try:
        model = cls.load(str(path), env=env, device="cpu", custom_objects=rebuilt)
    except (ValueError, RuntimeError, KeyError, TypeError, AssertionError) as exc:
        raise InvalidInputError(
            f"--model {path} cannot be loaded as a {algo} model: {exc}"
        ) from exc
    return model, config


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
