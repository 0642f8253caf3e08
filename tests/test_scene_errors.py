"""Scene errors a person can act on: "did you mean" for a misspelt key, table or value, a line for
every error about something written (tomllib gives lines for syntax errors only), the keys of a
conflict named, and integers too long for Python to read refused like any bad value."""

import re

import pytest

from dynamics import cli
from dynamics.app.scene import SceneError, default_scene_text, parse_scene

BASE = default_scene_text()


def _error(old: str, new: str) -> str:
    assert old in BASE
    with pytest.raises(SceneError) as caught:
        parse_scene(BASE.replace(old, new, 1), source="bad.toml")
    return str(caught.value)


def _line_of(text: str, start: str) -> int:
    """The line (from 1) of the first line of ``text`` that begins with ``start``."""
    return next(i for i, line in enumerate(text.splitlines(), 1) if line.startswith(start))


@pytest.mark.parametrize(
    "old, new, expected",
    [
        ("[contact]", "[contacts]", r"contacts: unknown table \(did you mean 'contact'\?\)"),
        ("gamma = 0.03", "gama = 0.03", r"contact\.gama: unknown key \(did you mean 'gamma'\?\)"),
        (
            'separation = "alpha_s"',
            'separation = "alpha"',
            r"'alpha' is not valid \(did you mean 'alpha_s'\?\)",
        ),
        (
            'requests = ["outcomes", "verification", "figures"]',
            'requests = ["outcome"]',
            r"\(did you mean 'outcomes'\?\)",
        ),
        ('method = "Dopri8"', 'method = "Dorpi8"', r"\(did you mean 'Dopri8'\?\)"),
        (
            'material = "silica"\n\n[body2]',
            'material = "silca"\n\n[body2]',
            r"\(did you mean 'silica'\?\)",
        ),
    ],
)
def test_a_misspelling_gets_a_did_you_mean_at_its_line(old, new, expected):
    message = _error(old, new)
    assert re.search(expected, message), message
    line = _line_of(BASE.replace(old, new, 1), new.splitlines()[0])
    assert message.startswith(f"bad.toml, line {line}: "), message


def test_no_suggestion_where_nothing_is_close():
    message = _error("[impact]", "[impact]\nzzzz = 3")
    assert "unknown key; known here:" in message and "did you mean" not in message


@pytest.mark.parametrize(
    "old, new, given",
    [
        ("gamma = 0.03", "gamma = 0.03\nwork_of_adhesion = 0.06", "got gamma and work_of_adhesion"),
        (
            "gamma = 0.03",
            "gamma = 0.03\nwork_of_adhesion = 0.06\nhamaker_constant = 1e-19",
            "got gamma, work_of_adhesion and hamaker_constant",
        ),
        ("gamma = 0.03", "", "got none"),
        (
            "v_over_v_stick = [0.5,",
            "velocity = 1.0\nv_over_v_stick = [0.5,",
            "got velocity and v_over_v_stick",
        ),
    ],
)
def test_a_conflict_names_the_keys_given_and_their_lines(old, new, given):
    message = _error(old, new)
    assert message.endswith(given), message
    text = BASE.replace(old, new, 1)
    if given == "got none":  # the table's header, where the key is missing
        assert message.startswith(f"bad.toml, line {_line_of(text, '[contact]')}: ")
    else:
        lines = [
            _line_of(text, f"{key} =") for key in re.findall(r"\w+", given)[1:] if key != "and"
        ]
        assert message.startswith(f"bad.toml, lines {', '.join(map(str, sorted(lines)))}: ")


def test_an_error_of_the_pair_points_at_the_bodies_and_the_contact():
    message = _error("radius = 5e-6   # [m]", "radius = 1e-300")
    text = BASE
    lines = [_line_of(text, header) for header in ("[body1]", "[body2]", "[contact]")]
    assert message.startswith(f"bad.toml, lines {', '.join(map(str, lines))}: pair: ")


def test_a_dotted_key_and_an_inline_table_have_their_lines():
    text = BASE.replace("[contact]\n", "[contact]\nhamaker.material = 'SiO2'\n", 1)
    lines = _line_of(text, "gamma ="), _line_of(text, "hamaker.material")
    with pytest.raises(
        SceneError, match=rf"lines {min(lines)}, {max(lines)}: contact: give exactly"
    ):
        parse_scene(text)
    listed = next(line for line in BASE.splitlines() if line.startswith("v_over_v_stick ="))
    inline = BASE.replace(listed, "v_over_v_stick = { start = 1, stop = 2, nums = 3 }")
    line = _line_of(inline, "v_over_v_stick =")
    with pytest.raises(
        SceneError, match=rf"line {line}: impact\.v_over_v_stick\.nums: unknown key"
    ):
        parse_scene(inline)


@pytest.mark.parametrize("digits", [400, 4300, 5000])
def test_an_integer_beyond_a_floats_range_is_a_scene_error_at_its_line(digits):
    message = _error("radius = 5e-6   # [m]", f"radius = {'7' * digits}")
    assert message.startswith("bad.toml, line 11: body1.radius"), message
    assert f"an integer of {digits} digits" in message and "1.8e308" in message
    assert len(message) < 300  # the digits are counted, not printed


def test_a_5000_digit_integer_from_the_command_line_exits_2(tmp_path, capsys):
    scene = tmp_path / "big.toml"
    scene.write_text(BASE.replace("[output]", f"[output]\nsamples = {'9' * 5000}"))
    assert cli.main(["run", str(scene), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "output.samples is an integer of 5000 digits" in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "line, expected",
    [
        (
            'formats = ["png", "jpg"]',
            r"output\.formats = \['png', 'jpg'\]: 'jpg' is not a figure format",
        ),
        ("formats = []", r"output\.formats = \[\]: \[\] is not a figure format"),
        ("formats = 3", r"valid formats: 'png', 'svg', 'pdf'"),
        ("dpi = 5", r"output\.dpi = 5 is not valid; valid range: integer in \[20, 1200\]"),
        ("dpi = 100.5", r"output\.dpi = 100\.5 is not valid"),
    ],
)
def test_bad_figure_settings_are_named_with_the_valid_ones(line, expected):
    message = _error("[output]", f"[output]\n{line}")
    assert re.search(expected, message), message
    assert message.startswith(f"bad.toml, line {_line_of(BASE, '[output]') + 1}: ")


def test_figure_settings_are_read():
    scene = parse_scene(
        BASE.replace("[output]", '[output]\nformats = ["svg", "pdf", "svg"]\ndpi = 300')
    )
    assert scene.formats == ("svg", "pdf") and scene.dpi == 300
    assert parse_scene(BASE).formats == ("png",)


@pytest.mark.parametrize(
    "options, expected",
    [
        (
            ["--format", "png,jpg"],
            "--format 'png,jpg': 'jpg' is not a figure format; valid formats: png, svg, pdf",
        ),
        (["--format", ","], "--format ',': ',' is not a figure format"),
        (["--dpi", "0"], "--dpi 0 is out of range; valid range: integer in [20, 1200]"),
    ],
)
def test_bad_figure_options_exit_2_naming_option_value_and_valid_ones(
    tmp_path, capsys, options, expected
):
    scene = tmp_path / "s.toml"
    scene.write_text(BASE)
    assert cli.main(["run", str(scene), "--out", str(tmp_path / "out"), *options]) == 2
    assert expected in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
