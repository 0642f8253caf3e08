"""What needs no JAX imports none: the CLI's help, version, template and validation errors, a
closed-form (``outcomes``) scene and the closed form from Python; and a simulation leaves the
host's JAX settings as they were, apart from the documented CPU settings (dynamics.xla_cpu).
Each case is a fresh process, which reports the heavy modules it ended up with."""

import json
import subprocess
import sys
import textwrap

import pytest

from dynamics.scene import default_scene_text

HEAVY = ("jax", "jaxlib", "diffrax", "equinox", "optimistix", "matplotlib")

REPORT = "import json, sys; print(json.dumps(sorted(m for m in {heavy} if m in sys.modules)))"


def heavy_modules(code: str, tmp_path, *argv) -> list[str]:
    script = code + "\n" + REPORT.format(heavy=HEAVY)
    done = subprocess.run([sys.executable, "-c", script, *argv], capture_output=True, text=True, cwd=tmp_path, timeout=300)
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
@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["show-default"], ["run", "--help"], ["run", "bad.toml"],
                                  ["run", "outcomes.toml", "--out", "o"], ["run", "verify.toml", "--out", "a-file"]])
def test_the_cli_imports_no_jax_where_it_needs_none(tmp_path, argv):
    (tmp_path / "bad.toml").write_text(default_scene_text().replace("gamma = 0.03", "gamma = -1.0"))
    (tmp_path / "outcomes.toml").write_text(
        default_scene_text().replace('requests = ["outcomes", "verification", "figures"]', 'requests = ["outcomes"]'))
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
        dynamics.impact_outcomes(pair, [0.1, 1.0]); dynamics.contact_time(pair, 1.0); dynamics.restitution(pair, 1.0)
        dir(dynamics); dynamics.__version__
    """)
    assert heavy_modules(code, tmp_path) == []


def test_a_simulation_leaves_the_host_jax_settings_as_they_were(tmp_path):
    code = textwrap.dedent("""
        import jax, jax.numpy as jnp
        before = (jax.config.read("jax_enable_x64"), str(jnp.ones(3).dtype))
        import dynamics
        from dynamics import Material, Pair, Sphere
        silica = Material(E=7.2e10, nu=0.17, rho=2200.0)
        pair = Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=0.03)
        r = dynamics.simulate_impact(pair, 1.0, solver="Tsit5", rtol=1e-8, atol=1e-8)
        assert abs(r.de_n) < 1e-6, r.de_n
        after = (jax.config.read("jax_enable_x64"), str(jnp.ones(3).dtype))
        assert before == after == (False, "float32"), (before, after)
        assert jax.config.jax_compilation_cache_dir is None  # the program cache is our own
    """)
    heavy_modules(code, tmp_path)  # the checks are the script's own asserts
