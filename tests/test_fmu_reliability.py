"""Items 2, 3 and 9 of the reliability issue, reproduced through fmpy: outputs that depended on the
absolute start time, bound pairs that escaped (and rebounds that stuck) at a tolerance the FMU
accepts, and a restored counter that overflowed. Each case must end either in the right numbers or
in an error status with a logged message that names the cause and what to change."""

from __future__ import annotations

import math
import re
import struct

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from dynamics.physics import jkr
from dynamics.simulation.impact import ENERGY_ERROR_LIMIT
from fmu.build import source_dir
from fmu.variables import VARIABLES
from tests import fmu_support
from tests.fmu_support import Messages, needs_cc, read_every_variable, slave2, slave3, unzip
from tests.test_fmu import Log, pair_of

pytestmark = needs_cc
fmu2, fmu3 = fmu_support.fmu2, fmu_support.fmu3  # module-scoped fixtures

BY_NAME = {v.name: v for v in VARIABLES}
OUTPUTS = [v.name for v in VARIABLES if v.causality == "output"]
SETTERS = {
    2: {"Real": "setReal", "Integer": "setInteger", "Boolean": "setBoolean"},
    3: {"Real": "setFloat64", "Integer": "setInt32", "Boolean": "setBoolean"},
}
INT_MAX = 2**31 - 1


@pytest.fixture(scope="module")
def unzipped(fmu2, fmu3, tmp_path_factory) -> dict[int, str]:
    return {
        2: unzip(fmu2, tmp_path_factory.mktemp("fmi2")),
        3: unzip(fmu3, tmp_path_factory.mktemp("fmi3")),
    }


class Impact:
    """One instance of either FMI version, its parameters set by name, stepped by doStep on the
    grid t0 + k h (as importers compute it), every logged message kept."""

    def __init__(
        self, unzipped: str, version: int, params: dict, t0: float = 0.0, log: Log | None = None
    ):
        self.version, self.unzipped, self.t0 = version, unzipped, t0
        if version == 2:
            self.log: Log | Messages = log or Log()
            self.fmu = slave2(unzipped, self.log)
            self.fmu.setupExperiment(startTime=t0)
            self.fmu.enterInitializationMode()
        else:
            self.log = Messages()
            self.fmu = slave3(unzipped, self.log)
            self.fmu.enterInitializationMode(startTime=t0)
        for name, value in params.items():
            v = BY_NAME[name]
            getattr(self.fmu, SETTERS[version][v.type])([v.vr], [value])
        self.fmu.exitInitializationMode()
        self.k = 0

    def run(self, h: float, n: int) -> str | None:
        """n steps of h; None if all succeed, else the logged text of the failed one."""
        for _ in range(n):
            try:
                self.fmu.doStep(self.t0 + self.k * h, h)
            except FMICallException:
                return self.log.text()
            self.k += 1
        return None

    def outputs(self) -> dict:
        values = read_every_variable(self.fmu, self.unzipped)
        return {name: values[name] for name in OUTPUTS}

    def free(self) -> None:
        self.fmu.freeInstance()


def v_stick(params: dict, rule: int = 0) -> float:
    pair = pair_of(params)
    return jkr.jkr_constants(pair).sticking_velocity(("alpha_s", "pull_off")[rule])


# --- item 2: the outputs do not depend on the absolute start time -------------------------------

SMALL = {"R1": 16e-9, "R2": 16e-9}  # a 32 nm sphere pair: contact times of ~0.1 ns
START_CASES = {
    # the issue's case: the default pair bound at 0.5 v_s, 100 doSteps of 10 ns
    "bound": ({"v0": 0.5 * v_stick({})}, 1e-8, 100),
    # a whole rebound, contact to separation: e_n and W_diss too
    "rebound": ({}, 1e-9, 120),
    # damped, pull-off rule: the damping work and the other rule
    "damped": ({"damping": 3, "eta_n": 1e14, "separation": 1}, 1e-9, 120),
    # the 32 nm sphere, bound, whose steps of 10 ps are below ulp(1e5 s) = 1.5e-11 s
    "32 nm": ({**SMALL, "v0": 0.5 * v_stick(SMALL)}, 1e-11, 400),
}


@pytest.mark.parametrize("version", [2, 3])
@pytest.mark.parametrize("case", START_CASES)
def test_the_same_impact_from_any_start_time_gives_the_same_outputs(unzipped, version, case):
    """Before, the contact integrated t/T: from 1e4 s E_kin differed in the third digit, from
    1e6 s it was another number and from 1e7 s the first step spent its work budget."""
    params, h, n = START_CASES[case]
    finals = {}
    for t0 in (0.0, 1e4, 1e5, 1e8):
        impact = Impact(unzipped[version], version, params, t0)
        failed = impact.run(h, n)
        assert failed is None, (t0, failed)
        finals[t0] = impact.outputs()
        impact.free()
    reference = finals[0.0]
    assert reference["n_contacts"] >= 1 and reference["E_kin"] > 0.0
    for t0, outputs in finals.items():
        for name in OUTPUTS:
            assert outputs[name] == pytest.approx(reference[name], rel=1e-12, abs=0.0), (t0, name)


def test_the_time_variable_still_reports_the_absolute_time_fmi3(unzipped):
    impact = Impact(unzipped[3], 3, {}, 1e8)
    assert impact.run(1e-9, 120) is None
    (time,) = impact.fmu.getFloat64([BY_NAME["time"].vr])
    assert time == pytest.approx(1e8 + 1.2e-7, rel=1e-15)
    impact.free()


# --- item 3: every impact is checked against its energy budget ----------------------------------


def _outcome(params: dict, h: float, duration: float, version: int, unzipped) -> tuple:
    impact = Impact(unzipped[version], version, params)
    failed = impact.run(h, math.ceil(duration / h))
    outputs = impact.outputs()
    impact.free()
    return failed, outputs


def test_the_issues_bound_pair_at_a_loose_tolerance_stays_bound_or_fails_fmi2(unzipped):
    """The default pair at 0.97 v_s, rtol = 1e-4, 1 us steps separated with e_n = 0.092 and status
    OK: by its energy it cannot. Now that step fails, names why and what to change, and keeps the
    state it started from (bound, e_n = 0)."""
    v = 0.97 * v_stick({})
    failed, outputs = _outcome({"v0": v, "rtol": 1e-4}, 1e-6, 3e-6, 2, unzipped)
    assert failed is not None
    assert "the pair separated" in failed and "by its energy it stays bound" in failed
    assert f"v = {v:.9g} m/s < v_s = " in failed and "tighten rtol (now 0.0001)" in failed
    assert outputs["e_n"] == 0.0 and outputs["in_contact"] and outputs["n_contacts"] == 1


def test_an_energy_budget_that_does_not_close_fails_the_step_fmi3(unzipped):
    """The default pair bound at 0.5 v_s with rtol = 1e-4 and 0.1 us steps gains energy each
    oscillation: past the limit the step fails, with the budget named."""
    failed, outputs = _outcome({"v0": 0.5 * v_stick({}), "rtol": 1e-4}, 1e-7, 5e-5, 3, unzipped)
    assert failed is not None and "the contact's energy budget does not close" in failed
    assert "of the impact's energy" in failed and "tighten rtol (now 0.0001)" in failed
    assert outputs["e_n"] == 0.0 and all(math.isfinite(float(x)) for x in outputs.values())


def test_a_rebound_that_the_integration_turns_back_is_an_error_fmi2(unzipped):
    """Just above v_s a loose tolerance turned the pair back in tension (stuck, status OK): by
    the closed form it separates."""
    v = 1.0092 * v_stick({})
    failed, outputs = _outcome({"v0": v, "rtol": 7e-4}, 5e-7, 3e-6, 2, unzipped)
    assert failed is not None
    assert "the pair turned back in tension, but by the closed form it separates" in failed
    assert f"v = {v:.9g} m/s > v_s = " in failed and "tighten rtol (now 0.0007)" in failed
    assert outputs["e_n"] == 0.0


RTOLS = (1e-14, 1e-12, 1e-9, 1e-6, 1e-5, 1e-4, 3e-4, 1e-3)  # across the accepted range
ERRORS = (
    "by its energy it stays bound",
    "the contact's energy budget does not close",
    "but by the closed form it separates",
)


@pytest.mark.parametrize("rtol", RTOLS)
@pytest.mark.parametrize("rule", [0, 1])
def test_at_every_accepted_tolerance_a_bound_pair_stays_bound_or_the_step_fails(
    unzipped, rtol, rule
):
    """v < v_s: no separation, ever (before, 0.97 and 0.99 v_s escaped at rtol >= 1e-4 and at
    1e-6 after 0.6 ms); damping only takes more energy away. A step that fails says why and asks
    for a tighter rtol."""
    v_s = v_stick({}, rule)
    for fraction in (0.5, 0.97, 0.99):
        for h in (1e-8, 1e-6):
            for damped in ({}, {"damping": 1, "eta_n": 5e-6}):
                params = {"v0": fraction * v_s, "rtol": rtol, "separation": rule, **damped}
                failed, outputs = _outcome(params, h, 1e-5, 2, unzipped)
                case = (fraction, h, damped)
                assert outputs["e_n"] == 0.0 and outputs["n_contacts"] <= 1, case
                if failed is None:
                    assert outputs["in_contact"] and outputs["n_contacts"] == 1, case
                else:  # the state the failed step started from is kept
                    assert any(e in failed for e in ERRORS), (case, failed)
                    assert f"tighten rtol (now {rtol:g})" in failed or rtol == 1e-14, case


@pytest.mark.parametrize("rtol", RTOLS)
@pytest.mark.parametrize("rule", [0, 1])
def test_at_every_accepted_tolerance_a_rebound_has_the_closed_form_or_the_step_fails(
    unzipped, rtol, rule
):
    """v > v_s: a separation, with e_n within the budget's limit of the closed form (0.1 of the
    impact's energy at most; at rtol <= 1e-9 to 1e-6), or a failed step that says why."""
    name = ("alpha_s", "pull_off")[rule]
    pair = pair_of({})
    c = jkr.jkr_constants(pair)
    for fraction in (1.01, 1.1, 2.0, 30.0):
        v = fraction * c.sticking_velocity(name)
        kinetic = 0.5 * pair.m_eff * v * v
        slack = 0.1 * max(kinetic, c.work_of_separation(name)) / kinetic
        exact = float(jkr.restitution(pair, v, name))
        duration = BY_NAME["gap0"].start / v + 1.5 * jkr.contact_time(pair, v, name)
        for h in (1e-9, 1e-7):
            params = {"v0": v, "rtol": rtol, "separation": rule}
            failed, outputs = _outcome(params, h, duration, 2, unzipped)
            case = (fraction, h)
            if failed is not None:
                assert any(e in failed for e in ERRORS) and "tighten rtol" in failed, case
                continue
            assert outputs["n_contacts"] == 1 and not outputs["in_contact"], case
            assert abs(outputs["e_n"] ** 2 - exact**2) <= slack, case
            assert outputs["e_n"] <= math.sqrt(1.0 + slack), case
            if rtol <= 1e-9:
                assert outputs["e_n"] == pytest.approx(exact, abs=1e-6), case


def test_an_accurate_bound_pair_keeps_its_budget_over_a_long_run(unzipped):
    """The limit is no tighter than an accurate integration: the default pair bound at 0.5 v_s
    oscillates for 0.2 ms (~1.5 million solver steps) at the default tolerance with every step's
    budget closed."""
    failed, outputs = _outcome({"v0": 0.5 * v_stick({})}, 1e-6, 2e-4, 2, unzipped)
    assert failed is None and outputs["in_contact"] and outputs["stuck"]
    assert outputs["e_n"] == 0.0 and outputs["n_contacts"] == 1


def test_the_fmus_energy_limit_is_that_of_dynamics():
    """One limit for both: the FMU's cap on a budget's residual is dynamics' ENERGY_ERROR_LIMIT."""
    header = (source_dir() / "jkr_model.h").read_text()
    (limit,) = re.findall(r"#define JKR_ENERGY_LIMIT (\S+)", header)
    assert float(limit) == ENERGY_ERROR_LIMIT


def _in_contact_state(unzipped: str, log: Log, params: dict | None = None):
    impact = Impact(unzipped, 2, params or {}, log=log)
    assert impact.run(1e-9, 60) is None  # past maximum compression, in contact
    fmu = impact.fmu
    assert fmu.getBoolean([BY_NAME["in_contact"].vr]) == [True]
    return fmu, bytes(fmu.serializeFMUstate(fmu.getFMUstate()))


def test_a_restored_state_whose_energy_budget_does_not_close_is_refused(unzipped):
    """Every double of an in-contact state scaled by 1.1: a state the integration cannot have
    produced (more energy than came in, or a contact-formation energy that is not the speed's) is
    refused by name, every accepted one has finite outputs."""
    log = Log()
    fmu, good = _in_contact_state(unzipped[2], log)
    accepted = 0
    for at in range(8, len(good) - 7):
        (value,) = struct.unpack_from("d", good, at)
        if not (math.isfinite(value) and value != 0.0):
            continue
        crafted = good[:at] + struct.pack("d", 1.1 * value) + good[at + 8 :]
        try:
            state = fmu.deSerializeFMUstate(crafted)
        except FMICallException:
            continue
        accepted += 1
        fmu.setFMUstate(state)
        fmu.freeFMUstate(state)
        assert all(math.isfinite(float(x)) for x in read_every_variable(fmu, unzipped[2]).values())
    text = log.text()
    assert accepted > 0 and "the contact's energy budget does not close" in text
    assert "must be the kinetic energy at contact formation" in text
    fmu.freeInstance()


def test_a_restored_state_with_a_contact_left_over_out_of_contact_is_refused(unzipped):
    """Out of contact nothing of a contact is left: a state in flight with the contact's time or
    budget written in is refused."""
    log = Log()
    impact = Impact(unzipped[2], 2, {}, log=log)
    assert impact.run(1e-9, 10) is None  # in flight, before the contact
    fmu = impact.fmu
    good = bytes(fmu.serializeFMUstate(fmu.getFMUstate()))
    for at in range(8, len(good) - 7):
        crafted = good[:at] + struct.pack("d", 0.5) + good[at + 8 :]
        try:
            fmu.freeFMUstate(fmu.deSerializeFMUstate(crafted))
        except FMICallException:
            pass
    for name in ("tt", "e_in", "w_ext", "e_err"):
        assert f"{name} = 0.5 is not valid: must be 0 out of contact" in log.text(), name
    impact.free()


# --- item 9: no signed overflow of the contact counter ------------------------------------------


def _with_count(good: bytes, fmu, count: int) -> list:
    """The states of `good` with `count` written over each aligned 4-byte int that reads 1:
    n_contacts among them (the other ones, flags, are refused)."""
    states = []
    for at in range(8, len(good) - 3, 4):  # after the tag, the fields keep their alignment
        if struct.unpack_from("i", good, at)[0] != 1:
            continue
        try:
            states.append(
                fmu.deSerializeFMUstate(good[:at] + struct.pack("i", count) + good[at + 4 :])
            )
        except FMICallException:
            pass
    return states


def test_a_restored_contact_count_of_int_max_is_an_error_at_the_next_contact(unzipped):
    """A state with n_contacts = INT_MAX was accepted and the next contact overflowed an int
    (undefined behaviour; UBSan aborts, tests/test_fmu_sanitizers.py). Now the next contact is an
    error with a message, the state kept."""
    log = Log()
    # a Hertz pair pressed by F_ext bounces: after its first separation it comes back
    impact = Impact(unzipped[2], 2, {"gamma": 0.0}, log=log)
    fmu = impact.fmu
    fmu.setReal([BY_NAME["F_ext"].vr], [1e-6])
    while fmu.getInteger([BY_NAME["n_contacts"].vr]) != [1] or fmu.getBoolean(
        [BY_NAME["in_contact"].vr]
    ) != [False]:
        assert impact.run(1e-9, 1) is None and impact.k < 10**5
    good = bytes(fmu.serializeFMUstate(fmu.getFMUstate()))
    states = _with_count(good, fmu, INT_MAX)
    assert len(states) == 1  # n_contacts; in flight no other int of the state reads 1
    fmu.setFMUstate(states[0])
    assert fmu.getInteger([BY_NAME["n_contacts"].vr]) == [INT_MAX]
    before = read_every_variable(fmu, unzipped[2])
    failed = impact.run(1e-9, 10**5)
    assert failed is not None and f"n_contacts = {INT_MAX}: a further contact" in failed
    after = read_every_variable(fmu, unzipped[2])
    assert after["n_contacts"] == INT_MAX and not after["in_contact"]
    assert np.all(np.isfinite([float(x) for x in after.values()])) and before.keys() == after.keys()
    fmu.freeFMUstate(states[0])
    impact.free()


@pytest.mark.parametrize("count", [-1, 0])
def test_restored_counters_that_no_integration_produces_are_refused(unzipped, count):
    """In contact the count is at least 1; it is never negative."""
    log = Log()
    fmu, good = _in_contact_state(unzipped[2], log)
    assert _with_count(good, fmu, count) == []
    expected = "must be >= 1 in contact" if count == 0 else "n_contacts = -1 is not valid"
    assert expected in log.text()
    fmu.freeInstance()
