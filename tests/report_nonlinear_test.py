"""The nonlinear hunting of the study and the report (issue 19 item 4): a vehicle with a
``[wheel_rail]`` table gets the section "Nonlinear hunting", one without gets none.

The real computations are slow (manchester's contact table makes the integrator take small
steps: its ramp-down alone is ~70 s at 1 m/s per s), so each vehicle is studied once per
module: manchester (the issue's test, its ramp at 4 m/s per s) and the seed's wheelset on
springs with the flange (a few seconds). The statuses the section must put in words (no
branch, no stable cycle, a ramp still hunting or derailed) are rendered from hand-made
results, figures not drawn.
"""

import dataclasses
import json
import re

import control
import numpy as np
import pandas as pd
import pytest

import railss
import railss.hunting
import railss.study
from railss import report_html
from railss.response import DerailmentError
from railss.hunting import LimitCycles, NonlinearCriticalSpeed, RampDown
from railss.hunting_plot import bifurcation_plot, limit_cycle_plot
from railss.hunting import hunting_cycle
from railss.study import StabilityStudy
from report_helpers import sections
from report_test import canned, check_files, quick_save

#: The seed's wheel-rail settings of the issue's benchmark (scripts/bench_nonlinear.py).
WHEEL_RAIL = {"friction": 0.3, "creep_law": "johnson-vermeulen", "flange_clearance": 0.0091,
              "flange_stiffness": 1.46e7}
SPEEDS = np.linspace(20.0, 150.0, 8)


def small_study(vehicle, **options):
    return StabilityStudy(vehicle, SPEEDS, [0.1, 0.2], bode_hz=(0.5, 5.0, 6), duration=0.5,
                          sensitivity_parameters=["k_px"], **options)


def wheelset():
    """The seed's wheelset on springs with the flange: its continuation takes seconds."""
    return railss.load_vehicle("seed").replace(layout="wheelset", wheel_rail=WHEEL_RAIL)


def section(page, key="nonlinear"):
    start = page.index(f'<section id="{key}">')
    return page[start:page.index("</section>", start)]


def words(text):
    """The page's text without its tags, each run of white space one space."""
    return " ".join(re.sub(r"<[^>]+>", "", text).split())


def reloaded(path):
    """A branch table read back from the report's CSV, as its documentation says."""
    return pd.read_csv(path).fillna({"kind": ""})


def assert_same_table(back, table):
    """The CSV's table is the result's ``to_pandas()``, to the files' 10 digits."""
    assert list(back.columns) == list(table.columns)
    pd.testing.assert_frame_equal(back, table, check_dtype=False, rtol=1e-9, atol=0)


@pytest.fixture
def quick(monkeypatch):
    monkeypatch.setattr(report_html, "save_figure", quick_save)


# -- the real studies, once each -----------------------------------------------------------

@pytest.fixture(scope="module")
def manchester(tmp_path_factory):
    """manchester's small study with its nonlinear part, and its report (figures not drawn):
    the continuation's work limit lowered to a few points (its table costs about 7 s a point:
    the report's own limit, a minute, would cut it at small amplitude too)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setitem(railss.defaults, "study.nonlinear_evaluations", 60_000)
        study = small_study("manchester", ramp_rate=4.0)
    results = study.run(progress=False)
    cycles = results.nonlinear_critical_speed.cycles
    assert cycles.stopped[0].startswith("work limit") and len(cycles) >= 2
    folder = tmp_path_factory.mktemp("manchester") / "report"
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(report_html, "save_figure", quick_save)
        page = report_html.write_report(results, folder).read_text(encoding="utf-8")
    return results, folder, page


@pytest.fixture(scope="module")
def springs(tmp_path_factory):
    """The wheelset on springs: its small study and its report (figures not drawn)."""
    results = small_study(wheelset()).run(progress=False)
    folder = tmp_path_factory.mktemp("wheelset") / "report"
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(report_html, "save_figure", quick_save)
        page = report_html.write_report(results, folder).read_text(encoding="utf-8")
    return results, folder, page


@pytest.mark.slow
def test_the_nonlinear_section_appears_for_manchester_and_not_for_seed(manchester, tmp_path,
                                                                       quick):
    results, folder, page = manchester
    assert results.study.nonlinear and results.nonlinear_critical_speed is not None
    assert "nonlinear" in sections(folder)
    assert re.search(r"<h2>\d+\. Nonlinear hunting</h2>", page)
    # its branch starts at the table's centred run, 90.0 m/s, not at the linear model's 77.4
    result = results.nonlinear_critical_speed
    assert result.centre_speed == pytest.approx(89.97, abs=0.01)
    assert result.linear_speed == pytest.approx(77.40, abs=0.01)
    assert re.search(r"centred run(&#39;|')s critical speed</td><td>89\.97", section(page))
    check_files(folder, page)
    # its CSV reloads to the same table (an empty one too, when no branch was found)
    assert_same_table(reloaded(folder / "data" / "limit_cycles.csv"),
                      results.nonlinear_critical_speed.cycles.to_pandas())
    # the seed has no [wheel_rail] table: no nonlinear part, no section
    seed = small_study("seed")
    assert not seed.nonlinear and seed.nonlinear_skipped is None
    seed_results = seed.run(progress=False)
    assert seed_results.nonlinear_critical_speed is None
    other = tmp_path / "seed"
    seed_page = report_html.write_report(seed_results, other).read_text(encoding="utf-8")
    assert "nonlinear" not in sections(other) and "Nonlinear hunting" not in seed_page
    assert not (other / "data" / "limit_cycles.csv").exists()
    assert json.loads((other / "data" / "summary.json").read_text())["nonlinear"] is None


@pytest.mark.slow
def test_the_studys_nonlinear_part_is_the_apis(springs):
    results = springs[0]
    result = results.nonlinear_critical_speed
    # nonlinear_critical_speed(vehicle, v_min=the study's lowest speed), by continuation (not
    # recomputed here: seconds); its linear critical speed is the headline's
    assert (result.method, result.status, result.hopf) == ("continuation", "critical",
                                                           "subcritical")
    cycles = result.cycles
    assert cycles.v_min == SPEEDS[0]
    assert result.linear_speed == pytest.approx(results.critical_speed.speed, abs=2e-3)
    assert cycles.v_max == pytest.approx(1.2 * result.linear_speed, rel=1e-9)
    assert result.speed == cycles.table.loc[cycles.table["stable"], "speed"].min()
    assert 0 < result.gap < 0.1  # the wheelset's fold is just below its Hopf point
    # the ramp from 1.1 v_c at the default rate; the cycle drawn is the policy's, between
    # the two critical speeds, with its orbit over one period
    ramp = results.nonlinear_ramp
    assert ramp.v_start == pytest.approx(1.1 * result.linear_speed, rel=1e-12)
    assert ramp.rate == 1.0 and results.nonlinear_ramp_note is None
    i = results.nonlinear_cycle
    assert i == hunting_cycle(result)
    row = result.cycles.table.iloc[i]
    assert row["stable"] and result.speed < row["speed"] < result.linear_speed
    orbit = results.nonlinear_orbit
    assert orbit.time[-1] == pytest.approx(row["period"], rel=1e-9)
    y = orbit.outputs[list(orbit.output_labels).index("y_w1")]
    assert np.max(np.abs(y)) == pytest.approx(row["amplitude"], rel=1e-3)


@pytest.mark.slow
def test_the_section_has_both_speeds_in_the_headline_and_its_csvs_reload(springs):
    results, folder, page = springs
    result = results.nonlinear_critical_speed
    check_files(folder, page)
    headline = words(section(page, "headline"))
    assert (f"Nonlinear critical speed {result.speed:.1f} m/s ({result.speed * 3.6:.1f} km/h), "
            f"{result.gap:.2f} m/s below the linear one") in headline
    assert (f"{result.linear_speed:.2f} m/s = {result.linear_speed * 3.6:.1f} km/h, "
            "subcritical Hopf bifurcation") in headline
    text = words(section(page))
    assert f"the nonlinear critical speed, is {result.speed:.2f} m/s" in text
    assert f"the hunting stops at {results.nonlinear_ramp.speed:.1f} m/s" in text
    assert f"row {results.nonlinear_cycle} of the branch table" in text
    summary = json.loads((folder / "data" / "summary.json").read_text())["nonlinear"]
    assert summary["speed"] == pytest.approx(result.speed, rel=1e-12)
    assert summary["ramp_status"] == "stopped"
    # the branch table reloads to the same table, and the diagram draws it with the ramp
    back = reloaded(folder / "data" / "limit_cycles.csv")
    assert_same_table(back, result.cycles.to_pandas())
    ramp = pd.read_csv(folder / "data" / "ramp_down.csv")
    assert_same_table(ramp, results.nonlinear_ramp.to_pandas())
    figure = bifurcation_plot(pd.read_csv(folder / "data" / "limit_cycles.csv"), ramp=ramp)
    gids = {line.get_gid() for line in figure.axes[0].get_lines()}
    assert {"stable", "unstable", "hopf", "fold", "linear_speed", "nonlinear_speed",
            "ramp"} <= gids
    # the drawn cycle's data is its orbit, and the table read back picks the same cycle
    cycle = pd.read_csv(folder / "data" / "limit_cycle.csv")
    orbit = results.nonlinear_orbit
    np.testing.assert_allclose(cycle["y_w1"], orbit.outputs[0], rtol=1e-9, atol=1e-15)
    assert set(cycle["row"]) == {results.nonlinear_cycle} == {hunting_cycle(back)}
    # the real drawings: the cycle of one wheelset in mm over one period
    drawn = limit_cycle_plot(result, results.nonlinear_cycle, orbit=orbit)
    line, = [line for line in drawn.axes[0].get_lines() if line.get_gid() == "y_w1"]
    np.testing.assert_allclose(line.get_ydata(), 1000 * orbit.outputs[0])
    assert drawn.axes[0].get_xlim() == (0.0, orbit.time[-1])


# -- options: refused before anything is computed ------------------------------------------

def test_the_option_follows_the_wheel_rail_table():
    vehicle = wheelset()
    assert small_study(vehicle).nonlinear and small_study(vehicle, nonlinear=True).nonlinear
    assert not small_study(vehicle, nonlinear=False).nonlinear
    assert not small_study("seed").nonlinear
    assert small_study(vehicle, nonlinear=np.True_).nonlinear is True


@pytest.mark.parametrize("value", ["yes", 1, 0.0, [True]])
def test_a_bad_nonlinear_option_is_refused(value):
    with pytest.raises(ValueError, match=r"nonlinear must be True, False or None"):
        small_study(wheelset(), nonlinear=value)


def test_nonlinear_true_without_the_table_names_it():
    with pytest.raises(ValueError, match=r"nonlinear=True needs the vehicle's \[wheel_rail\] "
                                         r"table .*'seed' has none"):
        small_study("seed", nonlinear=True)


def test_incomplete_settings_skip_the_part_or_are_refused_when_asked_for():
    # changing a derived contact key drops manchester's pair, and with it its flange's
    # clearance: the [wheel_rail] table no longer says where the flange is
    vehicle = railss.load_vehicle("manchester")
    changed = vehicle.replace(chi_x=vehicle.chi_x * 1.01)
    study = small_study(changed)
    assert not study.nonlinear and "flange_clearance is needed" in study.nonlinear_skipped
    with pytest.raises(ValueError, match=r"nonlinear=True: flange_clearance is needed"):
        small_study(changed, nonlinear=True)
    assert small_study(changed, nonlinear=False).nonlinear_skipped is None


@pytest.mark.parametrize("rate, match", [(0.0, "ramp_rate"), (-1.0, "ramp_rate"),
                                         ("fast", "ramp_rate"), (True, "ramp_rate"),
                                         (float("nan"), "ramp_rate")])
def test_a_bad_ramp_rate_is_refused(rate, match):
    with pytest.raises(ValueError, match=match):
        small_study(wheelset(), ramp_rate=rate)


def test_the_reproducing_command_carries_the_nonlinear_options(tmp_path):
    study = small_study(wheelset(), nonlinear=False, ramp_rate=2.0)
    command = report_html.reproducing_command("v.toml", tmp_path, study)
    assert command.startswith("python -c") and "nonlinear=False" in command
    assert "ramp_rate=2.0" in command
    default = small_study(wheelset())
    command = report_html.reproducing_command("v.toml", tmp_path, default)
    assert "nonlinear" not in command and "ramp_rate" not in command


# -- the cycle drawn: a stable one where linear theory says stable ----------------------------

def branch_table(speeds, amplitudes, stable, kinds, linear_speed=61.0):
    n = len(speeds)
    return pd.DataFrame({
        "branch": [0] * n, "speed": speeds, "period": [0.32] * n, "frequency": [3.125] * n,
        "amplitude": amplitudes, "amplitude_w1": amplitudes,
        "amplitude_w2": np.multiply(amplitudes, 0.9), "amplitude_w3": amplitudes,
        "amplitude_w4": np.multiply(amplitudes, 0.95), "floquet": [0.9] * n,
        "trivial": [1e-9] * n, "stable": stable, "kind": kinds, "vehicle": "seed",
        "v_min": 1.0, "v_max": 73.0, "creep_law": "johnson-vermeulen", "friction": 0.3,
        "flange_clearance": 0.0091, "flange_stiffness": 1.46e7, "geometry": "uniform",
        "linear_speed": linear_speed})


#: A subcritical branch: unstable from the Hopf point down to a fold at 60 m/s, stable above.
SUBCRITICAL = branch_table([61.0, 60.8, 60.0, 60.2, 60.5, 60.9, 62.0],
                           [0.0, 2e-3, 9e-3, 9.2e-3, 9.4e-3, 9.6e-3, 1e-2],
                           [False, False, True, True, True, True, True],
                           ["hopf", "", "fold", "", "", "", ""])


def test_the_cycle_drawn_is_the_stable_one_midway_below_the_linear_critical_speed():
    assert hunting_cycle(SUBCRITICAL) == 4  # 60.5 m/s: midway between 60 and 61 m/s
    # as read back from a CSV file (NaN kinds, text booleans) too
    frame = SUBCRITICAL.assign(kind=SUBCRITICAL["kind"].replace("", np.nan),
                               stable=SUBCRITICAL["stable"].astype(str))
    assert hunting_cycle(frame) == 4


def test_without_a_stable_cycle_below_the_lowest_stable_one_is_drawn():
    supercritical = branch_table([61.0, 61.2, 61.8], [0.0, 1e-3, 3e-3], [True, True, True],
                                 ["hopf", "", ""])
    assert hunting_cycle(supercritical) == 1  # not the Hopf point's centred run
    unstable = branch_table([61.0, 60.5], [0.0, 2e-3], [False, False], ["hopf", ""])
    assert hunting_cycle(unstable) is None
    assert hunting_cycle(unstable.iloc[:0]) is None


def orbit_of(table, i, wheelsets=4):
    """A stand-in orbit of row ``i``: every wheelset on a sine of its amplitude."""
    row = table.iloc[i]
    time = np.linspace(0.0, row["period"], 65)
    phase = 2 * np.pi * time / row["period"]
    outputs = [row[f"amplitude_w{k + 1}"] * np.cos(phase - 0.3 * k) for k in range(wheelsets)]
    labels = [f"y_w{k + 1}" for k in range(wheelsets)]
    return control.TimeResponseData(time, np.array(outputs + [np.zeros_like(time)]),
                                    output_labels=labels + ["Y_1"], issiso=False)


def test_the_cycle_plot_draws_every_wheelset_in_mm_over_one_period():
    orbit = orbit_of(SUBCRITICAL, 4)
    figure = limit_cycle_plot(SUBCRITICAL, orbit=orbit)  # i: the policy's, row 4
    ax = figure.axes[0]
    lines = {line.get_gid(): line for line in ax.get_lines()}
    assert {"y_w1", "y_w2", "y_w3", "y_w4", "flange"} <= set(lines)
    np.testing.assert_allclose(lines["y_w2"].get_ydata(), 1000 * orbit.outputs[1])
    flange = sorted(line.get_ydata()[0] for line in ax.get_lines() if line.get_gid() == "flange")
    assert flange == pytest.approx([-9.1, 9.1])
    assert "[mm]" in ax.get_ylabel() and "[s]" in ax.get_xlabel()
    labels = [text.get_text() for text in ax.get_legend().get_texts()]
    assert labels[:4] == [f"wheelset {k} (y_w{k})" for k in range(1, 5)]
    assert "flange clearance ±9.1 mm" in labels
    title = ax.get_title()
    assert "stable limit cycle at 60.50 m/s" in title and "0.50 m/s below the linear" in title


def test_the_cycle_plot_says_what_it_cannot_draw():
    with pytest.raises(ValueError, match="read back from a file has no orbits"):
        limit_cycle_plot(SUBCRITICAL, 4)
    unstable = SUBCRITICAL.assign(stable=False)
    with pytest.raises(ValueError, match="no stable cycle to draw"):
        limit_cycle_plot(unstable)
    with pytest.raises(ValueError, match=r"i must be a row of the table, 0 \.\. 6, got 7"):
        limit_cycle_plot(SUBCRITICAL, 7, orbit=orbit_of(SUBCRITICAL, 4))
    with pytest.raises(ValueError, match="columns"):
        limit_cycle_plot(pd.DataFrame({"speed": [1.0]}), 0)


# -- the section's words for every status, from hand-made results ---------------------------

def cycles_of(table, status="found", stopped=("range end (1 or 73 m/s)",)):
    rows = table[[c for c in table.columns if c not in LimitCycles.CONTEXT]]
    return LimitCycles(rows.reset_index(drop=True), vehicle="seed", v_min=1.0, v_max=73.0,
                       creep_law="johnson-vermeulen", friction=0.3, flange_clearance=0.0091,
                       flange_stiffness=1.46e7, geometry="uniform", linear_speed=61.0,
                       status=status, stopped=stopped, hopf=("subcritical",) if len(table)
                       else ())


def ramp_of(status, speed):
    time = np.linspace(0.0, 20.0, 41)
    table = pd.DataFrame({"time": time, "speed": 67.1 - np.maximum(time - 5.0, 0.0),
                          "amplitude_w1": np.linspace(9e-3, 0.0, 41),
                          "sum_Y_rms_w1": np.linspace(2e4, 0.0, 41)})
    return RampDown(table, speed=speed, status=status, vehicle="seed", v_start=67.1,
                    v_end=20.1, rate=1.0, threshold=5e-4, window=0.64, settle=5.0,
                    linear_speed=61.0, creep_law="johnson-vermeulen", friction=0.3,
                    flange_clearance=0.0091, flange_stiffness=1.46e7, geometry="uniform")


def with_nonlinear(cycles, ramp=None, note=None, status=None):
    """The canned results (seed's linear part) with a nonlinear part."""
    table = cycles.table
    stable = table[table["stable"]]
    if status is None:
        status = ("no branch found" if not len(table) else
                  "critical" if len(stable) else "no stable cycle")
    lowest = stable.loc[stable["speed"].idxmin()] if len(stable) else None
    result = NonlinearCriticalSpeed(
        vehicle="seed", method="continuation", status=status,
        speed=None if lowest is None else float(lowest["speed"]),
        amplitude=None if lowest is None else float(lowest["amplitude"]),
        frequency=None if lowest is None else float(lowest["frequency"]),
        linear_speed=61.0, hopf=cycles.hopf[0] if cycles.hopf else None, cycles=cycles)
    i = hunting_cycle(result)
    orbit = None if i is None else orbit_of(cycles.to_pandas(), i)
    return dataclasses.replace(canned(), nonlinear_critical_speed=result, nonlinear_ramp=ramp,
                               nonlinear_ramp_note=note, nonlinear_cycle=i,
                               nonlinear_orbit=orbit)


def render(results, folder):
    page = report_html.write_report(results, folder).read_text(encoding="utf-8")
    check_files(folder, page)
    return page


def test_a_subcritical_branch_and_a_ramp_that_stops(tmp_path, quick):
    results = with_nonlinear(cycles_of(SUBCRITICAL), ramp_of("stopped", 57.3))
    page = render(results, tmp_path / "r")
    text = words(section(page))
    assert "the nonlinear critical speed, is 60.00 m/s (216.0 km/h), 1.00 m/s below" in text
    assert "The Hopf bifurcation is subcritical" in text
    assert "the hunting stops at 57.3 m/s" in text and "2.7 m/s below the nonlinear" in text
    assert "row 4 of the branch table, at 60.50 m/s, 0.50 m/s below" in text
    assert "7 points, one of them a fold" in text
    headline = words(section(page, "headline"))
    assert "Nonlinear critical speed 60.0 m/s (216.0 km/h), 1.00 m/s below the linear one" \
        in headline
    assert "hunting stops at 57.3 m/s" in headline
    assert 'the section "Nonlinear hunting" computes it' in page
    assert "railss linear lateral model and its nonlinear hunting" in page
    manifest = json.loads((tmp_path / "r" / "data" / "manifest.json").read_text())
    assert {f["name"] for f in manifest["figures"] if f["section"] == "nonlinear"} == {
        "bifurcation", "limit_cycle"}
    table = pd.read_csv(tmp_path / "r" / "data" / "nonlinear_critical_speed.csv")
    assert table.loc[0, "gap"] == 1.0 and table.loc[0, "ramp_speed"] == 57.3


def test_no_branch_found_is_said_in_words(tmp_path, quick):
    why = ("no branch found: the equations are linear (linear creep, uniform geometry, no "
           "flange in reach): their periodic orbits are not isolated",)
    empty = cycles_of(SUBCRITICAL.iloc[:0], status="no branch found", stopped=why)
    page = render(with_nonlinear(empty, ramp_of("still hunting", np.nan)), tmp_path / "r")
    text = words(section(page))
    assert "No branch of limit cycles was found" in text
    assert "it found no branch (no branch found: the equations are linear" in text
    assert "the vehicle was still hunting at the ramp's end, 20.1 m/s" in text
    assert "Without a branch there is no limit cycle to draw" in text
    assert "No nonlinear critical speed: no branch found" in words(section(page, "headline"))
    assert not (tmp_path / "r" / "figures" / "limit_cycle.png").exists()
    # the empty table reloads to the same (empty) table
    assert_same_table(reloaded(tmp_path / "r" / "data" / "limit_cycles.csv"),
                      empty.to_pandas())


def test_no_stable_cycle_and_no_ramp_are_said_in_words(tmp_path, quick):
    unstable = cycles_of(SUBCRITICAL.assign(stable=False))
    page = render(with_nonlinear(unstable, None, note="it derailed: wheelset 1 at 20 mm"),
                  tmp_path / "r")
    text = words(section(page))
    assert "No cycle on the branch found is stable" in text
    assert "No ramp-down: it derailed: wheelset 1 at 20 mm." in text
    assert "No cycle of the branches found is stable, so no limit cycle is drawn" in text
    assert not (tmp_path / "r" / "data" / "ramp_down.csv").exists()
    assert json.loads((tmp_path / "r" / "data" / "summary.json").read_text())["nonlinear"][
        "ramp_status"] == "not run"


def test_incomplete_settings_are_said_in_words(tmp_path, quick):
    results = canned()
    study = results.study
    study.nonlinear_skipped = "flange_clearance is needed: give flange_clearance= ..."
    page = render(results, tmp_path / "r")
    assert "nonlinear" in sections(tmp_path / "r")
    assert "not complete: flange_clearance is needed" in words(section(page))


def test_a_ramp_that_does_not_hunt_is_said_in_words(tmp_path, quick):
    page = render(with_nonlinear(cycles_of(SUBCRITICAL), ramp_of("no hunting", np.nan)),
                  tmp_path / "r")
    assert "the vehicle did not hunt at the start speed: the disturbance died out" in words(
        section(page))


@pytest.fixture
def unstable_branch(monkeypatch):
    """The study's continuation replaced by a hand-made branch without a stable cycle (the
    study's own work on it is what is tested, not the continuation)."""
    result = with_nonlinear(cycles_of(SUBCRITICAL.assign(stable=False))).nonlinear_critical_speed
    monkeypatch.setattr(railss.hunting, "nonlinear_critical_speed", lambda *a, **k: result)
    return result


def test_a_derailing_ramp_is_a_note_not_a_failure(monkeypatch, unstable_branch):
    def derails(vehicle, v_start, **options):
        raise DerailmentError(f"wheelset 1 beyond its flange at {v_start:.1f} m/s")

    monkeypatch.setattr(railss.hunting, "ramp_down", derails)
    results = small_study(wheelset()).run(progress=False)
    assert results.nonlinear_critical_speed is unstable_branch
    assert results.nonlinear_ramp is None and results.nonlinear_cycle is None
    assert results.nonlinear_ramp_note == "it derailed: wheelset 1 beyond its flange at 67.1 m/s"


def test_no_linear_critical_speed_no_ramp(monkeypatch, unstable_branch):
    monkeypatch.setattr(railss.hunting, "nonlinear_critical_speed",
                        lambda *a, **k: dataclasses.replace(unstable_branch, linear_speed=None))
    monkeypatch.setattr(railss.hunting, "ramp_down", None)  # not called
    results = small_study(wheelset(), ramp_rate=2.0).run(progress=False)
    assert results.nonlinear_ramp is None
    assert results.nonlinear_ramp_note.startswith("no linear critical speed from 20 m/s")
