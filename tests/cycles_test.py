"""Limit cycles by continuation (issue 19): the branch from the Hopf point, its Floquet
stability against long simulations, the nonlinear critical speed and the bifurcation diagram.

The wheelset on springs (layout ``wheelset``) of the seed coach carries the checks that need
a whole branch: its Hopf point at 132.5 m/s is subcritical, the branch meets the flange at
once and turns stable there, a few seconds of work. The seed coach's own branch (a minute:
scripts/bench_nonlinear.py) is the slow test at the end.
"""

import json
import math

import control
import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

import railss
from railss import _files
from railss.cli import main
from railss.hunting import limit_cycles, nonlinear_critical_speed
from railss.hunting.cycles import LimitCycles
from railss.hunting.critical import NonlinearCriticalSpeed
from railss.hunting_plot import bifurcation_plot

FLANGE = dict(friction=0.3, flange_clearance=0.0091, flange_stiffness=1.46e7,
              creep_law="johnson-vermeulen")


@pytest.fixture(scope="module")
def wheelset():
    return railss.load_vehicle("seed").replace(layout="wheelset")


@pytest.fixture(scope="module")
def cycles(wheelset):
    return limit_cycles(wheelset, 100.0, 150.0, **FLANGE)


def _settled(vehicle, v, x0, duration, periods_of=0.137):
    """Amplitude of y_w1 [m] and period [s] over the last ten periods (of about
    ``periods_of`` [s]) of a long run."""
    run = railss.simulate_nonlinear(vehicle, v, None, duration, initial_state=x0, **FLANGE)
    t, y = run.time, run.states[list(run.state_labels).index("y_w1")]
    last = t > duration - 10 * periods_of
    up = np.nonzero((y[:-1] < 0) & (y[1:] >= 0) & last[1:])[0]
    crossings = t[up] - y[up] * (t[up + 1] - t[up]) / (y[up + 1] - y[up])
    return float(np.abs(y[last]).max()), float(np.diff(crossings).mean())


def test_the_branch_starts_at_the_hopf_point_and_its_amplitude_goes_to_zero_there(
        cycles, wheelset):
    hopf = railss.hopf_crossings(wheelset, 100.0, 150.0).to_pandas().iloc[0]
    table = cycles.table
    assert cycles.status == "found" and table["kind"].iloc[0] == "hopf"
    assert table["speed"].iloc[0] == hopf.speed and table["amplitude"].iloc[0] == 0.0
    assert table["frequency"].iloc[0] == pytest.approx(hopf.frequency, rel=1e-9)
    # the first cycles: amplitude linear in the speed (the saturation is |creep| x creep),
    # extrapolated to zero amplitude at the Hopf speed
    first = table.iloc[1:4]
    slope, at_zero = np.polyfit(first["amplitude"], first["speed"], 1)
    assert at_zero == pytest.approx(hopf.speed, abs=2e-4)
    assert first["amplitude"].iloc[0] == pytest.approx(2e-4, rel=1e-2)
    assert cycles.hopf == ("subcritical",) and slope < 0  # cycles below the Hopf speed


def test_the_trivial_floquet_multiplier_is_one_on_every_point(cycles):
    assert len(cycles) > 20
    assert cycles.table["trivial"].max() < 1e-6


def test_the_table_has_the_columns_and_the_context(cycles):
    frame = cycles.to_pandas()
    assert list(cycles.table.columns) == [
        "branch", "speed", "period", "frequency", "amplitude", "amplitude_w1", "floquet",
        "trivial", "stable", "kind"]
    assert frame["vehicle"].iloc[0] == "seed" and frame["flange_clearance"].iloc[0] == 0.0091
    assert frame["linear_speed"].iloc[0] == pytest.approx(132.54, abs=0.01)
    np.testing.assert_allclose(cycles.table["frequency"] * cycles.table["period"], 1.0)
    assert cycles.stopped == ("range end (v_max = 150 m/s)",)
    assert set(cycles.table["kind"]) == {"hopf", "fold", ""}


@pytest.mark.slow
def test_the_stable_branch_is_what_long_simulations_settle_on(cycles, wheelset):
    """At a speed between the fold and the linear critical speed and at one above it, a run
    started on the stable cycle at a higher speed settles on the branch's cycle."""
    table = cycles.table
    fold = table.index[table["kind"] == "fold"][0]
    hopf_speed = table["speed"].iloc[0]
    stable = table[table["stable"] & (table.index > fold)]
    between = stable[stable["speed"] < hopf_speed].index[-1]
    above = stable[stable["speed"] > hopf_speed + 1.0].index[0]
    for row in (between, above):
        start = cycles.states[row + 4]  # the cycle at a higher speed
        assert table["speed"].iloc[row + 4] > table["speed"].iloc[row]
        amplitude, period = _settled(wheelset, table["speed"].iloc[row], start, 15.0)
        assert amplitude == pytest.approx(table["amplitude"].iloc[row], rel=1e-2)
        assert period == pytest.approx(table["period"].iloc[row], rel=5e-3)


def test_below_the_fold_the_hunting_dies(cycles, wheelset):
    table = cycles.table
    fold = table[table["kind"] == "fold"].iloc[0]
    run = railss.simulate_nonlinear(wheelset, fold.speed - 5.0, None, 15.0,
                                    initial_state=cycles.states[fold.name], **FLANGE)
    y = run.states[0]
    assert np.abs(y[run.time > 14.0]).max() < 1e-3 * fold.amplitude


def test_an_orbit_is_one_period_of_the_nonlinear_simulation(cycles):
    row = int(np.nonzero(cycles.table["stable"] & (cycles.table["kind"] == ""))[0][3])
    orbit = cycles.orbit(row)
    assert isinstance(orbit, control.TimeResponseData)
    assert orbit.time[-1] == pytest.approx(cycles.table["period"].iloc[row], rel=1e-12)
    start, end = orbit.states[:, 0], orbit.states[:, -1]
    assert np.abs(end - start).max() < 1e-6 * np.abs(start).max()
    y = orbit.states[list(orbit.state_labels).index("y_w1")]
    assert np.abs(y).max() == pytest.approx(cycles.table["amplitude"].iloc[row], rel=1e-4)
    assert "Y_1" in orbit.output_labels
    assert np.all(cycles.orbit(0).states == 0.0)  # the Hopf point: the centred run
    with pytest.raises(ValueError, match="row of the table"):
        cycles.orbit(len(cycles))


@pytest.mark.slow
def test_the_nonlinear_critical_speed_is_the_fold(cycles, wheelset):
    result = nonlinear_critical_speed(wheelset, v_max=134.0, **FLANGE)
    assert isinstance(result, NonlinearCriticalSpeed)
    fold = cycles.table[cycles.table["kind"] == "fold"].iloc[0]
    assert result.status == "critical" and result.method == "continuation"
    assert result.speed == pytest.approx(fold.speed, abs=5e-3)
    assert result.amplitude == pytest.approx(fold.amplitude, rel=1e-3)
    assert result.linear_speed == pytest.approx(cycles.linear_speed, rel=1e-12)
    assert result.hopf == "subcritical" and 0 < result.gap < 0.1
    row = result.to_pandas()
    assert len(row) == 1 and row["speed"].iloc[0] == result.speed
    assert row["hopf"].iloc[0] == "subcritical"
    assert "nonlinear critical speed" in str(result)
    assert isinstance(result.cycles, LimitCycles) and result.cycles.v_max == 134.0


def test_a_branch_stops_where_a_wheelset_would_climb_its_flange(wheelset):
    """A soft flange lets the cycles grow past clearance + defaults["nonlinear.derailment"]:
    the branch stops there, its last point inside."""
    soft = dict(FLANGE, flange_stiffness=3e5)
    cycles = limit_cycles(wheelset, 100.0, 150.0, **soft)
    limit = 0.0091 + railss.defaults["nonlinear.derailment"]
    assert cycles.stopped == (f"derailment (amplitude beyond {1000 * limit:.1f} mm)",)
    assert 0.8 * limit < cycles.table["amplitude"].max() <= limit


def test_a_linear_system_has_no_branch():
    """Linear creep, uniform geometry and no flange (clearance inf): the cycles at the Hopf
    speed are a continuum, not a branch, and limit_cycles says so."""
    cycles = limit_cycles("seed", 50.0, 70.0, creep_law="linear", flange_clearance=math.inf,
                          flange_stiffness=1.46e7)
    assert cycles.status == "no branch found" and len(cycles) == 0
    assert "linear" in cycles.stopped[0]
    assert "amplitude_w4" in cycles.table.columns and len(cycles.to_pandas()) == 0
    result = nonlinear_critical_speed("seed", v_max=70.0, creep_law="linear",
                                      flange_clearance=math.inf, flange_stiffness=1.46e7)
    assert result.status == "no branch found" and result.speed is None
    assert math.isnan(result.to_pandas()["speed"].iloc[0])


def test_no_hopf_crossing_in_the_range_is_no_branch():
    cycles = limit_cycles("seed", 10.0, 50.0, **FLANGE)
    assert cycles.status == "no branch found"
    assert cycles.stopped == ("no branch found: no Hopf crossing in 10 .. 50 m/s",)
    figure = bifurcation_plot(cycles)
    assert "no branch" in " ".join(t.get_text() for t in figure.axes[0].texts)


def test_bad_arguments_are_refused_before_any_work():
    with pytest.raises(ValueError, match="branches must be one of.*did you mean 'critical'"):
        limit_cycles("seed", branches="critcal", **FLANGE)
    with pytest.raises(ValueError, match="max_points"):
        limit_cycles("seed", max_points=0, **FLANGE)
    with pytest.raises(ValueError, match="v_min < v_max"):
        limit_cycles("seed", 80.0, 60.0, **FLANGE)
    with pytest.raises(ValueError, match="progress"):
        limit_cycles("seed", progress="yes", **FLANGE)
    with pytest.raises(ValueError, match="unknown method 'ramp'.*did you mean 'ramp-down'"):
        nonlinear_critical_speed("seed", method="ramp", **FLANGE)


def test_the_ramp_down_method():
    result = nonlinear_critical_speed("seed", method="ramp-down", **FLANGE)
    assert result.method == "ramp-down" and result.status == "critical"
    assert result.speed == result.ramp.speed < result.linear_speed == result.ramp.linear_speed
    assert result.cycles is None and result.amplitude is None
    with pytest.raises(ValueError, match="ramp"):
        result.plot()


def test_the_bifurcation_diagram(cycles, tmp_path):
    figure = cycles.plot()
    assert isinstance(figure, Figure)
    ax = figure.axes[0]
    gids = {line.get_gid() for line in ax.get_lines()}
    assert {"stable", "unstable", "hopf", "fold", "linear_speed", "nonlinear_speed"} <= gids
    stable = [line for line in ax.get_lines() if line.get_gid() == "stable"]
    assert all(line.get_linestyle() == "-" for line in stable)
    assert all(line.get_linestyle() == "--" for line in ax.get_lines()
               if line.get_gid() == "unstable")
    # amplitude in mm against speed in m/s
    hopf, = [line for line in ax.get_lines() if line.get_gid() == "hopf"]
    assert hopf.get_xdata()[0] == cycles.table["speed"].iloc[0] and hopf.get_ydata()[0] == 0.0
    fold = cycles.table[cycles.table["kind"] == "fold"].iloc[0]
    nonlinear, = [line for line in ax.get_lines() if line.get_gid() == "nonlinear_speed"]
    assert nonlinear.get_xdata()[0] == pytest.approx(fold.speed)
    assert "mm" in ax.get_ylabel() and "m/s" in ax.get_xlabel()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(label.startswith("linear critical speed of the centred run 132.54")
               for label in labels)
    # the table read back from CSV draws the same, and a ramp goes over it
    path = _files.write_csv(cycles.to_pandas(), tmp_path / "cycles.csv", index=False)
    frame = pd.read_csv(path)
    ramp = pd.DataFrame({"speed": np.linspace(140.0, 120.0, 50),
                         "amplitude_w1": np.linspace(0.0095, 0.0, 50)})
    again = bifurcation_plot(frame, ramp=ramp)
    lines = again.axes[0].get_lines()
    assert {line.get_gid() for line in lines} >= gids | {"ramp"}
    ramp_line, = [line for line in lines if line.get_gid() == "ramp"]
    np.testing.assert_allclose(ramp_line.get_ydata(), 1000 * ramp["amplitude_w1"])
    assert len([t for t in again.axes[0].get_legend().get_texts()]) == len(labels) + 1
    _files.save_figure(again, tmp_path / "bifurcation.png")


@pytest.mark.slow
def test_the_seed_coach_hunts_just_below_its_linear_critical_speed():
    """The seed coach (scripts/bench_nonlinear.py): the subcritical branch from 60.99 m/s meets
    the flanges near 9.1 mm, folds several times there and turns stable at 59.96 m/s."""
    result = nonlinear_critical_speed("seed", v_max=62.0, **FLANGE)
    assert result.hopf == "subcritical"
    assert result.linear_speed == pytest.approx(60.989, abs=1e-3)
    assert result.speed == pytest.approx(59.957, abs=0.05)
    assert result.amplitude == pytest.approx(9.37e-3, rel=1e-2)
    table = result.cycles.table
    assert table["trivial"].max() < 1e-6
    # long runs settle on the stable cycles between the fold and the linear critical speed
    # and above it, each started from the stable cycle at a higher speed
    stable = table[table["stable"] & (table.index > table.index[table["kind"] == "fold"][-1])]
    between = stable[(stable["speed"] < result.linear_speed)
                     & (stable["floquet"] < 0.92)].index[0]
    above = stable[stable["speed"] > result.linear_speed].index[0]
    vehicle = railss.load_vehicle("seed")
    for row in (between, above):
        higher = min(row + 2, stable.index[-1])
        assert table["speed"].iloc[higher] > table["speed"].iloc[row]
        amplitude, period = _settled(vehicle, table["speed"].iloc[row],
                                     result.cycles.states[higher], 40.0, periods_of=0.32)
        assert amplitude == pytest.approx(table["amplitude"].iloc[row], rel=1e-2)
        assert period == pytest.approx(table["period"].iloc[row], rel=5e-3)
    # and below the fold the hunting dies
    run = railss.simulate_nonlinear(vehicle, result.speed - 3.0, None, 30.0,
                                    initial_state=result.cycles.states[stable.index[0]],
                                    **FLANGE)
    y = run.states[list(run.state_labels).index("y_w1")]
    assert np.abs(y[run.time > 28.0]).max() < 1e-2 * result.amplitude


# --- the commands -----------------------------------------------------------------------------

FLANGE_ARGS = ["--friction", "0.3", "--flange-clearance", "0.0091", "--flange-stiffness",
               "1.46e7", "--creep-law", "johnson-vermeulen"]


@pytest.fixture(scope="module")
def wheelset_file(wheelset, tmp_path_factory):
    path = tmp_path_factory.mktemp("vehicle") / "wheelset.toml"
    wheelset.to_toml(path)
    return path


def test_the_bifurcation_command_writes_the_branches_and_their_diagram(wheelset_file, cycles,
                                                                      tmp_path, capsys):
    csv, png = tmp_path / "cycles.csv", tmp_path / "cycles.png"
    code = main(["bifurcation", "--vehicle", str(wheelset_file), "--v-min", "100",
                 "--v-max", "150", *FLANGE_ARGS, "--csv", str(csv), "--plot", str(png),
                 "--json", "-q"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "found" and data["branches"][0]["hopf"] == "subcritical"
    assert data["lowest_stable_speed"] == pytest.approx(cycles.lowest_stable_speed, rel=1e-9)
    assert data["branches"][0]["folds"] == pytest.approx(
        list(cycles.table[cycles.table["kind"] == "fold"]["speed"]), rel=1e-9)
    table = pd.read_csv(csv)
    assert len(table) == len(cycles) and png.stat().st_size > 10_000
    code = main(["bifurcation", "--vehicle", str(wheelset_file), "--v-min", "100",
                 "--v-max", "150", *FLANGE_ARGS, "-q"])
    out = capsys.readouterr().out
    assert code == 0 and "subcritical Hopf at 132.54 m/s" in out and "range end" in out


def test_critical_speed_nonlinear_prints_both_speeds(wheelset_file, cycles, capsys):
    code = main(["critical-speed", "--vehicle", str(wheelset_file), "--nonlinear",
                 "--v-max", "150", *FLANGE_ARGS, "--json", "-q"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert data["method"] == "continuation" and data["hopf"] == "subcritical"
    assert data["speed"] == pytest.approx(cycles.lowest_stable_speed, rel=1e-9)
    assert data["gap"] == pytest.approx(data["linear_speed"] - data["speed"])
    code = main(["critical-speed", "--vehicle", str(wheelset_file), "--nonlinear",
                 "--v-max", "150", *FLANGE_ARGS, "-q"])
    out = capsys.readouterr().out
    assert code == 0 and "nonlinear critical speed 132.49 m/s" in out and "gap" in out


@pytest.mark.parametrize("argv, message", [
    (["bifurcation", "--v-min", "80", "--v-max", "60"], "v_min"),
    (["bifurcation", "--friction", "2"], "friction"),
    (["bifurcation", "--flange-clearance", "9.1"], "give metres"),
    (["critical-speed", "--nonlinear", "ramp", "--friction", "0.3"], "invalid choice"),
])
def test_bad_nonlinear_commands_are_one_line_and_write_nothing(tmp_path, capsys, argv, message):
    csv = tmp_path / "cycles.csv"
    extra = ["--csv", str(csv)] if argv[0] == "bifurcation" else []
    try:
        code = main([*argv, "--flange-stiffness", "1.46e7", *extra])
    except SystemExit as usage:  # argparse's own: the usage, then one line
        code = usage.code
    err = capsys.readouterr().err
    assert code in (1, 2) and message in err, err
    assert not csv.exists()
