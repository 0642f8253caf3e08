"""The public path (dynamics.engine.public_jit): where jaxlib's client layer is not what
dynamics.engine.runtime expects, every program runs on ``jax.jit`` instead, with one warning that
names the reason and the fast path's numbers to the solver's tolerance, never an exception."""

import json
import os
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest

from dynamics import Damping, simulate_impact, simulate_impacts
from dynamics.engine import executor
from dynamics.physics import jkr

pytestmark = pytest.mark.slow  # (each path compiles its own programs)

#: How far the two paths' e_n may differ: XLA fuses their solver loops differently, so they round
#: differently (~1e-15 measured); far below the solver's accuracy at the default settings (1e-9).
E_N_AGREEMENT = 1e-12


def both_paths(run):
    """``run()`` along the fast path, then along the public path (with its warning caught)."""
    fast = run()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            executor.use_public_path("forced by a test")
            public = run()
    finally:
        executor.use_fast_path()
    kinds = [w.category for w in caught]
    assert kinds.count(executor.RuntimeFallbackWarning) == 1, [str(w.message) for w in caught]
    return fast, public


@pytest.mark.parametrize("rule", jkr.SEPARATION_RULES)
@pytest.mark.parametrize("damping", [None, Damping("viscoelastic", 3e5)], ids=["elastic", "damped"])
def test_the_public_path_gives_the_fast_paths_numbers(silica_pair, rule, damping):
    """One impact, a short batch (one by one) and a long one (the vectorised program), elastic and
    damped, both separation rules: every impact ok and e_n, the energy budget and the contact
    time as along the fast path."""
    v_s = jkr.sticking_velocity(silica_pair, rule)

    def run():
        options = dict(separation=rule, damping=damping)
        return (
            simulate_impact(silica_pair, 2.0 * v_s, **options),
            simulate_impacts(silica_pair, v_s * np.geomspace(0.5, 50.0, 8), **options),
            simulate_impacts(silica_pair, v_s * np.geomspace(0.5, 50.0, 600), **options),
        )

    for fast, public in zip(*both_paths(run)):
        assert np.all(np.asarray(public.status) == "ok")
        assert np.array_equal(public.stuck, fast.stuck)
        assert np.max(np.abs(np.asarray(public.e_n) - fast.e_n)) <= E_N_AGREEMENT
        scale = np.maximum(fast.kinetic_energy, fast.Ws)
        assert (
            np.max(np.abs(np.asarray(public.energy_residual) - fast.energy_residual) / scale) < 1e-9
        )
        finite = np.isfinite(fast.contact_time)
        assert np.allclose(
            np.asarray(public.contact_time)[finite],
            np.asarray(fast.contact_time)[finite],
            rtol=1e-9,
        )


def test_a_trajectory_along_the_public_path(silica_pair):
    v = 2.0 * jkr.sticking_velocity(silica_pair)
    fast, public = both_paths(lambda: simulate_impact(silica_pair, v, trajectory=True))
    assert public.trajectory.alpha.shape == fast.trajectory.alpha.shape
    assert np.allclose(public.trajectory.alpha, fast.trajectory.alpha, rtol=1e-9, atol=1e-20)


#: What a fresh process breaks in jaxlib's client layer before its first simulation, once JAX has
#: made its own backend (JAX uses the same functions: a jaxlib without them would give JAX its
#: backend another way).
_BREAKAGES = {
    "a function missing": "del xla_client.make_cpu_client",
    "a signature changed": "xla_client.make_cpu_client = lambda: None",  # (takes no options)
}


@pytest.mark.parametrize("breakage", sorted(_BREAKAGES))
def test_a_changed_client_layer_falls_back_with_one_warning(silica_pair, breakage):
    """A fresh process whose jaxlib lacks a function the fast path uses, or calls one differently,
    simulates along the public path: no exception, one warning naming the reason, the numbers of
    this process's fast path."""
    v = 2.0 * jkr.sticking_velocity(silica_pair)
    speeds = [v * 1.2**k for k in range(40)]
    code = f"""
        import json, warnings
        import jax
        from jaxlib import xla_client
        jax.devices()
        {_BREAKAGES[breakage]}
        import dynamics
        from dynamics import Material, Pair, Sphere
        silica = Material(E=7.2e10, nu=0.17, rho=2200.0)
        pair = Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=0.03)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            one = dynamics.simulate_impact(pair, {v!r})
            many = dynamics.simulate_impacts(pair, {speeds!r})
        print(json.dumps(dict(
            one=one.e_n, many=many.e_n.tolist(),
            warnings=[(w.category.__name__, str(w.message)) for w in caught],
        )))
        """
    done = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=600,
        env=dict(os.environ, JKR_IMPACT_CACHE="off"),
    )
    assert done.returncode == 0, done.stderr
    got = json.loads(done.stdout.splitlines()[-1])
    assert [kind for kind, _ in got["warnings"]] == ["RuntimeFallbackWarning"], got["warnings"]
    assert "_make_target" in got["warnings"][0][1], got["warnings"]
    assert abs(got["one"] - simulate_impact(silica_pair, v).e_n) <= E_N_AGREEMENT
    assert np.max(np.abs(np.array(got["many"]) - simulate_impacts(silica_pair, speeds).e_n)) <= (
        E_N_AGREEMENT
    )
