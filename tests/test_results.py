"""Results in a notebook: short reprs, DataFrames with units, plain floats, a unit for every
field."""

from dataclasses import fields

import numpy as np
import pytest

import dynamics
from dynamics.physics.results import UNITS, ImpactResult, Trajectory


@pytest.fixture(scope="module")
def batch(silica_pair_module):
    v_s = dynamics.sticking_velocity(silica_pair_module)
    return dynamics.simulate_impacts(
        silica_pair_module, v_s * np.array([0.5, 2.0, 10.0]), trajectory=True, samples=16
    )


@pytest.fixture(scope="module")
def silica_pair_module():
    from dynamics import Material, Pair, Sphere

    silica = Material(E=7.2e10, nu=0.17, rho=2200.0)
    return Pair(Sphere(5e-6, silica), Sphere(5e-6, silica), gamma=0.03)


@pytest.mark.parametrize("kind", [ImpactResult, Trajectory])
def test_every_field_has_a_unit(kind):
    assert {f.name for f in fields(kind)} - {"trajectory", "timing"} <= set(UNITS)


def test_a_batch_repr_is_a_summary(batch):
    text = repr(batch)
    assert len(text) < 250 and "\n" not in text
    assert "3 impacts" in text and "1 stuck" in text and "max |Δe_n|" in text and "alpha_s" in text


def test_a_single_result_and_a_trajectory_repr_are_short(batch):
    one, trajectory = repr(batch[1]), repr(batch.trajectory[1])
    assert len(one) < 300 and f"e_n={batch.e_n[1]:.10g}" in one and "v_rebound=" in one
    assert "stuck" in repr(batch[0])
    assert len(trajectory) < 200 and f"{batch.trajectory[1].t.size} samples" in trajectory


def test_to_dataframe_has_a_row_an_impact_and_the_units(batch):
    pytest.importorskip("pandas")
    frame = batch.to_dataframe()
    assert len(frame) == 3 and np.array_equal(frame["e_n"].to_numpy(), batch.e_n)
    assert frame.attrs["units"]["contact_time"] == "s" and (frame["separation"] == "alpha_s").all()
    single = batch[2].to_dataframe()
    assert len(single) == 1 and single["e_n"].iloc[0] == batch.e_n[2]
    samples = batch.trajectory[2].to_dataframe()
    assert (
        list(samples.columns) == [f.name for f in fields(Trajectory)]
        and samples.attrs["units"]["Fn"] == "N"
    )


def test_closed_form_outcomes_read_as_attributes_or_a_dict(silica_pair_module):
    v_s = dynamics.sticking_velocity(silica_pair_module)
    o = dynamics.impact_outcomes(silica_pair_module, v_s * np.array([0.5, 2.0, 10.0]))
    assert isinstance(o, dynamics.ImpactOutcomes) and o["e_n"] is o.e_n
    assert list(o) == list(dict(o)) and "e_n" in o and "trajectory" not in o
    text = repr(o)
    assert "3 impacts" in text and "1 stuck" in text and len(text) < 200
    pytest.importorskip("pandas")
    frame = o.to_dataframe()
    assert len(frame) == 3 and frame.attrs["units"]["alpha_max"] == "m"


def test_constants_are_plain_floats(silica_pair_module):
    c = dynamics.jkr_constants(silica_pair_module)
    assert all(type(getattr(c, f.name)) is float for f in fields(c))
