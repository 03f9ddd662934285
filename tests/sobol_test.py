"""Sobol' indices: SALib's estimator on our designs recovers the Ishigami function's indices."""

import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import railss

A, B = 7.0, 0.1  # the usual Ishigami constants


def ishigami(x):
    return np.sin(x[:, 0]) + A * np.sin(x[:, 1]) ** 2 + B * x[:, 2] ** 4 * np.sin(x[:, 0])


def ishigami_indices():
    """The analytic indices (Ishigami & Homma 1990; Sobol' & Levitan 1999), inputs U(-pi, pi)."""
    v1 = 0.5 * (1 + B * math.pi ** 4 / 5) ** 2
    v2 = A ** 2 / 8
    v13 = B ** 2 * math.pi ** 8 * (1 / 18 - 1 / 50)
    total = v1 + v2 + v13
    return [v1 / total, v2 / total, 0.0], [(v1 + v13) / total, v2 / total, v13 / total]


def test_ishigami_indices_within_their_confidence_intervals():
    # Any three parameter names: the design and the estimator do not build vehicles.
    names = ["x1", "x2", "x3"]
    spec = {name: ("uniform", -math.pi, math.pi) for name in names}
    design = railss.sample_design(spec, 1024, "saltelli", seed=2)
    assert len(design) == 1024 * 5
    table = design.assign(y=ishigami(design.to_numpy()))
    indices = railss.sobol_analysis(table, spec, "y")
    first, total = ishigami_indices()
    assert np.allclose(first, [0.3139, 0.4424, 0.0], atol=1e-4)  # the published values
    assert np.allclose(total, [0.5576, 0.4424, 0.2437], atol=1e-4)
    assert (np.abs(indices["S1"] - first) <= indices["S1_conf"]).all()
    assert (np.abs(indices["ST"] - total) <= indices["ST_conf"]).all()
    assert (indices["ST_conf"] < 0.1).all()  # intervals narrow enough to mean something
    assert (indices.output, indices.conf_level, indices.n_evaluations) == ("y", 0.95, 5120)
    frame = indices.to_pandas()
    assert not frame.attrs and len(frame) == len(indices) == 3
    assert list(frame.columns) == ["parameter", "S1", "S1_conf", "ST", "ST_conf", "note",
                                   "output", "conf_level", "n_evaluations"]
    assert frame["note"].isna().all()  # intervals narrow: nothing to say
    assert set(frame["output"]) == {"y"} and set(frame["n_evaluations"]) == {5120}


@pytest.mark.slow
def test_sobol_indices_of_the_critical_speed():
    """Conicity dominates the critical speed (seed section 5) over a vertical damping."""
    spec = {"gamma": ("uniform", 0.05, 0.3), "c_sz": ("uniform", 1e4, 3e4)}
    with ThreadPoolExecutor(1) as pool:
        result = railss.sobol_indices("seed", spec, 32, executor=pool)
    assert isinstance(result, railss.sobol.SobolIndices) and result.n_evaluations == 32 * 4
    indices = result.table.set_index("parameter")
    assert indices.loc["gamma", "S1"] > 0.9 and indices.loc["c_sz", "ST"] < 0.05
    assert list(indices.columns) == ["S1", "S1_conf", "ST", "ST_conf", "note"]


def test_variants_without_a_critical_speed_are_named():
    spec = {"gamma": ("uniform", 0.01, 0.05), "c_sy": ("uniform", 1e4, 3e4)}
    with ThreadPoolExecutor(1) as pool, pytest.raises(ValueError, match="stable: "):
        railss.sobol_indices("seed", spec, railss.sobol.MIN_SAMPLES, executor=pool, v_max=60)


@pytest.mark.parametrize("seed", [0, 7])
def test_the_intervals_are_reproducible_for_every_seed(seed):
    """SALib seeds its bootstrap only for a truthy seed; railss's default seed 0 too must give
    the same intervals twice (and a different seed other intervals)."""
    names = ["x1", "x2", "x3"]
    spec = {name: ("uniform", -math.pi, math.pi) for name in names}
    design = railss.sample_design(spec, 64, "saltelli", seed=2)
    table = design.assign(y=ishigami(design.to_numpy()))
    first, again, other = (railss.sobol_analysis(table, spec, "y", seed=s).to_pandas()
                           for s in (seed, seed, seed + 1))
    assert first.equals(again)
    assert not first["ST_conf"].equals(other["ST_conf"])


# -- issue 17 items 10 and 14 ------------------------------------------------------------------

SPREAD = {"gamma": ("uniform", 0.05, 0.3), "c_sy": ("uniform", 1e4, 4e4)}


@pytest.fixture
def no_study(monkeypatch):
    """Fails a test whose call reaches the study: its refusal had to come first."""
    def study(*args, **kwargs):
        raise AssertionError("the study was computed")
    monkeypatch.setattr(railss.sobol, "parameter_study", study)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_10_too_few_base_points_are_refused_before_the_study(no_study, n):
    """Was: n = 1 gave gamma S1 = 1.97 +- 0.0, n = 2 1.79 +- 0.14, without a word."""
    with pytest.raises(ValueError, match=f"^n: Sobol' indices need at least "
                                         f"{railss.sobol.MIN_SAMPLES} base points N .* got "
                                         f"N = {n}$"):
        railss.sobol_indices("seed", SPREAD, n)


def test_10_an_analysis_of_too_few_base_points_is_refused():
    design = railss.sample_design(SPREAD, 2, "saltelli", seed=1)
    with pytest.raises(ValueError, match="8 rows, a Saltelli design of 2 parameters: Sobol' "
                                         "indices need at least 4 base points"):
        railss.sobol_analysis(design.assign(y=np.arange(8.0)), SPREAD, "y")


def test_10_wide_intervals_warn_and_the_table_says_so():
    names = ["x1", "x2", "x3"]
    spec = {name: ("uniform", -math.pi, math.pi) for name in names}
    design = railss.sample_design(spec, 8, "saltelli", seed=2)
    with pytest.warns(UserWarning, match=r"from N = 8 base points: wide confidence intervals "
                                         r"\(half-width > 0.1\) for x1 \(S1 \+- "):
        indices = railss.sobol_analysis(design.assign(y=ishigami(design.to_numpy())), spec,
                                        "y")
    table = indices.table.set_index("parameter")
    wide = (table[["S1_conf", "ST_conf"]] > railss.sobol.WIDE_CONF).any(axis=1)
    assert wide.any() and table.loc[wide, "note"].str.startswith("wide interval").all()
    assert table.loc[~wide, "note"].isna().all()


def test_10_an_index_outside_0_1_beyond_its_interval_is_said():
    """The issue's n = 2 case (gamma S1 = 1.79 +- 0.14) in a form N >= 4 still shows: an
    output only gamma moves, and a design whose ST lies above 1 beyond its interval."""
    design = railss.sample_design(SPREAD, 4, "saltelli", seed=5)
    with pytest.warns(UserWarning) as caught:
        indices = railss.sobol_analysis(design.assign(y=1.0 / design["gamma"]), SPREAD, "y")
    frame = indices.table.set_index("parameter")
    assert frame.loc["gamma", "ST"] - frame.loc["gamma", "ST_conf"] > 1
    assert "outside [0, 1] beyond its interval (ST 1.51 +- 0.49)" in frame.loc["gamma", "note"]
    assert frame["note"].notna().tolist() == [True, False]  # c_sy: nothing to say
    assert len(caught) == 1
    assert "outside [0, 1] beyond their interval: gamma ST 1.51 +- 0.49" in str(
        caught[0].message)


@pytest.mark.parametrize("constant", [3.0, 0.0, 61.0 + 1e-13])
def test_10_a_constant_output_has_undefined_indices_said_so(constant):
    """Was: 0 +- 0 for every index, where the variance they divide is 0."""
    design = railss.sample_design(SPREAD, 8, "saltelli", seed=1)
    y = np.full(len(design), 3.0 if constant != 61.0 + 1e-13 else 61.0)
    y[::7] = constant  # rounding at most
    with pytest.warns(UserWarning, match=r"^Sobol' indices of y undefined \(NaN\): y does not "
                                         "vary over the design's A and B rows"):
        indices = railss.sobol_analysis(design.assign(y=y if constant != 0.0 else 0.0), SPREAD,
                                        "y")
    frame = indices.to_pandas()
    assert frame[["S1", "S1_conf", "ST", "ST_conf"]].isna().all().all()
    assert frame["note"].str.startswith("undefined: y does not vary").all()


@pytest.mark.parametrize("arguments, match", [
    (dict(conf_level=1.5), "^conf_level must be between 0 and 1, got 1.5"),
    (dict(conf_level=True), "^conf_level must be"),
    (dict(output="critical_sped"), "^output must be a numeric column .* did you mean "
                                   "'critical_speed'"),
    (dict(output="mode"), "^output must be a numeric column"),
    (dict(output="ride_index_30"), "^output must be a numeric column"),
    (dict(seed=-1), "^seed must be an integer >= 0"),
    (dict(seed=1.5), "^seed must be"),
    (dict(n=4.5), "^n must be an integer"),
    (dict(n=True), "^n must be an integer"),
    (dict(distributions={"gamma": ("uniform", 0.3, 0.05)}), "need low < high"),
    (dict(distributions={}), "at least one parameter distribution"),
])
def test_14_every_argument_is_checked_before_the_study(no_study, arguments, match):
    """Was: conf_level=1.5 failed in SALib after every variant had been computed."""
    call = dict(vehicle="seed", distributions=SPREAD, n=8) | arguments
    with pytest.raises(ValueError, match=match):
        railss.sobol_indices(**call)


def test_14_a_bad_default_is_refused_before_the_study(no_study):
    try:
        railss.set_defaults("sobol", num_resamples=1)
        with pytest.raises(ValueError, match="^num_resamples must be an integer >= 2"):
            railss.sobol_indices("seed", SPREAD, 8)
    finally:
        railss.reset_defaults()


def test_14_a_ride_index_of_the_ride_speeds_is_an_output(monkeypatch):
    asked = {}

    def study(vehicle, design, **kwargs):
        asked.update(kwargs)
        raise RuntimeError("stop here")
    monkeypatch.setattr(railss.sobol, "parameter_study", study)
    with pytest.raises(RuntimeError, match="stop here"):
        railss.sobol_indices("seed", SPREAD, 8, output="ride_index_30", ride_speeds=[30.0])
    assert asked["ride_speeds"] == [30.0]


@pytest.mark.parametrize("arguments, match", [
    (dict(table="study.csv"), "^table must be a ParameterStudy or a pandas DataFrame"),
    (dict(distributions="ab"), "^distributions must be a mapping or a sequence"),
    (dict(distributions=["gamma", "gamma"]), "name each parameter once"),
    (dict(output="yy"), "^no column 'yy' in the table; did you mean 'y'"),
    (dict(num_resamples=1), "^num_resamples must be an integer >= 2"),
    (dict(seed="0"), "^seed must be"),
    (dict(conf_level=0.0), "^conf_level must be between 0 and 1"),
])
def test_14_every_argument_of_the_analysis_is_checked(arguments, match):
    design = railss.sample_design(SPREAD, 8, "saltelli", seed=1)
    call = dict(table=design.assign(y=design["gamma"]), distributions=SPREAD, output="y")
    with pytest.raises(ValueError, match=match):
        railss.sobol_analysis(**(call | arguments))


@pytest.mark.parametrize("column", [["a"] * 32, [True, False] * 16])
def test_14_a_column_of_strings_or_bools_is_refused(column):
    design = railss.sample_design(SPREAD, 8, "saltelli", seed=1)
    with pytest.raises(ValueError, match="^column 'y' must hold numbers"):
        railss.sobol_analysis(design.assign(y=column), SPREAD, "y")
