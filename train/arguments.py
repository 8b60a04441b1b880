"""The checks of the ``jacobian-ik`` command line, each written once.

Every function here is either an argparse ``type=`` (it turns one string into a checked value or
raises :class:`argparse.ArgumentTypeError`, which argparse reports as a usage error) or a check of
the environment that a command runs before any work (it raises
:class:`jacobian_ik.models.InvalidInputError`, which :func:`jacobian_ik.train.cli.main` also reports
as a usage error). Nothing here writes: an output directory is only checked to be creatable; the
command creates it when it writes.

Output paths:

* a file (``--json``, ``--plot``) may exist (it is overwritten) or not; its directory must exist
  and be writable (a missing directory is refused, not created);
* a directory (``--out``, ``--video``) may exist or not; a missing one is created with its parents
  when the command writes, so the nearest existing ancestor must be a writable directory.
"""

from __future__ import annotations

import argparse
import importlib.util
import math
import os
import sys
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

from ..models import InvalidInputError

__all__ = [
    "MAX_SEED",
    "check",
    "existing_file",
    "finite_float",
    "gl_problem",
    "model_file",
    "model_path",
    "nonnegative_int",
    "plot_file",
    "positive_float",
    "positive_int",
    "require",
    "seed",
    "tolerance_arg",
    "writable_dir",
    "writable_file",
]

#: The largest seed: NumPy's legacy ``np.random.seed`` (which SB3 calls) takes 0 .. 2**32 - 1.
MAX_SEED = 2**32 - 1

T = TypeVar("T")


def _int(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def positive_int(text: str) -> int:
    """An integer >= 1 (episodes, timesteps, envs, evaluation frequency and episodes)."""
    value = _int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def nonnegative_int(text: str) -> int:
    """An integer >= 0."""
    value = _int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {value}")
    return value


def seed(text: str) -> int:
    """A seed: an integer in [0, :data:`MAX_SEED`]."""
    value = nonnegative_int(text)
    if value > MAX_SEED:
        raise argparse.ArgumentTypeError(f"must be <= 2**32 - 1 = {MAX_SEED}, got {value}")
    return value


def finite_float(text: str) -> float:
    """A finite number (``nan``, ``inf`` and non-numbers refused)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = finite_float(text)
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return value


def tolerance_arg(text: str) -> str | float:
    """A reach tolerance: ``rl``, ``ik`` or a positive finite number."""
    return text if text in ("rl", "ik") else positive_float(text)


def _check_writable_dir(directory: Path, what: str) -> None:
    if not directory.is_dir():
        raise argparse.ArgumentTypeError(f"{what} {str(directory)!r} is not a directory")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{what} {str(directory)!r} is not writable")


def _nonempty(text: str) -> Path:
    if not text:
        raise argparse.ArgumentTypeError("expected a path, got ''")
    return Path(text)


def writable_file(text: str) -> str:
    """A file path that can be written: not a directory, in an existing writable directory."""
    path = _nonempty(text)
    if text.endswith(("/", os.sep)) or path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a directory, expected a file name")
    if path.exists() and not os.access(path, os.W_OK):
        raise argparse.ArgumentTypeError(f"{text!r} is not writable")
    parent = path.parent
    if not parent.exists():
        raise argparse.ArgumentTypeError(
            f"the directory {str(parent)!r} of {text!r} does not exist (it is not created)"
        )
    _check_writable_dir(parent, "the parent")
    return text


def writable_dir(text: str) -> str:
    """A directory that exists and is writable, or can be created (with its parents)."""
    path = _nonempty(text)
    if path.exists():
        _check_writable_dir(path, "the output")
        return text
    ancestor = path.parent
    while not ancestor.exists():
        ancestor = ancestor.parent
    _check_writable_dir(ancestor, f"{text!r} cannot be created:")
    return text


def plot_file(text: str) -> str:
    """A :func:`writable_file` whose suffix is an image format matplotlib writes (none = PNG)."""
    path = writable_file(text)
    if importlib.util.find_spec("matplotlib") is None:
        raise argparse.ArgumentTypeError('needs matplotlib: pip install "jacobian-ik[plot]"')
    from matplotlib.backend_bases import FigureCanvasBase

    formats = FigureCanvasBase.get_supported_filetypes()
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix and suffix not in formats:
        raise argparse.ArgumentTypeError(
            f"{text!r}: unknown image format {suffix!r}; known: {', '.join(sorted(formats))}"
        )
    return path


def _sb3_zip(path: Path, text: str) -> None:
    if not zipfile.is_zipfile(path):
        raise argparse.ArgumentTypeError(f"{text!r} is not a saved SB3 model (not a zip archive)")
    with zipfile.ZipFile(path) as archive:
        if "data" not in archive.namelist():
            raise argparse.ArgumentTypeError(
                f"{text!r} is not a saved SB3 model (a zip without SB3's 'data' entry)"
            )


def existing_file(text: str) -> str:
    """An existing file (its content is checked by whatever reads it)."""
    path = _nonempty(text)
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"{text!r} is not a file")
    return text


def model_file(text: str) -> str:
    """An existing Stable-Baselines3 model file (a zip archive with SB3's ``data`` entry)."""
    path = _nonempty(text)
    if not path.is_file():
        raise argparse.ArgumentTypeError(f"{text!r} is not a file")
    _sb3_zip(path, text)
    return text


def model_path(text: str) -> str:
    """A model file (:func:`model_file`) or a directory of seeds (``*/model.zip``, as
    ``jacobian-ik sweep`` writes ``DIR/<robot>``), each one checked."""
    path = _nonempty(text)
    if path.is_dir():
        found = sorted(path.glob("*/model.zip"))
        if not found:
            raise argparse.ArgumentTypeError(f"{text!r} holds no */model.zip (a sweep's robot dir)")
        for item in found:
            _sb3_zip(item, str(item))
        return text
    return model_file(text)


def check(option: str, kind: Callable[[str], T], text: str) -> T:
    """``kind(text)`` outside argparse: its ArgumentTypeError as InvalidInputError, worded as
    argparse words it (``argument --out: ...``)."""
    try:
        return kind(text)
    except argparse.ArgumentTypeError as exc:
        raise InvalidInputError(f"argument {option}: {exc}") from None


def require(module: str, option: str, extra: str) -> None:
    """Raise InvalidInputError naming the install command when ``module`` is not installed."""
    if importlib.util.find_spec(module) is None:
        raise InvalidInputError(
            f'{option} needs {module}, which is not installed: pip install "jacobian-ik[{extra}]"'
        )


def gl_problem() -> str | None:
    """Why MuJoCo cannot render offscreen here, or None.

    Detected without rendering: a ``MUJOCO_GL`` value that ``import mujoco`` rejects, or
    ``MUJOCO_GL`` unset on Linux with no display (GLFW would fail). Whether a renderer can really
    be created is for the caller to try once.
    """
    try:
        from ..envs.rendering import has_display  # imports mujoco, which reads MUJOCO_GL
    except RuntimeError as exc:
        return f"MuJoCo cannot load its OpenGL backend ({exc}); set MUJOCO_GL=egl"
    if os.environ.get("MUJOCO_GL") or has_display() or not sys.platform.startswith("linux"):
        return None
    return (
        "rendering needs an OpenGL backend: MUJOCO_GL is unset and there is no display; "
        "set MUJOCO_GL=egl (or MUJOCO_GL=osmesa)"
    )
