"""Issue 17 items 4, 9 and 15: the memory limit's setting (RAILSS_MAX_MEMORY, --max-memory),
the one size guard (railss._validate.check_size) before every allocation that grows with an
argument, and a StabilityStudy that refuses its arguments before it computes."""

import math
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import railss
from railss import _validate
from railss import cli
from railss.cli import main
from railss.study import StabilityStudy

ROOT = Path(__file__).resolve().parents[1]
BAD_LIMITS = ["lots", "0", "-1", "-2G", "nan", "inf", "1e400", "8KiB", "G", "B", "0x10"]


def run(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def one_error_line(err):
    lines = [line for line in err.splitlines() if ": warning: " not in line]
    assert len(lines) == 1, err
    return lines[0]


# -- 4. RAILSS_MAX_MEMORY and --max-memory --------------------------------------------------------

@pytest.mark.parametrize("text, size", [
    ("8e9", 8e9), ("2000000000", 2e9), ("8G", 8e9), ("500m", 5e8), ("1.5T", 1.5e12),
    ("8GB", 8e9), (" 2 G ", 2e9), ("1K", 1e3), ("100", 100.0), ("1kb", 1e3)])
def test_4_memory_sizes_are_bytes_or_decimal_suffixes(text, size):
    assert _validate.memory_size(text) == size


@pytest.mark.parametrize("text", BAD_LIMITS)
def test_4_a_bad_size_names_the_variable_the_value_and_the_forms(text):
    with pytest.raises(_validate.SettingError) as error:
        _validate.memory_size(text)
    message = str(error.value)
    assert message.startswith(f"RAILSS_MAX_MEMORY={text!r} is not a memory size")
    assert "K, M, G or T" in message and "--max-memory" in message


@pytest.mark.parametrize("text", ["lots", "0", "1e400"])
@pytest.mark.parametrize("argv", [["sweep"], ["sweep", "--values", "0.1", "-q"],
                                  ["critical-speed"], ["conicity"]])
def test_4_a_bad_variable_is_one_line_naming_it_in_every_command(capsys, monkeypatch, text,
                                                                  argv):
    """Was: every command failed with argparse's usage error about --values (the default
    range's size check read the variable while parsing), naming the wrong thing."""
    monkeypatch.setenv("RAILSS_MAX_MEMORY", text)
    code, out, err = run(capsys, *argv)
    line = one_error_line(err)
    assert code == 1 and out == ""
    assert line.startswith(f"railss {argv[0]}: error: RAILSS_MAX_MEMORY={text!r} is not a "
                           "memory size"), line
    assert "argument --values" not in line and "usage" not in err


@pytest.mark.parametrize("argv", [["--version"], ["--help"], ["sweep", "--help"],
                                  ["conicity", "--help"]])
def test_4_version_and_help_never_read_the_limit(capsys, monkeypatch, argv):
    def read(*args):
        raise AssertionError("the memory limit was read")
    monkeypatch.setenv("RAILSS_MAX_MEMORY", "lots")
    monkeypatch.setattr(_validate, "memory_limit", read)
    with pytest.raises(SystemExit) as info:
        main(argv)
    assert info.value.code == 0
    assert capsys.readouterr().out.startswith(("railss ", "usage:"))


@pytest.mark.parametrize("text", ["lots", "0", "1K"])
def test_4_max_memory_wins_over_the_variable(capsys, monkeypatch, text):
    """Was: the variable was read while parsing, before --max-memory applied."""
    monkeypatch.setenv("RAILSS_MAX_MEMORY", text)
    code, out, err = run(capsys, "--max-memory", "2G", "sweep", "-q")
    assert code == 0, err
    assert len(out.splitlines()) == 21  # the default 20 values and the header
    assert os.environ["RAILSS_MAX_MEMORY"] == text  # restored after the command
    code, out, err = run(capsys, "--max-memory=1K", "critical-speed")
    assert code == 1 and "more than the limit of 1 kB" in one_error_line(err)
    assert os.environ["RAILSS_MAX_MEMORY"] == text


def test_4_a_bad_max_memory_is_a_usage_error(capsys):
    with pytest.raises(SystemExit) as info:
        main(["--max-memory", "lots", "critical-speed"])
    err = capsys.readouterr().err
    assert info.value.code == 2 and "RAILSS_MAX_MEMORY" not in os.environ
    assert "argument --max-memory: 'lots' is not a memory size: give bytes" in err


def test_4_importing_and_parsing_read_no_limit():
    code = ("import railss, railss.cli, railss.stability, railss.study\n"
            "railss.cli.build_parser()\n"
            "import railss._validate as v\n"
            "try:\n"
            "    v.check_size('x', 1, 1)\n"
            "except v.SettingError as error:\n"
            "    print(error)\n")
    env = {**os.environ, "RAILSS_MAX_MEMORY": "lots", "PYTHONPATH": str(ROOT)}
    done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                          text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("RAILSS_MAX_MEMORY='lots' is not a memory size")


# -- 9. the one size guard ---------------------------------------------------------------------

SPREAD = {"gamma": ("uniform", 0.05, 0.3), "c_sy": ("uniform", 1e4, 4e4)}
HUGE = [
    ("the grid search", lambda: railss.critical_speed("seed", n_grid=10 ** 12, method="grid")),
    ("the grid search", lambda: railss.critical_speed("seed", n_grid=10 ** 400, method="grid")),
    ("the Saltelli design", lambda: railss.sobol_indices("seed", SPREAD, 10 ** 12, workers=1)),
    ("the frequency responses of the study",
     lambda: StabilityStudy("seed", bode_hz=(0.1, 50, 10 ** 10))),
    ("the stability map", lambda: StabilityStudy("seed", n_speeds=10 ** 12)),
    ("the speed grid", lambda: railss.speed_grid(n=10 ** 12)),
    ("the conicity grid", lambda: railss.conicity_grid(n=10 ** 12)),
    ("the stability map", lambda: StabilityStudy("seed", n_speeds=10 ** 5)),
    ("the time responses of the study",
     lambda: StabilityStudy("seed", duration=1e9).run(progress=False)),
    ("the bootstrap", lambda: railss.sobol_analysis(
        railss.sample_design(SPREAD, 8, "saltelli").assign(y=np.arange(32.0)), SPREAD, "y",
        num_resamples=10 ** 9)),
]


@pytest.mark.parametrize("what, call", HUGE, ids=[f"{w}-{k}" for k, (w, _) in enumerate(HUGE)])
def test_9_a_huge_size_is_refused_at_once_with_its_estimate_and_the_limit(what, call):
    """Was: a raw MemoryError (critical_speed's grid, the study's frequencies), or an attempt
    that never ended (a Saltelli design of 4e12 variants)."""
    railss.critical_speed("seed")  # imports and caches: the refusal alone is timed
    started = time.perf_counter()
    with pytest.raises(ValueError) as error:
        call()
    message = str(error.value)
    assert message.startswith(what), message
    assert re.search(r"would need (about [\d.e+]+ [kMGT]?B|unbounded memory) \(for ", message)
    assert "more than the limit of 2 GB" in message and "RAILSS_MAX_MEMORY" in message
    assert time.perf_counter() - started < 5


@pytest.mark.parametrize("what, call", [
    ("the pole locus", lambda: railss.pole_locus("seed", np.linspace(1.0, 100.0, 1000))),
    ("the stability map", lambda: railss.stability_map(
        "seed", np.linspace(1.0, 100.0, 1000), "gamma", np.linspace(0.1, 0.3, 1000))),
    ("the grid search", lambda: railss.critical_speed("seed", n_grid=1000, method="grid")),
    ("the values", lambda: _validate.value_range("0:1:200000")),
])
def test_9_every_size_goes_through_the_limit_in_force(monkeypatch, what, call):
    monkeypatch.setenv("RAILSS_MAX_MEMORY", "1M")
    with pytest.raises(ValueError, match=f"^{what} would need about .* more than the limit "
                                         "of 1 MB"):
        call()


def test_9_check_size_is_the_only_guard():
    """One estimate-and-refuse helper: no other 'would need' message, no MemoryError caught
    but the command line's last resort."""
    guards, catches = [], []
    for path in sorted((ROOT / "railss").rglob("*.py")):
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            where = f"{path.relative_to(ROOT)}:{number}"
            if "would need" in line and path.name != "_validate.py":
                guards.append(where)
            if re.search(r"except .*MemoryError", line):
                catches.append(where)
    assert guards == []
    assert len(catches) == 1 and catches[0].startswith("railss/cli.py:"), catches


def test_9_a_memory_error_names_the_limit(capsys, monkeypatch):
    def exhausted(name):
        raise MemoryError
    monkeypatch.setattr(cli, "load_vehicle", exhausted)
    code, _, err = run(capsys, "critical-speed")
    line = one_error_line(err)
    assert code == 1 and "out of memory before the size limit of 2 GB" in line


# -- 15. StabilityStudy checks every argument when it is made -------------------------------

@pytest.mark.parametrize("value", [0.5, 1.0, 0.0, -3.0, math.nan, math.inf, True, "100"])
def test_15_growth_limit_is_refused_when_the_study_is_made(value):
    """Was: growth_limit=0.5 ran the study and failed in a simulation with "duration must be
    positive ... got -0.336", a duration the user never set."""
    with pytest.raises(ValueError, match="^growth_limit must be"):
        StabilityStudy("seed", growth_limit=value)


@pytest.mark.parametrize("options, match", [
    (dict(bode_hz=(0.1, 50.0)), r"^bode_hz must be \(lowest > 0, highest, count >= 2\)"),
    (dict(bode_hz="0.1:50:10"), "^bode_hz must be"),
    (dict(bode_hz=(0.1, 50.0, 2.5)), "^bode_hz: the count must be an integer >= 2"),
    (dict(bode_hz=(True, 50.0, 10)), "^bode_hz: the lowest frequency"),
    (dict(bode_hz=("0.1", 50.0, 10)), "^bode_hz: the lowest frequency"),
    (dict(bode_hz=(5.0, 1.0, 10)), "need lowest < highest"),
    (dict(track_seed=-1), "^track_seed must be an integer >= 0"),
    (dict(track_seed=2.5), "^track_seed must be an integer >= 0"),
    (dict(sensitivity_parameters=["gama"]), "did you mean 'gamma'"),
    (dict(sensitivity_parameters=["d_yd"]), "zero or infinite"),
    (dict(speeds=["10", "20"]), "^speeds must be"),
    (dict(conicities=[True, 0.2]), "^conicities must be"),
    (dict(n_speeds=1), "^n_speeds must be an integer >= 2"),
    (dict(n_speeds=True), "^n_speeds must be an integer >= 2"),
    (dict(duration="8"), "^duration must be"),
])
def test_15_every_argument_is_checked_before_computing(options, match):
    started = time.perf_counter()
    with pytest.raises(ValueError, match=match):
        StabilityStudy("seed", **options)
    assert time.perf_counter() - started < 5  # milliseconds: nothing computed


def test_15_one_sensitivity_parameter_may_be_a_name():
    assert StabilityStudy("seed", sensitivity_parameters="gamma").sensitivity_parameters == (
        "gamma",)
