"""The painter processes that draw a scene run's figures (dynamics.painter): the figures shared out
between them, each written once, and every figure written whatever happens to a painter."""

import pytest

from dynamics import figures, painter
from dynamics.runner import run_scene
from dynamics.scene import default_scene_text, parse_scene

#: The default scene cut to four speeds: a short run that writes the four figures.
SCENE = default_scene_text().replace(
    "v_over_v_stick = [0.5, 0.9, 0.999, 1.001, 1.01, 1.1, 1.5, 2.0, 3.0, 5.0, 10.0, 20.0, 50.0, "
    "100.0]",
    "v_over_v_stick = [0.5, 2.0, 10.0, 100.0]",
)


def pngs(folder):
    return sorted(p.name for p in folder.iterdir() if p.suffix == ".png")


@pytest.mark.parametrize("count", [1, 2, 3, 4, 5])
def test_shares_split_the_figures_between_painters_once_each(count):
    """Every scene figure is in exactly one share, and no share is empty."""
    shares = figures.shares(count)
    assert len(shares) == min(count, len(figures.SCENE_FIGURES)) and all(shares)
    assert sorted(sum(shares, ())) == sorted(figures.SCENE_FIGURES)


def test_two_painters_draw_every_figure(tmp_path):
    """Two painters, each with its share, write all four figures; both are ended by the run."""
    scene = parse_scene(SCENE)
    assert "v_over_v_stick = [0.5, 2.0, 10.0, 100.0]" in SCENE
    painters = [painter.Painter.start(), painter.Painter.start()]
    assert all(p is not None for p in painters)
    run = run_scene(scene, tmp_path / "out", progress=False, painters=painters)
    assert pngs(tmp_path / "out") == sorted(figures.SCENE_FIGURES)
    assert all(p.process.poll() is not None for p in painters)
    assert sorted(n for n in map(str, run.files) if n.endswith(".png")) == sorted(
        str(tmp_path / "out" / n) for n in figures.SCENE_FIGURES
    )


def test_figures_of_a_dead_painter_are_drawn_by_the_run(tmp_path):
    """A painter that died before its job (killed here) costs nothing but time: its share is
    drawn in the calling process, and the other painter's share by that painter."""
    scene = parse_scene(SCENE)
    painters = [painter.Painter.start(), painter.Painter.start()]
    painters[0].process.kill()
    painters[0].process.wait()
    run_scene(scene, tmp_path / "out", progress=False, painters=painters)
    assert pngs(tmp_path / "out") == sorted(figures.SCENE_FIGURES)


def test_unneeded_painters_are_ended_at_once(tmp_path):
    """A run that writes no figures ends the painters it was given before it computes."""
    scene = parse_scene(
        SCENE.replace(
            'requests = ["outcomes", "verification", "figures"]', 'requests = ["outcomes"]'
        )
    )
    painters = painter.start()
    run_scene(scene, tmp_path / "out", progress=False, painters=painters)
    assert all(p.process.poll() is not None for p in painters)
    assert pngs(tmp_path / "out") == []
