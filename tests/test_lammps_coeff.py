"""Reading LAMMPS's granular jkr pair_coeff lines (dynamics.peers.lammps_coeff), no LAMMPS."""

import pytest

from dynamics.peers.lammps_coeff import parse
from dynamics.physics.damping import Damping
from dynamics.physics.validation import InputError


def test_a_full_line_is_read():
    c = parse(
        "pair_coeff * * jkr 7.2e10 50.0 0.17 0.03 damping mass_velocity tangential mindlin "
        "NULL 1.0 0.5 rolling sds 500.0 200.0 0.5 twisting marshall"
    )
    assert (c.E, c.eta_n, c.nu, c.cohesion) == (7.2e10, 50.0, 0.17, 0.03)
    assert c.damping == Damping("mass_velocity", 50.0)
    assert c.inactive == (
        "tangential mindlin NULL 1.0 0.5",
        "rolling sds 500.0 200.0 0.5",
        "twisting marshall",
    )
    assert c.lammps_line() == "pair_coeff * * " + c.line.split(" ", 3)[3]


def test_damping_defaults_to_viscoelastic_as_in_lammps_and_a_tangential_model_is_added():
    c = parse("pair_coeff 1 1 jkr 1e9 2.0 0.3 0.1")
    assert c.damping == Damping("viscoelastic", 2.0)
    expected = "pair_coeff * * jkr 1e9 2.0 0.3 0.1 tangential linear_nohistory 0.0 0.0"
    assert c.lammps_line() == expected


@pytest.mark.parametrize(
    "line, match",
    [
        ("pair_coeff * * hertz/material 1e9 0.3 0.3", "normal model 'hertz/material'"),
        ("pair_coeff * * jkr 1e9 0.5 0.3", "expected 4 numbers"),
        ("pair_coeff * * jkr 1e9 x 0.3 0.1", "eta_n = 'x' is not a number"),
        ("pair_coeff * * jkr -1e9 0.5 0.3 0.1", "jkr E = -1"),
        ("pair_coeff * * jkr 1e9 0.5 0.7 0.1", "jkr nu = 0.7"),
        ("pair_coeff * * jkr 1e9 0.5 0.3 -0.1", "cohesion = -0.1"),
        ("pair_coeff * * jkr 1e9 -0.5 0.3 0.1", "eta_n = -0.5"),
        ("pair_coeff * * jkr 1e9 0.5 0.3 0.1 damping tsuji", "cohesive normal model"),
        ("pair_coeff * * jkr 1e9 0.5 0.3 0.1 damping coeff_restitution", "cohesive normal model"),
        ("pair_coeff * * jkr 1e9 0.5 0.3 0.1 damping sticky", "damping 'sticky'"),
        ("pair_coeff * * jkr 1e9 0.5 0.3 0.1 limit_damping", "limit_damping"),
        (
            "pair_coeff * * jkr 1e9 0.5 0.3 0.1 tangential linear_history 1.0 0.5",
            "expected 3 numbers",
        ),
        ("pair_coeff * * jkr 1e9 0.5 0.3 0.1 rolling spin 1 2 3", "rolling model 'spin'"),
        ("pair_coeff * * jkr 1e9 0.5 0.3 0.1 heat area 1.0", "heat"),
        ("pair_style granular", "not a pair_coeff line"),
    ],
)
def test_lines_a_head_on_check_cannot_run_are_refused(line, match):
    with pytest.raises(InputError, match=match):
        parse(line)
