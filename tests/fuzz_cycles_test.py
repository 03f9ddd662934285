"""Fuzzing of the limit cycles' surface (issue 19): bad arguments are refused before any work
with one line naming them, and the bifurcation diagram draws any table of the right columns
(a CSV read back, a hand-made one) without error, its stable pieces solid."""

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from matplotlib import pyplot as plt

from fuzz_test import answered_or_refused
from railss.hunting import limit_cycles, nonlinear_critical_speed
from railss.hunting_plot import bifurcation_plot

FLANGE = dict(friction=0.3, flange_clearance=0.0091, flange_stiffness=1.46e7)


@given(st.one_of(st.text(max_size=12), st.integers(), st.none(), st.booleans()))
@settings(max_examples=25)
def test_an_unknown_branches_value_is_refused(value):
    if value in ("all", "critical"):
        return
    with pytest.raises(ValueError, match="branches must be one of"):
        limit_cycles("seed", branches=value, **FLANGE)


@given(st.one_of(st.integers(max_value=0), st.floats(allow_nan=True), st.text(max_size=4),
                 st.booleans()))
@settings(max_examples=25)
def test_a_bad_max_points_is_refused(value):
    if isinstance(value, float) and value.is_integer() and value >= 1:
        return
    with pytest.raises((ValueError, TypeError), match="max_points"):
        limit_cycles("seed", max_points=value, **FLANGE)


@given(st.floats(allow_nan=True, allow_infinity=True), st.floats(allow_nan=True,
                                                                allow_infinity=True))
@settings(max_examples=25)
def test_a_bad_speed_range_is_refused(low, high):
    if np.isfinite(low) and np.isfinite(high) and 0 < low < high:
        return
    with pytest.raises(ValueError, match="v_m"):
        limit_cycles("seed", low, high, **FLANGE)


@given(st.text(max_size=12))
@settings(max_examples=20)
def test_an_unknown_method_is_refused(method):
    if method in ("continuation", "ramp-down"):
        return
    with pytest.raises(ValueError, match="unknown method"):
        nonlinear_critical_speed("seed", method=method, **FLANGE)


@st.composite
def tables(draw):
    rows = draw(st.integers(min_value=0, max_value=30))
    branches = draw(st.lists(st.integers(0, 2), min_size=rows, max_size=rows))
    speeds = draw(st.lists(st.floats(1.0, 150.0), min_size=rows, max_size=rows))
    amplitudes = draw(st.lists(st.floats(0.0, 0.03), min_size=rows, max_size=rows))
    stable = draw(st.lists(st.booleans(), min_size=rows, max_size=rows))
    kinds = draw(st.lists(st.sampled_from(["", "hopf", "fold", "torus", "period-doubling"]),
                          min_size=rows, max_size=rows))
    table = pd.DataFrame({"branch": branches, "speed": speeds, "amplitude": amplitudes,
                          "stable": stable, "kind": kinds})
    if draw(st.booleans()):
        table["linear_speed"] = draw(st.floats(1.0, 150.0))
    return table.sort_values("branch", kind="stable").reset_index(drop=True)


@given(tables())
@settings(max_examples=30, suppress_health_check=[HealthCheck.too_slow])
def test_the_diagram_draws_any_table(table):
    figure = bifurcation_plot(table)
    ax = figure.axes[0]
    for line in ax.get_lines():
        if line.get_gid() == "stable":
            assert line.get_linestyle() == "-"
        elif line.get_gid() == "unstable":
            assert line.get_linestyle() == "--"
    drawn = sum(len(line.get_xdata()) for line in ax.get_lines()
                if line.get_gid() in ("stable", "unstable"))
    # every point once, and the points shared where the stability changes
    assert drawn >= len(table)
    plt.close(figure)


# --- the commands: answered or refused in one line, nothing of the user's touched ------------

@st.composite
def nonlinear_commands(draw):
    """``railss bifurcation`` and ``railss critical-speed --nonlinear`` with good, bad and
    missing options; the good speed ranges are narrow about the seed coach's Hopf point (a
    branch of a few points), or have no crossing."""
    def value(good, bad):  # mostly good: a refusal must not hide the answers
        return draw(st.sampled_from([good] * 3 + bad))

    command = draw(st.sampled_from([["bifurcation"]] * 3 + [["critical-speed", "--nonlinear"]] * 2
                                   + [["critical-speed", "--nonlinear", "ramp-down"],
                                      ["critical-speed", "--nonlinear", "ramp"]]))
    argv = command + ["--vehicle", value("user.toml", ["seed", "bad.toml", "nope"])]
    argv += ["--v-min", value("60.5", ["10", "0", "-1", "nan", "x"]),
             "--v-max", value("61.5", ["50", "1e300", "inf"])]
    for option, good, bad in (
            ("--friction", "0.3", ["0", "1.5", "nan"]),
            ("--flange-clearance", "0.0091", ["-1", "9.1", "inf"]),
            ("--flange-stiffness", "1.46e7", ["-5", "0"]),
            ("--creep-law", "johnson-vermeulen", ["polach", "linear", "polack"])):
        if draw(st.integers(0, 6)):  # mostly given: the seed has no [wheel_rail]
            argv += [option, value(good, bad)]
    if command[0] == "bifurcation":
        for option, values in (("--csv", ["cycles.csv", "user.txt", "user_dir", "",
                                          "no/dir/c.csv"]),
                               ("--plot", ["cycles.png", "cycles.txt", "user_dir"])):
            if draw(st.booleans()):
                argv += [option, draw(st.sampled_from(values))]
    if draw(st.booleans()):
        argv.append("--json")
    return argv + ["--quiet"]


_GOOD = ["--vehicle", "user.toml", "--v-min", "60.5", "--v-max", "61.5", "--friction", "0.3",
         "--flange-clearance", "0.0091", "--flange-stiffness", "1.46e7", "--quiet"]


@pytest.mark.slow
@settings(max_examples=20, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(argv=nonlinear_commands())
@example(argv=["bifurcation", *_GOOD, "--csv", "cycles.csv", "--plot", "cycles.png", "--json"])
@example(argv=["bifurcation", *_GOOD, "--csv", "user.txt"])  # the user's file, named: replaced
@example(argv=["critical-speed", "--nonlinear", *_GOOD, "--json"])  # no stable cycle in range
def test_any_nonlinear_command_is_answered_or_refused_in_one_line(argv):
    answered_or_refused(argv)
