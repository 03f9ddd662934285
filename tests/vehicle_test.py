"""Vehicle parameters: presets, TOML round trip, and a precise error for every bad input."""

import math
import tomllib

import pytest

import railss
from railss.vehicle import OPTIONAL_PARAMETERS, PARAMETER_GROUPS


@pytest.fixture(scope="module")
def seed():
    return railss.load_vehicle("seed")


#: Every optional element fitted (docs/model.md, "Yaw dampers, anti-roll bars, ...").
FITTED = {"c_yd": 2.5e5, "d_yd": 1.3, "k_yd": 6e6, "k_arb": 1.5e6, "c_gpsi": -2e4}


def write(tmp_path, vehicle, edit=None, name="coach.toml"):
    """Write a vehicle file, with ``edit(data)`` applied to its nested dict first."""
    import tomli_w
    data = vehicle.to_dict()
    if edit:
        edit(data)
    path = tmp_path / name
    path.write_text(tomli_w.dumps(data))
    return path


def test_presets_are_listed():
    assert {"seed", "seed-printed"} <= set(railss.preset_names())


def test_seed_preset_carries_the_repairs_of_model_md(seed):
    assert seed.layout == "vehicle"
    assert seed.m_b == 2300.0 and seed.k_pz == 1.22e6 and seed.c_g == 0.0
    assert seed.k_px == seed.k_py == 1.189e6
    assert seed.e == 0.7175 and seed.a == 1.28 and seed.I_wz == 980.0
    for key, word in [("m_b", "REPAIRED"), ("k_pz", "REPAIRED"), ("k_px", "CALIBRATED"),
                      ("I_cx", "SUSPECT")]:
        assert word in seed.notes[key]
    # The repair of m_b: the weight over eight wheels at g = 10 m/s^2 is the tabulated Q.
    total = seed.m_c + 2 * seed.m_b + 4 * seed.m_w
    assert total * 10.0 / 8 == pytest.approx(seed.Q, rel=1e-12)


def test_seed_printed_is_the_table_as_printed():
    printed = railss.load_vehicle("seed-printed")
    assert printed.m_b == 23000.0 and printed.k_px == 0.0 and printed.k_py == 25e3
    assert printed.k_pz == 18e3 and printed.c_pz == 367e3 and printed.I_cx == 5396.0


def test_toml_round_trip(tmp_path, seed):
    changed = seed.replace(name="my coach", gamma=0.2, notes={"gamma": "worn wheels"})
    path = changed.to_toml(tmp_path / "mine.toml")
    loaded = railss.load_vehicle(path)
    assert loaded == changed
    assert loaded.notes["gamma"] == "worn wheels"
    assert loaded.gamma == 0.2 and loaded.name == "my coach"


def test_to_toml_does_not_overwrite(tmp_path, seed):
    path = tmp_path / "keep.toml"
    path.write_text("precious")
    with pytest.raises(FileExistsError):
        seed.to_toml(path)
    assert path.read_text() == "precious"


def test_vehicles_are_immutable(seed):
    with pytest.raises(AttributeError):
        seed.m_c = 1.0


def test_replace_validates(seed):
    assert seed.replace(gamma=0.1).gamma == 0.1
    assert seed.gamma == 0.04  # the original is untouched
    with pytest.raises(railss.VehicleError, match=r"unknown parameter 'k_pyy'; "
                                                  r"did you mean 'k_py'"):
        seed.replace(k_pyy=1.0)
    with pytest.raises(railss.VehicleError, match=r"m_w must be positive, got -1"):
        seed.replace(m_w=-1.0)


def test_unknown_key_names_the_file_and_the_closest_key(tmp_path, seed):
    def misspell(data):
        data["primary"]["k_pyy"] = data["primary"].pop("k_py")
    path = write(tmp_path, seed, misspell)
    with pytest.raises(railss.VehicleError) as info:
        railss.load_vehicle(path)
    message = str(info.value)
    assert str(path) in message
    assert "unknown key 'primary.k_pyy'" in message
    assert "did you mean 'k_py'" in message


def test_unknown_table(tmp_path, seed):
    path = write(tmp_path, seed, lambda d: d.update(secondry={"k_sx": 1.0}))
    with pytest.raises(railss.VehicleError, match=r"unknown key 'secondry'; did you mean "
                                                  r"'secondary'"):
        railss.load_vehicle(path)


def test_missing_keys_are_all_listed(tmp_path, seed):
    def drop(data):
        del data["primary"]["k_px"]
        del data["contact"]["Q"]
        del data["layout"]
    with pytest.raises(railss.VehicleError,
                       match=r"missing key\(s\): primary\.k_px, contact\.Q, layout"):
        railss.load_vehicle(write(tmp_path, seed, drop))


@pytest.mark.parametrize("key, value, message", [
    ("m_c", "heavy", r"m_c must be a finite number \[kg\], got 'heavy'"),
    ("k_sy", True, r"k_sy must be a finite number \[N/m\], got True"),
    ("I_cz", math.inf, r"I_cz must be a finite number \[kg m\^2\], got inf"),
    ("gamma", math.nan, r"gamma must be a finite number \[-\], got nan"),
    ("m_b", 0.0, r"m_b must be positive, got 0"),
    ("r0", -0.46, r"r0 must be positive, got -0.46"),
    ("e", 0.0, r"e must be positive"),
    ("Q", -1.0, r"Q must be positive"),
    ("chi_x", 0.0, r"chi_x must be positive"),
    ("chi_y", -190.0, r"chi_y must be positive"),
    ("I_bx", -5.0, r"I_bx must be positive"),
    ("k_pz", -1.0, r"k_pz must not be negative, got -1"),
    ("c_sy", -25e3, r"c_sy must not be negative"),
    ("c_g", -1.0, r"c_g must not be negative"),
    # the optional elements (written into a vehicle that has them all)
    ("c_yd", -1.0, r"c_yd must not be negative, got -1"),
    ("d_yd", -1.3, r"d_yd must not be negative"),
    ("k_yd", -6e6, r"k_yd must be positive, got -6000000.0 N/m \(leave it out, or inf, for"),
    ("k_yd", 0.0, r"k_yd must be positive, got 0.0 N/m \(leave it out, or inf, for rigid"),
    ("k_yd", math.nan, r"k_yd must be positive, got nan \(leave it out, or inf, for rigid"),
    ("k_yd", -math.inf, r"k_yd must be positive, got -inf \(leave it out"),
    ("c_yd", math.inf, r"c_yd must be a finite number \[N s/m\], got inf"),
    ("k_arb", -1.0, r"k_arb must not be negative"),
    ("k_arb", math.inf, r"k_arb must be a finite number"),
    ("c_gpsi", math.nan, r"c_gpsi must be a finite number \[N m/rad\], got nan"),
    ("c_gpsi", "soft", r"c_gpsi must be a finite number \[N m/rad\], got 'soft'"),
])
def test_bad_values_are_rejected_from_a_file(tmp_path, seed, key, value, message):
    group = next(g for g, keys in PARAMETER_GROUPS.items() if key in keys)
    fitted = seed.replace(**FITTED)
    path = write(tmp_path, fitted, lambda d: d[group].__setitem__(key, value))
    with pytest.raises(railss.VehicleError, match=message) as info:
        railss.load_vehicle(path)
    assert str(path) in str(info.value)


def test_bad_layout(seed):
    with pytest.raises(railss.VehicleError, match=r"layout 'bogey' is not one of .*did you "
                                                  r"mean 'bogie'"):
        seed.replace(layout="bogey")


def test_unknown_preset_suggests():
    with pytest.raises(railss.VehicleError, match=r"unknown vehicle preset 'sed'; did you mean "
                                                  r"'seed'"):
        railss.load_vehicle("sed")


def test_missing_file_and_bad_toml(tmp_path):
    with pytest.raises(railss.VehicleError, match=r"does not exist"):
        railss.load_vehicle(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("m_c = = 3")
    with pytest.raises(railss.VehicleError, match=r"not valid TOML"):
        railss.load_vehicle(bad)


def test_note_for_unknown_parameter(tmp_path, seed):
    path = write(tmp_path, seed, lambda d: d["notes"].__setitem__("gama", "typo"))
    with pytest.raises(railss.VehicleError, match=r"note for unknown parameter 'gama'; "
                                                  r"did you mean 'gamma'"):
        railss.load_vehicle(path)


@pytest.mark.parametrize("preset", railss.preset_names())
def test_preset_files_hold_every_parameter_once(preset):
    from importlib import resources
    raw = (resources.files("railss") / "presets" / f"{preset}.toml").read_text()
    data = tomllib.loads(raw)
    keys = [k for g in PARAMETER_GROUPS if g in data for k in data[g] if k in PARAMETER_GROUPS[g]]
    if "wheel" in data["contact"]:  # a named wheel/rail pair stands for its derived keys
        keys += list(railss.vehicle.CONTACT_DERIVED)
    assert len(keys) == len(set(keys))
    # every parameter but the optional ones (not fitted when absent) is given
    assert set(keys) >= ({k for g in PARAMETER_GROUPS.values() for k in g}
                         - set(OPTIONAL_PARAMETERS))


# -- the optional elements: yaw dampers, anti-roll bars, gravitational yaw stiffness -----------


def test_optional_elements_default_to_not_fitted(seed):
    assert (seed.c_yd, seed.d_yd, seed.k_yd, seed.k_arb, seed.c_gpsi) == (
        0.0, 0.0, math.inf, 0.0, 0.0)
    data = seed.to_dict()  # the file of a vehicle without them is as it was before them
    assert "yaw_damper" not in data and "anti_roll_bar" not in data
    assert "c_gpsi" not in data["contact"]


@pytest.mark.parametrize("changes", [FITTED, {**FITTED, "k_yd": math.inf},
                                     {"d_yd": 1.1}, {"c_gpsi": 3e3}, {"k_arb": 1e6}])
def test_optional_elements_round_trip(tmp_path, seed, changes):
    fitted = seed.replace(**changes)
    path = fitted.to_toml(tmp_path / "fitted.toml")
    assert railss.load_vehicle(path) == fitted
    data = tomllib.loads(path.read_text())
    assert ("k_yd" in data.get("yaw_damper", {})) == math.isfinite(fitted.k_yd)


def test_old_file_written_by_to_toml_loads_unchanged():
    """tests/data holds a file written by Vehicle.to_toml before the optional elements."""
    from pathlib import Path
    path = Path(__file__).parent / "data" / "user_coach_before_issue8.toml"
    vehicle = railss.load_vehicle(path)
    assert vehicle.gamma == 0.15 and vehicle.c_g == 2e5 and vehicle.k_yd == math.inf
    assert vehicle.to_dict() == tomllib.loads(path.read_text())  # and writes back the same


def test_yaw_damper_table_needs_its_damper(tmp_path, seed):
    path = write(tmp_path, seed, lambda d: d.update(yaw_damper={"k_yd": 6e6, "d_yd": 1.3}))
    with pytest.raises(railss.VehicleError, match=r"missing key\(s\): yaw_damper\.c_yd "
                                                  r"\(\[yaw_damper\] is optional, but when "
                                                  r"given needs d_yd, c_yd\)"):
        railss.load_vehicle(path)
    with pytest.raises(railss.VehicleError, match=r"k_yd = 6000000.0 N/m but no damping "
                                                  r"\(c_yd = 0\)"):
        seed.replace(k_yd=6e6)
    with pytest.raises(railss.VehicleError, match=r"missing key\(s\): anti_roll_bar\.k_arb"):
        railss.load_vehicle(write(tmp_path, seed, lambda d: d.update(anti_roll_bar={}),
                                  name="arb.toml"))


def test_negative_gravitational_yaw_stiffness_is_physical(seed):
    assert seed.replace(c_gpsi=-2e4).c_gpsi == -2e4  # real profiles: -2 Q e delta0 < 0


@pytest.mark.parametrize("edit, message", [
    (lambda d: d["yaw_damper"].__setitem__("c_ydd", 1.0),
     r"unknown key 'yaw_damper\.c_ydd'; did you mean 'c_yd'"),
    (lambda d: d.update(yaw_dampers=d.pop("yaw_damper")),
     r"unknown key 'yaw_dampers'; did you mean 'yaw_damper'"),
    (lambda d: d["contact"].__setitem__("c_gpsy", 1.0),
     r"unknown key 'contact\.c_gpsy'; did you mean 'c_gpsi'"),
    (lambda d: d.update(anti_roll_bar={"k_ar": 1.0}),
     r"unknown key 'anti_roll_bar\.k_ar'; did you mean 'k_arb'"),
])
def test_typos_in_the_new_keys_get_a_suggestion(tmp_path, seed, edit, message):
    path = write(tmp_path, seed.replace(**FITTED), edit)
    with pytest.raises(railss.VehicleError, match=message):
        railss.load_vehicle(path)


def test_manchester_preset_maps_the_benchmark():
    """docs/model.md "Presets"'s values, per axlebox / per bogie side = per element."""
    v = railss.load_vehicle("manchester")
    assert (v.m_w, v.I_wz, v.m_b, v.I_bx, v.I_bz) == (1813.0, 1120.0, 2615.0, 1722.0, 3067.0)
    assert (v.m_c, v.I_cx, v.I_cz) == (32000.0, 56800.0, 1.97e6)
    assert (v.k_px, v.k_py, v.k_pz, v.c_px, v.c_py, v.c_pz) == (
        31.391e6, 3.884e6, 1.22e6, 15e3, 2e3, 4e3)
    assert (v.k_sx, v.k_sy, v.k_sz, v.c_sy, v.c_sz) == (160e3, 160e3, 430e3, 32e3, 20e3)
    assert (v.r0, v.d_s, v.d_p, v.a, v.l) == (0.46, 1.0, 1.0, 1.28, 9.5)
    # heights above rail: carbody 1.8, secondary plane 0.8275, bogie 0.6, axle 0.46 m
    assert v.h_cs == pytest.approx(1.8 - 0.8275) and v.h_sb == pytest.approx(0.8275 - 0.6)
    assert v.h_bp == pytest.approx(0.6 - 0.46)
    # the wheel load from the masses, g = 9.81 m/s^2
    assert v.Q == pytest.approx((v.m_c + 2 * v.m_b + 4 * v.m_w) * 9.81 / 8, rel=1e-5)
    assert v.c_yd == 0.0 and v.k_arb == 0.0  # the benchmark has neither
    # the contact keys come from the profiles its [contact] names (docs/contact.md)
    derived = railss.contact_parameters("S1002", "60E1", Q=v.Q, amplitude=3e-3, gauge=1.435,
                                        inclination=1 / 40, flange_back=1.360, r0=v.r0)
    for key in ("gamma", "chi_x", "chi_y", "chi_s", "chi_z", "c_g", "c_gpsi"):
        assert getattr(v, key) == derived[key]
        assert "derived (railss.contact) from S1002 on 60E1 at 1:40" in v.notes[key]
    assert v.c_gpsi < 0  # destabilising, as real profiles give (docs/model.md)
    assert set(v.notes) >= set(v.parameters()) - {"d_yd", "c_yd", "k_yd", "k_arb"}


# -- the parameter table: every view derives from railss.vehicle.PARAMETERS ------------------


def test_the_views_derive_from_the_one_parameter_table():
    import dataclasses
    from railss.vehicle import (OPTIONAL_TABLES, PARAMETER_UNITS, PARAMETERS, Parameter,
                                Vehicle, parameter_names)
    names = [p.name for p in PARAMETERS]
    assert len(names) == len(set(names))
    # the rows of a table stand together, so table order is vehicle file order
    groups = [p.group for p in PARAMETERS]
    assert list(PARAMETER_GROUPS) == list(dict.fromkeys(groups))
    assert groups == sorted(groups, key=groups.index)
    # every row in exactly one group, with its unit and meaning
    in_groups = [k for keys in PARAMETER_GROUPS.values() for k in keys]
    assert in_groups == names == list(PARAMETER_UNITS) == list(parameter_names(names))
    for p in PARAMETERS:
        assert PARAMETER_GROUPS[p.group][p.name] == (p.unit, p.description)
        assert PARAMETER_UNITS[p.name] == p.unit and p.unit and p.description
    # defaults lie in their range; whole_table only for a default in an optional table
    for p in PARAMETERS:
        assert p.required or p.contains(p.default), p.name
        assert not p.whole_table or (not p.required and p.group in OPTIONAL_TABLES), p.name
        assert p.may_be_infinite == (p.name == "k_yd")
    assert dict(OPTIONAL_PARAMETERS) == {p.name: p.default for p in PARAMETERS if not p.required}
    assert all(all(not p.required for p in PARAMETERS if p.group == g) for g in OPTIONAL_TABLES)
    # the Vehicle fields: name, layout, the required rows, notes, the optional rows, the pair,
    # the [wheel_rail] settings
    fields = [f.name for f in dataclasses.fields(Vehicle)]
    assert fields == (["name", "layout"] + [p.name for p in PARAMETERS if p.required]
                      + ["notes"] + list(OPTIONAL_PARAMETERS) + ["contact_pair", "wheel_rail"])
    assert all(f.default == OPTIONAL_PARAMETERS[f.name] for f in dataclasses.fields(Vehicle)
               if f.name in OPTIONAL_PARAMETERS)
    with pytest.raises(ValueError, match="bad range"):
        Parameter("x", "carbody", "kg", "(0, -1)", "backwards")


@pytest.mark.parametrize("preset", railss.preset_names())
def test_every_required_parameter_is_in_every_preset(preset):
    from railss.vehicle import PARAMETERS
    vehicle = railss.load_vehicle(preset)
    assert set(vehicle.parameters()) == {p.name for p in PARAMETERS}
    data = vehicle.to_dict()
    derived = railss.vehicle.CONTACT_DERIVED if vehicle.contact_pair else ()
    for p in PARAMETERS:
        if p.required and p.name not in derived:
            assert p.name in data[p.group], (preset, p.name)


def test_a_range_error_names_the_unit_and_a_bounded_range(seed):
    from railss.vehicle import Parameter
    with pytest.raises(railss.VehicleError, match=r"m_w must be positive, got -1.0 kg$"):
        seed.replace(m_w=-1.0)
    with pytest.raises(railss.VehicleError, match=r"gamma must not be negative, got -0.1$"):
        seed.replace(gamma=-0.1)
    bounded = Parameter("ratio", "contact", "-", "[0, 1]", "a ratio")
    assert bounded.check(1) == 1.0
    with pytest.raises(ValueError, match=r"ratio must lie in \[0, 1\], got 1.5$"):
        bounded.check(1.5)


def test_keyword_and_positional_construction(seed):
    from railss.vehicle import Vehicle
    values = seed.parameters()
    assert Vehicle(name="seed", layout="vehicle", notes=dict(seed.notes), **values) == seed
    required = [v for k, v in values.items() if k not in OPTIONAL_PARAMETERS]
    assert Vehicle("seed", "vehicle", *required, dict(seed.notes)) == seed


# -- a derived key's note says what it was derived from ---------------------------------------
def _readme_vehicle():
    """The complete vehicle example of README.md's "Vehicle files" section, as a dict."""
    from pathlib import Path
    text = (Path(__file__).parent.parent / "README.md").read_text(encoding="utf-8")
    section = text.split("## Vehicle files", 1)[1]
    return tomllib.loads(section.split("```toml", 1)[1].split("```", 1)[0])


def test_a_derived_keys_note_is_its_derivation_not_the_files_old_note():
    data = _readme_vehicle()
    old = data["notes"]["gamma"]
    assert old == "Measured on 2026-11-30."
    # the README's example with a wheel/rail pair named: gamma, c_g and chi_* now derived
    for key in ("chi_x", "chi_y", "chi_s", "chi_z", "c_g"):
        del data["contact"][key]
    del data["wheelset"]["gamma"]
    data["contact"].update(wheel="S1002", rail="60E1")
    vehicle = railss.vehicle_from_dict(data, "readme.toml")
    note = vehicle.notes["gamma"]
    assert note.startswith("EN 15302 equivalent conicity at 3 mm; derived (railss.contact) "
                           "from S1002 on 60E1"), note
    # the file's note, kept after the derivation and marked as what it is
    assert note.endswith("; the file's note (for a value now derived) was: " + old)
    assert note.count(old) == 1
    assert vehicle.notes["c_g"].startswith("lateral gravitational stiffness")
    assert vehicle.notes["general"] == data["notes"]["general"]
    # written and read back: the same note, not the derivation twice
    again = railss.vehicle_from_dict(vehicle.to_dict(), "again.toml")
    assert dict(again.notes) == dict(vehicle.notes)
    # a written file of another pair: the new derivation, the file's note kept once
    changed = vehicle.to_dict()
    changed["contact"]["amplitude"] = 0.004
    other = railss.vehicle_from_dict(changed, "other.toml").notes["gamma"]
    assert other.startswith("EN 15302 equivalent conicity at 4 mm") and "3 mm" not in other
    assert other.endswith(old) and other.count("derived (railss.contact)") == 1
