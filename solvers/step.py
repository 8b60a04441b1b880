"""Step rules: how the coefficient xi of ``dq = xi J^T B e`` is chosen.

With ``d = J^T B e`` (the joint direction) and ``u = J d = M B e`` (the first-order task motion
of a unit step), the rules are:

* ``step=None`` (full step): ``xi = min(s, xi*)``, where ``s`` is the method's natural scale
  (:meth:`Method.scale`: 1 for pinv/Levenberg/LM/mLM, ``2 alpha`` / ``4 alpha`` for the
  approximations, ``1 / tr M`` for the transpose) and ``xi* = <e, u> / |u|^2`` minimises the
  linearised error ``|e - xi u|``. For pinv ``xi = xi* = 1`` (a Newton step). When
  ``<e, u> <= 0`` the method points uphill and ``xi = 0``.
* ``step=h, step_space="joint"``: the joint step is bounded, ``|dq| = xi |d| <= h``.
* ``step=h, step_space="task"``: the predicted task motion is bounded, ``xi |u| <= h``.

In both bounded rules ``xi`` is also capped by ``xi*`` (never past the linearised goal).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..models import InvalidInputError
from ..models.checks import check_positive
from .direction import dot
from .rules import TINY

__all__ = ["STEP_SPACES", "Step", "check_step", "step_coefficient"]

STEP_SPACES = ("joint", "task")


def check_step(step: float | None, step_space: str) -> None:
    """Validate the step bound and its space, raising InvalidInputError."""
    if not isinstance(step_space, str) or step_space not in STEP_SPACES:
        raise InvalidInputError(
            f"unknown `step_space` {step_space!r}; known: {', '.join(STEP_SPACES)}"
        )
    if step is not None and (not np.isfinite(step) or step <= 0):
        raise InvalidInputError(f"`step` must be None or a positive number, got {step!r}")


@dataclass(frozen=True)
class Step:
    """The step rule of a solve, validated when made.

    Attributes:
        size: Bound on each step (None: the full step ``xi = min(scale, xi*)``).
        space: ``"task"`` (bound the predicted task motion ``|J dq|``) or ``"joint"`` (bound
            ``|dq|``).
    """

    size: float | None = None
    space: str = "task"

    def __post_init__(self) -> None:
        if self.size is not None:
            object.__setattr__(self, "size", check_positive("step", self.size, np.inf))
        check_step(self.size, self.space)

    @property
    def full(self) -> bool:
        """True for the full step (no step bound)."""
        return self.size is None

    def kernel_fields(self) -> dict[str, Any]:
        """This rule's part of the kernel's options: the bound (-1: the full step) and whether
        it bounds the joint step."""
        return {
            "step": -1.0 if self.size is None else self.size,
            "joint_step": self.space == "joint",
        }


def step_coefficient(
    e: np.ndarray,
    d: np.ndarray,
    u: np.ndarray,
    scale: np.ndarray | None,
    step: float | None,
    step_space: str,
) -> np.ndarray:
    """xi for each task.

    Args:
        e: Task errors ``(N, m)``.
        d: Joint directions ``J^T B e``, ``(N, n)``.
        u: Predicted task motions ``M B e``, ``(N, m)``.
        scale: The method's natural scale ``(N,)`` (needed for the full step only).
        step: Bound on the step, or None for the full step.
        step_space: ``"joint"`` or ``"task"``.

    Returns:
        ``xi`` of shape ``(N,)``, finite and non-negative.
    """
    eu = dot(e, u)
    uu = dot(u, u)
    xi_star = np.where((eu > 0) & (uu > TINY), eu / np.maximum(uu, TINY), 0.0)
    if step is None:
        assert scale is not None, "the full step needs the method's scale"
        return np.minimum(scale, xi_star)
    v = d if step_space == "joint" else u
    length = np.sqrt(dot(v, v))
    bound = np.where(length > TINY, step / np.maximum(length, TINY), 0.0)
    return np.minimum(bound, xi_star)
