"""A training run's directory: its config, model, versions, command, finished marker and
portable copy.

``jacobian-ik train``, ``train-reach``, the sweep and the reach grid all write a run as
:class:`RunDir` lays it out:

* ``config.json``: the run's config (everything needed to rebuild the env and repeat the run),
  with ``command`` (the command line that repeats it) and ``versions`` (:func:`versions`);
* ``model.zip``: the kept snapshot (the best validated one; the final one when no validation ran),
  ``final_model.zip``: the policy at the end of training;
* ``best_model.zip`` while training (renamed to ``model.zip`` at the end).

A run is *finished* when its ``config.json`` and ``model.zip`` exist (:meth:`RunDir.finished`);
the sweeps skip finished runs, so rerunning one resumes it. :func:`copy_portable` copies a model
without the training machine's paths (for shipping it).

This module imports nothing of train/ and nothing heavy at import time: the command line reads
:func:`package_version` from here.
"""

from __future__ import annotations

import json
import os
import sys
import time
from collections.abc import Callable
from dataclasses import asdict, is_dataclass
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

from ..models.atomic import atomic_copy, atomic_path, atomic_write_json

__all__ = [
    "AGENTS_DIR",
    "CONFIG_FILE",
    "MODEL_FILE",
    "RunDir",
    "copy_portable",
    "learn",
    "package_version",
    "single_threaded",
    "tensorboard_dir",
    "versions",
]

#: The package folder of the shipped trained agents, portable copies of runs (selectors
#: ``<robot>/``, reach agents ``reach-<robot>/``; ``jacobian-ik ship`` writes them).
AGENTS_DIR = "agents"

#: The files of a run directory.
CONFIG_FILE, MODEL_FILE, FINAL_FILE, BEST_FILE = (
    "config.json",
    "model.zip",
    "final_model.zip",
    "best_model.zip",
)


def package_version() -> str:
    """The installed distribution's version (``jacobian-ik --version`` prints it); ``0+unknown``
    when imported from a source tree that was never installed."""
    try:
        return version("jacobian-ik")
    except PackageNotFoundError:
        return "0+unknown"


def versions() -> dict[str, str]:
    """The versions a run records: this package (:func:`package_version`), Python, NumPy,
    Gymnasium, Stable-Baselines3, PyTorch."""
    import gymnasium
    import numpy
    import stable_baselines3
    import torch

    return {
        "jacobian_ik": package_version(),
        "python": sys.version.split()[0],
        "numpy": numpy.__version__,
        "gymnasium": gymnasium.__version__,
        "stable_baselines3": stable_baselines3.__version__,
        "torch": torch.__version__,
    }


def tensorboard_dir(out: Path) -> str | None:
    """``out/tb`` when tensorboard is installed, else None (no logging)."""
    try:
        import tensorboard  # noqa: F401
    except ImportError:
        return None
    return str(out / "tb")


def single_threaded() -> None:
    """Run ``torch`` on one thread (with two threads and another process on the other core,
    PPO's update became 15-35x slower on a two-core machine)."""
    import torch

    torch.set_num_threads(1)


def learn(model: Any, timesteps: int, callback: Any, progress_bar: bool) -> float:
    """``model.learn``; returns the seconds it took (rounded to 0.1 s)."""
    start = time.perf_counter()
    model.learn(timesteps, callback=callback, progress_bar=progress_bar)
    return round(time.perf_counter() - start, 1)


def copy_portable(src: str | Path, dst: str | Path) -> None:
    """Copy an SB3 ``model.zip`` to ``dst`` without the machine's paths: the saved
    ``tensorboard_log`` (an absolute log directory of the training machine) becomes null; every
    other member, the weights included, is copied byte for byte. For shipping a trained model."""
    import re
    import zipfile

    with atomic_path(dst) as tmp, zipfile.ZipFile(src) as zin:
        with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as zout:
            for info in zin.infolist():
                data = zin.read(info.filename)
                if info.filename == "data":
                    data = re.sub(rb'"tensorboard_log": "[^"]*"', b'"tensorboard_log": null', data)
                zout.writestr(info, data)


class RunDir:
    """The directory of one training run (see the module docstring).

    Args:
        path: The directory (created by :meth:`prepare`).
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    @property
    def config_path(self) -> Path:
        return self.path / CONFIG_FILE

    @property
    def model_path(self) -> Path:
        return self.path / MODEL_FILE

    @property
    def final_path(self) -> Path:
        return self.path / FINAL_FILE

    def prepare(self) -> RunDir:
        """Create the directory (with its parents); returns self."""
        self.path.mkdir(parents=True, exist_ok=True)
        return self

    def save_models(self, model: Any, also: Callable[[Path, Path], None] | None = None) -> bool:
        """Write ``final_model.zip``; the best snapshot (``best_model.zip``, renamed: atomic)
        becomes ``model.zip``, or, when no validation ran, a copy of the final one.

        Args:
            model: The SB3 model at the end of training.
            also: Called as ``also(final_model_path, model_path)`` after a copy of the final
                model (to copy what belongs beside it, e.g. its normaliser).

        Returns:
            Whether a validated snapshot became ``model.zip``.
        """
        with atomic_path(self.final_path) as tmp:
            model.save(str(tmp))
        best = self.path / BEST_FILE
        if best.is_file():
            os.replace(best, self.model_path)
            return True
        atomic_copy(self.final_path, self.model_path)
        if also is not None:
            also(self.final_path, self.model_path)
        return False

    def write_config(self, config: Any) -> Path:
        """Write ``config.json`` (a dataclass or a dict), atomically; non-JSON values as text."""
        data = asdict(config) if is_dataclass(config) and not isinstance(config, type) else config
        atomic_write_json(self.config_path, data, default=str)
        return self.config_path

    def read_config(self) -> dict[str, Any] | None:
        """The run's ``config.json``, or None if there is none."""
        if not self.config_path.is_file():
            return None
        config = json.loads(self.config_path.read_text())
        return config if isinstance(config, dict) else None

    def finished(self, *also: str) -> dict[str, Any] | None:
        """The run's config if it finished (its ``config.json``, ``model.zip`` and the files
        named in ``also`` exist), else None."""
        needed = (self.model_path, *(self.path / name for name in also))
        if not all(path.is_file() for path in needed):
            return None
        return self.read_config()
