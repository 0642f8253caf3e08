"""dynamics.engine.runtime: the programs compile with every solver loop as one function, on a client
of their own that runs calls inline, and a serialized program is the same program."""

import re

import numpy as np
import pytest

from dynamics.engine import executor, runtime
from dynamics.engine.executor import CANARY
from dynamics.numerics import program
from dynamics.numerics.settings import Settings


@pytest.fixture(scope="module")
def dopri8():
    return runtime.compile_module(executor.trace(1, Settings()), executor.shapes(1))


@pytest.mark.slow
def test_every_solver_loop_is_compiled_as_one_function(dopri8):
    """XLA tags a loop it compiles as one function xla_cpu_small_call; with XLA's default limit
    Dopri8's stage loops would run op by op."""
    text = dopri8.hlo_text()
    loops = text.count(" while(")
    assert loops > 0 and text.count("xla_cpu_small_call") == loops


#: Entry operations that only hand over or make the loop's starting state (zeros: a fusion each).
_PLUMBING = {"parameter", "constant", "copy", "tuple", "get-tuple-element", "bitcast", "fusion"}


@pytest.mark.slow
@pytest.mark.parametrize(
    "settings",
    [Settings(), Settings(samples=20, damping="velocity")],
    ids=["plain", "dense-damped"],
)
def test_a_single_impact_program_is_one_kernel(settings):
    """program.one_kernel: the entry computation is one call, compiled as one function, and the
    few operations that make its starting state, so that XLA:CPU has nothing to run concurrently
    (its thread pool cost more than the work); with or without dense output and damping."""
    compiled = runtime.compile_module(executor.trace(1, settings), executor.shapes(1))
    entry = compiled.hlo_text().split("\nENTRY ")[1].split("\n}")[0]
    operations = [line.split(" = ", 1)[1] for line in entry.splitlines()[1:] if " = " in line]
    kinds = [re.search(r"\s([a-z][\w-]*)\(", op).group(1) for op in operations]
    work = [op for op, kind in zip(operations, kinds) if kind not in _PLUMBING]
    assert len(work) == 1 and " call(" in work[0] and "xla_cpu_small_call" in work[0], work
    assert kinds.count("fusion") <= 2  # the zeros of the loop's outputs


def test_the_option_is_added_and_every_other_option_kept():
    from jaxlib import xla_client

    plain = xla_client.CompileOptions()
    changed = runtime._with_backend_option(plain, "some_option", "7")
    text, before = (
        str(changed.executable_build_options.debug_options),
        str(plain.executable_build_options.debug_options),
    )
    assert 'key: "some_option"' in text and 'value: "7"' in text
    assert sorted(
        text.replace(
            'xla_backend_extra_options {\n  key: "some_option"\n  value: "7"\n}\n', ""
        ).split("\n")
    ) == sorted(before.split("\n"))


def test_the_programs_client_is_made_inline_and_is_not_jaxs():
    import jax

    t = runtime.target()
    assert t.settings["client"] == "own-cpu" and t.settings["dispatch"] == "inline"
    assert t.client is not jax.devices()[0].client
    assert runtime.identity()[runtime.OPTION] == runtime.BYTES


@pytest.mark.slow
def test_a_serialized_program_gives_the_same_numbers(dopri8):
    x = np.array([CANARY])
    again = runtime.deserialize(dopri8.serialize(), [(1, len(program.INPUTS))])
    first, second = dopri8(x), again(x)
    assert len(first) == len(second) == 1
    assert np.array_equal(first[0], second[0]) and np.isfinite(first[0]).all()


@pytest.mark.slow
def test_results_are_writable_copies(dopri8):
    out = dopri8(np.array([CANARY]))[0]
    out[0, 0] = 1.0  # not a view of XLA's buffer
    assert dopri8(np.array([CANARY]))[0][0, 0] != 1.0
