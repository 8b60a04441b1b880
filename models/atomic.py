"""Atomic output files: a write either completes or leaves the previous file as it was.

Every file the package writes (the JSON of every command, ``config.json``, ``sweep.json``, the
figures, ``model.zip``, ``vecnormalize.pkl``, ``evaluations.npz``) goes through this module: the
bytes go to a temporary file in the target's own directory, which is flushed to disk
(``fsync``) and then renamed over the target with :func:`os.replace` (atomic on POSIX and
Windows within one file system). A failure midway (a full disk, ``ulimit -f``, Ctrl-C) removes
the temporary file and leaves the old target byte for byte.

It lives in :mod:`jacobian_ik.models`, the bottom of the dependency chain, so that every layer
(``solvers.paper.figures`` included) can use it.

>>> from jacobian_ik.models.atomic import atomic_write_json
>>> atomic_write_json("out.json", {"success": float("nan")})  # doctest: +SKIP
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import secrets
import shutil
import stat
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from .errors import InvalidInputError

__all__ = [
    "atomic_copy",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_json",
    "atomic_write_text",
    "json_safe",
]

StrPath = str | os.PathLike[str]


def _target(path: StrPath) -> Path:
    """The file really written: symlinks resolved (the link is kept, its target replaced);
    an existing target must be a regular file (replacing ``/dev/full`` or a FIFO is refused)."""
    target = Path(os.path.realpath(path))
    if target.exists() and not target.is_file():
        raise InvalidInputError(f"{str(path)!r} exists and is not a regular file")
    return target


def _fsync_dir(directory: Path) -> None:
    """Flush the rename to disk where the platform allows opening a directory."""
    with contextlib.suppress(OSError):
        fd = os.open(directory, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def _new_temp(target: Path) -> Path:
    """An empty, new temporary file beside ``target`` with its suffix (so writers that infer a
    format or append a suffix, such as matplotlib, NumPy and SB3, keep the name as given); its
    mode is the existing target's, or 0o666 less the umask."""
    while True:
        tmp = target.with_name(f".{target.name}.{secrets.token_hex(4)}.tmp{target.suffix}")
        try:
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        except FileExistsError:
            continue
        os.close(fd)
        with contextlib.suppress(OSError):
            os.chmod(tmp, stat.S_IMODE(target.stat().st_mode))
        return tmp


@contextlib.contextmanager
def atomic_path(path: StrPath) -> Iterator[Path]:
    """A temporary path to write instead of ``path``; moved over ``path`` when the block ends.

    For writers that take a file name (``fig.savefig(tmp)``, ``model.save(tmp)``,
    ``np.savez(tmp, ...)``). The temporary file exists (empty) when the block starts and has
    ``path``'s suffix. If the block raises, it is removed and ``path`` is left untouched.

    Args:
        path: The file to write [any path; a symlink's target is the file replaced].

    Yields:
        The temporary file's path, in ``path``'s directory.
    """
    target = _target(path)
    tmp = _new_temp(target)
    try:
        yield tmp
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    _fsync_dir(target.parent)


def atomic_write_bytes(path: StrPath, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically (see the module docstring)."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        f.write(data)


def atomic_write_text(path: StrPath, text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically (see the module docstring)."""
    atomic_write_bytes(path, text.encode(encoding))


def json_safe(value: Any) -> Any:
    """``value`` with what JSON cannot hold made standard: NaN and +-inf become None (null),
    NumPy scalars and arrays plain numbers and lists, tuples lists; other values unchanged."""
    if isinstance(value, dict):
        return {_key(k): json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_safe(v) for v in value]
    if hasattr(value, "tolist") and hasattr(value, "dtype"):  # a NumPy array or scalar
        return json_safe(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def _key(key: Any) -> Any:
    return key.item() if hasattr(key, "item") and hasattr(key, "dtype") else key


def atomic_write_json(
    path: StrPath, value: Any, indent: int | None = 2, default: Callable[[Any], Any] | None = None
) -> None:
    """Write ``value`` as standard JSON (a trailing newline) to ``path`` atomically.

    Non-finite numbers are written as ``null`` (:func:`json_safe`): JSON has no NaN, and
    ``json.dumps`` runs with ``allow_nan=False`` so nothing non-standard can be written.

    Args:
        path: The file to write.
        value: Dicts, lists, numbers, strings, booleans, None, NumPy values.
        indent: As :func:`json.dumps`.
        default: As :func:`json.dumps`, for other types (its results are made safe too).
    """
    hook = None if default is None else (lambda obj: json_safe(default(obj)))
    text = json.dumps(json_safe(value), indent=indent, default=hook, allow_nan=False)
    atomic_write_text(path, text + "\n")


def atomic_copy(src: StrPath, dst: StrPath) -> None:
    """Copy the file ``src`` to ``dst`` atomically (contents and permission bits)."""
    with atomic_path(dst) as tmp:
        shutil.copyfile(src, tmp)
        shutil.copymode(src, tmp)
