"""One adapter per peer IK library, for the benchmarks (not part of the package).

Each module wraps one peer's public API, for both benchmarks that compare with it:

* :mod:`adapters.rtb` — roboticstoolbox-python (``ETS.ik_LM``);
* :mod:`adapters.pinocchio` — pinocchio (its CLIK example loop; its MJCF import or a model
  built joint by joint);
* :mod:`adapters.ikpy` — ikpy (``Chain.inverse_kinematics``);
* :mod:`adapters.mink` — mink (``solve_ik``, a QP with ``ConfigurationLimit``).

``puma_variants(robot, ...)`` gives the configured solvers of ``benchmarks/peers.py`` (the paper's
positional PUMA); ``chain_solver(arm, ...)`` those of ``benchmarks/real_arms.py`` (any serial arm,
its model read from the compiled MuJoCo model by ``benchmarks/peer_chain.py``). Nothing of the
peers is copied; a peer that is not installed raises ImportError when its adapter is called.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from jacobian_ik.models import spec

__all__ = ["PUMA_DH", "PumaDH", "SolveOne", "Variant"]

#: One task: (q0, goal) -> (final q, iterations or None).
SolveOne = Callable[[np.ndarray, np.ndarray], tuple[np.ndarray, int | None]]


@dataclass
class Variant:
    """One configured solver of a peer."""

    name: str
    solve_one: SolveOne
    fk: Callable[[np.ndarray], np.ndarray]  # one configuration -> position (model check)
    note: str


@dataclass(frozen=True)
class PumaDH:
    """The paper's PUMA (eq 20) as a standard DH chain, ``T_i = Rz(q_i) Tz(d_i) Tx(a_i)
    Rx(alpha_i)``, followed by the tool ``Tz(tool_d6)``. It matches ``robot.fk`` to ~3e-16 m
    with no joint offsets and no sign changes (``benchmarks/peers.py`` checks every peer model
    at run time). The lengths are the PUMA spec's parameters (typed once, in models/puma/); the
    twists are the DH convention's."""

    alpha: np.ndarray
    d: tuple[float, ...]
    a: tuple[float, ...]
    tool_d6: float


_PUMA = spec("puma").params
PUMA_DH = PumaDH(
    alpha=np.deg2rad([-90.0, 0.0, 90.0, -90.0, 90.0]),
    d=(0.0, _PUMA["d2"], 0.0, _PUMA["d4"], 0.0),
    a=(0.0, _PUMA["a2"], 0.0, 0.0, 0.0),
    tool_d6=_PUMA["d6"],
)
