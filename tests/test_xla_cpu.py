"""dynamics.xla_cpu: the small-loop limit is raised through XLA_FLAGS, beside the user's flags, and
compiled calls are dispatched inline."""

import os
import subprocess
import sys

import pytest

from dynamics import xla_cpu


@pytest.fixture
def fresh_backend(monkeypatch):
    """Pretend the CPU backend has not started (in this process it has: other tests ran JAX)."""
    import jax._src.xla_bridge as xla_bridge

    monkeypatch.setattr(xla_bridge, "backends_are_initialized", lambda: False)


SETTING = f"{xla_cpu.OPTION}={xla_cpu.BYTES}"


@pytest.mark.parametrize("before", ["", "--xla_dump_to=/tmp/x", '--xla_backend_extra_options="other=1"  --xla_dump_to=/tmp/x'])
def test_the_limit_is_appended_and_the_users_flags_stay_as_they_were(fresh_backend, before):
    """Appended as a flag of its own: XLA merges repeated --xla_backend_extra_options flags (checked),
    while editing the user's (quoted, say) would break them."""
    environ = {"XLA_FLAGS": before} if before else {}
    assert xla_cpu.raise_small_loop_limit(environ)
    assert environ["XLA_FLAGS"] == (before + " " if before else "") + f"--xla_backend_extra_options={SETTING}"
    assert xla_cpu.small_loop_limit(environ) == xla_cpu.BYTES


def test_a_flags_file_is_left_alone(fresh_backend):
    environ = {"XLA_FLAGS": "/tmp/xla_flags_file"}  # XLA reads a value not starting with "-" as a file
    assert not xla_cpu.raise_small_loop_limit(environ)
    assert environ == {"XLA_FLAGS": "/tmp/xla_flags_file"}


@pytest.mark.parametrize("flags, limit", [
    (f'--xla_backend_extra_options="{xla_cpu.OPTION}=4096"', 4096),
    (f"--xla_backend_extra_options={xla_cpu.OPTION}=4096 --xla_backend_extra_options={xla_cpu.OPTION}=8192", 8192),
    (f"--xla_backend_extra_options={xla_cpu.OPTION}=lots", xla_cpu.XLA_DEFAULT),
])
def test_the_reported_limit_is_the_one_xla_keeps(flags, limit):
    assert xla_cpu.small_loop_limit({"XLA_FLAGS": flags}) == limit


def test_a_limit_the_user_set_is_kept(fresh_backend):
    environ = {"XLA_FLAGS": f"--xla_backend_extra_options={xla_cpu.OPTION}=4096"}
    assert not xla_cpu.raise_small_loop_limit(environ)
    assert xla_cpu.small_loop_limit(environ) == 4096


def test_nothing_changes_once_the_backend_has_started():
    import jax

    jax.devices()  # starts this process's backend, if no test did: the flags are read then
    environ = {}
    assert not xla_cpu.raise_small_loop_limit(environ)
    assert environ == {}
    assert xla_cpu.small_loop_limit(environ) == xla_cpu.XLA_DEFAULT


@pytest.mark.slow
def test_the_first_simulation_sets_it_before_the_backend_starts():
    """In a fresh process: JAX's first use by dynamics (dynamics.executor.jax_module) sets the
    limit, and XLA compiles the solver's loops as single functions (calls tagged
    xla_cpu_small_call in the compiled program)."""
    code = (
        "import os, dynamics\n"
        "from dynamics import executor, program\nfrom dynamics.integrator import Settings\n"
        "jax = executor.jax_module()\n"
        "spec = jax.ShapeDtypeStruct((1, len(program.INPUTS)), 'float64')\n"
        "with executor.float64():\n"
        "    text = program.jitted().lower(spec, Settings(packed=True)).compile().as_text()\n"
        "print(os.environ['XLA_FLAGS']); print(text.count('xla_cpu_small_call'), text.count(' while('))\n"
    )
    env = {k: v for k, v in os.environ.items() if k != "XLA_FLAGS"}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True).stdout.split("\n")
    assert out[0] == f"--xla_backend_extra_options={SETTING}"
    hoisted, loops = map(int, out[1].split())
    assert loops > 0 and hoisted == loops  # every while loop, Dopri8's stage loops included


@pytest.mark.slow
def test_compiled_calls_run_inline_unless_the_backend_started_or_the_user_turns_it_back():
    """In a fresh process JAX's first use by dynamics turns its asynchronous CPU dispatch off (see
    dynamics.xla_cpu); a user can turn it back on before the first computation; once the backend
    has started, nothing changes."""
    code = (
        "import jax, dynamics\n"
        "from dynamics import executor, xla_cpu\n"
        "executor.jax_module()\n"
        "print(xla_cpu.dispatches_inline(), xla_cpu.dispatch_inline())\n"
        "jax.config.update(xla_cpu.OPTION_DISPATCH, True)\n"
        "jax.numpy.zeros(1).block_until_ready()\n"
        "print(xla_cpu.dispatches_inline(), xla_cpu.dispatch_inline(), xla_cpu.dispatches_inline())\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split("\n")
    assert out[0] == "True False"  # set by the first use; a second call changes nothing
    assert out[1] == "False False False"  # the user's choice, kept once the backend started

