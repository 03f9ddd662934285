"""Parameter studies: numbers equal to the API's, errors in their rows, nothing lost on resume."""

import json
import multiprocessing
import os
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
from railss import variants
from study_helpers import kill_during_study

ROOT = Path(__file__).resolve().parents[1]
#: Variants of the studies that are killed mid-run.
N_LONG = 60
DISTRIBUTIONS = {"gamma": ("uniform", 0.05, 0.3), "k_px=k_py": ("normal", 1.189e6, 2e5, 5e5, 2e6)}


class Counting(ThreadPoolExecutor):
    """An in-process executor that counts the variants it is given."""

    def __init__(self):
        super().__init__(1)
        self.variants = 0

    def submit(self, function, *args, **kwargs):
        self.variants += len(args[3])  # _run_chunk(vehicle, columns, start, values, ...)
        return super().submit(function, *args, **kwargs)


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
