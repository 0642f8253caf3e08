"""The figures a scientist keeps: e_n on a log axis of v_ni/v_s with the closed form, every line
and mark in a legend, no "-0.000", the stuck path visible over the rebounding one, and the
formats and resolution asked for."""

import re
import struct

import numpy as np
import pytest

from dynamics.app import figures
from dynamics.app.runner import _compute
from dynamics.app.scene import default_scene_text, parse_scene
from dynamics.physics import jkr

#: "-0", "-0.0", "-0.000" standing alone in a text: a zero printed with a sign.
NEGATIVE_ZERO = re.compile(r"(?<![\w.])[-−]0(\.0*)?(?![\d.e])")


#: The default scene cut to four speeds, one of them stuck: its representatives are a stuck
#: impact, one at 2 v_s and the fastest.
SCENE = default_scene_text().replace(
    next(line for line in default_scene_text().splitlines() if line.startswith("v_over_v_stick")),
    "v_over_v_stick = [0.5, 2.0, 10.0, 100.0]",
)


@pytest.fixture(scope="module")
def run():
    """The scene integrated: its batch and its three representative impacts."""
    return _compute(parse_scene(SCENE), progress=False)


@pytest.fixture
def drawn(monkeypatch):
    """The figures drawn, kept instead of saved."""
    kept = []
    monkeypatch.setattr(figures, "_save", lambda fig, path, style=None: kept.append(fig))
    return kept


def _points(run) -> figures.Points:
    return figures.Points(np.asarray(run.result.v_impact), np.asarray(run.result.e_n))


def _texts(fig) -> list[str]:
    from matplotlib.text import Text

    return [t.get_text() for t in fig.findobj(Text) if t.get_text()]


def test_restitution_is_on_a_log_axis_of_v_over_v_s_with_the_closed_form(run, drawn):
    scene = run.scene
    figures.restitution(scene.pair, _points(run), scene.separation, "unused.png")
    (ax,) = drawn[0].axes
    assert ax.get_xscale() == "log"
    labels = [line.get_label() for line in ax.get_lines()]
    curve, rebounds, stuck, v_s = ax.get_lines()
    assert "closed form" in labels[0] and "rebounds" in labels[1] and "stuck" in labels[2]
    assert "sticking velocity" in labels[3] and list(v_s.get_xdata()) == [1.0, 1.0]
    x = np.asarray(run.result.v_impact) / run.v_stick
    assert sorted(np.concatenate([rebounds.get_xdata(), stuck.get_xdata()])) == sorted(x)
    assert np.all(stuck.get_ydata() == 0.0) and np.all(rebounds.get_ydata() > 0.0)
    assert curve.get_xdata().min() <= x.min() and curve.get_xdata().max() >= x.max()
    expected = jkr.restitution(scene.pair, curve.get_xdata() * run.v_stick, scene.separation)
    np.testing.assert_array_equal(curve.get_ydata(), expected)
    assert {t.get_text() for t in ax.get_legend().get_texts()} == set(labels)


def test_force_approach_explains_every_mark_and_shows_the_stuck_path(run, drawn):
    scene = run.scene
    figures.force_approach(scene.pair, run.representatives, scene.separation, "unused.png")
    (ax,) = drawn[0].axes
    legend = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any("JKR branch" in t for t in legend)
    assert any("force jump at contact and at separation" in t for t in legend)
    assert any(t.startswith("A: contact") and "S: α_s" in t and "C: pull-off" in t for t in legend)
    paths = [line for line in ax.get_lines() if line.get_label().startswith("simulated")]
    stuck = [i for i, line in enumerate(ax.get_lines()) if "(stuck)" in line.get_label()]
    rebound = [i for i, line in enumerate(ax.get_lines()) if "e_n = " in line.get_label()]
    assert len(paths) == 2 and stuck and rebound  # the default scene's two impacts up to 3 v_s
    on_top, under = ax.get_lines()[stuck[0]], ax.get_lines()[rebound[0]]
    assert stuck[0] > rebound[0] and on_top.get_linewidth() < under.get_linewidth()


def test_no_figure_prints_a_zero_with_a_sign(run, drawn, tmp_path):
    scene = run.scene
    figures.scene_figures(scene.pair, _points(run), run.representatives, scene.separation, "x")
    figures.seed_figures(scene.pair, 6.5e-20, scene.separation, tmp_path)
    assert len(drawn) == len(figures.SCENE_FIGURES) + 5
    for fig in drawn:
        for text in _texts(fig):
            assert not NEGATIVE_ZERO.search(text), text
    pressure = [t for t in _texts(drawn[-1]) if "Fn = " in t]
    assert any(t.endswith("Fn = 0 Fc") for t in pressure), pressure  # a = a0: Fn is 0


@pytest.mark.parametrize(
    "x, kwargs, text",
    [
        (-0.0, {}, "0"),
        (-4.4e-17, {"decimals": 3}, "0"),
        (-0.0004, {"decimals": 3}, "0"),
        (-0.5556, {"decimals": 3}, "-0.556"),
        (0.8660254, {}, "0.866"),
        (8.54e-10, {}, "8.54e-10"),
        (-4.4e-17, {}, "-4.4e-17"),  # significant digits: a small number, not a zero
    ],
)
def test_number_reads_a_zero_as_0(x, kwargs, text):
    assert figures.number(x, **kwargs) == text


def _png_size(path) -> tuple[int, int]:
    return struct.unpack(">II", path.read_bytes()[16:24])


@pytest.mark.slow  # ~2.5 s: SVG and PDF files
def test_figures_are_written_in_each_format_at_the_dpi_asked_for(run, tmp_path):
    scene = run.scene
    style = figures.Style(("png", "svg", "pdf"), 50)
    args = (scene.pair, _points(run), run.representatives, scene.separation)
    chosen = ("restitution.png", "energy.png")  # two of the four: ~1.5 s a figure in 3 formats
    for folder in (tmp_path / "a", tmp_path / "b"):
        folder.mkdir()
        figures.scene_figures(*args, folder, chosen, style)
    names = figures.files(chosen, style)
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == sorted(names)
    assert names[:3] == ["restitution.png", "restitution.svg", "restitution.pdf"]
    assert _png_size(tmp_path / "a" / "restitution.png") == (320, 240)  # 6.4 × 4.8 in at 50 dpi
    assert (tmp_path / "a" / "energy.pdf").read_bytes().startswith(b"%PDF")
    for name in names:  # no date, no random ids: the same figure is the same bytes
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes(), name
