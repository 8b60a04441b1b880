"""The checks of the ``jacobian-ik`` command line, each written once.

Every function here is either an argparse ``type=`` (it turns one string into a checked value or
raises :class:`argparse.ArgumentTypeError`, which argparse reports as a usage error) or a check of
the environment that a command runs before any work (it raises
:class:`jacobian_ik.models.InvalidInputError`, which :func:`jacobian_ik.train.cli.main` also reports
as a usage error). Nothing here writes: an output directory is only checked to be creatable; the
command creates it when it writes.

Output paths (writability is tried, not only asked: a temporary file is created and removed,
so ``/proc``, ``/sys`` or a read-only mount is refused here, not after the work):

* a file (``--json``, ``--plot``) may exist (it is replaced atomically, see
  :mod:`jacobian_ik.models.atomic`; it must then be a regular file, so ``/dev/full`` is refused)
  or not; its directory must exist and be writable (a missing directory is refused, not created);
* a directory (``--out``, ``--video``) may exist or not; a missing one is created with its parents
  by :func:`prepare_dir`, which each command calls after its other checks and before any work,
  so the nearest existing ancestor must be a writable directory.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import math
import os
import sys
import tempfile
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TypeVar

from ..models import InvalidInputError

__all__ = [
    "MAX_EVAL_EPISODES",
    "MAX_N_ENVS",
    "MAX_SEED",
    "MAX_TASK_DIM",
    "before_work",
    "bounded_int",
    "check",
    "existing_file",
    "finite_float",
    "gl_problem",
    "method_names",
    "model_file",
    "model_path",
    "nonnegative_int",
    "plot_file",
    "positive_float",
    "positive_int",
    "prepare_dir",
    "require",
    "seed",
    "tolerance_arg",
    "writable_dir",
    "writable_file",
]

#: The largest seed: NumPy's legacy ``np.random.seed`` (which SB3 calls) takes 0 .. 2**32 - 1.
MAX_SEED = 2**32 - 1

#: The largest task dimension m of an arm the package solves: a full pose (3 position and 3
#: rotation rows, ``load(path, task="pose")``). ``methods --m`` takes 1 .. this (a test holds it
#: to the registry and the MJCF pose task).
MAX_TASK_DIM = 6

#: The most parallel training envs of ``train`` and ``sweep`` (each PPO rollout holds
#: 256 x n_envs steps in one process; 8 is the default).
MAX_N_ENVS = 1024

#: The most validation tasks of ``train`` and ``sweep`` (run at once, as one batch).
MAX_EVAL_EPISODES = 1_000_000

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


def bounded_int(low: int, high: int) -> Callable[[str], int]:
    """An argparse type: an integer in ``[low, high]``."""

    def parse(text: str) -> int:
        value = _int(text)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be in {low} .. {high}, got {value}")
        return value

    parse.__name__ = f"int_{low}_{high}"
    return parse


def method_names(text: str) -> str:
    """An action set: distinct names of :data:`jacobian_ik.solvers.METHODS`, comma-separated
    (``transpose,mlm``); returned as given, without spaces."""
    names = [name.strip() for name in text.split(",")]
    if not all(names):
        raise argparse.ArgumentTypeError(
            f"expected method names separated by commas (e.g. transpose,mlm), got {text!r}"
        )
    from ..solvers import METHODS  # only now: importing the solvers is not free

    unknown = [name for name in names if name not in METHODS]
    if unknown:
        raise argparse.ArgumentTypeError(
            f"unknown method {unknown[0]!r}; known: {', '.join(METHODS)}"
        )
    if len(set(names)) != len(names):
        raise argparse.ArgumentTypeError(f"a method is named twice in {text!r}")
    return ",".join(names)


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
    """``directory`` is a directory where a file can really be created (tried: a temporary
    file is created and removed; ``os.access`` alone says yes to root under ``/proc``)."""
    if not directory.is_dir():
        raise argparse.ArgumentTypeError(f"{what} {str(directory)!r} is not a directory")
    if not os.access(directory, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{what} {str(directory)!r} is not writable")
    try:
        fd, probe = tempfile.mkstemp(dir=directory, prefix=".jacobian-ik-probe-")
    except OSError as exc:
        raise argparse.ArgumentTypeError(
            f"{what} {str(directory)!r} is not writable (creating a file there: "
            f"{exc.strerror or exc})"
        ) from None
    os.close(fd)
    os.unlink(probe)


def _nonempty(text: str) -> Path:
    if not text:
        raise argparse.ArgumentTypeError("expected a path, got ''")
    return Path(text)


def writable_file(text: str) -> str:
    """A file path that can be written: not a directory, in an existing writable directory."""
    path = _nonempty(text)
    if text.endswith(("/", os.sep)) or path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a directory, expected a file name")
    if path.exists() and not path.is_file():
        raise argparse.ArgumentTypeError(f"{text!r} exists and is not a regular file")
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


def prepare_dir(option: str, text: str) -> Path:
    """Create the output directory ``text`` of ``option`` (with its parents) and check a file can
    be created in it; for a command to call after its other checks, before any work.

    Raises:
        InvalidInputError: naming ``option``, if the directory cannot be created or written.
    """
    path = Path(check(option, writable_dir, text))
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InvalidInputError(
            f"argument {option}: cannot create {text!r} ({exc.strerror or exc})"
        ) from None
    check(option, writable_dir, text)
    return path


@contextlib.contextmanager
def before_work() -> Iterator[None]:
    """The checks of a command before its work: a ``ValueError`` they raise (a library check of
    an argument's value) is reported as a usage error (exit 2), as an ``InvalidInputError``."""
    try:
        yield
    except InvalidInputError:
        raise
    except ValueError as exc:
        raise InvalidInputError(str(exc)) from exc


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
        from ..envs.common.rendering import has_display  # imports mujoco, which reads MUJOCO_GL
    except RuntimeError as exc:
        return f"MuJoCo cannot load its OpenGL backend ({exc}); set MUJOCO_GL=egl"
    if os.environ.get("MUJOCO_GL") or has_display() or not sys.platform.startswith("linux"):
        return None
    return (
        "rendering needs an OpenGL backend: MUJOCO_GL is unset and there is no display; "
        "set MUJOCO_GL=egl (or MUJOCO_GL=osmesa)"
    )
