"""The one fixed-width text table of the command line."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

from ..models.atomic import atomic_path

__all__ = ["format_table", "is_numeric", "save_figure"]


def is_numeric(cell: object) -> bool:
    """Whether a cell reads as a number (its first word parses as a float)."""
    try:
        float(str(cell).split()[0])
    except (ValueError, IndexError):
        return False
    return True


def format_table(
    header: Sequence[str], rows: Sequence[Sequence[str]], align: str | None = None
) -> str:
    """Fixed-width text table: the header left-aligned, a dashed rule, then the rows.

    Args:
        header: Column titles.
        rows: Cells as strings, one sequence per row.
        align: One character per column, ``"<"`` (left) or ``">"`` (right); None aligns numeric
            cells right and text left.

    Returns:
        The table, lines joined by ``"\\n"``, columns separated by two spaces.
    """
    widths = [max(len(str(c)) for c in col) for col in zip(header, *rows)]
    out = ["  ".join(f"{h:<{w}}" for h, w in zip(header, widths))]
    out.append("  ".join("-" * w for w in widths))
    for row in rows:
        sides = align or "".join(">" if is_numeric(c) else "<" for c in row)
        out.append("  ".join(f"{c:{s}{w}}" for c, s, w in zip(row, sides, widths)))
    return "\n".join(out)


def save_figure(fig: Any, axes: Any, title: str, path: str, dpi: int) -> None:
    """Rotate the x labels of ``axes``, title, lay out and write ``fig`` to ``path``, close it."""
    import matplotlib.pyplot as plt

    for ax in axes:
        ax.tick_params(axis="x", rotation=45)
    fig.suptitle(title)
    fig.tight_layout()
    with atomic_path(path) as tmp:  # the format from the suffix as given (none: PNG)
        fig.savefig(tmp, dpi=dpi, format=Path(path).suffix.lstrip(".").lower() or "png")
    plt.close(fig)
