"""Contact tables (railss.contact.table) and the [wheel_rail] settings of the nonlinear forces
(railss.vehicle, railss.nonlinear_settings): issue 18 items 1 and 2.

A table is read from the CSV that other programs write (y, delta_r in mm, the contact angles
in rad) or made from railss.contact_geometry, and refused as profile files are; a vehicle
file's [wheel_rail] table is checked like every key, and files without it load as before.
"""

import math
import os

import numpy as np
import pytest

import railss
from railss import VehicleError
from railss.contact.table import (MIN_TABLE_ROWS, ContactTable, contact_table,
                                  read_contact_table)
from railss.vehicle import WHEEL_RAIL_KEYS, wheel_rail_value
from railss.nonlinear_settings import WheelRailSettings, wheel_rail_settings

HEADER = "y [mm],delta_r [mm],angle_left [rad],angle_right [rad]"


@pytest.fixture(scope="module")
def geometry():
    return railss.contact_geometry("S1002", "60E1", r0=0.46)


def _rows(y_mm=np.linspace(-10, 10, 21), scale=1.0, gamma=0.15, flange=7.0):
    """A cone-like table in mm and rad: delta_r = 2 gamma y, tread angles 0.03 rad, a
    70-degree flange beyond ``flange`` mm on each side."""
    y = np.asarray(y_mm, dtype=float)
    left = np.where(y >= flange, math.radians(70), 0.03)
    right = np.where(y <= -flange, math.radians(70), 0.03)
    return np.column_stack([y * scale, 2 * gamma * y * scale, left, right])


def _write(path, rows, header=HEADER, prefix=""):
    lines = ([header] if header else []) + [",".join(repr(float(v)) for v in row)
                                            for row in rows]
    path.write_text(prefix + "\n".join(lines) + "\n", encoding="utf-8")
    return path


def _one_line(error):
    text = str(error.value)
    assert "\n" not in text and text
    return text


# -- contact tables --------------------------------------------------------------------------

def test_contact_table_of_a_geometry_round_trips_through_its_csv(geometry, tmp_path):
    table = contact_table(geometry)
    assert table.flange_clearance == geometry.y_flange
    assert table.nearest_flange == min(-geometry.y_flange[0], geometry.y_flange[1])
    for column in ("y", "delta_r", "angle_left", "angle_right"):
        np.testing.assert_array_equal(getattr(table, column), geometry[column].to_numpy())
    path = table.to_csv(tmp_path / "table.csv")
    text = path.read_text(encoding="utf-8")
    assert text.startswith("# railss contact table: contact_geometry of S1002 on 60E1")
    assert text.splitlines()[1] == HEADER
    back = read_contact_table(path)
    for column in ("y", "delta_r", "angle_left", "angle_right"):
        np.testing.assert_allclose(getattr(back, column), getattr(table, column), rtol=1e-14,
                                   atol=1e-18)
    # read back, the clearance comes from the angles (45 degrees): where the geometry's
    # flags say flange contact begins, within its 0.02 mm grid
    low, high = geometry.y_flange
    assert back.flange_clearance[0] == pytest.approx(low, abs=2.1e-5)
    assert back.flange_clearance[1] == pytest.approx(high, abs=2.1e-5)
    frame = back.to_pandas()
    assert list(frame.columns) == ["y", "delta_r", "angle_left", "angle_right"]
    assert frame["y"].abs().max() == pytest.approx(0.01)  # SI


def test_a_table_file_as_other_programs_write_it(tmp_path):
    rows = _rows()
    plain = read_contact_table(_write(tmp_path / "plain.csv", rows))
    assert len(plain) == 21 and plain.source == f"file {tmp_path / 'plain.csv'}"
    np.testing.assert_allclose(plain.y, rows[:, 0] * 1e-3)
    np.testing.assert_allclose(plain.delta_r, rows[:, 1] * 1e-3)
    assert plain.flange_clearance == (pytest.approx(-0.007), pytest.approx(0.007))
    # a byte-order mark, comments, blank lines, no header, rows from left to right
    messy = tmp_path / "messy.csv"
    lines = ["# measured 2026-01-01", ""] + [",".join(repr(float(v)) for v in row)
                                             for row in rows[::-1]]
    messy.write_bytes(b"\xef\xbb\xbf" + "\n".join(lines).encode("utf-8"))
    table = read_contact_table(messy)
    np.testing.assert_array_equal(table.y, plain.y)
    np.testing.assert_array_equal(table.angle_left, plain.angle_left)
    # a tread-only table has no flange
    tread = read_contact_table(_write(tmp_path / "tread.csv", _rows(flange=50.0)))
    assert tread.flange_clearance == (None, None) and tread.nearest_flange is None
    # delta_r(0) need not be 0: the law subtracts the centred value
    shifted = rows.copy()
    shifted[:, 1] += 0.2
    assert read_contact_table(_write(tmp_path / "shifted.csv", shifted)).delta_r[10] == \
        pytest.approx(0.2e-3)


def _refusal(tmp_path, rows, match, header=HEADER, name="bad.csv"):
    path = _write(tmp_path / name, rows, header=header)
    with pytest.raises(ValueError, match=match) as error:
        read_contact_table(path)
    text = _one_line(error)
    assert text.startswith(str(path)), text
    return text


def test_a_table_in_metres_or_degrees_is_refused_with_the_unit_to_give(tmp_path):
    _refusal(tmp_path, _rows(scale=1e-3), r"looks like metres; give millimetres")
    _refusal(tmp_path, _rows(), r"column 1 \('y \[m\]'\) is in metres: give millimetres",
             header="y [m],delta_r [mm],angle_left [rad],angle_right [rad]")
    _refusal(tmp_path, _rows(), r"column 3 .* is in degrees: give radians",
             header="y [mm],delta_r [mm],angle_left [deg],angle_right [deg]")
    degrees = _rows()
    degrees[:, 2:] = np.degrees(degrees[:, 2:])
    _refusal(tmp_path, degrees, r"left contact angle 1.71887 at line 2 is not in \(-pi/2, "
             r"pi/2\) rad: degrees\? give radians \(1.71887 degrees is 0.03 rad\)")
    tread_degrees = _rows(flange=50.0)
    tread_degrees[:, 2:] = 0.9  # degrees under pi/2: the centred contact on the "flange"
    _refusal(tmp_path, tread_degrees, r"centred left contact angle 0.9 rad at line 12 is "
             r"steeper than 45 degrees .*degrees\?")
    _refusal(tmp_path, _rows(scale=1e3), r"up to 10000 mm are beyond any wheelset's play")
    wrong = _rows()
    wrong[:, 1] *= 1e3
    _refusal(tmp_path, wrong, r"delta_r -3000 mm at line 2 is beyond any wheel pair's")


def test_a_bad_table_is_refused_naming_the_row(tmp_path):
    rows = _rows()
    swapped = rows.copy()
    swapped[[4, 5]] = swapped[[5, 4]]
    _refusal(tmp_path, swapped, r"lateral displacements not sorted: -6 mm at line 7 after "
             r"-5 mm at line 6")
    duplicated = rows.copy()
    duplicated[5, 0] = duplicated[4, 0]
    _refusal(tmp_path, duplicated, r"duplicated lateral displacement -6 mm at line 7")
    _refusal(tmp_path, rows[10:], r"covers only y >= 0 \(0 to 10 mm\): one-sided")
    _refusal(tmp_path, rows[:11], r"covers only y <= 0 .*one-sided")
    _refusal(tmp_path, _rows(np.linspace(-10, 10, 20)), r"no centred row y = 0 \(the rows "
             r"jump from -0.526316 mm at line 11 to 0.526316 mm at line 12\)")
    _refusal(tmp_path, _rows([-1.0, 0.0, 1.0]), rf"needs at least {MIN_TABLE_ROWS} rows, got 3")
    for column, label in ((1, "delta_r"), (2, "left contact angle"),
                          (3, "right contact angle")):
        nan = rows.copy()
        nan[3, column] = math.nan
        _refusal(tmp_path, nan, rf"non-finite {label} nan at line 5")
    nan = rows.copy()
    nan[3, 0] = math.inf
    _refusal(tmp_path, nan, r"non-finite lateral displacement inf at line 5")
    flipped = rows.copy()
    flipped[:, 2:] *= -1
    _refusal(tmp_path, flipped, r"angles have the opposite sign")
    falling = rows.copy()
    falling[:, 1] *= -1
    _refusal(tmp_path, falling, r"delta_r falls as y grows .* opposite sign")
    path = tmp_path / "three.csv"
    path.write_text(HEADER + "\n0,0,0.03\n")
    with pytest.raises(ValueError, match=r"line 2: expected 4 columns .* got 3"):
        read_contact_table(path)
    path.write_text(HEADER + "\n0,0,0.03,0.03\n1,x,0.03,0.03\n")
    with pytest.raises(ValueError, match=r"line 3: not a number"):
        read_contact_table(path)
    path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00")
    with pytest.raises(ValueError, match=r"not a text CSV file"):
        read_contact_table(path)
    with pytest.raises(ValueError, match=r"cannot read the contact table"):
        read_contact_table(tmp_path / "missing.csv")
    with pytest.raises(ValueError, match=r"is a path, got 3"):
        read_contact_table(3)


def test_a_table_made_in_python_is_checked_in_si():
    rows = _rows() * np.array([1e-3, 1e-3, 1, 1])
    table = ContactTable(*rows.T, source="by hand")
    assert table.flange_clearance == (pytest.approx(-0.007), pytest.approx(0.007))
    with pytest.raises(ValueError):
        table.y[0] = 1.0  # read-only
    assert ContactTable(*rows.T, flange_clearance=0.005).flange_clearance == (-0.005, 0.005)
    assert ContactTable(*rows.T, flange_clearance=(None, 0.004)).nearest_flange == 0.004
    assert ContactTable(*rows.T, flange_clearance=(-math.inf, 0.004)).flange_clearance == (
        None, 0.004)
    with pytest.raises(ValueError, match=r"beyond any wheelset's play: give metres"):
        ContactTable(*_rows().T)  # millimetres
    with pytest.raises(ValueError, match=r"low <= 0 <= high"):
        ContactTable(*rows.T, flange_clearance=(0.001, 0.004))
    with pytest.raises(ValueError, match=r"by hand: non-finite delta_r nan at row 2"):
        ContactTable(rows[:, 0], np.where(np.arange(21) == 2, np.nan, rows[:, 1]),
                     *rows[:, 2:].T, source="by hand")
    with pytest.raises(ValueError, match=r"same length"):
        ContactTable(rows[:, 0], rows[:-1, 1], *rows[:, 2:].T)
    assert "21 rows" in repr(table) and "flange at -7 / 7 mm" in repr(table)


def test_contact_table_needs_a_geometry_with_the_centred_row():
    with pytest.raises(TypeError, match="ContactGeometry"):
        contact_table("S1002")
    off_centre = railss.contact_geometry("S1002", "60E1", y=np.linspace(-0.005, 0.005, 10))
    with pytest.raises(ValueError, match=r"no centred row y = 0"):
        contact_table(off_centre)


def test_to_csv_writes_atomically_where_asked(tmp_path):
    table = ContactTable(*(_rows() * np.array([1e-3, 1e-3, 1, 1])).T)
    with pytest.raises(railss._files.OutputError, match="does not exist"):
        table.to_csv(tmp_path / "no" / "table.csv")
    path = tmp_path / "t.csv"
    path.write_text("old")
    table.to_csv(path)
    assert read_contact_table(path).y.size == 21
    assert [p.name for p in tmp_path.iterdir()] == ["t.csv"]  # no temporary left


# -- [wheel_rail] in vehicle files -----------------------------------------------------------

def _seed_data(**wheel_rail):
    data = railss.load_vehicle("seed").to_dict()
    if wheel_rail:
        data["wheel_rail"] = wheel_rail
    return data


@pytest.mark.parametrize("key, value, match", [
    ("friction", 0.0, r"friction must lie in \(0, 1\], got 0.0 \(the friction coefficient "
                      r"mu, e.g. 0.3\)"),
    ("friction", 30, r"friction must lie in \(0, 1\], got 30.0"),
    ("friction", math.nan, r"friction must be a finite number \[-\], got nan"),
    ("friction", True, r"friction must be a finite number \[-\], got True"),
    ("friction", "0.3", r"friction must be a finite number \[-\], got '0.3'"),
    ("creep_law", "polack", r"creep_law 'polack' is not one of johnson-vermeulen, polach, "
                            r"linear; did you mean 'polach'\?"),
    ("creep_law", "vermeulen", r"creep_law 'vermeulen' is not one of .*; did you mean "
                               r"'johnson-vermeulen'\?"),
    ("creep_law", 1, r"creep_law 1 is not one of"),
    ("geometry", "unifrom", r"geometry 'unifrom' is not 'uniform' or 'pair' or a contact "
                            r"table file path .*; did you mean 'uniform'\?"),
    ("geometry", 3, r"geometry must be 'uniform' or 'pair' or a contact table file path, "
                    r"got 3"),
    ("geometry", "", r"geometry must be"),
    ("flange_clearance", 9.1, r"flange_clearance = 9.1 m is not plausible .*: give metres, "
                              r"e.g. 0.0091 for 9.1 mm"),
    ("flange_clearance", -0.001, r"flange_clearance must be positive, got -0.001 m"),
    ("flange_clearance", math.nan, r"flange_clearance must be a number \[m\]|flange_clearance .*nan"),
    ("flange_stiffness", -1.0, r"flange_stiffness must not be negative, got -1.0 N/m"),
    ("flange_stiffness", 14.6, r"flange_stiffness = 14.6 N/m is not plausible .*: give N/m, "
                               r"e.g. 1.46e7 for 14.6 MN/m"),
])
def test_each_bad_wheel_rail_value_is_refused_naming_it(key, value, match):
    with pytest.raises(VehicleError, match=r"^<dict>: vehicle 'seed': \[wheel_rail\] " + match)\
            as error:
        railss.vehicle_from_dict(_seed_data(**{key: value}))
    _one_line(error)
    # the same check for a keyword, naming it
    with pytest.raises(ValueError, match=rf"^wheel_rail_settings: {key}=.*: " + match):
        wheel_rail_settings("seed", **{key: value})


def test_unknown_or_misplaced_wheel_rail_keys_get_a_did_you_mean():
    with pytest.raises(VehicleError, match=r"unknown key 'wheel_rail.frction'; did you mean "
                       r"'friction'\? \(keys: friction, creep_law, geometry, flange_clearance, "
                       r"flange_stiffness\)$"):
        railss.vehicle_from_dict(_seed_data(frction=0.3))
    with pytest.raises(VehicleError, match=r"unknown key 'wheel_rail.mu' \(keys: friction"):
        railss.vehicle_from_dict(_seed_data(mu=0.3))
    data = _seed_data()
    data["contact"]["friction"] = 0.3
    with pytest.raises(VehicleError, match=r"unknown key 'contact.friction'; did you mean "
                       r"'friction'\? \(in table \[wheel_rail\]\)"):
        railss.vehicle_from_dict(data)
    data = _seed_data()
    data["wheel_rail"] = 0.3
    with pytest.raises(VehicleError, match=r"\[wheel_rail\] must be a table of settings"):
        railss.vehicle_from_dict(data)
    data = _seed_data(friction=0.3)
    data["notes"]["frictoin"] = "typo"
    with pytest.raises(VehicleError, match=r"note for unknown parameter 'frictoin'; did you "
                       r"mean 'friction'\?"):
        railss.vehicle_from_dict(data)
    with pytest.raises(ValueError, match=r"unknown \[wheel_rail\] key 'mu'"):
        wheel_rail_value("mu", 0.3)


def test_a_wheel_rail_table_is_kept_as_given_and_does_not_change_the_vehicle():
    seed = railss.load_vehicle("seed")
    vehicle = railss.vehicle_from_dict(_seed_data(friction=0.3, creep_law="Polach",
                                                  flange_clearance=0.0091))
    assert dict(vehicle.wheel_rail) == {"friction": 0.3, "creep_law": "polach",
                                        "flange_clearance": 0.0091}
    for spelling in ("Johnson Vermeulen", "johnson_vermeulen", " JOHNSON-VERMEULEN "):
        assert wheel_rail_value("creep_law", spelling) == "johnson-vermeulen"
    with pytest.raises(TypeError):
        vehicle.wheel_rail["friction"] = 0.4  # read-only
    assert vehicle == seed and hash(vehicle) == hash(seed)
    assert np.array_equal(railss.state_space(vehicle, 30.0).A, railss.state_space(seed, 30.0).A)
    # replace keeps it, and may set it (checked)
    assert dict(vehicle.replace(m_c=30000.0).wheel_rail) == dict(vehicle.wheel_rail)
    assert dict(seed.replace(wheel_rail={"friction": 0.2}).wheel_rail) == {"friction": 0.2}
    with pytest.raises(VehicleError, match=r"friction must lie in"):
        seed.replace(wheel_rail={"friction": 2.0})


@pytest.mark.parametrize("preset", ["seed", "seed-printed"])
def test_files_without_wheel_rail_load_and_write_as_before(preset, tmp_path):
    vehicle = railss.load_vehicle(preset)
    assert dict(vehicle.wheel_rail) == {} and "wheel_rail" not in vehicle.to_dict()
    path = vehicle.to_toml(tmp_path / "v.toml")
    assert "wheel_rail" not in path.read_text(encoding="utf-8")
    assert railss.load_vehicle(path) == vehicle


def test_a_wheel_rail_table_round_trips_through_to_toml(tmp_path):
    manchester = railss.load_vehicle("manchester")
    assert dict(manchester.wheel_rail) == {"friction": 0.3, "creep_law": "johnson-vermeulen",
                                           "geometry": "pair", "flange_stiffness": 1.46e7}
    back = railss.load_vehicle(manchester.to_toml(tmp_path / "m.toml"))
    assert dict(back.wheel_rail) == dict(manchester.wheel_rail)
    assert back == manchester and dict(back.notes) == dict(manchester.notes)
    assert {"friction", "flange_stiffness", "flange_clearance"} <= set(manchester.notes)


def test_a_geometry_file_is_found_from_the_vehicle_file_and_checked_on_load(tmp_path,
                                                                           monkeypatch):
    folder = tmp_path / "coach"
    folder.mkdir()
    _write(folder / "table.csv", _rows())
    text = railss.load_vehicle("seed").to_dict()
    import tomli_w

    def vehicle_file(geometry, name="coach.toml"):
        data = dict(text, wheel_rail={"friction": 0.3, "geometry": geometry})
        path = folder / name
        path.write_bytes(tomli_w.dumps(data).encode())
        return path

    path = vehicle_file("table.csv")
    monkeypatch.chdir(tmp_path)  # elsewhere: the path is the vehicle file's folder's
    vehicle = railss.load_vehicle(path)
    assert vehicle.wheel_rail["geometry"] == str(folder / "table.csv")
    settings = wheel_rail_settings(vehicle)
    assert isinstance(settings.geometry, ContactTable) and settings.flange_clearance == \
        pytest.approx(0.007)
    assert settings.source["flange_clearance"] == "table"
    # written elsewhere, the absolute path still finds it
    other = tmp_path / "other"
    other.mkdir()
    assert railss.load_vehicle(vehicle.to_toml(other / "v.toml")).wheel_rail["geometry"] == \
        str(folder / "table.csv")
    with pytest.raises(VehicleError, match=r"coach.toml: \[wheel_rail\] geometry: contact table "
                       r"file 'missing.csv' not found \(looked for .*missing.csv"):
        railss.load_vehicle(vehicle_file("missing.csv"))
    _write(folder / "metres.csv", _rows(scale=1e-3))
    with pytest.raises(VehicleError, match=r"coach.toml: \[wheel_rail\] geometry: .*metres.csv: "
                       r"lateral displacements reach only .* give millimetres"):
        railss.load_vehicle(vehicle_file("metres.csv"))
    with pytest.raises(VehicleError, match=r"coach.toml: \[wheel_rail\] geometry 'unifrom' is "
                       r"not .*did you mean 'uniform'\?"):
        railss.load_vehicle(vehicle_file("unifrom"))


def test_geometry_pair_needs_a_pair():
    with pytest.raises(VehicleError, match=r"^<dict>: vehicle 'seed': \[wheel_rail\] geometry = "
                       r"'pair' needs the vehicle's wheel/rail pair \(a \[contact\] table naming "
                       r"wheel and rail\), and it has none"):
        railss.vehicle_from_dict(_seed_data(geometry="pair"))
    with pytest.raises(ValueError, match=r"geometry 'pair' needs the vehicle's wheel/rail "
                       r"pair, but vehicle 'seed' has none"):
        wheel_rail_settings("seed", geometry="pair")
    seed = railss.load_vehicle("seed")
    with pytest.raises(VehicleError, match=r"^vehicle 'seed': \[wheel_rail\] geometry = 'pair' "
                       r"needs the vehicle's wheel/rail pair .* it has none"):
        seed.replace(wheel_rail={"geometry": "pair"})


def test_a_changed_contact_key_drops_the_pair_geometry_with_the_pair(tmp_path):
    """The pair's tables no longer match a changed gamma (or Q, r0, ...): the nonlinear
    forces fall back to uniform geometry, and the vehicle's file still loads."""
    manchester = railss.load_vehicle("manchester")
    for key in ("gamma", "Q"):
        changed = manchester.replace(**{key: getattr(manchester, key) * 1.1})
        assert not changed.contact_pair
        assert dict(changed.wheel_rail) == {k: v for k, v in manchester.wheel_rail.items()
                                            if k != "geometry"}
        settings = wheel_rail_settings(changed)
        assert settings.geometry == "uniform" and settings.flange_clearance is None
        back = railss.load_vehicle(changed.to_toml(tmp_path / f"{key}.toml"))
        assert back == changed and dict(back.wheel_rail) == dict(changed.wheel_rail)
    # unless the settings are given with the change
    kept = manchester.replace(k_px=2e7)
    assert dict(kept.wheel_rail) == dict(manchester.wheel_rail)
    given = manchester.replace(gamma=0.2, wheel_rail={"friction": 0.4})
    assert dict(given.wheel_rail) == {"friction": 0.4}


# -- the settings ----------------------------------------------------------------------------

def test_manchester_settings_resolve_to_the_pair_table(geometry):
    settings = wheel_rail_settings("manchester")
    assert isinstance(settings, WheelRailSettings)
    table = settings.geometry
    assert isinstance(table, ContactTable)
    np.testing.assert_array_equal(table.delta_r, geometry["delta_r"].to_numpy())
    assert table.flange_clearance == geometry.y_flange
    assert (settings.friction, settings.creep_law, settings.flange_stiffness) == (
        0.3, "johnson-vermeulen", 1.46e7)
    assert settings.flange_clearance == pytest.approx(0.00626, abs=1e-4)
    assert dict(settings.source) == {"friction": "vehicle file", "creep_law": "vehicle file",
                                     "geometry": "vehicle file", "flange_clearance": "table",
                                     "flange_stiffness": "vehicle file"}
    assert settings.require("friction", "flange_clearance", "flange_stiffness") is settings
    assert wheel_rail_settings("manchester").geometry is table  # cached


def test_keywords_win_over_the_file_and_the_defaults(geometry, tmp_path):
    seed = wheel_rail_settings("seed")
    assert (seed.friction, seed.creep_law, seed.geometry, seed.flange_clearance,
            seed.flange_stiffness) == (None, "johnson-vermeulen", "uniform", None, None)
    assert dict(seed.source) == {"friction": "not given", "creep_law": "default",
                                 "geometry": "default", "flange_clearance": "not given",
                                 "flange_stiffness": "not given"}
    given = wheel_rail_settings("seed", friction=0.3, flange_clearance=0.0091,
                                flange_stiffness=1.46e7, creep_law=None)
    assert (given.friction, given.flange_clearance, given.flange_stiffness,
            given.creep_law) == (0.3, 0.0091, 1.46e7, "johnson-vermeulen")
    assert given.source["friction"] == "keyword" and given.source["creep_law"] == "default"
    override = wheel_rail_settings("manchester", friction=0.2, geometry="uniform",
                                   creep_law="linear")
    assert (override.friction, override.geometry, override.creep_law,
            override.flange_clearance) == (0.2, "uniform", "linear", None)
    assert wheel_rail_settings("manchester", flange_clearance=0.008).flange_clearance == 0.008
    # the geometry as a table, a contact geometry or a file
    table = contact_table(geometry)
    assert wheel_rail_settings("seed", geometry=table).geometry is table
    assert wheel_rail_settings("seed", geometry=geometry).geometry.flange_clearance == \
        geometry.y_flange
    path = _write(tmp_path / "t.csv", _rows())
    for value in (path, str(path)):
        assert wheel_rail_settings("seed", geometry=value).flange_clearance == \
            pytest.approx(0.007)
    with pytest.raises(ValueError, match=r"missing.csv: cannot read the contact table"):
        wheel_rail_settings("seed", geometry=str(tmp_path / "missing.csv"))


def test_unknown_keywords_and_settings_get_a_did_you_mean():
    with pytest.raises(TypeError, match=r"unknown keyword 'frction'; did you mean "
                       r"'friction'\? \(the settings: friction, creep_law"):
        wheel_rail_settings("seed", frction=0.3)
    settings = wheel_rail_settings("seed")
    with pytest.raises(ValueError, match=r"unknown wheel-rail setting 'frction'; did you mean"):
        settings.require("frction")
    with pytest.raises(ValueError, match=r"^friction is needed: give friction= or friction in "
                       r"the vehicle file's \[wheel_rail\] table$"):
        settings.require("friction")
    with pytest.raises(ValueError, match=r"^friction, flange_clearance, flange_stiffness are "
                       r"needed: give friction=, flange_clearance=, flange_stiffness= or "):
        settings.require(*WHEEL_RAIL_KEYS)
    with pytest.raises(VehicleError, match="unknown vehicle preset"):
        wheel_rail_settings("sed")


def test_layering_the_settings_are_not_loaded_by_the_vehicle_layer():
    import subprocess
    import sys
    code = ("import sys, railss.vehicle, railss.contact.table; "
            "print(' '.join(sorted(m for m in sys.modules if m.startswith('railss'))))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True, env={**os.environ}).stdout.split()
    assert "railss.nonlinear_settings" not in loaded and "railss.vehicle_file" not in loaded
