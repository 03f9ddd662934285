"""Issue 12: no lost user files, no tracebacks, no silent NaN. One test (or a few) per item
of the issue, numbered as there; each failed on the main branch before the fix.

Report tests go through the public surface (``railss.report`` and ``railss report``) with
small grids; command-line tests call ``railss.cli.main`` in-process except where the
property is about the process (a traceback, the exit code of Ctrl-C).
"""

import errno
import json
import math
import os
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

import railss
from railss.cli import main
from railss import conicity_grid, report, speed_grid
from railss import report_html
from railss.report_html import MARKER
from report_helpers import quick_save

# railss._files, railss._validate and UnstableWarning are new with issue 12: imported where
# used, so that on the code before it each test fails on its own item, not on an import.

#: A reduced report: the whole report, on few speeds and conicities.
SMALL = dict(speeds=speed_grid(30.0, 90.0, 7), conicities=conicity_grid(0.05, 0.3, 3),
             bode_speeds=(40.0,), time_speeds=(50.0,))


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def one_line_error(err, command):
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"railss {command}: error: "), err
    assert "Traceback" not in err and "np.float64" not in err
    return lines[0]


def tree(folder):
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file()}


@pytest.fixture(scope="module", autouse=True)
def quick():
    """Reports here are about their files and pages, not their figures: figures stand in
    undrawn (report_test.py draws one real report)."""
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(report_html, "save_figure", quick_save)
        yield


#: The second report: speeds of its Bode plots and time responses beyond the range (item 9).
BEYOND = {**SMALL, "bode_speeds": (40.0, 200.0), "time_speeds": (200.0,)}


@pytest.fixture(scope="module")
def second(tmp_path_factory):
    """The seed report over an earlier one, after the user added files to it, through a
    symlink to it (items 1, 9 and 13), with report speeds beyond the range (item 9).

    The earlier one is installed as a report installs its files (:func:`staged`), one of
    them a file the new report does not write. Returns (link, target, the page). Reports
    are slow: one run serves three items.
    """
    base = tmp_path_factory.mktemp("second")
    target = base / "reports" / "g2"
    target.parent.mkdir()
    staged(target, ["report.html", "data/critical_speed.csv", "figures/pole_locus.png",
                    "data/dropped_since.csv"])
    (target / "data" / "my_analysis.csv").write_text("a,b\n1,2\n")
    (target / "figures" / "my_fig.png").write_bytes(b"mine")
    (target / "notes.txt").write_text("notes")
    link = base / "latest"
    link.symlink_to(target, target_is_directory=True)
    page = report("seed", link, **BEYOND).read_text()
    return link, target, page


# -- 1. the report never deletes a user's file ------------------------------------------------

@pytest.mark.slow
def test_1_user_files_inside_an_earlier_report_survive(second):
    _, folder, page = second
    assert (folder / "data" / "my_analysis.csv").read_text() == "a,b\n1,2\n"
    assert (folder / "figures" / "my_fig.png").read_bytes() == b"mine"
    assert (folder / "notes.txt").read_text() == "notes"
    assert "200 m/s" in (folder / "report.html").read_text()  # the new report is in place
    assert not (folder / "data" / "dropped_since.csv").exists()  # railss's, not written again
    assert sorted(p.name for p in folder.parent.iterdir()) == ["g2"]  # no staging left


def staged(out, files, marker=MARKER, **contents):
    """Install a directory of ``files`` at ``out`` as the report does (railss._files)."""
    from railss import _files
    staging = _files.Staging(out)
    for name in files:
        (staging.path / name).parent.mkdir(parents=True, exist_ok=True)
        (staging.path / name).write_text(contents.get(name.replace("/", "_").replace(".", "_"),
                                                       "railss"))
    (staging.path / marker).write_text("{}")
    staging.install(marker)


def test_1_force_into_a_user_directory_keeps_its_files(tmp_path):
    folder = tmp_path / "mine"
    (folder / "data").mkdir(parents=True)
    (folder / "data" / "mine.csv").write_text("precious")
    staged(folder, ["report.html", "data/a.csv", "data/b.csv"])
    assert (folder / "data" / "mine.csv").read_text() == "precious"
    marker = json.loads((folder / MARKER).read_text())
    assert "data/mine.csv" not in marker["files"] and "data/b.csv" in marker["files"]
    staged(folder, ["report.html", "data/a.csv"])  # b.csv is railss's and no longer written
    assert (folder / "data" / "mine.csv").read_text() == "precious"
    assert not (folder / "data" / "b.csv").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mine"]


def test_1_a_pure_report_is_replaced_whole(tmp_path):
    folder = tmp_path / "r"
    staged(folder, ["report.html", "figures/a.png", "figures/b.png"])
    staged(folder, ["report.html", "figures/a.png"], report_html="new")
    assert sorted(p.name for p in (folder / "figures").iterdir()) == ["a.png"]
    assert (folder / "report.html").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["r"]


# -- 2. a refusal is one line, exit 1 ----------------------------------------------------------

def test_2_report_refusals_are_one_line_exit_1(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("userdir").mkdir()
    Path("userdir/thesis.tex").write_text("precious")
    Path("afile").write_text("precious")
    for target in ("userdir", "afile"):
        code, out, err = run(capsys, "report", "--out", target)
        assert code == 1 and out == ""
        assert "not a railss report" in one_line_error(err, "report") or "not a directory" in err
    assert Path("userdir/thesis.tex").read_text() == "precious"
    assert Path("afile").read_text() == "precious"
    assert sorted(os.listdir()) == ["afile", "userdir"]


# -- 3. a physical speed range ------------------------------------------------------------------

@pytest.mark.parametrize("argv", [["critical-speed", "--v-max", "1e300"],
                                  ["locus", "--v-max", "1e300", "--out", "l.png"],
                                  ["report", "--v-max", "1e300", "--out", "r"],
                                  ["locus", "--v-max", "inf", "--out", "l.png"]])
def test_3_huge_speeds_are_refused_with_the_range(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, *argv)
    line = one_line_error(err, argv[0])
    assert code == 1 and "v_max" in line
    assert "1000 m/s" in line or "finite" in line
    assert "got nan" not in line
    assert os.listdir() == []


def test_3_the_speed_range_is_the_api_s():
    from railss import _validate
    low, high = _validate.SPEED_RANGE
    with pytest.raises(ValueError, match="0.01 to 1000 m/s"):
        railss.poles("seed", high * 1.01)
    with pytest.raises(ValueError, match="0.01 to 1000 m/s"):
        railss.state_space("seed", low / 2)
    assert np.all(np.isfinite(railss.poles("seed", [low, high])))


# -- 4. size guards --------------------------------------------------------------------------

@pytest.mark.parametrize("argv, what", [
    (["simulate", "--speed", "50", "--duration", "1e6", "--out", "s.csv"], "simulation"),
    (["simulate", "--speed", "50", "--wavelength", "1e-6", "--out", "s.csv"], "simulation"),
    (["simulate", "--speed", "50", "--track", "fra5", "--length", "1e9", "--out", "s.csv"],
     "random profile"),
])
def test_4_large_computations_are_refused_first(argv, what, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    started = time.perf_counter()
    code, _, err = run(capsys, *argv)
    line = one_line_error(err, "simulate")
    assert code == 1 and f"the {what} would need about" in line and "limit of 2 GB" in line
    assert time.perf_counter() - started < 20  # refused, not attempted
    assert os.listdir() == []


def test_4_a_billion_sweep_values_are_refused_at_once(capsys):
    with pytest.raises(SystemExit) as info:
        main(["sweep", "--values", "0.02:0.4:1000000000"])
    assert info.value.code == 2
    assert "the values would need about 200 GB" in capsys.readouterr().err


def test_4_the_limit_can_be_raised_or_lowered(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    argv = ["simulate", "--speed", "50", "--duration", "1", "--out", "s.csv"]
    code, _, err = run(capsys, "--max-memory", "100K", *argv)
    assert code == 1 and "more than the limit of 100 kB" in err
    assert run(capsys, "--max-memory", "1G", *argv)[0] == 0
    assert "RAILSS_MAX_MEMORY" not in os.environ
    monkeypatch.setenv("RAILSS_MAX_MEMORY", "1K")
    with pytest.raises(ValueError, match="limit of 1 kB"):
        railss.simulate("seed", 50.0, railss.periodic_profile(1e-3, 20.0), 1.0)


def test_4_an_absurd_stiffness_report_is_refused_and_writes_nothing(tmp_path):
    vehicle = railss.load_vehicle("seed").replace(k_px=1e300)
    with pytest.raises(ValueError, match="ill-conditioned"):
        report(vehicle, tmp_path / "r", **SMALL)
    assert list(tmp_path.iterdir()) == []


# -- 5. simulating above the critical speed ------------------------------------------------------

def test_5_an_overflowing_simulation_stops_and_says_where(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, _, err = run(capsys, "simulate", "--speed", "150", "--duration", "400", "--dt",
                       "0.002", "--output", "y_w1", "--out", "s.csv")
    lines = err.strip().splitlines()
    assert code == 1 and len(lines) == 2, err
    assert lines[0].startswith("railss simulate: warning: simulation at 150 m/s: the vehicle "
                               "is unstable")
    assert lines[1].startswith("railss simulate: error: the simulation at 150 m/s overflows "
                               "at t = ")
    assert os.listdir() == []  # no CSV of NaN


def test_5_an_unstable_simulation_warns_and_its_csv_is_finite(capsys, tmp_path):
    from railss.response import UnstableWarning
    out = tmp_path / "s.csv"
    code, _, err = run(capsys, "simulate", "--speed", "100", "--duration", "2", "--output",
                       "y_w1", "--out", out)
    assert code == 0 and err.startswith("railss simulate: warning: simulation at 100 m/s")
    assert len(err.strip().splitlines()) == 1
    text = out.read_text()
    assert "nan" not in text.lower() and ",," not in text and "inf" not in text.lower()
    with pytest.warns(UnstableWarning, match="unstable"):
        railss.simulate("seed", 100.0, railss.periodic_profile(1e-3, 20.0), 0.5)


def test_5_the_api_never_returns_an_overflowed_response():
    from railss.response import UnstableWarning
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnstableWarning)
        with pytest.raises(ValueError, match=r"overflows at t = \d"):
            railss.simulate("seed", 150.0, railss.periodic_profile(1e-3, 20.0), 400.0, dt=0.002)


# -- 6. NaN inputs ---------------------------------------------------------------------------

@pytest.mark.parametrize("kwargs, match", [
    (dict(profile=lambda x: np.full_like(x, np.nan)), "not finite at"),
    (dict(x_start=math.nan), "x_start must be a finite number"),
    (dict(initial_state={"y_c": math.nan}), r"initial_state\['y_c'\] must be a finite"),
    (dict(profile=None), "profile must be a track profile"),
])
def test_6_nan_inputs_are_refused(kwargs, match):
    arguments = dict(profile=railss.periodic_profile(1e-3, 20.0), **{
        k: v for k, v in kwargs.items() if k != "profile"})
    if "profile" in kwargs:
        arguments["profile"] = kwargs["profile"]
    with pytest.raises(ValueError, match=match):
        railss.simulate("seed", 50.0, duration=1.0, **arguments)


# -- 7. a measured profile from 0 m -------------------------------------------------------------

def test_7_a_measured_profile_from_zero_works_by_default(capsys, tmp_path):
    x = np.arange(0.0, 200.0, 0.5)
    path = tmp_path / "measured.csv"
    path.write_text("distance,alignment\n" + "".join(
        f"{a},{1e-3 * math.sin(a / 5)}\n" for a in x))
    out = tmp_path / "s.csv"
    code, _, err = run(capsys, "simulate", "--speed", "20", "--track", path, "--duration", "5",
                       "--output", "y_w1", "--out", out)
    assert code == 0, err
    # the last wheelset starts on the first point: the profile is used from its start
    profile = railss.read_profile(path)
    data = railss.simulate("seed", 20.0, profile, 5.0)
    assert data.inputs[-1, 0] == pytest.approx(profile(0.0), abs=1e-15)
    code, _, err = run(capsys, "simulate", "--speed", "20", "--track", path, "--duration", "5",
                       "--x-start", "20", "--out", out)
    assert code == 0, err
    code, _, err = run(capsys, "simulate", "--speed", "20", "--track", path, "--duration", "5",
                       "--x-start", "0", "--out", out)
    assert code == 1 and "covers 0 m to 199.5 m" in one_line_error(err, "simulate")


# -- 8. locus --out without a file name ---------------------------------------------------------

@pytest.mark.parametrize("target", ["out/", ""])
def test_8_locus_out_must_name_a_file(target, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("out").mkdir()
    code, _, err = run(capsys, "locus", "--out", target, "--n-speeds", "5")
    assert code == 1 and "names no file" in one_line_error(err, "locus")
    assert sorted(os.listdir()) == ["out"] and os.listdir("out") == []


# -- 9. report speeds beyond the range ----------------------------------------------------------

@pytest.mark.slow
def test_9_stability_at_a_report_speed_is_decided_at_that_speed(second):
    _, folder, page = second
    assert "Unstable at 200 m/s" in page  # the Bode section
    time_section = page.split('id="time"')[1].split("</section>")[0]
    assert "200 m/s (3.28 v_c, unstable)" in time_section  # was "stable", beyond v_max
    assert "unstable" in (folder / "data" / "ride_index.csv").read_text().splitlines()[-1]


# -- 10. ill-conditioned numbers ------------------------------------------------------------------

@pytest.mark.parametrize("changes", [dict(k_px=1e20), dict(m_c=1e-300)])
def test_10_ill_conditioned_vehicles_are_refused_with_the_reason(changes):
    vehicle = railss.load_vehicle("seed").replace(**changes)
    with pytest.raises(ValueError, match="ill-conditioned at .* rounding error"):
        railss.critical_speed(vehicle)


def test_10_stiff_but_meaningful_still_answers():
    """k_px = 1e12 N/m is rigid in effect: the true limit, about 115 m/s."""
    result = railss.critical_speed(railss.load_vehicle("seed").replace(k_px=1e12))
    assert result.speed == pytest.approx(115.16, abs=0.05)


@pytest.mark.parametrize("argv", [["critical-speed", "--v-min", "1e-30"],
                                  ["modes", "--speed", "1e-300"]])
def test_10_tiny_speeds_are_refused(argv, capsys):
    code, _, err = run(capsys, *argv)
    assert code == 1 and "0.01 to 1000 m/s" in one_line_error(err, argv[0])


# -- 11. atomic single-file outputs ---------------------------------------------------------------

def full_disk(*args, **kwargs):
    """Write half of something, then fail as a full disk does."""
    path = args[0] if isinstance(args[0], (str, os.PathLike)) else args[1]
    Path(path).write_bytes(b"partial")
    raise OSError(errno.ENOSPC, "No space left on device")


def test_11_a_full_disk_leaves_the_old_csv(capsys, tmp_path, monkeypatch):
    import pandas as pd
    out = tmp_path / "s.csv"
    out.write_text("the good file")
    monkeypatch.setattr(pd.DataFrame, "to_csv", lambda self, path, **kw: full_disk(path))
    code, _, err = run(capsys, "simulate", "--speed", "50", "--duration", "1", "--out", out)
    assert code == 1 and "No space left" in one_line_error(err, "simulate")
    assert out.read_text() == "the good file"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.csv"]


def test_11_a_full_disk_leaves_the_old_figure(capsys, tmp_path, monkeypatch):
    from matplotlib.figure import Figure
    out = tmp_path / "b.svg"
    out.write_text("the good figure")
    monkeypatch.setattr(Figure, "savefig", lambda self, path, **kw: full_disk(path))
    code, _, err = run(capsys, "bode", "--speed", "30", "--out", out)
    assert code == 1 and "No space left" in err
    assert out.read_text() == "the good figure"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.svg"]


def test_11_a_symlinked_output_file_stays_a_link(tmp_path):
    from railss import _files
    real = tmp_path / "real.csv"
    real.write_text("old")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    _files.write_text(link, "new")
    assert link.is_symlink() and real.read_text() == "new"


# -- 12. numpy scalars -----------------------------------------------------------------------------

def test_12_numpy_scalars_are_numbers():
    seed = railss.load_vehicle("seed")
    assert seed.replace(m_c=np.int64(30760)).m_c == 30760.0
    assert seed.replace(m_c=np.float32(30760)).m_c == 30760.0
    assert type(seed.replace(m_c=np.int64(30760)).m_c) is float
    data = railss.simulate(seed, np.float32(50), railss.periodic_profile(1e-3, 20.0),
                           np.int64(1))
    assert data.time[-1] == pytest.approx(1.0)
    with pytest.raises(railss.VehicleError, match="m_c must be a finite number"):
        seed.replace(m_c=np.bool_(True))


# -- 13. the smaller ones -----------------------------------------------------------------

def dead_pid():
    done = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)
    return int(done.stdout)


def test_13_stale_staging_folders_are_cleaned_live_ones_kept(tmp_path):
    from railss import _files
    import fcntl
    out = tmp_path / "report"
    stale = tmp_path / f".report.tmp-{dead_pid()}-dead"
    stale.mkdir()
    (stale / "report.html").write_text("half")
    legacy = tmp_path / ".report.tmp-k2j4h1"  # an older railss's mkdtemp name, hours old
    legacy.mkdir()
    os.utime(legacy, (time.time() - 7200, time.time() - 7200))
    live = tmp_path / f".report.tmp-{os.getpid()}-live"
    live.mkdir()
    with open(live / _files.LOCK, "wb") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)  # a live writer holds it
        staged(out, ["report.html"])  # what a report does before it builds
    assert sorted(p.name for p in tmp_path.iterdir()) == [live.name, "report"]


@pytest.mark.slow
def test_13_a_killed_report_leaves_nothing_the_next_one_keeps(tmp_path):
    from railss import _files
    # The small report: its staging folder lives for all of its drawing, seconds.
    code = ("import railss; from railss import conicity_grid, speed_grid; "
            f"railss.report('seed', {str(tmp_path / 'r')!r}, speeds=speed_grid(30, 90, 7), "
            "conicities=conicity_grid(0.05, 0.3, 3), bode_speeds=(40,), time_speeds=(50,))")
    process = subprocess.Popen([sys.executable, "-c", code], env={**os.environ,
                               "PYTHONPATH": str(Path(railss.__file__).parents[1])})
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob(".r.tmp-*")) and time.monotonic() < deadline:
        time.sleep(0.05)
    process.send_signal(signal.SIGKILL)
    process.wait()
    assert list(tmp_path.glob(".r.tmp-*")), "the report had not started"
    _files.clean_stale(tmp_path / "r")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_13_out_as_a_symlink_to_a_report_updates_the_target(second):
    link, target, _ = second
    assert link.is_symlink() and link.resolve() == target.resolve()
    assert (target / MARKER).is_file() and "200 m/s" in (target / "report.html").read_text()


def test_13_errors_found_at_once_come_first(tmp_path, capsys, monkeypatch):
    steps = []
    with pytest.raises(ValueError, match="unknown track PSD 'fra55'"):
        report("seed", tmp_path / "r", track="fra55", progress=lambda *a: steps.append(a),
               **SMALL)
    assert steps == [] and list(tmp_path.iterdir()) == []
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "sweep", "--values", "0.1,0.2", "--out", "t.csv", "--plot",
                         "x.csv")
    assert code == 1 and "--plot: 'x.csv' has no known file type" in err
    assert os.listdir() == [] and out == ""


@pytest.mark.parametrize("argv", [["conicity", "--plot", "out/"],
                                  ["locus", "--out", "out/", "--n-speeds", "3"],
                                  ["bode", "--speed", "30", "--out", "b.csv"]])
def test_13_every_command_checks_its_outputs_before_computing(tmp_path, capsys, monkeypatch,
                                                             argv):
    """cli._check_outputs, from each command's declared outputs: nothing is computed first."""
    def computed(*args, **kwargs):
        raise AssertionError("computed before the output path was checked")
    for name in ("contact_geometry", "pole_locus", "track_bode_plot"):
        monkeypatch.setattr(railss.cli, name, computed, raising=False)
    monkeypatch.setattr(railss.contact, "contact_geometry", computed)
    monkeypatch.setattr(railss.model.linear, "load_vehicle", computed)  # every model built
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *argv)
    assert code == 1 and err.count("\n") == 1 and "error: --" in err, err
    assert os.listdir() == [] and out == ""


def test_13_a_binary_track_file_is_named(tmp_path):
    path = tmp_path / "track.csv"
    path.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(ValueError, match="track.csv: not a text CSV file"):
        railss.read_profile(path)


def test_13_a_byte_order_mark_is_fine(tmp_path):
    seed = railss.load_vehicle("seed")
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + (Path(railss.__file__).parent / "presets" /
                                        "seed.toml").read_bytes())
    assert railss.load_vehicle(path) == seed
    track = tmp_path / "t.csv"
    track.write_bytes(b"\xef\xbb\xbfdistance,alignment\n0,0\n1,0\n2,0\n3,0\n")
    assert railss.read_profile(track).x.size == 4


def test_13_messages_are_short_and_plain(capsys):
    code, _, err = run(capsys, "report", "--gamma-min", "0.4", "--gamma-max", "0.1", "--out",
                       "/nonexistent/never")
    line = one_line_error(err, "report")
    assert code == 1 and "0.4 to 0.1" in line and "[" not in line and len(line) < 200
    with pytest.raises(ValueError) as info:
        railss.critical_speed("seed", v_min=np.float64(0.0))
    assert "np.float64" not in str(info.value)


@pytest.mark.parametrize("call", [
    lambda: railss.critical_speed("seed", v_min="1"),
    lambda: railss.critical_speed("seed", n_grid=math.inf),
    lambda: railss.state_space("seed", [10.0, 20.0]),
    lambda: railss.simulate("seed", 50.0, None, 1.0),
    lambda: railss.load_vehicle("seed").replace(m_c=10 ** 400),
])
def test_13_bad_types_are_value_errors(call):
    with pytest.raises(ValueError):
        call()


def test_13_ctrl_c_is_one_line_and_130(capsys, monkeypatch):
    import railss.stability

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(railss.stability, "critical_speed", interrupted)  # cli imports it late
    code, _, err = run(capsys, "critical-speed")
    assert code == 130 and err == "railss critical-speed: interrupted\n"


@pytest.mark.slow
def test_13_ctrl_c_of_a_real_process(tmp_path):
    code = ("import sys, railss.cli, railss.stability; print('ready', flush=True); sys.exit(railss.cli.main("
            "['sweep', '--values', '0.02:0.4:100000', '-q']))")
    process = subprocess.Popen(
        [sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, cwd=tmp_path, env={**os.environ, "PYTHONPATH": str(Path(
            railss.__file__).parents[1])})
    assert process.stdout.readline() == "ready\n"  # past the imports
    time.sleep(1)  # into the sweep
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130 and err == "railss sweep: interrupted\n"


@pytest.mark.slow
def test_13_frequency_response_and_bode_warn_when_unstable(capsys, tmp_path):
    from railss.response import UnstableWarning
    with pytest.warns(UnstableWarning, match="frequency response at 80 m/s"):
        railss.frequency_response("seed", 80.0, [1.0, 10.0])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        railss.frequency_response("seed", 40.0, [1.0, 10.0])  # stable: no warning
    code, _, err = run(capsys, "bode", "--speed", "80", "--out", tmp_path / "b.png")
    assert code == 0 and err.startswith("railss bode: warning: frequency response at 80 m/s")
