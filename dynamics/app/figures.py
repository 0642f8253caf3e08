"""Figures of a scene run (matplotlib; PNG, SVG or PDF): Figs. 8.21 and 8.22 of the seed with the
simulation on them, and time histories of representative impacts.

A figure is named by its PNG file (``SCENE_FIGURES``); :class:`Style` says in which formats it is
written (each file the same stem) and at what resolution. Every line and mark is in a legend, and
numbers are formatted so that a zero reads 0 (:func:`number`), never -0.000."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np

from ..physics import hamaker, jkr, oblique
from ..physics.bodies import Pair
from ..physics.jkr import JKRConstants
from ..physics.results import ImpactResult, Trajectory

if TYPE_CHECKING:
    from matplotlib.figure import Figure


@dataclass(frozen=True)
class Points:
    """The points :func:`restitution` draws, on their own: what a painter is handed instead of the
    batch, which may hold every impact's trajectory (dynamics.app.painter), and what a streamed
    sweep picked (dynamics.app.sweep_summary)."""

    v_impact: np.ndarray
    e_n: np.ndarray


class Layout(NamedTuple):
    """A figure's size [in] and its axes: ``Figure.subplots(*grid, sharex=sharex)``."""

    figsize: tuple[float, float]
    grid: tuple[int, ...] = ()
    sharex: bool = False


#: One axes, and the two of a time history (one above the other, one time axis).
ONE_PANEL = Layout((6.4, 4.8))
TWO_PANELS = Layout((6.4, 6.4), (2, 1), sharex=True)

#: The figures of a scene run, in the order they are listed, and their layouts; and the same
#: figures, the costliest to draw first (measured).
SCENE_FIGURES = ("force_approach.png", "restitution.png", "time_history.png", "energy.png")
LAYOUTS = dict(zip(SCENE_FIGURES, (ONE_PANEL, ONE_PANEL, TWO_PANELS, ONE_PANEL)))
BY_COST = ("time_history.png", "force_approach.png", "restitution.png", "energy.png")

#: Ticks made ahead on each axis of a blank figure: the figures here use 8 to 11.
_TICKS = 11

#: The file formats a figure can be written in, and the resolution [dots per inch]: the default
#: and the valid range (PNG's pixels; the vector formats keep it for any raster part).
FORMATS = ("png", "svg", "pdf")
DPI = 120
DPI_RANGE = (20, 1200)


@dataclass(frozen=True)
class Style:
    """The formats (of FORMATS) each figure is written in, and its resolution [dpi]."""

    formats: tuple[str, ...] = ("png",)
    dpi: int = DPI


def files(names: Sequence[str], style: Style = Style()) -> list[str]:
    """The files of the figures ``names`` (their PNG names) in ``style``'s formats."""
    return [str(Path(name).with_suffix(f".{fmt}")) for name in names for fmt in style.formats]


def number(x: float | np.ndarray, digits: int = 3, decimals: int | None = None) -> str:
    """``x`` to ``digits`` significant digits, or to ``decimals`` places where given (for values
    of order one whose zero is made of rounding, as a force of -4e-17 Fc), and a zero, or what
    rounds to one, as 0: a legend that reads "-0.000" shows a sign that is not there."""
    x = float(x)  # (one impact's field: a float, or a 0-d array)
    text = f"{x:.{digits}g}" if decimals is None else f"{x:.{decimals}f}"
    return "0" if float(text) == 0.0 else text


def _figure(layout: Layout) -> tuple[Figure, Any]:
    """A figure of ``layout`` and its axes: one made ahead by :func:`prepare` if there is one
    left, else a new one (:func:`_blank`)."""
    made = _blanks.get(layout)
    return made.pop() if made else _blank(layout)


def _blank(layout: Layout, ticks: int = 0) -> tuple[Figure, Any]:
    """A new figure of ``layout`` and its axes, with ``ticks`` ticks made on each axis. Made
    without pyplot: no global figure registry to close, no interactive backend, and pyplot's
    import (~0.3 s) saved; ``savefig`` draws PNGs with Agg."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=layout.figsize)
    # fixed margins that fit these figures' labels: tight_layout would draw each figure once more
    # only to measure its text (~40 % of a figure's time, measured)
    fig.subplots_adjust(left=0.13, right=0.97, bottom=0.1, top=0.93, hspace=0.1)
    axes = fig.subplots(*layout.grid, sharex=layout.sharex)
    if ticks:  # ~1 ms a tick; an axis draws as many as its locator asks for, made or not
        for ax in np.atleast_1d(axes):
            ax.xaxis.get_major_ticks(ticks)
            ax.yaxis.get_major_ticks(ticks)
    return fig, axes


#: Blank figures made ahead by :func:`prepare`, by layout.
_blanks: dict[Layout, list[tuple[Figure, Any]]] = {}


def prepare(names: Sequence[str] = SCENE_FIGURES) -> None:
    """Make the blank figures of the figures ``names`` (of SCENE_FIGURES) ahead, axes and ticks
    included, for :func:`_figure` to hand out: ~15 ms a figure that a painter spends while it
    waits for the data, not after (dynamics.app.painter). The figures drawn are the same."""
    for name in names:
        layout = LAYOUTS[name]
        _blanks.setdefault(layout, []).append(_blank(layout, _TICKS))


def _trajectory(r: ImpactResult) -> Trajectory:
    """The trajectory of one impact (run with ``trajectory=True``)."""
    if not isinstance(r.trajectory, Trajectory):
        raise ValueError("the figures need single impacts run with trajectory=True")
    return r.trajectory


def _label(r: ImpactResult, v_stick: float) -> str:
    return f"v_ni/v_s = {number(r.v_impact / v_stick)}" + (
        " (stuck)" if r.stuck else f", e_n = {number(r.e_n)}"
    )


#: Line widths of the simulated paths on the force–approach figure, the fastest impact's first:
#: every path lies on the one JKR branch, so each is drawn narrower than the one before, on top of
#: it, and a slow (stuck) path shows inside a faster one instead of hiding under it.
_PATH_WIDTHS = (6.0, 3.5, 1.5)


def force_approach(
    pair: Pair,
    impacts: Sequence[ImpactResult],
    separation: str,
    path: Path,
    style: Style = Style(),
) -> None:
    """Fn/Fc against alpha/|alpha_s| along the stable branch (8.97, 8.102; Fig. 8.21) with the
    simulated paths of the impacts up to 3·v_s (faster ones would dwarf the adhesive part), the
    jumps at contact and separation, and the points A (contact), S (alpha_s) and C (pull-off)."""
    from matplotlib.lines import Line2D

    c = jkr.jkr_constants(pair)
    v_stick = c.sticking_velocity(separation)
    slow = [r for r in impacts if r.v_impact <= 3.0 * v_stick]
    impacts = sorted(slow or [min(impacts, key=lambda r: r.v_impact)], key=lambda r: -r.v_impact)
    a_top = max(float(np.max(_trajectory(r).a)) for r in impacts)
    a = np.linspace(c.a_s, max(a_top, 1.5 * c.a0), 600)
    fig, ax = _figure(ONE_PANEL)
    ax.plot(
        jkr.approach(pair, a) / -c.alpha_s,
        jkr.force(pair, a) / c.Fc,
        color="0.8",
        lw=9,
        label="JKR branch (Johnson, Kendall & Roberts 1971; eqs. 8.97, 8.102)",
    )
    for k, r in enumerate(impacts):
        tr = _trajectory(r)
        on = tr.a > 0
        (line,) = ax.plot(
            tr.alpha[on] / -c.alpha_s,
            tr.Fn[on] / c.Fc,
            lw=_PATH_WIDTHS[min(k, len(_PATH_WIDTHS) - 1)],
            color=f"C{k}",
            solid_capstyle="butt",
            label="simulated, " + _label(r, v_stick),
        )
        jumps = [(0.0, c.F_contact)] + ([] if r.stuck else [(r.alpha_end, tr.Fn[on][-1])])
        for x, y in jumps:  # the force jumps at contact (0 to -8/9 Fc) and at separation (to 0)
            ax.plot([x / -c.alpha_s] * 2, [0.0, y / c.Fc], ls="--", lw=1.0, color=line.get_color())
    _branch_points(ax, c)
    extra = [
        Line2D(
            [], [], ls="--", lw=1.0, color="0.3", label="force jump at contact and at separation"
        ),
        Line2D([], [], ls="none", marker="o", ms=4, color="k", label=_POINTS_LABEL),
    ]
    ax.set(
        xlabel=r"approach $\alpha/|\alpha_s|$",
        ylabel=r"force $F_n/F_c$",
        title=f"Force–approach ({separation} rule)",
    )
    handles, _ = ax.get_legend_handles_labels()
    ax.legend(handles=handles + extra, fontsize=7, loc="upper left")
    _save(fig, path, style)


def restitution(
    pair: Pair, result: Points, separation: str, path: Path, style: Style = Style()
) -> None:
    """e_n against v_ni/v_s on a log axis: the closed form (8.122, Fig. 8.22, zero below v_s) over
    the speeds of the integrated impacts, which are drawn on it, the rebounds and the stuck
    impacts (e_n = 0) apart, and v_s marked. A log axis, because a sweep's speeds are spread over
    decades: on a linear axis of v_s/v_ni the rebounds crowd into [0, 1] and the stuck impacts
    stretch the axis."""
    v_stick = jkr.sticking_velocity(pair, separation)
    x = np.asarray(result.v_impact) / v_stick
    e_n = np.asarray(result.e_n)
    low, high = min(float(np.min(x)), 0.5), max(float(np.max(x)), 2.0)
    curve = np.unique(np.concatenate([np.geomspace(low, high, 600), [1.0]]))  # the kink at v_s
    fig, ax = _figure(ONE_PANEL)
    ax.plot(
        curve,
        jkr.restitution(pair, curve * v_stick, separation),
        color="0.6",
        lw=3,
        label="closed form, elastic (Thornton & Ning 1998):\n"
        + r"$e_n=[1-(v_s/v_{ni})^2]^{1/2}$ above $v_s$, 0 below",
    )
    many = x.size > 200  # thousands of open circles would merge into a band: small dots instead
    stuck = e_n == 0.0
    for mask, marker, colour, what in (
        (~stuck, "o", "C3", "rebounds"),
        (stuck, "x", "C0", "stuck"),
    ):
        if mask.any():
            ax.plot(
                x[mask],
                e_n[mask],
                "." if many else marker,
                ms=2 if many else 6,
                mfc="none" if marker == "o" and not many else colour,
                color=colour,
                label=f"time integration: {what}"
                + (" (e_n = 0)" if what == "stuck" else "")
                + f", {int(mask.sum())} drawn",
            )
    ax.axvline(1.0, color="k", ls=":", lw=0.8, label=r"$v_{ni} = v_s$ (sticking velocity)")
    ax.set(
        xscale="log",
        xlabel=r"impact speed $v_{ni}/v_s$",
        ylabel=r"coefficient of restitution $e_n$",
        xlim=(low / 1.15, high * 1.15),
        ylim=(-0.04, 1.04),
        title=f"Coefficient of restitution ({separation} rule)",
    )
    ax.legend(fontsize=7, loc="lower right")  # above v_s no point lies below the curve
    _save(fig, path, style)


def time_history(
    pair: Pair,
    impacts: Sequence[ImpactResult],
    separation: str,
    path: Path,
    style: Style = Style(),
) -> None:
    """alpha(t) and Fn(t) of representative impacts, each scaled by its own maximum (impacts of
    very different speeds share the axes), time in units of each one's contact time."""
    v_stick = jkr.sticking_velocity(pair, separation)
    fig, (top, bottom) = _figure(TWO_PANELS)
    for r in impacts:
        tr = _trajectory(r)
        scale = r.contact_time if np.isfinite(r.contact_time) else tr.t[-1] - r.t_contact
        t = (tr.t - r.t_contact) / scale
        top.plot(
            t,
            tr.alpha / r.alpha_max,
            label=_label(r, v_stick) + f", α_max = {number(r.alpha_max)} m",
        )
        bottom.plot(t, tr.Fn / r.force_max, label=f"F_max = {number(r.force_max)} N")
    top.set(ylabel=r"$\alpha/\alpha_{max}$", title="Time histories (t = 0 at contact)")
    bottom.set(
        ylabel=r"$F_n/F_{max}$",
        xlabel=r"$t/t_c$ (stuck pairs: to the first turning point in tension)",
    )
    for ax in (top, bottom):
        ax.axhline(0.0, color="k", lw=0.5)
    top.legend(fontsize=8)
    bottom.legend(fontsize=8)
    _save(fig, path, style)


def energy_budget(impact: ImpactResult, path: Path, style: Style = Style()) -> None:
    """Kinetic, branch potential and dissipated energy of one impact, and their sum."""
    tr = _trajectory(impact)
    ke0 = impact.kinetic_energy
    fig, ax = _figure(ONE_PANEL)
    span = impact.contact_time if np.isfinite(impact.contact_time) else tr.t[-1] - impact.t_contact
    unit, factor = time_unit(float(span))  # one impact: its fields are floats
    t = (tr.t - impact.t_contact) * factor
    damped = getattr(impact, "damping", "none") != "none"
    lost = "dissipated (damping, + Ws at separation)" if damped else "dissipated (Ws)"
    for values, name in (
        (tr.kinetic, "kinetic"),
        (tr.potential, "stored on the branch"),
        (tr.dissipated, lost),
        (tr.energy, "total"),
    ):
        ax.plot(t, values / ke0, label=name, lw=2 if name == "total" else 1.2)
    ax.set(
        xlabel=f"t − t_contact [{unit}]",
        ylabel="energy / impact kinetic energy",
        title=f"Energy budget, v_ni = {number(impact.v_impact, 4)} m/s",
    )
    ax.legend()
    _save(fig, path, style)


def restitution_with_damping(
    pair: Pair, curves: dict, separation: str, path: Path, style: Style = Style()
) -> None:
    """e_n against v/v_s (elastic v_s) for several damping coefficients, integrated (``curves``:
    label -> (speeds, e_n, damped v_s), from
    :func:`dynamics.simulation.sticking.restitution_curves`), against the elastic closed form
    (8.122)."""
    v_stick = jkr.sticking_velocity(pair, separation)
    fig, ax = _figure(ONE_PANEL)
    x = np.geomspace(1.0, max(float(np.max(v)) for v, _, _ in curves.values()) / v_stick, 400)
    ax.plot(
        x,
        np.sqrt(1.0 - 1.0 / x**2),
        color="0.6",
        lw=4,
        label=r"elastic closed form $[1-(v_s/v)^2]^{1/2}$",
    )
    for label, (v, e_n, v_damped) in curves.items():
        (line,) = ax.plot(
            v / v_stick,
            e_n,
            "o-",
            ms=3,
            lw=1,
            label=f"{label}: v_s = {number(v_damped / v_stick, 4)} v_s(0) (dotted)",
        )
        ax.axvline(v_damped / v_stick, color=line.get_color(), lw=0.6, ls=":")
    ax.set(
        xscale="log",
        xlabel=r"$v_{ni}/v_s$ (elastic $v_s$)",
        ylabel=r"$e_n$",
        ylim=(-0.02, 1.02),
        title=f"Restitution with damping ({separation} rule, time integration)",
    )
    ax.legend(fontsize=7)
    _save(fig, path, style)


def time_unit(span: float) -> tuple[str, float]:
    """The SI time unit in which ``span`` [s] reads as a number from 1 to 1000, and its factor."""
    for unit, factor in (("s", 1.0), ("ms", 1e3), ("µs", 1e6), ("ns", 1e9), ("ps", 1e12)):
        if span * factor >= 1.0:
            return unit, factor
    return "fs", 1e15


#: What each format's file is written with: for PNG zlib's fastest level (the encoder's ~17 ms a
#: figure becomes ~12 ms, the same pixels; the files came out 6-9 % smaller here, measured); for
#: SVG and PDF no date, so that the same figure is the same bytes.
_SAVE_OPTIONS: dict[str, dict] = {
    "png": {"pil_kwargs": {"compress_level": 1}},
    "svg": {"metadata": {"Date": None}},
    "pdf": {"metadata": {"CreationDate": None}},
}


def _save(fig: Figure, path: Path, style: Style = Style()) -> None:
    """``fig`` as ``path`` in each of ``style``'s formats (``path``'s suffix replaced)."""
    from matplotlib import rc_context

    # SVG's element ids are random unless salted: a fixed salt makes them repeat (a context,
    # so that matplotlib's settings are the host's again after it)
    with rc_context({"svg.hashsalt": "jkr-impact"}):
        for fmt in style.formats:
            fig.savefig(
                Path(path).with_suffix(f".{fmt}"),
                format=fmt,
                dpi=style.dpi,
                **_SAVE_OPTIONS[fmt],
            )


def shares(count: int, names: Sequence[str] = SCENE_FIGURES) -> list[tuple[str, ...]]:
    """The figures ``names`` (of SCENE_FIGURES) in ``count`` shares of about equal drawing time,
    for that many processes (dynamics.app.painter): the force and time-history figures take ~1.5×
    the others (measured), so they go to different shares first."""
    order = tuple(name for name in BY_COST if name in names)
    return [order[i::count] for i in range(count) if order[i::count]]


def scene_figures(
    pair: Pair,
    result: Points,
    representatives: Sequence[ImpactResult],
    separation: str,
    folder: Path,
    names: Sequence[str] = SCENE_FIGURES,
    style: Style = Style(),
) -> list[str]:
    """Draw the figures ``names`` (of SCENE_FIGURES) of a scene run into ``folder`` in ``style``
    (``result``: the batch, for the e_n points; ``representatives``: up to three impacts with
    trajectories); returns the names."""
    rebound = next((r for r in representatives if not r.stuck), representatives[0])
    draw = {
        "force_approach.png": lambda p: force_approach(pair, representatives, separation, p, style),
        "restitution.png": lambda p: restitution(pair, result, separation, p, style),
        "time_history.png": lambda p: time_history(pair, representatives, separation, p, style),
        "energy.png": lambda p: energy_budget(rebound, p, style),
    }
    for name in names:
        draw[name](Path(folder) / name)
    return list(names)


def warm_up(sink) -> None:
    """Draw one small figure into ``sink`` (a file object): what the first figure of a process
    pays once (matplotlib's import, loading a font, building the mathtext parser, ~40 ms) is then
    paid before the figures are asked for (dynamics.app.painter)."""
    fig, ax = _figure(Layout((1, 1)))
    ax.set_title(r"$x_s$")
    fig.savefig(sink, format="png")


def interaction_energy(pair: Pair, A: float, path: Path, style: Style = Style()) -> None:
    """Van der Waals energy against separation (Fig. 8.20's shape): Hamaker's law (8.92) down to
    its cut-off, and the Lennard-Jones form whose repulsion gives the minimum near s0."""
    s0 = pair.s0
    s = np.linspace(0.52 * s0, 8 * s0, 800)
    fig, ax = _figure(ONE_PANEL)
    unit = A * pair.R_eff / (6.0 * s0)
    above = s >= hamaker.CUTOFF
    ax.plot(
        s[above] / s0,
        hamaker.interaction_energy(A, pair.R_eff, s[above]) / unit,
        label="Hamaker 1937, −A R*/(6s) (eq. 8.92)",
    )
    ax.plot(
        s / s0,
        hamaker.lennard_jones_sphere_energy(A, pair.R_eff, s, s0) / unit,
        label="with Lennard-Jones repulsion",
    )
    ax.axvline(hamaker.CUTOFF / s0, color="0.5", ls=":", label="cut-off 1.65e-10 m")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set(
        xlabel=r"separation $s/s_0$",
        ylabel=r"$W\,/\,(A R^*/6 s_0)$",
        ylim=(-1.6, 1.5),
        title=f"Interaction energy, A = {A:.3g} J, R* = {pair.R_eff:.3g} m",
    )
    ax.legend()
    _save(fig, path, style)


def peeling(pair: Pair, path: Path, style: Style = Style()) -> None:
    """Contact radius against tangential force (Savkoor & Briggs, 8.129) at several normal loads,
    each curve ending at the critical force (8.130) with the smallest radius (8.131)."""
    c = jkr.jkr_constants(pair)
    fig, ax = _figure(ONE_PANEL)
    for load in (-0.5, 0.0, 1.0, 3.0):
        Fn = load * c.Fc
        Ft_crit = oblique.critical_tangential_force(pair, Fn)
        Ft = np.linspace(0.0, Ft_crit, 300)
        a = [oblique.savkoor_briggs(pair, Fn, f).contact_radius for f in Ft[:-1]] + [
            oblique.smallest_contact_radius(pair, Fn)
        ]
        (line,) = ax.plot(Ft / c.Fc, np.array(a) / c.a0, label=f"Fn = {load:g} Fc")
        ax.plot(Ft_crit / c.Fc, a[-1] / c.a0, "o", color=line.get_color())
    ax.plot([], [], "o", color="0.3", label="peeling: critical force (8.130), smallest a (8.131)")
    ax.set(
        xlabel=r"tangential force $F_t/F_c$",
        ylabel=r"contact radius $a/a_0$",
        title="Peeling under a tangential force (Savkoor & Briggs 1977)",
    )
    ax.legend()
    _save(fig, path, style)


def pressure_distribution(pair: Pair, path: Path, style: Style = Style()) -> None:
    """Contact pressure p(r) (8.98) at several contact radii: Hertzian in the middle, tensile and
    singular at the edge."""
    c = jkr.jkr_constants(pair)
    fig, ax = _figure(ONE_PANEL)
    p_unit = c.Fc / (np.pi * c.a0**2)
    rho = np.linspace(0.0, 0.995, 400)
    top = 0.0
    for a in (c.a_s, c.a_c, c.a0, 1.25 * c.a0):
        Fn = float(jkr.force(pair, a))
        p = jkr.pressure(pair, a, rho * a) / p_unit
        top = max(top, float(p[0]))
        ax.plot(rho, p, label=f"a = {number(a / c.a0)} a0, Fn = {number(Fn / c.Fc, decimals=3)} Fc")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.set(
        xlabel="r/a",
        ylabel=r"$p\,/\,(F_c/\pi a_0^2)$",
        ylim=(-1.5 * top, 1.15 * top),
        title="JKR contact pressure (Johnson, Kendall & Roberts 1971)",
    )
    ax.legend(fontsize=8)
    _save(fig, path, style)


def seed_figures(
    pair: Pair, A: float, separation: str, out: Path, style: Style = Style()
) -> list[Path]:
    """The seed's figures for ``pair`` without time integration, in ``style``: 8.20 (with Hamaker
    constant A), 8.21 and 8.22 from the closed form, the peeling curve and the pressure
    distribution. Returns the files."""
    out.mkdir(parents=True, exist_ok=True)
    c = jkr.jkr_constants(pair)
    drawn = {
        "interaction_energy.png": lambda p: interaction_energy(pair, A, p, style),
        "branch.png": lambda p: _branch_only(pair, c, p, style),
        "restitution_closed_form.png": lambda p: _restitution_only(pair, separation, p, style),
        "peeling.png": lambda p: peeling(pair, p, style),
        "pressure.png": lambda p: pressure_distribution(pair, p, style),
    }
    for name, draw in drawn.items():
        draw(out / name)
    return [out / name for name in files(list(drawn), style)]


#: The legend's words for the named points of :func:`_branch_points`.
_POINTS_LABEL = (
    "A: contact (α = 0, Fn = −8/9 Fc); S: α_s, end of the stable branch; C: pull-off (Fn = −Fc)"
)


def _branch_points(ax: Any, c: JKRConstants) -> None:
    """The named points of the branch on force–approach axes scaled by |alpha_s| and Fc: A,
    contact at alpha = 0; S, the end of the stable branch; C, pull-off (Fig. 8.21); and the axes
    through the origin. A legend names them with :data:`_POINTS_LABEL`."""
    for name, x, y in (("A", 0.0, c.F_contact), ("S", c.alpha_s, c.F_s), ("C", c.alpha_c, -c.Fc)):
        ax.plot(x / -c.alpha_s, y / c.Fc, "ko", ms=4)
        ax.annotate(name, (x / -c.alpha_s, y / c.Fc), textcoords="offset points", xytext=(6, -10))
    ax.axhline(0.0, color="k", lw=0.5)
    ax.axvline(0.0, color="k", lw=0.5)


def _branch_only(pair: Pair, c: JKRConstants, path: Path, style: Style = Style()) -> None:
    a = np.linspace(c.a_s, 1.6 * c.a0, 500)
    fig, ax = _figure(ONE_PANEL)
    ax.plot(jkr.approach(pair, a) / -c.alpha_s, jkr.force(pair, a) / c.Fc, lw=2, label="JKR branch")
    _branch_points(ax, c)
    ax.plot([], [], "ko", ms=4, label=_POINTS_LABEL)
    ax.legend(fontsize=7, loc="upper left")
    ax.set(
        xlabel=r"$\alpha/|\alpha_s|$",
        ylabel=r"$F_n/F_c$",
        title="Force–approach on the JKR branch (Johnson et al. 1971)",
    )
    _save(fig, path, style)


def _restitution_only(pair: Pair, separation: str, path: Path, style: Style = Style()) -> None:
    vs = jkr.sticking_velocity(pair, separation)
    ratio = np.linspace(1e-3, 1.0, 400)
    fig, ax = _figure(ONE_PANEL)
    ax.plot(ratio, jkr.restitution(pair, vs / ratio, separation))
    ax.set(
        xlabel=r"$v_s/v_{ni}$",
        ylabel=r"$e_n$",
        title="Coefficient of restitution (Thornton & Ning 1998)",
    )
    _save(fig, path, style)
