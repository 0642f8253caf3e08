"""The results of impact simulations: :class:`ImpactResult` (one impact or a batch) and the time
history :class:`Trajectory`; and :class:`IntegrationError`, raised instead of a result."""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

if TYPE_CHECKING:
    import pandas as pd

#: A field of an ImpactResult: a float (or bool, int, str) for one impact, an array for a batch.
Value = float | np.ndarray

#: The unit of every result field (SI; "1" for a pure number, "" for a label or flag): for reprs,
#: tables and the units recorded in output files.
UNITS = {
    "v_impact": "m/s",
    "e_n": "1",
    "v_rebound": "m/s",
    "energy_loss": "J",
    "kinetic_energy": "J",
    "stuck": "",
    "t_contact": "s",
    "t_max": "s",
    "t_separation": "s",
    "contact_time": "s",
    "alpha_max": "m",
    "force_max": "N",
    "a_max": "m",
    "alpha_end": "m",
    "energy_drift": "J",
    "steps": "1",
    "Ws": "J",
    "v_stick": "m/s",
    "e_n_closed": "1",
    "de_n": "1",
    "dW": "J",
    "zeta": "1",
    "regime": "",
    "separation": "",
    "W_branch": "J",
    "W_damping": "J",
    "energy_residual": "J",
    "damping": "",
    "eta_n": "kg/s, 1/s or 1/(m·s), by the damping model (dynamics.physics.damping)",
    "status": "",
    # trajectories
    "t": "s",
    "alpha": "m",
    "alpha_dot": "m/s",
    "Fn": "N",
    "a": "m",
    "kinetic": "J",
    "potential": "J",
    "dissipated": "J",
    "energy": "J",
}


#: The fields of a batch result that hold one value for the whole batch, not one an impact.
BATCH_LEVEL = frozenset({"separation", "damping", "eta_n", "trajectory", "timing"})


def _dataframe(columns: dict) -> pd.DataFrame:
    """A pandas DataFrame of ``columns``, with each column's unit in ``attrs["units"]``."""
    try:
        import pandas as pd
    except ImportError as exc:  # pandas is optional: only this method needs it
        raise ImportError("to_dataframe needs pandas (pip install pandas)") from exc
    frame = pd.DataFrame(columns)
    frame.attrs["units"] = {name: UNITS.get(name, "") for name in columns}
    return frame


def _span(values: np.ndarray, unit: str) -> str:
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return "none finite"
    low, high = finite.min(), finite.max()
    return (f"{low:.4g} {unit}" if low == high else f"{low:.4g}–{high:.4g} {unit}").rstrip()


class IntegrationError(RuntimeError):
    """The solver failed (step limit reached, an event not found, or the energy balance lost): no
    result is returned."""


@dataclass(frozen=True)
class Trajectory:
    """Time history of one impact, SI units. Energies [J] are relative to the instant of contact:
    ``kinetic + potential + dissipated`` is the impact kinetic energy throughout."""

    t: np.ndarray
    alpha: np.ndarray
    alpha_dot: np.ndarray
    Fn: np.ndarray  # the elastic-adhesive force of the branch (without the damping force)
    a: np.ndarray
    kinetic: np.ndarray
    potential: np.ndarray
    dissipated: np.ndarray  # in contact the work of damping so far; after separation all lost

    @property
    def energy(self) -> np.ndarray:
        return self.kinetic + self.potential + self.dissipated

    def __repr__(self) -> str:
        return (
            f"Trajectory({self.t.size} samples, t {_span(self.t, 's')}, "
            f"alpha {_span(self.alpha, 'm')}, Fn {_span(self.Fn, 'N')})"
        )

    def to_dataframe(self) -> pd.DataFrame:
        """The samples as a pandas DataFrame, one column a field (units in ``.attrs["units"]``)."""
        return _dataframe({f.name: getattr(self, f.name) for f in fields(self)})

    def alpha_at(self, t: npt.ArrayLike) -> np.ndarray:
        """alpha at times ``t`` (within the trajectory) by cubic Hermite interpolation of the
        samples, with alpha_dot as the slope: the force jumps sit on samples, so each piece is
        smooth."""
        from scipy.interpolate import CubicHermiteSpline

        keep = np.r_[True, np.diff(self.t) > 0]
        return CubicHermiteSpline(self.t[keep], self.alpha[keep], self.alpha_dot[keep])(
            np.asarray(t, dtype=np.float64)
        )


#: The sampled quantities of a trajectory, in order.
TRAJECTORY_FIELDS = tuple(f.name for f in fields(Trajectory))


@dataclass(frozen=True)
class ImpactResult:
    """Outcome of one impact (float fields) or of a batch (array fields, one entry per impact).

    From the integrated state: ``e_n``, ``v_rebound`` [m/s], ``energy_loss`` [J] (kinetic energy
    before minus after; the whole impact energy for a stuck pair), ``stuck``, the event times
    ``t_contact``, ``t_max``, ``t_separation`` and ``contact_time`` [s] (inf when stuck),
    ``alpha_max`` [m], ``force_max`` [N], ``a_max`` [m] at maximum compression (for a damped
    pair that settled while loading, at the settled state: docs/physics.md), ``alpha_end`` [m]
    (separation, the turning point in tension, or where a damped pair settled), ``energy_drift``
    [J] (the energy of the integrated state along the branch, kinetic plus stored, minus its value
    at contact: the larger deviation of the two event states, maximum compression and the end)
    and ``steps``. Closed form beside them, computed from the pair outside the compiled program:
    ``Ws``, ``v_stick``, ``e_n_closed``, and the differences ``de_n = e_n − e_n_closed`` and
    ``dW = energy_loss − Ws`` (for rebounds).
    ``zeta`` and ``regime`` say whether JKR contact applies (:mod:`dynamics.physics.regime`).

    The energy budget, each term from the integrated state: ``W_branch`` [J] is the energy left on
    the branch at the end (Ws of the rule at separation; for a bound pair what it holds at its
    turning point in tension, or where a damped pair settled, its motion's energy included),
    ``W_damping`` [J] the work of the damping force (integrated as a state of its own), and
    ``energy_residual`` = energy_loss − W_branch − W_damping. ``damping`` (the model) and
    ``eta_n`` are those of the call (:class:`dynamics.physics.damping.Damping`); with damping,
    ``e_n_closed``, ``de_n`` and ``dW`` still compare with the elastic closed form, so they
    measure the effect of damping.
    """

    v_impact: Value
    separation: str
    e_n: Value
    v_rebound: Value
    energy_loss: Value
    kinetic_energy: Value
    stuck: Value
    t_contact: Value
    t_max: Value
    t_separation: Value
    contact_time: Value
    alpha_max: Value
    force_max: Value
    a_max: Value
    alpha_end: Value
    energy_drift: Value
    steps: Value
    Ws: Value
    v_stick: Value
    e_n_closed: Value
    de_n: Value
    dW: Value
    #: DMT–JKR transition parameter (8.112) of each pair and its regime ("JKR", "transition",
    #: "DMT", "Hertz"); the JKR model integrated here does not hold in the DMT regime.
    zeta: Value
    regime: Value
    W_branch: Value
    W_damping: Value
    energy_residual: Value
    trajectory: Trajectory | tuple[Trajectory, ...] | None = None
    #: Wall-clock seconds of the call: ``compile`` (compiling or loading programs; 0 when this
    #: process had them already) and ``run``; ``programs`` lists where each program came from
    #: ("compiled" or "loaded" from the disk cache).
    timing: dict | None = None
    damping: str = "none"
    eta_n: float = 0.0
    #: How each impact's integration ended: "ok", or the name of the failure
    #: (dynamics.numerics.status.Status); only ``simulate_impacts(..., throw=False)`` returns
    #: failed impacts, with NaN in their integrated fields.
    status: str | np.ndarray = "ok"

    def __len__(self) -> int:
        return int(np.size(self.v_impact))

    def __getitem__(self, i: int) -> ImpactResult:
        """The i-th impact of a batch, as a result with float fields."""
        values = {f.name: getattr(self, f.name) for f in fields(self)}
        out = {k: np.asarray(v)[i].item() for k, v in values.items() if k not in BATCH_LEVEL}
        traj = self.trajectory[i] if isinstance(self.trajectory, tuple) else None
        return ImpactResult(
            **out,
            separation=self.separation,
            trajectory=traj,
            timing=self.timing,
            damping=self.damping,
            eta_n=self.eta_n,
        )

    def __repr__(self) -> str:
        if np.ndim(self.v_impact) == 0:
            outcome = "stuck" if self.stuck else f"v_rebound={self.v_rebound:.6g} m/s"
            return (
                f"ImpactResult(v_impact={self.v_impact:.6g} m/s, e_n={self.e_n:.10g} "
                f"({self._reference()}), {outcome}, "
                f"contact_time={self.contact_time:.4g} s, alpha_max={self.alpha_max:.4g} m, "
                f"{self.steps} steps, separation={self.separation!r})"
            )
        stuck = int(np.count_nonzero(self.stuck))
        return (
            f"ImpactResult({len(self)} impacts, separation={self.separation!r}, "
            f"v_impact {_span(np.asarray(self.v_impact), 'm/s')}, "
            f"e_n {_span(np.asarray(self.e_n), '')}, {stuck} stuck, {self._reference()})"
        )

    def _reference(self) -> str:
        """What e_n is checked against. Undamped: the closed form, and e_n's deviation from it.
        Damped: the elastic closed form holds no longer (de_n is the effect of damping, not an
        error), so the energy budget is the reference: the work of damping and the budget's
        residual (KE_in − KE_out − W_branch − W_damping) relative to the impact energy."""
        residual = np.abs(np.asarray(self.energy_residual) / np.asarray(self.kinetic_energy))
        if np.ndim(self.v_impact) == 0:
            if self.damping == "none":
                return f"closed form {self.e_n_closed:.10g}, Δ {self.de_n:.2g}"
            return (
                f"{self.damping} damping: W_damping {self.W_damping:.4g} J, energy budget "
                f"residual {float(residual):.2g} of KE; elastic closed form, no damping: "
                f"{self.e_n_closed:.10g}"
            )
        if self.damping == "none":
            return f"max |Δe_n| {np.max(np.abs(self.de_n)):.2g}"
        return f"{self.damping} damping: max |energy budget residual|/KE {np.max(residual):.2g}"

    def to_dataframe(self) -> pd.DataFrame:
        """The impacts as a pandas DataFrame, one row an impact and one column a field (units in
        ``.attrs["units"]``; trajectories and timing left out: see Trajectory.to_dataframe)."""
        n = len(self)  # batch-level fields (separation, damping) repeated on every row
        return _dataframe(
            {
                f.name: np.broadcast_to(np.asarray(getattr(self, f.name)), (n,))
                for f in fields(self)
                if f.name not in ("trajectory", "timing")
            }
        )

    def as_dict(self) -> dict:
        """Plain Python values (lists for batches), JSON-ready except that inf stays inf."""
        out = {}
        for f in fields(self):
            if f.name in ("trajectory", "timing"):
                continue
            v = getattr(self, f.name)
            out[f.name] = v if isinstance(v, str) else np.asarray(v).tolist()
        return out


@dataclass(frozen=True, eq=False)
class ImpactOutcomes(Mapping):
    """Closed-form outcomes of impacts (:func:`dynamics.physics.jkr.impact_outcomes`; arrays, one
    entry an impact): read as attributes (``o.e_n``) or, like a dict of arrays, by name
    (``o["e_n"]``, ``o.items()``). ``e_n``, ``v_rebound`` [m/s] and ``stuck`` from e_n = [1 −
    (v_s/v)²]^½; the energy lost [J] (Ws for a rebound, the whole impact energy for a stuck pair);
    the state at maximum compression from the energy balance: ``alpha_max`` [m], ``force_max`` [N],
    ``a_max`` [m]."""

    v_impact: np.ndarray
    e_n: np.ndarray
    v_rebound: np.ndarray
    stuck: np.ndarray
    energy_loss: np.ndarray
    kinetic_energy: np.ndarray
    alpha_max: np.ndarray
    force_max: np.ndarray
    a_max: np.ndarray

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in _OUTCOME_FIELDS:
            raise KeyError(name)
        return getattr(self, name)

    def __iter__(self) -> Iterator[str]:
        return iter(_OUTCOME_FIELDS)

    def __len__(self) -> int:  # (a mapping's: its fields; the impacts are np.size(o.v_impact))
        return len(_OUTCOME_FIELDS)

    def __repr__(self) -> str:
        speeds, e_n = (np.asarray(x, dtype=float) for x in (self.v_impact, self.e_n))
        stuck = int(np.count_nonzero(self.stuck))
        return (
            f"ImpactOutcomes({speeds.size} impacts, closed form, v_impact {_span(speeds, 'm/s')}, "
            f"e_n {_span(e_n, '')}, {stuck} stuck)"
        )

    def to_dataframe(self):
        """The impacts as a pandas DataFrame, one row an impact (units in ``.attrs["units"]``)."""
        return _dataframe({name: np.atleast_1d(value) for name, value in self.items()})


_OUTCOME_FIELDS = tuple(f.name for f in fields(ImpactOutcomes))
