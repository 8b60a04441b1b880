"""The example arm files installed with the package (``models/examples/``).

>>> from jacobian_ik.models import example_arms, load
>>> arms = example_arms()
>>> robot = load(arms["panda"])                      # an MJCF file: its only site
>>> ur5e = load(arms["ur5e_urdf"], body="tool0")     # the URDF: a link names the end effector

The published source, convention and limits of each arm are in the documentation's "Example
arms" page (``docs/arms.md``).
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path

__all__ = ["EXAMPLE_SUFFIXES", "example_arms"]

#: The file types of the example arms and the suffix their key carries (MJCF: none).
EXAMPLE_SUFFIXES = {".xml": "", ".urdf": "_urdf"}


def example_arms() -> dict[str, Path]:
    """The installed example arm files, by name.

    The files ship as package data of :mod:`jacobian_ik.models`, so these paths work from any
    directory, in an editable install and from a wheel alike.

    Returns:
        A dict sorted by name: an MJCF file's stem (``"arm6"``, ``"panda"``, ``"ur5e"``, ...)
        or a URDF file's stem with ``"_urdf"`` appended (``"ur5e_urdf"``) -> its absolute path.
        Load an MJCF file with ``load(path)`` (each has one site) and the URDF file with
        ``load(path, body="tool0")``.
    """
    folder = resources.files(__name__.rpartition(".")[0]).joinpath("examples")
    found: dict[str, Path] = {}
    for entry in folder.iterdir():
        suffix = Path(entry.name).suffix.lower()
        if entry.is_file() and suffix in EXAMPLE_SUFFIXES:
            # a package installed from a folder or a wheel is on the file system: the
            # Traversable is a pathlib.Path (a zip import would need as_file and a copy)
            found[Path(entry.name).stem + EXAMPLE_SUFFIXES[suffix]] = Path(str(entry)).resolve()
    return dict(sorted(found.items()))
