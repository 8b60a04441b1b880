"""The selector env's observation vectors and how to read them back: the robot's
(:class:`SelectLayout`, ``observation="robot"``) and the robot-agnostic one
(:class:`AgnosticLayout`, ``observation="agnostic"``)."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces

from ...models import InvalidInputError, Robot
from ..common.layout import joint_indices

__all__ = ["OBSERVATIONS", "AgnosticLayout", "SelectLayout", "select_layout"]

#: The selector's ``observation`` values: the robot's layout (the default) and the agnostic one.
OBSERVATIONS = ("robot", "agnostic")


class _Blocks:
    """Named float32 blocks laid end to end (the shared part of the selector's layouts)."""

    slices: dict[str, slice]
    size: int
    space: spaces.Box

    def _build(
        self, sizes: dict[str, int], lows: dict[str, float], highs: dict[str, float]
    ) -> None:
        """Lay out ``sizes`` in order; bounds ``lows``/``highs`` per block (default [-1, 1])."""
        self.slices = {}
        low: list[float] = []
        high: list[float] = []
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


class SelectLayout(_Blocks):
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

    The base of :class:`AgnosticLayout` (the same interface; a subclass lays out other blocks).
    """

    def __init__(self, robot: Robot, k: int) -> None:
        self._lay_out(robot, k)

    def _lay_out(self, robot: Robot, k: int) -> None:
        """Name, size and bounds of every block (and the index arrays the kernel reads)."""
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
        self._build(sizes, lows, {"log_error": 6.0, "log_trace": 8.0})


class AgnosticLayout(SelectLayout):
    """The robot-agnostic selector observation (``observation="agnostic"``): its size depends
    only on the number ``k`` of methods (``7 + 5 k``, 17 for the default pair), never on the
    arm's joints ``n``, task rows ``m`` or size [m]; all entries float32, bounded.

    =================  ====  ==================================================================
    slice              size  content
    =================  ====  ==================================================================
    ``log_error``      1     ``log10(|e| / tolerance)`` clipped to [-2, 6]
    ``last_progress``  1     ``log(|e_prev| / |e|)`` of the previous step, clipped [-1, 1]
    ``trend``          1     its running mean ``p <- (3 p + last_progress) / 4`` (0 at the
                             start): the progress of about the last four steps, in [-1, 1]
    ``no_progress``    1     1 if the previous step did not shorten the distance, else 0
    ``iteration``      1     ``t / T``, the fraction of the iteration budget used, in [0, 1]
    ``at_limit``       1     fraction of the limited joints within ``LIMIT_ATOL`` of a limit
                             (0 on an arm without limits)
    ``limit_margin``   1     ``min_j 2 min(q_j - lo_j, hi_j - q_j) / (hi_j - lo_j)`` over the
                             limited joints, in [0, 1] (1 on an arm without limits)
    ``cosine``         k     cosine between ``e`` and method k's predicted motion ``u_k``
    ``remaining``      k     ``|e - xi_k u_k| / |e|``, method k's linearised outcome, in [0, 1]
    ``uphill``         k     1 where ``<e, u_k> <= 0`` (method k would not move), else 0
    ``joint_share``    k     ``|xi_k d_k| / sum_j |xi_j d_j|``: method k's share of the joint
                             motion the methods' steps would make (0 where none moves)
    ``last_action``    k     one-hot of the previous action (zeros at the start)
    =================  ====  ==================================================================

    Every entry is a ratio of lengths of one kind or a count, so none has a unit: an arm
    scaled by ``s`` (lengths, goals, step bound and tolerance alike) on a position task gives
    the same observations (to rounding). ``T`` is the env's ``horizon``, by default the robot's
    iteration budget (``max_episode_steps`` of :data:`jacobian_ik.envs.SELECT_DEFAULTS`, where
    its per-robot id truncates). The two flags are those of
    :class:`SelectLayout` (a stalled step leaves the rest of the observation nearly unchanged).

    A :class:`SelectLayout` (its interface: ``slices``, ``space``, ``read``; what the gates and
    the distillation take) with other blocks.
    """

    def _lay_out(self, robot: Robot, k: int) -> None:
        #: Indices of the limited joints (``at_limit``, ``limit_margin``); no joint is encoded.
        self.lim = np.flatnonzero(robot.limited)
        self.rev = np.zeros(0, dtype=np.int64)
        self.iu = (np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64))
        sizes = {
            "log_error": 1,
            "last_progress": 1,
            "trend": 1,
            "no_progress": 1,
            "iteration": 1,
            "at_limit": 1,
            "limit_margin": 1,
            "cosine": k,
            "remaining": k,
            "uphill": k,
            "joint_share": k,
            "last_action": k,
        }
        lows = dict.fromkeys(
            ("no_progress", "iteration", "at_limit", "limit_margin", "remaining", "uphill"), 0.0
        )
        lows.update(log_error=-2.0, joint_share=0.0, last_action=0.0)
        self._build(sizes, lows, {"log_error": 6.0})


def select_layout(robot: Robot, k: int, observation: str) -> SelectLayout:
    """The layout of ``observation`` (:data:`OBSERVATIONS`) for ``robot`` with ``k`` methods."""
    return AgnosticLayout(robot, k) if observation == "agnostic" else SelectLayout(robot, k)
