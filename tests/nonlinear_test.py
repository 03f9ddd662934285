"""The nonlinear vehicle (docs/nonlinear.md): its forces against their formulas and against
physics that does not come from railss, its linearisation against the linear model, its
simulation against the linear one, and the ramp-down test."""

import math

import control
import numpy as np
import pandas as pd
import pytest
from scipy import interpolate

import railss
from railss.cli import main
from railss.model import nonlinear_model

SEED = railss.load_vehicle("seed")
FLANGE = dict(friction=0.3, flange_clearance=0.0091, flange_stiffness=1.46e7)
LAWS = ("linear", "johnson-vermeulen", "polach")
# the seed coach with yaw dampers in series with a stiffness, and with a gravitational stiffness
MAXWELL = SEED.replace(c_yd=2e5, d_yd=1.25, k_yd=8e6)
GRAVITY = SEED.replace(c_g=2.0e6, c_gpsi=-2.0e3)


def _relative(a, b):
    return np.abs(a - b).max() / max(np.abs(b).max(), 1e-300)


# --- the creep laws, from their formulas ---------------------------------------------------------

@pytest.mark.parametrize("u", [0.1, 1.0, 3.0, 10.0])
def test_the_creep_laws_are_their_formulas(u):
    jv = u - u ** 2 / 3 + u ** 3 / 27 if u < 3 else 1.0
    t = math.pi * u / 4
    polach = 2 / math.pi * (t / (1 + t * t) + math.atan(t))
    assert float(railss.creep_saturation(u, "johnson-vermeulen")) == pytest.approx(jv, rel=1e-14)
    assert float(railss.creep_saturation(u, "polach")) == pytest.approx(polach, rel=1e-14)
    assert float(railss.creep_saturation(u, "linear")) == u


@pytest.mark.parametrize("law", LAWS)
def test_every_creep_law_has_slope_one_at_zero(law):
    h = 1e-7
    assert float(railss.creep_saturation(h, law)) / h == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("law", ["johnson-vermeulen", "polach"])
def test_a_saturated_creep_force_never_exceeds_mu_q(law):
    u = np.concatenate([np.linspace(0.0, 50.0, 5001), [1e3, 1e9]])
    s = railss.creep_saturation(u, law)
    assert np.all(s <= 1.0 + 1e-15) and np.all(np.diff(s) >= -1e-15)
    # and the forces on a wheelset: with no gravitational stiffness and no flange in reach,
    # its lateral force is its two wheels' creep forces, each at most mu Q
    model = nonlinear_model(SEED, creep_law=law, friction=0.3, flange_clearance=math.inf,
                            flange_stiffness=0.0)
    rng = np.random.default_rng(1)
    y, psi, y_dot, psi_dot = rng.normal(scale=(0.02, 0.05, 2.0, 5.0), size=(1000, 4)).T
    f_y, _ = model.law.wheelset_forces(y, psi, y_dot, psi_dot, 30.0)
    assert np.abs(f_y).max() <= 2 * 0.3 * SEED.Q * (1 + 1e-12)
    assert np.abs(f_y).max() > 1.9 * 0.3 * SEED.Q  # and it gets there


# --- linearisation: the linear model is the nonlinear one's Jacobian at the centred run ----------

def _compare(system, linear, v):
    lin = control.linearize(system, 0, 0, params={"v": v})
    n = linear.noutputs
    assert list(lin.state_labels) == list(linear.state_labels)
    assert list(lin.input_labels) == list(linear.input_labels)
    assert list(lin.output_labels)[:n] == list(linear.output_labels)
    for a, b in ((lin.A, linear.A), (lin.B, linear.B), (lin.C[:n], linear.C), (lin.D[:n], linear.D)):
        assert _relative(a, b) < 1e-8


@pytest.mark.parametrize("vehicle, settings", [
    ("seed", dict(FLANGE, creep_law="johnson-vermeulen")),
    ("seed", dict(FLANGE, creep_law="polach", flange_clearance=0.004)),
    ("seed", dict(creep_law="linear", friction=None, flange_clearance=math.inf,
                  flange_stiffness=0.0)),
    ("manchester", None)])  # its contact table: PCHIP pieces and their linear continuation
def test_the_compiled_right_hand_side_is_the_numpy_force_law(vehicle, settings):
    """rhs (compiled) against output (the numpy law): velocities and accelerations, for many
    states at once with their own speeds and track, one state, and a track for all."""
    model = (nonlinear_model(vehicle, **settings) if settings is not None
             else railss.nonlinear_system(vehicle).model)  # the file's [wheel_rail]
    n, rng = model.n, np.random.default_rng(7)
    x = rng.normal(size=(len(model.states), 12)) * 4e-3
    x[model.lateral] *= 3.0  # many beyond the flange clearance, and beyond a table's tread
    eta = rng.normal(size=(len(model.inputs), 12)) * 1e-3
    v = rng.uniform(20.0, 90.0, 12)
    rates = model.rhs(x, eta, v)
    reference = model.output(x, eta, v)
    np.testing.assert_allclose(rates[:n], x[n:2 * n], rtol=0, atol=0)
    scale = np.abs(reference[len(model.states):len(model.states) + n]).max()
    np.testing.assert_allclose(rates[n:2 * n], reference[len(model.states):len(model.states) + n],
                               rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(model.rhs(x[:, 3], eta[:, 3], v[3]), rates[:, 3], rtol=1e-14,
                               atol=1e-14 * scale)
    np.testing.assert_array_equal(model.rhs(x, eta[:, 0], 50.0),
                                  model.rhs(x, np.repeat(eta[:, :1], 12, axis=1),
                                            np.full(12, 50.0)))



@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("vehicle", [SEED, MAXWELL, GRAVITY], ids=["seed", "maxwell", "c_g"])
def test_linearize_is_the_linear_model(vehicle, law):
    system = railss.nonlinear_system(vehicle, creep_law=law, **FLANGE)
    assert isinstance(system, control.NonlinearIOSystem)
    for v in (20.0, 50.0, 90.0):
        _compare(system, railss.state_space(vehicle, v), v)


def test_python_controls_own_finite_differences_agree_to_their_step():
    system = railss.nonlinear_system(SEED, **FLANGE)
    linear = railss.state_space(SEED, 50.0)
    numeric = system.linearize(np.zeros(system.nstates), 0, params={"v": 50.0}, eps=1e-6)
    # forward differences across the saturation's |R|: an O(eps) error, about 2e-4
    assert 1e-6 < _relative(numeric.A, linear.A) < 1e-3


def test_a_table_linearises_to_its_conicity_and_gravitational_stiffness():
    """docs/nonlinear.md's contract for a table: gamma = delta_r'(0)/2, k_gy = F_n'(0) - f23 (spin)'(0),
    c_g = k_gy / (1 - chi_s); the derivatives here from scipy's own PCHIP of the table."""
    vehicle = railss.load_vehicle("manchester")
    settings = railss.wheel_rail_settings(vehicle)
    table = settings.geometry
    tread = (np.abs(table.y) <= settings.flange_clearance) & (
        np.maximum(np.abs(table.angle_left), np.abs(table.angle_right)) <= math.radians(45))
    y = table.y[tread]

    def slope(values):
        return float(interpolate.PchipInterpolator(y, values[tread]).derivative()(0.0))

    gamma = slope(table.delta_r) / 2
    normal = slope(vehicle.Q * (np.tan(table.angle_left) - np.tan(table.angle_right)))
    # each wheel's own spin (PCHIP's slopes do not add: the two are interpolated apart)
    spin = (slope(np.sin(table.angle_left)) - slope(np.sin(table.angle_right))) / vehicle.r0
    k_gy = normal - vehicle.f23 * spin
    equivalent = vehicle.replace(gamma=gamma, c_g=k_gy / (1 - vehicle.chi_s))
    system = railss.nonlinear_system(vehicle)
    for v in (30.0, 60.0, 90.0):
        _compare(system, railss.state_space(equivalent, v), v)


def test_the_settings_come_from_the_file_and_keywords_win():
    system = railss.nonlinear_system("manchester", friction=0.2)
    assert system.model.law.friction == 0.2 and system.model.law.creep_law == "johnson-vermeulen"
    assert system.model.law.geometry.startswith("contact_geometry of S1002")
    with pytest.raises(ValueError, match=r"friction is needed: give friction= or friction in "
                                         r"the vehicle file's \[wheel_rail\] table"):
        railss.nonlinear_system("seed", flange_clearance=0.0091, flange_stiffness=1.46e7)


# --- invariance: the track moved sideways moves the whole vehicle with it ---------------------------

@pytest.mark.parametrize("law", LAWS)
def test_a_uniform_lateral_shift_of_the_track_moves_the_whole_vehicle(law):
    model = nonlinear_model(GRAVITY, creep_law=law, **FLANGE)
    shift = 0.004
    x = np.zeros(len(model.states))
    for i, name in enumerate(model.states):
        if name.startswith("y_") and not name.endswith("_dot"):
            x[i] = shift
    rates = model.rhs(x, np.full(len(model.inputs), shift), 40.0)
    assert np.abs(rates).max() < 1e-9  # at rest, shifted, as the centred vehicle on a centred track
    # and the vehicle centred on the shifted track is pushed towards it
    pushed = model.rhs(np.zeros_like(x), np.full(len(model.inputs), shift), 40.0)
    lateral = [model.states.index(f"y_w{i}_dot") for i in range(1, 5)]
    assert np.all(pushed[lateral] > 0)


# --- simulation ----------------------------------------------------------------------------------

def test_with_linear_creep_inside_the_flange_the_simulation_is_the_linear_one():
    profile = railss.periodic_profile(1e-3, 25.0)
    linear = railss.simulate(SEED, 50.0, profile, 1.5, dt=0.002)
    nonlinear = railss.simulate_nonlinear(SEED, 50.0, profile, 1.5, dt=0.002, creep_law="linear",
                                          flange_clearance=0.05, flange_stiffness=1.46e7,
                                          rtol=1e-9, atol=1e-12)
    for name in ("y_w1", "psi_w1", "y_c", "y_w4_ddot"):
        a = nonlinear.outputs[nonlinear.output_labels.index(name)]
        b = linear.outputs[linear.output_labels.index(name)]
        assert _relative(a, b) < 1e-6, name
    assert np.all(nonlinear.outputs[nonlinear.output_labels.index("v")] == 50.0)


def test_input_output_response_runs_the_system():
    system = railss.nonlinear_system(SEED, **FLANGE)
    t = np.linspace(0.0, 0.5, 51)
    x0 = np.zeros(system.nstates)
    x0[system.state_labels.index("y_w1")] = 0.002
    ours = railss.simulate_nonlinear(SEED, 50.0, None, 0.5, x0, dt=0.01, rtol=1e-9, atol=1e-12,
                                     **FLANGE)
    theirs = control.input_output_response(system, t, 0, x0, params={"v": 50.0},
                                           solve_ivp_kwargs=dict(rtol=1e-9, atol=1e-12))
    k = system.state_labels.index("y_w1")
    assert _relative(theirs.states[k], ours.states[k]) < 1e-5


def test_a_wheelset_above_its_critical_speed_hunts_against_its_flange():
    """A single wheelset on its primary springs: above its linear critical speed the centred
    run is unstable, and the flange bounds the motion near its clearance plus force over
    stiffness."""
    wheelset = SEED.replace(layout="wheelset")
    critical = railss.critical_speed(wheelset).speed
    y_f, k_f = 0.005, 1.46e7
    result = railss.simulate_nonlinear(wheelset, 1.3 * critical, None, 6.0, {"y_w1": 0.001},
                                       friction=0.3, flange_clearance=y_f, flange_stiffness=k_f)
    y = result.outputs[result.output_labels.index("y_w1")]
    late = np.abs(y[y.size // 2:]).max()
    assert late > y_f  # it reached the flange and stayed hunting
    # the largest lateral force the flange can meet: both wheels' creep saturated, the primary
    # springs stretched that far
    bound = (2 * 0.3 * SEED.Q + 2 * SEED.k_py * (y_f + 0.01)) / k_f
    assert late < y_f + bound
    assert np.isfinite(result.outputs).all()


def test_a_derailment_stops_the_run_and_says_when_and_where():
    with pytest.raises(railss.DerailmentError, match=r"wheelset \d is .* mm from the track "
                                                     r"centre line at t = .* s \(x = .* m, v ="):
        railss.simulate_nonlinear(SEED, 90.0, None, 3.0, {"y_w1": 0.009}, friction=0.3,
                                  flange_clearance=0.0091, flange_stiffness=1e5)


@pytest.mark.parametrize("changes, message", [
    ({"friction": 0.0}, "friction"), ({"friction": 1.5}, "friction"),
    ({"friction": math.nan}, "friction"), ({"flange_clearance": -0.001}, "flange_clearance"),
    ({"flange_stiffness": -1.0}, "flange_stiffness"), ({"creep_law": "polack"}, "polach"),
    ({"flange_clearance": 9.1}, "metres"),
])
def test_bad_settings_are_refused_naming_them(changes, message):
    with pytest.raises((ValueError, TypeError), match=message):
        railss.simulate_nonlinear(SEED, 50.0, None, 1.0, **{**FLANGE, **changes})


def test_a_bad_speed_function_is_refused_before_any_work():
    with pytest.raises(ValueError, match=r"v\(t\) must be a finite speed > 0"):
        railss.simulate_nonlinear(SEED, lambda t: 50.0 - 100.0 * t, None, 1.0, **FLANGE)


# --- the ramp-down test ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def ramp():
    return railss.ramp_down("seed", **FLANGE)


def test_the_seed_coach_stops_hunting_at_or_below_its_linear_critical_speed(ramp):
    assert ramp.status == "stopped"
    assert ramp.speed <= ramp.linear_speed
    assert ramp.speed > 0.5 * ramp.linear_speed  # and it hunted well below it (a subcritical Hopf)
    table = ramp.to_pandas()
    assert {"time", "speed", "amplitude_w1", "sum_Y_rms_w4"} <= set(table.columns)
    assert table["speed"].is_monotonic_decreasing
    # the large cycle at the start is on the flange
    assert table["amplitude_w1"].max() > FLANGE["flange_clearance"]


def test_the_ramp_down_command_writes_a_table_and_figure_that_reload(tmp_path, capsys):
    csv, png = tmp_path / "ramp.csv", tmp_path / "ramp.png"
    code = main(["ramp-down", "--friction", "0.3", "--flange-clearance", "0.0091",
                 "--flange-stiffness", "1.46e7", "--rate", "4", "--csv", str(csv),
                 "--plot", str(png), "--json"])
    assert code == 0
    import json
    data = json.loads(capsys.readouterr().out)
    assert data["status"] == "stopped" and data["speed"] <= data["linear_speed"]
    table = pd.read_csv(csv)
    assert table["stop_speed"].iloc[0] == pytest.approx(data["speed"])
    assert png.stat().st_size > 10_000
    assert railss.ramp_down_plot(table) is not None  # the CSV read back plots


@pytest.mark.parametrize("argv, message", [
    (["--rate", "0"], "rate"), (["--v-start", "50", "--v-end", "60"], "v_end"),
    (["--friction", "2"], "friction"), (["--rate", "1e-9"], "memory"),
])
def test_bad_ramps_are_one_line_and_write_nothing(tmp_path, capsys, argv, message):
    csv = tmp_path / "ramp.csv"
    # a repeated option: argparse keeps the last, so argv's --friction wins
    code = main(["ramp-down", "--friction", "0.3", "--flange-clearance", "0.0091",
                 "--flange-stiffness", "1.46e7", *argv, "--csv", str(csv)])
    err = capsys.readouterr().err
    assert code == 1 and message in err and len(err.strip().splitlines()) == 1, err
    assert not csv.exists()
