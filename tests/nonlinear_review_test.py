"""Review of issue 18 (the nonlinear vehicle): its forces against docs/nonlinear.md (docs/model.md "Nonlinear wheel-rail forces") worked by
hand and against physics that does not come from railss (Klingel's kinematic wavelength), a
table of uniform data against the uniform geometry, the exact Jacobian away from the centred
run, python-control's use of the system, the variable-speed simulation and the ramp-down's
status, windows, files and JSON."""

import json
import math
import re
import warnings

import control
import numpy as np
import pandas as pd
import pytest
from scipy.integrate import cumulative_trapezoid

import railss
from railss.cli import main
from railss.model import nonlinear_model

SEED = railss.load_vehicle("seed")
WHEELSET = SEED.replace(layout="wheelset")
FLANGE = dict(friction=0.3, flange_clearance=0.0091, flange_stiffness=1.46e7)
LAWS = ("linear", "johnson-vermeulen", "polach")
# a gravitational stiffness, a yaw stiffness and a spin coefficient: every term of section 9 on
GRAVITY = SEED.replace(c_g=2.0e6, c_gpsi=-2.0e3)


def _forces(model, y=0.0, psi=0.0, y_dot=0.0, psi_dot=0.0, v=40.0):
    f_y, m_z = model.law.wheelset_forces(*(np.array([x]) for x in (y, psi, y_dot, psi_dot)), v)
    return float(f_y[0]), float(m_z[0])


def _saturation(u, law):
    """S(u) of docs/nonlinear.md (docs/model.md "Nonlinear wheel-rail forces"), written out again."""
    if law == "linear":
        return u
    if law == "johnson-vermeulen":
        return u - u ** 2 / 3 + u ** 3 / 27 if u < 3 else 1.0
    t = math.pi * u / 4
    return 2 / math.pi * (t / (1 + t * t) + math.atan(t))


def _reference(vehicle, law, mu, y_f, k_f, geometry, y, psi, y_dot, psi_dot, v):
    """docs/nonlinear.md (docs/model.md "Nonlinear wheel-rail forces") for one wheelset, wheel by wheel, as written there. ``geometry(y)``
    gives ``(delta_r, F_n, s_L sigma_L, s_R sigma_R)``, each less its centred value."""
    delta_r, f_n, spin_l, spin_r = geometry(y)
    f11, f22, f23, f33, e, r0, q = (vehicle.f11, vehicle.f22, vehicle.f23, vehicle.f33,
                                    vehicle.e, vehicle.r0, vehicle.Q)
    kappa = delta_r / (2 * r0) + e * psi_dot / v
    xi = y_dot / v - psi
    f_y, m_z = 0.0, -vehicle.c_gpsi * psi
    for s, spin in ((1, spin_l), (-1, spin_r)):
        phi = psi_dot / v - spin  # spin = s_w sigma_w
        x_w, y_w, n_w = s * f11 * kappa, -f22 * xi - f23 * phi, f23 * xi - f33 * psi_dot / v
        u = math.hypot(x_w, y_w) / (mu * q)
        eps = 1.0 if u == 0 else _saturation(u, law) / u
        f_y += eps * y_w
        m_z += -e * s * eps * x_w + n_w
    flange = k_f * (y - y_f) if y > y_f else k_f * (y + y_f) if y < -y_f else 0.0
    return f_y - f_n - flange, m_z


def _uniform(vehicle):
    spin = vehicle.c_g / (2 * vehicle.Q * vehicle.r0)
    return lambda y: (2 * vehicle.gamma * y, vehicle.c_g * y, spin * y, spin * y)


# --- 1. signs and scale, by hand ------------------------------------------------------------------

def test_simple_states_give_the_forces_worked_by_hand():
    """Section 4's forces from section 9 with the linear law, one motion at a time, and their
    physical direction: a wheelset displaced left (y > 0) rolls on a larger left radius, the
    left wheel is pushed forward and it steers back (M_z < 0); yawed left (psi > 0) it is
    pushed left by the lateral creep; moving sideways it is damped."""
    v, q, r0 = 40.0, GRAVITY.Q, GRAVITY.r0
    model = nonlinear_model(GRAVITY, creep_law="linear", friction=None, flange_clearance=0.0091,
                            flange_stiffness=1.46e7)
    f11, f22, f23, f33, e = GRAVITY.f11, GRAVITY.f22, GRAVITY.f23, GRAVITY.f33, GRAVITY.e
    k_gy = GRAVITY.c_g * (1 - GRAVITY.chi_s)
    assert f23 == pytest.approx(GRAVITY.chi_s * q * r0)
    y = 0.003
    assert _forces(model, y=y, v=v) == pytest.approx((-k_gy * y, -2 * f11 * e * GRAVITY.gamma
                                                      * y / r0), rel=1e-12)
    psi = 0.002
    assert _forces(model, psi=psi, v=v) == pytest.approx(
        (2 * f22 * psi, -2 * f23 * psi - GRAVITY.c_gpsi * psi), rel=1e-12)
    assert _forces(model, psi=psi)[0] > 0
    y_dot = 0.1
    assert _forces(model, y_dot=y_dot, v=v) == pytest.approx((-2 * f22 * y_dot / v,
                                                              2 * f23 * y_dot / v), rel=1e-12)
    psi_dot = 0.1
    assert _forces(model, psi_dot=psi_dot, v=v) == pytest.approx(
        (-2 * f23 * psi_dot / v, -2 * f11 * e * e * psi_dot / v - 2 * f33 * psi_dot / v),
        rel=1e-12)
    # on the flange: the dead-band spring adds k_f (y - y_f), restoring on either side
    for y in (0.0101, -0.0101):
        f_y, _ = _forces(model, y=y)
        assert f_y == pytest.approx(-k_gy * y - 1.46e7 * math.copysign(0.001, y), rel=1e-9)


@pytest.mark.parametrize("law", ["johnson-vermeulen", "polach"])
def test_a_saturated_sideways_slide_is_two_wheels_at_s_of_u_times_mu_q(law):
    model = nonlinear_model(SEED, creep_law=law, friction=0.3, flange_clearance=0.0091,
                            flange_stiffness=1.46e7)
    v, y_dot = 30.0, 0.05
    u = SEED.f22 * y_dot / v / (0.3 * SEED.Q)
    f_y, m_z = _forces(model, y_dot=y_dot, v=v)
    assert f_y == pytest.approx(-2 * 0.3 * SEED.Q * _saturation(u, law), rel=1e-12)
    assert m_z == pytest.approx(2 * SEED.f23 * y_dot / v, rel=1e-12)  # the spin moment: linear


@pytest.mark.parametrize("law", LAWS)
def test_the_forces_are_model_md_section_9_wheel_by_wheel(law):
    """Random states, on and off the flange, saturated or not, against the formulas above."""
    model = nonlinear_model(GRAVITY, creep_law=law, friction=0.3, flange_clearance=0.0091,
                            flange_stiffness=1.46e7)
    rng = np.random.default_rng(7)
    states = rng.normal(scale=(0.008, 0.004, 0.1, 0.3), size=(200, 4))
    v = 45.0
    ours = np.array(model.law.wheelset_forces(*states.T, v)).T
    ref = np.array([_reference(GRAVITY, law, 0.3, 0.0091, 1.46e7, _uniform(GRAVITY), *s, v)
                    for s in states])
    assert np.abs(ours - ref).max() <= 1e-9 * np.abs(ref).max()


def _period(t, y):
    """The mean period of ``y(t)`` from its rising zero crossings (interpolated)."""
    k = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    crossings = t[k] - y[k] * (t[k + 1] - t[k]) / (y[k + 1] - y[k])
    assert crossings.size >= 4
    return float(np.diff(crossings).mean())


@pytest.mark.parametrize("law", ["linear", "johnson-vermeulen"])
def test_a_free_wheelset_runs_at_klingels_wavelength(law):
    """No primary suspension, no gravitational stiffness: at low speed the wheelset's sway is
    Klingel's kinematic oscillation, wavelength 2 pi sqrt(r0 e / gamma) (18.05 m for the seed's
    wheels). A wrong sign of the creep/conicity coupling would grow or die without swaying."""
    free = WHEELSET.replace(k_px=0.0, k_py=0.0, c_px=0.0, c_py=0.0)
    v = 5.0
    klingel = 2 * math.pi * math.sqrt(free.r0 * free.e / free.gamma)
    result = railss.simulate_nonlinear(free, v, None, 4.5 * klingel / v, {"y_w1": 0.001},
                                       creep_law=law, friction=0.3, flange_clearance=0.0091,
                                       flange_stiffness=1.46e7, rtol=1e-9, atol=1e-12)
    y = result.outputs[result.output_labels.index("y_w1")]
    assert v * _period(result.time, y) == pytest.approx(klingel, rel=1e-4)
    assert 0.0009 < np.abs(y).max() < 0.0011  # kinematic: neither growing nor dying (much)


def test_a_pair_table_has_the_physical_signs():
    """manchester's S1002 on 60E1 (angles positive towards the track centre): displaced left,
    the left contact angle and the left rolling radius grow, and the wheelset is pushed and
    steered back; and to the right the mirror image."""
    model = nonlinear_model("manchester", creep_law="linear", friction=None,
                            flange_clearance=0.0062, flange_stiffness=1.46e7,
                            table=railss.wheel_rail_settings("manchester").geometry)
    table = railss.wheel_rail_settings("manchester").geometry
    tread = np.abs(table.y) <= 0.005
    assert np.all(np.diff(table.angle_left[tread]) >= 0)
    assert np.all(np.diff(table.angle_right[tread]) <= 0)
    assert np.all(np.diff(table.delta_r[tread]) >= 0)
    left, right = _forces(model, y=0.004), _forces(model, y=-0.004)
    assert left[0] < 0 and left[1] < 0 and right[0] > 0 and right[1] > 0


# --- 2. a table of uniform data is the uniform geometry -------------------------------------------

def _uniform_table(vehicle, tmp_path=None):
    """``delta_r = 2 gamma y`` and angles with ``Q (tan d_L - tan d_R) = c_g y`` (centred 0),
    every 0.1 mm to 12 mm; as a ContactTable, or as a file when ``tmp_path`` is given."""
    y = np.round(np.linspace(-0.012, 0.012, 241), 12)
    angle = np.arctan(vehicle.c_g * y / (2 * vehicle.Q))
    table = railss.ContactTable(y, 2 * vehicle.gamma * y, angle, -angle, source="uniform data")
    if tmp_path is None:
        return table
    path = tmp_path / "uniform.csv"
    rows = ["y [mm],delta_r [mm],angle_left [rad],angle_right [rad]"] + [
        ",".join(repr(float(x)) for x in row) for row in zip(
            1e3 * table.y, 1e3 * table.delta_r, table.angle_left, table.angle_right)]
    path.write_text("\n".join(rows) + "\n")
    return path


def _states(n=300, seed=11):
    return np.random.default_rng(seed).normal(scale=(0.006, 0.004, 0.1, 0.3), size=(n, 4)).T


@pytest.mark.parametrize("source", ["object", "file"])
@pytest.mark.parametrize("law", ["linear", "johnson-vermeulen"])
def test_a_table_of_uniform_data_gives_the_uniform_forces(tmp_path, source, law):
    """With no spin coefficient the table's F_n and delta_r are those of the uniform geometry
    exactly (PCHIP is exact on straight lines), inside and beyond the tread and on the flange."""
    vehicle = GRAVITY.replace(chi_s=0.0)
    table = _uniform_table(vehicle, tmp_path if source == "file" else None)
    settings = dict(creep_law=law, friction=0.3, flange_clearance=0.0091,
                    flange_stiffness=1.46e7)
    uniform = railss.nonlinear_system(vehicle, **settings).model
    tabled = railss.nonlinear_system(vehicle, geometry=table, **settings).model
    assert tabled.law.geometry != "uniform"
    states = _states()
    a = np.array(uniform.law.wheelset_forces(*states, 40.0))
    b = np.array(tabled.law.wheelset_forces(*states, 40.0))
    assert np.abs(a - b).max() <= 1e-9 * np.abs(a).max()


def test_a_table_of_uniform_data_gives_the_uniform_spin_to_second_order():
    """With the spin coefficient: the table's spin goes through sin(delta), the uniform one is
    c_g y / (2 Q r0) = tan(delta) / r0 here, so they differ by delta^2 / 2 relative (1e-3 at
    the table's 0.05 rad); both against section 9 as written, the table to PCHIP's accuracy."""
    vehicle = GRAVITY.replace(c_g=5e5)
    table = _uniform_table(vehicle)
    settings = dict(creep_law="johnson-vermeulen", friction=0.3, flange_clearance=0.0091,
                    flange_stiffness=1.46e7)
    uniform = railss.nonlinear_system(vehicle, **settings).model
    tabled = railss.nonlinear_system(vehicle, geometry=table, **settings).model
    states = _states()
    a = np.array(uniform.law.wheelset_forces(*states, 40.0))
    b = np.array(tabled.law.wheelset_forces(*states, 40.0))
    assert np.abs(a - b).max() <= 2e-3 * np.abs(a).max()

    def exact(y):  # section 9's table formulas on the exact angles (the tread ends at 9.1 mm)
        inner = min(max(y, -0.0091), 0.0091)
        delta = math.atan(vehicle.c_g * inner / (2 * vehicle.Q))
        slope = vehicle.c_g / (2 * vehicle.Q) / (1 + math.tan(delta) ** 2) ** 1.5  # d sin/dy
        spin = (math.sin(delta) + slope * (y - inner)) / vehicle.r0
        return 2 * vehicle.gamma * y, vehicle.c_g * y, spin, spin

    ref = np.array([_reference(vehicle, "johnson-vermeulen", 0.3, 0.0091, 1.46e7, exact, *s,
                               40.0) for s in states.T]).T
    assert np.abs(b - ref).max() <= 1e-6 * np.abs(ref).max()


# --- 5. the system in python-control; the Jacobian away from the centred run ---------------------

@pytest.mark.parametrize("law", LAWS)
@pytest.mark.parametrize("geometry", ["uniform", "maxwell", "pair"])
def test_linearize_away_from_the_centre_is_a_central_difference(law, geometry):
    """At a state off the centre (wheelset 1 on its flange, the others off the centre, rates,
    a track input): the exact linearisation is the model's central difference."""
    vehicle = {"uniform": GRAVITY, "maxwell": GRAVITY.replace(c_yd=2e5, d_yd=1.25, k_yd=8e6),
               "pair": railss.load_vehicle("manchester")}[geometry]
    geometry = "pair" if geometry == "pair" else "uniform"
    system = railss.nonlinear_system(vehicle, creep_law=law, geometry=geometry, **FLANGE)
    rng = np.random.default_rng(5)
    x0 = rng.normal(size=system.nstates) * 0.002
    x0[system.state_labels.index("y_w1")] = 0.0105  # on the flange
    x0[system.state_labels.index("y_w2")] = -0.004
    u0 = rng.normal(size=system.ninputs) * 0.001
    v, h = 37.0, 1e-7
    lin = control.linearize(system, x0, u0, params={"v": v})
    assert lin.state_labels == system.state_labels and lin.output_labels == system.output_labels

    def central(function, point, k):
        step = np.zeros(point.size)
        step[k] = h
        return (function(point + step) - function(point - step)) / (2 * h)

    for matrix, function, point in (
            (np.hstack([lin.A, lin.B]), system.updfcn, None),
            (np.hstack([lin.C, lin.D]), system.outfcn, None)):
        z0 = np.concatenate([x0, u0])
        n = system.nstates

        def f(z, function=function):
            return function(0.0, z[:n], z[n:], {"v": v})

        numeric = np.column_stack([central(f, z0, k) for k in range(z0.size)])
        assert np.abs(matrix - numeric).max() <= 1e-6 * np.abs(numeric).max()


def test_input_output_response_takes_the_speed_as_a_parameter_and_names_the_signals():
    system = railss.nonlinear_system(WHEELSET, **FLANGE)
    with_default = railss.nonlinear_system(WHEELSET, v=80.0, **FLANGE)
    t = np.linspace(0.0, 1.0, 101)
    x0 = {"y_w1": 0.002}
    x0 = [x0.get(name, 0.0) for name in system.state_labels]
    given = control.input_output_response(system, t, 0.0, x0, params={"v": 80.0})
    default = control.input_output_response(with_default, t, 0.0, x0)
    assert np.array_equal(given.outputs, default.outputs)
    table = given.to_pandas()
    assert {"time", "eta1", "y_w1", "psi_w1_ddot", "Y_1", "Y_sum"} <= set(table.columns)
    assert np.allclose(table["Y_sum"], table["Y_1"])  # one wheelset
    other = control.input_output_response(system, t, 0.0, x0, params={"v": 40.0})
    assert not np.allclose(other.outputs, given.outputs)  # the parameter is used
    with pytest.raises(ValueError, match=r"needs the speed: give params=\{'v': \.\.\.\}"):
        control.input_output_response(system, t, 0.0, x0)
    # and inside an interconnection, the parameter reaches it
    with warnings.catch_warnings():  # the outputs left out of the interconnection
        warnings.simplefilter("ignore", UserWarning)
        closed = control.interconnect([system], inputs=["eta1"], outputs=["Y_sum", "y_w1"])
    inside = control.input_output_response(closed, t, 0.0, x0, params={"v": 80.0})
    assert np.allclose(inside.outputs[1], table["y_w1"], rtol=1e-5, atol=1e-9)


# --- 4. simulation at a variable speed -----------------------------------------------------------

def test_a_ramp_of_speed_is_recorded_and_moves_the_track_by_its_integral():
    profile = railss.periodic_profile(1e-3, 25.0)
    v0, a, x_start = 50.0, 2.0, 30.0
    result = railss.simulate_nonlinear(SEED, lambda t: v0 - a * t, profile, 3.0, dt=0.01,
                                       x_start=x_start, **FLANGE)
    t = result.time
    assert np.allclose(result.outputs[result.output_labels.index("v")], v0 - a * t, rtol=1e-14)
    b = railss.linear_model(SEED).positions
    for i in range(4):  # the distance travelled, exact for a linear ramp
        expected = profile(x_start + b[i] + v0 * t - a * t * t / 2)
        assert np.abs(result.inputs[i] - expected).max() < 1e-12
    assert "from 50 to 44" in result.title


def test_outputs_are_chosen_by_name_and_an_unknown_one_is_refused_with_a_suggestion():
    result = railss.simulate_nonlinear(WHEELSET, 50.0, None, 0.5, {"y_w1": 0.002},
                                       outputs=["Y_sum", "v", "y_w1"], **FLANGE)
    assert result.output_labels == ["Y_sum", "v", "y_w1"] and result.outputs.shape[0] == 3
    assert np.allclose(result.outputs[0], result.outputs[0])
    with pytest.raises(ValueError, match=r"unknown output 'Y_summ'.*'Y_sum'"):
        railss.simulate_nonlinear(WHEELSET, 50.0, None, 0.5, outputs=["Y_summ"], **FLANGE)


def test_stop_ends_the_run_early_and_sees_the_states_so_far():
    seen = []

    def stop(times, states):
        seen.append((times.size, states.shape))
        return times[-1] >= 2.0 - 1e-9

    result = railss.simulate_nonlinear(WHEELSET, 50.0, None, 6.0, {"y_w1": 0.002}, dt=0.01,
                                       stop=stop, **FLANGE)
    assert result.time[-1] == pytest.approx(2.0)
    assert all(shape == (4, size) for size, shape in seen) and len(seen) == 2
    with pytest.raises(ValueError, match="stop must be a function"):
        railss.simulate_nonlinear(WHEELSET, 50.0, None, 1.0, stop=True, **FLANGE)


def test_progress_goes_to_stderr_and_nothing_to_stdout(capfd):
    railss.simulate_nonlinear(WHEELSET, 50.0, None, 2.0, {"y_w1": 0.002}, progress=True,
                              **FLANGE)
    out, err = capfd.readouterr()
    assert out == "" and "simulating" in err and "100%" in err


def test_a_derailment_on_a_ramp_says_when_where_and_how_far():
    with pytest.raises(railss.DerailmentError) as error:
        railss.simulate_nonlinear(SEED, lambda t: 90.0 - 2.0 * t, None, 3.0, {"y_w1": 0.009},
                                  x_start=100.0, friction=0.3, flange_clearance=0.0091,
                                  flange_stiffness=1e5)
    found = re.search(r"wheelset (\d) is ([\d.]+) mm from the track centre line at t = "
                      r"([\d.]+) s \(x = ([\d.]+) m, v = ([\d.]+) m/s\), beyond its flange "
                      r"clearance 9.1 mm by more than 20 mm", str(error.value))
    assert found, str(error.value)
    wheelset, offset, t, x, v = found.groups()
    t = float(t)
    assert float(offset) >= 29.1 and 1 <= int(wheelset) <= 4
    assert float(x) == pytest.approx(100.0 + 90.0 * t - t * t, abs=0.1)
    assert float(v) == pytest.approx(90.0 - 2.0 * t, abs=2e-3)


def test_a_derailment_stops_the_integration_there():
    seen = []

    def stop(times, states):
        seen.append(times[-1])
        return False

    with pytest.raises(railss.DerailmentError, match=r"at t = 0\.4"):
        railss.simulate_nonlinear(WHEELSET, 200.0, None, 10.0, {"y_w1": 0.001}, stop=stop,
                                  friction=0.3, flange_clearance=0.0091, flange_stiffness=0.0)
    assert max(seen, default=0.0) <= 2.0  # integrated no further than a second past it


@pytest.mark.slow
def test_a_derailment_that_overflows_later_is_still_a_derailment():
    with pytest.raises(railss.DerailmentError, match="derailment: wheelset 1"):
        railss.simulate_nonlinear(WHEELSET, 500.0, None, 40.0, {"y_w1": 0.001},
                                  creep_law="linear", flange_clearance=0.0091,
                                  flange_stiffness=0.0)


# --- 3. the ramp-down ------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def stopped():
    """The wheelset on its primary springs, fast: hunts on its flange, stops below its linear
    critical speed."""
    return railss.ramp_down(WHEELSET, rate=8.0, **FLANGE)


def test_the_windows_are_the_brute_force_ones(stopped):
    response, table = stopped.response, stopped.to_pandas()
    assert stopped.status == "stopped"
    t = response.time
    y = np.abs(response.outputs[response.output_labels.index("y_w1")])
    guiding = response.outputs[response.output_labels.index("Y_1")]
    v = response.outputs[response.output_labels.index("v")]
    size = int(round(stopped.window / (t[1] - t[0])))
    distance = cumulative_trapezoid(v, t, initial=0.0)
    amplitude = [y[max(0, k - size + 1):k + 1].max() for k in range(t.size)]
    rms = [math.sqrt(np.mean(guiding[(distance >= distance[k] - 100.0) & (
        np.arange(t.size) <= k)] ** 2)) for k in range(t.size)]
    assert np.array_equal(table["amplitude_w1"], amplitude)
    assert np.allclose(table["sum_Y_rms_w1"], rms, rtol=1e-9, atol=1e-6)
    assert table["speed"].is_monotonic_decreasing and np.array_equal(table["speed"], v)
    assert table["time"].iloc[-1] < stopped.settle + (stopped.v_start - stopped.v_end) / 8.0
    # the stop speed: the speed at the last sample at or above the threshold
    last = np.flatnonzero(y >= stopped.threshold)[-1]
    assert stopped.speed == v[last] < stopped.linear_speed


@pytest.fixture(scope="module")
def still_hunting():
    return railss.ramp_down("seed", v_start=67.0, v_end=60.0, rate=4.0, **FLANGE)


def test_a_ramp_that_ends_above_the_stop_speed_is_still_hunting(still_hunting):
    assert still_hunting.status == "still hunting" and math.isnan(still_hunting.speed)
    table = still_hunting.to_pandas()
    assert table["speed"].iloc[-1] == pytest.approx(60.0)
    assert table["amplitude_w1"].iloc[-1] > FLANGE["flange_clearance"]
    assert still_hunting.to_dict()["speed"] is None


def test_a_ramp_in_a_stable_range_finds_no_hunting():
    ramp = railss.ramp_down("seed", v_start=40.0, v_end=30.0, rate=4.0, disturbance=0.002,
                            **FLANGE)
    assert ramp.status == "no hunting" and math.isnan(ramp.speed)
    assert ramp.to_pandas()["amplitude_w1"].iloc[-1] < ramp.threshold


def test_the_command_prints_strict_json_and_its_csv_is_the_table(tmp_path, capsys, still_hunting):
    csv, png = tmp_path / "ramp.csv", tmp_path / "again.png"
    code = main(["ramp-down", "--v-start", "67", "--v-end", "60", "--rate", "4", "--friction",
                 "0.3", "--flange-clearance", "0.0091", "--flange-stiffness", "1.46e7",
                 "--json", "--csv", str(csv), "-q"])
    out = capsys.readouterr().out
    assert code == 0 and "NaN" not in out
    data = json.loads(out)  # strict: json.loads accepts NaN, so the line above matters
    assert data["status"] == "still hunting" and data["speed"] is None
    assert data["stop_speed"] is None
    back = pd.read_csv(csv)
    expected = still_hunting.to_pandas()
    assert list(back.columns) == list(expected.columns)
    for column in ("time", "speed", "amplitude_w1", "sum_Y_rms_w4"):
        assert np.allclose(back[column], expected[column], rtol=1e-12, atol=0)
    assert back["stop_speed"].isna().all() and (back["status"] == "still hunting").all()
    figure = railss.ramp_down_plot(back)
    figure.savefig(png)
    labels = [text.get_text() for text in figure.axes[0].get_legend().get_texts()]
    assert any("linear critical speed" in label for label in labels)
    assert not any("hunting stops" in label for label in labels)  # there is no stop speed


def _fake_simulation(y_of_index, window):
    """A stand-in for simulate_nonlinear in railss.hunting.ramp: the wheelset's y given per
    sample, the stop callback called after every second as simulate_nonlinear does."""

    def simulate(vehicle, speed, profile, duration, initial_state, *, dt, outputs, progress,
                 stop, **wheel_rail):
        t = np.arange(math.floor(duration / dt * (1 + 1e-12)) + 1) * dt
        y = np.array([y_of_index(k, dt) for k in range(t.size)])
        states = np.zeros((4, t.size))
        states[0] = y
        per = max(1, int(round(1.0 / dt)))
        end = t.size - 1
        for k in range(per, t.size, per):
            if stop(t[:k + 1], states[:, :k + 1]):
                end = k
                break
        t, y = t[:end + 1], y[:end + 1]

        class Response:
            time = t
            outputs = np.vstack([y, np.zeros_like(y), speed(t)])
        return Response()

    return simulate


def test_a_ramp_the_hunting_criterion_ended_is_stopped(monkeypatch):
    """The run's stop criterion (the last window of samples below the threshold) and the
    status must agree: a ramp that ended early because the hunting stopped is 'stopped'. The
    last sample above the threshold exactly one window before the end used to read as
    'still hunting' (a window of ``size`` samples against a test of ``size + 1``)."""
    import railss.hunting.ramp as ramp_module

    window, settle = 0.5, 2.0
    state = {}

    def y_of_index(k, dt):
        size = int(round(window / dt))
        per = int(round(1.0 / dt))
        check = per * int(math.ceil((settle + 3.0) / (per * dt)))  # a stop check after 5 s
        state["last"] = check - size  # exactly one window before the check
        return 0.005 if k <= state["last"] else 0.0

    monkeypatch.setattr(ramp_module, "simulate_nonlinear", _fake_simulation(y_of_index, window))
    ramp = railss.ramp_down(WHEELSET, v_start=140.0, v_end=40.0, rate=10.0, settle=settle,
                            window=window, **FLANGE)
    t = ramp.to_pandas()["time"].to_numpy()
    assert t[-1] < settle + 10.0 - 1.0  # ended early: the hunting criterion stopped it
    assert ramp.status == "stopped"
    assert ramp.speed == pytest.approx(140.0 - 10.0 * (t[state["last"]] - settle))


def test_the_plot_names_every_wheelset_of_a_table_with_many():
    speed = np.linspace(60.0, 40.0, 50)
    table = pd.DataFrame({"time": np.arange(50.0), "speed": speed})
    for i in range(1, 11):
        table[f"amplitude_w{i}"] = 0.001 * i
        table[f"sum_Y_rms_w{i}"] = 100.0 * i
    figure = railss.ramp_down_plot(table)
    labels = [text.get_text() for text in figure.axes[0].get_legend().get_texts()]
    assert "wheelset 10: amplitude" in labels
    assert "wheelset 10: rms of ΣY over 100 m" in labels
    assert len(figure.axes[1].get_lines()) == 10


def test_the_documented_clearance_beyond_reach_is_accepted():
    system = railss.nonlinear_system(SEED, friction=0.3, flange_clearance=math.inf,
                                     flange_stiffness=1.46e7)
    assert system.model.law.flange_clearance == math.inf


def test_the_frequency_response_still_works_beside_the_nonlinear_simulation():
    response = railss.frequency_response("seed", 50.0, np.logspace(-1.0, 2.0, 20))
    assert np.all(np.isfinite(response.magnitude))
