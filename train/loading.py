"""Loading trained selectors: the models of a path or a sweep's folder, of a pool, on an arm, and
the distilled gates beside them (what ``evaluate-selector``, ``distill`` and the benchmarks load).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from ..envs import MethodSelectEnv
from ..models import InvalidInputError, JacobianIKError
from .pools import arm_env_kwargs
from .rollout import load_model, make_select_env, read_config, saved_spaces
from .selector import shipped_model

__all__ = [
    "Loaded",
    "agreed",
    "any_pool_model",
    "arm_models",
    "distilled_gates",
    "load_selector",
    "model_error",
    "model_paths",
    "pool_models",
]

#: ``(models, config of the first, their paths)`` of a trained selector.
Loaded = tuple[list[Any], dict[str, Any], list[Path]]


def model_paths(given: list[str] | None, robot: str) -> list[Path]:
    """The model files of ``--model``: files as given, a directory as its ``*/model.zip``
    (sorted), none given as the shipped model."""
    if not given:
        return [shipped_model(robot)]
    paths: list[Path] = []
    for item in given:
        path = Path(item)
        paths += sorted(path.glob("*/model.zip")) if path.is_dir() else [path]
    return list(dict.fromkeys(paths))


def agreed(
    loaded: list[tuple[Any, dict[str, Any]]],
    paths: list[Path],
    what: str = "--model",
    differ: str = "env options",
    keys: tuple[str, ...] = ("env_kwargs",),
) -> Loaded:
    """``(models, the first one's config, paths)`` of loaded ``(model, config)`` pairs whose
    configs agree on ``keys`` (their env options; a pool's models: and the pool); else an
    InvalidInputError naming ``what`` ("the models were trained on different ``differ``")."""
    kinds = [tuple(config.get(key, {}) for key in keys) for _, config in loaded]
    if any(kind != kinds[0] for kind in kinds):
        raise InvalidInputError(f"{what}: the models were trained on different {differ}")
    return [model for model, _ in loaded], loaded[0][1], paths


def _loaded(path: Path, spaces_env: Any = None) -> tuple[Any, dict[str, Any]]:
    """:func:`~jacobian_ik.train.rollout.load_model`; any error but the package's own as an
    InvalidInputError naming ``--model`` (:func:`model_error`)."""
    try:
        return load_model(path, spaces_env=spaces_env)
    except JacobianIKError:
        raise
    except Exception as exc:
        raise model_error(path, exc) from exc


def load_selector(path: Path, robot: str) -> tuple[Any, dict[str, Any]]:
    """A selector model of ``robot`` and its config (another robot's is refused)."""
    model, config = _loaded(path)
    if config.get("pool") is not None:
        raise InvalidInputError(
            f"the model at {path} was trained across pool {config['pool']!r}, not for "
            f"{robot!r} alone: it fits any arm (evaluate-selector --robot {robot} --model "
            "takes it; distill distils it across its pool, without --robot)"
        )
    if config.get("robot", robot) != robot:
        raise InvalidInputError(
            f"the model at {path} was trained for {config['robot']!r}, not {robot!r}"
        )
    return model, config


def distilled_gates(paths: list[Path]) -> list[Any] | None:
    """The distilled gates beside the models (``distilled.json``), or None unless every model
    has one."""
    from .distill import FILE_NAME, load_distilled

    files = [path.with_name(FILE_NAME) for path in paths]
    if not all(f.is_file() for f in files):
        return None
    return [load_distilled(f) for f in files]


def any_pool_model(given: list[str] | None) -> bool:
    """Whether a model of ``--model`` was trained across a pool (its ``config.json``)."""
    paths = model_paths(given, "") if given else []
    return any(read_config(path).get("pool") is not None for path in paths if path.is_file())


def pool_models(given: list[str] | None, pool: str | None) -> Loaded:
    """The models of ``--model`` trained across a pool (default: the shipped gate of ``pool``,
    ``train/agents/<pool>/``), the first one's config, their paths; all of one pool (``pool``
    where given) and one env config."""
    paths = model_paths(given, str(pool)) if given or pool else []
    loaded = []
    for path in paths:
        model, config = _loaded(path)
        trained = config.get("pool")
        if trained is None or (pool is not None and trained != pool):
            what = f"pool {trained!r}" if trained else f"robot {config.get('robot')!r}"
            want = f"pool {pool!r}" if pool else "a pool"
            raise InvalidInputError(f"the model at {path} was trained on {what}, not {want}")
        loaded.append((model, config))
    return agreed(loaded, paths, "--model", "pools or options", ("pool", "env_kwargs"))


def model_error(path: Path, exc: Exception) -> InvalidInputError:
    return InvalidInputError(f"--model {path} cannot be loaded as an SB3 model: {exc}")


def _check_fits(path: Path, config: dict[str, Any], env: MethodSelectEnv, what: str) -> None:
    """The model's recorded spaces are those of ``env`` (the arm's selector env), else an
    InvalidInputError naming ``what`` and both sizes."""
    shape, n = saved_spaces(path)
    want, k = tuple(env.observation_space.shape or ()), len(env.methods)
    trained = f" (trained on {config['robot']!r})" if "robot" in config else ""
    where = f"the selector env of {env.robot_name} has {math.prod(want)} entries and {k} actions"
    if shape is not None and shape != want:
        raise InvalidInputError(
            f"{what} {path}{trained} observes {math.prod(shape)} entries, {where}: it does "
            "not fit this arm (a per-robot agent fits its own robot only; an agent of the "
            "robot-agnostic observation fits any arm)"
        )
    if n is not None and n != k:
        raise InvalidInputError(f"{what} {path}{trained} has {n} actions, {where}")


def arm_models(
    paths: list[Path], robot: str | Path, arm: dict[str, Any], what: str = "--model"
) -> Loaded:
    """The models at ``paths`` loaded in the selector env of the arm (``robot`` a name or an
    MJCF path, ``arm`` its ``site``/``task``/``backend``), each checked to fit it; not tied to
    the robot of its config (the universal gate, or a model on an arm of a file)."""
    loaded = []
    for path in paths:
        config = read_config(path)
        kwargs = config.get("env_kwargs", {})
        if not isinstance(kwargs, dict):
            raise InvalidInputError(f"{what} {path}: config.json `env_kwargs` must be an object")
        options, _ = arm_env_kwargs(robot, kwargs, **arm)
        target = options.pop("robot")
        env = make_select_env(target, options, f"{what} {path}: config.json `env_kwargs`")
        _check_fits(path, config, env, what)
        model, _ = _loaded(path, env)
        loaded.append((model, config))
    return agreed(loaded, paths, what)
