"""The numbers of railss before its restructuring into layers (issue 15), kept.

``tests/data/results_before_issue15.json`` was written by the code before the change (commit
8a89ce8) for every preset, the vehicle file of tests/data and two seed variants with the
optional elements, in every layout: the hashes of every model matrix, which must stay equal bit
for bit (they are sums and products, the same on every machine), and critical speeds,
crossings, modes, a conicity sweep and the contact of S1002 on 60E1, which must stay equal to
1e-12 (they come out of LAPACK's eigenvalue solvers, whose last bits may follow the BLAS
build).
"""

import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

import railss

DATA = Path(__file__).parent / "data"
BEFORE = json.loads((DATA / "results_before_issue15.json").read_text())


def _vehicle(name):
    if name in BEFORE["variants"]:
        return railss.load_vehicle("seed").replace(**BEFORE["variants"][name])
    return railss.load_vehicle(DATA / name if name.endswith(".toml") else name)


def _hash(array):
    return hashlib.sha256(np.ascontiguousarray(array).tobytes()).hexdigest()


def _close(values, expected):
    return values == pytest.approx(expected, rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("key", sorted(BEFORE["matrices"]))
def test_the_model_matrices_are_bit_for_bit_as_before(key):
    name, layout = key.split("|")
    model = railss.linear_model(_vehicle(name).replace(layout=layout))
    a0, a1, b = model.state_matrices
    arrays = dict(M=model.M, C_s=model.C_s, C_r=model.C_r, K_s=model.K_s, K_r=model.K_r,
                  B_eta=model.B_eta, K_qu=model.K_qu, K_uu=model.K_uu, C_u=model.C_u, A_0=a0,
                  A_1=a1, B=b)
    assert {k: _hash(v) for k, v in arrays.items()} == BEFORE["matrices"][key]


@pytest.mark.parametrize("key", sorted(BEFORE["critical"]))
def test_the_critical_speeds_are_as_before(key):
    name, method = key.split("|")
    result = railss.critical_speed(_vehicle(name), method=method)
    expected = BEFORE["critical"][key]
    assert (result.status, result.mode) == (expected["status"], expected["mode"])
    if expected["speed"] is None:  # unstable from the lowest speed: no crossing
        assert (result.speed, result.frequency) == (None, None)
    else:
        assert _close([result.speed, result.frequency], [expected["speed"],
                                                         expected["frequency"]])
    assert _close([x for i in result.intervals for x in i],
                  [x for i in expected["intervals"] for x in i])


@pytest.mark.parametrize("name", sorted(BEFORE["crossings"]))
def test_the_crossings_and_modes_are_as_before(name):
    vehicle = _vehicle(name)
    crossings, expected = railss.hopf_crossings(vehicle, 1.0, 150.0), BEFORE["crossings"][name]
    assert crossings["mode"].tolist() == expected["mode"]
    assert crossings["direction"].tolist() == expected["direction"]
    assert _close(crossings["speed"].tolist(), expected["speed"])
    assert _close(crossings["frequency"].tolist(), expected["frequency"])
    modes, expected = railss.modes(vehicle, 50.0), BEFORE["modes"][name]
    assert modes["label"].tolist() == expected["label"]
    assert _close(modes["frequency_hz"].tolist(), expected["frequency_hz"])
    assert _close(modes["damping_ratio"].tolist(), expected["damping_ratio"])


def test_the_sweep_and_the_contact_are_as_before():
    sweep = BEFORE["sweep_gamma"]
    result = railss.critical_speed_sweep("seed", "gamma", sweep["values"])
    assert result["mode"].tolist() == sweep["mode"]
    assert _close(result["critical_speed"].tolist(), sweep["critical_speed"])
    expected = BEFORE["conicity_S1002_60E1"]
    conicity = railss.equivalent_conicity(railss.contact_geometry("S1002", "60E1"),
                                          expected["amplitudes"])
    assert _close(conicity["conicity"].tolist(), expected["conicity"])
    parameters = railss.contact_parameters(Q=80000.0)
    assert _close([float(parameters[k]) for k in BEFORE["contact_parameters_Q80000"]],
                  list(BEFORE["contact_parameters_Q80000"].values()))
