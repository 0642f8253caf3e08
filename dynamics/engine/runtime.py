"""Where this package's programs are compiled and run: an XLA client of their own.

JAX traces and lowers the programs (inside ``jax.enable_x64(True)``, a thread-local context), but
they are compiled and called on a client this module makes, so that two settings that matter for
their speed apply to them and to nothing else in the host process:

**Inline dispatch.** JAX's own CPU client runs a compiled call on a worker thread and makes the
caller wait for it, unless XLA's cost model counts under 1,000 flops in the program (it counts a
loop's body once). The solver programs are over that count but take only 25–100 µs for one impact,
and waking the worker can cost more than the work (a Tsit5 single-impact program: 140–180 µs with
the worker, 28–50 µs inline, on the 2-core benchmark machine). This client is made with
``asynchronous=False``: a call runs in the calling thread. Batches lose nothing: their chunks run
on a thread pool of their own, one per core, and a compiled call releases the GIL.

**Small loops.** XLA:CPU runs a while loop's body op by op (one runtime call per operation) unless
the loop is "small": then it compiles the whole loop into one function. The size limit is a byte
count, ``xla_cpu_small_while_loop_byte_threshold``, 1 kB by default. The loops here are the
solver's step loop, each Runge–Kutta step's stage loop and the Newton event search; Dopri8's
stage buffer of one impact alone is 14 × 3 floats, and each of its stages ran op by op: ~10 µs a
step instead of ~1.4 µs. The option is set in each compile's own DebugOptions (a backend option,
which JAX's ``compiler_options`` cannot set), not in ``XLA_FLAGS``.

Neither setting touches JAX's configuration, its default backend or the environment; the user's
own JAX code runs as it would without this package. On a machine whose default JAX backend is not
the CPU (a GPU), the programs are compiled for JAX's default client with its default options.
Where JAX can have no backend but the CPU (:func:`known_cpu_only`: no plugin of another installed),
the client is made without importing JAX, so that a program can be loaded or compiled while JAX is
imported; it needs JAX only to be called.

The client and its executables come from ``jaxlib.xla_client``, the layer below ``jax.jit``:
``make_cpu_client``, ``Client.compile_and_load``, ``LoadedExecutable.execute`` and the client's
executable serialization (which the program cache stores: XLA's own bytes, no pickle). This module
is the one place where the package uses that layer, or ``jax._src``. The layer changes between
JAX releases; wherever it is not what this module expects (a function missing, renamed or called
differently: the AttributeError, TypeError or ImportError it raises), :class:`PrivateLayerChanged`
is raised instead, and :mod:`dynamics.engine.executor` goes on along the public path
(:mod:`dynamics.engine.public_jit`) with one warning that names the reason.
"""

from __future__ import annotations

import functools
import importlib.util
import os
import sys
import threading
from collections.abc import Callable, Sequence
from importlib import metadata
from typing import Any, NamedTuple, ParamSpec, TypeVar

import numpy as np

OPTION = "xla_cpu_small_while_loop_byte_threshold"
#: No practical limit: every loop of a compiled solver becomes one function.
BYTES = 1 << 30


class PrivateLayerChanged(RuntimeError):
    """jaxlib's client layer (or ``jax._src``) is not what this module expects."""


_P = ParamSpec("_P")
_R = TypeVar("_R")


def _private(function: Callable[_P, _R]) -> Callable[_P, _R]:
    """``function``, which uses jaxlib's client layer, raising :class:`PrivateLayerChanged` where
    that layer is not the one it was written for: a missing name (AttributeError, ImportError)
    or a changed signature (TypeError)."""

    @functools.wraps(function)
    def guarded(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        try:
            return function(*args, **kwargs)
        except (AttributeError, ImportError, TypeError) as exc:
            name = getattr(function, "__qualname__", "?")
            raise PrivateLayerChanged(f"{name}: {type(exc).__name__}: {exc}") from exc

    return guarded


@functools.cache
def jax_module():
    """JAX, imported on first use (``import dynamics`` imports none)."""
    import jax

    return jax


def float64():
    """The context in which this package's programs are traced and lowered."""
    return jax_module().enable_x64(True)


class Target(NamedTuple):
    """A client, its device and the compile options of this package's programs on it."""

    client: Any
    device: Any
    options: Any  # jaxlib.xla_client.CompileOptions
    settings: dict  # what the options and the client set, for the cache key and reports


def target() -> Target:
    """The client this package's programs run on (see the module docstring); made once, by the
    first thread that asks (an executable of one client cannot take another's buffers)."""
    if _made:  # (the common case: no lock)
        return _made[0]
    with _making:
        if not _made:
            _made.append(_make_target())
    return _made[0]


_making = threading.Lock()
_made: list[Target] = []


@_private
def _make_target() -> Target:
    # What JAX's import sets (jax/__init__.py) before it loads jaxlib, which this process always
    # does before a program runs, set here first: jaxlib may be loaded while JAX is still being
    # imported (dynamics.engine.executor), and XLA's C++ logging reads this when jaxlib is loaded
    # (without it, each client's two INFO lines reach stderr).
    os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "1")
    if not known_cpu_only():  # JAX first: a TPU's set-up must run before jaxlib is loaded
        jax = jax_module()
        if jax.default_backend() != "cpu":
            from jaxlib import xla_client

            device = jax.devices()[0]
            options = xla_client.CompileOptions()
            return Target(device.client, device, options, dict(client="jax-default"))
    from jaxlib import xla_client

    client: Any = xla_client.make_cpu_client(asynchronous=False)
    options = _with_backend_option(xla_client.CompileOptions(), OPTION, str(BYTES))
    return Target(
        client,
        client.local_devices()[0],
        options,
        dict(client="own-cpu", dispatch="inline", **{OPTION: BYTES}),
    )


def known_cpu_only() -> bool:
    """Whether JAX can have no default backend but the CPU here, decided without importing JAX
    (~0.3 s), so that a program can be loaded or compiled while JAX is still being imported
    (:mod:`dynamics.engine.executor`): JAX is not imported yet, ``JAX_PLATFORMS`` is unset or names
    the CPU first, and no other backend can be found the ways JAX finds one (a ``jax_plugins``
    module or entry point, as a GPU's plugin is; ``libtpu``; a plugin or TPU library named in
    ``PJRT_NAMES_AND_LIBRARY_PATHS`` or ``TPU_LIBRARY_PATH``). Where this is False, JAX is asked for
    its default backend."""
    if "jax" in sys.modules:
        return False
    platforms = os.environ.get("JAX_PLATFORMS", "")
    if platforms:
        return platforms.split(",")[0].strip().lower() == "cpu"
    if any(os.environ.get(name) for name in ("PJRT_NAMES_AND_LIBRARY_PATHS", "TPU_LIBRARY_PATH")):
        return False
    return not _plugin_installed()


@functools.cache
def _plugin_installed() -> bool:
    """Whether a JAX backend plugin or libtpu is installed (the installation does not change
    while a process runs; the entry points' scan takes a few ms)."""
    if any(importlib.util.find_spec(name) is not None for name in ("jax_plugins", "libtpu")):
        return True
    return bool(metadata.entry_points(group="jax_plugins"))


@_private
def trace_context() -> dict[str, str]:
    """The options of JAX's trace context (the settings its own jit cache keys on:
    ``jax_scan3``, ``jax_default_matmul_precision``, ...) and their values (repr), as a trace of
    this package's programs sees them (in float64)."""
    from jax._src import config

    with float64():
        values = dict(zip(config.trace_context_names(), config.trace_context()))
    return {name: repr(values[name]) for name in sorted(values) if name in config.config_states}


@_private
def identity() -> dict:
    """What a program compiled here depends on beyond its source: the backend, its version and
    the settings of this module (for the program cache's key)."""
    t = target()
    return dict(
        platform=t.device.platform,
        device_kind=t.device.device_kind,
        platform_version=t.client.platform_version,
        **t.settings,
    )


class Executable(NamedTuple):
    """A compiled program: arrays in, numpy arrays out (writable copies, one per result)."""

    loaded: Any  # jaxlib LoadedExecutable
    shapes: tuple[tuple[int, ...], ...]  # of its float64 arguments

    @_private
    def __call__(self, *arrays: np.ndarray) -> list[np.ndarray]:
        t = target()
        from jaxlib import xla_client

        args = [
            xla_client.batched_device_put(
                _aval(shape),
                _sharding(),
                [np.asarray(a, dtype=np.float64)],
                [t.device],
                True,
                False,
                enable_x64=True,
            )
            for a, shape in zip(arrays, self.shapes)
        ]
        return [np.array(out) for out in self.loaded.execute(args)]

    @_private
    def serialize(self) -> bytes:
        return target().client.serialize_executable(self.loaded)

    def hlo_text(self) -> str:
        """The optimized program, for tests (e.g. which loops were compiled as one function)."""
        return "\n".join(module.to_string() for module in self.loaded.hlo_modules())


def one_kernel_helps() -> bool:
    """Whether :func:`dynamics.numerics.program.one_kernel` is worth it here: on this module's own
    CPU client (the thread pool it avoids is XLA:CPU's; a GPU's programs are left as they are)."""
    return target().settings["client"] == "own-cpu"


def lower(function, shapes: Sequence[tuple[int, ...]], **static) -> str:
    """The StableHLO text of ``function`` (a ``jax.jit`` with ``static`` arguments) of float64
    arrays of ``shapes``, traced in float64."""
    jax = jax_module()
    with float64():
        lowered = function.lower(*(jax.ShapeDtypeStruct(s, np.float64) for s in shapes), **static)
    return str(lowered.compiler_ir("stablehlo"))


@_private
def compile_module(module: str, shapes: Sequence[tuple[int, ...]]) -> Executable:
    """A StableHLO module of float64 arguments of ``shapes`` (from :func:`lower`), compiled for
    :func:`target`; this needs jaxlib but not JAX (calling the result does)."""
    t = target()
    loaded = t.client.compile_and_load(module, _device_list(), t.options)
    return Executable(loaded, tuple(map(tuple, shapes)))


@_private
def deserialize(payload: bytes, shapes: Sequence[tuple[int, ...]]) -> Executable:
    """An executable from :meth:`Executable.serialize` (trusted bytes only: loading runs code)."""
    t = target()
    return Executable(
        t.client.deserialize_executable(payload, _device_list(), t.options),
        tuple(map(tuple, shapes)),
    )


@functools.cache
def _device_list():
    t = target()
    from jaxlib import xla_client

    return xla_client.DeviceList((t.device,)) if hasattr(xla_client, "DeviceList") else [t.device]


@functools.cache
def _sharding():
    return jax_module().sharding.SingleDeviceSharding(target().device)


@functools.cache
def _aval(shape: tuple[int, ...]):
    from jax import core

    return core.ShapedArray(shape, np.float64)


def _with_backend_option(options, key: str, value: str):
    """``options`` with the backend option ``key`` = ``value`` added to its DebugOptions.

    The map ``DebugOptions.xla_backend_extra_options`` (field 500) sits in
    ``ExecutableBuildOptionsProto.debug_options`` (field 3) of ``CompileOptionsProto
    .executable_build_options`` (field 3). Protobuf merges a repeated embedded message into the
    one before it, so the entry is appended as those three nested fields, leaving every other
    option as it was; the result is checked."""
    entry = _field(1, key.encode()) + _field(2, value.encode())
    merged = type(options).ParseFromString(
        options.SerializeAsString() + _field(3, _field(3, _field(500, entry)))
    )
    if f'key: "{key}"' not in str(merged.executable_build_options.debug_options):
        raise PrivateLayerChanged(
            f"could not set the XLA backend option {key} in this jaxlib's compile options"
        )
    return merged


def _field(number: int, payload: bytes) -> bytes:
    """A length-delimited protobuf field (wire type 2)."""
    return _varint(number << 3 | 2) + _varint(len(payload)) + payload


def _varint(n: int) -> bytes:
    out = bytearray()
    while True:
        low, n = n & 0x7F, n >> 7
        out.append(low | (0x80 if n else 0))
        if not n:
            return bytes(out)
