"""The impacts of a run whose integration failed (``simulate_impacts(..., throw=False)``): how many,
of which :class:`~dynamics.numerics.status.Status`, the speed of the first, and the advice of each
status's message. A scene run and a streamed sweep count them the same way, the sweep a chunk at a
time (:mod:`dynamics.app.sweep`), so that one failed impact is reported beside the complete outputs
instead of aborting the run."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from ..numerics.status import Status, message
from ..physics.results import ImpactResult
from ..physics.validation import InputError
from .scene import Scene

#: The status of an impact whose integration ended on its events.
OK = Status.ok.name


class Stopped(InputError):
    """A run stopped before its output was in place (a full disk, a lost Dask cluster), its
    output folder as it was; ``resumable``: its finished chunks are kept, and the same command
    resumes it (the command line names it)."""

    def __init__(self, text: str, resumable: bool = False):
        super().__init__(text)
        self.resumable = resumable


def succeeded(status: npt.ArrayLike | None, size: int) -> np.ndarray:
    """Which of ``size`` impacts succeeded: a boolean mask from their ``status`` column (numpy
    strings from a result, Python strings from a Parquet table), or all of them where a table has
    no status column (``status`` None)."""
    if status is None:
        return np.ones(size, dtype=bool)
    return np.broadcast_to(np.asarray(status) == OK, (size,))


def successes(batch: ImpactResult) -> list[ImpactResult]:
    """The impacts of ``batch`` that succeeded, a result each: what a figure can draw."""
    return [batch[int(i)] for i in np.flatnonzero(succeeded(batch.status, len(batch)))]


def count_labels(labels: npt.ArrayLike) -> dict[str, int]:
    """How many times each label occurs (a string column: ``status``, ``regime``), by label."""
    names, counts = np.unique(np.asarray(labels, dtype=str), return_counts=True)
    return dict(zip(names.tolist(), counts.tolist()))


@dataclass
class Failures:
    """The failed impacts of ``scene``'s run, gathered with :meth:`add` in the order of the
    impacts."""

    scene: Scene = field(repr=False)
    impacts: int = 0
    counts: dict[str, int] = field(default_factory=dict)  # failed impacts, by status
    first_speed: float | None = None  # v_impact of the first failed impact [m/s]

    @classmethod
    def of(cls, scene: Scene, status: npt.ArrayLike, v_impact: npt.ArrayLike) -> Failures:
        """The failures of a whole batch at once."""
        failures = cls(scene)
        failures.add(status, v_impact)
        return failures

    def add(self, status: npt.ArrayLike, v_impact: npt.ArrayLike) -> None:
        """The next impacts' ``status`` column and speeds."""
        v = np.atleast_1d(np.asarray(v_impact))
        failed = ~succeeded(status, v.size)
        self.impacts += v.size
        if not failed.any():
            return
        for name, count in count_labels(np.asarray(status)[failed]).items():
            self.counts[name] = self.counts.get(name, 0) + count
        if self.first_speed is None:
            self.first_speed = float(v[failed][0])

    @property
    def failed(self) -> int:
        return sum(self.counts.values())

    @property
    def all_failed(self) -> bool:
        """Whether no impact succeeded (the command's exit status is then 1)."""
        return self.impacts > 0 and self.failed == self.impacts

    def _statuses(self) -> list[str]:
        """The statuses that occurred, in the order of :class:`Status`."""
        return [s.name for s in Status if s.name in self.counts]

    def advice(self) -> dict[str, str]:
        """Each status's message (:func:`dynamics.numerics.status.message`) for the scene's
        solver settings."""
        s = self.scene
        eta_n = s.damping.eta_n if s.damping.model != "none" else None
        return {
            name: message(
                Status[name], rtol=s.rtol, atol=s.atol, max_steps=s.max_steps, eta_n=eta_n
            )
            for name in self._statuses()
        }

    def text(self) -> str | None:
        """One line saying how many impacts failed and why; None where none did."""
        if not self.failed:
            return None
        counts = ", ".join(f"{name}: {self.counts[name]}" for name in self._statuses())
        advice = self.advice()
        why = (
            "; ".join(advice.values())
            if len(advice) == 1
            else "; ".join(f"{name}: {text}" for name, text in advice.items())
        )
        return (
            f"{self.failed} of {self.impacts} impacts failed ({counts}; first at v = "
            f"{self.first_speed:.6g} m/s): their integrated fields are NaN; {why}"
        )

    def as_json(self) -> dict:
        """What results.json says of them (``counts`` and ``advice`` by status)."""
        return {
            "impacts": self.impacts,
            "failed": self.failed,
            "counts": {name: self.counts[name] for name in self._statuses()},
            "first_v_impact": self.first_speed,
            "advice": self.advice(),
            "text": self.text(),
        }


def summary_lines(failures: Failures | None) -> list[str]:
    """What a printed summary adds for ``failures`` (None: the run integrated nothing): a blank
    line and their line, or nothing where no impact failed."""
    text = failures.text() if failures is not None else None
    return ["", text] if text else []
