"""Input checks that fail before any work, naming the field, its value and the valid range."""

from __future__ import annotations

import math
from collections.abc import Callable
from numbers import Real
from typing import TypedDict, TypeVar, Unpack, cast

import numpy as np
from numpy.typing import ArrayLike

T = TypeVar("T")


class Bounds(TypedDict, total=False):
    """The interval keywords of :func:`real`, passed on by :func:`real_array`."""

    low: float | None
    high: float | None
    low_open: bool
    high_open: bool
    allow_inf: bool


class InputError(ValueError):
    """An input is outside its valid range. The message names the field, value and range."""


def _describe(value: object) -> str:
    """The value as given: short for a float when that loses nothing (0.5000001 stays itself)."""
    if not isinstance(value, float):
        return repr(value)
    short = f"{value:.6g}"
    return short if float(short) == value else repr(value)


def real(
    field: str,
    value: object,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = True,
    high_open: bool = False,
    allow_inf: bool = False,
) -> float:
    """Return ``value`` as a float, or raise :class:`InputError` if it is not a real number
    in the interval given by ``low``/``high`` (open or closed at each end)."""
    valid = lambda: _range_text(low, high, low_open, high_open)  # formatted only for an error
    if isinstance(value, bool) or not isinstance(value, (Real, np.floating, np.integer)):
        raise InputError(
            f"{field} = {_describe(value)} is not a real number; valid range: {valid()}"
        )
    try:
        x = float(value)
    except OverflowError:  # an int beyond float64
        raise InputError(f"{field} = {value!r} is out of range; valid range: {valid()}") from None
    if math.isnan(x) or (math.isinf(x) and not allow_inf):
        raise InputError(f"{field} = {x} is not finite; valid range: {valid()}")
    below = low is not None and (x <= low if low_open else x < low)
    above = high is not None and (x >= high if high_open else x > high)
    if below or above:
        raise InputError(f"{field} = {_describe(x)} is out of range; valid range: {valid()}")
    return x


def integer(field: str, value: object, low: int | None = None, high: int | None = None) -> int:
    """Return ``value`` as an int, or raise :class:`InputError` if it is not an integer (bools are
    not) in [low, high]."""
    if (
        isinstance(value, bool)
        or not isinstance(value, (int, np.integer))
        or (low is not None and value < low)
        or (high is not None and value > high)
    ):
        valid = "integer" + (
            f" in [{low}, {high}]"
            if low is not None and high is not None
            else f" ≥ {low}"
            if low is not None
            else f" ≤ {high}"
            if high is not None
            else ""
        )
        raise InputError(f"{field} = {value!r} is not valid; valid range: {valid}")
    return int(value)


def real_array(field: str, values: ArrayLike, **bounds: Unpack[Bounds]) -> np.ndarray:
    """Vector form of :func:`real`: every element checked, the first offender named."""
    numeric = isinstance(values, np.ndarray) and values.dtype.kind in "fiu"
    try:
        shape = np.shape(values)
        flat = (
            values.ravel()
            if isinstance(values, np.ndarray) and numeric
            else np.asarray(values, dtype=object).ravel()
        )
    except (ValueError, RecursionError):  # ragged or absurdly nested
        raise InputError(f"{field} is not a number or a flat sequence of numbers") from None
    if flat.size == 0:
        raise InputError(f"{field} is empty; give at least one value")
    try:
        # elements must be real numbers themselves: numpy would also convert "0.1", True or 1+0j
        typed = numeric or all(
            isinstance(v, (Real, np.floating, np.integer)) and not isinstance(v, (bool, np.bool_))
            for v in flat
        )
        out = np.asarray(values, dtype=np.float64).ravel()
        ok = typed and _all_within(out, **bounds)
    except (
        TypeError,
        ValueError,
        OverflowError,
    ):  # (an int or Fraction beyond float64: OverflowError)
        ok = False
    if not ok:  # slow path only to name the first offending element
        out = np.array(
            [
                real(f"{field}[{i}]" if flat.size > 1 else field, v, **bounds)
                for i, v in enumerate(flat)
            ]
        )
    return out.reshape(shape)


def _all_within(
    x: np.ndarray,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = True,
    high_open: bool = False,
    allow_inf: bool = False,
) -> bool:
    good = ~np.isnan(x) & (np.isfinite(x) | allow_inf)
    if low is not None:
        good &= (x > low) if low_open else (x >= low)
    if high is not None:
        good &= (x < high) if high_open else (x <= high)
    return bool(np.all(good))


def admitted_range(
    admits: Callable[[np.ndarray], np.ndarray], lowest: float = 1e-320, highest: float = 1e308
) -> tuple[float, float]:
    """The smallest and largest positive x with ``admits(x)`` true (an array predicate, true on
    one interval), to 1e-12 relative: a grid of decades, then bisection in log x; NaNs if none. For
    error messages that state the valid range of a derived limit."""
    grid = np.logspace(np.log10(lowest), np.log10(highest), 629)
    ok = np.asarray(admits(grid), dtype=bool)
    if not ok.any():
        return math.nan, math.nan
    first, last = np.flatnonzero(ok)[[0, -1]]

    def edge(inside: float, outside: float) -> float:
        for _ in range(60):
            middle = math.sqrt(inside) * math.sqrt(outside)
            inside, outside = (
                (middle, outside) if bool(admits(np.array([middle]))[0]) else (inside, middle)
            )
        return inside

    low = grid[first] if first == 0 else edge(grid[first], grid[first - 1])
    high = grid[last] if last == grid.size - 1 else edge(grid[last], grid[last + 1])
    return float(low), float(high)


def choice(field: str, value: object, options: tuple[T, ...]) -> T:
    """Return ``value`` if it is one of ``options``, else raise :class:`InputError`."""
    if value not in options:
        raise InputError(
            f"{field} = {value!r} is not valid; choose one of {', '.join(map(repr, options))}"
        )
    return cast(T, value)  # equal to one of ``options``, checked above


def _range_text(low: float | None, high: float | None, low_open: bool, high_open: bool) -> str:
    if low is None and high is None:
        return "any finite real number"
    if high is None:
        return f"{'>' if low_open else '≥'} {low:g}"
    if low is None:
        return f"{'<' if high_open else '≤'} {high:g}"
    return f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"
