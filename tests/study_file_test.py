"""Study files and ``railss study``: the files written, errors in one line, Ctrl-C and resume."""

import dataclasses
import os
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pandas as pd
import pytest

import railss
from railss import _files
from railss.cli import main
from railss.study_file import load_study_spec, study_report

ROOT = Path(__file__).resolve().parents[1]

SALTELLI = """
vehicle = "seed"
design = "saltelli"
samples = 4
seed = 1

[distributions]
gamma = ["uniform", 0.05, 0.3]
"k_px=k_py" = ["lognormal", 1.189e6, 0.15]

[outputs]
ride_speeds = [25.0]
"""

GRID = """
vehicle = "coach.toml"
chunk_size = 3

[grid]
gamma = [0.05, 0.1, 0.2]
c_sy = [1.5e4, 3.5e4]

[critical_speed]
v_max = 120.0
"""


def _spec(tmp_path, text, name="spec.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.slow
def test_a_saltelli_study_file_writes_table_indices_figures_and_summary(tmp_path):
    spec = load_study_spec(_spec(tmp_path, SALTELLI))
    out = tmp_path / "out"
    with ThreadPoolExecutor(1) as pool:
        page = study_report(spec, out, executor=pool)
    assert page == out / "summary.html"
    table = pd.read_parquet(out / "study.parquet")
    assert len(table) == 4 * (2 + 2)
    design = railss.sample_design(spec.distributions, 4, "saltelli", seed=1)
    with ThreadPoolExecutor(1) as pool:
        expected = railss.parameter_study("seed", design, pool, ride_speeds=[25.0]).table
    pd.testing.assert_frame_equal(table, expected, check_exact=True)
    csv = pd.read_csv(out / "study.csv")
    assert csv["critical_speed"].tolist() == pytest.approx(
        expected["critical_speed"].tolist(), rel=1e-15)
    indices = pd.read_csv(out / "sobol_indices.csv")
    assert list(indices["parameter"]) == ["gamma", "k_px=k_py"]
    assert set(indices["output"]) == {"critical_speed"} and set(indices["conf_level"]) == {0.95}
    for name in ("critical_speed_histogram", "sobol_indices", "critical_speed_scatter"):
        assert (out / "figures" / f"{name}.png").stat().st_size > 10_000
    text = page.read_text()
    assert "Sobol&#39; indices of the critical speed" in text or "Sobol' indices" in text
    assert 'src="figures/sobol_indices.png"' in text and "linear critical speed 61.0" in text


@pytest.mark.slow
def test_a_grid_study_file_with_a_vehicle_file_beside_it(tmp_path, capsys):
    railss.load_vehicle("seed").replace(name="coach").to_toml(tmp_path / "coach.toml")
    spec = _spec(tmp_path, GRID)
    out = tmp_path / "out"
    assert main(["study", str(spec), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    assert capsys.readouterr().out == ""
    table = pd.read_parquet(out / "study.parquet")
    assert table[["gamma", "c_sy"]].values.tolist() == railss.factorial_design(
        {"gamma": [0.05, 0.1, 0.2], "c_sy": [1.5e4, 3.5e4]}).values.tolist()
    assert not (out / "sobol_indices.csv").exists()
    assert (out / "figures" / "critical_speed_scatter.png").is_file()
    assert len(list((out / "chunks").glob("chunk-*"))) == 2

    # Run again without --resume: refused, nothing touched; with it: nothing computed.
    assert main(["study", str(spec), "--out", str(out), "--quiet"]) == 1
    assert "holds a parameter study already (6 of 6" in capsys.readouterr().err
    assert main(["study", str(spec), "--out", str(out), "--resume"]) == 0
    assert capsys.readouterr().out == ""  # quiet without --quiet: it writes files
    assert "6 variants were read back" in (out / "summary.html").read_text()


@pytest.mark.parametrize("text, message", [
    ("vehicle = 'seed'\nsampels = 4\n[distributions]\ngamma = ['uniform', 0.1, 0.2]\n",
     "unknown key 'sampels'; did you mean 'samples'"),
    ("[distributions]\ngamma = ['uniform', 0.1, 0.2]\n", "samples must be a positive integer"),
    ("samples = 4\n[distributions]\ngamma = ['normal', 0.1, -1.0]\n", "spread must be > 0"),
    ("[grid]\ngamma = [0.1]\n[distributions]\ngamma = ['uniform', 0.1, 0.2]\n", "either"),
    ("[grid]\ngamma = [0.1]\n[outputs]\nride_speed = [3]\n", "did you mean 'ride_speeds'"),
    ("[grid]\ngama = [0.1]\n", "did you mean 'gamma'"),
    ("[grid]\ngamma = '0.1:0.3:0.05'\n", "N must be a whole number of values (START:STOP:N, "
     "N values from START to STOP); did you mean 0.1:0.3:5?"),
])
def test_bad_study_files_fail_in_one_line(tmp_path, capsys, text, message):
    spec = _spec(tmp_path, text)
    assert main(["study", str(spec), "--out", str(tmp_path / "out"), "-q"]) == 1
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not (tmp_path / "out").exists()  # nothing started


_GRID = "[grid]\ngamma = [0.1, 0.2]\n"
_SAMPLED = "samples = 4\n[distributions]\ngamma = ['uniform', 0.1, 0.2]\n"


@pytest.mark.parametrize("text, message", [
    # issue 17 item 13: found before computing, not after the whole study
    (_GRID + "[critical_speed]\nv_max = '150'\n",
     "[critical_speed] v_max must be a number [m/s], got '150'"),
    (_GRID + "[critical_speed]\ntol = true\n",
     "[critical_speed] tol must be a positive, finite number [m/s], got True"),
    (_GRID + "[critical_speed]\nv_min = 100.0\nv_max = 50.0\n",
     "need [critical_speed] v_min < v_max [m/s], got v_min=100, v_max=50"),
    (_GRID + "[outputs]\ntrack = 'fra9'\n", "[outputs] track: unknown track PSD 'fra9'"),
    (_GRID + "[outputs]\ntrack = 5\n", "[outputs] track must be a track class name"),
    # item 16: the ride index's range, at once
    (_GRID + "[outputs]\nride_speeds = [5000.0]\n",
     "[outputs] ride_speeds must be 0.01 to 1000 m/s"),
    # item 21: each names the file and the key
    (_GRID + "[outputs]\nride_speeds = ['fast']\n",
     "[outputs] ride_speeds must be a number [m/s], got ['fast']"),
    ("chunk_size = 'big'\n" + _GRID, "chunk_size must be an integer >= 1, got 'big'"),
    ("seed = -1\n" + _SAMPLED, "seed must be an integer >= 0, got -1"),
    ("seed = 1.5\n" + _SAMPLED, "seed must be an integer >= 0, a numpy.random.Generator"),
    ("vehicle = 3\n" + _GRID, "vehicle must be a string, got 3"),
    ("vehicle = 'sed'\n" + _GRID, "unknown vehicle preset 'sed'; did you mean 'seed'"),
    ("design = 'sobl'\n" + _SAMPLED, "design 'sobl' is not one of"),
    ("[grid]\ngamma = 0.1\n", "[grid] gamma must be a list of numbers or START:STOP:N, got 0.1"),
    ("samples = 4\n[distributions]\ngamma = 'uniform'\n",
     "[distributions] gamma must be a list such as"),
    # item 11: bools and numeric strings are no numbers
    ("[grid]\ngamma = [true, false]\n",
     "grid values of gamma must be finite real numbers, got [True, False]"),
    ("[grid]\ngamma = ['0.1']\n", "grid values of gamma must be finite real numbers"),
    ("samples = 4\n[distributions]\ngamma = ['uniform', true, 0.2]\n",
     "distribution of gamma: parameters must be numbers"),
    ("samples = true\n[distributions]\ngamma = ['uniform', 0.1, 0.2]\n",
     "samples must be a positive integer"),
    # item 9: the estimate and the limit, before anything is drawn
    ("samples = 1000000000000\n[distributions]\ngamma = ['uniform', 0.1, 0.2]\n",
     "the table of the study would need about 864 TB (for 3e+12 variants), more than the "
     "limit of 2 GB; fewer samples"),
    (_GRID + "[critical_speed]\nn_grid = 10000000000\n",
     "(for 1e+10 grid speeds), more than the limit of 2 GB; a smaller [critical_speed] n_grid"),
    ("[grid]\ngamma = '0.1:0.3:100000'\nc_sy = '1e4:2e4:100000'\n",
     "(for 1e+10 variants), more than the limit of 2 GB; fewer [grid] values"),
])
def test_every_setting_of_a_study_file_is_checked_first_naming_file_and_key(
        tmp_path, capsys, monkeypatch, text, message):
    monkeypatch.delenv("RAILSS_MAX_MEMORY", raising=False)
    spec = _spec(tmp_path, text)
    started = time.monotonic()
    assert main(["study", str(spec), "--out", str(tmp_path / "out"), "-q"]) == 1
    err = capsys.readouterr().err
    assert err.startswith(f"railss study: error: {spec}: ") and message in err, err
    assert err.count("\n") == 1 and time.monotonic() - started < 10
    assert not (tmp_path / "out").exists()  # nothing computed, nothing written


def test_a_study_file_may_start_with_a_byte_order_mark(tmp_path):
    """Issue 17 item 22: as vehicle files may (an editor's BOM)."""
    plain = load_study_spec(_spec(tmp_path, SALTELLI))
    marked = tmp_path / "marked.toml"
    marked.write_bytes(b"\xef\xbb\xbf" + SALTELLI.encode("utf-8"))
    assert dataclasses.replace(load_study_spec(marked), source=plain.source) == plain


def test_railss_study_refuses_an_empty_out(tmp_path, capsys, monkeypatch):
    """Issue 17 item 22: '' is no directory (it was the working directory)."""
    monkeypatch.chdir(tmp_path)
    spec = _spec(tmp_path, _GRID)
    assert main(["study", str(spec), "--out", "", "-q"]) == 1
    assert capsys.readouterr().err == ("railss study: error: --out: '' names no directory; "
                                       "give a study directory such as study\n")
    assert os.listdir(tmp_path) == ["spec.toml"]
    with pytest.raises(ValueError, match="out: '' names no study directory"):
        study_report(spec, "")


def test_railss_study_refuses_a_directory_another_study_writes(tmp_path, capsys):
    """Issue 17 item 2: the study command holds its directory for the whole run."""
    import fcntl

    out = tmp_path / "out"
    out.mkdir()
    with open(out / _files.LOCK, "w") as holder:
        fcntl.flock(holder, fcntl.LOCK_EX | fcntl.LOCK_NB)
        holder.write("4242\n")
        holder.flush()
        assert main(["study", str(_spec(tmp_path, _GRID)), "--out", str(out), "-q"]) == 1
    assert capsys.readouterr().err == (f"railss study: error: another railss study is writing "
                                       f"{out} (pid 4242): wait for it to finish, or choose "
                                       f"another directory\n")
    assert os.listdir(out) == [_files.LOCK]  # the holder's; nothing of this run


def test_a_grid_takes_the_command_lines_range(tmp_path):
    """One range syntax, START:STOP:N, in the command line and the study files (issue 16)."""
    spec = load_study_spec(_spec(tmp_path, "[grid]\ngamma = '0.1:0.3:5'\nc_sy = [2e4]\n"))
    assert spec.grid["gamma"] == pytest.approx([0.1, 0.15, 0.2, 0.25, 0.3])


def test_a_scheduler_without_dask_is_one_line_naming_the_extra(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "distributed", None)  # as if dask were not installed
    out = tmp_path / "out"
    code = main(["study", str(_spec(tmp_path, SALTELLI)), "--out", str(out), "--scheduler",
                 "tcp://127.0.0.1:8786"])
    assert code == 1 and capsys.readouterr().err == (
        "railss study: error: the Dask scheduler needs dask.distributed: "
        "pip install 'railss[cluster]'\n")
    assert not out.exists()


def test_a_local_study_needs_no_dask(monkeypatch):
    for name in ("dask", "distributed"):
        monkeypatch.setitem(sys.modules, name, None)  # any import of them would fail
    with ThreadPoolExecutor(1) as pool:
        table = railss.parameter_study("seed", {"gamma": [0.1]}, pool)
    assert table["critical_speed"].round(1).tolist() == [37.7]


@pytest.mark.slow
def test_ctrl_c_keeps_the_finished_chunks_and_resume_computes_the_rest(tmp_path):
    spec = _spec(tmp_path, "chunk_size = 2\n" + SALTELLI.replace("samples = 4", "samples = 8")
                 .replace("ride_speeds = [25.0]", "ride_speeds = []"))
    out = tmp_path / "out"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    command = [sys.executable, "-m", "railss.cli", "study", str(spec), "--out", str(out),
               "--workers", "1", "--quiet"]
    process = subprocess.Popen(command, env=env, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not list((out / "chunks").glob("chunk-*")):
        assert process.poll() is None and time.monotonic() < deadline
        time.sleep(0.01)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert "interrupted" in err and "--resume" in err
    saved = len(list((out / "chunks").glob("chunk-*")))
    assert 1 <= saved < 16  # of the 8 * (2 + 2) variants' 16 chunks
    with ThreadPoolExecutor(1) as pool:
        study_report(spec, out, executor=pool, resume=True)
    table = pd.read_parquet(out / "study.parquet")
    design = load_study_spec(spec).design_table()
    with ThreadPoolExecutor(1) as pool:
        expected = railss.parameter_study("seed", design, pool).table
    pd.testing.assert_frame_equal(table, expected, check_exact=True)
    assert f"{2 * saved} variants were read back" in (out / "summary.html").read_text()


SOBOL_10 = """
vehicle = "seed"
design = "sobol"
samples = 10
seed = 2

[distributions]
gamma = ["uniform", 0.05, 0.3]
"""


def test_railss_study_refuses_a_used_directory_first_naming_its_option(tmp_path, capsys):
    # a directory holding a study: refused before the design is drawn (so before scipy's
    # note on 10 samples), naming the command's --resume, not the Python argument
    spec = _spec(tmp_path, SOBOL_10)
    out = tmp_path / "out"
    (out / "chunks").mkdir(parents=True)
    (out / "study.json").write_text('{"n_variants": 10}')
    assert main(["study", str(spec), "--out", str(out), "--quiet"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "warning" not in err, err
    assert "holds a parameter study already (0 of 10 variants done)" in err
    assert "--resume" in err and "resume=True" not in err
    with pytest.raises(FileExistsError, match=r"give resume=True"):
        study_report(spec, out)  # from Python: the argument


def test_a_study_summary_keeps_its_sentences_apart_and_says_its_own_warning(tmp_path):
    spec = _spec(tmp_path, SOBOL_10)
    with pytest.warns(UserWarning) as caught, ThreadPoolExecutor(1) as pool:
        page = study_report(spec, tmp_path / "out", executor=pool)
    texts = [str(w.message) for w in caught]
    assert not any("balance properties" in t for t in texts), texts  # scipy's, as is
    assert not any("colormapping" in t for t in texts), texts  # one parameter: no colours
    assert any("samples = 10 is not a power of 2" in t and "samples = 8" in t
               and str(spec) in t for t in texts), texts
    text = page.read_text()
    # the base vehicle's critical speed: one item a line, not run together
    assert "<li>linear critical speed 61.0 m/s (219.6 km/h)</li>" in text
    assert "<li>crossing pole: 3.192 Hz, wavelength 19.11 m</li>" in text
    assert "km/h)\n  crossing" not in text and "km/h) crossing" not in text
