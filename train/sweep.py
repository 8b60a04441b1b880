"""Training sweeps over robots and seeds on Ray Tune (``jacobian-ik sweep``).

Every (robot, seed) training run of :func:`jacobian_ik.train.training.train` is one Ray Tune
trial. Without an address Ray starts on this machine with its cores; with ``address`` it joins an
existing cluster (``ray start --head`` on one machine, ``ray start --address=...`` on the others),
so the same command runs on many machines. Ray is the engine: this module only builds the grid,
skips what is finished and writes the records.

Layout of ``out``: ``<robot>/seed<k>/`` exactly as ``jacobian-ik train --out`` writes it
(``model.zip``, ``config.json``, ``evaluations.npz``, ...), ``sweep.json`` (one record per
trial) and ``ray/`` (Tune's own experiment state and logs). A trial whose ``config.json`` and
``model.zip`` exist with the requested budget is finished: rerunning the same command skips it
(and so resumes an interrupted sweep). A failed trial is recorded with its error, never dropped.

Each trial also evaluates its model on the same validation tasks (:data:`VALIDATION_SEED`,
``validation_episodes`` of them; the test tasks of ``evaluate-selector`` start at 1 000 000,
training's validation env at ``seed + 10 000``): ``validation_success`` and
``validation_mean_iterations`` compare the seeds on equal terms, which is how the shipped seed
is chosen (the most successful, then the fewest iterations), never on test tasks.

A local Ray (no ``address``) runs its trials at normal priority (``RAY_worker_niceness=0``
unless set): Ray's default, nice 15, starves them behind any other CPU-bound process.
"""

from __future__ import annotations

import json
import os
import socket
import time
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..models import InvalidInputError
from ..models.atomic import atomic_write_json
from .training import TrainConfig

__all__ = [
    "VALIDATION_SEED",
    "SweepRecord",
    "best_validation_score",
    "check_address",
    "fit_grid",
    "run_sweep",
    "trial_dir",
]

#: First seed of the validation tasks every trial is evaluated on.
VALIDATION_SEED = 500_000


@dataclass
class SweepRecord:
    """One trial of ``sweep.json``."""

    robot: str
    seed: int
    timesteps: int
    seconds: float
    best_score: float | None
    status: str  # "done", "skipped" (finished by an earlier run) or "error"
    error: str = ""
    path: str = ""
    validation_success: float | None = None
    validation_mean_iterations: float | None = None


def trial_dir(out: Path, robot: str, seed: int) -> Path:
    """``out/<robot>/seed<k>``: one training run's output directory."""
    return out / robot / f"seed{seed}"


def best_validation_score(run: Path) -> float | None:
    """The kept snapshot's success on the run's own validation tasks (``evaluations.npz`` of
    :class:`~jacobian_ik.train.validation.SelectionCallback`); for a run made before it, the best
    mean validation return of SB3's ``EvalCallback``."""
    path = run / "evaluations.npz"
    if not path.is_file():
        return None
    with np.load(path) as data:
        if "success" in data:
            success = data["success"]
            return float(np.max(success)) if success.size else None
        results = data["results"]
    return float(np.max(np.mean(results, axis=-1))) if results.size else None


def _finished(run: Path, timesteps: int) -> dict[str, Any] | None:
    """The run's config if it finished with this budget, else None."""
    config_path = run / "config.json"
    if not (config_path.is_file() and (run / "model.zip").is_file()):
        return None
    config = json.loads(config_path.read_text())
    return config if config.get("timesteps") == timesteps else None


def validate(run: Path, episodes: int) -> dict[str, float]:
    """The run's ``model.zip`` on the common validation tasks: success and mean iterations."""
    from .selector import evaluate_selector, load_model

    model, config = load_model(run / "model.zip")
    env_kwargs = config.get("env_kwargs", {})
    robot = config["robot"]
    row = evaluate_selector(robot, model, episodes, VALIDATION_SEED, env_kwargs, (), beam=0)[0]
    return {
        "validation_success": row.success,
        "validation_mean_iterations": row.mean_iterations,
    }


def _trainable(params: dict[str, Any]) -> None:
    """One Ray Tune trial: train, validate and report (runs in a Ray worker process)."""
    from ray import tune

    from .commands.train import command_line
    from .training import train

    trial = params["trial"]
    config = TrainConfig(**trial["config"])
    out = Path(trial["out"])
    config.command = command_line(config, out)
    train(config, out, progress_bar=False)
    score = best_validation_score(out)
    metrics = {"best_score": np.nan if score is None else score, "seconds": config.seconds}
    tune.report({**metrics, **validate(out, int(trial["validation_episodes"]))})


def run_sweep(
    template: TrainConfig,
    robots: list[str],
    seeds: int,
    out: str | Path,
    address: str | None = None,
    cpus_per_trial: float = 1.0,
    timesteps: dict[str, int] | None = None,
    validation_episodes: int = 200,
) -> list[SweepRecord]:
    """Train ``seeds`` seeds (0 .. seeds-1) of every robot as Ray Tune trials.

    Args:
        template: The training settings shared by the trials (robot and seed are replaced).
        robots: Robot names.
        seeds: Number of seeds per robot.
        out: Output directory (see the module docstring).
        address: A Ray cluster to join (``"auto"`` or ``host:port``); None starts Ray here.
        cpus_per_trial: CPUs Ray reserves per trial.
        timesteps: Budget per robot (default: ``template.timesteps`` for every robot).
        validation_episodes: Common validation tasks per trial (from :data:`VALIDATION_SEED`).

    Returns:
        The records (also written to ``out/sweep.json``), robot by robot, seed by seed.
    """
    if seeds < 1:
        raise InvalidInputError(f"`seeds` must be >= 1, got {seeds}")
    out = Path(out).resolve()
    budgets = {robot: (timesteps or {}).get(robot, template.timesteps) for robot in robots}
    records: dict[tuple[str, int], SweepRecord] = {}
    todo = []
    for robot in robots:
        for seed in range(seeds):
            run = trial_dir(out, robot, seed)
            done = _finished(run, budgets[robot])
            if done is not None:
                scores = validate(run, validation_episodes)
                records[robot, seed] = SweepRecord(
                    robot, seed, budgets[robot], float(done.get("seconds", 0.0)),
                    best_validation_score(run), "skipped", path=str(run),
                    validation_success=scores["validation_success"],
                    validation_mean_iterations=scores["validation_mean_iterations"],
                )  # fmt: skip
                continue
            config = replace(template, robot=robot, seed=seed, timesteps=budgets[robot])
            todo.append(
                {
                    "config": asdict(config),
                    "out": str(run),
                    "validation_episodes": validation_episodes,
                }
            )
    if todo:
        records.update(_fit(todo, out, address, cpus_per_trial))
    ordered = [records[robot, seed] for robot in robots for seed in range(seeds)]
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "sweep.json", [asdict(r) for r in ordered])
    return ordered


def check_address(address: str | None, timeout: float = 3.0) -> None:
    """Check, before Ray starts, that a cluster answers at ``address`` (``host:port`` of its GCS,
    as ``ray start --head`` prints it; ``ray://host:port`` for Ray Client): a TCP connection
    within ``timeout`` seconds. ``None`` (start Ray here) and ``"auto"`` (Ray looks up the
    cluster of this machine and says at once when there is none) are not tried.

    Raises:
        InvalidInputError: naming the address, if it is malformed or nothing answers there
            (``ray.init`` would otherwise retry for minutes).
    """
    if address is None or address == "auto":
        return
    host, sep, port = address.removeprefix("ray://").rpartition(":")
    host = host.strip("[]")
    if not (sep and host and port.isdigit() and 0 < int(port) < 65536):
        raise InvalidInputError(
            f"`address` must be auto or host:port (e.g. 127.0.0.1:6379), got {address!r}"
        )
    try:
        socket.create_connection((host, int(port)), timeout=timeout).close()
    except OSError as exc:
        raise InvalidInputError(
            f"no Ray cluster answers at {address!r} ({exc.strerror or exc}); start one with "
            "`ray start --head`, or leave the address out to start Ray on this machine"
        ) from None


def fit_grid(
    trainable: Any,
    todo: list[dict[str, Any]],
    storage: Path,
    name: str,
    cpus_per_trial: float = 1.0,
    address: str | None = None,
) -> Any:
    """Run ``trainable`` once per entry of ``todo`` (its ``params["trial"]``) as Ray Tune trials
    (a grid search; no retries) and return Tune's ``ResultGrid``. Without ``address`` Ray starts
    here at normal priority (see the module docstring); its records go to ``storage/<name>-<time>``.
    """
    import ray
    from ray import tune

    if not ray.is_initialized():
        check_address(address)
        if address is None:
            os.environ.setdefault("RAY_worker_niceness", "0")
        ray.init(address=address, include_dashboard=False, log_to_driver=False)
    tuner = tune.Tuner(
        tune.with_resources(trainable, {"cpu": cpus_per_trial}),
        param_space={"trial": tune.grid_search(todo)},
        run_config=tune.RunConfig(
            name=f"{name}-{time.strftime('%Y%m%d-%H%M%S')}",
            storage_path=str(storage),
            failure_config=tune.FailureConfig(max_failures=0),
            verbose=0,
        ),
    )
    return tuner.fit()


def _fit(
    todo: list[dict[str, Any]], out: Path, address: str | None, cpus_per_trial: float
) -> dict[tuple[str, int], SweepRecord]:
    """Run the trials on Ray Tune; one record per trial, failures included."""
    results = fit_grid(_trainable, todo, out / "ray", "sweep", cpus_per_trial, address)
    records = {}
    for index in range(len(results)):
        result = results[index]
        params = (result.config or {})["trial"]
        config = params["config"]
        key = (config["robot"], int(config["seed"]))
        metrics = result.metrics or {}
        score = metrics.get("best_score")
        records[key] = SweepRecord(
            robot=key[0],
            seed=key[1],
            timesteps=int(config["timesteps"]),
            seconds=float(metrics.get("seconds", 0.0)),
            best_score=None if score is None or not np.isfinite(score) else float(score),
            status="error" if result.error else "done",
            error="" if not result.error else f"{type(result.error).__name__}: {result.error}",
            path=params["out"],
            validation_success=metrics.get("validation_success"),
            validation_mean_iterations=metrics.get("validation_mean_iterations"),
        )
    return records
