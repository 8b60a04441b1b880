"""A competing CPU-bound load for the benchmarks' ``--load`` option."""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["competing"]


def _busy(stop: Any) -> None:
    x = 0
    while not stop.is_set():
        x += 1


@contextmanager
def competing(processes: int) -> Iterator[None]:
    """Run ``processes`` busy loops (other processes) for the duration of the block."""
    stop = mp.Event()
    busy = [mp.Process(target=_busy, args=(stop,)) for _ in range(processes)]
    for p in busy:
        p.start()
    try:
        yield
    finally:
        stop.set()
        for p in busy:
            p.join()
