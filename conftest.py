"""Test-wide settings: fixed NumPy print options for doctests, hypothesis profile."""

import importlib.util

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

# numba compiles on first call, so the first example of a property test is slow
settings.register_profile("garment", deadline=None, max_examples=25,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("garment")


@pytest.fixture(autouse=True)
def _doctest_print_options(doctest_namespace):
    np.set_printoptions(precision=8, suppress=False, linewidth=75)
    doctest_namespace["np"] = np


# The physics engine is an optional extra: without it, the two modules that import it are
# not collected (their doctests), and the tests that need it skip (tests/sim).
collect_ignore = []
if importlib.util.find_spec("newton") is None:
    collect_ignore += ["src/garment_perception/sim/cloth.py",
                       "src/garment_perception/sim/scenarios.py"]

# The viewer is an optional extra too: without FastAPI its application module is not
# collected, and tests/viewer skips.
if importlib.util.find_spec("fastapi") is None:
    collect_ignore += ["src/garment_perception/viewer/app.py"]
