"""The env engine choice and the constants both env families share.

``engine="auto"`` runs an env's compiled kernel where it applies, ``"numba"`` always (refused,
naming what keeps it from running, where it does not apply) and ``"numpy"`` never (the numpy
code is the reference the tests hold each kernel to).
"""

from __future__ import annotations

from collections.abc import Sequence

from ...models import InvalidInputError
from ...solvers import ENGINES  # ``engine`` values of every env: those of solve()
from .checks import check_choice

__all__ = ["ENGINES", "MAX_ENVS", "RESET_OPTIONS", "VECTOR_RESET_OPTIONS", "use_kernel"]


#: The keys ``reset(options=...)`` of a single env accepts.
RESET_OPTIONS = ("q0", "goal")

#: The keys ``reset(options=...)`` of a vector env accepts.
VECTOR_RESET_OPTIONS = (*RESET_OPTIONS, "reset_mask")

#: Largest accepted ``num_envs``.
MAX_ENVS = 10_000_000


def use_kernel(engine: object, missing: Sequence[str], refusal: str) -> bool:
    """Whether an env runs its compiled kernel.

    Args:
        engine: The env's ``engine`` (checked against :data:`ENGINES`).
        missing: What keeps the kernel from running this env (empty: it applies).
        refusal: The InvalidInputError message for ``engine="numba"`` with ``missing``.

    Returns:
        True for ``"auto"`` and ``"numba"`` when nothing is missing; False for ``"numpy"`` and
        for ``"auto"`` when something is.
    """
    check_choice("engine", engine, ENGINES)
    if engine == "numpy":
        return False
    if missing and engine == "numba":
        raise InvalidInputError(refusal)
    return not missing
