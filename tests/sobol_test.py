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
    assert list(frame.columns) == ["parameter", "S1", "S1_conf", "ST", "ST_conf", "output",
                                   "conf_level", "n_evaluations"]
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
    assert list(indices.columns) == ["S1", "S1_conf", "ST", "ST_conf"]


def test_variants_without_a_critical_speed_are_named():
    spec = {"gamma": ("uniform", 0.01, 0.05), "c_sy": ("uniform", 1e4, 3e4)}
    with ThreadPoolExecutor(1) as pool, pytest.raises(ValueError, match="stable: "):
        railss.sobol_indices("seed", spec, 4, executor=pool, v_max=60)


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
