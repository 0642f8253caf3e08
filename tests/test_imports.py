"""What needs no JAX imports none: the CLI's help, version, template and validation errors, a
closed-form (``outcomes``) scene and the closed form from Python; and a simulation leaves the
host process as it was: its JAX options, environment and working folder (dynamics.engine.runtime).
Each case is a fresh process, which reports the heavy modules it ended up with."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

from dynamics.app.scene import default_scene_text

HEAVY = ("jax", "jaxlib", "diffrax", "equinox", "optimistix", "matplotlib")

REPORT = "import json, sys; print(json.dumps(sorted(m for m in {heavy} if m in sys.modules)))"


def heavy_modules(code: str, tmp_path, *argv) -> list[str]:
    script = code + "\n" + REPORT.format(heavy=HEAVY)
    done = subprocess.run(
        [sys.executable, "-c", script, *argv],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


CLI = textwrap.dedent("""
    import sys
    from dynamics.cli import main
    try:
        main(sys.argv[1:])
    except SystemExit:
        pass
""")


@pytest.mark.slow
@pytest.mark.parametrize(
    "argv",
    [
        ["--help"],
        ["--version"],
        ["show-default"],
        ["run", "--help"],
        ["run", "bad.toml"],
        ["run", "outcomes.toml", "--out", "o"],
        ["run", "verify.toml", "--out", "a-file"],
    ],
)
def test_the_cli_imports_no_jax_where_it_needs_none(tmp_path, argv):
    (tmp_path / "bad.toml").write_text(default_scene_text().replace("gamma = 0.03", "gamma = -1.0"))
    (tmp_path / "outcomes.toml").write_text(
        default_scene_text().replace(
            'requests = ["outcomes", "verification", "figures"]', 'requests = ["outcomes"]'
        )
    )
    (tmp_path / "verify.toml").write_text(default_scene_text())
    (tmp_path / "a-file").write_text("an output location that is a file is refused before any work")
    assert heavy_modules(CLI, tmp_path, *argv) == []


def test_the_package_and_its_closed_form_import_no_jax(tmp_path):
    code = textwrap.dedent("""
        import dynamics
        from dynamics import Material, Pair, Sphere
        silica = Material(E=7.2e10, nu=0.17, rho=2200.0)
        pair = Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=0.03)
        c = dynamics.jkr_constants(pair)
        dynamics.impact_outcomes(pair, [0.1, 1.0])
        dynamics.contact_time(pair, 1.0); dynamics.restitution(pair, 1.0)
        dir(dynamics); dynamics.__version__
    """)
    assert heavy_modules(code, tmp_path) == []


@pytest.mark.slow
@pytest.mark.parametrize("x64", [False, True])
def test_a_simulation_leaves_the_host_process_as_it_was(tmp_path, x64):
    """Importing dynamics and running impacts (one, a batch and a trajectory) changes no JAX
    option, no environment variable and not the working folder, whatever the host's x64 setting;
    the numbers are the same either way (the programs run on a client of their own, in float64)."""
    code = textwrap.dedent(f"""
        import json, os, jax, jax.numpy as jnp
        jax.config.update("jax_enable_x64", {x64})
        state = lambda: (
            repr(sorted(jax.config.values.items())), dict(os.environ), os.getcwd(),
            str(jnp.ones(3).dtype),
        )
        before = state()
        import dynamics
        from dynamics import Material, Pair, Sphere
        silica = Material(E=7.2e10, nu=0.17, rho=2200.0)
        pair = Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=0.03)
        one = dynamics.simulate_impact(pair, 1.0, solver="Tsit5", rtol=1e-8, atol=1e-8)
        dynamics.simulate_impacts(
            pair, [0.5, 1.0, 2.0], solver="Tsit5", rtol=1e-8, atol=1e-8, trajectory=True,
            samples=8,
        )
        after = state()
        assert before == after, [(b, a) for b, a in zip(before, after) if b != a]
        assert after[3] == ("float64" if {x64} else "float32")
        print(json.dumps(one.e_n))
    """)
    done = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=300
    )
    assert done.returncode == 0, done.stderr
    assert abs(json.loads(done.stdout.splitlines()[-1]) - dynamics_e_n()) == 0.0


def dynamics_e_n() -> float:
    """The e_n of that impact in this process (whose x64 setting is JAX's default)."""
    import dynamics
    from dynamics import Material, Pair, Sphere

    silica = Material(E=7.2e10, nu=0.17, rho=2200.0)
    pair = Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=0.03)
    return dynamics.simulate_impact(pair, 1.0, solver="Tsit5", rtol=1e-8, atol=1e-8).e_n


def environment_change(code: str, tmp_path) -> tuple[dict, str]:
    """The environment variables that ``code``, run in a fresh process, adds, removes or changes
    (name: (before, after)), and what it wrote to stderr."""
    script = (
        textwrap.dedent("""
        import json, os
        before = dict(os.environ)
    """)
        + textwrap.dedent(code)
        + textwrap.dedent("""
        after = dict(os.environ)
        print(json.dumps({k: [before.get(k), after.get(k)]
                          for k in before.keys() | after.keys() if before.get(k) != after.get(k)}))
    """)
    )
    env = {k: v for k, v in os.environ.items() if k != "TF_CPP_MIN_LOG_LEVEL"}  # as JAX finds it
    done = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=300,
        env=env,
    )
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.splitlines()[-1]), done.stderr


@pytest.mark.slow
def test_a_first_simulation_changes_the_environment_only_as_importing_jax_does(tmp_path):
    """With JAX not imported yet, the first program is made while JAX is imported, on a client
    made before JAX (dynamics.engine.executor): the environment then changes exactly as by ``import
    jax`` alone, and nothing reaches stderr (no XLA log lines)."""
    by_jax, _ = environment_change("import jax", tmp_path)
    by_us, stderr = environment_change(
        """
        import dynamics
        from dynamics import Material, Pair, Sphere
        silica = Material(E=7.2e10, nu=0.17, rho=2200.0)
        pair = Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=0.03)
        dynamics.simulate_impact(pair, 1.0)
        """,
        tmp_path,
    )
    assert by_us == by_jax
    assert stderr == ""
