"""The shared machinery of evaluating a selector: held-out tasks, the batched rollout, loading a
saved model without unpickling, and bootstrap intervals.

``evaluate-selector`` (:mod:`jacobian_ik.train.selector`), the validation during training
(:mod:`jacobian_ik.train.checkpoints`), the sweep's common validation
(:mod:`jacobian_ik.train.sweep`) and distillation (:mod:`jacobian_ik.train.distill`) all use these:

* :func:`held_out_tasks`: task ``i`` is what ``env.reset(seed=seed + i)`` of the selector env
  draws (start and goal), so every policy solves the same tasks;
* :func:`rollout`: every task in lockstep through :class:`jacobian_ik.envs.SelectCore` (the
  arithmetic of the env itself), the policy's ``predict`` called on the whole batch;
* :func:`load_model`: an SB3 model and its ``config.json``, with none of the zip's pickles run;
* :func:`bootstrap_interval`: a 95 % percentile bootstrap over seeds and tasks.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..envs import SELECT_DEFAULTS, MethodSelectEnv
from ..models import InvalidInputError, RobotSpec
from .algos import ALGOS, algo_class

__all__ = [
    "MAX_DATA_BYTES",
    "REBUILT_ENTRIES",
    "RESAMPLES",
    "bootstrap_interval",
    "held_out_tasks",
    "is_reach_config",
    "load_model",
    "make_select_env",
    "pickled_entries",
    "read_config",
    "rollout",
    "saved_spaces",
]

#: Bootstrap resamples of the intervals over seeds and tasks.
RESAMPLES = 2000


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
    robot, algo = config.get("robot"), config.get("algo", "ppo")
    if config.get("pool") is not None and robot is None:  # a pool's: its first arm's spaces
        from .pools import POOLS

        pool = POOLS.get(config["pool"]) if isinstance(config["pool"], str) else None
        if pool is None:
            known = ", ".join(POOLS)
            raise InvalidInputError(f"{config_path}: `pool` must be one of {known}")
        kwargs = config.get("env_kwargs", {})
        if not isinstance(kwargs, dict):
            raise InvalidInputError(f"{config_path}: `env_kwargs` must be an object")
        options, _ = pool.train[0].env_kwargs(kwargs)
        target = options.pop("robot")
        return make_select_env(target, options, f"{config_path}: `env_kwargs`")
    if robot not in SELECT_DEFAULTS:
        known = ", ".join(SELECT_DEFAULTS)
        raise InvalidInputError(f"{config_path}: `robot` must be one of {known}, got {robot!r}")
    if algo not in ALGOS:
        raise InvalidInputError(f"{config_path}: `algo` must be one of {', '.join(ALGOS)}")
    kwargs = config.get("env_kwargs", {})
    if not isinstance(kwargs, dict):
        raise InvalidInputError(f"{config_path}: `env_kwargs` must be an object, got {kwargs!r}")
    return make_select_env(str(robot), kwargs, f"{config_path}: `env_kwargs`")


def make_select_env(robot: str | RobotSpec, kwargs: dict[str, Any], where: str) -> MethodSelectEnv:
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


def saved_spaces(path: str | Path) -> tuple[tuple[int, ...] | None, int | None]:
    """The observation shape and the number of actions an SB3 ``model.zip`` records (the
    readable copies beside its pickled spaces; None where it records none), read without
    unpickling anything."""
    data = _zip_data(Path(path))
    obs, act = data.get("observation_space"), data.get("action_space")
    shape = obs.get("_shape") if isinstance(obs, dict) else None
    n = str(act.get("n")) if isinstance(act, dict) else ""
    if not (isinstance(shape, list) and all(isinstance(v, int) for v in shape)):
        shape = None
    return (None if shape is None else tuple(shape)), (int(n) if n.isdigit() else None)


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
            the env of its ``config.json`` unless given (an arm other than its config's robot:
            ``evaluate-selector --mjcf``).

    Raises:
        InvalidInputError: a missing or malformed file or config, a model of another kind,
            spaces that do not match its config's env, an unknown pickled entry.
    """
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
        if spaces_env is None:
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


def bootstrap_interval(matrix: np.ndarray) -> tuple[float, float] | None:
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
