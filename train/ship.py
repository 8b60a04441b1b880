"""Shipping trained agents: choose a sweep's seed on validation tasks and write a portable copy.

``jacobian-ik ship SWEEP --out DIR`` reads what a sweep wrote and copies, per robot, the chosen run
into ``DIR`` (the maintainers pass ``--out train/agents`` to update the agents the package ships;
nothing is written into the package otherwise):

* a selector sweep (``sweep.json`` of ``jacobian-ik sweep``): every trial was scored on the same
  validation tasks (:data:`jacobian_ik.train.splits.VALIDATION`); the seed with the highest
  validation success, then the fewest mean iterations (:func:`choose_selector`), goes to
  ``DIR/<robot>/``: ``model.zip``, ``config.json`` (with a ``selection`` entry: the rule and the
  validation numbers of every seed) and its ``distilled.json`` if ``jacobian-ik distill`` was run
  on the sweep (a distilled gate of the previous model is removed, never left beside a new one);
* a reach grid (``grid.json`` of :func:`jacobian_ik.train.reach_grid.run_reach_grid`): the
  ``task-rl`` seed with the best validation success (:func:`~jacobian_ik.train.reach_grid.
  shipped_choice`) goes to ``DIR/reach-<robot>/``: ``model.zip``, ``vecnormalize.json`` and
  ``config.json`` (with a ``shipped`` entry saying how it was chosen).

Test tasks are never used for a choice. Every copy is portable: the model without the training
machine's log path (:func:`jacobian_ik.train.runs.copy_portable`), the config's command rewritten
from its settings with the output directory as the docs write it (``DIR/...``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

from ..models import InvalidInputError
from ..models.atomic import atomic_copy, atomic_write_text
from .configs import ReachTrainConfig, TrainConfig
from .runs import CONFIG_FILE, MODEL_FILE, copy_portable
from .splits import OWN_VALIDATION, VALIDATION

__all__ = ["SELECTION_RULE", "Shipped", "choose_selector", "ship", "ship_reach", "ship_selectors"]

#: Where the reach grid is defined, as a shipped reach agent's ``config.json`` names it.
GRID_NAME = "jacobian_ik.train.reach_grid.GRID"

#: How a sweep's shipped seed is chosen, as the shipped ``config.json`` says it.
SELECTION_RULE = "highest validation success, then fewest mean iterations"


@dataclass(frozen=True)
class Shipped:
    """One shipped agent: its robot, the run it comes from, why, and where it went."""

    robot: str
    run: Path
    summary: str
    dest: Path | None  # None on a dry run
    note: str = ""


def _spaced(number: int) -> str:
    """``10000`` as ``10 000``."""
    return f"{number:,}".replace(",", " ")


def _settings(cls: Any, config: dict[str, Any]) -> Any:
    """The config's settings as ``cls`` (the fields it knows)."""
    known = {f.name for f in fields(cls)}
    return cls(**{k: v for k, v in config.items() if k in known})


def _read(path: Path) -> Any:
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise InvalidInputError(f"{path}: cannot be read as JSON ({exc})") from None


def choose_selector(records: list[dict[str, Any]]) -> dict[str, Any]:
    """The finished record with the best validation success, then the fewest mean iterations."""
    done = [r for r in records if r["status"] in ("done", "skipped")]
    done = [r for r in done if r.get("validation_success") is not None]
    if not done:
        raise InvalidInputError(f"no finished trial of {records[0]['robot']!r}")
    return max(done, key=lambda r: (r["validation_success"], -r["validation_mean_iterations"]))


def _write_config(config: dict[str, Any], dest: Path) -> None:
    atomic_write_text(dest / CONFIG_FILE, json.dumps(config, indent=2) + "\n")


def ship_selectors(sweep: Path, out: Path | None) -> list[Shipped]:
    """Ship the chosen seed of every robot of a selector sweep into ``out/<robot>/`` (nothing
    written when ``out`` is None)."""
    records = _read(sweep / "sweep.json")
    shipped = []
    for robot in dict.fromkeys(r["robot"] for r in records):
        mine = [r for r in records if r["robot"] == robot]
        best = choose_selector(mine)
        run = sweep / robot / f"seed{best['seed']}"
        config = _read(run / CONFIG_FILE)
        settings = _settings(TrainConfig, config)
        config["command"] = settings.command_line(f"DIR/{robot}/seed{best['seed']}")
        config["selection"] = {
            "rule": SELECTION_RULE,
            "validation_seed": VALIDATION.start,
            "chosen_seed": best["seed"],
            "seeds": [
                {k: r[k] for k in ("seed", "validation_success", "validation_mean_iterations")}
                for r in mine
            ],
        }
        summary = (
            f"seed {best['seed']} ({100 * best['validation_success']:.1f} %, "
            f"{best['validation_mean_iterations']:.1f} it on validation)"
        )
        dest, note = None, ""
        if out is not None:
            dest, note = out / robot, _copy_selector(run, out / robot, config)
        shipped.append(Shipped(robot, run, summary, dest, note))
    return shipped


def _copy_selector(run: Path, dest: Path, config: dict[str, Any]) -> str:
    """Write the portable copy; a note when an old distilled gate was removed."""
    from .distill import FILE_NAME

    dest.mkdir(parents=True, exist_ok=True)
    copy_portable(run / MODEL_FILE, dest / MODEL_FILE)
    note = ""
    if (run / FILE_NAME).is_file():
        atomic_copy(run / FILE_NAME, dest / FILE_NAME)
    elif (dest / FILE_NAME).is_file():
        (dest / FILE_NAME).unlink()
        note = f"no {FILE_NAME} in {run}; the old one was removed"
    _write_config(config, dest)
    return note


def ship_reach(grid: Path, out: Path | None) -> list[Shipped]:
    """Ship the chosen ``task-rl`` run of every robot of a reach grid into ``out/reach-<robot>/``
    (nothing written when ``out`` is None)."""
    from .reach_grid import GRID, TEST_EPISODES, TEST_SEED, GridRecord, shipped_choice

    records = [GridRecord(**r) for r in _read(grid / "grid.json")]
    seeds = ", ".join(
        str(seed) for name, (seed, _, _) in GRID.items() if name.startswith("task-rl")
    )
    shipped = []
    for robot in dict.fromkeys(r.robot for r in records):
        chosen = shipped_choice(records, robot)
        run = _run_dir(grid, robot, Path(chosen.path))
        config = _read(run / CONFIG_FILE)
        settings = _settings(ReachTrainConfig, config)
        config["command"] = settings.command_line(f"DIR/{robot}/{run.name}")
        config["shipped"] = {
            "grid": f"python benchmarks/reach_report.py --out DIR ({GRID_NAME})",
            "chosen_from": f"task-rl seeds {seeds} (task control, RL tolerance, "
            f"{settings.timesteps // 1000} k steps)",
            "chosen_by": "the best validation success of the kept checkpoint "
            f"({settings.eval_episodes} goals from seed + {_spaced(OWN_VALIDATION.start)}), "
            "then the lowest seed; test goals not used",
            "validation_success": chosen.validation_success,
            f"test_success_{TEST_EPISODES}_goals_from_seed_{TEST_SEED}": chosen.test_success,
        }
        summary = f"{chosen.run} (validation success {chosen.validation_success})"
        dest = None
        if out is not None:
            dest = out / f"reach-{robot}"
            dest.mkdir(parents=True, exist_ok=True)
            copy_portable(run / MODEL_FILE, dest / MODEL_FILE)
            atomic_copy(run / "vecnormalize.json", dest / "vecnormalize.json")
            _write_config(config, dest)
        shipped.append(Shipped(robot, run, summary, dest))
    return shipped


def _run_dir(grid: Path, robot: str, recorded: Path) -> Path:
    """A grid run's directory in the grid ``grid`` as given (``grid/<robot>/<run>``: a grid
    copied from another machine ships from where it now is), else the recorded path."""
    here = grid / robot / recorded.name
    return here if here.is_dir() else recorded


def ship(source: str | Path, out: str | Path | None) -> list[Shipped]:
    """Ship what ``source`` holds: a selector sweep (``sweep.json``) or a reach grid
    (``grid.json``); ``out`` None is a dry run (the choice only)."""
    source = Path(source)
    target = None if out is None else Path(out)
    if (source / "sweep.json").is_file():
        return ship_selectors(source, target)
    if (source / "grid.json").is_file():
        return ship_reach(source, target)
    raise InvalidInputError(
        f"{str(source)!r} holds neither a sweep.json (jacobian-ik sweep) nor a grid.json "
        "(the reach grid)"
    )
