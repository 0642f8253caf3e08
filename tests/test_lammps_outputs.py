"""The LAMMPS check's outputs: its table (CSV and JSON, with units) and convergence figure in
``--out``, and the reason it gives when a measured order is not the expected first order."""

import csv
import json
from types import SimpleNamespace

import numpy as np
import pytest

from dynamics.peers.lammps_check import COLUMNS, PHASES, LammpsCheck, StepRow, write

EXACT = SimpleNamespace(
    e_n=0.8, energy_loss=1e-16, W_branch=4e-17, W_damping=6e-17, energy_residual=1e-29, stuck=False
)
LINE = "pair_coeff * * jkr 7.2e10 5e13 0.17 0.03 damping viscoelastic"


def _check(steps: list[float], errors: list[tuple[float, float]]) -> LammpsCheck:
    """A check whose rows have ``steps`` steps a contact and onset errors spread from the first to
    the second of each pair (dt = 1e-9 s halved, as the command runs them)."""
    rows = [
        StepRow(1e-9 / 2**k, s, EXACT.e_n + np.linspace(lo, hi, PHASES))
        for k, (s, (lo, hi)) in enumerate(zip(steps, errors))
    ]
    return LammpsCheck(SimpleNamespace(line=LINE), None, 0.05, EXACT, rows)


def test_first_order_errors_need_no_explanation():
    check = _check([100.0, 200.0, 400.0], [(-0.01, 0.008), (-0.005, 0.004), (-0.0025, 0.002)])
    assert [round(o, 6) for o in check.orders()] == [1.0, 1.0]
    assert check.diagnosis() is None and "Why the orders" not in check.text_orders()


def test_an_order_off_one_is_explained_by_the_break_phase_and_the_sign_change():
    """The measured case (viscoelastic damping, --dt 5e-9: 11.8, 23.6, 47.2 steps, orders 1.25,
    0.58): the largest error changes sign between dt/2 and dt/4."""
    check = _check([11.8, 23.6, 47.2], [(-0.0807, 0.07), (-0.034, 0.0197), (-0.0139, 0.0228)])
    why = check.diagnosis()
    assert why is not None
    assert "t_c/dt = 11.8, 23.6, 47.2 steps" in why
    assert "the fractions 0.80, 0.60, 0.20 of a step" in why
    assert (
        "the largest error changes sign (-3.40e-02 at dt = 5e-10 s, +2.28e-02 at 2.5e-10 s)" in why
    )
    assert "--dt 9.83333e-10 (12 steps a contact)" in why  # t_c / round(t_c/dt)
    assert why in check.text_orders()


def test_whole_steps_and_an_order_off_one_blame_the_higher_order_terms():
    check = _check([6.0, 12.0, 24.0], [(-0.1, 0.1), (-0.03, 0.03), (-0.012, 0.012)])
    why = check.diagnosis()
    assert why is not None and "t_c/dt is whole" in why and "fractions" not in why


def test_write_puts_the_table_with_units_and_the_figure_into_the_folder(tmp_path):
    check = _check([11.8, 23.6, 47.2], [(-0.0807, 0.07), (-0.034, 0.0197), (-0.0139, 0.0228)])
    names = write(check, tmp_path, ("png", "svg"), 60)
    assert names == ["lammps_check.csv", "lammps_check.json", "convergence.png", "convergence.svg"]
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(names)
    with open(tmp_path / "lammps_check.csv", newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == [f"{name} [{unit}]" for name, unit in COLUMNS.items()]
    assert len(rows) == 1 + 3 * PHASES
    first = dict(zip(COLUMNS, map(float, rows[1])))
    assert first["dt"] == 1e-9 and first["onset_phase"] == 0.5 / PHASES
    assert first["de_n"] == pytest.approx(first["e_n"] - EXACT.e_n, abs=1e-15)
    saved = json.loads((tmp_path / "lammps_check.json").read_text())
    assert saved["units"]["dt"] == "s" and saved["units"]["energy_loss"] == "J"
    assert saved["expected_order"] == 1.0 and "changes sign" in saved["diagnosis"]
    assert (tmp_path / "convergence.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.slow
def test_the_lammps_command_writes_its_outputs_to_out(tmp_path, capsys):
    pytest.importorskip("lammps")
    from dynamics.cli import main

    line = f"{LINE} tangential linear_nohistory 0 0"
    spheres = ["--radius", "5e-6", "--density", "2200"]
    out = tmp_path / "check"
    assert main(["lammps", line, *spheres, "--dt", "5e-9", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert (
        "Why the orders are not 1" in printed and "changes sign" in printed
    )  # measured 1.25, 0.58
    assert sorted(p.name for p in out.iterdir()) == sorted(
        [".jkr-impact", "lammps_check.csv", "lammps_check.json", "convergence.png"]
    )
    assert json.loads((out / "lammps_check.json").read_text())["diagnosis"]
    assert main(["lammps", line, *spheres, "--json"]) == 0  # dt = t_c/100: whole steps
    assert json.loads(capsys.readouterr().out)["diagnosis"] is None
