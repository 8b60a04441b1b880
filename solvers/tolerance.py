"""The convergence test of a solve: the norm test ``|e| <= tol`` or the parts test."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..models import InvalidInputError
from ..models.checks import check_positive

__all__ = ["DEFAULT_TOL", "Tolerance"]

#: ``tol``'s default: ``|e| <= 1e-6`` in task units.
DEFAULT_TOL = 1e-6


@dataclass(frozen=True, init=False)
class Tolerance:
    """When a task has converged, validated when made: either the norm test (``tol``) or the
    parts test (``tol_pos``/``tol_rot``), not both.

    Attributes:
        tol: Bound on ``|e|`` (Euclidean norm over all task coordinates; default 1e-6); with
            the parts test, the bound of a part not given.
        tol_pos: The parts test's bound on the norm of the position rows of e [m], or None.
        tol_rot: Its bound on the norm of the rotation rows (a pose's rotation vector, or a
            planar angle) [rad], or None.
    """

    tol: float
    tol_pos: float | None
    tol_rot: float | None

    def __init__(
        self, tol: float | None = None, tol_pos: float | None = None, tol_rot: float | None = None
    ) -> None:
        parts = tol_pos is not None or tol_rot is not None
        if parts and tol is not None:
            raise InvalidInputError(
                "give `tol` (a bound on |e|) or `tol_pos`/`tol_rot` (bounds on the position and "
                "rotation parts of e), not both"
            )
        object.__setattr__(
            self, "tol", DEFAULT_TOL if tol is None else check_positive("tol", tol, math.inf)
        )
        for name, value in (("tol_pos", tol_pos), ("tol_rot", tol_rot)):
            bound = None if value is None else check_positive(name, value, math.inf)
            object.__setattr__(self, name, bound)

    @property
    def test(self) -> str:
        """The convergence test: ``"norm"`` (``|e| <= tol``) or ``"parts"`` (the position rows
        within ``tol_pos`` and the rotation rows within ``tol_rot``)."""
        return "norm" if self.tol_pos is None and self.tol_rot is None else "parts"

    def part_tolerances(self) -> tuple[float, float]:
        """``(tol_pos, tol_rot)`` of the parts test, a part not given bounded by ``tol``."""
        pos = self.tol if self.tol_pos is None else self.tol_pos
        rot = self.tol if self.tol_rot is None else self.tol_rot
        return pos, rot

    def kernel_fields(self) -> dict[str, Any]:
        """This test's part of the kernel's options (``tol_pos`` -1: the norm test)."""
        if self.test == "norm":
            return {"tol": self.tol, "tol_pos": -1.0, "tol_rot": -1.0}
        pos, rot = self.part_tolerances()
        return {"tol": self.tol, "tol_pos": pos, "tol_rot": rot}
