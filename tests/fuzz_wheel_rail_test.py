"""Property-based fuzzing (hypothesis) of the nonlinear forces' inputs (issue 18 items 1, 2):
random [wheel_rail] tables of vehicle files, random keyword settings and random contact table
CSVs. Whatever comes in, railss gives a vehicle, settings or a table, or refuses in one line
naming the source: never a traceback, never a table that breaks its own rules.

Example counts come from the hypothesis profile of tests/conftest.py (``ci``: bounded).
"""

import math
import tempfile
from pathlib import Path

import numpy as np
import tomli_w
from hypothesis import HealthCheck, given, settings, strategies as st

import railss
from railss.contact.table import MIN_TABLE_ROWS, ContactTable, read_contact_table
from railss.vehicle import WHEEL_RAIL_KEYS
from railss.nonlinear_settings import WheelRailSettings, wheel_rail_settings

SEED = railss.load_vehicle("seed").to_dict()
GOOD_TABLE = "y,delta_r,angle_left,angle_right\n" + "\n".join(
    f"{y},{0.3 * y},{1.2 if y >= 7 else 0.03},{1.2 if y <= -7 else 0.03}"
    for y in range(-10, 11)) + "\n"

#: Values of every kind a hand-edited [wheel_rail] table or a script may hold.
values = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 0.3, 1.0, 1.0000001, 0.0091, 9.1, 1.46e7, 14.6, 1e4, -1.0,
                     5e-324, 1e300]),
    st.integers(min_value=-10 ** 30, max_value=10 ** 30), st.booleans(),
    st.sampled_from(["johnson-vermeulen", "polach", "linear", "Polach", "polack", "uniform",
                     "pair", "unifrom", "table.csv", "missing.csv", "sub/", ".", "a.b",
                     "../table.csv", "", " ", "0.3", "bad\nname.csv", "nul\0.csv"]),
    st.text(max_size=10), st.lists(st.floats(), max_size=2),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=1))
keys = st.one_of(st.sampled_from(WHEEL_RAIL_KEYS), st.sampled_from(["mu", "frction", "law"]))


def _one_line(error, start=""):
    text = str(error)
    assert text and "\n" not in text and "np.float64" not in text, text
    assert text.startswith(start), text
    return text


def _settings_or_refusal(vehicle, **keywords):
    try:
        result = wheel_rail_settings(vehicle, **keywords)
    except (ValueError, TypeError) as error:
        _one_line(error)
        return None
    assert isinstance(result, WheelRailSettings)
    for key in ("friction", "flange_clearance", "flange_stiffness"):
        value = getattr(result, key)
        assert value is None or (isinstance(value, float) and math.isfinite(value)), (key, value)
    assert result.geometry == "uniform" or isinstance(result.geometry, ContactTable)
    assert set(result.source) == set(WHEEL_RAIL_KEYS)
    return result


@settings(suppress_health_check=[HealthCheck.too_slow])
@given(table=st.dictionaries(keys, values, max_size=4), pair=st.booleans())
def test_any_wheel_rail_table_is_a_vehicle_or_a_one_line_vehicle_error(table, pair):
    """railss.vehicle_from_dict with any [wheel_rail], on a vehicle with numeric contact keys
    or with a wheel/rail pair; what loads resolves to settings or a one-line refusal."""
    data = railss.load_vehicle("manchester" if pair else "seed").to_dict()
    data["wheel_rail"] = table
    try:
        vehicle = railss.vehicle_from_dict(data, source="fuzzed.toml")
    except railss.VehicleError as error:
        _one_line(error, "fuzzed.toml")
        return
    assert set(vehicle.wheel_rail) <= set(WHEEL_RAIL_KEYS)
    assert vehicle == railss.vehicle_from_dict({k: v for k, v in data.items()
                                                if k != "wheel_rail"})
    _settings_or_refusal(vehicle)


@settings(suppress_health_check=[HealthCheck.too_slow])
@given(table=st.dictionaries(st.sampled_from(WHEEL_RAIL_KEYS), values, max_size=3),
       with_table=st.booleans())
def test_any_wheel_rail_table_in_a_vehicle_file_loads_or_is_refused_in_one_line(table,
                                                                                with_table):
    """The same through a TOML file on disk, where a geometry file is found from the file's
    folder and read on load."""
    with tempfile.TemporaryDirectory() as folder:
        if with_table:
            Path(folder, "table.csv").write_text(GOOD_TABLE)
        path = Path(folder, "coach.toml")
        try:
            text = tomli_w.dumps({**SEED, "wheel_rail": table})
        except (TypeError, ValueError):
            return  # not TOML (a NaN key, say): nothing to load
        path.write_text(text, encoding="utf-8")
        try:
            vehicle = railss.load_vehicle(path)
        except railss.VehicleError as error:
            _one_line(error, str(path))
            return
        geometry = vehicle.wheel_rail.get("geometry")
        if geometry not in (None, "uniform", "pair"):
            assert Path(geometry).is_absolute() and Path(geometry).is_file()
        _settings_or_refusal(vehicle)


@settings(suppress_health_check=[HealthCheck.too_slow])
@given(keywords=st.dictionaries(keys, st.one_of(values, st.none()), max_size=4))
def test_any_keywords_are_settings_or_a_one_line_refusal(keywords):
    _settings_or_refusal("seed", **keywords)


@st.composite
def table_files(draw):
    """CSV bytes of a contact table, good or bad: units, order, gaps, NaN, headers, BOM."""
    if draw(st.integers(0, 9)) == 0:
        return draw(st.binary(max_size=300))
    n = draw(st.integers(0, 25))
    step = draw(st.sampled_from([0.5, 1.0, 0.02]))
    start = draw(st.integers(-n, 0))
    y = (np.arange(n) + start) * step + draw(st.sampled_from([0.0, 0.0, 0.25]))
    length = draw(st.sampled_from([1.0, 1.0, 1e-3, 1e3]))  # mm, or metres, or micrometres
    angle = draw(st.sampled_from([1.0, 1.0, 180 / math.pi, -1.0]))  # rad, degrees, flipped
    flange = draw(st.floats(0.5, 12.0))
    rows = [[v * length, draw(st.sampled_from([0.3, 0.3, -0.3, 1e4])) * v * length,
             (1.1 if v >= flange else 0.03) * angle, (1.1 if v <= -flange else 0.03) * angle]
            for v in y]
    text = [",".join(repr(float(x)) for x in row) for row in rows]
    if draw(st.booleans()) and text:
        for _ in range(draw(st.integers(1, 3))):
            k = draw(st.integers(0, len(text) - 1))
            text[k] = draw(st.sampled_from(["nan,0,0,0", "0,inf,0,0", "a,b,c,d", "1,2,3", "",
                                            "# comment", "5", text[max(k - 1, 0)],
                                            "1e400,0,0,0", "0,0,0,-1e400", "0,0,0,0,0"]))
    if draw(st.booleans()):
        text.reverse()
    header = draw(st.sampled_from(["", "y,delta_r,angle_left,angle_right\n",
                                   "\ufeffy [mm],delta_r [mm],angle_left [rad],angle_right [rad]\n",
                                   "y [m],delta_r [m],a,b\n", "y,dr,al [deg],ar [deg]\n",
                                   "# a comment\ny,a,b\n"]))
    return (header + "\n".join(text) + "\n").encode("utf-8")


@settings(suppress_health_check=[HealthCheck.too_slow])
@given(content=table_files())
def test_any_table_file_is_a_table_or_a_one_line_refusal(content):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder, "table.csv")
        path.write_bytes(content)
        try:
            table = read_contact_table(path)
        except ValueError as error:
            _one_line(error, str(path))
            return
        assert len(table) >= MIN_TABLE_ROWS and np.all(np.diff(table.y) > 0)
        assert table.y[0] < 0 < table.y[-1] and np.any(table.y == 0)
        for column in (table.y, table.delta_r, table.angle_left, table.angle_right):
            assert np.all(np.isfinite(column))
        assert np.all(np.abs(table.angle_left) < math.pi / 2)
        back = read_contact_table(table.to_csv(Path(folder, "back.csv")))
        np.testing.assert_allclose(back.y, table.y, rtol=1e-14, atol=1e-18)
        assert back.flange_clearance == table.flange_clearance


@given(arrays=st.lists(st.tuples(*[st.floats(allow_nan=True, allow_infinity=True,
                                             width=32)] * 4), max_size=12),
       clearance=st.one_of(st.none(), st.floats(), st.tuples(st.floats(), st.floats())))
def test_any_arrays_are_a_table_or_a_one_line_refusal(arrays, clearance):
    columns = np.array(arrays, dtype=float).reshape(-1, 4).T
    try:
        ContactTable(*columns, flange_clearance=clearance, source="fuzzed")
    except ValueError as error:
        _one_line(error, "fuzzed")
