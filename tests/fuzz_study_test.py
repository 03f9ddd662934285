"""Property-based fuzzing (hypothesis) of parameter studies (issue 17): random study files,
random ``parameter_study`` designs and settings, random study directories.

Whatever comes in, railss answers or refuses in one line that names the file or the argument:
never a traceback or an exception of another kind, a refusal before anything is computed or
written (no variant reaches the executor, no directory appears), a size argument refused
without allocating (the memory limit's guard, railss._validate.check_size), nothing of the
user's changed, no chunk of another study read back, no NaN where a number is promised.

The example counts come from the hypothesis profile (tests/conftest.py). The designs that do
compute are tiny (at most 4 variants, a grid of at most 6 speeds) on one in-process thread.
"""

import contextlib
import fcntl
import hashlib
import json
import math
import os
import shutil
import tempfile
import tracemalloc
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, event, given, settings, strategies as st

import railss
from study_helpers import Counting
from railss import _files
from railss.cli import main
from railss.designs import METHODS
from railss.hunting.critical import NonlinearCriticalSpeed
from railss.study_file import StudySpec, load_study_spec
from railss.variants import NONLINEAR_STATUSES
from railss.vehicle import wheel_rail_value

#: Exceptions a refusal may raise: ValueError (VehicleError, OutputError), TypeError for a
#: samples argument of the wrong kind, OSError subclasses for the directory.
REFUSALS = (ValueError, TypeError, FileExistsError, BlockingIOError)
#: Memory a refused call may take [bytes] (its inputs aside): far below the limit (2 GB).
REFUSAL_MEMORY = 50e6


@contextlib.contextmanager
def default_memory_limit():
    """The default limit, whatever the environment says (so the sizes below are huge)."""
    before = os.environ.pop("RAILSS_MAX_MEMORY", None)
    try:
        yield
    finally:
        if before is not None:
            os.environ["RAILSS_MAX_MEMORY"] = before


def digest(folder):
    """``{relative path: sha256}`` of every file under ``folder`` (symlinks as their target
    text), and the folders as None."""
    found = {}
    for path in sorted(Path(folder).rglob("*")):
        name = str(path.relative_to(folder))
        if path.is_symlink():
            found[name] = os.readlink(path)
        elif path.is_dir():
            found[name] = None
        else:
            found[name] = hashlib.sha256(path.read_bytes()).hexdigest()
    return found


def one_line(text):
    return "\n" not in str(text).strip() and "Traceback" not in str(text)


# -- study files ------------------------------------------------------------------------------

toml_junk = st.sampled_from([
    "true", "false", "0", "-1", "1.5", "1e999", "nan", "inf", "-inf", '"fast"', '"150"', "''",
    "[]", "[true, false]", '["0.1"]', "{}", "2026-01-01", "1000000000000", "10000000000",
    "-0.0", "[1, [2]]", '"0.1:0.3:0.05"', '"0.1:0.3:3"', "[5000.0]", "[30.0, 30.0]"])
top_values = {
    "vehicle": st.sampled_from(['"seed"', '"seed-printed"', '"sed"', '"coach.toml"', "3",
                                '"bogie"']),
    "design": st.sampled_from(['"saltelli"', '"sobol"', '"lhs"', '"random"', '"factorial"',
                               '"sobl"', "1"]),
    "samples": st.sampled_from(["1", "2", "4", "0", "-3", "true", "1.5", '"4"',
                                "1000000000000", "100000000"]),
    "seed": st.sampled_from(["0", "7", "-1", "1.5", "true", '"x"']),
    "chunk_size": st.sampled_from(["1", "200", "0", '"big"', "2.0", "true"]),
    "sampels": st.just("4"),
}
grid_values = st.sampled_from(["[0.1, 0.2]", "[0.05]", '"0.1:0.3:3"', '"0.1:0.3:100000"',
                               "[true, false]", '["0.1"]', "0.1", "[]", "[nan]", "[1e999]",
                               "[1.0e4, 2.0e4]", '"0.1:0.3:0.05"', '"a:b:c"'])
distribution_values = st.sampled_from([
    '["uniform", 0.1, 0.3]', '["normal", 0.2, 0.01, 0.1, 0.3]', '["lognormal", 2.5e4, 0.2]',
    '["uniform", 0.3, 0.1]', '["gauss", 0.1, 0.2]', '["uniform", true, 0.2]', '"uniform"',
    '["normal", 0.1, -1.0]', '["uniform", "0.1", 0.2]', "[]", '["uniform", 0.1, 1e999]'])
grid_keys = st.sampled_from(["gamma", "c_sy", "k_px=k_py", "gama", "k_px=k_px", "m_c"])
critical_values = {
    "v_min": st.sampled_from(["1.0", "10", "100.0", "0", '"1"', "true", "-5.0"]),
    "v_max": st.sampled_from(["150.0", "80", "50.0", '"150"', "5000.0", "nan", "inf"]),
    "tol": st.sampled_from(["0.001", "0.1", "0", "-1", "true", '"0.1"']),
    "n_grid": st.sampled_from(["4", "8", "1", "2.5", "10000000000", "1000000000000", "true"]),
    "vmax": st.just("150.0"),
}
nonlinear_values = {
    "nonlinear": st.sampled_from(["true", "false", '"continuation"', '"ramp-down"', '"ramp"',
                                  "1", '"true"', "[]"]),
    "friction": st.sampled_from(["0.3", "1.5", "0", "-0.1", "true", '"0.3"', "nan", "inf",
                                 '["uniform", 0.2, 0.4]', '["uniform", 0.2, 1.5]']),
    "flange_clearance": st.sampled_from(["0.0091", "9.1", "inf", "0", "-1.0", '"9 mm"',
                                         '["uniform", 0.008, 0.01]']),
    "flange_stiffness": st.sampled_from(["1.46e7", "10.0", "0", "-1e7", "true"]),
    "creep_law": st.sampled_from(['"linear"', '"polach"', '"Johnson Vermeulen"', '"jv"', "3"]),
    "geometry": st.sampled_from(['"uniform"', '"pair"', '"unifrom"', '"table.csv"', "1", '""']),
    "frictoin": st.just("0.3"),
}
output_values = {
    "ride_speeds": st.sampled_from(["[]", "[30.0]", "[5000.0]", '["fast"]', "[true]", "30.0",
                                    "[30.0, 30.0]", "[-1.0]", "[nan]"]),
    "track": st.sampled_from(['"fra5"', '"fra9"', "5", '"erri-low"']),
    "ride_speed": st.just("[30.0]"),
}


#: Valid files to start from: a grid and a sampled design, both tiny.
VALID = {
    "grid": {"": {"vehicle": '"seed"', "chunk_size": "2"},
             "grid": {"gamma": "[0.1, 0.2]", '"k_px=k_py"': "[1.0e6]"},
             "critical_speed": {"n_grid": "4", "v_max": "100.0"}},
    "distributions": {"": {"design": '"lhs"', "samples": "2", "seed": "3"},
                      "distributions": {"gamma": '["uniform", 0.1, 0.3]',
                                        "c_sy": '["lognormal", 2.5e4, 0.2]'},
                      "critical_speed": {"tol": "0.01"},
                      "outputs": {"ride_speeds": "[30.0]", "track": '"fra5"'}},
    "nonlinear": {"": {"design": '"lhs"', "samples": "2", "nonlinear": "true"},
                  "distributions": {"gamma": '["uniform", 0.1, 0.3]',
                                    "friction": '["uniform", 0.2, 0.4]'},
                  "wheel_rail": {"flange_clearance": "0.0091", "flange_stiffness": "1.46e7"}},
}
#: What a value of each key may become instead.
MUTATIONS = {**top_values, **critical_values, **output_values, **nonlinear_values,
             "gamma": grid_values,
             '"k_px=k_py"': grid_values, "c_sy": distribution_values}


@st.composite
def study_files(draw):
    """A valid study file with a few of its values changed (to a mistyped, out of range or
    huge one), keys added, misspelt or dropped, tables swapped, a line of garbage; in one of
    several encodings, a byte-order mark included."""
    kind = draw(st.sampled_from(sorted(VALID)))
    tables = {name: dict(entries) for name, entries in VALID[kind].items()}
    for _ in range(draw(st.integers(0, 3))):
        table = draw(st.sampled_from(sorted(tables)))
        action = draw(st.sampled_from(["value", "value", "junk", "add", "drop", "swap"]))
        keys = sorted(tables[table])
        if action in ("value", "junk") and keys:
            key = draw(st.sampled_from(keys))
            choices = MUTATIONS.get(key, toml_junk)
            tables[table][key] = draw(toml_junk if action == "junk" else choices)
        elif action == "add":
            key = draw(st.sampled_from(sorted(MUTATIONS)))
            tables[table][key] = draw(MUTATIONS[key])
        elif action == "drop" and keys:
            del tables[table][draw(st.sampled_from(keys))]
        elif action == "swap":  # the other kind's design table beside or instead of this one
            other = "grid" if kind != "grid" else "distributions"
            tables[other] = dict(VALID[other][other])
            if draw(st.booleans()):
                tables.pop(kind, None)
    lines = [f"{key} = {value}" for key, value in tables.pop("").items()]
    for name, entries in tables.items():
        lines += [f"[{name}]"] + [f"{key} = {value}" for key, value in entries.items()]
    if draw(st.integers(0, 9)) == 0:
        lines.insert(draw(st.integers(0, len(lines))), draw(st.text(max_size=10)))
    text = "\n".join(lines) + "\n"
    encoding = draw(st.sampled_from(["utf-8", "utf-8", "utf-8", "utf-8-sig", "utf-16", "raw"]))
    if encoding == "raw":
        return draw(st.binary(max_size=120))
    return text.encode(encoding, errors="replace")


@settings(suppress_health_check=[HealthCheck.too_slow])
@given(data=study_files())
def test_any_study_file_loads_or_is_refused_naming_itself(data):
    """A study file is a StudySpec or one line naming the file; a refused one starts nothing
    (``railss study``: exit 1, no directory)."""
    with tempfile.TemporaryDirectory() as name, default_memory_limit():
        folder = Path(name)
        railss.load_vehicle("seed").replace(name="coach").to_toml(folder / "coach.toml")
        path = folder / "spec.toml"
        path.write_bytes(data)
        try:
            spec = load_study_spec(path)
        except ValueError as error:  # VehicleError too
            event("refused")
            assert str(error).startswith(f"{path}: "), error
            assert one_line(error) and "np.float64" not in str(error), error
            out = folder / "out"
            with contextlib.redirect_stderr(io := _Buffer()):
                code = main(["study", str(path), "--out", str(out), "-q"])
            assert code == 1 and io.lines() == 1 and ": error: " in io.text, io.text
            assert not out.exists()  # refused before anything was computed or written
            return
        event("loaded")
        assert isinstance(spec, StudySpec)
        assert spec.design in (*METHODS, "factorial")
        assert spec.samples is None or (isinstance(spec.samples, int) and spec.samples >= 1)
        assert all(isinstance(v, (int, float)) and math.isfinite(v) and not isinstance(v, bool)
                   for v in spec.options.values())
        assert all(math.isfinite(v) and 0 < v <= 1000 for v in spec.ride_speeds)
        if spec.grid is not None:
            assert all(isinstance(v, float) and math.isfinite(v)
                       for values in spec.grid.values() for v in values)
        if spec.nonlinear is not None:
            _check_nonlinear(spec.nonlinear)


def _check_nonlinear(nonlinear):
    """What a checked study's nonlinear settings may hold: a method, and settings as a vehicle
    file's [wheel_rail] takes them (the continuation's top above 1)."""
    assert nonlinear["method"] in ("continuation", "ramp-down")
    assert nonlinear.get("above", 1.05) > 1
    for key, value in nonlinear["wheel_rail"].items():
        assert wheel_rail_value(key, value) == value
    json.dumps(nonlinear)  # into study.json as it is


class _Buffer:
    """stderr captured as text."""

    def __init__(self):
        self.text = ""

    def write(self, text):
        self.text += text

    def flush(self):
        pass

    def lines(self):
        return len([line for line in self.text.splitlines() if ": warning: " not in line])


# -- parameter_study's designs and settings ---------------------------------------------------

cells = st.one_of(
    st.floats(0.02, 0.4), st.floats(allow_nan=True, allow_infinity=True), st.booleans(),
    st.sampled_from(["0.1", "x", "", None, 1j, 10 ** 400, -1, 0]))
columns = st.sampled_from(["gamma", "c_sy", "k_px=k_py", "gama", "gamma=gamma"])


@st.composite
def designs(draw):
    """``(samples, keywords, huge)``: a DataFrame of random cells, or a grid mapping of
    sizes up to 10^18 combinations; settings good, bad or huge."""
    huge = draw(st.booleans())
    if huge:  # the sizes: a grid of many combinations, or a grid of speeds of 10^7 to 10^12
        if draw(st.booleans()):
            k = draw(st.integers(10 ** 4, 10 ** 5))  # 10^8 combinations and more
            samples = {name: np.linspace(0.1, 0.3, k) for name in
                       draw(st.lists(st.sampled_from(["gamma", "c_sy", "m_c"]), min_size=2,
                                     max_size=3, unique=True))}
            keywords = {}
        else:
            samples = {"gamma": [0.1, 0.2]}
            keywords = {"n_grid": draw(st.sampled_from([10 ** 7, 10 ** 9, 10 ** 10, 10 ** 12,
                                                        1e15]))}
        return samples, keywords, True
    names = draw(st.lists(columns, min_size=1, max_size=2, unique=True))
    rows = draw(st.integers(0, 4) if draw(st.integers(0, 3)) == 0 else st.integers(1, 3))
    frame = pd.DataFrame({name: pd.Series([draw(cells) for _ in range(rows)], dtype=object)
                          for name in names})
    if draw(st.integers(0, 2)):  # numbers as numbers: a design that may compute
        frame = pd.DataFrame({name: [draw(st.floats(0.02, 0.4)) if name == "gamma" else
                                     draw(st.floats(1e4, 4e4)) if name == "c_sy" else
                                     draw(st.floats(5e5, 2e6)) for _ in range(rows)]
                              for name in names})
    keywords = {"n_grid": draw(st.sampled_from([2, 4, 6])), "v_max": 100.0,
                "chunk_size": draw(st.sampled_from([None, 1, 2])),
                "ride_speeds": draw(st.sampled_from([(), (), [30.0]]))}
    if draw(st.booleans()):  # one setting bad
        key, value = draw(st.sampled_from([
            ("n_grid", 1), ("n_grid", 2.5), ("n_grid", True), ("n_grid", "4"),
            ("v_max", "150"), ("v_max", 5000.0), ("v_max", float("nan")), ("v_max", 0.5),
            ("tol", 0.0), ("tol", True), ("ride_speeds", [5000.0]), ("ride_speeds", ["fast"]),
            ("ride_speeds", [True]), ("ride_speeds", [30.0, 30.0]), ("chunk_size", 0),
            ("chunk_size", "big"), ("track", "fra9"), ("track", 5), ("resume", "yes"),
            ("resume", 1), ("workers", 0)]))
        keywords[key] = value
        if key == "track":
            keywords["ride_speeds"] = [30.0]
    return frame, keywords, False


@settings(suppress_health_check=[HealthCheck.too_slow])
@given(case=designs())
def test_any_design_is_a_table_or_a_refusal_before_computing(case):
    samples, keywords, huge = case
    with tempfile.TemporaryDirectory() as name, default_memory_limit(), Counting() as pool:
        out = Path(name) / "study"
        if huge:
            tracemalloc.start()
        try:
            table = railss.parameter_study("seed", samples, pool, out=out, **keywords)
        except REFUSALS as error:
            event("refused (huge)" if huge else f"refused: {type(error).__name__}")
            if huge:
                peak = tracemalloc.get_traced_memory()[1]
                assert peak < REFUSAL_MEMORY, peak  # refused by the guard, not by allocating
            assert one_line(error) and "np.float64" not in str(error), error
            assert pool.variants == 0, error  # refused before the first variant
            assert not out.exists(), error  # and before anything was written
            return
        finally:
            if huge:
                tracemalloc.stop()
        event("computed")
        assert not huge
        assert len(table) == len(samples) == pool.variants
        frame = table.table
        assert set(frame["status"]) <= {"critical", "stable", "unstable", "invalid"}
        critical = frame["status"] == "critical"
        assert np.all(np.isfinite(frame.loc[critical, ["critical_speed", "frequency",
                                                       "wavelength"]].to_numpy(float)))
        assert frame.loc[frame["status"] == "invalid", "error"].notna().all()
        # what is written is what is returned, and says whose it is
        assert (out / "study.json").is_file() and _files.LOCK not in os.listdir(out)
        counting = Counting()
        with counting:
            again = railss.parameter_study("seed", samples, counting, out=out, resume=True,
                                           **{k: v for k, v in keywords.items()
                                              if k != "resume"})
        assert counting.variants == 0
        pd.testing.assert_frame_equal(again.table, table.table, check_exact=True)


# -- nonlinear studies: settings, and what a study makes of any outcome ---------------------

class _Accepted(Exception):
    """Raised by the executor below: the study's settings passed every check."""


class Accepting(ThreadPoolExecutor):
    """An executor that takes no task: the first submit says the checks passed, with the
    chunk's nonlinear settings, so that no variant is computed."""

    def __init__(self):
        super().__init__(1)
        self.nonlinear = "not reached"

    def submit(self, function, *args, **kwargs):
        self.nonlinear = args[-1]  # _run_chunk(vehicle, columns, ..., track, nonlinear)
        raise _Accepted


wheel_rail_junk = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.booleans(),
                            st.sampled_from(["0.3", "linear", "pair", "uniform", "table.csv",
                                             "", None, 1j, -1, 0]))
wheel_rail_good = {"friction": st.sampled_from([0.2, 0.3, 1.0]),
                   "flange_clearance": st.sampled_from([0.0091, 0.005, math.inf]),
                   "flange_stiffness": st.sampled_from([1.46e7, 0.0, 2e7]),
                   "creep_law": st.sampled_from(["linear", "polach", "Johnson Vermeulen"]),
                   "geometry": st.sampled_from(["uniform", "UNIFORM"])}


@st.composite
def nonlinear_settings(draw):
    """``(samples, keywords)``: nonlinear and wheel_rail good, misspelt, mistyped or missing;
    a design column or two that is a [wheel_rail] setting."""
    good = st.sampled_from([True, "continuation", "ramp-down", np.bool_(True)])
    bad = st.sampled_from([False, None, "ramp", 1, 0, "true", [True]])
    nonlinear = draw(bad if draw(st.integers(0, 3)) == 3 else good)  # 0 is hypothesis's favourite
    # the settings the forces need, then a few changed to other good values, junk or none
    wheel_rail = dict(friction=0.3, flange_clearance=0.0091, flange_stiffness=1.46e7)
    for key in draw(st.lists(st.sampled_from(sorted(wheel_rail_good) + ["frction", "mu"]),
                             max_size=3, unique=True)):
        action = draw(st.sampled_from(["good", "junk", "good", "drop"]))
        if action == "drop":
            wheel_rail.pop(key, None)
        else:
            wheel_rail[key] = draw(wheel_rail_good.get(key, st.just(0.3)) if action == "good"
                                   else wheel_rail_junk)
    if draw(st.integers(0, 9)) == 9:
        wheel_rail = draw(st.sampled_from([[0.3], "friction=0.3", 0.3, {}]))
    columns = draw(st.lists(st.sampled_from(["gamma", "gamma", "gamma", "friction",
                                             "flange_clearance", "gamma=friction", "c_sy"]),
                            min_size=1, max_size=2, unique=True))
    if isinstance(wheel_rail, dict) and not draw(st.booleans()):  # a column is not given twice
        wheel_rail = {k: v for k, v in wheel_rail.items() if k not in columns}
    samples = pd.DataFrame({c: [0.3 if "friction" in c else 0.009 if "clearance" in c
                                else 0.1 if c == "gamma" else 2e4] for c in columns})
    keywords = {"nonlinear": nonlinear}
    if draw(st.integers(0, 5)) < 5:
        keywords["wheel_rail"] = wheel_rail
    return samples, keywords


@settings(suppress_health_check=[HealthCheck.too_slow])
@given(case=nonlinear_settings())
def test_any_nonlinear_settings_are_accepted_whole_or_refused_before_computing(case):
    samples, keywords = case
    with tempfile.TemporaryDirectory() as name, Accepting() as pool:
        out = Path(name) / "study"
        try:
            railss.parameter_study("seed", samples, pool, out=out, **keywords)
        except _Accepted:
            event("accepted")
            nonlinear = pool.nonlinear
            if nonlinear is not None:  # a linear study: nonlinear False or None, no settings
                _check_nonlinear(nonlinear)
                needed = {"flange_clearance", "flange_stiffness"} | (
                    set() if nonlinear["wheel_rail"].get("creep_law") == "linear"
                    else {"friction"})
                assert needed <= set(nonlinear["wheel_rail"]) | set(samples.columns)
            else:
                assert keywords["nonlinear"] in (False, None, 0) and not keywords.get(
                    "wheel_rail")
        except REFUSALS as error:
            event(f"refused: {type(error).__name__}")
            assert one_line(error) and "np.float64" not in str(error), error
            assert pool.nonlinear == "not reached"
        assert not out.exists()  # accepted or not, nothing computed, nothing left


consistent = st.one_of(
    st.builds(NonlinearCriticalSpeed, vehicle=st.just("seed"), method=st.just("continuation"),
              status=st.just("critical"), speed=st.floats(1.0, 200.0),
              amplitude=st.floats(0.0, 0.02), frequency=st.floats(0.1, 10.0),
              linear_speed=st.floats(1.0, 200.0), hopf=st.just("subcritical")),
    st.builds(NonlinearCriticalSpeed, vehicle=st.just("seed"), method=st.just("continuation"),
              status=st.sampled_from(NONLINEAR_STATUSES[1:5]), speed=st.none(),
              amplitude=st.none(), frequency=st.none(), linear_speed=st.none(),
              hopf=st.sampled_from([None, "supercritical"])))
outcomes = st.one_of(
    consistent,
    st.builds(NonlinearCriticalSpeed, vehicle=st.just("seed"),
              method=st.sampled_from(["continuation", "ramp-down"]),
              status=st.sampled_from([*NONLINEAR_STATUSES, "found", "", "critical"]),
              speed=st.one_of(st.none(), st.floats(allow_nan=True, allow_infinity=True),
                              st.floats(1.0, 200.0)),
              amplitude=st.one_of(st.none(), st.floats(0.0, 0.02)),
              frequency=st.one_of(st.none(), st.floats(0.1, 10.0)),
              linear_speed=st.one_of(st.none(), st.floats(1.0, 200.0)),
              hopf=st.sampled_from([None, "subcritical", "supercritical"])),
    st.sampled_from([ValueError("no convergence"), RuntimeError("integration failed"),
                     FloatingPointError("overflow"), ZeroDivisionError("x"),
                     IndexError("i"), KeyError("k"), TypeError("t")]))


@settings(suppress_health_check=[HealthCheck.too_slow])
@given(outcome=outcomes, gamma=st.sampled_from([0.1, 0.01, 0.2, -1.0]))
def test_any_outcome_of_the_nonlinear_step_is_a_consistent_row(outcome, gamma):
    """Whatever the continuation returns or raises, the study goes on and its row never
    holds a number beside a status that has none, nor a NaN beside ``critical``."""
    def step(vehicle, linear, options, nonlinear, wheel_rail):
        if isinstance(outcome, BaseException):
            raise outcome
        return outcome

    with pytest.MonkeyPatch.context() as patch, Counting() as pool:
        patch.setattr(railss.variants, "variant_nonlinear_critical_speed", step)
        row = railss.parameter_study(
            "seed", {"gamma": [gamma]}, pool, nonlinear=True, n_grid=6,
            wheel_rail=dict(friction=0.3, flange_clearance=0.0091, flange_stiffness=1.46e7)
        ).table.iloc[0]
    status = row["nonlinear_status"]
    event(status)
    assert status in NONLINEAR_STATUSES
    numbers = row[["nonlinear_critical_speed", "nonlinear_amplitude", "nonlinear_frequency",
                   "nonlinear_gap"]].to_numpy(float)
    if status == "critical":
        assert np.isfinite(numbers[0]) and numbers[0] > 0
        assert numbers[0] == outcome.speed
    else:
        assert np.isnan(numbers).all()
    if status == "failed":
        assert row["error"].startswith("nonlinear critical speed: ") and one_line(row["error"])
    assert (status == "invalid") == (row["status"] == "invalid")
    assert (status == "no linear critical speed") == (row["status"] in ("stable", "unstable"))


# -- study directories --------------------------------------------------------------------------

DESIGN = pd.DataFrame({"gamma": [0.1, 0.2, 0.3]})
OTHER = pd.DataFrame({"gamma": [0.15, 0.25, 0.35]})
SETTINGS = dict(n_grid=4, v_max=100.0, chunk_size=1)


@pytest.fixture(scope="module")
def studies(tmp_path_factory):
    """A finished study of DESIGN and one of OTHER, and DESIGN's table."""
    root = tmp_path_factory.mktemp("studies")
    with ThreadPoolExecutor(1) as pool:
        ours = railss.parameter_study("seed", DESIGN, pool, out=root / "ours", **SETTINGS)
        railss.parameter_study("seed", OTHER, pool, out=root / "theirs", **SETTINGS)
    return root, ours.table


def _forge(out, root):
    shutil.copy(root / "theirs" / "chunks" / "chunk-000001.parquet",
                out / "chunks" / "chunk-000001.parquet")


def _mixed(out, root):
    for name in ("study.json", "samples.parquet"):
        shutil.copy(root / "theirs" / name, out / name)


#: How a directory may be found: name -> what to do to a copy of the finished study (None:
#: start from nothing).
STATES = {
    "new": None, "empty": "mkdir", "foreign": "foreign", "a file": "file",
    "finished": lambda out, root: None,
    "chunk deleted": lambda out, root: (out / "chunks" / "chunk-000002.parquet").unlink(),
    "chunk garbled": lambda out, root: (out / "chunks" / "chunk-000000.parquet").write_text("x"),
    "chunk forged": _forge, "manifest of another": _mixed,
    "manifest []": lambda out, root: (out / "study.json").write_text("[]"),
    "manifest cut": lambda out, root: (out / "study.json").write_text('{"format": 2, '),
    "manifest {}": lambda out, root: (out / "study.json").write_text("{}"),
    "manifest binary": lambda out, root: (out / "study.json").write_bytes(b"\x00\xff"),
    "no samples": lambda out, root: (out / "samples.parquet").unlink(),
    "samples garbled": lambda out, root: (out / "samples.parquet").write_text("x"),
    "user file inside": lambda out, root: (out / "notes.txt").write_text("mine"),
}


@settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(state=st.sampled_from(sorted(STATES)), resume=st.booleans(),
       other=st.integers(0, 3), locked=st.integers(0, 5))
def test_any_study_directory_resumes_its_own_study_or_is_refused(studies, state, resume,
                                                                  other, locked):
    """Whatever a directory holds, parameter_study returns the numbers of its own design or
    refuses in one line; a refusal changes nothing there; a held directory is refused."""
    root, reference = studies
    other = other == 0  # now and then the other design
    design = OTHER if other else DESIGN
    with tempfile.TemporaryDirectory() as name:
        out = Path(name) / "study"
        action = STATES[state]
        if action == "mkdir":
            out.mkdir()
        elif action == "foreign":
            out.mkdir()
            (out / "thesis.tex").write_text("precious")
        elif action == "file":
            out.write_text("not a directory")
        elif action is not None:
            shutil.copytree(root / "ours", out)
            action(out, root)
        holder = None
        if locked == 0 and out.is_dir():  # another process writes it now
            holder = open(out / _files.LOCK, "w")
            fcntl.flock(holder, fcntl.LOCK_EX | fcntl.LOCK_NB)
            holder.write("4242\n")
            holder.flush()
        before = digest(Path(name))
        counting = Counting()
        try:
            with counting:
                table = railss.parameter_study("seed", design, counting, out=out,
                                               resume=resume, **SETTINGS)
        except REFUSALS as error:
            event(f"refused: {state}")
            assert one_line(error) and str(out) in str(error), (state, error)
            assert counting.variants == 0, (state, error)
            assert digest(Path(name)) == before, state  # nothing of it changed
            if holder is not None:
                assert "another railss study is writing" in str(error) and "4242" in str(error)
            return
        finally:
            if holder is not None:
                holder.close()
        event(f"ran: {state}")
        assert holder is None, state  # a held directory is never written
        if not other:  # never the numbers of another design
            pd.testing.assert_frame_equal(table.table, reference, check_exact=True)
        after = digest(Path(name))
        for path, value in before.items():  # what was there stays, bar chunks redone
            if "chunks/" not in path or state != "chunk garbled":
                assert after.get(path) == value, (state, path)
        assert not [p for p in out.rglob("*") if p.name.startswith(".")], state
