"""Choose the shipped selector of each robot from a sweep, on validation tasks only.

Not a test. Run: ``python benchmarks/ship_selectors.py SWEEP_DIR [--dry-run]``.

Reads ``SWEEP_DIR/sweep.json`` (``jacobian-ik sweep``): every trial was scored on the same
validation tasks (seeds from 500 000; the test tasks of ``evaluate-selector`` start at
1 000 000). Per robot the seed with the highest validation success, then the fewest mean
iterations, is copied to ``train/models/<robot>/`` (``model.zip`` and ``config.json``, the
latter with a ``selection`` entry: the rule, the validation numbers of every seed), with its
``distilled.json`` if ``jacobian-ik distill`` was run on the sweep (a distilled gate of the
previous model is removed, never left beside a new one).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

from jacobian_ik.models.atomic import atomic_copy, atomic_write_text
from jacobian_ik.train.commands.train import command_line
from jacobian_ik.train.training import TrainConfig, copy_portable

ROOT = Path(__file__).resolve().parents[1]


def choose(records: list[dict]) -> dict:
    """The record with the best validation success, then the fewest mean iterations."""
    done = [r for r in records if r["status"] in ("done", "skipped")]
    if not done:
        raise SystemExit("no finished trial")
    return max(done, key=lambda r: (r["validation_success"], -r["validation_mean_iterations"]))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sweep", type=Path)
    parser.add_argument("--dry-run", action="store_true")
    args = parser.parse_args()
    records = json.loads((args.sweep / "sweep.json").read_text())
    for robot in dict.fromkeys(r["robot"] for r in records):
        mine = [r for r in records if r["robot"] == robot]
        best = choose(mine)
        run = args.sweep / robot / f"seed{best['seed']}"
        config = json.loads((run / "config.json").read_text())
        # every setting spelled out as today's `train` spells it; the output directory as the
        # docs write it, not this machine's path
        fields = {f.name for f in dataclasses.fields(TrainConfig)}
        settings = TrainConfig(**{k: v for k, v in config.items() if k in fields})
        config["command"] = command_line(settings, f"DIR/{robot}/seed{best['seed']}")
        config["selection"] = {
            "rule": "highest validation success, then fewest mean iterations",
            "validation_seed": 500_000,
            "chosen_seed": best["seed"],
            "seeds": [
                {k: r[k] for k in ("seed", "validation_success", "validation_mean_iterations")}
                for r in mine
            ],
        }
        print(f"{robot}: seed {best['seed']} ({100 * best['validation_success']:.1f} %, "
              f"{best['validation_mean_iterations']:.1f} it on validation)")  # fmt: skip
        if args.dry_run:
            continue
        target = ROOT / "train" / "models" / robot
        target.mkdir(parents=True, exist_ok=True)
        copy_portable(run / "model.zip", target / "model.zip")
        if (run / "distilled.json").is_file():
            atomic_copy(run / "distilled.json", target / "distilled.json")
        elif (target / "distilled.json").is_file():
            (target / "distilled.json").unlink()
            print(f"{robot}: no distilled.json in {run}; the old one was removed")
        atomic_write_text(target / "config.json", json.dumps(config, indent=2) + "\n")


if __name__ == "__main__":
    main()
