"""The selector env's observation vector and how to read it back (:class:`SelectLayout`)."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from ...models import InvalidInputError, Robot
from ..common.layout import joint_indices

__all__ = ["SelectLayout"]


class SelectLayout:
    """The selector observation and how to read it back (all entries float32, bounded).

    With ``k`` methods, ``m`` task coordinates, ``n_r`` revolute and ``n_l`` limited joints:

    =================  ============  ============================================================
    slice              size          content
    =================  ============  ============================================================
    ``direction``      m             ``e / |e|``
    ``log_error``      1             ``log10(|e| / tolerance)`` clipped to [-2, 6]
    ``diag``           m             ``diag(M) / tr M``
    ``offdiag``        m(m-1)/2      upper off-diagonal of ``M / tr M``
    ``log_trace``      1             ``log10(tr M)`` clipped to [-8, 8]
    ``cosine``         k             cosine between ``e`` and method k's predicted motion ``u_k``
    ``remaining``      k             ``|e - xi_k u_k| / |e|``, method k's linearised outcome
    ``uphill``         k             1 where ``<e, u_k> <= 0`` (method k would not move), else 0
    ``cos``, ``sin``   n_r each      of the revolute joints
    ``limited``        n_l           limited joints scaled to [-1, 1] over their range
    ``last_action``    k             one-hot of the previous action (zeros at the start)
    ``last_progress``  1             ``log(|e_prev| / |e|)`` of the previous step, clipped [-1, 1]
    ``no_progress``    1             1 if the previous step did not shorten the distance, else 0
    =================  ============  ============================================================

    The two flags repeat, as exact 0/1, what the ``cosine`` and ``last_progress`` signs say: a
    stalled step (an uphill method gets ``xi = 0``) leaves the rest of the observation unchanged,
    and without an unmistakable input a deterministic policy that chose the stalling method once
    chooses it forever.

    Everything is cheaper than the pseudo-inverse: ``M`` (which the pseudo-inverse needs too) and
    ``O(m^2)`` products per method; no inverse, determinant or eigenvalue.
    """

    def __init__(self, robot: Robot, k: int) -> None:
        m = robot.m
        self.rev, self.lim = joint_indices(robot)
        self.iu = np.triu_indices(m, 1)
        sizes = {
            "direction": m,
            "log_error": 1,
            "diag": m,
            "offdiag": len(self.iu[0]),
            "log_trace": 1,
            "cosine": k,
            "remaining": k,
            "uphill": k,
            "cos": self.rev.size,
            "sin": self.rev.size,
            "limited": self.lim.size,
            "last_action": k,
            "last_progress": 1,
            "no_progress": 1,
        }
        lows = {
            "log_error": -2.0,
            "diag": 0.0,
            "log_trace": -8.0,
            "remaining": 0.0,
            "uphill": 0.0,
            "no_progress": 0.0,
        }
        highs = {"log_error": 6.0, "log_trace": 8.0}
        self.slices: dict[str, slice] = {}
        low, high = [], []
        start = 0
        for name, size in sizes.items():
            self.slices[name] = slice(start, start + size)
            start += size
            low += [lows.get(name, -1.0)] * size
            high += [highs.get(name, 1.0)] * size
        self.size = start
        self.space = spaces.Box(
            np.array(low, dtype=np.float32), np.array(high, dtype=np.float32), dtype=np.float32
        )

    def size_of(self, name: str) -> int:
        """The number of entries of block ``name``."""
        block = self.slices[name]
        return block.stop - block.start

    def read(self, obs: Any, name: str) -> np.ndarray:
        """The block ``name`` of observation(s) ``(..., size)`` as float64."""
        arr = np.asarray(obs, dtype=float)
        if arr.shape[-1] != self.size:
            raise InvalidInputError(f"`obs` must have shape (..., {self.size}), got {arr.shape}")
        return arr[..., self.slices[name]]
