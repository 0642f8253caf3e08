"""The public path: the impact programs compiled and called by ``jax.jit`` alone, for when jaxlib's
client layer is not what :mod:`dynamics.engine.runtime` expects (a JAX release that changed it).

Nothing here uses a private API of JAX or jaxlib: a program is traced and compiled inside
``jax.enable_x64(True)`` (a thread-local context: the host's JAX configuration stays as it was) on
JAX's default backend, with XLA's default options, and called like any jitted function. The
numbers equal the fast path's to the solver's tolerance, not bit for bit: without the fast path's
small-loop option XLA fuses the solver loops differently. What the fast path has and this one has
not: the inline dispatch and the small-loop compile (slower calls, docs/performance.md), the
shipped traces (each program is traced here: diffrax is imported), and the program cache (JAX's
own executables are stored only through its private or experimental APIs), so each process
compiles its programs once.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, NamedTuple

import numpy as np


class JitExecutable(NamedTuple):
    """A program compiled by ``jax.jit``: arrays in, numpy arrays out (writable copies), as
    :class:`dynamics.engine.runtime.Executable`."""

    compiled: Any  # jax.stages.Compiled

    def __call__(self, *arrays: np.ndarray) -> list[np.ndarray]:
        import jax  # (imported by now: it compiled this)

        with jax.enable_x64(True):
            out = self.compiled(*(np.asarray(a, dtype=np.float64) for a in arrays))
        return [np.array(x) for x in out]


def compile_function(function, shapes: Sequence[tuple[int, ...]], **static) -> JitExecutable:
    """``function`` (a ``jax.jit`` with ``static`` arguments) of float64 arrays of ``shapes``,
    traced and compiled by JAX in float64."""
    import jax  # (JAX itself is the point of this path: imported when a program is made)

    with jax.enable_x64(True):
        arguments = [jax.ShapeDtypeStruct(shape, np.float64) for shape in shapes]
        return JitExecutable(function.lower(*arguments, **static).compile())
