"""Property-based fuzzing (hypothesis) of what railss promises about bad input (README,
"Reliability"): random vehicle files, random track CSVs and random command lines of every
command. Whatever comes in, railss answers or refuses with a message: never a traceback,
exit codes 0, 1 or 2 only, no NaN in an output, and no file it did not create deleted or
changed.

The example counts come from the hypothesis profile (tests/conftest.py): ``ci`` by default
(bounded, fast), ``RAILSS_FUZZ=long python -m pytest tests/fuzz_test.py`` for a long run.
"""

import contextlib
import hashlib
import io
import math
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from hypothesis import HealthCheck, assume, given, settings, strategies as st

import railss
from railss.cli import main
from railss.vehicle import PARAMETER_GROUPS

SEED = railss.load_vehicle("seed")
PRESET = (Path(railss.__file__).parent / "presets" / "seed.toml").read_text(encoding="utf-8")

# -- strategies ---------------------------------------------------------------------------------

#: Values of every kind a hand-edited file or a script may hold.
bad_numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -1.0, 1e-300, 1e300, 1e20, -0.0, 5e-324]),
    st.integers(min_value=-10 ** 400, max_value=10 ** 400),
    st.booleans(), st.text(max_size=8), st.none(),
    st.lists(st.floats(allow_nan=False), max_size=2))
toml_values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(
        lambda x: "nan" if math.isnan(x) else ("inf" if x > 0 else "-inf") if math.isinf(x)
        else repr(x)),
    st.integers(min_value=-10 ** 30, max_value=10 ** 30).map(str),
    st.sampled_from(['"heavy"', "true", "[]", "{}", "1e999", "0", "-5", "1_0", '""', "0x10",
                     "2026-01-01", "'1'"]))
keys = st.sampled_from([k for group in PARAMETER_GROUPS.values() for k in group])


@st.composite
def vehicle_files(draw):
    """The seed preset with some lines changed, dropped, duplicated or mangled, encoded
    one of several ways."""
    lines = PRESET.splitlines()
    for _ in range(draw(st.integers(0, 4))):
        k = draw(st.integers(0, len(lines) - 1))
        action = draw(st.sampled_from(["value", "drop", "rename", "duplicate", "garbage"]))
        line = lines[k]
        if action == "value" and "=" in line and not line.startswith("["):
            lines[k] = f"{line.split('=')[0].strip()} = {draw(toml_values)}"
        elif action == "drop":
            lines.pop(k)
        elif action == "rename" and "=" in line:
            lines[k] = draw(st.text("abcdefghijklmnopqrstuvwxyz_", min_size=1, max_size=6)) + (
                " =" + line.split("=", 1)[1])
        elif action == "duplicate":
            lines.insert(k, line)
        elif action == "garbage":
            lines[k] = draw(st.text(max_size=12))
    text = "\n".join(lines) + "\n"
    encoding = draw(st.sampled_from(["utf-8", "utf-8-sig", "utf-16", "latin-1", "raw"]))
    if encoding == "raw":
        return draw(st.binary(max_size=200))
    return text.encode(encoding, errors="replace")


@st.composite
def track_files(draw):
    """CSV text of a measured profile, good or bad, or random bytes."""
    kind = draw(st.sampled_from(["good", "mangled", "bytes"]))
    if kind == "bytes":
        return draw(st.binary(max_size=300))
    n = draw(st.integers(0, 30))
    step = draw(st.sampled_from([0.5, 1.0, 2.0]))
    rows = [f"{i * step},{1e-3 * math.sin(i)}" for i in range(n)]
    if kind == "mangled" and rows:
        for _ in range(draw(st.integers(1, 3))):
            k = draw(st.integers(0, len(rows) - 1))
            rows[k] = draw(st.sampled_from(["nan,0", "1,inf", "a,b", "1,2,3", "", "#x", "5",
                                            rows[max(k - 1, 0)], "-1e400,0", "0,1e400"]))
    header = draw(st.sampled_from(["", "distance,alignment\n", "\ufeffdistance,alignment\n"]))
    return (header + "\n".join(rows) + "\n").encode("utf-8")


#: Option values for the command lines: good ones, edge ones, bad ones.
speed = st.sampled_from(["50", "30", "0", "-5", "nan", "inf", "1e300", "1e-300", "abc", "120",
                         "0.005", "1000"])
count = st.sampled_from(["2", "5", "0", "-1", "1e9", "x", "3"])
number = st.sampled_from(["0.001", "1", "0", "-1", "nan", "inf", "1e300", "20", "1e-6", "x"])
outputs = st.sampled_from(["y_w1", "y_c_ddot", "psi_w1", "nope", "y_w9"])
vehicle = st.sampled_from(["seed", "seed-printed", "sed", "nope.toml", "bad.toml", "user.toml"])
out_names = st.sampled_from(["out.csv", "out.png", "user.txt", "out/", "", "sub/x.csv",
                             "out.svg", "x.csv.png", "user_dir"])


def option(flag, values):
    return st.one_of(st.just([]), values.map(lambda v: [flag, v]))


@st.composite
def command_lines(draw):
    """An argument vector for one command, each option present or not, good or bad."""
    command = draw(st.sampled_from(["critical-speed", "locus", "sweep", "modes", "bode",
                                    "simulate", "ride", "report"]))
    argv = [command] + draw(option("--vehicle", vehicle))
    if command in ("critical-speed", "locus", "sweep"):
        argv += draw(option("--v-min", speed)) + draw(option("--v-max", speed))
    if command == "critical-speed":
        argv += draw(option("--tol", number)) + draw(st.sampled_from([[], ["--json"]]))
    elif command == "locus":
        argv += ["--n-speeds", draw(count)] + draw(option("--out", out_names))
        argv += draw(option("--csv", out_names))
    elif command == "sweep":
        values = draw(st.sampled_from(["0.05:0.2:2", "0.1", "0.1,0.2", "a:b:2", "0.1:0.2:0",
                                       "nan", "0.02:0.4:1000000000", "-1,0.1", "1e300"]))
        argv += ["--values", values, "-q"] + draw(option("--parameter", st.sampled_from(
            ["gamma", "k_px=k_py", "nope", "m_c", "layout"])))
        argv += draw(option("--out", out_names)) + draw(option("--plot", out_names))
    elif command == "modes":
        argv += draw(option("--speed", speed)) + draw(st.sampled_from([[], ["--all"],
                                                                         ["--json"]]))
    elif command == "bode":
        argv += ["--speed", draw(speed)] + draw(option("--out", out_names))
        argv += draw(option("--output", outputs))
    elif command == "simulate":
        argv += ["--speed", draw(speed), "--duration", draw(st.sampled_from(
            ["0.5", "1", "0", "-1", "nan", "1e6", "x", "2"]))]
        argv += draw(option("--track", st.sampled_from(["periodic", "fra5", "fra55",
                                                        "track.csv", "none.csv"])))
        argv += draw(option("--dt", number)) + draw(option("--wavelength", number))
        argv += draw(option("--eta0", number)) + draw(option("--length", number))
        argv += draw(option("--x-start", number)) + draw(option("--output", outputs))
        argv += draw(option("--out", out_names)) + draw(option("--plot", out_names))
    elif command == "ride":
        argv += draw(option("--speed", speed)) + draw(option("--track", st.sampled_from(
            ["fra5", "fra1", "erri-low", "fra55", "track.csv"])))
        argv += draw(option("--x", number)) + draw(option("--z", number))
    elif command == "report":
        # a whole report is slow: only the refusals are fuzzed (a target in the way or a
        # bad option, each with good ones around it)
        argv += ["--out", draw(st.sampled_from(["user.txt", "user_dir", "sub/r"])), "-q"]
        argv += draw(option("--track", st.sampled_from(["fra55", "nope"])))
        bad = draw(st.sampled_from([["--v-max", "1e300"], ["--gamma-min", "0.4"],
                                    ["--bode-speeds", "-1"], ["--time-speeds", "nan"],
                                    ["--v-min", "0"]]))
        argv += bad
        assume(argv[argv.index("--out") + 1] != "sub/r" or bad or "--track" in argv)
    return [a for a in argv]


# -- the properties --------------------------------------------------------------------------------

#: How a non-finite number looks in a CSV or a printed table.
NOT_FINITE = re.compile(r"\b(nan|inf|infinity)\b")


def digest(folder):
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in folder.rglob("*") if p.is_file()}


@contextlib.contextmanager
def user_workspace():
    """A temporary working directory with the user's own files in it."""
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        (folder / "user.txt").write_text("the user's notes")
        (folder / "user_dir").mkdir()
        (folder / "user_dir" / "thesis.tex").write_text("precious")
        (folder / "user.toml").write_bytes(PRESET.encode())
        (folder / "bad.toml").write_bytes(b"m_c = [\n")
        (folder / "track.csv").write_text("distance,alignment\n" + "".join(
            f"{i},{1e-3 * math.sin(i / 3)}\n" for i in range(400)))
        before = os.getcwd()
        os.chdir(folder)
        try:
            yield folder
        finally:
            os.chdir(before)


def run_main(argv):
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            code = main(argv)
        except SystemExit as exit_:  # argparse: usage errors, --help
            code = exit_.code
    return code, out.getvalue(), err.getvalue()


def no_nan_in_outputs(folder, protected):
    for path in folder.rglob("*.csv"):
        if str(path.relative_to(folder)) in protected:
            continue
        text = path.read_text(encoding="utf-8").lower()
        assert not NOT_FINITE.search(text), path
        table = pd.read_csv(path)
        # an empty cell of a number column is a missing number; of a text column (a limit
        # cycle's kind "") an empty text
        empty = table.select_dtypes(exclude=["object", "string"]).isna().any(axis=1)
        if "status" in table:  # a row with no number says why: an explicit status
            empty &= table["status"] == "critical"
        assert not empty.any(), path


def answered_or_refused(argv):
    """The command line's promises (module notes), in a workspace with the user's files; the
    other fuzz files (tests/fuzz_*_test.py) check their commands with it too."""
    with user_workspace() as folder:
        protected = digest(folder)
        code, out, err = run_main(argv)
        assert code in (0, 1, 2), (argv, code, err)
        assert "Traceback" not in err and "internal error" not in err, (argv, err)
        if code == 1:
            lines = [l for l in err.splitlines() if ": warning: " not in l]
            assert len(lines) == 1 and ": error: " in lines[0], (argv, err)
        after = digest(folder)
        named = set(argv)  # a file named as an output may be replaced: naming it is asking
        for name, value in protected.items():  # nothing else of the user's changed or deleted
            if code != 0 or name not in named:
                assert after.get(name) == value, (argv, name)
        no_nan_in_outputs(folder, protected)
        assert not NOT_FINITE.search(out.lower()) or "--json" in argv, (argv, out)
        if code != 0:  # a failure writes nothing: no output, no temporary left
            assert set(after) == set(protected), (argv, set(after) - set(protected))
            assert [p.name for p in folder.iterdir() if p.name.startswith(".")] == []


@settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(argv=command_lines())
def test_any_command_line_is_answered_or_refused_in_one_line(argv):
    answered_or_refused(argv)


@settings(suppress_health_check=[HealthCheck.too_slow])
@given(data=vehicle_files())
def test_any_vehicle_file_loads_or_is_refused_with_its_name(data):
    with tempfile.TemporaryDirectory() as name:
        path = Path(name) / "coach.toml"
        path.write_bytes(data)
        try:
            vehicle = railss.load_vehicle(path)
        except railss.VehicleError as error:
            assert str(path) in str(error)
            return
        try:  # loaded: every value is a finite float, and an analysis answers or refuses
            result = railss.critical_speed(vehicle, v_min=10.0, v_max=150.0, n_grid=8)
        except ValueError as error:
            assert "np.float64" not in str(error)
            return
        assert result.status in ("critical", "stable", "unstable")
        assert result.speed is None or math.isfinite(result.speed)


@settings(suppress_health_check=[HealthCheck.too_slow])
@given(changes=st.dictionaries(keys, bad_numbers, min_size=1, max_size=3))
def test_any_parameter_value_is_a_vehicle_or_a_vehicle_error(changes):
    try:
        vehicle = SEED.replace(**changes)
    except railss.VehicleError as error:
        assert "np.float64" not in str(error)
        return
    values = vehicle.parameters()
    assert values["k_yd"] > 0  # the one that may be inf: rigid yaw damper mountings
    assert all(isinstance(v, float) and (math.isfinite(v) or k == "k_yd")
               for k, v in values.items())


@settings(suppress_health_check=[HealthCheck.too_slow])
@given(data=track_files(), v=st.sampled_from([20.0, 50.0]))
def test_any_track_file_is_a_profile_or_a_named_refusal(data, v):
    with tempfile.TemporaryDirectory() as name:
        path = Path(name) / "measured.csv"
        path.write_bytes(data)
        try:
            profile = railss.read_profile(path)
        except ValueError as error:
            assert str(path) in str(error)
            return
        try:
            result = railss.simulate(SEED, v, profile, 0.2)
        except ValueError as error:
            assert "covers" in str(error)  # too short for the run: said so
            return
        assert np.all(np.isfinite(result.outputs))


@settings(suppress_health_check=[HealthCheck.too_slow])
@given(v=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10, 10 ** 400),
                   st.text(max_size=3), st.booleans(), st.none(),
                   st.lists(st.floats(0.5, 200), min_size=0, max_size=3)))
def test_any_speed_is_poles_or_a_value_error(v):
    try:
        values = railss.poles(SEED, v)
    except ValueError as error:
        assert "np.float64" not in str(error)
        return
    assert np.all(np.isfinite(values))


# -- a few real processes: the property is about the process itself -----------------------

@pytest.mark.parametrize("argv, code", [
    (["critical-speed", "--v-max", "1e300"], 1),
    (["report", "--out", "user.txt"], 1),
    (["simulate", "--speed", "150", "--duration", "400", "--dt", "0.002", "--out", "s.csv"], 1),
    (["critical-speed", "--bogus"], 2),
])
@pytest.mark.slow
def test_a_real_process_shows_no_traceback(argv, code):
    with user_workspace() as folder:
        done = subprocess.run([sys.executable, "-m", "railss.cli", *argv], capture_output=True,
                              text=True, cwd=folder, env={**os.environ, "PYTHONPATH": str(
                                  Path(railss.__file__).parents[1])}, timeout=120)
        assert done.returncode == code, done.stderr
        assert "Traceback" not in done.stderr
        assert (folder / "user.txt").read_text() == "the user's notes"
        assert not (folder / "s.csv").exists()


#: Values a vehicle file's wheel/rail pair may be given by hand: good, edge and bad.
pair_values = st.one_of(bad_numbers, st.sampled_from(
    ["1:40", "1:20", "1:0", "1:inf", "0", "1:-40", "S1002", "60E1", "54E1", "nope", "1.435",
     1 / 40, 0.0, 1.435, 1.36, 0.003, 210e9, 0.3, 2.0]))
pair_keys = st.sampled_from(["wheel", "rail", "inclination", "gauge", "flange_back",
                             "amplitude", "E", "nu"])


#: Each example derives a contact from profiles (about 0.3 s): a third of the profile's count.
@settings(suppress_health_check=[HealthCheck.too_slow],
          max_examples=max(1, settings().max_examples // 3))
@given(changes=st.dictionaries(pair_keys, pair_values, min_size=1, max_size=2))
def test_any_contact_pair_of_a_vehicle_file_is_a_vehicle_or_a_vehicle_error(changes):
    """railss.vehicle_from_dict, the [contact] derivation (railss.vehicle_file): a pair's
    settings out of range, of the wrong type or naming no profile are refused naming the
    source; what loads has the finite contact keys of a vehicle."""
    data = railss.load_vehicle("manchester").to_dict()
    data["contact"].update(changes)
    try:
        vehicle = railss.vehicle_from_dict(data, source="fuzzed.toml")
    except railss.VehicleError as error:
        assert str(error).startswith("fuzzed.toml") and "np.float64" not in str(error)
        return
    assert all(math.isfinite(getattr(vehicle, k)) for k in railss.vehicle.CONTACT_DERIVED)


@settings(suppress_health_check=[HealthCheck.too_slow],
          max_examples=max(1, settings().max_examples // 4))
@given(gamma=st.floats(0.0, 0.6), v_max=st.floats(20.0, 300.0))
def test_any_result_stands_alone_as_a_table_and_plots(gamma, v_max):
    """The result convention (docs/architecture.md) for any vehicle and range: to_pandas()
    carries no DataFrame.attrs, and plot() returns a Figure."""
    import matplotlib.pyplot as plt

    vehicle = SEED.replace(gamma=gamma)
    result = railss.critical_speed(vehicle, v_min=1.0, v_max=v_max)
    for item in (result, result.crossings, railss.modes(vehicle, v_max / 2)):
        assert item.to_pandas().attrs == {}
        figure = item.plot()
        assert isinstance(figure, plt.Figure)
        plt.close(figure)
