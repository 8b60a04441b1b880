"""``jacobian-ik ship``: a sweep's chosen agents, copied portably into a directory."""

from __future__ import annotations

import argparse

from ...models import InvalidInputError
from ..arguments import before_work, prepare_dir
from ..ship import ship

__all__ = ["run"]


def run(args: argparse.Namespace) -> int:
    """The ``ship`` subcommand: one line per robot. Returns 0."""
    with before_work():
        if args.out is None and not args.dry_run:
            raise InvalidInputError(
                "argument --out: required, where the agents go (--out train/agents updates the "
                "shipped ones), unless --dry-run"
            )
        out = None if args.dry_run else prepare_dir("--out", args.out)
    for item in ship(args.sweep, out):
        where = "" if item.dest is None else f" -> {item.dest}"
        print(f"{item.robot}: {item.summary}{where}")
        if item.note:
            print(f"{item.robot}: {item.note}")
    return 0
