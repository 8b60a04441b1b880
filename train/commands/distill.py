"""``jacobian-ik distill``: a small decision tree fitted to a trained selector, beside its model."""

from __future__ import annotations

import argparse
import re
from collections.abc import Sequence
from typing import Any

from ..arguments import before_work
from ..distill import DISTILL_SEED, FILE_NAME, decision_budget, distill_model, save_distilled
from ..tables import format_table
from .selector import selected_models

__all__ = ["candidates_table", "named_rule", "run"]


def named_rule(rule: str, methods: Sequence[str]) -> str:
    """A rule of :meth:`DistilledGate.rules` with its action index (``... -> 1``) replaced by the
    method it chooses (``... -> mlm``)."""
    match = re.fullmatch(r"(.*) -> (\d+)", rule)
    if match is None or int(match[2]) >= len(methods):
        return rule
    return f"{match[1]} -> {methods[int(match[2])]}"


def candidates_table(records: list[dict[str, Any]]) -> str:
    """The candidate trees, in the order the kept one is chosen by (:func:`distill`): fewest
    mean validation iterations, then most solved, then fewest ops; the first row is kept."""
    ordered = sorted(records, key=lambda r: (r["mean_iterations"], -r["success"], r["ops"]))
    cells = [
        [str(r["feature_cost"]), str(r["depth"]), "yes" if r["balanced"] else "no",
         "yes" if r["refined"] else "no", str(r["ops"]), f"{100 * r['success']:.1f}",
         f"{r['mean_iterations']:.1f}", "kept" if i == 0 else ""]
        for i, r in enumerate(ordered)
    ]  # fmt: skip
    header = ["feature cost <=", "depth", "balanced", "refined", "ops", "val success %"]
    header += ["val mean it", ""]
    return format_table(header, cells)


def run(args: argparse.Namespace) -> int:
    """The ``distill`` subcommand: writes ``distilled.json`` beside every model. Returns 0."""
    from ...envs import MethodSelectEnv

    with before_work():
        models, config, paths = selected_models(args)
        env_kwargs = config.get("env_kwargs", {})
        env = MethodSelectEnv(**dict(env_kwargs, robot=args.robot))
    budget = decision_budget(env)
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
            print(f"  {named_rule(rule, env.methods)}")
        print(
            "candidates, by mean validation iterations (failures at the budget), then success, "
            "then ops:"
        )
        print(candidates_table(records))
    return 0
