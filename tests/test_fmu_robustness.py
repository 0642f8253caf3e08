"""What fuzzing the FMU found (issue 13), each case refused with an error status and a logged
message, never a crash, a NaN or a hang; and the importer's tolerance."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException

from dynamics.physics import jkr
from fmu.variables import VARIABLES
from tests import fmu_support
from tests.fmu_support import Messages, needs_cc, read_every_variable, slave2, slave3, unzip
from tests.test_fmu import Log, pair_of

pytestmark = needs_cc
fmu2, fmu3 = fmu_support.fmu2, fmu_support.fmu3  # module-scoped fixtures

DEFAULTS = {v.name: v.start for v in VARIABLES if v.causality == "parameter"}
LOW, HIGH = 1e-14, 1e-3  # the rtol range (dynamics.numerics.settings.TOLERANCE)


@pytest.fixture
def unzipped2(fmu2, tmp_path) -> str:
    return unzip(fmu2, tmp_path / "fmi2")


@pytest.fixture
def unzipped3(fmu3, tmp_path) -> str:
    return unzip(fmu3, tmp_path / "fmi3")


def started2(unzipped, log=None, v0=None, gamma=None, tolerance=None):
    fmu = slave2(unzipped, log)
    fmu.setupExperiment(startTime=0.0, tolerance=tolerance)
    fmu.enterInitializationMode()
    for vr, value in ((10, v0), (9, gamma)):
        if value is not None:
            fmu.setReal([vr], [value])
    fmu.exitInitializationMode()
    return fmu


def finite(fmu, unzipped) -> bool:
    values = read_every_variable(fmu, unzipped)
    return all(math.isfinite(float(x)) for x in values.values()) and values["n_contacts"] >= 0


@pytest.mark.parametrize(
    "t, h, named",
    [
        (math.nan, 1e-9, "currentCommunicationPoint = nan"),
        (math.inf, 1e-9, "currentCommunicationPoint = inf"),
        (0.0, math.nan, "communicationStepSize = nan"),
        (0.0, math.inf, "communicationStepSize = inf"),
        (0.0, -1e-9, "communicationStepSize = -1e-09"),
        (3e-9, 1e-9, "does not match the FMU's time"),
    ],
)
def test_a_bad_communication_point_or_step_is_refused_in_both_versions(
    unzipped2, unzipped3, t, h, named
):
    log = Log()
    fmu = started2(unzipped2, log)
    before = read_every_variable(fmu, unzipped2)
    with pytest.raises(FMICallException):
        fmu.doStep(t, h)
    assert named in log.text() and read_every_variable(fmu, unzipped2) == before
    fmu.doStep(0.0, 1e-9)  # refused, not failed: the FMU goes on
    assert finite(fmu, unzipped2)
    fmu.freeInstance()
    messages = Messages()
    fmu = slave3(unzipped3, messages)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.doStep(t, h)
    assert named in messages.text() and fmu.getFloat64([0]) == [0.0]
    fmu.freeInstance()


@pytest.mark.parametrize("start", [math.nan, math.inf, -math.inf])
def test_a_non_finite_start_time_is_refused_in_both_versions(unzipped2, unzipped3, start):
    log = Log()
    fmu = slave2(unzipped2, log)
    with pytest.raises(FMICallException):
        fmu.setupExperiment(startTime=start)
    assert "startTime = " in log.text() and "must be finite" in log.text()
    fmu.freeInstance()
    messages = Messages()
    fmu = slave3(unzipped3, messages)
    with pytest.raises(FMICallException):
        fmu.enterInitializationMode(startTime=start)
    assert "startTime = " in messages.text()
    fmu.freeInstance()


def test_a_force_that_overflows_the_step_is_refused_and_the_state_kept(unzipped2):
    log = Log()
    fmu = started2(unzipped2, log)
    fmu.setReal([40], [1e300])  # finite, so accepted as an input
    before = read_every_variable(fmu, unzipped2)
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 1e-3)
    assert "F_ext = 1e+300 N is too large" in log.text()
    assert read_every_variable(fmu, unzipped2) == before and finite(fmu, unzipped2)
    fmu.freeInstance()


def test_an_equilibrium_start_under_a_huge_force_stays_finite(unzipped2):
    """The equilibrium under 1e300 N is deep but finite: the outputs stay finite, stepped or not."""
    log = Log()
    fmu = slave2(unzipped2, log)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setBoolean([21], [True])
    fmu.setReal([40], [1e300])
    fmu.exitInitializationMode()
    assert finite(fmu, unzipped2) and fmu.getBoolean([70]) == [True]
    try:
        fmu.doStep(0.0, 1e-9)
    except FMICallException:
        assert "DoStep" in log.text()
    assert finite(fmu, unzipped2)
    fmu.freeInstance()


def test_crafted_serialized_states_are_refused_or_valid(unzipped2):
    """Every field of a deserialised state is checked: NaN, infinity or -1 written anywhere in the
    bytes gives a refusal or a state with finite outputs and no negative count."""
    log = Log()
    fmu = started2(unzipped2, log)
    for k in range(50):
        fmu.doStep(k * 1e-9, 1e-9)  # in contact
    good = bytes(fmu.serializeFMUstate(fmu.getFMUstate()))
    refused = accepted = 0
    for at in range(8, len(good) - 3):  # after the tag
        for pattern in (
            struct.pack("d", math.nan),
            struct.pack("d", math.inf),
            struct.pack("i", -1),
        ):
            crafted = good[:at] + pattern + good[at + len(pattern) :]
            try:
                state = fmu.deSerializeFMUstate(crafted[: len(good)])
            except FMICallException:
                refused += 1
                continue
            accepted += 1
            fmu.setFMUstate(state)
            fmu.freeFMUstate(state)
            assert finite(fmu, unzipped2), at
    assert refused > 100 and accepted > 0
    assert "n_contacts = -1 is not valid" in log.text() and "alpha_dot = nan" in log.text()
    fmu.freeInstance()


def test_crafted_states_that_break_the_integrations_invariants_are_refused(unzipped2):
    """Finite but impossible values (a negative damping work, a contact below the separation
    point) written into a damped, in-contact state: each accepted state keeps the invariants, and
    those two cases are refused by name."""
    log = Log()
    fmu = slave2(unzipped2, log)
    fmu.setupExperiment(startTime=0.0)
    fmu.setInteger([31], [3])  # viscoelastic damping (dynamics.physics.damping)
    fmu.setReal([13], [1e14])  # eta_n
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    for k in range(50):
        fmu.doStep(k * 1e-9, 1e-9)  # in contact, damping work accumulating
    good = bytes(fmu.serializeFMUstate(fmu.getFMUstate()))
    accepted = 0
    for at in range(8, len(good) - 7):
        for value in (-1.0, -1e-30, 1e30):
            crafted = good[:at] + struct.pack("d", value) + good[at + 8 :]
            try:
                state = fmu.deSerializeFMUstate(crafted)
            except FMICallException:
                continue
            accepted += 1
            fmu.setFMUstate(state)
            fmu.freeFMUstate(state)
            w_diss, w_damping = fmu.getReal([55, 57])
            assert 0.0 <= w_damping <= w_diss * (1.0 + 1e-12), (at, value)
            assert finite(fmu, unzipped2), (at, value)
    assert accepted > 0
    assert "W_damping = -1 is not valid" in log.text() or "w = -1 is not valid" in log.text()
    assert "must not be below the separation point in contact" in log.text()
    fmu.freeInstance()


def test_the_work_budget_ends_a_step_that_would_run_for_long_fmi2(unzipped2):
    """A Hertz pair pressed by a force bounces ~10^4 times a second: one step of 1 s is refused
    after the budget (JKR_STEP_BUDGET solver steps), with the state kept."""
    log = Log()
    fmu = started2(unzipped2, log, gamma=0.0)
    fmu.setReal([40], [1e-6])
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 1.0)
    assert "the work budget of one step" in log.text() and finite(fmu, unzipped2)
    assert fmu.getRealStatus(2) == 0.0  # lastSuccessfulTime: the step's start
    fmu.freeInstance()


def test_with_early_return_the_budget_ends_a_step_early_and_the_run_goes_on_fmi3(unzipped3):
    messages = Messages()
    fmu = slave3(unzipped3, messages, early=True)
    fmu.enterInitializationMode()
    fmu.setFloat64([10], [1e-3])  # bound
    fmu.exitInitializationMode()
    _, _, early, t = fmu.doStep(0.0, 2e-6)  # returns at contact formation
    assert early and 0.0 < t < 2e-6
    _, _, early, t_budget = fmu.doStep(t, 1000.0)
    assert early and t < t_budget < 1000.0 and "returns early" in messages.text()
    _, _, early, t_next = fmu.doStep(t_budget, 1e-9)
    assert not early and t_next == t_budget + 1e-9
    assert all(math.isfinite(x) for x in fmu.getFloat64([50, 51, 52, 53, 54]))
    assert fmu.getBoolean([71]) == [True]  # stuck
    fmu.freeInstance()


# --- the importer's tolerance ---------------------------------------------------------------------


def test_an_rtol_the_importer_sets_is_kept_over_its_tolerance(unzipped2):
    """A user's rtol is their choice: an importer that also hands over its own tolerance (fmpy
    passes the DefaultExperiment's) does not silently replace it, and a warning says so."""
    log = Log()
    fmu = slave2(unzipped2, log)
    fmu.setupExperiment(startTime=0.0, tolerance=1e-8)
    fmu.enterInitializationMode()
    fmu.setReal([12], [1e-10])
    fmu.exitInitializationMode()
    assert (
        fmu.getReal([12]) == [1e-10]
        and "the rtol parameter was set (1e-10): it is kept" in log.text()
    )
    fmu.freeInstance()
    r = simulate_fmu(unzipped2, start_values={"rtol": 1e-6}, output=["rtol"], stop_time=1e-8)
    assert r["rtol"][-1] == 1e-6


def test_the_importers_tolerance_replaces_the_rtol_parameter(unzipped2):
    log = Log()
    fmu = slave2(unzipped2, log)
    fmu.setupExperiment(startTime=0.0, tolerance=1e-8)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    assert (
        fmu.getReal([12]) == [1e-8]
        and "the importer's tolerance replaces the rtol parameter" in log.text()
    )
    for k in range(120):
        fmu.doStep(k * 1e-9, 1e-9)
    e_n = fmu.getReal([56])[0]
    fmu.freeInstance()
    reference = started2(unzipped2)
    for k in range(120):
        reference.doStep(k * 1e-9, 1e-9)
    e_n_default = reference.getReal([56])[0]
    reference.freeInstance()
    exact = float(jkr.restitution(pair_of({}), DEFAULTS["v0"]))
    assert e_n != e_n_default and abs(e_n - exact) < 1e-5 and abs(e_n_default - exact) < 1e-9


@pytest.mark.parametrize("tolerance, used", [(1e-20, LOW), (0.1, HIGH)])
def test_a_tolerance_outside_the_range_is_clamped_with_a_warning(
    unzipped2, unzipped3, tolerance, used
):
    log = Log()
    fmu = started2(unzipped2, log, tolerance=tolerance)
    assert fmu.getReal([12]) == [used]
    assert any(
        status == 1 and category == "logStatusWarning" and "lies outside" in text
        for status, category, text in log.messages
    )
    fmu.freeInstance()
    messages = Messages()
    fmu = slave3(unzipped3, messages)
    fmu.enterInitializationMode(tolerance=tolerance)
    fmu.exitInitializationMode()
    assert fmu.getFloat64([12]) == [used] and "lies outside" in messages.text()
    fmu.freeInstance()


def test_without_a_tolerance_the_rtol_parameter_counts_and_a_bad_one_is_refused(unzipped2):
    fmu = slave2(unzipped2)
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.setReal([12], [1e-10])
    fmu.exitInitializationMode()
    assert fmu.getReal([12]) == [1e-10]
    fmu.freeInstance()
    log = Log()
    fmu = slave2(unzipped2, log)
    for bad in (math.nan, 0.0, -1e-6):
        with pytest.raises(FMICallException):
            fmu.setupExperiment(startTime=0.0, tolerance=bad)
    assert "tolerance = nan is not valid" in log.text() and "tolerance = -1e-06" in log.text()
    fmu.freeInstance()


def test_outputs_at_a_default_run_are_unchanged_by_the_checks(unzipped2):
    """The checks add no work to the numbers: a run equals one without tolerance handed over."""
    a, b = started2(unzipped2), started2(unzipped2, tolerance=DEFAULTS["rtol"])
    out = []
    for fmu in (a, b):
        for k in range(120):
            fmu.doStep(k * 1e-9, 1e-9)
        out.append(np.array(fmu.getReal([50, 51, 52, 53, 54, 55, 56])))
        fmu.freeInstance()
    assert np.array_equal(*out)


NULL_INSTANCE_CALLS = r"""
import ctypes, sys
lib = ctypes.CDLL(sys.argv[1])
P, N, D, I = ctypes.c_void_p, ctypes.c_size_t, ctypes.c_double, ctypes.c_int
buf = ctypes.create_string_buffer(64)  # any pointer argument: never to be touched
calls = {  # fmi2GetString .. fmi2GetDirectionalDerivative crashed with a NULL instance (issue 13)
    "fmi2GetString": [(P, None), (P, buf), (N, 1), (P, buf)],
    "fmi2GetStatus": [(P, None), (I, 0), (P, buf)],
    "fmi2CancelStep": [(P, None)],
    "fmi2SetRealInputDerivatives": [(P, None), (P, buf), (N, 1), (P, buf), (P, buf)],
    "fmi2GetDirectionalDerivative": [(P, None), (P, buf), (N, 1), (P, buf), (N, 1), (P, buf),
                                     (P, buf)],
    "fmi2GetReal": [(P, None), (P, buf), (N, 1), (P, buf)],
    "fmi2SetReal": [(P, None), (P, buf), (N, 1), (P, buf)],
    "fmi2DoStep": [(P, None), (D, 0.0), (D, 1e-9), (I, 1)],
    "fmi2GetFMUstate": [(P, None), (P, buf)],
    "fmi2SerializedFMUstateSize": [(P, None), (P, buf), (P, buf)],
    "fmi2DeSerializeFMUstate": [(P, None), (P, buf), (N, 8), (P, buf)],
    "fmi2GetRealStatus": [(P, None), (I, 2), (P, buf)],
    "fmi2Terminate": [(P, None)],
    "fmi2Reset": [(P, None)],
}
for name, args in calls.items():
    f = getattr(lib, name)
    f.argtypes, f.restype = [t for t, _ in args], ctypes.c_int
    print(name, f(*[v for _, v in args]))
"""


def test_a_null_instance_is_an_error_in_every_function_that_crashed(unzipped2):
    """In a fresh process, so that a crash fails the test instead of the suite (the full list of
    functions, FMI 3.0 included, runs under the sanitizers: tests/test_fmu_sanitizers.py)."""
    import subprocess
    import sys
    from pathlib import Path

    library = next(Path(unzipped2).rglob("JKRImpact.so"))
    done = subprocess.run(
        [sys.executable, "-c", NULL_INSTANCE_CALLS, str(library)],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert done.returncode == 0, done.stderr
    statuses = dict(line.split() for line in done.stdout.splitlines())
    assert len(statuses) == 14 and set(statuses.values()) == {"3"}, statuses  # fmi2Error
