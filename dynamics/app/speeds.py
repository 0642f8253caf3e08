"""The impact speeds of a scene, made a chunk at a time: a sweep of 10⁷ speeds never holds them all.

A scene gives its speeds as a list, or as a range ``{start, stop, num, spacing}`` (docs/scenes.md),
in m/s or in multiples of the sticking velocity (then ``factor`` = v_s). A range's i-th speed is
computed from i alone, the way numpy computes ``linspace`` and ``geomspace`` (the endpoints exact),
so any slice of it equals the same slice of the whole range bit for bit.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, eq=False)
class Speeds:
    """Listed speeds (``listed``), or the range start..stop of ``num`` speeds, ``spacing`` "log"
    or "linear", each times ``factor``. All in m/s once multiplied."""

    listed: np.ndarray | None = None
    start: float = 0.0
    stop: float = 0.0
    num: int = 0
    spacing: str = "log"
    factor: float = 1.0

    @property
    def size(self) -> int:
        return self.listed.size if self.listed is not None else self.num

    def chunk(self, lo: int, hi: int) -> np.ndarray:
        """Speeds lo..hi−1 [m/s]."""
        if self.listed is not None:
            return self.listed[lo:hi].copy()
        hi = min(hi, self.num)
        if self.spacing == "log":
            values = 10.0 ** _linear(np.log10(self.start), np.log10(self.stop), self.num, lo, hi)
        else:
            values = _linear(self.start, self.stop, self.num, lo, hi)
        if lo == 0 and hi > 0:
            values[0] = self.start
        if hi == self.num and self.num > 1:
            values[-1] = self.stop
        return values * self.factor if self.factor != 1.0 else values

    def array(self) -> np.ndarray:
        return self.chunk(0, self.size)

    def extremes(self) -> np.ndarray:
        """The slowest and the fastest speed [m/s] (a range is monotonic: its two ends)."""
        if self.listed is not None:
            return np.array([self.listed.min(), self.listed.max()])
        return np.sort(np.concatenate([self.chunk(0, 1), self.chunk(self.num - 1, self.num)]))

    def identity(self) -> bytes:
        """What the speeds are made from, for content keys: the same bytes for the same speeds."""
        if self.listed is not None:
            return b"listed:" + np.ascontiguousarray(self.listed, dtype=np.float64).tobytes()
        return repr(("range", self.start, self.stop, self.num, self.spacing, self.factor)).encode()


def _linear(start: float, stop: float, num: int, lo: int, hi: int) -> np.ndarray:
    """Elements lo..hi−1 of ``np.linspace(start, stop, num)``: start + i·step."""
    i = np.arange(lo, hi, dtype=np.float64)
    if num <= 1:
        return i * (stop - start) + start
    step = (stop - start) / (num - 1)
    return (i / (num - 1) * (stop - start) if step == 0.0 else i * step) + start
