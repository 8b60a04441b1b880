"""``jacobian-ik methods``: the solver's methods as ``solve()`` takes them, with Table 1's cost."""

from __future__ import annotations

import argparse

from ...solvers import METHODS
from ...solvers.complexity import counted_ops, formula17
from ..tables import format_table

__all__ = ["run"]


def run(args: argparse.Namespace) -> int:
    """The ``methods`` subcommand: one row per method of :data:`jacobian_ik.solvers.METHODS`
    (its ``solve(method=...)`` identifier, the paper's equation, whether it takes alpha (eq 21)
    and a damping (eq 6), and the additions and multiplications of ``B`` from ``M`` at task
    dimension ``m``: formula 17 where Table 1 gives it, else counted on the scalar
    implementation). Returns 0."""
    m = int(args.m)
    rows = []
    for name, method in METHODS.items():
        try:
            adds, muls = formula17(name, m)
            source = "eq 17"
        except ValueError:
            adds, muls = counted_ops(name, m)
            source = "counted"
        rows.append(
            [
                name,
                method.label,
                f"eq {method.equation}",
                "yes" if method.uses_alpha else "no",
                "yes" if method.uses_damping else "no",
                str(adds),
                str(muls),
                source,
            ]
        )
    header = ["method", "paper", "equation", "alpha", "damping", "adds", "muls", "cost from"]
    print(f"B from M at m = {m} (Table 1; approx1/approx2 take alpha a1..a5 or a number):")
    print(format_table(header, rows))
    return 0
