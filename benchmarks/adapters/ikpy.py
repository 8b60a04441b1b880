"""ikpy: ``Chain.inverse_kinematics`` (scipy ``least_squares`` within the joint bounds) on a chain
of the paper's PUMA built with its Link API (:func:`puma_variants`)."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from jacobian_ik.models import Robot

from . import PUMA_DH, Variant


def puma_variants(robot: Robot) -> list[Variant]:
    """ikpy: ``Chain.inverse_kinematics`` (scipy least_squares within the joint bounds)."""
    from ikpy.chain import Chain
    from ikpy.link import OriginLink, URDFLink

    # URDF-style links from the DH rows: joint i+1 sits at (a_i, 0, d_i) rotated by Rx(alpha_i).
    # (Chain.from_mjcf_file misreads puma.xml in ikpy 4.2.1: joints 2-5 get axis (0, 1, 0)
    # because the childclass default axis is not inherited, so the chain is built here.)
    links: list[Any] = [OriginLink()]
    xyz, rpy = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    for i, (lo, hi) in enumerate(zip(robot.lower, robot.upper)):
        links.append(
            URDFLink(f"joint{i + 1}", xyz, rpy, rotation=[0, 0, 1], bounds=(float(lo), float(hi)))
        )
        xyz, rpy = [PUMA_DH.a[i], 0.0, PUMA_DH.d[i]], [float(PUMA_DH.alpha[i]), 0.0, 0.0]
    # tool: Rx(alpha_5) then Tz(d6) = translation (0, -d6, 0) in frame 5 (alpha_5 = 90 deg)
    tool_xyz = [
        xyz[0],
        xyz[1] - PUMA_DH.tool_d6 * np.sin(PUMA_DH.alpha[4]),
        xyz[2] + PUMA_DH.tool_d6 * np.cos(PUMA_DH.alpha[4]),
    ]
    links.append(URDFLink("tool", tool_xyz, [0.0, 0.0, 0.0], joint_type="fixed"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        chain = Chain(links, active_links_mask=[False] + [True] * robot.n + [False])

    def full(q: np.ndarray) -> np.ndarray:
        return np.concatenate([[0.0], q, [0.0]])

    def fk(q: np.ndarray) -> np.ndarray:
        return chain.forward_kinematics(full(q))[:3, 3]

    def one(q: np.ndarray, g: np.ndarray) -> tuple[np.ndarray, int | None]:
        sol = chain.inverse_kinematics(g, initial_position=full(q))
        return np.asarray(sol[1 : 1 + robot.n]), None

    return [Variant("ikpy", one, fk, "inverse_kinematics defaults (scipy least_squares, bounds)")]
