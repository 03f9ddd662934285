"""Defaults in one place (railss.config) and numbers through railss._validate.

Three kinds of test, each able to fail:

- every key of ``railss.config.defaults`` changes the behaviour of the function that reads it
  when set with ``set_defaults``, and ``reset_defaults`` restores it (and every key has such a
  test);
- no literal default of a public function repeats a config value (the same default in two
  places), except the listed ones;
- the public functions of track, response, designs and model refuse a bool given for a number,
  naming the argument.
"""

import inspect
import re
import struct
import sys
import types

import matplotlib
import numpy as np
import pandas as pd
import pytest

import railss
from railss import cli, config, designs, report_html, response, track, variants
from railss.model import linear_model, state_space

matplotlib.use("Agg")

PROFILE = track.periodic_profile(1e-3, 20.0)


@pytest.fixture(autouse=True)
def _restore_defaults():
    yield
    railss.reset_defaults()


# --- every key changes what reads it --------------------------------------------------------

def _critical(**kwargs):
    result = railss.critical_speed("seed", **kwargs)
    return result.status, result.v_min, result.v_max, result.method, result.speed


def _parameter_study_n_grid(monkeypatch):
    seen = []

    class Stop(Exception):
        pass

    def spy(vehicle, options):
        seen.append(options["n_grid"])
        raise Stop

    monkeypatch.setattr(variants, "variant_critical_speed", spy)
    with pytest.raises(Stop):
        railss.parameter_study("seed", pd.DataFrame({"gamma": [0.1]}), workers=1)
    return seen[-1]


def _parameter_study_nonlinear_above(monkeypatch):
    from concurrent.futures import ThreadPoolExecutor

    seen = []

    def spy(vehicle, linear, options, nonlinear, wheel_rail):
        seen.append(nonlinear["above"])
        raise ValueError("observed")  # the variant's failure, said in its row

    monkeypatch.setattr(variants, "variant_nonlinear_critical_speed", spy)
    with ThreadPoolExecutor(1) as pool:  # in this process: the spy is what the chunk calls
        study = railss.parameter_study(
            "seed", pd.DataFrame({"gamma": [0.1]}), pool, nonlinear=True,
            wheel_rail=dict(friction=0.3, flange_clearance=0.0091, flange_stiffness=1.46e7))
    assert study["nonlinear_status"].tolist() == ["failed"]
    return seen[-1]


def _study(attribute):
    def observe(monkeypatch):
        value = getattr(railss.StabilityStudy("seed"), attribute)
        return (float(value[0]), float(value[-1]), len(value)) if isinstance(
            value, np.ndarray) else value
    return observe


def _png_width(monkeypatch, tmp_path_factory):
    figure = matplotlib.figure.Figure(figsize=(2, 1))
    figure.add_subplot().plot([0, 1])
    png = report_html.save_figure(types.SimpleNamespace(name="f", figure=figure),
                                  tmp_path_factory.mktemp("png"))
    return struct.unpack(">I", png[16:20])[0]  # the IHDR width [pixels]


def _modes_shown(monkeypatch):
    modes = pd.DataFrame({"label": [f"mode {k}" for k in range(20)],
                          "damped_frequency_hz": np.arange(20.0), "frequency_hz": np.arange(20.0),
                          "damping_ratio": np.linspace(0.01, 0.5, 20),
                          "pole": np.full(20, -1 + 2j)})
    results = types.SimpleNamespace(
        critical_speed=types.SimpleNamespace(status="critical"),
        study=types.SimpleNamespace(mode_speeds=(50.0,)), mode_speeds=(50.0,),
        modes={50.0: modes}, speed_labels={50.0: "below"})
    table = dict(report_html.SECTIONS)["modes"](results).__dict__["parts"][-1]
    return len(table.shown)


def _sensitivity_shown(monkeypatch):
    tops = []
    monkeypatch.setattr(report_html.stability_plot, "sensitivity_plot",
                        lambda table, top: tops.append(top))
    dict(report_html.SECTIONS)["sensitivity"](
        types.SimpleNamespace(sensitivity=pd.DataFrame({"rel_step": [0.01]})))
    return tops[-1]


def _cli(*argv):
    def observe(monkeypatch):
        parsed = cli.build_parser().parse_args(list(argv))
        value = parsed.n_speeds if argv[0] == "locus" else parsed.values
        return tuple(np.atleast_1d(value).tolist())
    return observe


def _band(monkeypatch):
    return (track.random_profile("fra5", seed=1).band, track.track_psd("fra5").variance(),
            float(response.rms_response("seed", 40.0, "fra5", outputs=["y_w1"]).iloc[0]),
            response.ride_index("seed", 40.0, "fra5"))


def _simulate_dt(wavelength):
    def observe(monkeypatch):
        profile = track.periodic_profile(1e-3, wavelength)
        return (response.default_dt("seed", 50.0, profile),
                float(response.simulate("seed", 50.0, profile, 0.05).time[1]))
    return observe


def _sensitivity_tol(monkeypatch):
    seen = []

    class Stop(Exception):
        pass

    def spy(vehicle, **kwargs):
        seen.append(kwargs["tol"])
        raise Stop

    monkeypatch.setattr(railss.stability.parametric, "critical_speed", spy)
    with pytest.raises(Stop):
        railss.sensitivity("seed", ["gamma"])
    return seen[-1]


def _sobol(monkeypatch):
    spec = {name: ("uniform", -1.0, 1.0) for name in ("x1", "x2")}
    design = railss.sample_design(spec, 64, "saltelli", seed=2)
    x = design.to_numpy()
    # seed 1: SALib leaves a seed of 0 unused (its bootstrap then differs from call to call)
    indices = railss.sobol_analysis(design.assign(y=x[:, 0] + 0.5 * x[:, 1] ** 2), spec, "y",
                                    seed=1)
    return indices.conf_level, tuple(indices["S1_conf"].round(12))


def _geometry(monkeypatch):
    geometry = railss.contact_geometry("S1002", "60E1", y=[-1e-3, 0.0, 1e-3])
    row = geometry.table.iloc[1]
    return (geometry.e0, float(row["r_left"]), float(row["angle_left"]),
            dict(railss.contact.PAIR_DEFAULTS))


def _contact_parameters(monkeypatch):
    return (tuple(railss.contact_parameters("S1002", "60E1", Q=1e5).values()),
            dict(railss.contact.PAIR_DEFAULTS))


def _contact_profiles(monkeypatch):
    keys = railss.contact_parameters(Q=1e5)
    parsed = cli.build_parser().parse_args(["conicity"])
    return keys["gamma"], keys["chi_y"], parsed.wheel, parsed.rail


#: key -> (observe(monkeypatch[, tmp_path_factory]), a new value)
FLANGE = dict(friction=0.3, flange_clearance=0.0091, flange_stiffness=1.46e7)


def _nonlinear_end(mp):
    """The leading wheelset's last lateral displacement of a short nonlinear run."""
    result = railss.simulate_nonlinear("seed", 70.0, None, 0.5, {"y_w1": 0.005},
                                       outputs=["y_w1"], **FLANGE)
    return float(np.ravel(result.outputs)[-1])


def _derailed(mp):
    try:
        railss.simulate_nonlinear("seed", 90.0, None, 1.0, {"y_w1": 0.009}, outputs=["y_w1"],
                                  **FLANGE)
    except railss.DerailmentError:
        return "derailed"
    return "on the rails"


def _ramp(attribute):
    def observe(mp):
        settle = {} if attribute == "settle" else {"settle": 0.2}
        ramp = railss.ramp_down("seed", rate=40.0, **settle, **FLANGE)
        return getattr(ramp, attribute)
    return observe


def _cycles(observe):
    def run(mp):
        wheelset = railss.load_vehicle("seed").replace(layout="wheelset")
        return observe(railss.nonlinear_critical_speed(wheelset, max_points=3, **FLANGE),
                       railss.limit_cycles(wheelset, 100.0, 150.0, **FLANGE))
    return run


KEY_CHECKS = {
    "critical_speed.v_min": (lambda mp: _critical(), 70.0),
    "critical_speed.v_max": (lambda mp: _critical(), 50.0),
    "critical_speed.tol": (lambda mp: _critical(method="grid"), 5.0),
    "critical_speed.n_grid": (lambda mp: railss.critical_speed("seed", method="grid").n_grid, 3),
    "critical_speed.method": (lambda mp: _critical(), "grid"),
    "critical_speed.exact_max_states": (lambda mp: _critical(), 10),
    "sensitivity.rel_step": (
        lambda mp: railss.sensitivity("seed", ["gamma"], v_max=80.0).rel_step, 0.05),
    "sensitivity.tol": (_sensitivity_tol, 1e-4),
    "parameter_study.n_grid": (_parameter_study_n_grid, 5),
    "parameter_study.nonlinear_above": (_parameter_study_nonlinear_above, 1.1),
    "study.v_range": (_study("speeds"), (10.0, 100.0)),
    "study.nonlinear_evaluations": (_study("nonlinear_evaluations"), 1000),
    "study.n_speeds": (_study("speeds"), 20),
    "study.gamma_range": (_study("conicities"), (0.05, 0.3)),
    "study.n_conicities": (_study("conicities"), 5),
    "study.bode_hz": (_study("bode_hz"), (0.5, 20.0, 100)),
    "study.duration": (_study("duration"), 2.0),
    "study.growth_limit": (_study("growth_limit"), 10.0),
    "study.track": (_study("track"), "fra4"),
    "study.track_seed": (_study("track_seed"), 7),
    "track.band": (_band, (2.0, 60.0)),
    "track.length": (lambda mp: track.random_profile("fra5", seed=1).x[-1], 1000.0),
    "track.points_per_wavelength": (lambda mp: track.random_profile("fra5", seed=1).x.size, 16),
    "simulate.samples_per_wavelength": (_simulate_dt(0.5), 20),
    "simulate.pole_step": (_simulate_dt(20.0), 0.25),
    "nonlinear.method": (_nonlinear_end, "LSODA"),
    "nonlinear.rtol": (_nonlinear_end, 1e-3),
    "nonlinear.atol": (_nonlinear_end, 1e-4),
    "nonlinear.derailment": (_derailed, 1e-4),
    "ramp_down.start": (_ramp("v_start"), 1.2),
    "ramp_down.end": (_ramp("v_end"), 0.5),
    "ramp_down.threshold": (_ramp("threshold"), 1e-3),
    "ramp_down.settle": (_ramp("settle"), 0.5),
    "limit_cycles.max_points": (_cycles(lambda critical, cycles: cycles.stopped), 3),
    "limit_cycles.range_above": (_cycles(lambda critical, cycles: critical.cycles.v_max), 1.1),
    "sobol.conf_level": (_sobol, 0.5),
    "sobol.num_resamples": (_sobol, 20),
    "contact.wheel": (_contact_profiles, "cone 1:20"),
    "contact.rail": (_contact_profiles, "54E1"),
    "contact.gauge": (_geometry, 1.430),
    "contact.inclination": (_geometry, 1 / 30),
    "contact.flange_back": (_geometry, 1.355),
    "contact.r0": (_geometry, 0.5),
    "contact.amplitude": (_contact_parameters, 2e-3),
    "contact.E": (_contact_parameters, 200e9),
    "contact.nu": (_contact_parameters, 0.28),
    "report.dpi": (_png_width, 50),
    "report.n_modes_shown": (_modes_shown, 3),
    "report.n_sensitivity_shown": (_sensitivity_shown, 5),
    "cli.locus_n_speeds": (_cli("locus", "--out", "x.png"), 30),
    "cli.sweep_values": (_cli("sweep"), "0.1:0.2:3"),
}


def test_every_config_key_has_a_check():
    assert set(KEY_CHECKS) == set(config.defaults), (
        "a config key without a test that changing it changes what reads it (or a test of a "
        "key that is gone)")


@pytest.mark.parametrize("key", sorted(KEY_CHECKS))
def test_set_defaults_changes_the_behaviour_and_reset_restores_it(key, monkeypatch,
                                                                  tmp_path_factory):
    observe, new = KEY_CHECKS[key]
    args = (monkeypatch, tmp_path_factory)[:len(inspect.signature(observe).parameters)]
    assert new != config.defaults[key]
    before = observe(*args)
    topic, name = key.split(".")
    railss.set_defaults(topic, **{name: new})
    assert config.defaults[key] == new
    changed = observe(*args)
    assert changed != before, f"setting {key} = {new!r} changed nothing: {changed!r}"
    railss.reset_defaults()
    assert observe(*args) == before, f"reset_defaults did not restore {key}"


def test_set_defaults_refuses_an_unknown_key():
    with pytest.raises(KeyError, match=r"did you mean 'track.band'"):
        railss.set_defaults("track", bnad=(1.0, 100.0))


def test_a_bad_config_value_is_refused_by_what_reads_it():
    railss.set_defaults("simulate", pole_step=True)
    with pytest.raises(ValueError, match=r'defaults\["simulate.pole_step"\] must be'):
        response.default_dt("seed", 50.0, PROFILE)
    railss.set_defaults("track", points_per_wavelength=2)
    with pytest.raises(ValueError, match=r"points_per_wavelength.*>= 5"):
        track.random_profile("fra5", seed=1)
    railss.set_defaults("sensitivity", rel_step=True)
    with pytest.raises(ValueError, match=r"rel_step must be .*True"):
        railss.sensitivity("seed")
    railss.set_defaults("sobol", num_resamples=True)
    with pytest.raises(ValueError, match=r"num_resamples must be .*True"):
        railss.sobol_analysis(pd.DataFrame({"y": [1.0]}), ["x"], "y")
    railss.set_defaults("contact", gauge=True)
    with pytest.raises(ValueError, match=r"gauge must be .*True"):
        railss.contact_geometry("S1002", "60E1")


# --- the same default in two places ----------------------------------------------------------

def _literal(value):
    """Whether a default is a literal that a config value could repeat: a number (not a bool),
    a string, or a tuple of them."""
    if isinstance(value, tuple):
        return bool(value) and all(map(_literal, value))
    return isinstance(value, (int, float, str)) and not isinstance(value, bool)


def _public_callables():
    """``(qualified name, callable)`` of railss.__all__: functions, classes and their public
    methods."""
    for name in railss.__all__:
        obj = getattr(railss, name)
        if inspect.isclass(obj):
            yield name, obj
            for attr, member in vars(obj).items():
                if callable(member) and not attr.startswith("_"):
                    yield f"{name}.{attr}", member
        elif callable(obj):
            yield name, obj


def _defaults_repeating_config():
    """``{(function, argument, key)}``: a literal default equal to the config value of ``key``.

    Also the public upper-case constants of the modules of railss.__all__, argument
    ``None``: a module constant that repeats a config value is the same default twice.
    """
    found = set()
    values = [(key, value) for key, value in config.defaults.items() if _literal(value)]

    def check(where, argument, default):
        if _literal(default):
            found.update((where, argument, key) for key, value in values
                         if type(value) is type(default) or (
                             isinstance(value, (int, float)) and isinstance(default, (int, float)))
                         if value == default)

    for where, obj in _public_callables():
        try:
            parameters = inspect.signature(obj).parameters.values()
        except (TypeError, ValueError):
            continue
        for parameter in parameters:
            check(where, parameter.name, parameter.default)
    # the modules of the public names as users import them (railss.stability, not its parts)
    modules = {sys.modules[".".join(getattr(railss, name).__module__.split(".")[:2])]
               for name in railss.__all__ if hasattr(getattr(railss, name), "__module__")}
    modules -= {config}
    for module in modules:
        for name, value in vars(module).items():
            if name.isupper() and not name.startswith("_"):
                check(f"{module.__name__.removeprefix('railss.')}.{name}", None, value)
    return found


#: Real duplicates still to move into config (none left: the literals of pole_locus,
#: solve_parameter, sensitivity, parameter_study, sobol, contact and cli read it now).
TO_MOVE = []
#: The same value by coincidence, not the same default: nothing to move.
COINCIDENCES = {
    ("damping_plot", "max_damping", "simulate.pole_step"),  # 0.5: a damping ratio, not a step
    ("critical_speed_histogram_plot", "bins", "critical_speed.method"),  # "auto" of numpy
    ("variants.CHUNK", None, "sobol.num_resamples"),  # 200: variants per chunk of a study
    ("variants.CHUNK", None, "limit_cycles.max_points"),  # 200 too
    ("ramp_down", "rate", "critical_speed.v_min"),  # 1 m/s per s, the literal default
    ("stability.RTOL", None, "nonlinear.atol"),  # 1e-8: the eigenvalue test's own tolerance
}


def test_no_default_repeats_a_config_value():
    found = _defaults_repeating_config()
    unexpected = found - set(TO_MOVE) - COINCIDENCES
    assert not unexpected, (
        "a literal default equals a config value (the same default in two places): read "
        f"railss.config.defaults when the argument is None instead: {sorted(unexpected, key=str)}")


def test_the_listed_coincidences_are_still_there():
    assert COINCIDENCES <= _defaults_repeating_config(), "remove what is gone from COINCIDENCES"


def test_the_check_finds_a_planted_duplicate(monkeypatch):
    monkeypatch.setitem(config.defaults, "track.length", 256)  # equivalent_conicity's n_nodes
    assert ("equivalent_conicity", "n_nodes", "track.length") in _defaults_repeating_config()


def test_the_moved_constants_read_config():
    railss.set_defaults("track", band=(2.0, 50.0))
    railss.set_defaults("simulate", samples_per_wavelength=7, pole_step=0.1)
    assert track.DEFAULT_BAND == (2.0, 50.0)
    assert (response.SAMPLES_PER_WAVELENGTH, response.POLE_STEP) == (7, 0.1)
    with pytest.raises(AttributeError):
        track.NO_SUCH_NAME  # noqa: B018


# --- a bool for a number is refused, naming the argument -------------------------------------

def _law():
    vehicle = railss.load_vehicle("seed")
    return railss.model.linear_wheel_rail(vehicle, railss.model.body_model(vehicle))


Q = np.zeros(17)
ETA = np.zeros(4)
X = np.linspace(0.0, 10.0, 11)
SAMPLED = track.SampledProfile(X, np.sin(X))
UNIFORM = {"gamma": ("uniform", 0.1, 0.3)}

BOOL_CALLS = {
    # track
    "periodic_profile eta0": (lambda: track.periodic_profile(True, 20.0), "eta0"),
    "periodic_profile wavelength": (lambda: track.periodic_profile(1e-3, True), "wavelength"),
    "SinusoidalProfile amplitudes": (lambda: track.SinusoidalProfile([True], [20.0]),
                                     "amplitudes"),
    "SinusoidalProfile wavelengths": (lambda: track.SinusoidalProfile([1e-3], [20.0, True]),
                                      "wavelengths"),
    "SinusoidalProfile phases": (lambda: track.SinusoidalProfile([1e-3], [20.0], True),
                                 "phases"),
    "SampledProfile x": (lambda: track.SampledProfile([True, 1.0, 2.0, 3.0], [0.0] * 4),
                         "distances x"),
    "SampledProfile eta": (lambda: track.SampledProfile(X, [True] * 11), "alignments eta"),
    "SampledProfile shortest_wavelength": (
        lambda: track.SampledProfile(X, np.sin(X), shortest_wavelength=True),
        "shortest_wavelength"),
    "TrackProfile call": (lambda: SAMPLED(True), "distances x"),
    "TrackPSD A": (lambda: track.TrackPSD("mine", True, 0.8), "A"),
    "TrackPSD omega_c": (lambda: track.TrackPSD("mine", 1e-6, True), "omega_c"),
    "TrackPSD omega_r": (lambda: track.TrackPSD("mine", 1e-6, 0.8, True), "omega_r"),
    "TrackPSD k": (lambda: track.TrackPSD("mine", 1e-6, 0.8, 0.0, True), "k"),
    "TrackPSD.variance band": (lambda: track.track_psd("fra5").variance((True, 120.0)), "band"),
    "random_profile length": (lambda: track.random_profile("fra5", length=True), "length"),
    "random_profile band": (lambda: track.random_profile("fra5", band=(1.0, True)), "band"),
    "random_profile dx": (lambda: track.random_profile("fra5", dx=True), "dx"),
    "random_profile seed": (lambda: track.random_profile("fra5", seed=True), "seed"),
    "wheelset_inputs v": (lambda: track.wheelset_inputs("seed", PROFILE, True, X), "speed"),
    "wheelset_inputs t": (lambda: track.wheelset_inputs("seed", PROFILE, 50.0, [True, 0.1]),
                          "t"),
    "wheelset_inputs x_start": (
        lambda: track.wheelset_inputs("seed", PROFILE, 50.0, X, x_start=True), "x_start"),
    # response
    "frequency_response v": (lambda: response.frequency_response("seed", True, [1.0]), "speed"),
    "frequency_response omega": (lambda: response.frequency_response("seed", 50.0, [True, 2.0]),
                                 "omega"),
    "simulate v": (lambda: response.simulate("seed", True, PROFILE, 0.1), "speed"),
    "simulate duration": (lambda: response.simulate("seed", 50.0, PROFILE, True), "duration"),
    "simulate dt": (lambda: response.simulate("seed", 50.0, PROFILE, 0.1, dt=True), "dt"),
    "simulate x_start": (lambda: response.simulate("seed", 50.0, PROFILE, 0.1, x_start=True),
                         "x_start"),
    "simulate initial_state": (
        lambda: response.simulate("seed", 50.0, PROFILE, 0.1, initial_state=[True] * 34),
        "initial_state"),
    "simulate initial_state dict": (
        lambda: response.simulate("seed", 50.0, PROFILE, 0.1, initial_state={"y_w1": True}),
        "initial_state['y_w1']"),
    "default_dt v": (lambda: response.default_dt("seed", True, PROFILE), "speed"),
    "track_delays v": (lambda: response.track_delays("seed", True), "speed"),
    "rms_response v": (lambda: response.rms_response("seed", True, "fra5"), "speed"),
    "rms_response band": (lambda: response.rms_response("seed", 40.0, "fra5", band=(True, 9.0)),
                          "band"),
    "ride_index v": (lambda: response.ride_index("seed", True, "fra5"), "speed"),
    "ride_index x": (lambda: response.ride_index("seed", 40.0, "fra5", x=True), "x"),
    "ride_index z": (lambda: response.ride_index("seed", 40.0, "fra5", z=True), "z"),
    "ride_index band": (lambda: response.ride_index("seed", 40.0, "fra5", band=(1.0, True)),
                        "band"),
    "sperling_weight f": (lambda: response.sperling_weight(True), "f"),
    "sperling_index f": (lambda: response.sperling_index([True, 2.0], [1.0, 1.0]), "f"),
    "sperling_index psd": (lambda: response.sperling_index([1.0, 2.0], [True, 1.0]), "psd"),
    # designs
    "factorial_design values": (lambda: designs.factorial_design({"gamma": [True, 0.2]}),
                                "grid values of gamma"),
    "sample_design n": (lambda: designs.sample_design(UNIFORM, True), "n"),
    "sample_design seed": (lambda: designs.sample_design(UNIFORM, 4, "lhs", seed=True), "seed"),
    "sample_design distribution": (
        lambda: designs.sample_design({"gamma": ("uniform", True, 0.3)}, 4),
        "distribution of gamma"),
    # model
    "state_space v": (lambda: state_space("seed", True), "speed"),
    "LinearModel.state_matrix speeds": (lambda: linear_model("seed").state_matrix(True),
                                        "speed"),
    "LinearModel.damping v": (lambda: linear_model("seed").damping(True), "speed"),
    "LinearModel.second_order v": (lambda: linear_model("seed").second_order(True), "speed"),
    "LinearWheelRail.force q": (lambda: _law().force([True] * 17, Q, 30.0, ETA), "q"),
    "LinearWheelRail.force q_dot": (lambda: _law().force(Q, [True] * 17, 30.0, ETA), "q_dot"),
    "LinearWheelRail.force v": (lambda: _law().force(Q, Q, True, ETA), "speed"),
    "LinearWheelRail.force eta": (lambda: _law().force(Q, Q, 30.0, [True] * 4), "eta"),
    "layout_coordinates layout": (lambda: railss.model.layout_coordinates(True), "layout"),
    # the nonlinear model and its simulation
    **{f"nonlinear_system {name}": (
        lambda name=name: railss.nonlinear_system("seed", **{**FLANGE, name: True}), name)
       for name in ("friction", "flange_clearance", "flange_stiffness")},
    **{f"nonlinear_model {name}": (
        lambda name=name: railss.model.nonlinear_model(
            "seed", **{"creep_law": "polach", **FLANGE, name: True}), name)
       for name in ("friction", "flange_clearance", "flange_stiffness")},
    **{f"nonlinear_wheel_rail {name}": (
        lambda name=name: railss.model.nonlinear_wheel_rail(
            railss.load_vehicle("seed"), railss.model.body_model(railss.load_vehicle("seed")),
            **{"creep_law": "polach", **FLANGE, name: True}), name)
       for name in ("friction", "flange_clearance", "flange_stiffness")},
    "creep_saturation u": (lambda: railss.creep_saturation([True]), "u"),
    "NonlinearWheelRail.force v": (
        lambda: railss.model.nonlinear_model("seed", creep_law="polach", **FLANGE).law.force(
            Q, Q, True, ETA), "speed"),
    "VehicleIOSystem v": (lambda: railss.model.VehicleIOSystem(
        railss.model.nonlinear_model("seed", creep_law="polach", **FLANGE), v=True), "speed"),
    "simulate_nonlinear v": (lambda: response.simulate_nonlinear("seed", True, None, 0.1,
                                                                 **FLANGE), "speed"),
    "simulate_nonlinear duration": (
        lambda: response.simulate_nonlinear("seed", 50.0, None, True, **FLANGE), "duration"),
    "simulate_nonlinear dt": (
        lambda: response.simulate_nonlinear("seed", 50.0, None, 0.1, dt=True, **FLANGE), "dt"),
    "simulate_nonlinear rtol": (
        lambda: response.simulate_nonlinear("seed", 50.0, None, 0.1, rtol=True, **FLANGE),
        "rtol"),
    "simulate_nonlinear initial_state": (
        lambda: response.simulate_nonlinear("seed", 50.0, None, 0.1, {"y_w1": True}, **FLANGE),
        "initial_state['y_w1']"),
    # stability
    "pole_locus speeds": (lambda: railss.pole_locus("seed", [True, 20.0]), "speeds"),
    "pole_locus tol": (lambda: railss.pole_locus("seed", [10.0, 20.0], tol=True), "tol"),
    "solve_parameter critical_speed": (lambda: railss.solve_parameter("seed", "gamma", True),
                                       "wanted critical speed"),
    "solve_parameter tol": (
        lambda: railss.solve_parameter("seed", "gamma", 50.0, (0.05, 0.3), tol=True), "tol"),
    "sensitivity rel_step": (lambda: railss.sensitivity("seed", rel_step=True), "rel_step"),
    "sensitivity tol": (lambda: railss.sensitivity("seed", tol=True), "tol"),
    # sobol
    "sobol_analysis conf_level": (
        lambda: railss.sobol_analysis(pd.DataFrame({"y": [1.0]}), ["x"], "y", conf_level=True),
        "conf_level"),
    "sobol_analysis num_resamples": (
        lambda: railss.sobol_analysis(pd.DataFrame({"y": [1.0]}), ["x"], "y",
                                      num_resamples=True), "num_resamples"),
    "sobol_indices conf_level": (
        lambda: railss.sobol_indices("seed", UNIFORM, 4, conf_level=True), "conf_level"),
    # contact
    **{f"contact_geometry {name}": (
        lambda name=name: railss.contact_geometry("S1002", "60E1", **{name: True}), name)
       for name in ("gauge", "inclination", "flange_back", "r0")},
    **{f"contact_parameters {name}": (
        lambda name=name: railss.contact_parameters("S1002", "60E1", Q=1e5, **{name: True}),
        label) for name, label in (("amplitude", "amplitude"), ("E", "Young's modulus E"),
                                   ("nu", "Poisson's ratio nu"))},
    "hertz_ellipse E": (lambda: railss.hertz_ellipse(1e5, 1.0, 2.0, E=True), "Young's modulus"),
    "kalker_coefficients nu": (lambda: railss.kalker_coefficients(1.0, nu=True), "Poisson"),
    "creep_coefficients nu": (lambda: railss.creep_coefficients(1e5, 1.0, 2.0, nu=True),
                              "Poisson"),
}


@pytest.mark.parametrize("case", sorted(BOOL_CALLS))
def test_a_bool_for_a_number_is_refused_naming_the_argument(case):
    call, argument = BOOL_CALLS[case]
    with pytest.raises(ValueError, match=re.escape(argument)) as error:
        call()
    assert "True" in str(error.value), str(error.value)


def _public_functions(module):
    return {name for name in module.__all__
            if inspect.isfunction(getattr(module, name)) or inspect.isclass(getattr(module, name))}


def test_every_public_function_of_these_modules_has_a_bool_case():
    """A new public function with numbers needs a case above; functions without a number
    argument are listed here."""
    without_numbers = {"read_profile", "track_psd", "psd_names", "RandomProfile", "TrackProfile",
                       "UnstableWarning", "linear_model", "body_model", "linear_wheel_rail",
                       "Bodies", "LinearWheelRail", "LinearModel", "DerailmentError",
                       "NonlinearModel", "CREEP_LAWS"}
    covered = {case.split()[0].split(".")[0] for case in BOOL_CALLS} | {"TrackProfile"}
    for module in (track, response, designs, railss.model):
        missing = _public_functions(module) - covered - without_numbers
        assert not missing, f"{module.__name__}: no bool case for {sorted(missing)}"
