"""Property-based fuzzing (hypothesis) of the contact surfaces (issue 17): profile CSV files,
a vehicle file's [contact] pair, the arguments of contact_geometry, equivalent_conicity,
hertz_ellipse and kalker_coefficients, and ``railss conicity`` command lines.

Whatever comes in, railss answers or refuses: a refusal is one line (a ValueError, a
VehicleError naming the file, or the command's ``railss conicity: error:``), never a
traceback or an internal error; what is answered holds no NaN the documentation does not
announce (the conicity's NaN beyond the flange comes with a warning); a size refused is refused
before it is allocated. The example counts come from the hypothesis profile
(tests/conftest.py): ``ci`` by default, ``RAILSS_FUZZ=long`` for a long run.
"""

import contextlib
import io
import json
import math
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
import pytest
import tomli_w
from hypothesis import HealthCheck, event, given, settings, strategies as st

import railss
from railss.cli import main

WHEEL = railss.wheel_profile("S1002")
RAIL = railss.rail_profile("60E1")
#: A small contact table every equivalent_conicity example shares: S1002 on 60E1, +-10 mm.
GEOMETRY = railss.contact_geometry(WHEEL, RAIL, y=np.round(np.linspace(-0.01, 0.01, 201), 12))
MANCHESTER = railss.load_vehicle("manchester").to_dict()

#: Fuzzing that derives contacts (tens of milliseconds each, 0.5 s for a command line) runs a
#: third of the profile's examples.
few = settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
               max_examples=max(1, settings().max_examples // 3))

# -- strategies ---------------------------------------------------------------------------------

#: Numbers and non-numbers a hand-edited file may hold (TOML has no None)...
in_a_file = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -1.0, 1e-300, 1e300, -0.0, 5e-324, 1435.0, 1.435, 0.46, 460.0]),
    st.integers(min_value=-10 ** 30, max_value=10 ** 30), st.booleans(),
    st.sampled_from(["1.435", "1:40", "", "abc", "1:inf", "1:nan", "0"]),
    st.lists(st.floats(allow_nan=False, allow_infinity=False), max_size=2))
#: ... and a script.
anything = st.one_of(in_a_file, st.none())


def _one_line(error):
    text = str(error)
    assert "\n" not in text and "np.float64" not in text and text.strip(), repr(text)
    assert "Traceback" not in text and "internal error" not in text, text


@st.composite
def profile_texts(draw, kind):
    """A wheel or rail profile as a CSV text: the built-in one resampled, in mm or another
    unit, with noise, a NaN or a huge value, rows swapped or duplicated, few points, a
    header, comments or garbage."""
    profile = WHEEL if kind == "wheel" else RAIL
    step = draw(st.sampled_from([4, 10, 40]))
    y, z = profile.y[::step] * 1e3, profile.z[::step] * 1e3
    scale = draw(st.sampled_from([1.0, 1.0, 1.0, 1e-3, 1e3]))  # mm, or m, or micrometres
    y, z = y * scale, z * scale
    noise = draw(st.sampled_from([0.0, 0.0, 0.01, 0.05, 0.3]))
    z = z + np.random.default_rng(draw(st.integers(0, 3))).normal(0.0, noise, z.size)
    rows = [f"{a:.6g},{b:.6g}" for a, b in zip(y, z)]
    for _ in range(draw(st.integers(0, 2))):
        k = draw(st.integers(0, len(rows) - 1))
        action = draw(st.sampled_from(["nan", "huge", "swap", "duplicate", "garbage", "drop"]))
        first = rows[k].split(",")[0]
        if action == "nan":
            rows[k] = f"{first},nan"
        elif action == "huge":
            rows[k] = f"{first},{draw(st.sampled_from(['1e300', '-1e20', 'inf', '1e999']))}"
        elif action == "swap" and k + 1 < len(rows):
            rows[k], rows[k + 1] = rows[k + 1], rows[k]
        elif action == "duplicate":
            rows.insert(k, rows[k])
        elif action == "garbage":
            rows[k] = draw(st.sampled_from(["1,2,3", "x,y", "1;2", ",", "\x00\x01"]))
        else:
            del rows[k]
    rows = rows[:draw(st.sampled_from([len(rows), len(rows), 3, 6]))]
    header = draw(st.sampled_from(["", "y_mm,z_mm\n", "# measured\n"]))
    return header + "\n".join(rows) + "\n"


def _check_geometry(geometry):
    """No NaN where a contact was found: the table's numbers are finite."""
    numbers = geometry.table.drop(columns=["second_gap"]).to_numpy(dtype=float)
    assert np.all(np.isfinite(numbers)), "NaN or inf in a contact geometry"


# -- profile files ------------------------------------------------------------------------------

@few
@given(text=profile_texts("wheel"), rail_text=st.none() | profile_texts("rail"))
def test_any_profile_file_gives_a_geometry_or_one_line(tmp_path, text, rail_text):
    wheel = tmp_path / "wheel.csv"
    wheel.write_text(text, encoding="utf-8", errors="surrogateescape")
    rail = RAIL
    if rail_text is not None:
        rail = tmp_path / "rail.csv"
        rail.write_text(rail_text, encoding="utf-8", errors="surrogateescape")
    try:
        geometry = railss.contact_geometry(wheel, rail, y=np.linspace(-0.004, 0.004, 5))
    except ValueError as error:
        _one_line(error)
        event("refused")
        return
    event("computed")
    _check_geometry(geometry)


# -- a vehicle file's [contact] pair ----------------------------------------------------------

#: Per key of a pair: values a vehicle file may rightly hold (relative paths beside it).
GOOD = {"wheel": ["profiles/wheel.csv", "S1002", "cone 1:40", "./profiles/wheel.csv"],
        "rail": ["rail.csv", "60E1", "54E1"],
        "inclination": ["1:40", "1:20", 0.025, 0, "0", "1:inf"],
        "gauge": [1.435, 1.44], "flange_back": [1.36, 1.358], "amplitude": [0.003, 0.002],
        "E": [210e9, 200e9], "nu": [0.3, 0.28], "Q": [54546.0, 80000.0], "r0": [0.46, 0.5]}
#: And values it may wrongly hold, besides numbers of every kind.
BAD = st.one_of(in_a_file, st.sampled_from(
    ["missing.csv", "../vehicles/profiles/wheel.csv", "cone 1:0", "knife-edge", "60E", "S1OO2",
     "/nonexistent/w.csv", "a" * 300, "profiles", "rail.csv\x00", 1435.0, 460.0, 3.0]))


@st.composite
def pair_changes(draw):
    """One to three keys of a pair, each a good value (mostly) or a bad one."""
    keys = draw(st.lists(st.sampled_from(sorted(GOOD)), min_size=1, max_size=3, unique=True))
    return {key: draw(st.sampled_from(GOOD[key])) if draw(st.booleans()) or
            draw(st.booleans()) else draw(BAD) for key in keys}


@few
@given(changes=pair_changes())
def test_any_contact_pair_of_a_vehicle_file_loads_or_is_one_line(tmp_path_factory, changes):
    """Relative paths are the vehicle file's (the working directory is elsewhere); what
    loads has finite contact keys; what does not is one line starting with the file."""
    root = tmp_path_factory.mktemp("pair")
    folder = root / "vehicles"
    (folder / "profiles").mkdir(parents=True)
    (folder / "profiles" / "wheel.csv").write_text("\n".join(
        f"{y * 1e3:.5f},{z * 1e3:.6f}" for y, z in zip(WHEEL.y[::4], WHEEL.z[::4])))
    (folder / "rail.csv").write_text("\n".join(
        f"{y * 1e3:.5f},{z * 1e3:.6f}" for y, z in zip(RAIL.y[::2], RAIL.z[::2])))
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in MANCHESTER.items()}
    for key, value in changes.items():
        (data["wheelset"] if key == "r0" else data["contact"])[key] = value
    path = folder / "vehicle.toml"
    try:
        path.write_bytes(tomli_w.dumps(data).encode())
    except (TypeError, ValueError):  # no TOML for it (None, a NaN in a list ...)
        return
    with contextlib.chdir(root):
        try:
            vehicle = railss.load_vehicle(path)
        except railss.VehicleError as error:
            _one_line(error)
            assert str(error).startswith(str(path)), str(error)
            event("refused")
            return
    event("loaded")
    assert all(math.isfinite(getattr(vehicle, k)) for k in railss.vehicle.CONTACT_DERIVED)
    for key in ("wheel", "rail"):  # a path the pair keeps holds from anywhere
        name = vehicle.contact_pair[key]
        assert railss.contact.profiles.is_builtin(name, key) or Path(name).is_absolute() \
            or Path(name).is_file()


# -- the functions' arguments ---------------------------------------------------------------

@settings(suppress_health_check=[HealthCheck.too_slow])
@given(Q=anything, A=anything, B=anything, E=st.none() | anything, nu=st.none() | anything)
def test_any_hertz_ellipse_is_finite_or_one_line(Q, A, B, E, nu):
    try:
        a, b = railss.hertz_ellipse(Q, A, B, E=E, nu=nu)
    except ValueError as error:
        _one_line(error)
        return
    assert np.all(np.isfinite(a)) and np.all(np.isfinite(b)) and np.all(np.asarray(a) > 0)


@given(ratio=anything, nu=st.none() | anything)
def test_any_kalker_coefficients_are_finite_or_one_line(ratio, nu):
    try:
        values = railss.kalker_coefficients(ratio, nu)
    except ValueError as error:
        _one_line(error)
        return
    assert all(math.isfinite(v) and v > 0 for v in values)


lengths = st.one_of(st.none(), anything, st.floats(0.3, 3.0))


@few
@given(gauge=lengths, flange_back=lengths, r0=lengths,
       inclination=st.none() | anything | st.sampled_from(["1:20", "1:40", 0.05, "1:0.5"]),
       y=st.one_of(st.none(), anything, st.lists(st.floats(-0.02, 0.02), min_size=1,
                                                 max_size=5)))
def test_any_contact_geometry_arguments_give_a_table_or_one_line(gauge, flange_back, r0,
                                                                 inclination, y):
    y = np.linspace(-0.005, 0.005, 5) if y is None else y
    try:
        geometry = railss.contact_geometry(WHEEL, RAIL, gauge=gauge, flange_back=flange_back,
                                           r0=r0, inclination=inclination, y=y)
    except ValueError as error:
        _one_line(error)
        return
    _check_geometry(geometry)


@pytest.mark.parametrize("n", [200_000, 2_000_000])
def test_a_large_contact_geometry_is_refused_before_it_is_allocated(monkeypatch, n):
    monkeypatch.setenv("RAILSS_MAX_MEMORY", "1e8")
    y = np.linspace(-0.01, 0.01, n)
    tracemalloc.start()
    try:
        with pytest.raises(ValueError, match="would need about"):
            railss.contact_geometry(WHEEL, RAIL, y=y)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 3 * y.nbytes + 10e6  # the positions' copies, nothing per position


amplitude_values = st.one_of(
    anything, st.lists(st.floats(1e-9, 0.02), min_size=1, max_size=4),
    st.sampled_from([[1e-6], [1e-3, 1e-7], [3e-3], [0.009, 0.012], np.linspace(1e-3, 8e-3, 5)]))


@settings(suppress_health_check=[HealthCheck.too_slow],
          max_examples=max(1, settings().max_examples // 2))
@given(amplitudes=amplitude_values,
       n_nodes=st.one_of(st.sampled_from([256, 2, 64, 4096, 4097, 10 ** 9, 10 ** 30, 2.7, 0,
                                          -3, True, "256", math.nan, 300.0]),
                         st.integers(-10, 600)),
       source=st.sampled_from(["geometry", "frame", "pair"]))
def test_any_equivalent_conicity_is_a_table_or_one_line(amplitudes, n_nodes, source):
    """NaN only where a warning says why; sizes refused before allocating."""
    geometry = {"geometry": GEOMETRY, "frame": GEOMETRY.to_pandas(),
                "pair": (GEOMETRY["y"], GEOMETRY["delta_r"])}[source]
    tracemalloc.start()
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                table = railss.equivalent_conicity(geometry, amplitudes, n_nodes=n_nodes)
            except ValueError as error:
                _one_line(error)
                table = None
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 100e6  # 4096 nodes x 5 amplitudes at most: a few MB
    if table is None:
        return
    values = table["conicity"].to_numpy()
    assert np.all(np.isfinite(values) | np.isnan(values))
    if np.isnan(values).any():
        assert any("NaN" in str(w.message) for w in caught), "a NaN without a warning"
    assert np.all(values[np.isfinite(values)] >= 0)


# -- railss conicity command lines --------------------------------------------------------------

options = st.one_of(
    st.tuples(st.just("--gauge"), st.sampled_from(["1435", "0", "-1435", "1e9", "nan", "inf",
                                                   "1000", "1.435", "1600", "abc"])),
    st.tuples(st.just("--flange-back"), st.sampled_from(["1360", "1.36", "1420", "0", "nan"])),
    st.tuples(st.just("--r0"), st.sampled_from(["460", "0.46", "1e300", "-460"])),
    st.tuples(st.just("--inclination"), st.sampled_from(["1:40", "1:20", "0", "1:inf",
                                                         "1:nan", "1:0", "abc", "0.6"])),
    st.tuples(st.just("--amplitudes"), st.sampled_from(
        ["2,3", "1:8:15", "0.001", "1e9", "1:1e9:1e-9", "1:8:0.5", "3,nan", "a,b", "0",
         "1:8:1000000000", "-3"])),
    st.tuples(st.just("--wheel"), st.sampled_from(["S1002", "cone 1:40", "missing.csv",
                                                   "cone 1:0", "S1OO2", "wheel.csv"])),
    st.tuples(st.just("--rail"), st.sampled_from(["60E1", "54E1", "knife-edge", "60E"])),
    st.tuples(st.just("--json")))


@few
@given(argv=st.lists(options, max_size=3), wheel=profile_texts("wheel"))
def test_any_conicity_command_line_answers_or_refuses_in_one_line(tmp_path, argv, wheel):
    (tmp_path / "wheel.csv").write_text(wheel, encoding="utf-8", errors="surrogateescape")
    argv = [part for option in argv for part in option]
    out, err = io.StringIO(), io.StringIO()
    with contextlib.chdir(tmp_path), contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        try:
            code = main(["conicity", *argv])
        except SystemExit as exit:  # argparse's usage errors
            code = exit.code
    err = err.getvalue()
    event(f"exit {code}")
    assert code in (0, 1, 2), (code, err)
    assert "Traceback" not in err and "internal error" not in err, err
    lines = [line for line in err.splitlines() if line]
    if code == 1:
        assert len(lines) >= 1 and lines[-1].startswith("railss conicity: error: "), err
    assert all(line.startswith(("railss conicity: ", "usage: ", " ")) for line in lines), err
    if code == 0 and "--json" in argv:
        json.loads(out.getvalue(), parse_constant=lambda name: pytest.fail(name))
