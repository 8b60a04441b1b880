"""Progress bars of the command line (tqdm, a base dependency): on stderr, and silent when
stderr is not a terminal (tqdm's ``disable=None``), so logs and pipes stay clean."""

from __future__ import annotations

from typing import Any

__all__ = ["progress_bar"]


def progress_bar(total: int, desc: str, unit: str = "step", enabled: bool = True) -> Any:
    """A tqdm bar of ``total`` steps (a context manager with ``update()``); a bar that shows
    nothing where stderr is not a terminal or ``enabled`` is False."""
    from tqdm import tqdm

    return tqdm(
        total=total, desc=desc, unit=unit, leave=False, dynamic_ncols=True,
        disable=None if enabled else True,
    )  # fmt: skip
