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


#: Set (to a file) to list every test not marked slow that traces a program, each run with a cold
#: cache and an empty memory of programs, instead of failing them: how the tiers were sorted
#: (``JKR_IMPACT_TIER_REPORT=FILE pytest -m "not slow"``).
TIER_REPORT = os.environ.get("JKR_IMPACT_TIER_REPORT")


@pytest.fixture(autouse=True)
def _the_quick_tier_traces_no_program(request):
    """A test not marked slow (the quick tier, ``pytest -m "not slow"``) may compile the shipped
    default programs (dynamics.engine.shipped) but trace none: a test that needs another program
    (tracing and compiling it takes seconds) belongs to the slow tier. Fails a test that does,
    naming the cause. (In a run of both tiers a program traced by an earlier test is in memory,
    so only the quick tier's own run catches every such test.)"""
    if request.node.get_closest_marker("slow") is not None:
        yield
        return
    from dynamics.engine import cache, executor

    if TIER_REPORT:
        executor.clear_memory()
        cache.set_directory(tempfile.mkdtemp(prefix="jkr-impact-tier-"))
    before = cache.stats["traced"]
    yield
    traced = cache.stats["traced"] - before
    if TIER_REPORT:
        cache.set_directory()
        if traced:
            with open(TIER_REPORT, "a") as f:
                f.write(f"{request.node.nodeid}\n")
    elif traced:
        pytest.fail(
            f"traced {traced} program(s) in a test not marked slow: mark it slow, or write the "
            "shipped traces anew if a traced module changed (python -m dynamics.shipped)"
        )
