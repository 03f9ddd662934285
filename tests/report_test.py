"""The report: it renders a results object faithfully and writes its files completely,
consistently and atomically (a failure never leaves half a report over a good one).

Most tests render a canned StabilityResults (:func:`canned`: a few hand-made numbers,
nothing computed), so they test the page and the files, not the analysis; the analysis is
tested against the API in study_test.py. One real end-to-end report, the default one of the
seed through the command line, is built once for the module (``full``).
"""

import base64
import dataclasses
import hashlib
import html
import json
import re
import shlex
import xml.etree.ElementTree as ET
from pathlib import Path

import control
import numpy as np
import pandas as pd
import pytest

import railss
import railss.cli
from railss import report_html
from railss.response import CARBODY_OUTPUTS, WHEELSET_OUTPUTS
from railss.stability import (CriticalSpeed, CriticalSpeedSweep, ModeTable, PoleLocus,
                              SensitivityTable, StabilityMap)
from railss.study import TIME_OUTPUTS, StabilityResults, StabilityStudy
from report_helpers import DRAW, quick_save

MARKER = report_html.MARKER


# -- a canned results object -----------------------------------------------------------------

def canned(status="critical", vehicle="seed", time_speeds=None, name=None):
    """A small StabilityResults made by hand: every field of the right type and shape, the
    numbers invented (and easy to recognise in the files)."""
    study = StabilityStudy(vehicle, [20.0, 40.0, 60.0, 80.0], [0.03, 0.1, 0.3],
                           time_speeds=time_speeds, bode_hz=(0.5, 5.0, 6), duration=1.0)
    vehicle = study.vehicle if name is None else study.vehicle.replace(name=name)
    study.vehicle = vehicle
    speeds = study.speeds
    if status == "critical":
        critical = CriticalSpeed("critical", 61.25, 3.125, 19.6, ((61.25, 80.0),), 20.0, 80.0,
                                 1e-3, 30, "bogie hunting, in phase")
        mode_speeds = (49.0, 61.25, 64.3125)
    elif status == "stable":
        critical = CriticalSpeed("stable", None, None, None, (), 20.0, 80.0, 1e-3, 24)
        mode_speeds = (40.0, 60.0, 80.0)
    else:
        critical = CriticalSpeed("unstable", None, None, None, ((20.0, 31.5), (33.25, 80.0)),
                                 20.0, 80.0, 1e-3, 40, "wheelset hunting")
        mode_speeds = (40.0, 60.0, 80.0)
    time_speeds = study.time_speeds or mode_speeds
    bode_speeds = (30.0, 45.0)
    every = sorted(set(mode_speeds) | set(time_speeds) | set(bode_speeds))
    growth = {v: (0.25 if status == "unstable" or v > 61.25 and status == "critical" else -0.5)
              for v in every}
    labels = {v: f"label of {v:g}, {'stable' if growth[v] <= 0 else 'unstable'}"
              for v in every}
    # Two conjugate pairs: one crossing the axis at 61.25 m/s, one well damped.
    sigma = (speeds - 61.25) / 40.0
    poles = np.stack([sigma + 19.6j, sigma - 19.6j, -3.0 + 8j + 0 * speeds,
                      -3.0 - 8j + 0 * speeds], axis=1)
    locus = PoleLocus(vehicle.name, speeds, poles, ("bogie hunting, in phase",) * 2
                      + ("carbody yaw",) * 2, critical)
    grid = np.outer([1.0, 0.5, -0.25], sigma)
    smap = StabilityMap(vehicle.name, "gamma", "-", "effective conicity", study.conicities,
                        speeds, grid, -grid / 20.0, grid)
    sweep = CriticalSpeedSweep(pd.DataFrame({
        "value": study.conicities, "critical_speed": [71.5, 34.25, np.nan],
        "frequency": [3.0, 3.25, np.nan], "wavelength": [23.8, 10.5, np.nan],
        "mode": ["bogie hunting, in phase"] * 2 + [None],
        "status": ["critical", "critical", "stable"]}), parameter="gamma", unit="-",
        description="effective conicity", vehicle=vehicle.name, v_min=20.0, v_max=80.0)
    sensitivity = None if status != "critical" else SensitivityTable(pd.DataFrame({
        "parameter": ["k_px", "c_sy"], "value": [1.189e6, 25e3], "unit": ["N/m", "N s/m"],
        "description": ["primary longitudinal stiffness", "secondary lateral damping"],
        "critical_speed_minus": [60.5, 61.0], "critical_speed_plus": [62.0, 61.5],
        "sensitivity": [0.6122, 0.2041]}), vehicle=vehicle.name, base_critical_speed=61.25,
        rel_step=0.01)
    modes = {v: ModeTable(pd.DataFrame({"pole": [-0.5 + 19.6j, -3 + 8j, -40 + 0j],
                                        "label": ["bogie hunting, in phase", "carbody yaw",
                                                  "wheelset yaw (aperiodic)"],
                                        "frequency_hz": [3.12, 1.36, 6.37],
                                        "damped_frequency_hz": [3.12, 1.27, 0.0],
                                        "damping_ratio": [0.0255, 0.351, 1.0]}),
                          vehicle=vehicle.name, speed=v) for v in mode_speeds}
    omega = study.omega
    outputs = study.outputs(WHEELSET_OUTPUTS + CARBODY_OUTPUTS)
    responses = {v: control.FrequencyResponseData(
        np.arange(1, len(outputs) + 1)[:, None, None] * (1 + 0.5j) * v / (1 + 1j * omega),
        omega, inputs=["eta"], outputs=outputs, title=f"seed at {v:g} m/s")
        for v in bode_speeds}
    time = np.linspace(0.0, 1.0, 11)
    names = study.outputs(TIME_OUTPUTS)
    simulations = {v: control.TimeResponseData(
        time if growth[v] <= 0 else time[:6],
        np.arange(1, len(names) + 1)[:, None] * np.sin(v * (time if growth[v] <= 0
                                                            else time[:6]))[None, :],
        output_labels=names, issiso=False, sysname=vehicle.name, title=f"seed at {v:g} m/s")
        for v in time_speeds}
    ride = None if vehicle.layout != "vehicle" else pd.DataFrame({
        "speed": bode_speeds, "speed_kmh": [108.0, 162.0], "status": ["stable", "stable"],
        "ride_index": [1.875, 2.125], "ride_index_over_bogie": [2.0, 2.25],
        "rms_carbody_acceleration": [0.125, 0.25], "rms_wheelset_lateral_mm": [1.5, 2.5]})
    return StabilityResults(
        study=study, critical_speed=critical, locus=locus, modes=modes, sweep=sweep,
        stability_map=smap, sensitivity=sensitivity, frequency_responses=responses,
        time_responses=simulations, ride=ride, mode_speeds=mode_speeds,
        bode_speeds=bode_speeds, time_speeds=tuple(time_speeds), speed_labels=labels,
        growth_rate=growth, elapsed=0.5)


@pytest.fixture(scope="module", autouse=True)
def quick():
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(report_html, "save_figure", quick_save)
        yield


def only(monkeypatch, *keys):
    """Render only these sections (and the provenance, always last)."""
    monkeypatch.setattr(report_html, "SECTIONS",
                        [s for s in report_html.SECTIONS if s[0] in keys])


@pytest.fixture(scope="module")
def rendered(tmp_path_factory):
    """The canned critical results, rendered once: (folder, page text, results)."""
    results = canned()
    folder = tmp_path_factory.mktemp("canned") / "report"
    page = report_html.write_report(results, folder)
    return folder, page.read_text(encoding="utf-8"), results


@pytest.fixture(scope="module")
def full(tmp_path_factory):
    """The default report of the seed coach, end to end through the command line, every
    figure drawn."""
    folder = tmp_path_factory.mktemp("full") / "report"
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(report_html, "save_figure", DRAW)
        assert railss.cli.main(["report", "--vehicle", "seed", "--out", str(folder),
                                "--quiet"]) == 0
    return folder, (folder / "report.html").read_text(encoding="utf-8")


def summary(folder):
    return json.loads((folder / "data" / "summary.json").read_text())


def manifest(folder):
    return json.loads((folder / "data" / "manifest.json").read_text())


def snapshot(folder):
    """Every file under ``folder`` (hidden ones too) with the hash of its bytes."""
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def write(results, folder, **options):
    return report_html.write_report(results, folder, **options)


# -- the one real report: the API's headline, every file there -------------------------------

@pytest.mark.slow
def test_default_report_shows_the_apis_headline(full):
    folder, page = full
    numbers = summary(folder)
    expected = railss.critical_speed("seed", v_min=1.0, v_max=150.0)
    assert numbers["status"] == expected.status == "critical"
    assert numbers["critical_speed"] == pytest.approx(expected.speed, abs=1e-9)
    assert numbers["frequency"] == pytest.approx(expected.frequency, rel=1e-9)
    assert numbers["mode"] == expected.mode == "bogie hunting, in phase"
    assert f"{expected.speed:.1f} m/s" in page and f"{expected.speed * 3.6:.1f} km/h" in page
    ride = numbers["ride_index"]
    assert ride["track"] == "fra5" and ride["speed"] < expected.speed
    assert ride["value"] == pytest.approx(ride_index_of(ride["speed"]), rel=1e-12)
    assert numbers["command"].startswith("railss report --vehicle seed --out ")
    assert numbers["compute_s"] > 0 and numbers["render_s"] > 0


def ride_index_of(v):
    return railss.ride_index("seed", v, "fra5")


@pytest.mark.slow
def test_default_report_has_every_section_figure_and_file(full):
    folder, page = full
    assert [s["key"] for s in manifest(folder)["sections"]] == [
        "headline", "vehicle", "locus", "damping", "modes", "conicity", "map", "sensitivity",
        "bode", "time", "ride", "assumptions", "provenance"]
    assert {f["name"] for f in manifest(folder)["figures"]} == {
        "pole_locus", "damping", "critical_speed_vs_conicity", "stability_map", "sensitivity",
        "bode_wheelset", "bode_carbody", "time_responses"}
    check_files(folder, page)


# -- the page and files of a canned results object -------------------------------------------

def check_files(folder, page):
    """Every figure named exists and is embedded; every data file parses, CSV = JSON."""
    figures = manifest(folder)["figures"]
    named = re.findall(r'<figure id="fig-([^"]+)"><img src="data:image/png;base64,([^"]+)"',
                       page)
    assert [name for name, _ in named] == [f["name"] for f in figures]
    assert len(re.findall(r"<img ", page)) == len(named)
    for (name, encoded), entry in zip(named, figures):
        png = folder / entry["png"]
        assert base64.b64decode(encoded) == png.read_bytes(), name
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert ET.parse(folder / entry["svg"]).getroot().tag.endswith("svg")
        for data in entry["data"]:
            assert (folder / data).is_file(), (name, data)
    assert sorted(p.stem for p in (folder / "figures").glob("*.png")) == sorted(
        f["name"] for f in figures)
    csvs = sorted((folder / "data").glob("*.csv"))
    for path in csvs:
        frame = pd.read_csv(path)
        columns = json.loads(path.with_suffix(".json").read_text())
        assert list(columns) == list(frame.columns), path.name
        for column, values in columns.items():
            assert len(values) == len(frame), (path.name, column)
            if pd.api.types.is_numeric_dtype(frame[column]):
                np.testing.assert_allclose(np.array(values, dtype=float), frame[column],
                                           rtol=1e-9, err_msg=f"{path.name}:{column}")
    listed = {entry["csv"] for kind in ("tables", "data") for entry in manifest(folder)[kind]}
    assert listed == {f"data/{p.name}" for p in csvs}
    for section in manifest(folder)["sections"]:
        assert f'<section id="{section["key"]}">' in page


def test_canned_files_are_complete(rendered):
    folder, page, _ = rendered
    check_files(folder, page)
    assert (folder / MARKER).is_file()
    assert railss.load_vehicle(folder / "data" / "vehicle.toml") == railss.load_vehicle("seed")


def test_the_files_hold_the_results(rendered):
    """Each data file is the results' field it names, to the files' 10 digits."""
    folder, _, results = rendered
    data = folder / "data"
    saved = pd.read_csv(data / "pole_locus.csv")
    np.testing.assert_allclose(saved["pole_real"], results.locus.poles.ravel().real)
    assert saved["label"].tolist() == results.locus.to_frame()["label"].tolist()
    saved = pd.read_csv(data / "critical_speed_vs_conicity.csv")
    np.testing.assert_allclose(saved["critical_speed"], results.sweep["critical_speed"])
    assert set(saved["parameter"]) == {"gamma"}  # the context travels with the table
    saved = pd.read_csv(data / "stability_map.csv")
    np.testing.assert_allclose(saved["max_real"], results.stability_map.max_real.ravel())
    saved = pd.read_csv(data / "sensitivity.csv")
    assert saved["parameter"].tolist() == ["k_px", "c_sy"]
    assert set(saved["base_critical_speed"]) == {61.25}
    bode = pd.read_csv(data / "bode_wheelset.csv")
    assert sorted(set(bode["speed"])) == [30.0, 45.0]
    at = bode[bode["speed"] == 45.0]
    frd = results.frequency_responses[45.0]
    np.testing.assert_allclose(at["frequency"], frd.omega / (2 * np.pi), rtol=1e-9)
    k = list(frd.output_labels).index("y_w1")
    np.testing.assert_allclose(at["y_w1_gain"], np.abs(frd.frdata[k, 0]), rtol=1e-9)
    series = pd.read_csv(data / "time_responses.csv")
    at = series[series["speed"] == 61.25]
    np.testing.assert_allclose(at["y_w1"], results.time_responses[61.25].outputs[0],
                               atol=1e-12)
    ride = pd.read_csv(data / "ride_index.csv")
    assert ride["ride_index"].tolist() == [1.875, 2.125]
    assert summary(folder)["ride_index"]["value"] == 2.125  # the highest stable speed
    rows = pd.read_csv(data / "modes_61p25mps.csv")
    assert rows["damping_ratio"].tolist() == [0.0255, 0.351, 1.0]


def test_figures_draw_the_results(tmp_path, monkeypatch):
    """The lines drawn in the figures are the numbers in the data files."""
    drawn = {}
    save = quick_save

    def keep(item, folder):
        drawn[item.name] = [(line.get_xdata(), line.get_ydata()) for axis in item.figure.axes
                            for line in axis.get_lines()]
        return save(item, folder)

    monkeypatch.setattr(report_html, "save_figure", keep)
    only(monkeypatch, "conicity", "bode", "time")
    folder = tmp_path / "r"
    write(canned(), folder)
    data = folder / "data"
    sweep = pd.read_csv(data / "critical_speed_vs_conicity.csv").dropna(
        subset=["critical_speed"])
    x, y = drawn["critical_speed_vs_conicity"][0]
    np.testing.assert_allclose(x, sweep["value"])
    np.testing.assert_allclose(y, sweep["critical_speed"], rtol=1e-9)
    series = pd.read_csv(data / "time_responses.csv")
    x, y = drawn["time_responses"][0]
    first = series[series["speed"] == series["speed"].iloc[0]]
    np.testing.assert_allclose(x, first["time"], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(y, first["y_w1"], rtol=1e-8, atol=1e-15)
    bode = pd.read_csv(data / "bode_wheelset.csv")
    x, y = drawn["bode_wheelset"][0]
    first = bode[bode["speed"] == 30.0]
    np.testing.assert_allclose(x, first["frequency"], rtol=1e-9)
    np.testing.assert_allclose(y, first["y_w1_gain"], rtol=1e-8)


def test_critical_page_says_what_the_results_say(rendered):
    folder, page, results = rendered
    assert '<p class="verdict" id="verdict">Linear critical speed 61.2 m/s (220.5 km/h)</p>' \
        in page
    assert "<dd>3.125 Hz</dd>" in page and "<dd>19.60 m</dd>" in page
    assert "unstable between</dt><dd>61.2&ndash;80.0 m/s" in page
    assert "Modes below, at and above the critical speed</h2>" in page
    for v in results.mode_speeds:  # each table is headed by the speed and its label
        assert f"{v:.4g} m/s ({v * 3.6:.1f} km/h), {results.speed_labels[v]}</h3>" in page
    assert "Unstable at" not in page  # the Bode speeds are stable
    assert re.search(r'<p class="convention" id="sperling-convention">Wz = \(2 &int;', page)
    assert "&plusmn;1 % alone" in page  # the sensitivity's step, from its column


def test_vehicle_table_flags_the_repairs(rendered):
    folder, page, _ = rendered
    table = pd.read_csv(folder / "data" / "vehicle_parameters.csv").set_index("name")
    assert table["value"].to_dict() == railss.load_vehicle("seed").parameters()
    flagged = set(table.index[table["flags"].notna()])
    assert {"m_b", "k_px", "k_py", "k_pz", "I_cx"} <= flagged
    assert page.count('<tr class="flagged">') == len(flagged)
    assert "<mark>REPAIRED</mark>" in page and "<mark>CALIBRATED</mark>" in page


def test_text_from_the_vehicle_is_escaped(tmp_path, monkeypatch):
    only(monkeypatch, "headline", "vehicle", "locus")
    page = write(canned(name="coach <b>&</b>"), tmp_path / "r").read_text()
    assert "coach &lt;b&gt;&amp;&lt;/b&gt;" in page and "<b>&</b>" not in page


def test_stable_results_say_so(tmp_path, monkeypatch):
    only(monkeypatch, "headline", "modes", "sensitivity")
    page = write(canned("stable"), tmp_path / "r").read_text()
    assert "Stable over the whole range 20&ndash;80 m/s" in page
    assert "no critical speed to be below, at or above" in page
    assert "the sensitivity of the critical speed to the parameters is undefined" in page
    assert "Modes at three speeds</h2>" in page
    assert summary(tmp_path / "r")["critical_speed"] is None


def test_unstable_results_say_so_and_where_the_window_is(tmp_path, monkeypatch):
    only(monkeypatch, "headline", "bode", "time")
    page = write(canned("unstable"), tmp_path / "r").read_text()
    headline = re.search(r'<div class="headline unstable">(.*?)</div>', page, re.S).group(1)
    assert "Unstable already at the lowest speed searched, 20 m/s" in headline
    assert "stable only between</dt><dd>31.50&ndash;33.25 m/s" in headline
    # from 20 m/s, above the default 1 m/s: the critical speed may lie below the search
    assert "the critical speed, if any, lies below it" in headline
    assert "--v-min 1" in headline and "Check the vehicle's parameters" not in headline
    assert "Unstable at 30, 45 m/s" in page  # the Bode speeds, from their own growth rates
    assert "Time responses</h2>" in page
    assert "a simulation stops once its fastest growing mode has grown" in page


def test_unstable_from_standstill_blames_the_parameters(tmp_path, monkeypatch):
    only(monkeypatch, "headline")
    results = canned("unstable")
    critical = CriticalSpeed("unstable", None, None, None, ((1.0, 80.0),), 1.0, 80.0, 1e-3,
                             24, "wheelset hunting")
    page = write(StabilityResults(**{**vars(results), "critical_speed": critical}),
                 tmp_path / "r").read_text()
    headline = re.search(r'<div class="headline unstable">(.*?)</div>', page, re.S).group(1)
    assert "Check the vehicle's parameters" in headline and "cannot run stably" in headline
    assert "lies below it" not in headline


def test_a_layout_without_carbody_says_what_is_missing(tmp_path, monkeypatch):
    only(monkeypatch, "bode", "ride")
    page = write(canned(vehicle=railss.load_vehicle("seed").replace(layout="bogie")),
                 tmp_path / "r").read_text()
    assert "No carbody in layout <code>bogie</code>, so no ride index." in page
    assert "no carbody Bode plot" in page
    assert not (tmp_path / "r" / "figures" / "bode_carbody.png").exists()


# -- writing: atomic, refusing, reproducible -------------------------------------------------

@pytest.mark.parametrize("error", [RuntimeError("boom"), KeyboardInterrupt()])
def test_interrupted_report_leaves_the_existing_one_untouched(tmp_path, monkeypatch, error):
    only(monkeypatch, "headline", "vehicle", "conicity")
    folder = tmp_path / "report"
    write(canned(), folder)
    before = snapshot(folder)

    def fail(results):
        raise error

    sections = list(report_html.SECTIONS)
    sections.insert(len(sections) // 2, ("fail", fail))
    monkeypatch.setattr(report_html, "SECTIONS", sections)
    with pytest.raises(type(error)):
        write(canned("stable"), folder)
    assert snapshot(folder) == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]  # no temporary left


def test_failure_while_writing_the_page_leaves_no_trace(tmp_path, monkeypatch):
    only(monkeypatch, "headline")
    def fail(*args):
        raise OSError("disk full")

    monkeypatch.setattr(report_html, "render_page", fail)
    with pytest.raises(OSError, match="disk full"):
        write(canned(), tmp_path / "new")
    assert list(tmp_path.iterdir()) == []


def test_refuses_a_non_empty_directory_that_is_not_a_report(tmp_path, monkeypatch):
    only(monkeypatch, "headline", "conicity")
    folder = tmp_path / "thesis"
    folder.mkdir()
    (folder / "chapter1.tex").write_text("precious")
    results = canned()
    with pytest.raises(report_html.ReportError, match="not a railss report"):
        write(results, folder)
    with pytest.raises(report_html.ReportError, match="not a railss report"):
        railss.report("seed", folder)  # refused before any computing
    assert sorted(p.name for p in tmp_path.iterdir()) == ["thesis"]
    assert [p.name for p in folder.iterdir()] == ["chapter1.tex"]
    write(results, folder, force=True)
    assert (folder / "chapter1.tex").read_text() == "precious"
    assert (folder / MARKER).is_file() and (folder / "report.html").is_file()
    write(results, folder)  # now a report, so no force needed; the other file still kept
    assert (folder / "chapter1.tex").read_text() == "precious"
    assert not [p for p in folder.iterdir() if p.name.startswith(".") and p.name != MARKER]


def test_refuses_a_file_even_with_force(tmp_path, monkeypatch):
    only(monkeypatch, "headline")
    (tmp_path / "report").write_text("x")
    with pytest.raises(report_html.ReportError, match="not a directory"):
        write(canned(), tmp_path / "report", force=True)


def _pretend_railss_wrote(folder, name):
    """Add ``name`` to the marker's list of files, as if an earlier report had written it."""
    (folder / name).write_bytes(b"old")
    marker = json.loads((folder / MARKER).read_text())
    marker["files"].append(name)
    (folder / MARKER).write_text(json.dumps(marker))


def test_replaces_an_earlier_report_whole(tmp_path, monkeypatch):
    only(monkeypatch, "headline", "conicity")
    folder = tmp_path / "report"
    write(canned(), folder)
    _pretend_railss_wrote(folder, "figures/stale.png")
    write(canned("stable"), folder)
    assert not (folder / "figures" / "stale.png").exists()  # railss's own, no longer written
    assert summary(folder)["status"] == "stable"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


def test_a_users_notes_in_a_report_survive_the_next_one(tmp_path, monkeypatch):
    only(monkeypatch, "headline", "conicity")
    folder = tmp_path / "report"
    write(canned(), folder)
    (folder / "notes.txt").write_text("mine")
    (folder / "data" / "my_analysis.csv").write_text("mine")  # in the report's own folders
    (folder / "figures" / "my_fig.png").write_bytes(b"mine")
    _pretend_railss_wrote(folder, "data/stale.csv")
    write(canned(), folder)
    assert (folder / "notes.txt").read_text() == "mine"
    assert (folder / "data" / "my_analysis.csv").read_text() == "mine"
    assert (folder / "figures" / "my_fig.png").read_bytes() == b"mine"
    assert not (folder / "data" / "stale.csv").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report"]


def test_empty_directory_is_used(tmp_path, monkeypatch):
    only(monkeypatch, "headline")
    folder = tmp_path / "empty"
    folder.mkdir()
    write(canned(), folder)
    assert (folder / "report.html").is_file()


def test_bad_options_write_nothing(tmp_path):
    with pytest.raises(ValueError, match="speeds"):
        railss.report("seed", tmp_path / "r", speeds=[50.0, 40.0])
    with pytest.raises(ValueError, match="bode_speeds"):
        railss.report("seed", tmp_path / "r", bode_speeds=[-1.0])
    with pytest.raises(railss.VehicleError):
        railss.report("no-such-coach", tmp_path / "r")
    assert list(tmp_path.iterdir()) == []


def test_the_command_line_command_names_the_study(tmp_path):
    """The default command is ``railss report`` with the options that differ from the
    defaults; parsed, it gives the same study."""
    results = canned(time_speeds=(45.0, 70.5))
    study = results.study
    command = report_html.reproducing_command("seed", tmp_path / "r", study)
    assert command.startswith("python -c ")  # a 4-speed grid is not the command line's
    default = StabilityStudy("seed", railss.speed_grid(5.0, 120.0), time_speeds=(45.0, 70.5),
                             track="fra4")
    command = report_html.reproducing_command("seed", tmp_path / "r", default)
    assert command == (f"railss report --vehicle seed --out {shlex.quote(str(tmp_path / 'r'))}"
                       " --v-min 5 --v-max 120 --time-speeds 45,70.5 --track fra4")
    args = railss.cli.build_parser().parse_args(shlex.split(command)[1:])
    again = StabilityStudy(args.vehicle, railss.speed_grid(args.v_min, args.v_max),
                           railss.conicity_grid(args.gamma_min, args.gamma_max),
                           bode_speeds=args.bode_speeds, time_speeds=args.time_speeds,
                           track=args.track)
    assert_same_study(again, default)


def test_the_python_command_reproduces_the_study(tmp_path, monkeypatch):
    """The Python command, run, calls railss.report with the study's every choice."""
    study = canned(time_speeds=(45.0, 70.5)).study
    command = shlex.split(report_html.reproducing_command("my-coach.toml", tmp_path / "r", study))
    assert command[:2] == ["python", "-c"] and "'my-coach.toml'" in command[2]
    calls = []
    monkeypatch.setattr(railss, "report", lambda *args, **kwargs: calls.append((args, kwargs)))
    exec(command[2], {})
    (vehicle, out), options = calls[0]
    assert (vehicle, out) == ("my-coach.toml", str(tmp_path / "r"))
    assert_same_study(StabilityStudy("seed", **options), study)


def assert_same_study(a, b):
    np.testing.assert_allclose(a.speeds, b.speeds, rtol=1e-15)
    np.testing.assert_allclose(a.conicities, b.conicities, rtol=1e-15)
    for key in ("bode_speeds", "time_speeds", "mode_speeds", "track"):
        assert getattr(a, key) == getattr(b, key), key


def test_the_page_is_rendered_by_the_package_template():
    """The template ships with the package and the module is not hidden by the function."""
    import importlib.resources

    assert (importlib.resources.files("railss") / "templates" / "report.html").is_file()
    assert callable(railss.report) and railss.report is report_html.report
    assert railss.report_html.__name__ == "railss.report_html"


@pytest.mark.slow
def test_the_custom_report_script_runs_as_is(tmp_path, monkeypatch, capsys):
    """scripts/stability_report.py, its API calls then the report (rendering stubbed: the
    report's files are the tests above)."""
    import runpy

    written = []
    monkeypatch.setattr(railss, "write_report", lambda results, out, **kw: written.append(
        results) or Path(out) / "report.html")
    monkeypatch.setattr(railss.report_html, "write_report", railss.write_report)
    script = Path(__file__).resolve().parents[1] / "scripts" / "stability_report.py"
    namespace = runpy.run_path(str(script))
    assert namespace["main"](["--speeds", "20:110:10", "--at", "45", "--conicities",
                              "0.03:0.3:3", "--out", str(tmp_path / "custom")]) == 0
    out = capsys.readouterr().out
    expected = railss.critical_speed("seed", v_min=20.0, v_max=110.0)
    assert f"critical speed {expected.speed:.2f} m/s" in out
    assert "at 45 m/s the least damped mode is" in out
    (results,) = written
    assert results.critical_speed == expected
    assert results.time_speeds == (45.0,) and results.bode_speeds == (45.0,)


@pytest.mark.slow
def test_progress_on_stderr_only_when_asked_or_a_terminal(tmp_path, monkeypatch, capsys):
    only(monkeypatch, "headline")
    write(canned(), tmp_path / "a", progress=True)
    assert "railss report" in capsys.readouterr().err
    write(canned(), tmp_path / "b", progress=None)  # stderr is not a terminal under pytest
    write(canned(), tmp_path / "c")
    assert capsys.readouterr().err == ""
    railss.report("seed", tmp_path / "d", speeds=railss.speed_grid(50.0, 70.0, 3),
                  conicities=[0.03, 0.3], bode_speeds=[40.0], time_speeds=[50.0],
                  sensitivity_parameters=["gamma"], bode_hz=(1.0, 2.0, 3), progress=True)
    err = capsys.readouterr().err
    assert "railss study" in err and "railss report" in err


def figure_colours_by(fig):
    """What the root locus colours its branches by: "mode" when every branch is one colour
    and the colour follows the mode label, "speed" when a branch's colour varies."""
    from matplotlib.collections import LineCollection
    ax = fig.axes[0]
    branches = [c for c in ax.collections if isinstance(c, LineCollection)]
    colours = [np.unique(np.round(c.get_colors(), 6), axis=0) for c in branches]
    if any(len(c) > 1 or c.size == 0 for c in colours):
        return "speed"
    return "mode"


def test_the_locus_caption_and_help_say_how_the_figure_colours(tmp_path, monkeypatch, capsys):
    """Issue 16, item 2: the figure colours its branches by mode; the words must say so."""
    kept = {}

    def keep(item, folder):
        kept[item.name] = (item.caption, figure_colours_by(item.figure))
        return quick_save(item, folder)

    monkeypatch.setattr(report_html, "save_figure", keep)
    only(monkeypatch, "locus")
    write(canned(), tmp_path / "r")
    caption, colours = kept["pole_locus"]
    assert colours == "mode"
    assert "by speed" not in caption and "colour per mode" in caption
    with pytest.raises(SystemExit):
        railss.cli.main(["locus", "--help"])
    help_text = " ".join(capsys.readouterr().out.split())
    assert "by speed" not in help_text and "colour per mode" in help_text


def test_mode_tables_print_zero_for_rounding_noise(tmp_path, monkeypatch):
    """Issue 16, item 16: at the critical speed the solver gives a damping ratio of 4.4e-17
    and a real part of -8.9e-16; the table prints 0 there, the data file keeps the numbers."""
    results = canned()
    v = results.critical_speed.speed
    noisy = ModeTable(pd.DataFrame({
        "pole": [-8.9e-16 + 20.06j, -0.5 + 19.6j, -300 + 0j],
        "label": ["bogie hunting, in phase", "wheelset hunting", "creep"],
        "frequency_hz": [3.19, 3.12, 47.7], "damped_frequency_hz": [3.19, 3.12, 0.0],
        "damping_ratio": [4.4e-17, 0.0255, 1.0]}), vehicle="seed", speed=v)
    results = dataclasses.replace(results, modes={**results.modes, v: noisy})
    only(monkeypatch, "modes")
    folder = tmp_path / "r"
    page = write(results, folder).read_text(encoding="utf-8")
    table = page[page.index(f"modes at {v:.4g} m/s"):]
    table = table[:table.index("</table>")]
    assert "e-17" not in table and "e-16" not in table
    assert re.search(r">0 \+ 20\.06j<", table) and re.search(r">0<", table)
    assert ">-0.5 + 19.6j<" in table and ">0.0255<" in table  # the others as they are
    saved = pd.read_csv(folder / "data" / "modes_61p25mps.csv")  # v = 61.25 m/s
    assert saved["damping_ratio"][0] == 4.4e-17


def test_time_responses_draw_the_flange_clearance_and_say_where_it_is_exceeded(
        tmp_path, monkeypatch):
    """Issue 16, item 18: the wheelset's lateral displacement is drawn with the flange
    clearance (a typical 7 mm, so labelled, where the vehicle names no wheel/rail pair), and
    the text names the speeds where the linear response goes beyond it."""
    kept = {}

    def keep(item, folder):
        kept[item.name] = item.figure
        return quick_save(item, folder)

    monkeypatch.setattr(report_html, "save_figure", keep)
    only(monkeypatch, "time")
    results = canned()
    page = write(results, tmp_path / "r").read_text(encoding="utf-8")
    figure = kept["time_responses"]
    for axis in figure.axes:
        flange = sorted(line.get_ydata()[0] for line in axis.lines if line.get_gid() == "flange")
        if axis.get_ylabel().startswith("y_w1 "):
            assert flange == pytest.approx([-7e-3, 7e-3])
        else:
            assert flange == [], axis.get_ylabel()
    (legend,) = figure.legends
    assert "typical flange clearance" in legend.get_texts()[0].get_text()
    text = html.unescape(re.sub(r"\s+", " ", re.sub(r"<[^>]+>", "", page)))
    assert "typical flange clearance of \u00b17 mm, assumed" in text
    for v in results.time_speeds:  # the canned y_w1 is sin(v t) [m]: beyond 7 mm everywhere
        assert f"{v:.4g} m/s (y_w1 from" in text, v


def test_the_ride_table_says_where_the_wheelset_would_reach_its_flange():
    """Issue 16 item 18: 20.8 mm RMS of wheelset displacement is not a 'stable' ride without
    comment: where 3 x RMS passes the flange clearance (7 mm typical without a pair) the
    table says that the linear model does not hold there."""
    results = canned()
    ride = results.ride.assign(rms_wheelset_lateral_mm=[1.5, 20.8])
    section = dict(report_html.SECTIONS)["ride"](dataclasses.replace(results, ride=ride))
    table = next(part for part in section.parts if getattr(part, "shown", None) is not None)
    comments = table.shown["comment"].tolist()
    assert comments[0] == "" and "linear model does not hold" in comments[1]
    assert "typical flange clearance" in comments[1]
