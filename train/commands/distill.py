"""``jacobian-ik distill``: a small decision tree fitted to a trained selector, beside its model."""

from __future__ import annotations

import argparse

from ..distill import DISTILL_SEED, FILE_NAME, decision_budget, distill_model, save_distilled
from ..tables import format_table
from .selector import selected_models

__all__ = ["run"]


def run(args: argparse.Namespace) -> int:
    """The ``distill`` subcommand: writes ``distilled.json`` beside every model. Returns 0."""
    from ...envs import MethodSelectEnv

    models, config, paths = selected_models(args)
    env_kwargs = config.get("env_kwargs", {})
    budget = decision_budget(MethodSelectEnv(**dict(env_kwargs, robot=args.robot)))
    for model, path in zip(models, paths):
        gate, records = distill_model(
            args.robot, model, env_kwargs, args.tasks, args.validation_episodes, args.rounds
        )
        out = save_distilled(
            gate,
            path.with_name(FILE_NAME),
            {
                "robot": args.robot,
                "model": path.name,
                "tasks": [DISTILL_SEED, args.tasks],
                "rounds": args.rounds,
                "max_ops": budget,
                "candidates": records,
            },
        )
        print(f"{out}: {gate.ops} ops per decision (at most {budget})")
        for rule in gate.rules():
            print(f"  {rule}")
        cells = [
            [str(r["feature_cost"]), str(r["depth"]), "yes" if r["balanced"] else "no",
             "yes" if r["refined"] else "no", str(r["ops"]), f"{100 * r['success']:.1f}",
             f"{r['mean_iterations']:.1f}"]
            for r in records
        ]  # fmt: skip
        header = ["feature cost <=", "depth", "balanced", "refined", "ops", "val success %"]
        header.append("val mean it")
        print(format_table(header, cells))
    return 0
