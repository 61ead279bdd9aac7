"""Shared fixtures: the default body, its kinematics, random states."""

from __future__ import annotations

from validate.gl import choose_backend

choose_backend()          # offscreen rendering in the tests; MuJoCo reads MUJOCO_GL when first imported

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from pipeline.body import load_body  # noqa: E402
from pipeline.kinematics import Kinematics  # noqa: E402
from pipeline.scenario import default_scenario  # noqa: E402


@pytest.fixture(scope="session")
def body():
    return load_body()


@pytest.fixture(scope="session")
def kin(body):
    return Kinematics(body)


def random_state(rng: np.random.Generator, n: int, body) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random (q, qd, qdd), shape (n, 13) each: angles within the joint limits, pelvis near standing."""
    lo = np.where(np.isfinite(body.lower), body.lower, -1.0)
    hi = np.where(np.isfinite(body.upper), body.upper, 1.0)
    q = rng.uniform(lo, hi, (n, len(lo)))
    q[:, 0] = rng.uniform(-1.0, 3.0, n)
    q[:, 1] = rng.uniform(0.7, 1.1, n) * body.height / 1.75
    qd = rng.uniform(-2.0, 2.0, q.shape)
    qdd = rng.uniform(-5.0, 5.0, q.shape)
    return q, qd, qdd


@pytest.fixture(scope="session")
def default_scenario_fx():
    return default_scenario()
