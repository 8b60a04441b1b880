"""The reach baselines' grid: ``train-reach`` runs as trials of the grid runner
(:mod:`jacobian_ik.train.grid`), their curves and their held-out results
(``benchmarks/reach_report.py`` runs it and draws the report; the README and ``docs/`` show it;
``jacobian-ik ship`` copies the chosen agents).

Per robot the grid holds

* ``task-rl``: task-space control (damped least squares), the RL tolerance, seeds 0, 1, 2;
* ``joint-rl``: joint control at the RL tolerance, seed 0, with joint control's own defaults
  (:data:`.reach_training.JOINT_OFF_POLICY_KWARGS`, the log reward of
  :func:`.reach_training.default_reward`, HER by :func:`.reach_training.uses_her`; twice the
  budget: its curve rises longer), validated on 200 goals (its curve is noisy: the checkpoint
  kept on 50 goals solved 82.5-89 % of 200 further validation goals where the final one solved
  87.5 %);
* ``task-ik``: task-space control at the IK-precision tolerance with the log-distance reward
  (``reward_type="log"``; the dense reward solved 2.5 % of planar3's validation goals), seed 0,
  twice the budget;
* ``ctrl-pinv``, ``ctrl-transpose``, ``ctrl-mlm``: the controller comparison, task-space control
  at the RL tolerance with another Jacobian method, seed 0 (damped least squares is ``task-rl``'s
  seed 0).

Every run is validated during training on its own validation goals (SB3's ``EvalCallback``,
:data:`jacobian_ik.train.splits.OWN_VALIDATION`; the best checkpoint is kept); after training it
is tested once on :data:`TEST_EPISODES` held-out goals from :data:`TEST_SEED`
(:data:`jacobian_ik.train.splits.REACH_TEST`, never used for any choice). The
shipped agent of a robot is the ``task-rl`` seed with the best validation success (then the
earliest seed), chosen without looking at the test goals.

Layout of ``out``: ``<robot>/<run>/`` as ``train-reach --out`` writes it, plus ``test.json``
(the held-out row) in each, and ``grid.json`` (all records).
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..models.atomic import atomic_path, atomic_write_json
from .configs import ReachTrainConfig, reach_env_kwargs
from .grid import run_trials
from .reach_training import resolved_kwargs
from .runs import RunDir
from .splits import REACH_TEST

__all__ = [
    "GRID",
    "TEST_EPISODES",
    "TEST_SEED",
    "GridRecord",
    "grid_runs",
    "held_out_test",
    "run_reach_grid",
    "shipped_choice",
    "train_trial",
    "validation_curve",
]

#: First seed of the held-out test goals (goal ``i`` from ``TEST_SEED + i``).
TEST_SEED = REACH_TEST.start
#: Held-out test goals per run.
TEST_EPISODES = 200

#: The runs per robot: name -> (seed, config overrides, budget multiplier).
GRID: dict[str, tuple[int, dict[str, Any], int]] = {
    "task-rl-s0": (0, {}, 1),
    "task-rl-s1": (1, {}, 1),
    "task-rl-s2": (2, {}, 1),
    "joint-rl": (0, {"control": "joint", "eval_episodes": 200}, 2),
    "task-ik": (0, {"tolerance": "ik", "reward_type": "log"}, 2),
    "ctrl-pinv": (0, {"controller": "pinv"}, 1),
    "ctrl-transpose": (0, {"controller": "transpose"}, 1),
    "ctrl-mlm": (0, {"controller": "mlm"}, 1),
}


@dataclass
class GridRecord:
    """One run of the grid (``grid.json``)."""

    robot: str
    run: str
    control: str
    controller: str
    tolerance: str | float
    seed: int
    timesteps: int
    seconds: float
    status: str  # "done", "skipped" (finished earlier) or "error"
    error: str = ""
    path: str = ""
    validation_success: float | None = None  # of the kept checkpoint
    curve_steps: list[int] | None = None
    curve_success: list[float] | None = None
    test_success: float | None = None
    test_mean_steps: float | None = None


def grid_runs(
    robots: list[str], timesteps: int, out: Path
) -> list[tuple[str, Path, ReachTrainConfig]]:
    """Every (run name, directory, config) of the grid for ``robots``."""
    runs = []
    for robot in robots:
        for name, (seed, overrides, factor) in GRID.items():
            config = ReachTrainConfig(robot=robot, seed=seed, timesteps=timesteps * factor)
            runs.append((name, out / robot / name, replace(config, **overrides)))
    return runs


def validation_curve(run: Path) -> tuple[list[int], list[float], float | None]:
    """Validation success vs environment steps (SB3's ``evaluations.npz``) and the validation
    success of the kept checkpoint (the first evaluation with the best mean return, as
    ``EvalCallback`` keeps it)."""
    path = run / "evaluations.npz"
    if not path.is_file():
        return [], [], None
    with np.load(path) as data:
        steps = data["timesteps"].astype(int).tolist()
        success = [float(s) for s in data["successes"].mean(axis=1)]
        kept = int(np.argmax(data["results"].mean(axis=1))) if steps else -1
    return steps, success, success[kept] if steps else None


def held_out_test(
    run: Path, episodes: int = TEST_EPISODES, seed: int = TEST_SEED
) -> dict[str, Any]:
    """The run's ``model.zip`` on the held-out goals; writes and returns ``test.json`` (and the
    success per goal, ``test_goals.npy``)."""
    from ..envs.reach.evaluate import agent_episodes
    from .reach_training import load_reach_agent

    agent, config = load_reach_agent(run / "model.zip")
    kwargs = reach_env_kwargs(config)
    row, success = agent_episodes(config["robot"], agent, "agent", kwargs, episodes, seed)
    with atomic_path(run / "test_goals.npy") as tmp:
        np.save(tmp, success)
    doc = {"episodes": episodes, "seed": seed, **asdict(row)}
    atomic_write_json(run / "test.json", doc)
    return doc


#: The settings a finished run must share with the grid's to be kept, besides its env settings
#: and algorithm keywords as resolved (:func:`_finished`).
_SAME = ("timesteps", "seed", "algo", "eval_episodes")


def _finished(run: Path, config: ReachTrainConfig) -> bool:
    """Whether the run finished with these settings and was tested."""
    saved = RunDir(run).finished("test.json")
    if saved is None:
        return False
    same = all(saved.get(key) == getattr(config, key) for key in _SAME)
    # the env as trained and as it would be now: control, controller, tolerance, and the
    # reward, HER and episode length as resolved
    env = reach_env_kwargs(saved) == reach_env_kwargs(config)
    return same and env and saved.get("algo_kwargs") == _resolved_kwargs(config)


def _resolved_kwargs(config: ReachTrainConfig) -> Any:
    """:func:`.reach_training.resolved_kwargs` as read back from ``config.json`` (so a change
    of the defaults, e.g. :data:`.reach_training.JOINT_OFF_POLICY_KWARGS`, retrains)."""
    return json.loads(json.dumps(resolved_kwargs(config), default=str))


def train_trial(trial: dict[str, Any]) -> dict[str, Any]:
    """One trial (a job of :func:`jacobian_ik.train.grid.run_trials`): train, test on the
    held-out goals; its metrics."""
    from .reach_training import train_reach

    config = ReachTrainConfig(**trial["config"])
    out = Path(trial["out"])
    config.command = config.command_line(str(out))
    train_reach(config, out, progress_bar=False)
    test = held_out_test(out)
    return {"seconds": config.seconds, "test_success": test["success"]}


def _record(
    name: str, run: Path, config: ReachTrainConfig, status: str, error: str = ""
) -> GridRecord:
    """The record of a run from its files."""
    steps, success, kept = validation_curve(run)
    test_path = run / "test.json"
    test = json.loads(test_path.read_text()) if test_path.is_file() else {}
    saved = run / "config.json"
    seconds = json.loads(saved.read_text()).get("seconds", 0.0) if saved.is_file() else 0.0
    return GridRecord(
        robot=config.robot, run=name, control=config.control, controller=config.controller,
        tolerance=config.tolerance, seed=config.seed, timesteps=config.timesteps,
        seconds=float(seconds), status=status, error=error, path=str(run),
        validation_success=kept,
        curve_steps=steps, curve_success=success,
        test_success=test.get("success"), test_mean_steps=test.get("mean_steps"),
    )  # fmt: skip


def run_reach_grid(
    robots: list[str], timesteps: int, out: str | Path, cpus_per_trial: float = 1.0
) -> list[GridRecord]:
    """Run the grid's unfinished runs on Ray Tune (a local Ray, at normal priority) and write
    ``out/grid.json``. Finished runs (same budget, tested) are skipped, so a rerun resumes."""
    out = Path(out).resolve()
    runs = grid_runs(robots, timesteps, out)
    todo = [
        {"config": asdict(config), "out": str(run)}
        for _, run, config in runs
        if not _finished(run, config)
    ]
    errors: dict[str, str] = {}
    if todo:
        errors = _fit(todo, out, cpus_per_trial)
    records = [
        _record(
            name, run, config, "error" if str(run) in errors else "done", errors.get(str(run), "")
        )
        for name, run, config in runs
    ]
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / "grid.json", [asdict(r) for r in records])
    return records


def _fit(todo: list[dict[str, Any]], out: Path, cpus_per_trial: float) -> dict[str, str]:
    """Run the trials (:func:`jacobian_ik.train.grid.run_trials`); the errors by run
    directory."""
    results = run_trials(train_trial, todo, out / "ray", "reach-grid", cpus_per_trial)
    return {run: result.error for run, result in results.items() if result.error}


def shipped_choice(records: list[GridRecord], robot: str) -> GridRecord:
    """The ``task-rl`` run of ``robot`` with the best validation success (then the earliest
    seed): the shipped agent, chosen without the test goals."""
    candidates = [
        r for r in records
        if r.robot == robot and r.run.startswith("task-rl") and r.status == "done"
    ]  # fmt: skip
    if not candidates:
        raise ValueError(f"no finished task-rl run of {robot}")
    return max(candidates, key=lambda r: (r.validation_success or 0.0, -r.seed))
