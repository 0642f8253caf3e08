"""One definition of the solver settings' defaults and ranges (dynamics.numerics.settings), used by
the API, the scene files and the FMU alike."""

import pytest

from dynamics.app.scene import SceneError, default_scene_text, parse_scene
from dynamics.numerics import settings
from dynamics.physics.validation import InputError
from dynamics.simulation.impact import simulate_impact
from fmu.variables import VARIABLES, c_header

LOW, HIGH = settings.TOLERANCE["low"], settings.TOLERANCE["high"]
STEPS_LOW, STEPS_HIGH = settings.MAX_STEPS


@pytest.mark.parametrize(
    "key, bad",
    [
        ("rtol", HIGH * 2),
        ("rtol", LOW / 2),
        ("atol", HIGH * 2),
        ("max_steps", STEPS_HIGH + 1),
        ("max_steps", STEPS_LOW - 1),
        ("max_steps", 100.0),
        ("max_steps", True),
        ("solver", "Euler"),
    ],
)
def test_the_api_and_the_scenes_refuse_the_same_values(silica_pair, key, bad):
    with pytest.raises(InputError, match=f"{key} = "):
        simulate_impact(silica_pair, 0.1, **{key: bad})
    scene_key = "method" if key == "solver" else key
    text = with_solver_key(scene_key, bad)
    with pytest.raises(SceneError, match=rf"line \d+: solver\.{scene_key} = "):
        parse_scene(text)


def with_solver_key(key, value):
    """The default scene with [solver] key set to value (TOML spelling)."""
    toml = {True: "true", False: "false"}.get(
        value, f'"{value}"' if isinstance(value, str) else repr(value)
    )
    lines = [line for line in default_scene_text().splitlines() if not line.startswith(f"{key} =")]
    at = lines.index("[solver]") + 1
    return "\n".join(lines[:at] + [f"{key} = {toml}"] + lines[at:])


def test_the_scene_defaults_are_the_api_defaults():
    text = "\n".join(
        line
        for line in default_scene_text().splitlines()
        if not line.startswith(("method", "rtol", "atol"))
    )
    scene = parse_scene(text)
    assert (scene.solver, scene.rtol, scene.atol, scene.max_steps) == tuple(
        settings.DEFAULTS.values()
    )


def test_the_fmu_header_and_description_carry_the_same_range():
    header = c_header()
    assert f"#define JKR_RTOL_MIN {LOW!r}" in header and f"#define JKR_RTOL_MAX {HIGH!r}" in header
    (rtol,) = [v for v in VARIABLES if v.name == "rtol"]
    assert rtol.start == settings.DEFAULTS["rtol"] and f"[{LOW:g}, {HIGH:g}]" in rtol.description
