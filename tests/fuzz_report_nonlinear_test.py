"""Fuzzing of the report's nonlinear surface (issue 19 item 4): the study's ``nonlinear`` and
``ramp_rate`` are refused before anything is computed unless valid, and the cycle a report
draws (``hunting_cycle``) is, on any branch table, a stable cycle that is not a Hopf point,
below the linear critical speed whenever the table has such a cycle."""

import math

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import railss
from railss.hunting import hunting_cycle
from railss.study import StabilityStudy

VEHICLE = railss.load_vehicle("seed").replace(
    layout="wheelset", wheel_rail={"friction": 0.3, "flange_clearance": 0.0091,
                                   "flange_stiffness": 1.46e7})
SPEEDS = np.linspace(20.0, 150.0, 4)


def study(**options):
    return StabilityStudy(VEHICLE, SPEEDS, [0.1, 0.2], bode_hz=(0.5, 5.0, 4), **options)


@given(st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=6),
                 st.lists(st.booleans(), max_size=2)))
@settings(max_examples=30)
def test_the_nonlinear_option_is_none_or_a_bool(value):
    if value is None or isinstance(value, bool):
        assert study(nonlinear=value).nonlinear is (value is not False)
        return
    with pytest.raises(ValueError, match="nonlinear must be True, False or None"):
        study(nonlinear=value)


@given(st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(),
                 st.text(max_size=4), st.booleans()))
@settings(max_examples=30)
def test_the_ramp_rate_is_a_positive_number(value):
    good = (not isinstance(value, (bool, str)) and math.isfinite(value) and value > 0)
    if good:
        assert study(ramp_rate=value).ramp_rate == float(value)
        return
    with pytest.raises((ValueError, TypeError), match="ramp_rate"):
        study(ramp_rate=value)


@st.composite
def branch_tables(draw):
    n = draw(st.integers(0, 12))
    speeds = draw(st.lists(st.floats(40.0, 80.0), min_size=n, max_size=n))
    stable = draw(st.lists(st.booleans(), min_size=n, max_size=n))
    kinds = draw(st.lists(st.sampled_from(["", "", "", "hopf", "fold", "torus"]), min_size=n,
                          max_size=n))
    linear = draw(st.one_of(st.floats(40.0, 80.0), st.just(math.nan)))
    return pd.DataFrame({"branch": 0, "speed": speeds, "period": 0.3, "amplitude": 0.005,
                         "stable": stable, "kind": kinds, "linear_speed": linear},
                        index=pd.RangeIndex(n) + draw(st.integers(0, 5)))


@given(branch_tables(), st.booleans())
@settings(max_examples=60)
def test_the_cycle_drawn_is_a_stable_cycle_below_the_linear_speed_when_there_is_one(table,
                                                                                   as_read):
    if as_read:  # as a CSV file gives it back: empty kinds NaN
        table = table.assign(kind=table["kind"].replace("", np.nan))
    i = hunting_cycle(table)
    rows = table.reset_index(drop=True)
    kind = rows["kind"].fillna("")
    candidates = rows["stable"] & (kind != "hopf")
    if not candidates.any():
        assert i is None
        return
    assert isinstance(i, int) and rows["stable"].iloc[i] and kind.iloc[i] != "hopf"
    below = candidates & (kind == "") & (rows["speed"] < rows["linear_speed"])
    if below.any():
        assert below.iloc[i]
    else:
        assert rows["speed"].iloc[i] == rows.loc[candidates, "speed"].min()
