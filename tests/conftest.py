"""Shared fixtures: headless rendering, the robot names, a seeded generator."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest

ROBOT_NAMES = ("planar3", "planar4", "scara", "puma")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture(params=ROBOT_NAMES)
def robot_name(request: pytest.FixtureRequest) -> str:
    return str(request.param)
