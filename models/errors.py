"""The package's exception hierarchy (one root class)."""

from __future__ import annotations

__all__ = ["InvalidInputError", "JacobianIKError"]


class JacobianIKError(Exception):
    """Root of every error raised by jacobian-ik."""


class InvalidInputError(JacobianIKError, ValueError):
    """A parameter has the wrong name, shape, range or value.

    It is also a :class:`ValueError`, so ``except ValueError`` catches it.
    """
