"""Fuzzing (hypothesis) of the nonlinear surfaces: ``simulate_nonlinear``, ``nonlinear_system``,
``ramp_down`` and ``railss ramp-down`` keep the promises of tests/fuzz_test.py. Whatever comes in,
railss answers or refuses with one named message: never a traceback or an internal error, exit
codes 0, 1 or 2 only, no NaN in a result or a written table, nothing of the user's changed, and
a failure leaves nothing behind.
"""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

import railss
from fuzz_test import answered_or_refused

WHEELSET = railss.load_vehicle("seed").replace(layout="wheelset")

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -1.0, 1e-300, 1e300, 0.0091, 1.46e7, 0.3, 2.0, -0.0]),
    st.integers(min_value=-10 ** 30, max_value=10 ** 30),
    st.booleans(), st.text(max_size=5), st.none())
laws = st.one_of(st.sampled_from(["johnson-vermeulen", "polach", "linear", "Polach", "jv", ""]),
                 st.integers(), st.none())
geometries = st.one_of(st.sampled_from(["uniform", "pair", "no-such-table.csv", ""]), st.none())


@st.composite
def wheel_rail(draw):
    """Settings, each good, bad or left out."""
    chosen = {}
    for key, good, bad in (("friction", st.sampled_from([0.3, 0.15, 1.0]), numbers),
                           ("flange_clearance", st.sampled_from([0.0091, 0.005, math.inf]),
                            numbers),
                           ("flange_stiffness", st.sampled_from([1.46e7, 0.0, 3e7]), numbers),
                           ("creep_law", st.sampled_from(["johnson-vermeulen", "polach",
                                                          "linear"]), laws),
                           ("geometry", st.just("uniform"), geometries)):
        kind = draw(st.sampled_from(["good", "good", "bad", "absent"]))
        if kind != "absent":
            chosen[key] = draw(good if kind == "good" else bad)
    if draw(st.booleans()):
        chosen[draw(st.sampled_from(["frction", "mu", "flange"]))] = 0.3
    return chosen


def _named(error):
    """A refusal is one line that says something, not a bare exception name."""
    text = str(error)
    assert text and "\n" not in text.strip() and "Traceback" not in text, text


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(settings_=wheel_rail(),
       v=st.one_of(st.sampled_from([20.0, 40.0, 80.0, 0.0, -5.0, math.nan, True]),
                   st.just(lambda t: 30.0 + 0.0 * t), st.just(lambda t: 5.0 - 100.0 * t)),
       duration=st.sampled_from([0.05, 0.2, 0.0, -1.0, math.inf]),
       start=st.one_of(st.none(), st.dictionaries(
           st.sampled_from(["y_w1", "psi_w1", "y_w1_dot", "y_x"]),
           st.one_of(st.sampled_from([0.001, 0.02, 0.5, -0.05]), numbers), max_size=2)))
def test_any_nonlinear_simulation_is_finite_numbers_or_a_named_refusal(settings_, v, duration,
                                                                       start):
    try:
        result = railss.simulate_nonlinear(WHEELSET, v, None, duration, start, **settings_)
    except (ValueError, TypeError) as error:  # a DerailmentError is a ValueError
        _named(error)
        return
    assert np.isfinite(result.outputs).all() and np.isfinite(result.states).all()
    assert np.all(result.outputs[result.output_labels.index("v")] > 0)


@settings(max_examples=40, deadline=None)
@given(settings_=wheel_rail(), v=st.one_of(st.none(), numbers))
def test_any_nonlinear_system_is_a_system_or_a_named_refusal(settings_, v):
    try:
        system = railss.nonlinear_system(WHEELSET, v=v, **settings_)
    except (ValueError, TypeError) as error:
        _named(error)
        return
    x = np.zeros(system.nstates)
    for speed in (None, 30.0, -1.0):
        try:
            rates = system.dynamics(0.0, x, np.zeros(system.ninputs)) if speed is None else \
                system.linearize(x, 0, params={"v": speed}).A
        except ValueError as error:  # no speed given, or a bad one
            _named(error)
            continue
        assert np.isfinite(rates).all()


def _ramp_command(draw):
    argv = ["ramp-down", "--vehicle", draw(st.sampled_from(["seed", "user.toml", "bad.toml",
                                                             "nope"]))]
    for option, values in (
            ("--friction", ["0.3", "0", "1.5", "nan", "x"]),
            ("--flange-clearance", ["0.0091", "-1", "9.1", "inf"]),
            ("--flange-stiffness", ["1.46e7", "-5", "0"]),
            ("--creep-law", ["polach", "linear", "polack"]),
            ("--v-start", ["63", "0", "-1", "1e300"]),
            ("--v-end", ["55", "70", "nan"]),
            ("--rate", ["20", "0", "-1", "1e-12"]),
            ("--threshold", ["0.0005", "0", "nan"])):
        if draw(st.booleans()):
            argv += [option, draw(st.sampled_from(values))]
    for option, values in (("--csv", ["ramp.csv", "user.txt", "user_dir", "", "no/dir/r.csv"]),
                           ("--plot", ["ramp.png", "ramp.txt", "user_dir"])):
        if draw(st.booleans()):
            argv += [option, draw(st.sampled_from(values))]
    if draw(st.booleans()):
        argv.append("--json")
    return argv + ["--quiet"]


@st.composite
def ramp_commands(draw):
    return _ramp_command(draw)


@pytest.mark.slow
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(argv=ramp_commands())
def test_any_ramp_down_command_is_answered_or_refused_in_one_line(argv):
    answered_or_refused(argv)  # --json's null is strict JSON: no bare NaN either way
