"""The command line: output, --json shape and exit codes (0 ok, 1 explained failure, 2 usage)."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from railss.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_critical_speed_of_the_seed(capsys):
    code, out, err = run(capsys, "critical-speed", "--vehicle", "seed")
    assert code == 0 and err == ""
    assert "61.0 m/s" in out and "219.6 km/h" in out and "3.19" in out


def test_critical_speed_json(capsys):
    code, out, _ = run(capsys, "critical-speed", "--vehicle", "seed", "--json")
    data = json.loads(out)
    assert code == 0
    assert data["status"] == "critical" and data["vehicle"] == "seed"
    assert data["speed"] == pytest.approx(61.0, abs=0.05)
    assert {"frequency", "wavelength", "intervals", "v_min", "v_max"} <= set(data)


def test_printed_table_is_plainly_unstable(capsys):
    code, out, _ = run(capsys, "critical-speed", "--vehicle", "seed-printed")
    assert code == 0
    assert "UNSTABLE already at the lowest speed" in out
    assert "unstable between (m/s): 1.0-6.5, 7.9-150.0" in out  # its one stable window
    assert "vehicle note: Seed paper appendix as printed" in out


def test_unstable_from_the_lowest_speed_says_so_then_lists_its_crossings(capsys):
    """Unstable at v_min is a finding; the crossings further up follow it, and nothing says
    there are none (issue 16: "no crossing in 1-150 m/s" above 8 crossings)."""
    code, out, _ = run(capsys, "critical-speed", "--vehicle", "seed-printed")
    _, json_out, _ = run(capsys, "critical-speed", "--vehicle", "seed-printed", "--json")
    crossings = json.loads(json_out)["crossings"]
    assert code == 0 and len(crossings) == 8
    assert "no crossing" not in out and "no pole crosses" not in out
    assert out.splitlines()[0].endswith(
        "UNSTABLE already at the lowest speed searched, 1 m/s: a critical speed, if there is "
        "one, lies below 1 m/s")
    assert ("then 8 crossings of the imaginary axis in 1-150 m/s, at (m/s): 4.9 stabilising, "
            "6.5 stabilising, 7.9 destabilising,") in out
    assert out.index("crossings of the imaginary axis") < out.index("unstable between")


def test_method_choice_and_the_grid_window(capsys):
    # The wide range: the exact method keeps the printed table's stable window, a 24-point grid
    # search (step 13 m/s) steps over it and says it is a search.
    code, out, _ = run(capsys, "critical-speed", "-V", "seed-printed", "--v-max", "300")
    assert code == 0 and "1.0-6.5, 7.9-300.0" in out and "exact" in out
    code, out, _ = run(capsys, "critical-speed", "-V", "seed-printed", "--v-max", "300",
                       "--method", "grid")
    assert code == 0 and "grid search" in out
    code, out, _ = run(capsys, "critical-speed", "--method", "grid", "--json")
    assert json.loads(out)["method"] == "grid"
    with pytest.raises(SystemExit) as exit_:
        run(capsys, "critical-speed", "--method", "fast")
    assert exit_.value.code == 2 and "invalid choice" in capsys.readouterr().err


def test_unstable_from_a_high_v_min_points_below(capsys):
    code, out, _ = run(capsys, "critical-speed", "--v-min", "70")
    assert code == 0
    assert "a critical speed, if there is one, lies below 70 m/s" in out
    assert "vehicle note" not in out  # the seed's note is about its repairs, not this


def test_stable_range(capsys):
    code, out, _ = run(capsys, "critical-speed", "--v-max", "50")
    assert code == 0 and "stable over the whole range 1-50 m/s" in out


def test_bad_vehicle_is_exit_1_on_stderr(capsys):
    code, out, err = run(capsys, "critical-speed", "--vehicle", "sed")
    assert code == 1 and out == ""
    assert "did you mean 'seed'" in err


def test_bad_range_is_exit_1(capsys):
    code, _, err = run(capsys, "critical-speed", "--v-min", "0")
    assert code == 1 and "v_min must be finite and > 0" in err


@pytest.mark.slow
def test_usage_error_is_exit_2():
    done = subprocess.run([sys.executable, "-m", "railss.cli", "critical-speed", "--bogus"],
                          capture_output=True, text=True)
    assert done.returncode == 2 and "unrecognized arguments: --bogus" in done.stderr


@pytest.mark.slow
def test_help_lists_the_commands():
    done = subprocess.run([sys.executable, "-m", "railss.cli", "--help"], capture_output=True,
                          text=True)
    assert done.returncode == 0 and "critical-speed" in done.stdout


def _strict_json(text):
    """``text`` parsed as strict JSON: a bare NaN, Infinity or -Infinity fails the test."""
    return json.loads(text, parse_constant=lambda constant: pytest.fail(
        f"{constant} is not JSON"))


@pytest.mark.parametrize("argv", [
    ["conicity", "--amplitudes", "1:8:15"],  # NaN beyond flange contact
    ["critical-speed", "--vehicle", "seed-printed"], ["critical-speed", "--v-max", "50"],
    ["critical-speed", "--v-min", "70", "--method", "grid"],
    ["modes", "--speed", "50", "--all"], ["ride", "--speed", "40"]])
def test_every_json_output_is_strict(capsys, argv):
    code, out, _ = run(capsys, *argv, "--json")
    assert code == 0
    _strict_json(out)


def test_a_missing_conicity_is_null_with_its_reason(capsys):
    code, out, _ = run(capsys, "conicity", "--amplitudes", "1:8:15", "--json")
    rows = _strict_json(out)["table"]
    missing = [row for row in rows if row["conicity"] is None]
    assert code == 0 and [row["amplitude_mm"] for row in missing] == [6.5, 7.0, 7.5, 8.0]
    assert all("flange contact" in row["note"] for row in missing)
    assert all(row["note"] is None for row in rows if row["conicity"] is not None)


HEAVY = ("numpy", "scipy", "pandas", "control", "matplotlib")


@pytest.mark.parametrize("argv", [["--help"], ["--version"], ["sweep", "--help"],
                                  ["conicity", "--help"], ["report", "--help"]])
def test_help_and_version_load_no_analysis(argv):
    """``railss --help`` parses the command line before importing numpy, python-control or
    matplotlib (issue 16); scripts/bench_cli.py times it."""
    code = ("import sys\n"
            f"sys.argv = ['railss', *{argv!r}]\n"
            "from railss.cli import main\n"
            "try:\n    main()\nexcept SystemExit as done:\n    assert done.code == 0, done\n"
            "print(' '.join(sorted(m for m in sys.modules if m.split('.')[0] in "
            f"{HEAVY!r} or m.startswith('railss.'))), file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True)
    loaded = done.stderr.split()
    assert not [m for m in loaded if m.split(".")[0] in HEAVY], loaded
    assert set(loaded) <= {"railss.cli", "railss.config", "railss._files"}, loaded


def test_import_railss_loads_no_analysis():
    code = ("import sys, railss\n"
            f"print(' '.join(m for m in sys.modules if m.split('.')[0] in {HEAVY!r}))")
    loaded = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            check=True).stdout.split()
    assert loaded == []


PNG = b"\x89PNG\r\n\x1a\n"


def test_locus_writes_a_figure_and_its_branches(capsys, tmp_path):
    png, csv = tmp_path / "locus.png", tmp_path / "locus.csv"
    code, out, err = run(capsys, "locus", "--v-min", "20", "--v-max", "80", "--n-speeds",
                         "40", "--out", str(png), "--csv", str(csv))
    assert (code, out, err) == (0, "", "")  # quiet by default
    assert png.read_bytes()[:8] == PNG
    import pandas as pd
    frame = pd.read_csv(csv)
    assert {"speed", "branch"} <= set(frame.columns)
    assert frame["speed"].min() == pytest.approx(20.0) and frame["speed"].max() == 80.0


def test_sweep_over_conicity(capsys, tmp_path):
    csv, png = tmp_path / "sweep.csv", tmp_path / "sweep.png"
    code, out, _ = run(capsys, "sweep", "--parameter", "gamma", "--values", "0.02,0.04,0.2",
                       "--out", str(csv), "--plot", str(png))
    assert code == 0 and out == ""
    import pandas as pd
    table = pd.read_csv(csv)
    assert list(table.columns) == ["value", "critical_speed", "frequency", "wavelength",
                                   "mode", "status", "parameter", "unit", "description",
                                   "vehicle", "v_min", "v_max"]  # the file says what it is
    assert set(table["parameter"]) == {"gamma"} and set(table["vehicle"]) == {"seed"}
    assert table["value"].tolist() == [0.02, 0.04, 0.2]
    assert table["critical_speed"][1] == pytest.approx(61.0, abs=0.05)
    assert table["critical_speed"].is_monotonic_decreasing
    assert png.read_bytes()[:8] == PNG


def test_sweep_prints_csv_without_out(capsys):
    code, out, _ = run(capsys, "sweep", "--values", "0.04:0.08:2")
    assert code == 0 and out.splitlines()[0].startswith("value,critical_speed")
    assert len(out.splitlines()) == 3


def test_sweep_bad_values_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as info:
        main(["sweep", "--values", "0.02:0.4"])
    assert info.value.code == 2
    assert "is not START:STOP:N" in capsys.readouterr().err


def test_sweep_unknown_parameter(capsys):
    code, _, err = run(capsys, "sweep", "--parameter", "gama", "--values", "0.1")
    assert code == 1 and "did you mean 'gamma'" in err


def test_modes_json(capsys):
    code, out, _ = run(capsys, "modes", "--speed", "50", "--json")
    rows = json.loads(out)
    assert code == 0 and rows
    assert set(rows[0]) == {"frequency_hz", "damping_ratio", "label", "dominant",
                            "dominant_share"}
    assert all(r["damping_ratio"] < 1 for r in rows)
    assert min(r["damping_ratio"] for r in rows) > 0  # stable at 50 m/s


def test_modes_text_names_the_vehicle_and_speed(capsys):
    code, out, _ = run(capsys, "modes", "--speed", "50")
    assert code == 0 and out.splitlines()[0] == "modes of seed at 50 m/s (180.0 km/h)"


def test_modes_rejects_zero_speed(capsys):
    code, _, err = run(capsys, "modes", "--speed", "0")
    assert code == 1 and "speed must be finite and > 0" in err


def test_bode_and_simulate_and_ride(capsys, tmp_path):
    png = tmp_path / "bode.png"
    assert run(capsys, "bode", "--speed", "30", "50", "--output", "y_w1", "--out",
               str(png))[0] == 0
    assert png.read_bytes()[:8] == PNG
    csv = tmp_path / "sim.csv"
    code, _, _ = run(capsys, "simulate", "--speed", "50", "--duration", "1", "--output",
                     "y_w1", "y_c", "--out", str(csv))
    assert code == 0
    import pandas as pd
    frame = pd.read_csv(csv)
    assert list(frame.columns) == ["time", "eta1", "eta2", "eta3", "eta4", "y_w1", "y_c"]
    assert frame["time"].iloc[-1] == pytest.approx(1.0, rel=1e-3)
    assert frame["eta1"].abs().max() == pytest.approx(1e-3, rel=1e-3)  # --eta0 default
    code, out, _ = run(capsys, "ride", "--speed", "50", "--track", "fra5", "--json")
    data = json.loads(out)
    assert code == 0 and data["track"] == "fra5" and 1 < data["ride_index"] < 5
    code, out, _ = run(capsys, "ride", "--speed", "50", "--z", "-1.0", "--json")
    assert json.loads(out)["ride_index"] != data["ride_index"]  # roll adds at floor level


def test_simulate_bad_output_name(capsys, tmp_path):
    code, _, err = run(capsys, "simulate", "--speed", "50", "--output", "y_w9",
                       "--out", str(tmp_path / "x.csv"))
    assert code == 1 and "unknown output 'y_w9'" in err
    assert not (tmp_path / "x.csv").exists()


def test_ride_unknown_track(capsys):
    code, _, err = run(capsys, "ride", "--track", "fra55")
    assert code == 1 and "did you mean 'fra5'" in err


@pytest.mark.slow
def test_seed_figures_script_runs(tmp_path):
    done = subprocess.run([sys.executable, "scripts/seed_figures.py", "--out-dir",
                           str(tmp_path)], capture_output=True, text=True,
                          cwd=Path(__file__).parents[1])
    assert done.returncode == 0, done.stderr
    # warnings as the command line shows them (issue 16: a raw UnstableWarning and its line)
    assert done.stderr.startswith("seed_figures.py: warning: simulation at "), done.stderr
    assert all(line.startswith("seed_figures.py: warning: ")
               for line in done.stderr.splitlines()) and "UnstableWarning" not in done.stderr
    for name in ("seed_figs_9_15.png", "seed_figs_16_18.png"):
        assert (tmp_path / name).read_bytes()[:8] == PNG


def test_commands_that_write_files_print_nothing(capsys, monkeypatch, tmp_path):
    """README: commands that write files print nothing on stdout (issue 16: report printed its
    path); the report itself is replaced by a stand-in that only says where it wrote."""
    import railss.report_html
    monkeypatch.setattr(railss.report_html, "report",
                        lambda vehicle, out, **kwargs: Path(out) / "report.html")
    code, out, err = run(capsys, "report", "--out", str(tmp_path / "r"))
    assert code == 0 and out == "" and err == ""


@pytest.mark.parametrize("argv, values", [
    (["sweep", "--values", "0.1:0.3:5"], [0.1, 0.15, 0.2, 0.25, 0.3]),
    (["conicity", "--amplitudes", "1:3:5"], [1.0, 1.5, 2.0, 2.5, 3.0]),  # N values, like sweep
    (["conicity"], [1.0 + 0.5 * k for k in range(15)]),  # the default, every 0.5 mm
    (["report", "--time-speeds", "40:60:3"], [40.0, 50.0, 60.0])])
def test_one_range_syntax_start_stop_n(argv, values):
    from railss.cli import build_parser
    parsed = build_parser().parse_args(argv)
    got = parsed.values if argv[0] == "sweep" else (
        parsed.amplitudes if argv[0] == "conicity" else parsed.time_speeds)
    assert list(got) == pytest.approx(values)


@pytest.mark.parametrize("argv, hint", [
    (["sweep", "--values", "0.1:0.3:0.05"], "did you mean 0.1:0.3:5?"),
    (["conicity", "--amplitudes", "1:8:0.5"], "did you mean 1:8:15?")])
def test_a_step_where_n_is_expected_says_what_was_meant(capsys, argv, hint):
    with pytest.raises(SystemExit) as exit_:
        run(capsys, *argv)
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and "N must be a whole number of values" in err and hint in err


def test_help_says_the_range_syntax(capsys):
    for command in ("sweep", "conicity"):
        with pytest.raises(SystemExit):
            main([command, "--help"])
        text = " ".join(capsys.readouterr().out.split())
        assert "START:STOP:N" in text and "from START to STOP, both included" in text


def test_simulate_plots_the_wheelset_and_says_before_a_large_csv(capsys, monkeypatch,
                                                                   tmp_path):
    """issue 16: --plot drew carbody and bogie only; a 1.6 GB CSV was written without a word."""
    import matplotlib.figure
    import railss.cli
    import railss.response_plot
    drawn = []

    def plot(result, outputs=None, **kwargs):
        drawn.append(outputs)
        return matplotlib.figure.Figure()

    monkeypatch.setattr(railss.response_plot, "time_response_plot", plot)
    monkeypatch.setattr(railss.cli, "LARGE_CSV", 300e3, raising=False)  # bytes: 0.5 s of 56 columns is more, of 6 less
    code, out, err = run(capsys, "simulate", "--speed", "40", "--duration", "0.5", "--out",
                         str(tmp_path / "t.csv"), "--plot", str(tmp_path / "t.png"))
    assert code == 0 and out == "" and drawn == [["y_w1", "psi_w1", "y_w1_ddot"]]
    assert err.startswith("railss simulate: warning: writing about ") and " MB to " in err
    assert err.count("\n") == 1 and "--output NAME" in err
    code, _, err = run(capsys, "simulate", "--speed", "40", "--duration", "0.5", "--output",
                       "y_c", "--out", str(tmp_path / "c.csv"), "--plot",
                       str(tmp_path / "c.png"))
    assert code == 0 and drawn[-1] == ["y_c"] and err == ""


def test_modes_at_the_critical_speed_print_zero_damping_not_rounding_noise(capsys):
    """Issue 16 item 16: at the crossing the solver's damping ratio of the crossing pole is
    rounding noise (about 1e-17); `railss modes` prints it as 0, in text and JSON."""
    import railss

    speed = railss.critical_speed("seed").speed
    code, out, _ = run(capsys, "modes", "--speed", repr(speed), "--json")
    rows = json.loads(out)
    crossing = min(rows, key=lambda row: abs(row["damping_ratio"]))
    assert code == 0 and crossing["damping_ratio"] == 0.0
    code, out, _ = run(capsys, "modes", "--speed", repr(speed))
    assert "e-1" not in out  # no 4.4e-17 in the table


@pytest.mark.parametrize("script", sorted(
    p.name for p in (Path(__file__).parent.parent / "scripts").glob("*.py")
    if not p.name.startswith("bench_")))
def test_every_example_script_shows_warnings_as_the_command_does(script):
    """Issue 16 item 14: an example script's warnings are one line, ``SCRIPT: warning: ...``,
    as the railss command shows them: its run sits inside railss.cli.one_line_warnings."""
    text = (Path(__file__).parent.parent / "scripts" / script).read_text(encoding="utf-8")
    assert f'one_line_warnings("{script}")' in text
