"""Tests of railss.contact: profiles, contact geometry, EN 15302 conicity, Hertz, Kalker.

Expected values come from outside the code under test: closed forms (a cone on knife-edge
rails, Hertz's sphere on a plane), Kalker's published table, EN 15302's reference calculations
(tests/data, with their provenance in the file headers), and invariances (mirror symmetry).
"""

import csv
import functools
import json
import math
import re
import warnings
from pathlib import Path

import matplotlib.figure
import numpy as np
import pytest

import railss
from railss import cli
from railss.contact.parameters import gravitational_stiffness

DATA = Path(__file__).parent / "data"
R0 = 0.46
KNIFE_CROWN = 0.005  # the knife-edge rail's crown radius [m]
STEEL_E, STEEL_NU = 210e9, 0.3


@pytest.fixture(scope="module")
def s1002():
    """S1002 on 60E1 at 1:40, gauge 1435 mm, flange-back 1360 mm, every 0.1 mm to 10 mm."""
    y = np.round(np.arange(-0.010, 0.010 + 1e-9, 1e-4), 10)
    return railss.contact_geometry("S1002", "60E1", gauge=1.435, inclination="1:40",
                                   flange_back=1.360, r0=R0, y=y)


@functools.lru_cache(maxsize=None)
def cone_on_knife(taper, r0_right=None):
    """A cone on knife-edge rails (computed once per set-up; tests only read it)."""
    y = np.round(np.linspace(-0.035, 0.035, 351), 10)
    return railss.contact_geometry(f"cone 1:{round(1 / taper)}", "knife-edge", gauge=1.5,
                                   inclination=0, r0=R0, y=y, r0_right=r0_right)


# -- a cone on knife-edge rails: closed forms ----------------------------------------------
@pytest.mark.parametrize("taper", [1 / 40, 1 / 20])
def test_cone_on_knife_edge_rails_gives_the_closed_form_delta_r(taper):
    geometry = cone_on_knife(taper)
    e = geometry.e0
    low, high = geometry.y_flange
    assert 0.025 < high < 0.035 and -0.035 < low < -0.025, \
        f"the cone's flange (32 mm inside its taping line) not reached: {low}, {high}"
    tread = (geometry["y"] > low + 1e-3) & (geometry["y"] < high - 1e-3)  # clear of the flange knee
    y, dr = geometry["y"][tread], geometry["delta_r"][tread]
    # Rolling on the cone shifts each contact by r0 * roll, roll = delta_r / (2 e): the exact
    # linear result is Wickens' delta_r = 2 lambda y e / (e - r0 lambda); 2 lambda y is its
    # leading order, off by the factor r0 lambda / e.
    # (the built-in knife edge has a 5 mm crown: its contact moves R_c delta across it, which
    # adds R_c to r0 in the same formula)
    wickens = 2 * taper * y * e / (e - (R0 + KNIFE_CROWN) * taper)
    np.testing.assert_allclose(dr, wickens, rtol=0, atol=2e-7,
                               err_msg="delta_r is not 2 lambda y e / (e - r0 lambda)")
    np.testing.assert_allclose(dr, 2 * taper * y, rtol=0,
                               atol=1.2 * 2 * taper * 0.04 * R0 * taper / e,
                               err_msg="delta_r is not 2 lambda y to order r0 lambda / e")
    # roll and contact angles: delta_L - delta_R = 2 roll, roll = delta_r / (2 e)
    np.testing.assert_allclose(geometry["roll"][tread], dr / (2 * e), rtol=1e-3, atol=1e-8)
    np.testing.assert_allclose(geometry["angle_difference"][tread], 2 * geometry["roll"][tread],
                               rtol=1e-3, atol=1e-7)


@pytest.mark.parametrize("taper", [1 / 40, 1 / 20])
def test_cone_equivalent_conicity_is_its_taper_below_the_flange(taper):
    geometry = cone_on_knife(taper)
    e = geometry.e0
    amplitudes = np.array([0.5e-3, 2e-3, 5e-3, 10e-3, 20e-3])
    table = railss.equivalent_conicity(geometry, amplitudes)
    expected = taper * e / (e - (R0 + KNIFE_CROWN) * taper)  # Wickens; lambda to order r0 lambda / e
    np.testing.assert_allclose(table["conicity"], expected, rtol=2e-3)
    np.testing.assert_allclose(table["conicity"], taper, rtol=1.5 * R0 * taper / e)
    np.testing.assert_allclose(table["conicity_regression"], expected, rtol=2e-3)
    # Klingel's wavelength 2 pi sqrt(e r0 / lambda)
    np.testing.assert_allclose(table["wavelength"], 2 * np.pi * np.sqrt(e * R0 / expected),
                               rtol=2e-3)
    with pytest.warns(UserWarning, match="flange"):
        beyond = railss.equivalent_conicity(geometry, [0.035])
    assert np.isnan(beyond["conicity"][0]), "an amplitude onto the flange must give NaN"


def test_cone_gravitational_stiffnesses_are_the_textbook_ones():
    # REFERENCE/MODEL: cone on knife-edge rails, per wheelset with axle load W = 2 Q:
    # lateral W lambda / e (restoring), yaw -W lambda e (destabilising).
    taper, Q = 1 / 20, 50e3
    geometry = cone_on_knife(taper)
    e = geometry.e0
    conicity = railss.equivalent_conicity(geometry, [2e-3])
    c_g, c_gpsi, _ = gravitational_stiffness(geometry, conicity, Q, 2e-3)
    lam = conicity["conicity"][0]
    assert lam == pytest.approx(taper * e / (e - (R0 + KNIFE_CROWN) * taper), rel=2e-3)
    assert c_g == pytest.approx(2 * Q * lam / e, rel=5e-3)
    assert c_gpsi == pytest.approx(-2 * Q * math.atan(taper) * e, rel=1e-3)
    # the knife edge is far too sharp for Kalker's table: a clear error, not a number
    with pytest.raises(ValueError, match="outside Kalker's table"):
        railss.contact_parameters(Q=Q, amplitude=2e-3, geometry=geometry)


# -- EN 15302 reference calculations ---------------------------------------------------------
def _en15302():
    tables, refs = {}, {}
    with open(DATA / "en15302_delta_r.csv") as file:
        for row in csv.DictReader(line for line in file if not line.startswith("#")):
            tables.setdefault(row["case"], []).append((float(row["y_mm"]),
                                                       float(row["delta_r_mm"])))
    with open(DATA / "en15302_reference.csv") as file:
        for row in csv.DictReader(line for line in file if not line.startswith("#")):
            refs.setdefault(row["case"], []).append(
                [float(row[k]) for k in ("amplitude_mm", "conicity", "upper", "lower")])
    return {case: (np.array(tables[case]) * 1e-3, np.array(refs[case])) for case in tables}


EN15302 = _en15302()


@pytest.mark.parametrize("case", sorted(EN15302))
def test_en15302_reference_conicities_within_their_tolerance(case):
    # EN 15302 Annex E reference delta_r functions and Annex F tolerance band (provenance in
    # tests/data/en15302_*.csv): every tabulated amplitude the delta_r table reaches.
    table, reference = EN15302[case]
    amplitude, expected, upper, lower = reference.T
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = railss.equivalent_conicity((table[:, 0], table[:, 1]), amplitude * 1e-3)
    got = result["conicity"].to_numpy()
    reached = np.isfinite(got)
    assert reached.sum() >= 40, f"{case}: only {reached.sum()} amplitudes inside the table"
    assert np.all(got[reached] <= upper[reached] + 1e-9) and \
        np.all(got[reached] >= lower[reached] - 1e-9), \
        f"{case}: outside the band at {amplitude[reached][(got[reached] > upper[reached]) | (got[reached] < lower[reached])]} mm"
    # well inside: the reference itself to 0.01 (the band is +-0.05 at most)
    assert np.max(np.abs(got[reached] - expected[reached])) < 0.01
    # amplitudes beyond the tabulated delta_r are NaN with a warning, not extrapolated
    span = (table[-1, 0] - table[0, 0]) / 2
    assert np.all(~reached[amplitude * 1e-3 > span + 1e-9])
    if (~reached).any():
        assert any("NaN" in str(w.message) for w in caught)


def test_a_flat_band_of_delta_r_gives_the_standards_conicity_zero_inside_it():
    # EN 15302's E4 ("wheel I, rail A"): delta_r = 0 over +-1.7 mm; the reference is 0.000 up
    # to 1.7 mm: no restoring force, the wheelset runs straight (infinite wavelength)
    table, reference = EN15302["E4"]
    inside = reference[reference[:, 0] <= 1.7 + 1e-9]
    assert inside.shape[0] == 8 and np.all(inside[:, 1] == 0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = railss.equivalent_conicity((table[:, 0], table[:, 1]), inside[:, 0] * 1e-3)
    assert np.all(result["conicity"] == 0) and np.all(result["conicity_regression"] == 0)
    # a built table: a band of half-width b centred at y0, a cone 2 lambda (y - edge) beyond;
    # outside the band the oscillation is two half sines and two straight runs:
    # gamma_e = lambda (pi / (pi + 2 b / (a - b)))^2
    lam, b, y0 = 0.15, 2e-3, 0.5e-3
    y = np.round(np.arange(-12e-3, 12e-3 + 1e-9, 1e-4), 10)
    dr = 2 * lam * np.sign(y - y0) * np.maximum(np.abs(y - y0) - b, 0)
    amplitudes = np.array([0.5e-3, 1.5e-3, 2e-3, 3e-3, 4e-3, 6e-3])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        built = railss.equivalent_conicity((y, dr), amplitudes)
    got = built["conicity"].to_numpy()
    assert np.all(got[:3] == 0) and np.all(built["conicity_regression"].to_numpy()[:3] == 0)
    np.testing.assert_allclose(built["centre"], y0, atol=1e-9)
    a = amplitudes[3:]
    np.testing.assert_allclose(got[3:], lam * (math.pi / (math.pi + 2 * b / (a - b))) ** 2,
                               rtol=2e-3)


# -- the S1002 / 60E1 pair: symmetry and asymmetry -------------------------------------------
def test_symmetric_profiles_give_an_odd_delta_r(s1002):
    flipped = s1002.table.iloc[::-1].reset_index(drop=True)
    np.testing.assert_allclose(s1002["y"], -flipped["y"], atol=1e-15)
    np.testing.assert_allclose(s1002["delta_r"], -flipped["delta_r"], atol=1e-9)
    np.testing.assert_allclose(s1002["roll"], -flipped["roll"], atol=1e-9)
    np.testing.assert_allclose(s1002["angle_left"], flipped["angle_right"], atol=1e-7)
    assert s1002["delta_r"].is_monotonic_increasing, "delta_r must rise with y up to the flange"
    low, high = s1002.y_flange
    assert high == pytest.approx(-low) and 0.004 < high < 0.009


def test_mirrored_pairs_give_the_mirrored_table():
    # swapping the left and right wheels mirrors the track: delta_r2(y) = -delta_r1(-y)
    y = np.round(np.arange(-0.006, 0.006 + 1e-9, 5e-4), 10)
    one = railss.contact_geometry("S1002", "60E1", y=y, wheel_right="cone 1:40",
                                  r0_right=0.459)
    two = railss.contact_geometry("cone 1:40", "60E1", y=y, wheel_right="S1002", r0=0.459,
                                  r0_right=R0)
    np.testing.assert_allclose(two["delta_r"], -one["delta_r"].to_numpy()[::-1], atol=1e-9)
    assert abs(one["delta_r"].iloc[y.size // 2]) > 5e-4, "unequal radii must offset delta_r(0)"


def test_unequal_diameters_on_a_cone_offset_delta_r_and_the_centre():
    # cone, radii r0 + d and r0: delta_r = (d + 2 lambda y) e / (e - r0 lambda), zero at
    # y = -d / (2 lambda): the kinematic oscillation is centred there (EN 15302's E5-E8)
    taper, d = 1 / 40, 2e-4
    geometry = cone_on_knife(taper, r0_right=R0 - d)
    e = geometry.e0
    tread = geometry["y"].abs() < 0.02
    expected = (d + 2 * taper * geometry["y"][tread]) * e / (e - (R0 + KNIFE_CROWN) * taper)
    np.testing.assert_allclose(geometry["delta_r"][tread], expected, atol=1e-6)
    table = railss.equivalent_conicity(geometry, [1e-3, 5e-3])
    np.testing.assert_allclose(table["centre"], -d / (2 * taper), atol=2e-5)
    np.testing.assert_allclose(table["conicity"], taper * e / (e - (R0 + KNIFE_CROWN) * taper),
                               rtol=2e-3)


def test_unequal_diameters_shift_the_oscillation_centre(s1002):
    y = s1002["y"].to_numpy()
    smaller = railss.contact_geometry("S1002", "60E1", y=y, r0_right=R0 - 0.001)
    assert smaller["delta_r"].iloc[y.size // 2] > 0.001, "the larger left wheel, and more"
    table = railss.equivalent_conicity(smaller, [1e-3, 2e-3])
    assert np.all(table["centre"] < 0), "a larger left wheel centres the wheelset to the right"
    symmetric = railss.equivalent_conicity(s1002, [1e-3, 2e-3])
    assert np.all(symmetric["centre"].abs() < 1e-9)


# -- Hertz and Kalker -------------------------------------------------------------------------
def test_hertz_sphere_on_plane_is_the_classical_circle():
    R, Q = 0.05, 1000.0
    a, b = railss.hertz_ellipse(Q, 1 / (2 * R), 1 / (2 * R), STEEL_E, STEEL_NU)
    e_star = STEEL_E / (2 * (1 - STEEL_NU ** 2))
    assert a == pytest.approx(b, rel=1e-12)
    assert a == pytest.approx((3 * Q * R / (4 * e_star)) ** (1 / 3), rel=1e-10)
    # nearly equal curvatures approach the circle continuously
    a2, b2 = railss.hertz_ellipse(Q, 1 / (2 * R), 1.0001 / (2 * R))
    assert a2 == pytest.approx(a, rel=1e-3) and b2 < a2


@pytest.mark.parametrize("A, B", [(1.087, 4.96), (5.0, 1.0), (2.0, 2.0)])
def test_hertz_semi_axes_scale_as_the_cube_root_of_the_load(A, B):
    a1, b1 = railss.hertz_ellipse(1e4, A, B)
    a8, b8 = railss.hertz_ellipse(8e4, A, B)
    assert a8 / a1 == pytest.approx(2.0, rel=1e-10) and b8 / b1 == pytest.approx(2.0, rel=1e-10)
    # the ellipse is longer along the direction of the smaller curvature sum, with Johnson's
    # approximation a/b ~ (B/A)^(2/3) (Contact Mechanics, section 4.2; good to a few per cent)
    assert (a1 >= b1) == (A <= B)
    assert a1 / b1 == pytest.approx((B / A) ** (2 / 3), rel=0.03)


@pytest.mark.parametrize("a_over_b, nu, expected", [
    # docs/contact.md "Into the model" (Kalker's table)
    (1.0, 0.0, (3.40, 3.40, 1.33)), (1.0, 0.25, (4.12, 3.67, 1.47)),
    (1.0, 0.5, (5.20, 3.98, 1.63)), (0.5, 0.25, (3.62, 3.01, 0.929)),
    # Kalker 1990 Table E.3, the b/a half
    (2.0, 0.25, (5.10, 4.90, 2.62)), (10.0, 0.5, (12.9, 16.0, 18.0)), (0.1, 0.0, (2.51, 2.51, 0.334)),
])
def test_kalker_coefficients_reproduce_the_table(a_over_b, nu, expected):
    C11, C22, C23, _ = railss.kalker_coefficients(a_over_b, nu)
    assert (C11, C22, C23) == pytest.approx(expected, abs=1e-12)


def test_kalker_interpolation_lies_between_its_neighbours():
    low = np.array(railss.kalker_coefficients(0.5, 0.3))
    high = np.array(railss.kalker_coefficients(0.6, 0.3))
    mid = np.array(railss.kalker_coefficients(0.55, 0.3))
    assert np.all((mid - low) * (high - mid) >= 0)
    with pytest.raises(ValueError, match="outside Kalker's table"):
        railss.kalker_coefficients(0.05, 0.3)
    with pytest.raises(ValueError, match="Poisson"):
        railss.kalker_coefficients(1.0, 0.6)


def test_creep_coefficients_scale_as_load_to_two_thirds():
    one = railss.creep_coefficients(5e4, 1.087, 4.96)
    eight = railss.creep_coefficients(4e5, 1.087, 4.96)
    for key in ("f11", "f22"):
        assert eight[key] / one[key] == pytest.approx(4.0, rel=1e-10), key
    assert eight["f23"] / one["f23"] == pytest.approx(8.0, rel=1e-10)  # (ab)^(3/2) ~ Q
    G = STEEL_E / (2 * (1 + STEEL_NU))
    assert one["f11"] == pytest.approx(G * one["a"] * one["b"] * one["C11"], rel=1e-12)


# -- into the model ---------------------------------------------------------------------------
MANCHESTER_Q = (32000 + 2 * 2615 + 4 * 1813) * 9.81 / 8


def test_contact_parameters_are_vehicle_keys(s1002):
    keys, info = railss.contact_parameters(Q=MANCHESTER_Q, amplitude=3e-3, geometry=s1002,
                                           details=True)
    assert set(keys) == {"gamma", "c_g", "c_gpsi", "chi_x", "chi_y", "chi_s", "chi_z"}
    assert 0.1 < keys["gamma"] < 0.3 and keys["c_g"] > 0 and keys["c_gpsi"] < 0
    assert 100 < keys["chi_x"] < 250 and 100 < keys["chi_y"] < 250  # the seed's chi ~ 190
    # the new S1002 tread is hollow against the R300 crown: nearly conformal laterally
    assert info["B"] < info["A"] and info["b"] > info["a"]
    G = STEEL_E / (2 * (1 + STEEL_NU))
    assert keys["chi_y"] == pytest.approx(G * info["a"] * info["b"] * info["C22"] / MANCHESTER_Q,
                                          rel=0.02)  # Q / cos(delta) loads the ellipse
    vehicle = railss.load_vehicle("seed")
    known = {k: v for k, v in keys.items() if k in railss.vehicle.PARAMETER_UNITS}
    changed = vehicle.replace(**known)
    assert changed.gamma == keys["gamma"] and changed.chi_x == keys["chi_x"]


def test_a_vehicle_file_may_name_its_profiles(tmp_path):
    data = railss.load_vehicle("seed").to_dict()
    for key in ("chi_x", "chi_y", "chi_s", "chi_z", "c_g"):
        del data["contact"][key]
    del data["wheelset"]["gamma"]
    data["contact"].update(wheel="S1002", rail="60E1", inclination="1:40", gauge=1.435,
                           flange_back=1.36, amplitude=0.003)
    data["notes"] = {"general": "profiles"}
    path = tmp_path / "profiled.toml"
    import tomli_w
    path.write_bytes(tomli_w.dumps(data).encode())
    vehicle = railss.load_vehicle(path)
    expected = railss.contact_parameters(Q=vehicle.Q, r0=vehicle.r0, amplitude=0.003)
    assert vehicle.gamma == pytest.approx(expected["gamma"], rel=1e-12)
    assert vehicle.chi_y == pytest.approx(expected["chi_y"], rel=1e-12)
    assert "derived" in vehicle.notes["gamma"] and "S1002" in vehicle.notes["chi_x"]
    # a key both given and derived is an error, not a silent choice
    data["wheelset"]["gamma"] = 0.1
    path.write_bytes(tomli_w.dumps(data).encode())
    with pytest.raises(railss.VehicleError, match="gamma given and also derived"):
        railss.load_vehicle(path)


def test_critical_speed_versus_amplitude_uses_the_conicity_of_each_amplitude():
    # a frame of the conicity's columns will do (here with a second, different conicity)
    table = railss.equivalent_conicity(cone_on_knife(1 / 40), [1e-3, 5e-3]).to_pandas()
    table.loc[1, "conicity"] = 0.1
    result = railss.critical_speed_amplitude("seed", table)
    for gamma, speed in zip(result["conicity"], result["critical_speed"]):
        direct = railss.critical_speed(railss.load_vehicle("seed").replace(gamma=gamma))
        assert speed == pytest.approx(direct.speed, abs=1e-9)
    assert result["critical_speed"][1] < result["critical_speed"][0], "more conicity, lower speed"
    figure = railss.critical_speed_amplitude_plot(result)
    assert isinstance(figure, matplotlib.figure.Figure)
    assert "speed" in figure.axes[0].get_xlabel() and "amplitude" in figure.axes[0].get_ylabel()


def test_plots_have_labels(s1002):
    figure = s1002.plot()
    assert isinstance(figure, matplotlib.figure.Figure)
    assert len(figure.axes) == 3 and "[mm]" in figure.axes[0].get_ylabel()
    assert figure.axes[0].get_title() == ("S1002 / 60E1 1:40, gauge 1435 mm, flange-back "
                                          "1360 mm")
    assert all(ax.get_ylabel() for ax in figure.axes) and figure.axes[2].get_xlabel()
    table = railss.equivalent_conicity(s1002, [2e-3, 4e-3])
    figure = table.plot()
    assert isinstance(figure, matplotlib.figure.Figure)
    assert "amplitude [mm]" in figure.axes[0].get_xlabel()
    assert "conicity" in figure.axes[0].get_ylabel() and "S1002 / 60E1" in \
        figure.axes[0].get_title()
    assert len(figure.axes[0].get_legend().get_texts()) == 2
    figure = railss.wheel_profile("S1002").plot()
    assert isinstance(figure, matplotlib.figure.Figure)
    assert figure.axes[0].get_xlabel() and figure.axes[0].get_ylabel() == "height [mm]"
    assert [t.get_text() for t in figure.axes[0].get_legend().get_texts()] == [
        "S1002 (wheel)"]


def test_the_geometry_plot_takes_ax(s1002):
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1)
    assert s1002.plot(ax=axes) is fig
    assert all(ax.lines for ax in axes) and axes[2].get_xlabel()
    fig, ax = plt.subplots()
    assert railss.contact_geometry_plot(s1002, ax=ax) is fig  # one Axes: delta_r alone
    assert len(ax.lines) >= 1 and "rolling-radius" in ax.get_ylabel() and ax.get_xlabel()
    with pytest.raises(ValueError, match="3 panels"):
        railss.contact_geometry_plot(s1002, ax=axes[:2])
    plt.close("all")


def test_each_result_stands_alone_as_a_frame(s1002):
    frame = s1002.to_pandas()
    assert not frame.attrs and len(frame) == len(s1002)
    assert list(frame.columns[:len(s1002.table.columns)]) == list(s1002.table.columns)
    assert frame["wheel"].eq("S1002").all() and frame["rail"].eq("60E1").all()
    assert frame["wheel_profile_right"].eq("S1002").all()
    assert frame["gauge"].eq(1.435).all() and frame["inclination"].eq(1 / 40).all()
    assert frame["e0"].eq(s1002.e0).all() and frame["r0"].eq(R0).all()
    assert (frame["y_flange_low"].iloc[0], frame["y_flange_high"].iloc[0]) == s1002.y_flange
    # the contact positions keep their columns (not overwritten by the profile names)
    np.testing.assert_array_equal(frame["wheel_right"], s1002["wheel_right"])
    frame.loc[0, "delta_r"] = 1.0  # a new frame: the result is unchanged
    assert s1002["delta_r"].iloc[0] != 1.0
    conicity = railss.equivalent_conicity(s1002, [2e-3, 4e-3])
    frame = conicity.to_pandas()
    assert not frame.attrs and len(frame) == len(conicity) == 2
    assert frame["wheel"].eq("S1002").all() and frame["flange_back"].eq(1.360).all()
    assert conicity.method == "EN 15302" and conicity.y_range == s1002.y_flange
    tabulated = railss.equivalent_conicity((s1002["y"], s1002["delta_r"]), [2e-3])
    assert tabulated.wheel is None and "wheel" not in tabulated.to_pandas().columns
    profile = railss.wheel_profile("S1002").to_pandas()
    assert list(profile.columns) == ["y", "z", "name", "kind", "inner_face"]
    assert profile["inner_face"].eq(-0.070).all() and not profile.attrs
    assert "inner_face" not in railss.rail_profile("60E1").to_pandas().columns
    with pytest.raises(TypeError, match="ContactGeometry"):
        railss.contact_parameters(Q=MANCHESTER_Q, geometry=s1002.to_pandas())


def drawn(figure):
    """What a figure shows: per axes its title, labels, legend texts and line data."""
    out = []
    for ax in figure.axes:
        legend = ax.get_legend()
        out.append((ax.get_title(), ax.get_xlabel(), ax.get_ylabel(),
                    [t.get_text() for t in legend.get_texts()] if legend else [],
                    [np.asarray(line.get_xydata(), dtype=float) for line in ax.lines]))
    return out


def assert_same_drawing(one, two):
    for a, b in zip(drawn(one), drawn(two), strict=True):
        assert a[:4] == b[:4]
        for x, y in zip(a[4], b[4], strict=True):
            np.testing.assert_array_equal(x, y)


def test_a_csv_round_trip_plots_and_computes_as_the_result(s1002, tmp_path):
    import pandas as pd

    def back(frame):  # profile names as text: pandas reads "60E1" as the number 600
        frame.to_csv(tmp_path / "result.csv", index=False)
        names = {"wheel", "rail", "wheel_profile_right", "rail_profile_right", "name"}
        return pd.read_csv(tmp_path / "result.csv",
                           dtype=dict.fromkeys(names & set(frame.columns), str))

    geometry = back(s1002.to_pandas())
    assert_same_drawing(s1002.plot(), railss.contact_geometry_plot(geometry))
    # the conicity of the frame read back is the result's, its flange limits and wavelength too
    amplitudes = [2e-3, 4e-3, 6e-3, 8e-3]
    with pytest.warns(UserWarning):
        direct = railss.equivalent_conicity(s1002, amplitudes)
    with pytest.warns(UserWarning):
        again = railss.equivalent_conicity(geometry, amplitudes)
    pd.testing.assert_frame_equal(again.to_pandas(), direct.to_pandas())
    assert again.y_range == direct.y_range
    assert_same_drawing(direct.plot(), railss.equivalent_conicity_plot(back(direct.to_pandas())))
    wheel = railss.wheel_profile("S1002")
    assert_same_drawing(wheel.plot(), railss.profile_plot(back(wheel.to_pandas())))
    import matplotlib.pyplot as plt

    plt.close("all")


# -- bad input ---------------------------------------------------------------------------------
def test_a_wheel_that_never_touches_the_rail_is_an_error():
    with pytest.raises(ValueError, match="never touches"):
        railss.contact_geometry("S1002", "60E1", gauge=1.60, flange_back=1.36,
                                y=np.array([0.0]))


def test_a_flange_back_that_puts_the_flange_on_the_rail_is_an_error():
    with pytest.raises(ValueError, match="flange on the rail"):
        railss.contact_geometry("S1002", "60E1", gauge=1.435, flange_back=1.42,
                                y=np.array([0.0]))


@pytest.mark.parametrize("kwargs", [{"gauge": 1435}, {"flange_back": 1360}, {"r0": 460}])
def test_millimetres_where_metres_are_asked_is_an_error(kwargs):
    with pytest.raises(ValueError, match="millimetres"):
        railss.contact_geometry("S1002", "60E1", y=np.array([0.0]), **kwargs)


def test_metres_where_the_cli_asks_millimetres_is_an_error(capsys):
    assert cli.main(["conicity", "--gauge", "1.435"]) == 1
    assert "1.435 looks like metres: give 1435 mm" in capsys.readouterr().err


def test_cli_conicity_json(capsys, s1002):
    assert cli.main(["conicity", "--amplitudes", "2,3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [row["amplitude_mm"] for row in out["table"]] == [2.0, 3.0]
    # the CLI's finer default grid (0.02 mm) against the fixture's 0.1 mm
    direct = railss.equivalent_conicity(s1002, [3e-3])
    assert out["table"][1]["conicity"] == pytest.approx(direct["conicity"][0], rel=1e-2)


def _write(path, lines):
    path.write_text("\n".join(lines) + "\n")
    return path


@pytest.mark.parametrize("lines, message", [
    (["y,z", "0,0", "2,1", "1,2", "3,3", "4,4"], r"not sorted: 1 mm at line 4"),
    (["0,0", "1,1", "1,2", "3,3", "4,4"], r"duplicated lateral position 1 mm at line 3"),
    (["0,0", "1,nan", "2,2", "3,3", "4,4"], r"non-finite height nan at line 2"),
    (["0,0", "1,1", "2,2"], r"too short: a profile needs at least 5 points, got 3"),
    (["0,0", "1,1,1"], r"line 2: expected 2 columns"),
])
def test_profile_csv_errors_name_the_line(tmp_path, lines, message):
    with pytest.raises(ValueError, match=message):
        railss.read_profile_csv(_write(tmp_path / "p.csv", lines), "rail")


def test_a_binary_profile_file_is_a_clear_error(tmp_path):
    path = tmp_path / "scan.bin"
    path.write_bytes(b"\x00\x01\x02PROF\x00" * 20)
    with pytest.raises(ValueError, match=r"scan\.bin: not a text CSV file"):
        railss.wheel_profile(path)


def test_a_csv_profile_gives_the_built_in_geometry(tmp_path):
    built = railss.wheel_profile("S1002")
    step = slice(None, None, 4)  # every 0.2 mm, as a measuring device might write it
    lines = ["# S1002 in mm", "y,z"] + [f"{y * 1e3:.4f},{z * 1e3:.6f}"
                                       for y, z in zip(built.y[step], built.z[step])]
    measured = railss.wheel_profile(_write(tmp_path / "s1002.csv", lines))
    y = np.round(np.arange(-0.004, 0.004 + 1e-9, 1e-3), 10)
    one = railss.contact_geometry(built, "60E1", y=y)
    two = railss.contact_geometry(measured, "60E1", y=y)
    np.testing.assert_allclose(two["delta_r"], one["delta_r"], atol=2e-6)


def test_unknown_profile_names_suggest_the_closest():
    with pytest.raises(ValueError, match="did you mean '60E1'"):
        railss.rail_profile("60E")


@pytest.mark.parametrize("name, width", [("60E1", 72.0), ("54E1", 70.0)])
def test_rail_heads_have_their_nominal_width(name, width):
    # EN 13674-1 head widths (72 mm for 60E1, 70 mm for 54E1), here at the gauge depth
    # (14 mm below the top): a check of the arcs' construction from their widths and radii
    rail = railss.rail_profile(name)
    field = rail.y > 0
    half = np.interp(0.014, -rail.z[field], rail.y[field])
    assert 2 * half * 1e3 == pytest.approx(width, abs=0.3)
    assert rail.height(0.0) == pytest.approx(0.0, abs=1e-12)
    assert rail.second_derivative(0.0) == pytest.approx(-1 / 0.300, rel=1e-3)  # the R300 crown
    geometry = railss.contact_geometry("S1002", rail, y=np.array([-0.003, 0.0, 0.003]))
    assert geometry["delta_r"].iloc[2] > 0 > geometry["delta_r"].iloc[0]


# -- a vehicle file's wheel/rail pair: kept on the Vehicle, written back --------------------
def test_the_preset_remembers_its_pair_and_a_file_round_trip_re_derives_it(tmp_path):
    vehicle = railss.load_vehicle("manchester")
    assert dict(vehicle.contact_pair) == {
        "wheel": "S1002", "rail": "60E1", "inclination": "1:40", "gauge": 1.435,
        "flange_back": 1.360, "amplitude": 0.003, "E": STEEL_E, "nu": STEEL_NU}
    with pytest.raises(TypeError):
        vehicle.contact_pair["gauge"] = 1.0  # read-only
    written = vehicle.to_dict()
    assert not set(railss.vehicle.CONTACT_DERIVED) & (set(written["contact"]) | set(written["wheelset"]))
    assert written["contact"]["wheel"] == "S1002"
    vehicle.to_toml(tmp_path / "m.toml")
    back = railss.load_vehicle(tmp_path / "m.toml")
    for key, value in vehicle.parameters().items():  # bit for bit, every key re-derived
        assert getattr(back, key) == value and math.copysign(1, getattr(back, key)) \
            == math.copysign(1, value), key
    assert dict(back.contact_pair) == dict(vehicle.contact_pair)
    assert dict(back.notes) == dict(vehicle.notes)


def test_replace_drops_the_pair_when_the_derived_values_no_longer_come_from_it(tmp_path):
    vehicle = railss.load_vehicle("manchester")
    for key in railss.vehicle.CONTACT_DERIVED + ("Q", "r0"):
        changed = vehicle.replace(**{key: getattr(vehicle, key) * 1.1})
        assert not changed.contact_pair, key
        if key in railss.vehicle.CONTACT_DERIVED:  # its note of the derivation no longer holds
            assert key not in changed.notes and "chi_y" in changed.notes or key == "chi_y"
    # other keys leave the pair (they are not inputs of the derivation)
    for key, value in (("name", "other"), ("k_px", 2e7), ("e", 0.753)):
        assert dict(vehicle.replace(**{key: value}).contact_pair) == dict(vehicle.contact_pair)
    # the pair is not the vehicle's value: a copy with the numbers written out is equal
    numbers = vehicle.replace(gamma=vehicle.gamma * 2, notes=vehicle.notes).replace(
        gamma=vehicle.gamma)  # notes given: kept as given
    assert not numbers.contact_pair and numbers.notes == vehicle.notes
    assert numbers == vehicle and hash(numbers) == hash(vehicle)
    assert "gamma" in numbers.to_dict()["wheelset"] and "wheel" not in numbers.to_dict()["contact"]
    numbers.to_toml(tmp_path / "numbers.toml")  # without the pair: the numbers, as before
    assert railss.load_vehicle(tmp_path / "numbers.toml") == vehicle
    assert not railss.load_vehicle("seed").contact_pair


@pytest.mark.parametrize("call, name", [
    (lambda: railss.contact_parameters(Q=True), "wheel load Q"),
    (lambda: railss.contact_parameters(Q=8e4, amplitude=True), "amplitude"),
    (lambda: railss.contact_geometry("S1002", "60E1", gauge=True), "gauge"),
    (lambda: railss.contact_geometry("S1002", "60E1", inclination=False), "inclination"),
    (lambda: railss.contact_geometry("S1002", "60E1", y=[0.0, True]), "y"),
    (lambda: railss.equivalent_conicity(cone_on_knife(1 / 40), [True]), "amplitudes"),
    (lambda: railss.hertz_ellipse(True, 1.0, 2.0), "normal load Q"),
    (lambda: railss.kalker_coefficients(True), "a/b"),
    (lambda: railss.creep_coefficients(5e4, 1.0, 2.0, nu=False), "Poisson's ratio nu"),
])
def test_contact_numbers_refuse_bools(call, name):
    # numpy would compute with True as 1 (a wheel load of 1 N); the Vehicle refuses it too
    with pytest.raises(ValueError, match=f"^{re.escape(name)}.* must be .*numbers?"):
        call()


# -- issue 17: sizes, units, messages ------------------------------------------------------------
def _peak(call):
    """(result, peak bytes traced while ``call()`` ran)."""
    import tracemalloc

    tracemalloc.start()
    try:
        result = call()
        return result, tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


def test_a_contact_geometry_too_large_is_refused_before_allocating():
    # issue 17 item 5: two million positions grew to 21.8 GB; refused, having allocated
    # little more than the positions themselves (16 MB)
    y = np.linspace(-0.01, 0.01, 2_000_000)
    with pytest.raises(ValueError, match=r"the contact geometry would need about .* GB "
                                         r"\(for 2e\+06 lateral positions\)"):
        _peak(lambda: railss.contact_geometry("S1002", "60E1", y=y))
    _, peak = _peak(lambda: pytest.raises(ValueError, railss.contact_geometry, "S1002",
                                          "60E1", y=y))
    assert peak < 80e6


def test_the_contact_geometry_size_estimate_is_the_memory_it_takes(monkeypatch):
    # the estimate is honest: a limit 30 % above the measured peak lets it run, 30 % below
    # refuses it
    y = np.linspace(-0.01, 0.01, 4000)
    _, peak = _peak(lambda: railss.contact_geometry("S1002", "60E1", y=y))
    monkeypatch.setenv("RAILSS_MAX_MEMORY", f"{peak * 1.3:.0f}")
    railss.contact_geometry("S1002", "60E1", y=y)
    monkeypatch.setenv("RAILSS_MAX_MEMORY", f"{peak * 0.7:.0f}")
    with pytest.raises(ValueError, match="would need about"):
        railss.contact_geometry("S1002", "60E1", y=y)


def test_the_equivalent_conicity_refuses_sizes_before_allocating(monkeypatch, s1002):
    # issue 17 items 9 and 12: n_nodes of 10**9 (scipy's nodes take O(n^2) time) and more
    # amplitudes x nodes than the memory limit are refused at once, naming the limit
    with pytest.raises(ValueError, match=r"n_nodes must be 2 to 4096, got 1000000000"):
        railss.equivalent_conicity(s1002, [3e-3], n_nodes=10 ** 9)
    with pytest.raises(ValueError, match=r"n_nodes must be 2 to 4096, got 5000"):
        railss.equivalent_conicity(s1002, [3e-3], n_nodes=5000)
    for bad in (2.7, 0, 1, True, "256"):
        with pytest.raises(ValueError, match=r"n_nodes must be an integer >= 2"):
            railss.equivalent_conicity(s1002, [3e-3], n_nodes=bad)
    assert railss.equivalent_conicity(s1002, [3e-3], n_nodes=3.0)["conicity"][0] > 0
    monkeypatch.setenv("RAILSS_MAX_MEMORY", "1e6")
    with pytest.raises(ValueError, match=r"the equivalent conicity would need about 12.\d MB "
                                         r"\(for 256000 amplitudes x nodes\)"):
        railss.equivalent_conicity(s1002, np.linspace(1e-3, 5e-3, 1000))


def test_cli_conicity_refuses_too_many_amplitudes(monkeypatch, capsys):
    # issue 17 item 9: the range's own guard allows 10000 values, the conicity's memory not
    monkeypatch.setenv("RAILSS_MAX_MEMORY", "5e7")  # the geometry's 26 MB pass
    assert cli.main(["conicity", "--amplitudes", "1:8:10000"]) == 1
    err = capsys.readouterr().err
    assert "the equivalent conicity would need about" in err and err.count("\n") == 1


@pytest.mark.parametrize("call, name", [
    (lambda: railss.hertz_ellipse("1e4", 1.0, 3.0), "normal load Q"),
    (lambda: railss.hertz_ellipse(1e4, "1", 3.0), "curvature sum A"),
    (lambda: railss.kalker_coefficients("1"), "a/b"),
    (lambda: railss.contact_geometry("S1002", "60E1", gauge="1.435"), "gauge"),
    (lambda: railss.contact_geometry("S1002", "60E1", y=["0.001"]), "y"),
    (lambda: railss.equivalent_conicity(cone_on_knife(1 / 40), "0.003"), "amplitudes"),
    (lambda: railss.contact_parameters(Q=8e4, r0="0.46"), "r0"),
    (lambda: railss.contact.Profile("w", "wheel", np.linspace(-0.07, 0.06, 50),
                                    ["0.001"] * 50), "w: heights z"),
    (lambda: railss.contact.Profile("w", "wheel", np.linspace(-0.07, 0.06, 50),
                                    [True] * 50), "w: heights z"),
    (lambda: railss.equivalent_conicity(
        cone_on_knife(1 / 40).to_pandas().astype({"delta_r": str}), [3e-3]),
     "geometry column delta_r"),
])
def test_contact_numbers_refuse_numeric_strings(call, name):
    # issue 17 item 11: a numeric string or a bool is no number (a Profile's points and a
    # frame's columns included: numpy converted them)
    with pytest.raises(ValueError, match=f"^{re.escape(name)}.* must be .*numbers?"):
        call()


@pytest.mark.parametrize("argv, says, never", [
    (["--gauge", "0"], "--gauge 0 mm must be positive (expected 500 mm to 2500 mm)", "metres"),
    (["--gauge", "-1435"], "--gauge -1435 mm must be positive", "metres"),
    (["--gauge", "1e9"], "--gauge 1e+09 mm is implausibly large (expected 500 mm to 2500 mm)",
     "metres"),
    (["--gauge", "nan"], "--gauge must be a finite length [mm], got nan", "metres"),
    (["--gauge", "inf"], "--gauge must be a finite length [mm], got inf", "metres"),
    (["--r0", "0.46"], "--r0 0.46 mm is implausibly small (expected 100 mm to 1500 mm); 0.46 "
                       "looks like metres: give 460 mm", "1435"),
    (["--flange-back", "1.36"], "--flange-back 1.36 mm is implausibly small", "1435"),
    (["--gauge", "1000"], "gauge 1000 mm must exceed flange_back 1360 mm", "metres"),
    (["--amplitudes", "1e9"], "amplitude 1e+09 mm is implausibly large (expected up to 100 mm)",
     "metres"),
    (["--amplitudes", "3,0"], "amplitude 0 mm must be positive", "metres"),
])
def test_cli_conicity_says_what_is_wrong_in_millimetres(capsys, argv, says, never):
    # issue 17 item 19: what is wrong with the value, in the millimetres of the command line;
    # a unit mix-up only where the value looks like one
    assert cli.main(["conicity", *argv]) == 1
    err = capsys.readouterr().err
    assert says in err and never not in err and err.count("\n") == 1, err


@pytest.mark.parametrize("kwargs, says", [
    ({"gauge": 1435}, "gauge 1435 m is implausibly large (expected 0.5 m to 2.5 m); 1435 looks "
                      "like millimetres: give 1.435 m"),
    ({"gauge": 1e9}, "gauge 1e+09 m is implausibly large (expected 0.5 m to 2.5 m)$"),
    ({"gauge": -1.435}, "gauge -1.435 m must be positive"),
    ({"r0": 0.0}, "r0 0 m must be positive"),
    ({"r0": math.nan}, r"r0 must be a finite length \[m\], got nan"),
    ({"y": [0.0, 5.0]}, "lateral displacements: y 5 m is out of range .*give 0.005 m"),
])
def test_contact_geometry_says_what_is_wrong_in_metres(kwargs, says):
    # issue 17 item 19, the Python API in metres
    with pytest.raises(ValueError, match=says.replace("(", r"\(").replace(")", r"\)")
                       .replace("+", r"\+")):
        railss.contact_geometry("S1002", "60E1", **kwargs)


def test_a_profile_file_in_metres_or_with_a_huge_value_says_so(tmp_path):
    # issue 17 items 19 and 20: a wheel CSV in metres was "the flange on the rail", gauge and
    # flange_back "both in metres"; one 1e300 height too
    built = railss.wheel_profile("S1002")
    rows = [f"{y:.6f},{z:.6f}" for y, z in zip(built.y[::20], built.z[::20])]  # metres
    metres = _write(tmp_path / "metres.csv", rows)
    with pytest.raises(ValueError, match=r"metres\.csv: the lateral positions span only 0\.13 "
                                         r"mm .*the file looks like metres"):
        railss.contact_geometry(metres, "60E1")
    millimetres = [f"{y * 1e3:.4f},{z * 1e3:.4f}" for y, z in zip(built.y[::20], built.z[::20])]
    millimetres[40] = millimetres[40].split(",")[0] + ",1e300"
    huge = _write(tmp_path / "huge.csv", millimetres)
    with pytest.raises(ValueError, match=r"huge\.csv: height 1e\+300 mm at line 41 is "
                                         r"implausible for a wheel profile"):
        railss.contact_geometry(huge, "60E1")
    with pytest.raises(ValueError, match=r"the values look like millimetres: a Profile takes metres"):
        railss.contact.Profile("mm", "wheel", built.y * 1e3, built.z * 1e3)


def _noisy_cone(tmp_path, step, seed=0):
    """A measured-looking wheel: the 1:40 cone every ``step`` points (0.05 mm each) with 0.05
    mm of noise, as a CSV file."""
    cone = railss.wheel_profile("cone 1:40")
    y, z = cone.y[::step] * 1e3, cone.z[::step] * 1e3
    z = z + np.random.default_rng(seed).normal(0.0, 0.05, z.size)
    return _write(tmp_path / f"noisy_{step}.csv", [f"{a:.4f},{b:.4f}" for a, b in zip(y, z)])


def test_the_flange_root_of_a_noisy_wheel_is_its_flange(tmp_path):
    # issue 17 item 20: one steep noise point became the flange root, and the centred
    # wheelset was "on the flange" at 0 degrees; the flange is steep over a length
    for step in (1, 2):
        wheel = railss.wheel_profile(_noisy_cone(tmp_path, step))
        assert wheel.flange_root == pytest.approx(-0.032, abs=6e-4), step
    # the built-in profiles keep their flange roots
    assert railss.wheel_profile("S1002").flange_root == pytest.approx(-0.03545, abs=1e-12)
    assert railss.wheel_profile("cone 1:20").flange_root == pytest.approx(-0.032, abs=1e-12)
    for step in (4, 10):
        wheel = railss.wheel_profile(_noisy_cone(tmp_path, step))
        assert wheel.flange_root == pytest.approx(-0.032, abs=6e-4), step
    geometry = railss.contact_geometry(_noisy_cone(tmp_path, 10), "60E1")  # every 0.5 mm
    assert geometry.y_flange[1] > 3e-3


def test_a_rough_profile_is_said_to_be_rough(tmp_path):
    # noise finer than the 0.5 mm search grid makes the gaps jump: said, not "the wheels do
    # not touch both rails"
    with pytest.raises(ValueError, match=r"jumps by about .* micrometres .* rough on a scale "
                                         r"below the 0.5 mm search grid"):
        railss.contact_geometry(_noisy_cone(tmp_path, 1), "60E1")


def test_amplitudes_below_what_the_table_resolves_are_refused(capsys):
    # issue 17 item 20: amplitudes of 0.001 mm gave NaN "beyond the table"
    geometry = cone_on_knife(1 / 40)
    with pytest.raises(ValueError, match=r"amplitude 1e-06 m is below what this table "
                                         r"resolves, about (\S+) m") as info:
        railss.equivalent_conicity(geometry, [3e-3, 1e-6])
    smallest = float(re.search(r"about (\S+) m", str(info.value)).group(1))
    assert 5e-6 < smallest < 1e-4
    # just above it, the conicity is right to the promised 1e-7 (the regression is exact
    # to 2e-8 here); the estimate of the rounding is honest
    table = railss.equivalent_conicity(geometry, [1.05 * smallest])
    assert abs(table["conicity"][0] - table["conicity_regression"][0]) < 1e-7
    assert cli.main(["conicity", "--amplitudes", "0.001"]) == 1
    err = capsys.readouterr().err
    assert ("amplitude 0.001 mm is below what this table resolves, about 0.051 mm" in err
            and "0.001 looks like metres: give 1 mm" in err and "beyond" not in err)


def test_a_nan_or_steep_inclination_is_said_to_be_one(capsys):
    # issue 17 item 20: --inclination 1:nan said the rail does not reach 14 mm below its top
    assert cli.main(["conicity", "--inclination", "1:nan"]) == 1
    err = capsys.readouterr().err
    assert "inclination '1:nan' must be '1:N' with N > 0" in err and "14 mm" not in err
    with pytest.raises(ValueError, match=r"inclination '1:0.5' is steeper than 1:2"):
        railss.contact_geometry("S1002", "60E1", inclination="1:0.5")


def test_hertz_beyond_its_curvature_ratio_names_the_range():
    # issue 17 item 21: scipy's "f(a) and f(b) must have different signs"
    with pytest.raises(ValueError, match=r"curvature sums A = 1e-06 and B = 1e\+06 \[1/m\] "
                                         r"differ by a factor of 1e\+12, beyond the 1e\+10"):
        railss.hertz_ellipse(1e4, 1e-6, 1e6)
    with pytest.raises(ValueError, match=r"curvature sum B = 1e\+24 1/m is implausibly large "
                                         r"\(expected 1e-09 to 1e\+09 1/m"):
        railss.hertz_ellipse(1e4, 1.0, 1e24)
    for Q, says in ((1e300, "1e+300 N is implausibly large"), (5e-324, "implausibly small")):
        with pytest.raises(ValueError, match=re.escape(says)):  # overflowed, underflowed
            railss.hertz_ellipse(Q, 1.0, 2.0)
    a, b = railss.hertz_ellipse(1e4, 0.1, 1e9)  # the last ratio computed
    assert 0 < b < a and math.isfinite(a)
    with pytest.raises(ValueError, match=r"E = 1e\+300 Pa is implausibly large"):
        railss.hertz_ellipse(1e4, 1.0, 2.0, E=1e300)
    with pytest.raises(ValueError, match=r"210 looks like GPa: give 2.1e\+11 Pa"):
        railss.hertz_ellipse(1e4, 1.0, 2.0, E=210)


def _pair_file(folder, **contact):
    import tomli_w

    data = railss.load_vehicle("manchester").to_dict()
    wheelset = contact.pop("wheelset", {})
    data["contact"].update(contact)
    data["wheelset"].update(wheelset)
    path = Path(folder) / "vehicle.toml"
    path.write_bytes(tomli_w.dumps(data).encode())
    return path


@pytest.mark.parametrize("contact, says", [
    ({"gauge": "1.435"}, "[contact] gauge must be a number [m], got '1.435'"),
    ({"Q": "54546"}, "[contact] Q must be a finite number [N], got '54546'"),
    ({"wheelset": {"r0": "0.46"}}, "[wheelset] r0 must be a finite number [m], got '0.46'"),
    ({"E": "210e9"}, "[contact] Young's modulus E must be a number [Pa], got '210e9'"),
    ({"inclination": "1:0"}, "[contact] inclination '1:0' must be '1:N' with N > 0"),
    ({"gauge": 1435.0}, "[contact] gauge 1435 m is implausibly large"),
])
def test_a_vehicle_files_pair_names_the_file_and_key(tmp_path, contact, says):
    # issue 17 items 6 and 21: one line naming the file and the key (a string r0 was
    # "Unknown format code 'g'", a string gauge a TypeError)
    path = _pair_file(tmp_path, **contact)
    with pytest.raises(railss.VehicleError) as info:
        railss.load_vehicle(path)
    assert str(info.value).startswith(f"{path}: {says}")


@pytest.mark.parametrize("inclination", [0, 0.0, "0", "1:inf"])
def test_an_upright_rail_in_a_vehicle_file_is_one(tmp_path, inclination):
    # issue 17 item 6: inclination 0 or 1:inf divided by zero; an upright rail is valid
    vehicle = railss.load_vehicle(_pair_file(tmp_path, inclination=inclination))
    assert "at 0 (upright)" in vehicle.notes["gamma"]
    upright = railss.contact_parameters(Q=vehicle.Q, r0=vehicle.r0, inclination=0)
    assert vehicle.gamma == upright["gamma"]


def test_a_vehicle_files_profile_path_is_relative_to_the_file(tmp_path, monkeypatch):
    # issue 17 item 18: resolved against the working directory; now against the vehicle
    # file's folder, as a study file's vehicle is against the study file
    folder = tmp_path / "vehicles"
    (folder / "profiles").mkdir(parents=True)
    built = railss.wheel_profile("S1002")
    _write(folder / "profiles" / "worn.csv",
           [f"{y * 1e3:.5f},{z * 1e3:.6f}" for y, z in zip(built.y[::4], built.z[::4])])
    path = _pair_file(folder, wheel="profiles/worn.csv")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    vehicle = railss.load_vehicle(path)
    resolved = str(folder.absolute() / "profiles" / "worn.csv")
    assert vehicle.contact_pair["wheel"] == resolved and resolved in vehicle.notes["gamma"]
    assert vehicle.gamma == pytest.approx(railss.load_vehicle("manchester").gamma, rel=2e-3)
    # written elsewhere, the pair still finds its profile
    vehicle.to_toml(elsewhere / "copy.toml")
    assert railss.load_vehicle(elsewhere / "copy.toml").gamma == vehicle.gamma
    # a missing file is named where it was looked for; built-in names are no paths
    with pytest.raises(railss.VehicleError, match=re.escape(
            f"wheel profile file {str(folder.absolute() / 'gone.csv')!r} does not exist")):
        railss.load_vehicle(_pair_file(folder, wheel="gone.csv"))
    (folder / "S1002").write_text("not a profile")
    assert railss.load_vehicle(_pair_file(folder, wheel="S1002")).gamma == \
        railss.load_vehicle("manchester").gamma
    assert railss.load_vehicle("manchester").contact_pair["wheel"] == "S1002"


def test_a_profile_named_like_a_cone_is_a_file(tmp_path, monkeypatch):
    # "cone_measured.csv" was read as the cone "_measured.csv"
    monkeypatch.chdir(tmp_path)
    cone = railss.wheel_profile("cone 1:40")
    _write(tmp_path / "cone_measured.csv",
           [f"{y * 1e3:.4f},{z * 1e3:.6f}" for y, z in zip(cone.y[::4], cone.z[::4])])
    assert railss.wheel_profile("cone_measured.csv").source == "file cone_measured.csv"
    with pytest.raises(ValueError, match="inclination ' 1:0' must be"):
        railss.wheel_profile("cone 1:0")


def test_contact_parameters_take_a_profile_object():
    # the curvature sums read the table's own profiles, not a file of their name
    built = railss.wheel_profile("S1002")
    mine = railss.contact.Profile("mine", "wheel", built.y, built.z, inner_face=-0.070)
    assert railss.contact_parameters(wheel=mine, Q=5e4) == railss.contact_parameters(Q=5e4)
