"""``python -m jacobian_ik``: the ``jacobian-ik`` command line without its console script.

This folder is installed as the top of the import namespace, ``jacobian_ik`` (pyproject.toml's
``package-dir``), with no ``__init__.py``: ``jacobian_ik`` stays a namespace package that the
four mapped folders (``models/``, ``solvers/``, ``envs/``, ``train/``) fill.
"""

from __future__ import annotations

import sys


def run() -> int:
    """Run :func:`jacobian_ik.train.cli.main` on ``sys.argv`` and return its exit code.

    A missing optional extra is reported by the command that needs it (naming the extra); a
    missing dependency of the command line itself gives exit code 1 and one line on stderr.
    """
    try:
        from jacobian_ik.train.cli import main
    except ModuleNotFoundError as exc:  # a broken install, not an optional extra
        print(
            f"jacobian-ik: cannot start the command line: the module {exc.name!r} is missing; "
            'reinstall the package (python -m pip install "jacobian-ik[train]" for the '
            "training commands)",
            file=sys.stderr,
        )
        return 1
    return main()


if __name__ == "__main__":
    sys.exit(run())
