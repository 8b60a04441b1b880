"""``jacobian-ik distill``: a small decision tree fitted to a trained selector, beside its model.

A model trained across a pool (``train --pool``; ``--pool NAME`` without ``--model``: the shipped
gate of that pool) is distilled across the pool's training arms, within the smallest decision
budget of all its arms (:func:`jacobian_ik.train.distill.distill_pool`)."""

from __future__ import annotations

import argparse
import re
from collections.abc import Sequence
from typing import Any

from ...models import DEFAULT_ROBOT, InvalidInputError
from ..arguments import before_work
from ..distill import (
    DISTILL_SEED,
    FILE_NAME,
    decision_budget,
    distill_model,
    distill_pool,
    pool_budget,
    save_distilled,
)
from ..loading import any_pool_model, pool_models
from ..pools import pool_of
from ..splits import DISTILL, VALIDATION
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
        pool = getattr(args, "pool", None)
        if pool is not None or any_pool_model(args.model):
            if args.robot is not None:
                raise InvalidInputError(
                    f"--robot {args.robot} with a pool's model: it is distilled across its "
                    "pool's training arms (leave --robot out)"
                )
            models, config, paths = pool_models(args.model, pool)
            pool = str(config["pool"])
            first = pool_of(pool).train[0]
        else:
            args.robot = args.robot or DEFAULT_ROBOT
            models, config, paths = selected_models(args)
        env_kwargs = config.get("env_kwargs", {})
        options = first.env_kwargs(env_kwargs)[0] if pool else dict(env_kwargs, robot=args.robot)
        env = MethodSelectEnv(**options)
        budget = pool_budget(pool, env_kwargs) if pool else decision_budget(env)
        # (the pool's distillation tasks are per arm: its splits checked before any work)
        DISTILL.seeds(args.tasks, name="--tasks")
        VALIDATION.seeds(args.validation_episodes, name="--validation-episodes")
    for model, path in zip(models, paths):
        if pool:
            gate, records = distill_pool(
                pool, model, env_kwargs, args.tasks, args.validation_episodes, args.rounds
            )
            what: dict[str, Any] = {"pool": pool, "arms": [a.name for a in pool_of(pool).train]}
        else:
            gate, records = distill_model(
                str(args.robot), model, env_kwargs, args.tasks, args.validation_episodes,
                args.rounds,
            )  # fmt: skip
            what = {"robot": args.robot}
        out = save_distilled(
            gate,
            path.with_name(FILE_NAME),
            {
                **what,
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
