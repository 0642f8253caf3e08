"""numpy's element-wise functions that the result code uses, for plain Python floats.

A batch's results are checked and set beside the closed form as numpy arrays; a single impact's
are plain floats, and the same functions take them with ``xp=floats`` instead of ``xp=numpy``
(the array API's namespace argument, as :func:`dynamics.physics.scaling.normal` takes
``xp=jax.numpy``). One piece of code serves both. On one-element arrays each numpy call costs ~1 µs,
about as much as the float arithmetic of the whole single-impact check.

Each function follows its numpy namesake for floats, NaN included: ``maximum`` and ``minimum``
return NaN if either argument is NaN (Python's ``max`` and ``min`` depend on the order).
"""

from __future__ import annotations

import math

abs = math.fabs  # noqa: A001 (numpy's name; fabs, like np.abs, clears the sign of -0.0 and NaN)


def sqrt(x: float) -> float:
    return math.sqrt(x) if x >= 0.0 else math.nan  # NaN below 0, as numpy (math raises)


def logical_not(x: bool) -> bool:
    return not x


def any(x: bool) -> bool:  # noqa: A001 (numpy's name, as np.any)
    return bool(x)


def where(condition: bool, x: float, y: float) -> float:
    return x if condition else y


def maximum(x: float, y: float) -> float:
    return x if x >= y or x != x else y


def minimum(x: float, y: float) -> float:
    return x if x <= y or x != x else y
