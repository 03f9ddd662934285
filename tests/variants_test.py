"""Parameter studies: numbers equal to the API's, errors in their rows, nothing lost on resume."""

import json
import multiprocessing
import os
import shutil
import signal
import subprocess
import sys
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import railss
from railss import _files, variants
from railss.cli import main
from study_helpers import Counting, kill_during_study

ROOT = Path(__file__).resolve().parents[1]
#: Variants of the studies that are killed mid-run.
N_LONG = 60
DISTRIBUTIONS = {"gamma": ("uniform", 0.05, 0.3), "k_px=k_py": ("normal", 1.189e6, 2e5, 5e5, 2e6)}


def _in_process(design):
    with ThreadPoolExecutor(1) as pool:
        return railss.parameter_study("seed", design, pool)


@pytest.fixture(scope="module")
def design():
    return railss.sample_design(DISTRIBUTIONS, 24, "lhs", seed=3)


@pytest.fixture(scope="module")
def long_design():
    """Long enough (30 chunks of 2, about half a second of work on an idle core) that a kill
    lands mid-study."""
    return railss.sample_design(DISTRIBUTIONS, N_LONG, "lhs", seed=4)


@pytest.fixture(scope="module")
def reference(design):
    return _in_process(design)


@pytest.fixture(scope="module")
def long_reference(long_design):
    return _in_process(long_design)


@pytest.mark.slow
def test_study_equals_the_api_calls(tmp_path):
    """Each row is critical_speed and ride_index of its variant, on local processes too."""
    vehicle = railss.load_vehicle("seed").replace(name="user", c_sy=3e4)
    path = vehicle.to_toml(tmp_path / "user.toml")
    grid = {"gamma": [0.05, 0.2], "k_px=k_py": [1.0e6, 1.4e6]}
    for source, executor in (("seed", None), (path, ThreadPoolExecutor(1))):
        table = railss.parameter_study(source, grid, executor, workers=2,
                                       ride_speeds=[30.0, 45.0])
        assert len(table) == 4 and table.computed == 4
        base = railss.load_vehicle(source)
        for _, row in table.table.iterrows():
            variant = base.replace(gamma=row.gamma, k_px=row["k_px=k_py"],
                                   k_py=row["k_px=k_py"])
            result = railss.critical_speed(variant, method="grid", n_grid=24)  # the study's
            assert row.status == result.status == "critical"
            assert (row.critical_speed, row.frequency, row.wavelength, row["mode"]) == (
                result.speed, result.frequency, result.wavelength, result.mode)
            for speed in (30.0, 45.0):
                expected = (railss.ride_index(variant, speed, "fra5")
                            if speed < result.speed else np.nan)
                np.testing.assert_equal(row[f"ride_index_{speed:g}"], expected)
        assert table["error"].isna().all()


def test_factorial_grid_order():
    grid = railss.factorial_design({"gamma": [0.1, 0.2], "c_sy": [1.0, 2.0, 3.0]})
    assert grid.values.tolist() == [[0.1, 1.0], [0.1, 2.0], [0.1, 3.0], [0.2, 1.0],
                                    [0.2, 2.0], [0.2, 3.0]]


def test_an_invalid_variant_gets_its_error_in_its_row():
    samples = pd.DataFrame({"gamma": [0.04, -0.1, np.nan, 0.1], "m_b": [2300.0, 2300, 2300, 0]})
    with ThreadPoolExecutor(1) as pool:
        table = railss.parameter_study("seed", samples, pool)
    assert table["status"].tolist() == ["critical", "invalid", "invalid", "invalid"]
    assert round(table["critical_speed"][0], 1) == 61.0 and table["error"].isna()[0]
    assert "gamma must not be negative" in table["error"][1]
    assert "gamma must be a finite number" in table["error"][2]
    assert "m_b must be positive" in table["error"][3]
    assert table.table.loc[1:, ["critical_speed", "frequency", "wavelength"]].isna().all().all()


def test_unknown_parameter_and_bad_options_fail_before_any_work():
    with pytest.raises(railss.VehicleError, match="did you mean 'k_py'"):
        railss.parameter_study("seed", {"k_pyy": [1.0]})
    with pytest.raises(ValueError, match="v_min < v_max"):
        railss.parameter_study("seed", {"gamma": [0.1]}, v_min=10, v_max=5)
    with pytest.raises(ValueError, match="unknown track PSD"):
        railss.parameter_study("seed", {"gamma": [0.1]}, ride_speeds=[30], track="fra9")
    with pytest.raises(ValueError, match="more than one column"):
        railss.parameter_study("seed", pd.DataFrame({"k_px": [1.0], "k_px=k_py": [1.0]}))


def test_distributions_are_checked():
    with pytest.raises(ValueError, match="unknown kind 'gauss'"):
        railss.sample_design({"gamma": ("gauss", 0.1, 0.01)}, 4)
    with pytest.raises(ValueError, match="need low < high"):
        railss.sample_design({"gamma": ("uniform", 0.3, 0.1)}, 4)
    with pytest.raises(ValueError, match="spread must be > 0"):
        railss.sample_design({"gamma": ("normal", 0.1, 0.0)}, 4)
    with pytest.raises(ValueError, match="no probability"):
        railss.sample_design({"gamma": ("normal", 0.1, 0.01, 5.0, 6.0)}, 4)


@pytest.mark.parametrize("method", ["sobol", "lhs", "random"])
def test_designs_follow_their_distributions(method):
    """Truncated normal and lognormal: inside their bounds, medians where scipy puts them."""
    spec = {"gamma": ("lognormal", 0.15, 0.3), "c_sy": ("normal", 2.5e4, 5e3, 2e4, 4e4)}
    design = railss.sample_design(spec, 1024, method, seed=1)
    assert design.c_sy.between(2e4, 4e4).all() and (design.gamma > 0).all()
    assert abs(design.gamma.median() / 0.15 - 1) < 0.03
    assert design.equals(railss.sample_design(spec, 1024, method, seed=1))  # reproducible


def test_resume_computes_exactly_the_missing_chunks(tmp_path, design, reference):
    out = tmp_path / "study"
    with ThreadPoolExecutor(1) as pool:
        railss.parameter_study("seed", design, pool, chunk_size=5, out=out)
    chunks = sorted((out / "chunks").glob("chunk-*.parquet"))
    assert len(chunks) == 5  # 24 variants in chunks of 5
    before = {p: p.stat().st_mtime_ns for p in chunks}
    chunks[1].unlink()
    chunks[4].unlink()
    # a half-written chunk of a killed process (no live process has that id)
    (out / "chunks" / ".chunk-000004.parquet.tmp-999999999-00ff.parquet").write_bytes(b"half")

    with pytest.raises(FileExistsError, match="holds a parameter study already"):
        railss.parameter_study("seed", design, chunk_size=5, out=out)
    counting = Counting()
    with counting:
        table = railss.parameter_study("seed", design, counting, out=out, resume=True)
    assert counting.variants == 5 + 4 and table.computed == 9
    assert table.resumed == 15
    for path in (chunks[0], chunks[2], chunks[3]):  # untouched
        assert path.stat().st_mtime_ns == before[path]
    assert not list((out / "chunks").glob(".*.tmp-*"))
    pd.testing.assert_frame_equal(table.table, reference.table, check_exact=True)

    counting = Counting()  # complete: nothing computed, the same table read back
    with counting:
        again = railss.parameter_study("seed", design, counting, out=out, resume=True)
    assert counting.variants == 0
    pd.testing.assert_frame_equal(again.table, reference.table, check_exact=True)


def test_the_study_is_a_result_with_its_table(reference, design):
    assert isinstance(reference, railss.variants.ParameterStudy)
    assert (reference.vehicle, reference.computed, reference.resumed) == ("seed", 24, 0)
    assert len(reference) == len(design) and "table" not in repr(reference)
    frame = reference.to_pandas()
    assert not frame.attrs and frame.index.equals(design.index)
    pd.testing.assert_frame_equal(frame, reference.table, check_exact=True)
    assert list(frame.columns[:2]) == list(design.columns)
    frame.loc[frame.index[0], "critical_speed"] = -1.0  # a new frame
    assert reference["critical_speed"].iloc[0] > 0
    with pytest.raises(AttributeError):
        reference.critical_speed  # column access is by key only  # noqa: B018


def test_resume_refuses_another_study(tmp_path, design):
    out = tmp_path / "study"
    with ThreadPoolExecutor(1) as pool:
        railss.parameter_study("seed", design.head(3), pool, out=out)
        with pytest.raises(ValueError, match="different samples"):
            railss.parameter_study("seed", design.head(3) * 1.01, pool, out=out, resume=True)
        with pytest.raises(ValueError, match="options differ"):
            railss.parameter_study("seed", design.head(3), pool, out=out, resume=True, v_max=120)
        with pytest.raises(ValueError, match="vehicle differ"):
            railss.parameter_study("seed-printed", design.head(3), pool, out=out, resume=True)
    other = tmp_path / "other"
    other.mkdir()
    (other / "mine.txt").write_text("keep")
    with pytest.raises(FileExistsError, match="nothing is written over it"):
        railss.parameter_study("seed", design.head(3), out=other)
    assert (other / "mine.txt").read_text() == "keep"


_KILLED = """
import sys
import railss
design = railss.sample_design({design!r}, {n}, "lhs", seed=4)
railss.parameter_study("seed", design, workers=1, chunk_size=2, out=sys.argv[1])
"""


@pytest.mark.slow
def test_a_killed_study_resumes(tmp_path, long_design, long_reference):
    """SIGKILL to the study's process group mid-run: resume computes only what is missing."""
    out = tmp_path / "study"
    script = _KILLED.format(design=DISTRIBUTIONS, n=N_LONG)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    process = subprocess.Popen([sys.executable, "-c", script, str(out)], env=env,
                               start_new_session=True)
    try:
        deadline = time.monotonic() + 120
        while len(list((out / "chunks").glob("chunk-*"))) < 2:
            assert process.poll() is None and time.monotonic() < deadline
            time.sleep(0.01)
    finally:
        os.killpg(process.pid, signal.SIGKILL)
        process.wait()
    saved = len(list((out / "chunks").glob("chunk-*")))
    assert 2 <= saved < N_LONG // 2
    counting = Counting()
    with counting:
        table = railss.parameter_study("seed", long_design, counting, out=out, resume=True)
    assert counting.variants == N_LONG - 2 * saved == table.computed
    pd.testing.assert_frame_equal(table.table, long_reference.table, check_exact=True)


@pytest.mark.slow
def test_a_local_worker_killed_mid_study_loses_nothing(tmp_path, long_design, long_reference,
                                                       monkeypatch):
    out, pools = tmp_path / "study", []
    local_pool = variants.local_pool
    monkeypatch.setattr(variants, "local_pool", lambda n: pools.append(n) or local_pool(n))
    table = kill_during_study(out, lambda: railss.parameter_study(
        "seed", long_design, workers=2, chunk_size=2, out=out),
        lambda: os.kill(multiprocessing.active_children()[0].pid, signal.SIGKILL))
    assert len(pools) == 2  # the broken pool was rebuilt once
    pd.testing.assert_frame_equal(table.table, long_reference.table, check_exact=True)
    assert json.loads((out / "study.json").read_text())["n_variants"] == N_LONG


_UNGUARDED = """\
import railss

spread = {"gamma": ("uniform", 0.1, 0.3)}
table = railss.parameter_study("seed", railss.sample_design(spread, 8, "sobol"),
                               out="tolerances", workers=2, chunk_size=1)
print("finished", len(table))
"""


@pytest.mark.slow
def test_a_study_script_without_the_main_guard_says_so_and_leaves_nothing(tmp_path):
    # the README's snippet pasted into a script as is: the spawned workers import the script
    # and would start the study again; they stop quietly, the study says what to do in one
    # line, and the study folder it began is removed
    (tmp_path / "study.py").write_text(_UNGUARDED)
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    run = subprocess.run([sys.executable, "study.py"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=300)
    assert run.returncode == 1 and "finished" not in run.stdout
    assert "FileExistsError" not in run.stderr and "executor broke" not in run.stderr
    assert run.stderr.count("Traceback") == 1, run.stderr  # the study's, none of the workers'
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study.py"]
    last = run.stderr.strip().splitlines()[-1]
    assert "put the study under if __name__ == '__main__':" in last
    assert last == f"RuntimeError: {variants.RERUN_MESSAGE}", run.stderr
    # every README snippet that starts processes keeps its study under the guard
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    for snippet in readme.split("```python")[1:]:
        code = snippet.split("```", 1)[0]
        if "parameter_study(" in code or "sobol_indices(" in code:
            assert 'if __name__ == "__main__":' in code, code


# -- issue 17: one writer per directory, chunks that say whose they are, checks up front ------

def _fake_holder(out, pid="4242"):
    """Hold ``out``'s lock file as another process would (a separate open file: flock sees
    two owners even inside one process); returns the open file, to close."""
    import fcntl

    out.mkdir(parents=True, exist_ok=True)
    file = open(out / _files.LOCK, "w")
    fcntl.flock(file, fcntl.LOCK_EX | fcntl.LOCK_NB)
    file.write(f"{pid}\n")
    file.flush()
    return file


def test_a_study_directory_being_written_is_refused_naming_the_writer(tmp_path, design):
    """Issue 17 item 2: a second writer gets one line naming the first's process."""
    out = tmp_path / "study"
    holder = _fake_holder(out)
    counting = Counting()
    with counting, pytest.raises(BlockingIOError) as caught:
        railss.parameter_study("seed", design.head(4), counting, out=out)
    assert str(caught.value) == (f"another railss study is writing {out} (pid 4242): wait for "
                                 f"it to finish, or choose another directory")
    assert counting.variants == 0 and os.listdir(out) == [_files.LOCK]
    holder.close()  # the writer ended (or died: flock frees the lock with the process)
    with ThreadPoolExecutor(1) as pool:
        table = railss.parameter_study("seed", design.head(4), pool, out=out)
    assert table.computed == 4 and _files.LOCK not in os.listdir(out)


def test_another_thread_of_the_same_process_is_refused_too(tmp_path, design):
    out = tmp_path / "study"
    with variants.study_lock(out):
        with ThreadPoolExecutor(1) as other:
            error = other.submit(lambda: railss.parameter_study("seed", design.head(2),
                                                                out=out)).exception()
    assert isinstance(error, BlockingIOError) and f"(pid {os.getpid()})" in str(error)
    assert not out.exists()  # the lock made the directory and removed it, empty


_WRITER = """
import os, sys, time
from concurrent.futures import ThreadPoolExecutor
import railss
design = railss.sample_design({{"gamma": ("uniform", 0.05, 0.3)}}, 40, "lhs", seed={seed})
railss.critical_speed("seed", method="grid")  # warm, then both start at the go signal
open(sys.argv[3], "w").close()
while not os.path.exists(sys.argv[2]):
    time.sleep(0.001)
with ThreadPoolExecutor(1) as pool:
    railss.parameter_study("seed", design, pool, out=sys.argv[1], chunk_size=5)
print("done")
"""


@pytest.mark.slow
def test_two_processes_started_together_never_mix_their_results(tmp_path):
    """Issue 17 item 2: two designs written into one directory at once: one study wins, the
    other is refused, and the directory resumes to the winner's numbers only."""
    out, go = tmp_path / "study", tmp_path / "go"
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    ready = [tmp_path / f"ready{seed}" for seed in (1, 2)]
    runs = [subprocess.Popen([sys.executable, "-c", _WRITER.format(seed=seed), str(out),
                              str(go), str(flag)], env=env, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
            for seed, flag in zip((1, 2), ready)]
    deadline = time.monotonic() + 120
    while not all(flag.exists() for flag in ready):
        assert all(run.poll() is None for run in runs) and time.monotonic() < deadline
        time.sleep(0.01)
    go.write_text("")
    results = [(run.returncode, *run.communicate(timeout=120)) for run in runs]
    results = [(run.returncode, stdout, stderr) for run, (_, stdout, stderr) in
               zip(runs, results)]
    won = [k for k, (code, stdout, _) in enumerate(results) if code == 0 and "done" in stdout]
    assert len(won) == 1, results
    loser = results[1 - won[0]][2].strip().splitlines()[-1]
    assert ("another railss study is writing" in loser
            or "holds a parameter study already" in loser), loser
    designs = [railss.sample_design({"gamma": ("uniform", 0.05, 0.3)}, 40, "lhs", seed=s)
               for s in (1, 2)]
    counting = Counting()
    with counting:
        again = railss.parameter_study("seed", designs[won[0]], counting, out=out,
                                       resume=True)
    assert counting.variants == 0  # every chunk the winner's, read back
    pd.testing.assert_frame_equal(again.table, _in_process(designs[won[0]]).table,
                                  check_exact=True)
    with pytest.raises(ValueError, match="different samples"):
        railss.parameter_study("seed", designs[1 - won[0]], out=out, resume=True)


def test_a_chunk_of_another_design_is_refused_on_resume(tmp_path, design):
    """Issue 17 item 2: a chunk file copied from another design's study (or written by
    another process) is caught by its stamp, not returned as this design's numbers."""
    ours, theirs = tmp_path / "ours", tmp_path / "theirs"
    with ThreadPoolExecutor(1) as pool:
        railss.parameter_study("seed", design.head(10), pool, out=ours, chunk_size=5)
        railss.parameter_study("seed", design.tail(10).reset_index(drop=True), pool,
                               out=theirs, chunk_size=5)
    forged = ours / "chunks" / "chunk-000001.parquet"
    forged.write_bytes((theirs / "chunks" / "chunk-000001.parquet").read_bytes())
    counting = Counting()
    with counting, pytest.raises(ValueError) as caught:
        railss.parameter_study("seed", design.head(10), counting, out=ours, resume=True)
    assert str(caught.value).startswith(f"{forged} holds results of another study than {ours}")
    assert counting.variants == 0
    # the case: one design's samples and manifest, the other's chunks
    for name in ("study.json", "samples.parquet"):
        (ours / name).write_bytes((theirs / name).read_bytes())
    (ours / "chunks" / "chunk-000001.parquet").unlink()
    with pytest.raises(ValueError, match="chunk-000000.parquet holds results of another"):
        railss.parameter_study("seed", design.tail(10).reset_index(drop=True), out=ours,
                               resume=True)


@pytest.fixture(scope="module")
def small_study(tmp_path_factory, design):
    out = tmp_path_factory.mktemp("small") / "study"
    with ThreadPoolExecutor(1) as pool:
        railss.parameter_study("seed", design.head(2), pool, out=out)
    return out


@pytest.mark.parametrize("damage, message", [
    (lambda d: (d / "study.json").write_text("[]"),
     "study.json: not a railss study manifest (JSON an array, not an object of format"),
    (lambda d: (d / "study.json").write_text('{"format": 2, '),
     "study.json: not a railss study manifest (not valid JSON: Expecting property name"),
    (lambda d: (d / "study.json").write_bytes(b"\xff\xfe{}"),
     "study.json: not a railss study manifest (not UTF-8 text)"),
    (lambda d: (d / "study.json").write_text('{"n_variants": 2}'),
     "study.json: not a railss study manifest (no format, vehicle, columns"),
    (lambda d: (d / "study.json").write_text('{"format": 1}'),
     "study.json: a study of format 1; this railss resumes format 2 only"),
    (lambda d: (d / "samples.parquet").unlink(),
     "samples.parquet is missing: the study in"),
    (lambda d: (d / "samples.parquet").write_text("no parquet"),
     "samples.parquet: unreadable"),
])
def test_a_damaged_study_directory_is_refused_in_one_line_naming_the_file(
        tmp_path, small_study, design, capsys, damage, message):
    """Issue 17 items 7 and 21: never AttributeError or a bare library message."""
    out = tmp_path / "study"
    shutil.copytree(small_study, out)
    damage(out)
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    counting = Counting()
    with counting, pytest.raises(ValueError) as caught:
        railss.parameter_study("seed", design.head(2), counting, out=out, resume=True)
    assert message in str(caught.value) and str(out) in str(caught.value)
    assert counting.variants == 0
    # the command line: one line, exit 1
    spec = tmp_path / "spec.toml"
    spec.write_text("[grid]\ngamma = [0.1]\n")
    assert main(["study", str(spec), "--out", str(out), "--resume", "-q"]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Error" not in err and str(out) in err, err
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before


@pytest.mark.parametrize("column, message", [
    ([True, False], "samples column 'gamma' must hold real numbers [-], got True in row 0"),
    (["0.1", "0.2"], "samples column 'gamma' must hold real numbers [-], got '0.1' in row 0"),
    ([0.1, "x"], "got 'x' in row 1"),
    (pd.Series([0.1, None], dtype=object), "got None in row 1"),
    (pd.array([True, False], dtype="boolean"), "got True in row 0"),
    ([0.1, 1j], "must hold real numbers [-], got np.complex128(0.1+0j) in row 0"),
])
def test_bools_and_strings_in_a_design_are_refused_naming_the_column(column, message):
    """Issue 17 item 11: not 1.0/0.0, not float("0.1")."""
    counting = Counting()
    with counting, pytest.raises(ValueError) as caught:
        railss.parameter_study("seed", pd.DataFrame({"gamma": column}), counting)
    assert message in str(caught.value) and counting.variants == 0
    with pytest.raises(ValueError, match="grid values of gamma"):
        railss.parameter_study("seed", {"gamma": [True, False]}, counting)


def test_nullable_numbers_in_a_design_are_numbers():
    samples = pd.DataFrame({"gamma": pd.array([0.1, None], dtype="Float64")})
    with ThreadPoolExecutor(1) as pool:
        table = railss.parameter_study("seed", samples, pool)
    assert table["status"].tolist() == ["critical", "invalid"]


@pytest.mark.parametrize("kwargs, message", [
    (dict(n_grid=10 ** 10), "the critical-speed grid of each variant of the study would need "
                            "about"),
    (dict(n_grid=10 ** 12), "(for 1e+12 grid speeds), more than the limit of"),
    (dict(samples={"gamma": np.linspace(0.1, 0.3, 100_000),
                   "c_sy": np.linspace(1e4, 2e4, 100_000)}),
     "the full-factorial design would need about"),
])
def test_sizes_beyond_the_memory_limit_are_refused_before_computing(kwargs, message):
    """Issue 17 item 9: the estimate and the limit, at once, through check_size."""
    samples = kwargs.pop("samples", {"gamma": [0.1]})
    counting = Counting()
    started = time.monotonic()
    with counting, pytest.raises(ValueError) as caught:
        railss.parameter_study("seed", samples, counting, **kwargs)
    assert message in str(caught.value) and "RAILSS_MAX_MEMORY" in str(caught.value)
    assert counting.variants == 0 and time.monotonic() - started < 5


@pytest.mark.parametrize("ride_speeds, message", [
    ([5000], "ride_speeds must be 0.01 to 1000 m/s"),
    (5000.0, "ride_speeds must be 0.01 to 1000 m/s"),
    ([30, -1], "ride_speeds must be finite and > 0"),
    (["fast"], "ride_speeds must be a number [m/s], got ['fast']"),
    ([True], "ride_speeds must be a number [m/s], got [True]"),
    ([30, 30.0], "ride_speeds repeat: 30, 30 [m/s]"),
])
def test_ride_speeds_are_refused_at_once_not_in_every_row(tmp_path, ride_speeds, message):
    """Issue 17 item 16: the ride index's own range, checked before the first variant."""
    counting = Counting()
    with counting, pytest.raises(ValueError) as caught:
        railss.parameter_study("seed", {"gamma": [0.1, 0.2]}, counting,
                               ride_speeds=ride_speeds, out=tmp_path / "study")
    assert message in str(caught.value)
    assert counting.variants == 0 and not (tmp_path / "study").exists()


@pytest.mark.parametrize("kwargs, message", [
    (dict(resume="yes"), "resume must be True or False, got 'yes'"),
    (dict(chunk_size="big"), "chunk_size must be an integer >= 1, got 'big'"),
    (dict(workers=0), "workers must be an integer >= 1, got 0"),
    (dict(tol=-1), "tol must be a positive, finite number [m/s], got -1.0"),
    (dict(v_max="150"), "v_max must be a number [m/s], got '150'"),
    (dict(n_grid=2.5), "n_grid must be an integer >= 2, got 2.5"),
    (dict(ride_speeds=[30], track="fra9"), "track: unknown track PSD 'fra9'"),
    (dict(out=""), "out: '' names no study directory"),
    (dict(executor=object()), "executor must be a concurrent.futures.Executor"),
])
def test_every_keyword_is_checked_before_anything_is_computed(tmp_path, monkeypatch, kwargs,
                                                              message):
    """Issue 17 item 13: a bad setting never costs the study first."""
    monkeypatch.chdir(tmp_path)
    kwargs.setdefault("out", tmp_path / "study")
    counting = Counting()
    with counting, pytest.raises((ValueError, TypeError)) as caught:
        railss.parameter_study("seed", {"gamma": [0.1, 0.2]}, kwargs.pop("executor", counting),
                               **kwargs)
    assert message in str(caught.value)
    assert counting.variants == 0 and os.listdir(tmp_path) == []


def test_an_executor_that_takes_no_tasks_is_one_line_and_leaves_nothing(tmp_path):
    """Issue 17 item 21: a shut-down executor or a closed dask Client, in railss's words."""
    pool = ThreadPoolExecutor(1)
    pool.shutdown()
    out = tmp_path / "study"
    with pytest.raises(ValueError, match="executor: the ThreadPoolExecutor takes no tasks: "
                                         "cannot schedule new futures after shutdown"):
        railss.parameter_study("seed", {"gamma": [0.1]}, pool, out=out)
    assert not out.exists()
    distributed = pytest.importorskip("distributed")
    client = distributed.Client(processes=False, dashboard_address=None)
    client.close()
    with pytest.raises(ValueError, match="executor: the dask Client is closed, not running"):
        railss.parameter_study("seed", {"gamma": [0.1]}, client, out=out)
    assert not out.exists()


_INTERRUPTED = """
import railss
design = railss.sample_design({design!r}, 200, "lhs", seed=4)
railss.parameter_study("seed", design, workers=2, chunk_size=1, out={out!r})
"""


@pytest.mark.slow
def test_ctrl_c_of_a_terminal_never_ends_in_a_traceback(tmp_path):
    """Issue 17 item 8: SIGINT to the whole process group (as a terminal sends Ctrl-C) early
    in the run, several times: the study's KeyboardInterrupt and nothing else (no traceback
    of the pool's thread or of a starting worker, no hang)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    (tmp_path / "spec.toml").write_text(
        "chunk_size = 1\ndesign = 'lhs'\nsamples = 200\n[distributions]\n"
        "gamma = ['uniform', 0.05, 0.3]\n")
    for attempt in range(4):
        out = tmp_path / f"study{attempt}"
        if attempt % 2:  # the command
            code = ("import sys\nfrom railss.cli import main\nsys.exit(main(['study', "
                    f"{str(tmp_path / 'spec.toml')!r}, '--out', {str(out)!r}, '--workers', "
                    "'2', '-q']))")
        else:  # a script
            code = _INTERRUPTED.format(design=DISTRIBUTIONS, out=str(out))
        process = subprocess.Popen([sys.executable, "-c", code], env=env, text=True,
                                   stderr=subprocess.PIPE, start_new_session=True)
        deadline = time.monotonic() + 120
        while len(list((out / "chunks").glob("chunk-*"))) < 1 + attempt % 3:
            assert process.poll() is None and time.monotonic() < deadline
            time.sleep(0.002)
        os.killpg(process.pid, signal.SIGINT)
        try:
            _, err = process.communicate(timeout=60)
        finally:
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
        if attempt % 2:  # the command: its one line, exit 130
            assert process.returncode == 130 and err.count("\n") == 1, err
            assert "railss study: interrupted" in err
        else:  # a script: the study's KeyboardInterrupt (chained, if it landed in a handler)
            assert err.rstrip().endswith("\nKeyboardInterrupt"), err
        for other in ("InvalidStateError", "Exception in thread", "spawn_main", "Fatal Python"):
            assert other not in err, err  # of the pool's thread, of a worker starting
