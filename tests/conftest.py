import atexit
import os
import shutil
import tempfile

import pytest
from hypothesis import HealthCheck, settings

from dynamics.physics.bodies import Material, Pair, Sphere, Wall

# The suite's own program cache, empty at its start (tests/test_cache.py points it elsewhere too):
# a test must not pass because a program happened to be in the user's cache.
os.environ["JKR_IMPACT_CACHE"] = tempfile.mkdtemp(prefix="jkr-impact-test-cache-")
atexit.register(shutil.rmtree, os.environ["JKR_IMPACT_CACHE"], ignore_errors=True)

settings.register_profile(
    "default", max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow]
)
settings.register_profile(
    "ci",
    max_examples=25,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.load_profile("ci" if os.environ.get("CI") else "default")

SILICA = Material(E=7.2e10, nu=0.17, rho=2200.0, name="silica")
STEEL = Material(E=2.1e11, nu=0.29, rho=7800.0, name="steel")


@pytest.fixture
def silica_pair() -> Pair:
    return Pair(Sphere(5e-6, SILICA), Sphere(5e-6, SILICA), gamma=0.03)


@pytest.fixture
def wall_pair() -> Pair:
    return Pair(Sphere(5e-6, SILICA), Wall(STEEL), gamma=0.03)
