"""``jacobian-ik sweep``: every (robot, seed) training run as a Ray Tune trial."""

from __future__ import annotations

import argparse
import json
from typing import Any

from ...models import ROBOTS, InvalidInputError
from ..arguments import before_work, prepare_dir, require
from ..configs import SWEEP_SHARED, TrainConfig
from ..grid import check_address
from ..selector import shipped_model
from ..sweep import SweepRecord, check_sweep, run_sweep
from ..tables import format_table

__all__ = ["run", "shipped_budget", "sweep_table"]


def shipped_budget(robot: str) -> int | None:
    """The training budget of the robot's shipped model (its ``config.json``), if any."""
    try:
        config = json.loads(shipped_model(robot).with_name("config.json").read_text())
    except (OSError, ValueError):
        return None
    value = config.get("timesteps")
    return int(value) if isinstance(value, int) else None


def _budgets(robots: list[str], timesteps: int | None) -> dict[str, int]:
    """Each robot's (or pool's) budget: ``timesteps``, else its shipped model's, else
    ``TrainConfig``'s default."""
    default = TrainConfig(robot=None).timesteps
    if timesteps is not None:
        return dict.fromkeys(robots, timesteps)
    return {robot: shipped_budget(robot) or default for robot in robots}


def sweep_table(records: list[SweepRecord]) -> str:
    """The records as the table ``sweep`` prints."""
    header = ["robot", "seed", "timesteps", "seconds", "own val success %", "val success %"]
    header += ["val it", "status"]
    cells = [
        [
            r.robot,
            str(r.seed),
            str(r.timesteps),
            f"{r.seconds:.0f}",
            "-" if r.best_score is None else f"{100 * r.best_score:.1f}",
            "-" if r.validation_success is None else f"{100 * r.validation_success:.1f}",
            "-" if r.validation_mean_iterations is None else f"{r.validation_mean_iterations:.1f}",
            r.status if not r.error else f"{r.status}: {r.error[:60]}",
        ]
        for r in records
    ]
    return format_table(header, cells)


def run(args: argparse.Namespace) -> int:
    """The ``sweep`` subcommand. Returns 0, or 1 if a trial failed (all are recorded)."""
    pools: list[str] = list(dict.fromkeys(args.pool or []))
    robots: list[str] = list(dict.fromkeys(args.robot or ([] if pools else ROBOTS)))
    require("ray", "sweep", "sweep")
    with before_work():
        template = TrainConfig.from_args(
            args, only=SWEEP_SHARED, robot=robots[0] if robots else None
        )
        check_sweep(template, args.seeds, int(args.validation_episodes), pools)
        try:
            check_address(args.address)
        except InvalidInputError as exc:
            raise InvalidInputError(f"argument --address: {exc}") from None
        prepare_dir("--out", args.out)
    kwargs: dict[str, Any] = {"address": args.address, "cpus_per_trial": args.cpus_per_trial}
    kwargs["validation_episodes"] = int(args.validation_episodes)
    budgets = _budgets([*robots, *pools], args.timesteps)
    records = run_sweep(
        template, robots, args.seeds, args.out, timesteps=budgets, pools=pools, **kwargs
    )
    print(sweep_table(records))
    failed = [r for r in records if r.status == "error"]
    print(f"{len(records) - len(failed)} of {len(records)} trials finished; {args.out}/sweep.json")
    return 1 if failed else 0
