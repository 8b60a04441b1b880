"""Argument checks shared by every layer: real, finite, bounded arrays with a named parameter.

The package's error contract: a bad argument raises :class:`InvalidInputError` (a ``ValueError``)
or ``TypeError`` naming the parameter, what was expected and what was given, before anything
changes.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .errors import InvalidInputError

__all__ = ["MAX_ABS", "real_array"]

#: Bound on the magnitude of joint values [rad, m] and task coordinates [m, rad] accepted anywhere:
#: far beyond any robot, and small enough that nothing downstream overflows (a joint sum, a
#: squared error, a damping |e|^2 / 2 all stay finite). Larger values are rejected, not reduced.
MAX_ABS = 1e9


def real_array(value: ArrayLike, name: str) -> np.ndarray:
    """``value`` as a float array whose entries are real, finite and at most :data:`MAX_ABS`.

    Raises:
        TypeError: complex, boolean, string or object entries.
        InvalidInputError: NaN, inf or an entry beyond ``MAX_ABS``.
    """
    arr = np.asarray(value)
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"`{name}` must hold real numbers, got dtype {arr.dtype} ({value!r:.80})")
    arr = arr.astype(float, copy=False)
    if not (np.abs(arr) <= MAX_ABS).all():
        what = "finite" if not np.isfinite(arr).all() else f"within +-{MAX_ABS:g}"
        bad = arr[~(np.abs(arr) <= MAX_ABS)].ravel()[:3]
        raise InvalidInputError(f"`{name}` must be {what}, got entries {bad.tolist()}")
    return arr
