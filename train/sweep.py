"""Training sweeps over robots and seeds on Ray Tune (``jacobian-ik sweep``).

Every (robot, seed) training run of :func:`jacobian_ik.train.training.train` is one trial of the
grid runner (:func:`jacobian_ik.train.grid.run_trials`; Ray starts here, or joins a cluster at
``address``). This module only builds the grid, skips what is finished and writes the records.

A pool (``--pool``, :mod:`jacobian_ik.train.pools`) is trained like a robot: one agent per seed
across the pool's training arms, ``<pool>/seed<k>/``, validated on every training arm.

Layout of ``out``: ``<robot>/seed<k>/`` exactly as ``jacobian-ik train --out`` writes it
(a :class:`jacobian_ik.train.runs.RunDir`: ``model.zip``, ``config.json``, ``evaluations.npz``,
...), ``sweep.json`` (one record per trial) and ``ray/`` (Tune's own experiment state and logs).
A trial whose ``config.json`` and ``model.zip`` exist with the requested budget is finished:
rerunning the same command skips it (and so resumes an interrupted sweep). A failed trial is
recorded with its error, never dropped.

Each trial also evaluates its model on the same validation tasks
(:data:`jacobian_ik.train.splits.VALIDATION`, ``validation_episodes`` of them; the test tasks of
``evaluate-selector`` and training's own validation tasks are other splits):
``validation_success`` and ``validation_mean_iterations`` compare the seeds on equal terms, which
is how ``jacobian-ik ship`` chooses the shipped seed (the most successful, then the fewest
iterations), never on test tasks.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..models import InvalidInputError
from ..models.atomic import atomic_write_json
from .configs import TrainConfig
from .grid import TrialResult, run_trials
from .pools import pool_of
from .runs import RunDir
from .splits import VALIDATION, check_run_seeds

__all__ = [
    "VALIDATION_SEED",
    "SweepRecord",
    "best_validation_score",
    "check_sweep",
    "run_sweep",
    "train_trial",
    "trial_dir",
]

#: First seed of the validation tasks every trial is evaluated on
#: (:data:`jacobian_ik.train.splits.VALIDATION`).
VALIDATION_SEED = VALIDATION.start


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
    :class:`~jacobian_ik.train.checkpoints.SelectionCallback`); for a run made before it, the best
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
    config = RunDir(run).finished()
    return config if config is not None and config.get("timesteps") == timesteps else None


def validate(run: Path, episodes: int) -> dict[str, float]:
    """The run's ``model.zip`` on the common validation tasks: success and mean iterations
    (a pool's run: on ``episodes`` tasks of each training arm, every arm weighing alike)."""
    from .rollout import load_model
    from .selector import evaluate_selector

    model, config = load_model(run / "model.zip")
    env_kwargs = config.get("env_kwargs", {})
    if config.get("pool"):
        arms = [(arm.source, arm.site, arm.task) for arm in pool_of(config["pool"]).train]
    else:
        arms = [(config["robot"], None, None)]
    rows = [
        evaluate_selector(
            robot, model, episodes, VALIDATION_SEED, env_kwargs, (), beam=0, site=site, task=task
        )[0]
        for robot, site, task in arms
    ]
    return {
        "validation_success": float(np.mean([row.success for row in rows])),
        "validation_mean_iterations": float(np.mean([row.mean_iterations for row in rows])),
    }


def train_trial(trial: dict[str, Any]) -> dict[str, Any]:
    """One trial (a job of :func:`jacobian_ik.train.grid.run_trials`): train, validate on the
    common validation tasks; its metrics."""
    from .training import train

    config = TrainConfig(**trial["config"])
    out = Path(trial["out"])
    config.command = config.command_line(out)
    train(config, out, progress_bar=False)
    score = best_validation_score(out)
    metrics = {"best_score": np.nan if score is None else score, "seconds": config.seconds}
    return {**metrics, **validate(out, int(trial["validation_episodes"]))}


def check_sweep(
    template: TrainConfig, seeds: int, validation_episodes: int, pools: Sequence[str] = ()
) -> None:
    """Every trial's seeds within the seed table (:func:`~jacobian_ik.train.splits.check_run_seeds`;
    a pool's trial runs ``n_envs`` envs of each training arm) and the common validation tasks
    within theirs; InvalidInputError naming the option otherwise."""
    VALIDATION.seeds(validation_episodes, name="validation_episodes")
    arms = max([1, *(len(pool_of(name).train) for name in pools)])
    for seed in range(seeds):
        check_run_seeds(seed, template.n_envs * arms, template.eval_episodes, arms)


def run_sweep(
    template: TrainConfig,
    robots: list[str],
    seeds: int,
    out: str | Path,
    address: str | None = None,
    cpus_per_trial: float = 1.0,
    timesteps: dict[str, int] | None = None,
    validation_episodes: int = 200,
    pools: Sequence[str] = (),
) -> list[SweepRecord]:
    """Train ``seeds`` seeds (0 .. seeds-1) of every robot (and pool) as Ray Tune trials.

    Args:
        template: The training settings shared by the trials (robot and seed are replaced).
        robots: Robot names.
        seeds: Number of seeds per robot.
        out: Output directory (see the module docstring).
        address: A Ray cluster to join (``"auto"`` or ``host:port``); None starts Ray here.
        cpus_per_trial: CPUs Ray reserves per trial.
        timesteps: Budget per robot (default: ``template.timesteps`` for every robot).
        validation_episodes: Common validation tasks per trial (from :data:`VALIDATION_SEED`;
            a pool's trial: per training arm).
        pools: Pool names (:data:`jacobian_ik.train.pools.POOLS`): one agent per seed trained
            across the pool's training arms (``out/<pool>/seed<k>``); ``timesteps`` is keyed
            by the pool's name too.

    Returns:
        The records (also written to ``out/sweep.json``), robot by robot, seed by seed.
    """
    if seeds < 1:
        raise InvalidInputError(f"`seeds` must be >= 1, got {seeds}")
    out = Path(out).resolve()
    names = [*robots, *pools]
    budgets = {name: (timesteps or {}).get(name, template.timesteps) for name in names}
    check_sweep(template, seeds, validation_episodes, pools)  # before any work
    records: dict[tuple[str, int], SweepRecord] = {}
    todo = []
    for robot in names:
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
            which: dict[str, Any] = (
                {"robot": None, "pool": robot} if robot in pools else {"robot": robot, "pool": None}
            )
            config = replace(
                template,
                seed=seed,
                timesteps=budgets[robot],
                env_kwargs=dict(template.env_kwargs),
                **which,
            )
            config.settle()
            todo.append(
                {
                    "config": asdict(config),
                    "out": str(run),
                    "validation_episodes": validation_episodes,
                }
            )
    if todo:
        records.update(_fit(todo, out, address, cpus_per_trial))
    ordered = [records[name, seed] for name in names for seed in range(seeds)]
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "sweep.json", [asdict(r) for r in ordered])
    return ordered


def _fit(
    todo: list[dict[str, Any]], out: Path, address: str | None, cpus_per_trial: float
) -> dict[tuple[str, int], SweepRecord]:
    """Run the trials (:func:`jacobian_ik.train.grid.run_trials`); one record per trial,
    failures included."""
    results = run_trials(train_trial, todo, out / "ray", "sweep", cpus_per_trial, address)
    records = {}
    for trial in todo:
        config = trial["config"]
        key = (config["pool"] or config["robot"], int(config["seed"]))
        result = results.get(trial["out"], TrialResult(error="RuntimeError: no result"))
        records[key] = _record(config, trial["out"], result)
    return records


def _record(config: dict[str, Any], out: str, result: TrialResult) -> SweepRecord:
    """The record of a trial that ran."""
    metrics = result.metrics
    score = metrics.get("best_score")
    return SweepRecord(
        robot=config["pool"] or config["robot"],
        seed=int(config["seed"]),
        timesteps=int(config["timesteps"]),
        seconds=float(metrics.get("seconds", 0.0)),
        best_score=None if score is None or not np.isfinite(score) else float(score),
        status="error" if result.error else "done",
        error=result.error,
        path=out,
        validation_success=metrics.get("validation_success"),
        validation_mean_iterations=metrics.get("validation_mean_iterations"),
    )
