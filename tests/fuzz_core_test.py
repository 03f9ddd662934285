"""Property-based fuzzing (hypothesis) of the core surfaces of issue 17: the memory limit's
settings (RAILSS_MAX_MEMORY, --max-memory) with any command, the arguments of a
StabilityStudy, sobol_analysis and sobol_indices, and the size arguments of critical_speed,
pole_locus, stability_map, frequency_response and simulate.

Whatever comes in, railss answers or refuses with one line, before it computes: a bad
setting names RAILSS_MAX_MEMORY and never stops --version or --help; a refusal of a study's
or of the Sobol' indices' arguments comes before the first computation (quickly, and never
after the study ran); a size the limit refuses is refused before it is allocated, and one it
accepts allocates no more than its estimate said. The example counts come from the hypothesis
profile (tests/conftest.py): ``ci`` by default, ``RAILSS_FUZZ=long`` for a long run.
"""

import contextlib
import io
import math
import os
import re
import time
import tracemalloc
import warnings
from unittest import mock

import numpy as np
import pandas as pd
from hypothesis import HealthCheck, assume, given, settings, strategies as st

import railss
from railss import _validate
from railss.cli import main
from railss.response import frequency_response, simulate
from railss.study import StabilityStudy

#: Examples that compute (tenths of a second each) run a third of the profile's examples.
few = settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
               max_examples=max(1, settings().max_examples // 3))
quick = settings(suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])

SEED = railss.load_vehicle("seed")
PROFILE = railss.periodic_profile(1e-3, 20.0)
railss.critical_speed(SEED)  # imports and caches: the timed refusals time themselves alone


@contextlib.contextmanager
def memory_setting(value):
    """RAILSS_MAX_MEMORY set to ``value`` (None: unset) for the block, restored after."""
    before = os.environ.get("RAILSS_MAX_MEMORY")
    if value is None:
        os.environ.pop("RAILSS_MAX_MEMORY", None)
    else:
        os.environ["RAILSS_MAX_MEMORY"] = value
    try:
        yield
    finally:
        if before is None:
            os.environ.pop("RAILSS_MAX_MEMORY", None)
        else:
            os.environ["RAILSS_MAX_MEMORY"] = before


def size_of(text):
    """The size a setting means [bytes], or None where it is not a size."""
    try:
        return _validate.memory_size(text)
    except ValueError:
        return None


# -- the memory limit's settings with any command ---------------------------------------------

#: Settings of every kind: sizes in each form, and what is not a size.
settings_texts = st.one_of(
    st.sampled_from(["lots", "0", "-1", "-2G", "nan", "inf", "1e400", "8KiB", "G", "B", "0x10",
                     "1K", "100K", "1M", "2G", "8e9", " 4 G ", "1.5t", "8GB", "1e-3", ""]),
    st.builds(lambda number, suffix: f"{number:g}{suffix}",
              st.floats(0.001, 1e4), st.sampled_from(["", "K", "M", "G", "T", "B", "KB", "x"])),
    st.text(st.characters(blacklist_characters="\x00", blacklist_categories=("Cs",)),
            max_size=6))  # an environment holds no NUL

#: Commands that take at most tenths of a second; "sweep" parses its default values.
commands = st.sampled_from([
    ["--version"], ["--help"], ["sweep", "--help"], ["critical-speed", "--method", "grid"],
    ["modes", "--speed", "50"], ["sweep", "-q", "--v-max", "80"],
    ["sweep", "--values", "0.1", "-q", "--v-max", "80"], ["conicity", "--amplitudes", "2"],
    ["critical-speed", "--v-max", "abc"]])


def run_main(argv):
    err, out = io.StringIO(), io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            code = main(argv)
        except SystemExit as exit_:  # argparse: usage errors, --help, --version
            code = exit_.code
    return code, out.getvalue(), err.getvalue()


@few
@given(variable=st.one_of(st.none(), settings_texts),
       option=st.one_of(st.none(), settings_texts), argv=commands)
def test_any_memory_setting_with_any_command(variable, option, argv):
    railss.set_defaults("cli", sweep_values="0.1")  # the default path, one value: quick
    try:
        with memory_setting(variable):
            full = (["--max-memory", option] if option is not None else []) + argv
            code, out, err = run_main(full)
            assert os.environ.get("RAILSS_MAX_MEMORY") == variable  # restored
    finally:
        railss.reset_defaults()
    assert code in (0, 1, 2), (full, code, err)
    assert "Traceback" not in err and "internal error" not in err, (full, err)
    lines = [line for line in err.splitlines() if ": warning: " not in line]
    if option is not None and size_of(option) is None:  # a usage error of the option
        assert code == 2 and "error: argument --max-memory: " in err, (full, err)
        return
    if "abc" in argv:  # a usage error of the command's own option: nothing else is read
        assert code == 2 and "is not a memory size" not in err, (full, err)
        return
    if argv[-1] in ("--version", "--help"):  # nothing read, nothing refused
        assert code == 0 and out, (full, err)
        return
    bad_variable = variable is not None and variable.strip() and size_of(variable) is None
    if option is not None or not bad_variable:  # the variable is not read, or it is good
        assert "is not a memory size" not in err, (full, err)
    elif code != 0 or argv[0] != "conicity":  # read when a guard needs it (conicity's
        assert code == 1 and len(lines) == 1, (full, err)  # amplitudes as a list: no guard)
        assert f"error: RAILSS_MAX_MEMORY={variable!r} is not a memory size" in lines[0]
    if code == 1 and "would need" in err:  # a refusal by size names the limit in force
        limit = (size_of(option) if option is not None else size_of(variable)
                 if variable and variable.strip() else _validate.MEMORY_LIMIT)
        assert f"more than the limit of {_validate.size_text(limit)}" in err, (full, err)


# -- StabilityStudy: any argument is refused when the study is made ---------------------------

anything = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-10 ** 20, 10 ** 20),
    st.booleans(), st.none(), st.sampled_from(["", "abc", "1", "fra5"]),
    st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=4))
speeds_lists = st.lists(st.floats(0.5, 200.0), min_size=0, max_size=5)
study_arguments = {
    "speeds": st.one_of(anything, speeds_lists.map(sorted)),
    "conicities": st.one_of(anything, st.lists(st.floats(-0.1, 0.6), max_size=5).map(sorted)),
    "n_speeds": st.one_of(anything, st.integers(-2, 400), st.sampled_from([10 ** 7, 10 ** 12])),
    "bode_speeds": st.one_of(anything, speeds_lists),
    "time_speeds": st.one_of(anything, speeds_lists),
    "mode_speeds": st.one_of(anything, speeds_lists),
    "track": st.one_of(anything, st.sampled_from(["fra1", "fra55", "erri-low"])),
    "sensitivity_parameters": st.one_of(anything, st.lists(st.sampled_from(
        ["gamma", "k_px", "gama", "d_yd", "k_yd", "layout"]), max_size=3)),
    "bode_hz": st.one_of(anything, st.tuples(anything, anything, anything),
                         st.tuples(st.floats(0.01, 10), st.floats(0.1, 100),
                                   st.sampled_from([2, 100, 2.5, 10 ** 10, 10 ** 400]))),
    "duration": st.one_of(anything, st.floats(0.1, 1e12)),
    "growth_limit": st.one_of(anything, st.floats(0.0, 1e6)),
    "track_seed": st.one_of(anything, st.integers(-5, 2 ** 70)),
    "contact_amplitudes": st.one_of(anything, st.lists(st.floats(1e-4, 0.1), max_size=4).map(
        sorted)),
}


@quick
@given(arguments=st.dictionaries(st.sampled_from(sorted(study_arguments)), st.none(),
                                 max_size=4).flatmap(
    lambda keys: st.fixed_dictionaries({k: study_arguments[k] for k in keys})))
def test_any_study_argument_is_checked_when_the_study_is_made(arguments):
    started = time.perf_counter()
    tracemalloc.start()
    try:
        study = StabilityStudy(SEED, **arguments)
    except ValueError as error:  # VehicleError too
        message = str(error)
        assert "\n" not in message and "Traceback" not in message, message
        assert "would need" not in message or "more than the limit of 2 GB" in message
    else:  # what was kept is what run() can use
        assert study.growth_limit > 1 and math.isfinite(study.growth_limit)
        assert study.duration > 0 and math.isfinite(study.duration)
        low, high, count = study.bode_hz
        assert 0 < low < high and isinstance(count, int) and count >= 2
        assert len(study.speeds) >= 2 and np.all(np.diff(study.speeds) > 0)
        assert isinstance(study.track_seed, int) and study.track_seed >= 0
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    assert time.perf_counter() - started < 10, arguments  # nothing computed (milliseconds)
    assert peak < 100e6, (arguments, peak)  # no size allocated before its guard


@few
@given(duration=st.floats(1e3, 1e12), limit=st.sampled_from(["300M", "1G", "2G"]))
def test_a_study_too_long_is_refused_before_its_sweeps(duration, limit):
    with memory_setting(limit):
        steps = duration * 2000  # at least: 40 samples per metre at 50 m/s and more
        assume(steps * 8 * 60 > size_of(limit))
        def sweeps(*args, **kwargs):
            raise AssertionError("the sweeps began before the refusal")
        try:
            with mock.patch.object(railss.study, "pole_locus", sweeps):
                StabilityStudy(SEED, duration=duration).run(progress=False)
        except ValueError as error:
            assert str(error).startswith("the time responses of the study would need about")
        else:
            raise AssertionError("not refused")


# -- sobol_analysis and sobol_indices ---------------------------------------------------------

NAMES = ["gamma", "c_sy", "k_px"]
SPECS = {"gamma": ("uniform", 0.05, 0.3), "c_sy": ("uniform", 1e4, 4e4),
         "k_px": ("lognormal", 1.2e6, 0.2)}


@st.composite
def saltelli_tables(draw):
    d = draw(st.integers(1, 3))
    n = draw(st.integers(0, 12))
    unit = np.random.default_rng(draw(st.integers(0, 99))).random((n * (d + 2), d))
    table = pd.DataFrame(unit, columns=NAMES[:d])
    kind = draw(st.sampled_from(["linear", "product", "constant", "rounding", "nan", "text",
                                 "bools", "ints", "huge"]))
    y = {"linear": lambda: unit @ np.arange(1.0, d + 1),
         "product": lambda: np.prod(unit + 0.1, axis=1) * 50,
         "constant": lambda: np.full(len(unit), 61.0),
         "rounding": lambda: 61.0 + 1e-14 * unit[:, 0],
         "nan": lambda: np.where(unit[:, 0] > 0.8, np.nan, unit[:, 0]),
         "text": lambda: np.array(["fast"] * len(unit), dtype=object),
         "bools": lambda: unit[:, 0] > 0.5,
         "ints": lambda: (unit[:, 0] * 100).astype(int),
         "huge": lambda: 1e300 * unit[:, 0]}[kind]()
    names = draw(st.sampled_from([NAMES[:d], NAMES[:d] + ["x"], "gamma", [], NAMES[:1] * 2]))
    return table.assign(y=y), names, n


@quick
@given(data=saltelli_tables(),
       conf_level=st.one_of(st.none(), st.floats(-1, 2), st.sampled_from([0.95, True, "0.9"])),
       num_resamples=st.one_of(st.none(), st.integers(-1, 40), st.sampled_from([2.5, 10 ** 12])),
       seed=st.one_of(st.none(), st.integers(-3, 2 ** 40), st.sampled_from([1.5, "0", True])),
       output=st.sampled_from(["y", "yy", "gamma", 3]))
def test_any_sobol_analysis_is_indices_or_a_refusal(data, conf_level, num_resamples, seed,
                                                    output):
    table, names, n = data
    num_resamples = 20 if num_resamples is None else num_resamples  # the bootstrap: small
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            indices = railss.sobol_analysis(table, names, output, conf_level=conf_level,
                                            num_resamples=num_resamples, seed=seed)
        except ValueError as error:
            assert "\n" not in str(error) and str(error).strip()
            return
    frame = indices.to_pandas()
    assert list(frame["parameter"]) == list(names) and n >= railss.sobol.MIN_SAMPLES
    values = frame[["S1", "S1_conf", "ST", "ST_conf"]]
    if values.isna().any().any():  # undefined: every index, said so
        assert values.isna().all().all() and frame["note"].str.startswith("undefined").all()
    else:
        assert np.isfinite(values.to_numpy()).all()
        flagged = ((frame["S1_conf"] > railss.sobol.WIDE_CONF)
                   | (frame["ST_conf"] > railss.sobol.WIDE_CONF)
                   | (frame["S1"] + frame["S1_conf"] < 0) | (frame["S1"] - frame["S1_conf"] > 1)
                   | (frame["ST"] + frame["ST_conf"] < 0) | (frame["ST"] - frame["ST_conf"] > 1))
        assert (frame["note"].notna() == flagged).all(), frame
    warned = [w for w in caught if issubclass(w.category, UserWarning)]
    assert bool(warned) == bool(frame["note"].notna().any()), [str(w.message) for w in caught]
    assert all(issubclass(w.category, UserWarning) for w in caught), [
        (w.category, str(w.message)) for w in caught]


def fake_study(calls):
    """parameter_study's stand-in: records the call, returns a finite table at once."""
    def study(vehicle, design, **kwargs):
        x = design.to_numpy() / design.to_numpy().mean(axis=0)
        y = x @ np.arange(1.0, x.shape[1] + 1)
        try:  # a bad speed: refused before any variant, as parameter_study does
            rides = {f"ride_index_{float(v):g}": 2 + y / 10
                     for v in kwargs.get("ride_speeds", ())}
        except ValueError:
            raise ValueError("ride speeds must be numbers") from None
        calls.append(kwargs)
        return design.assign(critical_speed=30 + y, frequency=2 + y / 100,
                             wavelength=20 + y / 10, mode="hunting", status="critical",
                             **rides)
    return study


@quick
@given(names=st.lists(st.sampled_from(NAMES), min_size=0, max_size=3, unique=True),
       bad_spec=st.one_of(st.none(), st.sampled_from([("uniform", 0.3, 0.1), ("normal",),
                                                      "uniform", ("beta", 1, 2)])),
       n=st.one_of(st.integers(-2, 40), st.sampled_from([10 ** 12, 10 ** 400, 4.0, 4.5, True,
                                                         "8"])),
       seed=st.one_of(st.none(), st.integers(-3, 100), st.sampled_from([1.5, "0", True])),
       conf_level=st.one_of(st.none(), st.floats(-1, 2), st.sampled_from([True, "0.9"])),
       output=st.sampled_from(["critical_speed", "frequency", "wavelength", "mode",
                               "critical_sped", "ride_index_30", 5]),
       ride_speeds=st.sampled_from([(), (30.0,), ("x",)]))
def test_any_sobol_indices_argument_is_refused_before_the_study(names, bad_spec, n, seed,
                                                                conf_level, output,
                                                                ride_speeds):
    distributions = {name: SPECS[name] for name in names}
    if bad_spec is not None:
        distributions["c_sz"] = bad_spec
    calls = []
    kwargs = {"ride_speeds": ride_speeds} if ride_speeds else {}
    with mock.patch.object(railss.sobol, "parameter_study", fake_study(calls)), \
            warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # wide intervals of a small n
        try:
            result = railss.sobol_indices("seed", distributions, n, seed=seed,
                                          conf_level=conf_level, output=output, **kwargs)
        except ValueError as error:
            assert not calls, f"refused after the study: {error}"  # nothing computed first
            assert "\n" not in str(error)
            return
    assert len(calls) == 1 and list(result.table["parameter"]) == list(distributions)


# -- size arguments never allocate beyond the guard -------------------------------------------

#: Each function of a size argument, made from that size (the inputs an argument stands for
#: are made outside the measurement: the guard is about what the function allocates).
SIZED = {
    "critical_speed": lambda n: (None, lambda: railss.critical_speed(SEED, n_grid=n,
                                                                     method="grid")),
    "pole_locus": lambda n: (np.linspace(5.0, 120.0, n),
                             lambda v: railss.pole_locus(SEED, v)),
    "stability_map": lambda n: ((np.linspace(5.0, 120.0, n), np.linspace(0.05, 0.3, n)),
                                lambda a: railss.stability_map(SEED, a[0], "gamma", a[1])),
    "frequency_response": lambda n: (np.linspace(1.0, 300.0, n),
                                     lambda w: frequency_response(SEED, 50.0, w)),
    "simulate": lambda n: (None, lambda: simulate(SEED, 50.0, PROFILE, n * 1e-3, dt=1e-3)),
}
#: The largest size of each whose input fits in a test: beyond, only refusals are asked for.
LARGEST_INPUT = {"pole_locus": 10 ** 6, "stability_map": 3000, "frequency_response": 10 ** 6}
#: Limits under which what each accepts computes in tenths of a second (the measurement
#: slows numpy down); sizes that fill them.
LIMITS = {"critical_speed": ["4M", "32M"], "frequency_response": ["8M", "32M"],
          "pole_locus": ["1M", "4M"], "simulate": ["4M", "32M"], "stability_map": ["4M", "16M"]}
#: The sizes whose peaks make the baseline: the smallest, and one past the frequency
#: response's first chunk of 256 frequencies.
BASELINE_SIZES = {"frequency_response": (2, 300), "stability_map": (2, 8)}
_BASELINE = {}


def measured(name, n):
    """``(peak traced memory [bytes], seconds, the ValueError or None)`` of one call."""
    argument, call = SIZED[name](n)
    arrays = argument if isinstance(argument, tuple) else (argument,)
    inputs = sum(a.nbytes for a in arrays if isinstance(a, np.ndarray))
    tracemalloc.start()
    started = time.perf_counter()
    error = None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            call() if argument is None else call(argument)
    except ValueError as caught:
        error = caught
    finally:
        seconds = time.perf_counter() - started
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return peak, seconds, error, inputs


def baseline(name):
    """What the function allocates whatever the size (its model, its first chunk)."""
    if name not in _BASELINE:
        with memory_setting(None):
            _BASELINE[name] = max(measured(name, k)[0]
                                  for k in BASELINE_SIZES.get(name, (2, 30)))
    return _BASELINE[name]


@few
@given(name=st.sampled_from(sorted(SIZED)), exponent=st.floats(0.3, 12.0),
       which=st.integers(0, 1))
def test_a_size_never_allocates_beyond_the_guard(name, exponent, which):
    n, limit = max(2, int(10 ** exponent)), LIMITS[name][which]
    assume(n <= LARGEST_INPUT.get(name, math.inf))
    base = baseline(name)
    with memory_setting(limit):
        peak, seconds, error, inputs = measured(name, n)
    allowed = size_of(limit)
    if error is not None:
        message = str(error)
        match = re.search(r"would need about ([\d.e+]+) (bytes|kB|MB|GB|TB) \(for .*\), more "
                          r"than the limit of ([\d.]+ MB)", message)
        assert match, message
        assert match.group(3) == _validate.size_text(allowed), message
        # refused, not attempted: at most a copy or two of the input the caller made
        assert peak - base < 0.1 * allowed + 2 * inputs, (name, n, peak, base)
        assert seconds < 10, (name, n, seconds)  # milliseconds, on a busy machine too
    else:  # accepted: within what the estimate promised (up to a fifth it leaves out)
        assert peak - base <= 1.2 * allowed, (name, n, peak / 1e6, base / 1e6)
