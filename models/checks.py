"""Argument checks shared by every layer: real, finite, bounded arrays with a named parameter.

The package's error contract: a bad argument raises :class:`InvalidInputError` (a ``ValueError``)
or ``TypeError`` naming the parameter, what was expected and what was given, before anything
changes. The models, the solver and the envs all check arrays through this module.
"""

from __future__ import annotations

from numbers import Integral, Real
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .errors import InvalidInputError

__all__ = [
    "MAX_ABS",
    "MAX_LENGTH",
    "check_bool",
    "check_int",
    "check_positive",
    "check_real",
    "real_array",
    "real_values",
]

#: Bound on the magnitude of joint values [rad, m] and task coordinates [m, rad] accepted anywhere:
#: far beyond any robot, and small enough that nothing downstream overflows (a joint sum, a
#: squared error, a damping |e|^2 / 2 all stay finite). Larger values are rejected, not reduced.
MAX_ABS = 1e9

#: Bound on a length read from a robot model [m] (a body, joint or site position, a slide
#: joint's range or reference): a thousand kilometres, far beyond any arm, so that a chain of
#: such links keeps its task coordinates well within :data:`MAX_ABS`. A model with a longer
#: one is refused at load.
MAX_LENGTH = 1e6

#: Array kinds accepted as real numbers: signed, unsigned integers and floats.
_REAL_KINDS = "iuf"

_KIND_NAMES = {"b": "bool", "c": "complex", "U": "str", "S": "bytes", "O": "object"}


def real_values(value: ArrayLike, name: str) -> np.ndarray:
    """``value`` as a float array if it holds real numbers (no bound or finiteness check).

    Raises:
        InvalidInputError: complex, boolean, string or object entries, or a ragged sequence.
    """
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):  # ragged nested sequences
        raise InvalidInputError(
            f"`{name}` must be an array of real numbers, got {value!r:.80}"
        ) from None
    if arr.dtype.kind not in _REAL_KINDS:
        kind = _KIND_NAMES.get(arr.dtype.kind, str(arr.dtype))
        raise InvalidInputError(
            f"`{name}` must hold real numbers, got {kind} values ({value!r:.80})"
        )
    return arr.astype(float, copy=False)


def real_array(value: ArrayLike, name: str, bound: float = MAX_ABS) -> np.ndarray:
    """:func:`real_values` whose entries are finite and at most ``bound`` in magnitude.

    Raises:
        InvalidInputError: non-real entries, a ragged sequence, NaN, inf or an entry beyond
            ``bound``.
    """
    arr = real_values(value, name)
    if not (np.abs(arr) <= bound).all():
        what = "finite" if not np.isfinite(arr).all() else f"within +-{bound:g}"
        bad = arr[~(np.abs(arr) <= bound)].ravel()[:3]
        raise InvalidInputError(f"`{name}` must be {what}, got entries {bad.tolist()}")
    return arr


def check_real(name: str, value: Any, expected: str = "a real number") -> float:
    """A real scalar (int or float, numpy or not; not bool, str or complex) as a float."""
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if isinstance(value, bool | np.bool_) or not isinstance(value, Real):
        raise InvalidInputError(f"`{name}` must be {expected}, got {value!r}")
    return float(value)


def check_positive(name: str, value: Any, high: float = MAX_ABS) -> float:
    """A finite number in ``(0, high]`` as a float, else InvalidInputError."""
    if type(value) is float and 0.0 < value < np.inf and value <= high:  # (the common case)
        return value
    expected = "a positive number" + ("" if high == np.inf else f" <= {high:g}")
    out = check_real(name, value, expected)
    if not (np.isfinite(out) and 0 < out <= high):
        raise InvalidInputError(f"`{name}` must be {expected}, got {value!r}")
    return out


def check_int(name: str, value: Any, low: int, high: int | None = None) -> int:
    """An integer (not bool, not float) in ``[low, high]`` as an int, else InvalidInputError."""
    if type(value) is int and value >= low and (high is None or value <= high):  # (common case)
        return value
    span = f">= {low}" if high is None else f"in [{low}, {high}]"
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value[()]
    if isinstance(value, bool | np.bool_) or not isinstance(value, Integral):
        raise InvalidInputError(f"`{name}` must be an integer {span}, got {value!r}")
    out = int(value)
    if out < low or (high is not None and out > high):
        raise InvalidInputError(f"`{name}` must be an integer {span}, got {value!r}")
    return out


def check_bool(name: str, value: Any) -> bool:
    """``value`` if it is a bool (Python or numpy), else InvalidInputError."""
    if not isinstance(value, bool | np.bool_):
        raise InvalidInputError(f"`{name}` must be True or False, got {value!r}")
    return bool(value)
