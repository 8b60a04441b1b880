"""Shared fixtures: headless rendering, the robot names, a seeded generator, hypothesis profiles.

Hypothesis profiles (``python -m pytest --hypothesis-profile=long``): ``fast`` (the default, for
CI: 30 cases per property, derandomized so that every CI run tests the same cases), ``medium``
(1 000) and ``long`` (10 000 cases per property and robot, the fuzz campaign whose numbers the
docs report); ``custom`` takes its count from ``JACOBIAN_IK_EXAMPLES`` (e.g. 10 000 cases of a
property parametrized over six robots as 1 700 per robot).
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

from jacobian_ik.models import ROBOTS

#: The registered robots (the registry is the one list; the fixture robot joins only its tests).
ROBOT_NAMES = tuple(ROBOTS)

_COMMON = {"deadline": None, "suppress_health_check": [HealthCheck.too_slow]}
settings.register_profile("fast", max_examples=30, derandomize=True, **_COMMON)
settings.register_profile("medium", max_examples=1_000, **_COMMON)
settings.register_profile("long", max_examples=10_000, **_COMMON)
settings.register_profile(
    "custom", max_examples=int(os.environ.get("JACOBIAN_IK_EXAMPLES", "1000")), **_COMMON
)
settings.load_profile("fast")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture(params=ROBOT_NAMES)
def robot_name(request: pytest.FixtureRequest) -> str:
    return str(request.param)
