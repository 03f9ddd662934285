"""Parameter studies with the nonlinear critical speed of every variant (issue 19 item 6).

One real variant is computed (the seed coach's wheelset on springs with the flange, a few
seconds) and compared with the single call; every other check replaces the one step that
calls the continuation (``railss.variants.variant_nonlinear_critical_speed``) by a fake in an
in-process executor, so that what a study does with each outcome (a speed, no stable cycle,
a failure, a result that would be a wrong number) is tested in milliseconds. The Dask cluster,
the Sobol' indices on a real Saltelli design and the study file's report on real variants are
marked slow.
"""

import json
import logging
import math
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pandas as pd
import pytest

import railss
from railss import variants
from railss.hunting import nonlinear_critical_speed
from railss.hunting.critical import NonlinearCriticalSpeed
from railss.study_file import load_study_spec, study_report
from study_helpers import Counting

FLANGE = dict(friction=0.3, creep_law="johnson-vermeulen", flange_clearance=0.0091,
              flange_stiffness=1.46e7)
NEEDED = {k: v for k, v in FLANGE.items() if k != "friction"}
#: The real variant's settings: a friction of 0.2 makes its continuation the cheapest (3 s).
REAL = {**FLANGE, "friction": 0.2}


@pytest.fixture(scope="module")
def wheelset():
    return railss.load_vehicle("seed").replace(layout="wheelset")


def fake(vehicle, linear, options, nonlinear, wheel_rail):
    """A continuation in no time: a stable cycle 1 m/s plus a friction-dependent bit below
    the linear critical speed."""
    speed = linear.speed - 1.0 - 10 * (wheel_rail["friction"] - 0.3) - vehicle.gamma
    return NonlinearCriticalSpeed(vehicle=vehicle.name, method=nonlinear["method"],
                                  status="critical", speed=speed, amplitude=0.009,
                                  frequency=linear.frequency, linear_speed=linear.speed,
                                  hopf="subcritical")


@pytest.fixture
def faked(monkeypatch):
    calls = []

    def spy(*args):
        calls.append(args)
        return fake(*args)

    monkeypatch.setattr(variants, "variant_nonlinear_critical_speed", spy)
    return calls


# -- one real variant -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def real(wheelset):
    """gamma 0.3 (a critical speed of 48.1 m/s), an invalid gamma and one without a linear
    critical speed below 150 m/s."""
    with ThreadPoolExecutor(1) as pool:
        return railss.parameter_study(wheelset, pd.DataFrame({"gamma": [0.3, -1.0, 0.01]}),
                                      pool, nonlinear=True, wheel_rail=REAL)


def test_a_variants_nonlinear_critical_speed_is_the_single_calls(real, wheelset):
    row = real.table.iloc[0]
    variant = wheelset.replace(gamma=0.3)
    linear = railss.critical_speed(variant, method="grid",
                                   n_grid=railss.defaults["parameter_study.n_grid"])
    single = nonlinear_critical_speed(variant, v_min=1.0, v_max=1.05 * linear.speed,
                                      branches="critical", **REAL)
    assert single.status == "critical" and row["nonlinear_status"] == "critical"
    assert row["nonlinear_critical_speed"] == single.speed
    assert row["nonlinear_amplitude"] == single.amplitude
    assert row["nonlinear_frequency"] == single.frequency
    assert row["nonlinear_gap"] == single.gap and 0 < row["nonlinear_gap"] < 0.1
    assert row["hopf"] == "subcritical"
    assert row["critical_speed"] == pytest.approx(single.linear_speed, abs=2e-3)


def test_variants_without_a_linear_critical_speed_are_not_continued(real):
    table = real.table
    assert list(table.columns) == ["gamma", *railss.variants.RESULT_COLUMNS,
                                   *railss.variants.NONLINEAR_COLUMNS, "error"]
    assert table["status"].tolist() == ["critical", "invalid", "stable"]
    assert table["nonlinear_status"].tolist() == ["critical", "invalid",
                                                  "no linear critical speed"]
    assert table.loc[1:, ["nonlinear_critical_speed", "nonlinear_amplitude",
                          "nonlinear_frequency", "nonlinear_gap"]].isna().all().all()
    assert "gamma must not be negative" in table["error"].iloc[1]
    assert str(table["nonlinear_status"].dtype) == "string" and str(table["hopf"].dtype) == "string"


# -- what a study does with each outcome (the continuation replaced) -------------------------

def _one(monkeypatch, outcome, samples=None, wheel_rail=FLANGE, **keywords):
    """The row of one variant whose nonlinear step returns (or raises) ``outcome``."""
    def step(vehicle, linear, options, nonlinear, wheel_rail):
        if isinstance(outcome, BaseException):
            raise outcome
        return outcome

    monkeypatch.setattr(variants, "variant_nonlinear_critical_speed", step)
    with Counting() as pool:
        study = railss.parameter_study("seed", samples or {"gamma": [0.1]}, pool,
                                       nonlinear=True, wheel_rail=wheel_rail, **keywords)
    return study.table.iloc[0]


def _result(**changes):
    values = dict(vehicle="seed", method="continuation", status="critical", speed=60.0,
                  amplitude=0.009, frequency=3.1, linear_speed=61.0, hopf="subcritical")
    return NonlinearCriticalSpeed(**{**values, **changes})


@pytest.mark.parametrize("error, said", [
    (ValueError("the shooting did not converge"), "the shooting did not converge"),
    (RuntimeError("integration failed"), "RuntimeError: integration failed"),
    (FloatingPointError("overflow"), "FloatingPointError: overflow"),
    (np.linalg.LinAlgError("singular matrix"), "singular matrix"),
])
def test_a_failed_computation_is_said_in_its_row_and_the_study_goes_on(monkeypatch, error,
                                                                        said):
    row = _one(monkeypatch, error)
    assert row["status"] == "critical" and math.isfinite(row["critical_speed"])
    assert row["nonlinear_status"] == "failed" and math.isnan(row["nonlinear_critical_speed"])
    assert row["error"] == f"nonlinear critical speed: {said}"


@pytest.mark.parametrize("status", ["no stable cycle", "no branch found", "still hunting",
                                    "no hunting"])
def test_no_stable_cycle_is_a_status_and_no_number(monkeypatch, status):
    row = _one(monkeypatch, _result(status=status, speed=None, amplitude=None, frequency=None))
    assert row["nonlinear_status"] == status and pd.isna(row["error"])
    assert row[["nonlinear_critical_speed", "nonlinear_amplitude", "nonlinear_frequency",
                "nonlinear_gap"]].isna().all()
    assert row["hopf"] == "subcritical"  # the branch's direction is known all the same


@pytest.mark.parametrize("result", [
    _result(speed=None), _result(speed=math.nan), _result(speed=-3.0),
    _result(status="no stable cycle", speed=60.0), _result(status="no branch found", speed=0.0),
    _result(status="found")])
def test_an_inconsistent_result_is_a_failure_never_a_number(monkeypatch, result):
    row = _one(monkeypatch, result)
    assert row["nonlinear_status"] == "failed" and math.isnan(row["nonlinear_critical_speed"])
    assert row["error"].startswith("nonlinear critical speed: ")


def test_a_ramp_down_gives_its_speed_without_a_cycle(monkeypatch):
    seen = []

    def step(vehicle, linear, options, nonlinear, wheel_rail):
        seen.append(nonlinear)
        return _result(method="ramp-down", amplitude=None, frequency=None, hopf=None)

    monkeypatch.setattr(variants, "variant_nonlinear_critical_speed", step)
    with Counting() as pool:
        row = railss.parameter_study("seed", {"gamma": [0.1]}, pool, nonlinear="ramp-down",
                                     wheel_rail=FLANGE).table.iloc[0]
    assert seen == [{"method": "ramp-down", "wheel_rail": FLANGE}]
    assert row["nonlinear_critical_speed"] == 60.0 and row["nonlinear_gap"] == 1.0
    assert math.isnan(row["nonlinear_amplitude"]) and pd.isna(row["hopf"])


def test_true_is_the_continuation_up_to_the_studys_top(faked):
    with Counting() as pool:
        railss.parameter_study("seed", {"gamma": [0.1]}, pool, nonlinear=True,
                               wheel_rail=FLANGE, v_min=20.0)
    vehicle, linear, options, nonlinear, wheel_rail = faked[0]
    assert nonlinear == {"method": "continuation", "wheel_rail": FLANGE, "above": 1.05}
    assert options["v_min"] == 20.0 and wheel_rail == FLANGE


# -- [wheel_rail] settings as design columns --------------------------------------------------

def test_wheel_rail_settings_vary_per_variant_and_a_bad_one_is_that_variants(faked):
    design = pd.DataFrame({"gamma": [0.1, 0.1, 0.1, 0.1], "friction": [0.2, 0.4, 1.5, np.nan],
                           "flange_clearance": [0.008, 0.01, 0.009, 0.009]})
    with Counting() as pool:
        table = railss.parameter_study("seed", design, pool, nonlinear=True,
                                       wheel_rail={"flange_stiffness": 1.46e7}).table
    assert [call[4]["friction"] for call in faked] == [0.2, 0.4]
    assert [call[4]["flange_clearance"] for call in faked] == [0.008, 0.01]
    assert faked[0][4]["flange_stiffness"] == 1.46e7
    speeds = table["nonlinear_critical_speed"]
    assert speeds[0] - speeds[1] == pytest.approx(2.0)  # the fake's 10 x friction
    assert table["status"].tolist()[2:] == ["invalid", "invalid"]
    assert table["nonlinear_status"].tolist()[2:] == ["invalid", "invalid"]
    assert "friction must lie in (0, 1], got 1.5" in table["error"][2]
    assert "friction must be a finite number" in table["error"][3]


@pytest.mark.parametrize("samples, keywords, message", [
    ({"friction": [0.3]}, {}, r"design column 'friction': friction is a \[wheel_rail\] "
                              r"setting .* in a nonlinear study \(nonlinear=True"),
    ({"gamma=friction": [0.3]}, {"nonlinear": True, "wheel_rail": NEEDED},
     r"a \[wheel_rail\] setting is a column of its own"),
    ({"friction": [0.3]}, {"nonlinear": True, "wheel_rail": FLANGE},
     r"wheel_rail: friction is a design column too: give it once"),
    ({"gamma": [0.1]}, {"nonlinear": "ramp"}, r"got 'ramp'; did you mean 'ramp-down'"),
    ({"gamma": [0.1]}, {"nonlinear": 1}, r"nonlinear must be True, False or a method"),
    ({"gamma": [0.1]}, {"nonlinear": "true"}, r"nonlinear must be True, False or a method"),
    ({"gamma": [0.1]}, {"wheel_rail": FLANGE}, r"wheel_rail is for the nonlinear critical "
                                               r"speed: give nonlinear too"),
    ({"gamma": [0.1]}, {"nonlinear": True, "wheel_rail": {**FLANGE, "frction": 0.2}},
     r"unknown setting 'frction'; did you mean 'friction'"),
    ({"gamma": [0.1]}, {"nonlinear": True, "wheel_rail": {**FLANGE, "friction": 2}},
     r"wheel_rail friction: friction must lie in \(0, 1\], got 2"),
    ({"gamma": [0.1]}, {"nonlinear": True, "wheel_rail": {**FLANGE, "friction": True}},
     r"wheel_rail friction: friction must be a finite number"),
    ({"gamma": [0.1]}, {"nonlinear": True, "wheel_rail": {**FLANGE, "flange_clearance": 9.1}},
     r"flange_clearance = 9.1 m is not plausible"),
    ({"gamma": [0.1]}, {"nonlinear": True, "wheel_rail": {**FLANGE, "creep_law": "jv"}},
     r"creep_law 'jv' is not one of"),
    ({"gamma": [0.1]}, {"nonlinear": True, "wheel_rail": {**FLANGE, "geometry": "nope.csv"}},
     r"nope.csv"),
    ({"gamma": [0.1]}, {"nonlinear": True, "wheel_rail": {**FLANGE, "geometry": "pair"}},
     r"geometry 'pair' needs the vehicle's wheel/rail pair"),
    ({"gamma": [0.1]}, {"nonlinear": True, "wheel_rail": [0.3]}, r"wheel_rail must be a "
                                                                 r"mapping"),
    ({"gamma": [0.1]}, {"nonlinear": True}, r"needs flange_clearance, flange_stiffness, "
                                            r"friction: give each in wheel_rail, as a design "
                                            r"column, or in the vehicle file's"),
    ({"flange_clearance": [0.009]}, {"nonlinear": True, "wheel_rail": {"friction": 0.3}},
     r"needs flange_stiffness: give it in wheel_rail"),
])
def test_bad_nonlinear_settings_are_refused_before_anything_is_computed(
        tmp_path, samples, keywords, message):
    out = tmp_path / "study"
    with Counting() as pool, pytest.raises(ValueError, match=message) as caught:
        railss.parameter_study("seed", samples, pool, out=out, **keywords)
    assert "\n" not in str(caught.value)
    assert pool.variants == 0 and not out.exists()


def test_the_pairs_geometry_with_a_column_the_pair_derives_is_refused():
    with Counting() as pool, pytest.raises(ValueError, match=r"wheel_rail geometry 'pair': "
                                           r"design column 'gamma' changes what the wheel/rail "
                                           r"pair derives"):
        railss.parameter_study("manchester", {"gamma": [0.2]}, pool, nonlinear=True,
                               wheel_rail={"geometry": "pair"})
    assert pool.variants == 0


def test_the_linear_creep_law_needs_no_friction(monkeypatch):
    row = _one(monkeypatch, _result(), wheel_rail={**NEEDED, "creep_law": "linear"})
    assert row["nonlinear_status"] == "critical"


# -- study directories ------------------------------------------------------------------------

def test_a_nonlinear_study_resumes_and_is_not_a_linear_one(faked, tmp_path):
    out = tmp_path / "study"
    design = pd.DataFrame({"gamma": [0.1, 0.2, 0.3], "friction": [0.2, 0.3, 0.4]})
    with Counting() as pool:
        first = railss.parameter_study("seed", design, pool, out=out, nonlinear=True,
                                       wheel_rail=NEEDED)
    manifest = json.loads((out / "study.json").read_text())
    assert manifest["nonlinear"] == {"method": "continuation", "wheel_rail": NEEDED,
                                     "above": 1.05}
    assert manifest["chunk_size"] == 1  # NONLINEAR_CHUNK, fewer for 3 variants on 1 worker
    (out / "chunks" / "chunk-000001.parquet").unlink()
    with Counting() as pool:
        again = railss.parameter_study("seed", design, pool, out=out, resume=True,
                                       nonlinear=True, wheel_rail=NEEDED)
    assert pool.variants == 1 and again.resumed == 2
    pd.testing.assert_frame_equal(again.table, first.table, check_exact=True)
    for keywords in ({"nonlinear": "ramp-down", "wheel_rail": NEEDED},
                     {"nonlinear": True, "wheel_rail": {**NEEDED, "flange_stiffness": 2e7}}):
        with Counting() as pool, pytest.raises(ValueError, match=r"its nonlinear differ"):
            railss.parameter_study("seed", design, pool, out=out, resume=True, **keywords)


def test_a_linear_study_stays_what_it_was(tmp_path):
    out = tmp_path / "study"
    with Counting() as pool:
        study = railss.parameter_study("seed", {"gamma": [0.1, 0.2]}, pool, out=out)
    assert "nonlinear" not in json.loads((out / "study.json").read_text())
    assert "nonlinear_status" not in study.table.columns
    # nor is it resumed as a nonlinear one
    with Counting() as pool, pytest.raises(ValueError, match=r"its nonlinear differ"):
        railss.parameter_study("seed", {"gamma": [0.1, 0.2]}, pool, out=out, resume=True,
                               nonlinear=True, wheel_rail=FLANGE)


def test_the_chunks_of_a_nonlinear_study_are_small():
    seen = []

    class Sizes(Counting):
        def submit(self, function, *args, **kwargs):
            seen.append(len(args[3]))
            return super().submit(function, *args, **kwargs)

    with Sizes() as pool:
        railss.parameter_study("seed", {"gamma": np.linspace(0.1, 0.3, 40)}, pool,
                               nonlinear=True, wheel_rail={**FLANGE, "creep_law": "linear"},
                               v_max=2.0)  # no variant has a critical speed below 2 m/s
    assert seen == [variants.NONLINEAR_CHUNK] * 10


# -- Sobol' indices ---------------------------------------------------------------------------

def test_sobol_indices_of_the_nonlinear_critical_speed(faked):
    with Counting() as pool:
        indices = railss.sobol_indices(
            "seed", {"gamma": ("uniform", 0.1, 0.2), "friction": ("uniform", 0.2, 0.4)}, 8,
            executor=pool, output="nonlinear_critical_speed", nonlinear=True,
            wheel_rail=NEEDED)
    assert indices.output == "nonlinear_critical_speed" and indices.n_evaluations == 32
    table = indices.table.set_index("parameter")
    assert np.isfinite(table[["S1", "ST"]].to_numpy()).all()
    # the fake's speed follows the linear one (conicity), friction moves it by 2 m/s at most
    assert table.loc["gamma", "ST"] > table.loc["friction", "ST"] > 0


def test_sobol_indices_refuse_a_nonlinear_output_of_a_linear_study():
    with pytest.raises(ValueError, match=r"'nonlinear_critical_speed' is a column of a "
                                         r"nonlinear study: give nonlinear=True"):
        railss.sobol_indices("seed", {"gamma": ("uniform", 0.1, 0.2)}, 4,
                             output="nonlinear_critical_speed")


def test_sobol_analysis_counts_the_variants_without_a_nonlinear_speed():
    table = pd.DataFrame({"gamma": np.linspace(0.1, 0.2, 12),
                          "nonlinear_critical_speed": [50.0] * 11 + [math.nan],
                          "status": ["critical"] * 12,
                          "nonlinear_status": ["critical"] * 11 + ["no stable cycle"]})
    with pytest.raises(ValueError, match=r"1 of 12 variants have no finite "
                                         r"nonlinear_critical_speed \(no stable cycle: 1\)"):
        railss.sobol_analysis(table, ["gamma"], output="nonlinear_critical_speed")


# -- study files ------------------------------------------------------------------------------

STUDY = """
vehicle = "seed"
design = "saltelli"
samples = 4
nonlinear = {nonlinear}

[distributions]
gamma = ["uniform", 0.1, 0.2]
friction = ["uniform", 0.2, 0.4]

[wheel_rail]
flange_clearance = 0.0091
flange_stiffness = 1.46e7
"""


def test_a_study_file_with_nonlinear_writes_its_indices_and_histogram(faked, tmp_path):
    path = tmp_path / "spec.toml"
    path.write_text(STUDY.format(nonlinear="true"))
    spec = load_study_spec(path)
    assert spec.nonlinear == {"method": "continuation", "above": 1.05,
                              "wheel_rail": {"flange_clearance": 0.0091,
                                             "flange_stiffness": 1.46e7}}
    out = tmp_path / "out"
    with ThreadPoolExecutor(1) as pool:
        page = study_report(spec, out, executor=pool)
    table = pd.read_csv(out / "study.csv")
    assert table["nonlinear_status"].eq("critical").all() and len(table) == 16
    indices = pd.read_csv(out / "sobol_indices_nonlinear.csv")
    assert indices["output"].eq("nonlinear_critical_speed").all()
    for name in ("nonlinear_critical_speed_histogram.png", "sobol_indices_nonlinear.png"):
        assert (out / "figures" / name).is_file()
    text = page.read_text()
    assert "nonlinear critical speed, median" in text and "sobol_indices_nonlinear.csv" in text


@pytest.mark.parametrize("old, new, message", [
    ("nonlinear = true", 'nonlinear = "ramp"', r"spec.toml: nonlinear must be .*did you mean "
                                               r"'ramp-down'"),
    ("nonlinear = true", "nonlinear = 1", r"spec.toml: nonlinear must be true, false or a "
                                          r"method"),
    ("nonlinear = true\n", "", r"spec.toml: design column 'friction': .* nonlinear = true"),
    ('nonlinear = true\n\n[distributions]\ngamma = ["uniform", 0.1, 0.2]\n'
     'friction = ["uniform", 0.2, 0.4]', '[distributions]\ngamma = ["uniform", 0.1, 0.2]',
     r"spec.toml: \[wheel_rail\] is for the nonlinear critical speed: give nonlinear too"),
    ("[wheel_rail]", "[wheel_rail]\nfriction = 0.3", r"spec.toml: \[wheel_rail\]: friction is "
                                                     r"a design column too"),
    ("[wheel_rail]", "[wheel_rail]\nfricton = 0.3", r"spec.toml: \[wheel_rail\]: unknown "
                                                    r"setting 'fricton'; did you mean 'friction'"),
    ("[wheel_rail]", '[wheel_rail]\ngeometry = "table.csv"',
     r"spec.toml: \[wheel_rail\]: .*/sub/table.csv"),  # beside the study file
    ("flange_stiffness = 1.46e7", "flange_stiffness = 10.0",
     r"spec.toml: \[wheel_rail\] flange_stiffness: .* not plausible"),
    ("flange_stiffness = 1.46e7", "", r"spec.toml: the nonlinear critical speed needs "
                                      r"flange_stiffness: give it in \[wheel_rail\]"),
    ("[wheel_rail]\nflange_clearance = 0.0091\nflange_stiffness = 1.46e7", "",
     r"spec.toml: the nonlinear critical speed needs flange_clearance, flange_stiffness"),
    ("nonlinear = true", "nonlinear = true\nwheel_rail = 3", r"not valid TOML"),
])
def test_bad_nonlinear_settings_of_a_study_file_name_the_file(tmp_path, old, new, message):
    folder = tmp_path / "sub"
    folder.mkdir()
    path = folder / "spec.toml"
    text = STUDY.format(nonlinear="true")
    assert old in text
    path.write_text(text.replace(old, new, 1))
    with pytest.raises(ValueError, match=message) as caught:
        load_study_spec(path)
    assert "\n" not in str(caught.value)


def test_a_wheel_rail_that_is_no_table_is_refused(tmp_path):
    path = tmp_path / "spec.toml"
    path.write_text(STUDY.format(nonlinear="true").split("[wheel_rail]")[0].replace(
        "nonlinear = true", "nonlinear = true\nwheel_rail = 3"))
    with pytest.raises(ValueError, match=r"spec.toml: \[wheel_rail\] must be a table"):
        load_study_spec(path)


def test_a_wheel_rail_column_without_nonlinear_is_refused_in_a_study_file(tmp_path):
    path = tmp_path / "spec.toml"
    path.write_text(STUDY.replace("nonlinear = {nonlinear}\n", "").replace(
        "[wheel_rail]\nflange_clearance = 0.0091\nflange_stiffness = 1.46e7\n", ""))
    with pytest.raises(ValueError, match=r"spec.toml: design column 'friction': .*nonlinear "
                                         r"= true"):
        load_study_spec(path)


# -- real computations: slow ------------------------------------------------------------------

@pytest.mark.slow
def test_sobol_indices_of_the_wheelsets_nonlinear_critical_speed(wheelset):
    """A tiny Saltelli design (N = 4, two parameters: 16 variants of a few seconds each)."""
    indices = railss.sobol_indices(
        wheelset, {"gamma": ("uniform", 0.25, 0.35), "friction": ("uniform", 0.2, 0.4)}, 4,
        workers=2, output="nonlinear_critical_speed", nonlinear=True, wheel_rail=NEEDED)
    table = indices.table.set_index("parameter")
    # the nonlinear critical speed follows the linear one, which conicity sets
    assert table.loc["gamma", "ST"] > table.loc["friction", "ST"]


@pytest.mark.slow
@pytest.mark.cluster
def test_a_nonlinear_study_on_a_dask_cluster_equals_the_local_one(wheelset):
    distributed = pytest.importorskip("distributed")
    design = pd.DataFrame({"gamma": [0.3, 0.4], "friction": [0.2, 0.3]})
    keywords = dict(nonlinear=True, wheel_rail=NEEDED, chunk_size=1)
    local = railss.parameter_study(wheelset, design, workers=2, **keywords)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None,
                                  silence_logs=logging.ERROR) as cluster, \
            distributed.Client(cluster) as client:
        remote = railss.parameter_study(wheelset, design, client, **keywords)
    pd.testing.assert_frame_equal(remote.table, local.table, check_exact=True)
    assert local["nonlinear_status"].tolist() == ["critical", "critical"]
