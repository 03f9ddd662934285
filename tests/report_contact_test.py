"""The contact part of the study and the report: a vehicle that names its wheel/rail pair.

The study's contact fields must be the public API's results for the vehicle's pair; the report
section is rendered from a canned results object (the helpers of report_test, figures not
drawn), and a vehicle without a pair gets no such section.
"""

import dataclasses
import json

import numpy as np
import pandas as pd
import pytest

import railss
from railss import report_html
from railss.stability import AmplitudeSweep
from report_helpers import sections
from report_test import canned, check_files, quick_save

AMPLITUDES = [1e-3, 3e-3, 7e-3]  # 7 mm: beyond the S1002/60E1 flange (6.3 mm), NaN
SPEEDS = np.linspace(20.0, 150.0, 8)


def small_study(vehicle):
    return railss.StabilityStudy(vehicle, SPEEDS, [0.1, 0.2], bode_hz=(0.5, 5.0, 6),
                                 duration=0.5, sensitivity_parameters=["k_px"],
                                 contact_amplitudes=AMPLITUDES, nonlinear=False)  # contact only


@pytest.fixture(scope="module")
def manchester():
    return small_study("manchester").run(progress=False)


@pytest.mark.slow
def test_the_studys_contact_part_is_the_apis(manchester):
    vehicle, pair = manchester.vehicle, manchester.vehicle.contact_pair
    geometry = railss.contact_geometry("S1002", "60E1", gauge=1.435, inclination="1:40",
                                       flange_back=1.360, r0=vehicle.r0,
                                       y=np.round(np.arange(-0.012, 0.012 + 1e-9, 1e-4), 10))
    pd.testing.assert_frame_equal(manchester.contact_geometry.to_pandas(), geometry.to_pandas())
    with pytest.warns(UserWarning, match="7 mm"):
        conicity = railss.equivalent_conicity(geometry, AMPLITUDES)
    pd.testing.assert_frame_equal(manchester.contact_conicity.to_pandas(), conicity.to_pandas())
    speeds = railss.critical_speed_amplitude(vehicle, conicity, v_min=20.0, v_max=150.0)
    pd.testing.assert_frame_equal(manchester.contact_critical_speed.to_pandas(), speeds.to_pandas())
    # the vehicle's gamma is the conicity at its pair's amplitude, so that row's critical
    # speed is the vehicle's own
    row = manchester.contact_critical_speed.to_pandas().set_index("amplitude").loc[
        pair["amplitude"]]
    assert row["conicity"] == vehicle.gamma
    assert row["critical_speed"] == pytest.approx(manchester.critical_speed.speed, abs=2e-3)
    assert np.isnan(manchester.contact_conicity["conicity"].iloc[-1])


def test_a_vehicle_without_its_pair_has_no_contact_part():
    vehicle = railss.load_vehicle("manchester")
    results = small_study(vehicle.replace(chi_x=vehicle.chi_x * 1.01)).run(progress=False)
    assert (results.contact_geometry, results.contact_conicity,
            results.contact_critical_speed) == (None, None, None)


def test_bad_contact_amplitudes_fail_before_computing():
    with pytest.raises(ValueError, match="millimetres"):
        railss.StabilityStudy("manchester", SPEEDS, contact_amplitudes=[1.0, 3.0])


# -- the report section, from canned results ----------------------------------------------
CANNED_SPEEDS = AmplitudeSweep(pd.DataFrame({
    "amplitude": [1e-3, 3e-3, 7e-3], "conicity": [0.355, 0.177, np.nan],
    "critical_speed": [54.875, 77.375, np.nan], "frequency": [6.75, 5.75, np.nan],
    "mode": ["bogie hunting, in phase", "wheelset hunting", np.nan],
    "status": ["critical", "critical", np.nan]}), vehicle="manchester", v_min=20.0, v_max=150.0,
    wheel="S1002", rail="60E1")


def with_contact(results):
    """The canned results with a contact part: the real (fast) geometry and conicity of the
    vehicle's pair, the (slow) critical speeds invented."""
    pair = results.vehicle.contact_pair
    geometry = railss.contact_geometry(pair["wheel"], pair["rail"], r0=results.vehicle.r0,
                                       y=np.round(np.arange(-0.012, 0.012 + 1e-9, 1e-4), 10))
    with pytest.warns(UserWarning):
        conicity = railss.equivalent_conicity(geometry, CANNED_SPEEDS["amplitude"])
    return dataclasses.replace(results, contact_geometry=geometry, contact_conicity=conicity,
                               contact_critical_speed=CANNED_SPEEDS)


@pytest.fixture
def quick(monkeypatch):
    monkeypatch.setattr(report_html, "save_figure", quick_save)


def test_the_contact_section_shows_the_pair_and_its_results(tmp_path, quick):
    results = with_contact(canned(vehicle="manchester"))
    folder = tmp_path / "report"
    page = report_html.write_report(results, folder).read_text(encoding="utf-8")
    check_files(folder, page)
    assert "contact" in sections(folder)
    assert "<h2>8. Contact from the wheel and rail profiles</h2>" in page
    manifest = json.loads((folder / "data" / "manifest.json").read_text())
    assert {f["name"] for f in manifest["figures"] if f["section"] == "contact"} == {
        "contact_geometry", "equivalent_conicity", "critical_speed_vs_amplitude"}
    # the data files hold the results
    table = pd.read_csv(folder / "data" / "critical_speed_vs_amplitude.csv")
    np.testing.assert_array_equal(table["critical_speed"], CANNED_SPEEDS["critical_speed"])
    conicity = pd.read_csv(folder / "data" / "equivalent_conicity.csv")
    np.testing.assert_allclose(conicity["conicity"], results.contact_conicity["conicity"],
                               rtol=1e-9)
    geometry = pd.read_csv(folder / "data" / "contact_geometry.csv", dtype={"rail": str})
    np.testing.assert_allclose(geometry["delta_r"], results.contact_geometry["delta_r"],
                               rtol=1e-9, atol=1e-15)
    # the set-up travels with the tables: the CSVs stand alone
    assert set(geometry["rail"]) == {"60E1"} and set(geometry["gauge"]) == {1.435}
    assert geometry["y_flange_high"].iloc[0] == pytest.approx(
        results.contact_geometry.y_flange[1], rel=1e-9)
    assert set(conicity["wheel"]) == {"S1002"}
    pair = pd.read_csv(folder / "data" / "contact_pair.csv").set_index("quantity")["value"]
    assert pair["wheel / rail"] == "S1002 / 60E1" and pair["rail inclination"] == "1:40"
    assert float(pair["track gauge"]) == 1435 and float(pair["flange-back distance"]) == 1360
    for key in railss.vehicle.CONTACT_DERIVED:
        assert float(pair[key]) == pytest.approx(getattr(results.vehicle, key), rel=1e-9)
    # the text: the amplitude beyond the flange, the lowest critical speed and where
    assert "none at 7 mm" in page
    assert "The lowest is 54.9 m/s (198 km/h) at 1 mm." in page
    # the parameter table flags every derived key, and only those, as DERIVED
    parameters = pd.read_csv(folder / "data" / "vehicle_parameters.csv").set_index("name")
    derived = set(parameters.index[parameters["flags"].fillna("").str.contains("DERIVED")])
    assert derived == set(railss.vehicle.CONTACT_DERIVED)
    assert page.count("<mark>derived</mark> (railss.contact)") == len(derived)


def test_no_pair_no_contact_section(tmp_path, quick):
    folder = tmp_path / "report"
    page = report_html.write_report(canned(), folder).read_text(encoding="utf-8")
    assert "contact" not in sections(folder)
    assert "Contact from the wheel and rail profiles" not in page
    assert "DERIVED" not in page
    assert not list((folder / "data").glob("contact_*"))
