"""The model against physics that does not come from railss: closed forms, invariances, structure.

Expected values and their origin:
- Klingel wavelength of a free wheelset and of a rigid bogie: docs/model.md "Checks".
- Wheelset on springs: the closed-form critical speed of docs/model.md "Checks", re-derived
  here from its characteristic equation (not from railss); its worked example gives
  66.552 m/s at 4.025 Hz.
"""

import math

import control
import numpy as np
import pytest

import railss
from railss.model import COORDINATES

SUSPENSION = ("k_px", "k_py", "k_pz", "c_px", "c_py", "c_pz",
              "k_sx", "k_sy", "k_sz", "c_sx", "c_sy", "c_sz")


@pytest.fixture(scope="module")
def seed():
    return railss.load_vehicle("seed")


def free(vehicle, layout, **changes):
    """The vehicle's layout with no suspension at all, then the given changes."""
    return vehicle.replace(layout=layout, **{**dict.fromkeys(SUSPENSION, 0.0), **changes})


def slowest_oscillation(vehicle, v):
    poles = railss.poles(vehicle, [v])[0]
    # Rigid-body poles of an unrestrained body sit at the origin: not an oscillation.
    osc = poles[(poles.imag > 0) & (np.abs(poles) > 1e-6)]
    return osc[np.argmin(np.abs(osc))]


def test_free_wheelset_has_the_klingel_wavelength(seed):
    wheelset = free(seed, "wheelset")
    expected = 2 * math.pi * math.sqrt(seed.r0 * seed.e / seed.gamma)
    assert expected == pytest.approx(18.048, abs=1e-3)  # docs/model.md "Checks"
    v = 1.0
    s = slowest_oscillation(wheelset, v)
    wavelength = 2 * math.pi * v / s.imag
    assert wavelength == pytest.approx(expected, rel=1e-4)


@pytest.mark.parametrize("gamma", [0.02, 0.15, 0.4])
def test_free_wheelset_wavelength_follows_conicity(seed, gamma):
    wheelset = free(seed, "wheelset", gamma=gamma)
    s = slowest_oscillation(wheelset, 0.5)
    expected = 2 * math.pi * math.sqrt(seed.r0 * seed.e / gamma)
    assert 2 * math.pi * 0.5 / s.imag == pytest.approx(expected, rel=1e-4)


def test_stiff_bogie_approaches_the_rigid_bogie_wavelength(seed):
    r0e_gamma = seed.r0 * seed.e / seed.gamma
    rigid = 2 * math.pi * math.sqrt(r0e_gamma * (1 + (seed.f22 / seed.f11) * seed.a ** 2
                                                 / seed.e ** 2))
    assert rigid == pytest.approx(36.91, abs=0.01)  # docs/model.md "Checks"
    v = 5.0
    errors = []
    for k in (1e7, 1e8, 1e10):
        bogie = free(seed, "bogie", k_px=k, k_py=k)
        s = slowest_oscillation(bogie, v)
        errors.append(abs(2 * math.pi * v / s.imag / rigid - 1))
    assert errors[-1] < 1e-4
    assert errors[0] > errors[1] > errors[2]  # stiffer primary, closer to rigid


def closed_form_critical_speed(m, I, k_y, k_psi, f11, f22, e, r0, gamma):
    """docs/model.md "Checks": wheelset on springs; None when stable at every speed."""
    alpha, beta, g = 2 * f22, 2 * f11 * e ** 2, 4 * f11 * f22 * e * gamma / r0
    denominator = g * (I * alpha + m * beta) ** 2 - alpha * beta * (I * k_y - m * k_psi) ** 2
    if denominator <= 0:
        return None, None
    v2 = alpha * beta * (I * alpha + m * beta) * (alpha * k_psi + beta * k_y) / denominator
    w2 = (alpha * k_psi + beta * k_y) / (I * alpha + m * beta)
    return math.sqrt(v2), math.sqrt(w2) / (2 * math.pi)


WHEELSETS = [  # m, I, k_y, k_psi, f11, f22, e, r0, gamma
    (1500, 700, 1e5, 1e6, 8e6, 7e6, 0.75, 0.45, 0.05),  # the worked example of docs/model.md "Checks"
    (1410, 980, 2.4e6, 2.4e6, 9.7e6, 9.7e6, 0.7175, 0.46, 0.04),
    (1813, 1120, 5e5, 8e6, 1e7, 8.5e6, 0.75, 0.46, 0.15),
    (1500, 700, 3e6, 1e5, 8e6, 7e6, 0.75, 0.45, 0.3),
]


def spring_wheelset(seed, m, I, k_y, k_psi, f11, f22, e, r0, gamma):
    load = 5e4
    return free(seed, "wheelset", m_w=m, I_wz=I, k_py=k_y / 2, k_px=k_psi / 2, d_p=1.0,
                Q=load, chi_x=f11 / load, chi_y=f22 / load, chi_s=0.0, e=e, r0=r0,
                gamma=gamma)


@pytest.mark.parametrize("params", WHEELSETS)
def test_wheelset_on_springs_matches_the_closed_form(seed, params):
    expected_speed, expected_frequency = closed_form_critical_speed(*params)
    assert expected_speed is not None
    result = railss.critical_speed(spring_wheelset(seed, *params), v_max=4 * expected_speed,
                                   tol=1e-6)
    assert result.status == "critical"
    assert result.speed == pytest.approx(expected_speed, rel=1e-5)
    assert result.frequency == pytest.approx(expected_frequency, rel=1e-5)


def test_closed_form_worked_example():
    speed, frequency = closed_form_critical_speed(*WHEELSETS[0])
    assert speed == pytest.approx(66.552, abs=1e-3)
    assert frequency == pytest.approx(4.025, abs=1e-3)


def test_wheelset_stable_at_every_speed(seed):
    params = (1500, 700, 2e7, 1e5, 8e6, 7e6, 0.75, 0.45, 0.05)
    assert closed_form_critical_speed(*params) == (None, None)
    result = railss.critical_speed(spring_wheelset(seed, *params), v_max=1000.0)
    assert result.status == "stable"
    assert result.speed is None and result.intervals == ()


def test_mass_matrix_is_diagonal_and_positive_definite(seed):
    m = railss.linear_model(seed).M
    assert np.array_equal(m, np.diag(np.diag(m)))
    assert np.all(np.diag(m) > 0)
    assert np.diag(m)[:3] == pytest.approx([seed.m_c, seed.I_cz, seed.I_cx])


@pytest.mark.parametrize("name", ["K_s", "C_s"])
def test_suspension_matrices_are_symmetric_positive_semidefinite(seed, name):
    # Give every element a distinct value so that a wrong index or sign shows.
    vehicle = seed.replace(**{k: 1e5 * (i + 1) for i, k in enumerate(SUSPENSION)})
    matrix = getattr(railss.linear_model(vehicle), name)
    assert np.allclose(matrix, matrix.T, rtol=0, atol=1e-9 * np.abs(matrix).max())
    eigenvalues = np.linalg.eigvalsh(matrix)
    assert eigenvalues.min() > -1e-9 * eigenvalues.max()
    # The suspension alone restrains nothing absolutely: a uniform lateral shift of the whole
    # vehicle stores no energy in it.
    shift = np.array([1.0 if c.startswith("y_") else 0.0 for c in COORDINATES])
    assert np.allclose(matrix @ shift, 0, atol=1e-9 * np.abs(matrix).max())


def test_suspension_stiffness_terms(seed):
    """Hand-derived entries of K_s from docs/model.md "Suspension" (two elements per location)."""
    k = railss.linear_model(seed).K_s
    i = {c: n for n, c in enumerate(COORDINATES)}
    assert k[i["y_c"], i["y_c"]] == pytest.approx(2 * 2 * seed.k_sy)
    assert k[i["psi_c"], i["psi_c"]] == pytest.approx(
        2 * 2 * (seed.k_sy * seed.l ** 2 + seed.k_sx * seed.d_s ** 2))
    assert k[i["y_c"], i["phi_b1"]] == pytest.approx(2 * seed.k_sy * seed.h_sb)
    assert k[i["psi_b1"], i["psi_w1"]] == pytest.approx(-2 * seed.k_px * seed.d_p ** 2)
    assert k[i["y_b1"], i["psi_b1"]] == pytest.approx(0.0, abs=1e-6)  # +a and -a cancel
    assert k[i["y_w2"], i["psi_b1"]] == pytest.approx(2 * seed.k_py * seed.a)


def test_creep_terms_form_the_skew_spin_pair(seed):
    model = railss.linear_model(seed)
    i = {c: n for n, c in enumerate(COORDINATES)}
    y, psi = i["y_w3"], i["psi_w3"]
    assert model.C_r[y, psi] == pytest.approx(-model.C_r[psi, y])
    assert model.C_r[y, psi] == pytest.approx(2 * seed.chi_s * seed.Q * seed.r0)
    assert model.K_r[y, psi] == pytest.approx(-2 * seed.chi_y * seed.Q)
    assert model.K_r[psi, y] == pytest.approx(2 * seed.chi_x * seed.Q * seed.e * seed.gamma
                                              / seed.r0)


@pytest.mark.parametrize("v", [0.5, 20.0, 61.0, 300.0])
def test_state_matrix_is_affine_in_inverse_speed(seed, v):
    model = railss.linear_model(seed)
    a0, a1, b = model.state_matrices
    n = len(model.coordinates)
    m_inv = np.linalg.inv(model.M)
    expected = np.block([[np.zeros((n, n)), np.eye(n)],
                         [-m_inv @ model.K, -m_inv @ (model.C_s + model.C_r / v)]])
    assert np.allclose(a0 + a1 / v, expected, rtol=1e-12, atol=0)
    sys = railss.state_space(seed, v)
    assert np.allclose(sys.A, expected, rtol=1e-12, atol=0)
    assert np.allclose(model.state_matrix(np.array([v, 2 * v]))[1], a0 + a1 / (2 * v))


def test_state_space_names_and_accelerations(seed):
    sys = railss.state_space(seed, 40.0)
    assert sys.nstates == 34 and sys.ninputs == 4 and sys.noutputs == 51
    assert sys.input_labels == ["eta1", "eta2", "eta3", "eta4"]
    assert sys.state_labels[:3] == ["y_c", "psi_c", "phi_c"]
    assert sys.state_labels[17] == "y_c_dot"
    assert sys.output_labels[-1] == "psi_w4_ddot"
    # The acceleration outputs are the time derivative of the rate states, feed-through
    # included: for any state and input, y_ddot = (A x + B u) in the rate rows.
    rng = np.random.default_rng(1)
    x, u = rng.normal(size=34), rng.normal(size=4)
    accelerations = (sys.C @ x + sys.D @ u)[34:]
    assert np.allclose(accelerations, (sys.A @ x + sys.B @ u)[17:])
    assert np.any(sys.D[34:] != 0)  # the track acts on the wheelsets directly


@pytest.mark.parametrize("changes", [{}, {"c_g": 2e6}, {"gamma": 0.3, "k_sy": 1e4},
                                     {"c_yd": 2e5, "d_yd": 1.25, "k_yd": 8e6, "k_arb": 1e6,
                                      "c_gpsi": -3e4}])
def test_uniform_track_shift_moves_everything_with_it(seed, changes):
    """A constant uniform lateral shift of the track: lateral coordinates follow, angles 0."""
    vehicle = seed.replace(**changes)
    sys = railss.state_space(vehicle, 30.0)
    names = sys.state_labels[: len(railss.linear_model(vehicle).coordinates)]
    steady = np.linalg.solve(sys.A, -sys.B @ np.ones(sys.ninputs))[: len(names)]
    lateral = [k for k, c in enumerate(names) if c.startswith("y_")]
    angles = [k for k, c in enumerate(names) if not c.startswith("y_")]
    assert steady[lateral] == pytest.approx(np.ones(len(lateral)), rel=1e-9)
    assert np.abs(steady[angles]).max() < 1e-9


def test_uniform_track_shift_against_a_fixed_frame(seed):
    """Wheelset layout: the frame stays put, so a shifted track pulls the wheelset part way.

    Static balance of docs/model.md "Wheel-rail forces" with creepage velocities zero (c_g = 0):
    lateral
    ``k_y y = 2 f22 psi``; yaw ``K_g (y - eta) + (k_psi + 2 f23) psi = 0`` with
    ``K_g = 2 f11 e gamma / r0``, so ``y = eta 2 f22 K_g / (2 f22 K_g + k_y (k_psi + 2 f23))``
    and ``psi = k_y y / (2 f22)``.
    """
    wheelset = seed.replace(layout="wheelset")
    sys = railss.state_space(wheelset, 30.0)
    y, psi = np.linalg.solve(sys.A, -sys.B @ [1.0])[:2]
    k_y, k_psi = 2 * seed.k_py, 2 * seed.k_px * seed.d_p ** 2
    k_g = 2 * seed.f11 * seed.e * seed.gamma / seed.r0
    expected_y = 2 * seed.f22 * k_g / (2 * seed.f22 * k_g + k_y * (k_psi + 2 * seed.f23))
    assert y == pytest.approx(expected_y, rel=1e-9)
    assert psi == pytest.approx(k_y * expected_y / (2 * seed.f22), rel=1e-9)
    assert 0 < y < 1


def test_layouts_pick_their_coordinates(seed):
    assert railss.model.layout_coordinates("bogie") == (
        "y_b1", "psi_b1", "phi_b1", "y_w1", "psi_w1", "y_w2", "psi_w2")
    wheelset = railss.linear_model(seed.replace(layout="wheelset"))
    assert wheelset.coordinates == ("y_w1", "psi_w1") and wheelset.inputs == ("eta1",)
    assert wheelset.K_s == pytest.approx(np.diag([2 * seed.k_py,
                                                  2 * seed.k_px * seed.d_p ** 2]))
    bogie = railss.linear_model(seed.replace(layout="bogie"))
    assert bogie.positions == pytest.approx([seed.l + seed.a, seed.l - seed.a])


@pytest.mark.parametrize("v", [0.0, -3.0, math.nan, math.inf])
def test_speed_must_be_positive_and_finite(seed, v):
    with pytest.raises(ValueError, match=r"speed must be finite and > 0 m/s"):
        railss.state_space(seed, v)
    with pytest.raises(ValueError, match=r"speed must be finite and > 0 m/s"):
        railss.linear_model(seed).state_matrix(np.array([10.0, v]))


def test_model_arrays_are_read_only(seed):
    model = railss.linear_model(seed)
    with pytest.raises(ValueError, match="read-only"):
        model.K_s[0, 0] = 1.0


def test_poles_match_python_control(seed):
    for v in (10.0, 61.0):
        ours = np.sort_complex(railss.poles(seed, [v])[0])
        theirs = np.sort_complex(control.poles(railss.state_space(seed, v)))
        assert np.allclose(ours, theirs, rtol=1e-8, atol=1e-8)


# -- yaw dampers, anti-roll bars, gravitational yaw stiffness (docs/model.md) -----------------
YAW_DAMPER = {"c_yd": 2e5, "d_yd": 1.25}  # per element [N s/m], half-spacing [m]


def matched_error(reference, poles):
    """Largest relative distance of each reference pole to its own (assigned) pole of
    ``poles``; the extra poles (internal states) are left over by the assignment."""
    from scipy.optimize import linear_sum_assignment
    rows, cols = linear_sum_assignment(np.abs(reference[:, None] - poles[None, :]))
    return np.max(np.abs(reference[rows] - poles[cols]) / np.maximum(np.abs(reference[rows]), 1))


def test_stiff_series_spring_converges_on_the_pure_yaw_damper(seed):
    """k_yd -> inf is the pure damper (docs/model.md "Yaw dampers"): the error falls as 1/k_yd."""
    pure = seed.replace(**YAW_DAMPER)
    assert not railss.linear_model(pure).internal
    reference = railss.critical_speed(pure, v_max=250.0, tol=1e-7).speed
    reference_poles = railss.poles(pure, 50.0)
    speed_errors, pole_errors = [], []
    for k_yd in (1e7, 1e8, 1e9):
        maxwell = pure.replace(k_yd=k_yd)
        assert railss.linear_model(maxwell).internal == ("u_yd1", "u_yd2")
        speed = railss.critical_speed(maxwell, v_max=250.0, tol=1e-7).speed
        speed_errors.append(abs(speed - reference) / reference)
    for k_yd in (1e9, 1e10, 1e11):  # every pole (the fast bogie roll ones last)
        pole_errors.append(matched_error(reference_poles,
                                         railss.poles(pure.replace(k_yd=k_yd), 50.0)))
    assert speed_errors[-1] < 2e-3 and pole_errors[0] < 0.05 and pole_errors[-1] < 1e-3
    for errors in (speed_errors, pole_errors):  # first order in 1/k_yd: ten times per decade
        assert 5 < errors[0] / errors[1] < 20 and 5 < errors[1] / errors[2] < 20
    # and the fast pole of the internal states is at about -k_yd / c_yd
    fast = railss.poles(pure.replace(k_yd=1e9), 50.0)
    assert np.min(fast.real) == pytest.approx(-1e9 / YAW_DAMPER["c_yd"], rel=0.1)


def test_pure_yaw_damper_at_the_secondary_spacing_adds_to_c_sx(seed):
    """docs/model.md "Yaw dampers": D = c_yd d_yd^2 theta'^2, the secondary longitudinal damper's
    form."""
    damper = seed.replace(c_yd=1.5e5, d_yd=seed.d_s)
    added = seed.replace(c_sx=seed.c_sx + 1.5e5)
    for a, b in zip(railss.linear_model(damper).state_matrices,
                    railss.linear_model(added).state_matrices):
        assert np.allclose(a, b, rtol=1e-14, atol=0)
    assert railss.critical_speed(damper, v_max=250).speed == pytest.approx(
        railss.critical_speed(added, v_max=250).speed, rel=1e-9)
    # and it is not a no-op: the damper moves the critical speed
    assert railss.critical_speed(damper, v_max=250).speed > 61.5


@pytest.mark.parametrize("c, k, d", [(2e5, 5e6, 1.2),    # complex pair: k/c small
                                     (1e5, 1e8, 1.0),    # two real roots
                                     (4e4, 2e6, 1.4)])
def test_maxwell_yaw_damper_on_one_body(seed, c, k, d):
    """One body of yaw inertia I held by the two Maxwell elements (c, k) at +-d to a frame.

    Derived here: V = k (d theta - u)^2, D = c u'^2 over both elements, theta = -psi (the
    frame, the bogie layout's carbody, is fixed). Lagrange: I psi'' = -dV/dpsi = 2 k d (-d psi
    - u) and 2 c u' = -dV/du = 2 k (-d psi - u). With u = -k d psi / (c s + k):
    I s^2 (c s + k) + 2 k d^2 (c s + k) - 2 k^2 d^2 = I c s^3 + I k s^2 + 2 k c d^2 s = 0.
    The bogie layout with every other element of bogie 1 removed puts exactly this body in
    the model (its wheelsets, without primary suspension, are decoupled from it).
    """
    inertia = seed.I_bz
    body = free(seed, "bogie", c_yd=c, k_yd=k, d_yd=d)
    poles = railss.poles(body, 10.0)
    assert poles.size == 2 * 7 + 1
    roots = np.roots([inertia * c, inertia * k, 2 * k * c * d ** 2])  # the cubic over s
    for root in roots:
        assert np.min(np.abs(poles - root)) < 1e-9 * abs(root)
    # without the series spring the same body is a damped rotor: I s + 2 c d^2 = 0
    rigid = railss.poles(free(seed, "bogie", c_yd=c, d_yd=d), 10.0)
    root = -2 * c * d ** 2 / inertia
    assert np.min(np.abs(rigid - root)) < 1e-9 * abs(root)


def contact_removed(vehicle):
    """No wheel-rail forces to speak of: creep 1e12 times below a real one, no conicity."""
    return vehicle.replace(chi_x=1e-10, chi_y=1e-10, chi_s=0.0, chi_z=0.0, gamma=0.0,
                           c_g=0.0, c_gpsi=0.0)


def random_vehicle(seed, rng, layout):
    """Random positive suspension, geometry and optional elements, log-uniform."""
    def draw(low, high):
        return float(np.exp(rng.uniform(np.log(low), np.log(high))))
    changes = {key: draw(1e4, 1e7) for key in SUSPENSION}
    changes.update({key: draw(0.01, 2.0) for key in ("h_cs", "h_sb", "h_bp")})
    changes.update(d_s=draw(0.5, 1.5), d_p=draw(0.5, 1.5), d_yd=draw(0.5, 1.5),
                   c_yd=draw(1e4, 1e6), k_yd=draw(1e6, 1e9), k_arb=draw(1e5, 1e7),
                   I_cx=draw(5e3, 1e5), m_b=draw(1e3, 5e3), layout=layout)
    return seed.replace(**changes)


@pytest.mark.parametrize("layout", ["vehicle", "bogie"])
def test_passivity_without_contact(seed, layout):
    """Suspension only (springs, dampers, Maxwell yaw dampers, anti-roll bars) dissipates or
    stores energy, never makes it: no pole in the right half-plane, for random parameters.

    The free rigid-body motions (the whole vehicle's sway and yaw) give double poles at the
    origin that rounding moves by about sqrt(eps ||A||) (1e-3 1/s at most here); a sign
    error moves poles by 1/s or more (next test).
    """
    rng = np.random.default_rng(8)
    for _ in range(12):
        vehicle = contact_removed(random_vehicle(seed, rng, layout))
        model = railss.linear_model(vehicle)
        assert len(model.internal) == (2 if layout == "vehicle" else 1)
        a0, a1, _ = model.state_matrices
        for v in (5.0, 50.0):
            poles = railss.poles(vehicle, v)
            norm = np.linalg.norm(a0 + a1 / v, 1)
            rounding = 10 * np.sqrt(np.finfo(float).eps * norm)  # a split double pole at 0
            assert np.max(poles.real - 1e-9 * np.abs(poles)) < rounding
        # and the potential energy over [q, u] is positive semi-definite
        energy = np.block([[model.K_s, model.K_qu], [model.K_qu.T, model.K_uu]])
        assert np.allclose(energy, energy.T)
        eigenvalues = np.linalg.eigvalsh(energy)
        assert eigenvalues.min() > -1e-9 * eigenvalues.max()


def test_a_sign_error_would_fail_the_passivity_test(seed):
    """The passivity test can fail: one body on Maxwell yaw dampers (the bogie layout with
    nothing else on bogie 1) with the stroke equation's coupling to q negated makes energy.

    By hand: the characteristic equation becomes I c s^3 + I k s^2 + 2 k c d^2 s + 4 k^2 d^2,
    and Routh needs (I k)(2 k c d^2) > (I c)(4 k^2 d^2), which never holds.
    """
    body = contact_removed(free(seed, "bogie", c_yd=2e5, k_yd=5e6, d_yd=1.2))
    model = railss.linear_model(body)
    n = len(model.coordinates)
    a0 = np.array(model.state_matrices[0])
    assert np.linalg.eigvals(a0).real.max() < 1e-6
    a0[2 * n:, :n] *= -1
    assert np.linalg.eigvals(a0).real.max() > 1.0


def test_anti_roll_bar_acts_on_roll_only_when_heights_are_zero(seed):
    """With every height zero, roll decouples from lateral and yaw: an anti-roll bar then moves
    only the 6 roll poles (phi_c, phi_b1, phi_b2); with the real heights it moves most of them."""
    flat = seed.replace(h_cs=0.0, h_sb=0.0, h_bp=0.0)
    def unchanged(vehicle):
        before = railss.poles(vehicle, 40.0)
        after = railss.poles(vehicle.replace(k_arb=2e6), 40.0)
        distance = np.abs(before[:, None] - after[None, :]).min(axis=1)
        return int(np.sum(distance < 1e-9 * np.maximum(np.abs(before), 1)))
    assert unchanged(flat) == 34 - 6
    assert unchanged(seed) < 34 - 6 - 10  # through the heights it reaches lateral and yaw
    # the roll stiffness it adds is k_arb on phi_c - phi_bj (one bar per bogie)
    k = railss.linear_model(seed.replace(k_arb=2e6)).K_s - railss.linear_model(seed).K_s
    i = {c: n for n, c in enumerate(COORDINATES)}
    assert k[i["phi_c"], i["phi_c"]] == pytest.approx(2 * 2e6)
    assert k[i["phi_c"], i["phi_b2"]] == pytest.approx(-2e6)
    assert k[i["phi_b1"], i["phi_b1"]] == pytest.approx(2e6)
    assert np.count_nonzero(k) == 7  # phi_c, phi_b1, phi_b2 rows only


def test_anti_roll_bar_in_the_bogie_layout_acts_against_the_fixed_carbody(seed):
    bogie = railss.linear_model(seed.replace(layout="bogie", k_arb=2e6))
    plain = railss.linear_model(seed.replace(layout="bogie"))
    change = bogie.K_s - plain.K_s
    phi = bogie.coordinates.index("phi_b1")
    assert change[phi, phi] == pytest.approx(2e6)
    assert np.count_nonzero(change) == 1
    wheelset = seed.replace(layout="wheelset", k_arb=2e6, c_yd=1e5, d_yd=1.0, k_yd=1e7)
    assert railss.linear_model(wheelset).internal == ()
    assert np.array_equal(railss.linear_model(wheelset).state_matrices[0],
                          railss.linear_model(seed.replace(layout="wheelset")).state_matrices[0])


def test_gravitational_yaw_stiffness_moves_the_critical_speed(seed):
    """c_gpsi < 0 (real profiles) lowers the seed coach's critical speed, > 0 raises it."""
    base = railss.critical_speed(seed, tol=1e-9).speed
    lower = railss.critical_speed(seed.replace(c_gpsi=-5e4), tol=1e-9).speed
    higher = railss.critical_speed(seed.replace(c_gpsi=5e4), tol=1e-9).speed
    assert lower < base - 0.1 and higher > base + 0.1

def test_zero_gravitational_yaw_stiffness_is_todays_seed(tmp_path, seed):
    """A file that states c_gpsi = 0 gives the matrices of the code before c_gpsi existed
    (tests/data) and so today's critical speed."""
    import hashlib
    import json
    from pathlib import Path
    text = (Path(railss.__file__).parent / "presets" / "seed.toml").read_text()
    path = tmp_path / "zero.toml"
    path.write_text(text.replace("c_g = 0.0\n", "c_g = 0.0\nc_gpsi = 0.0\n"))
    zero = railss.load_vehicle(path)
    assert "c_gpsi = 0.0" in path.read_text() and zero.c_gpsi == 0.0
    golden = json.loads((Path(__file__).parent / "data" / "matrices_before_issue8.json")
                        .read_text())["seed|vehicle"]
    a0, a1, _ = railss.linear_model(zero).state_matrices
    for name, array in (("K_r", railss.linear_model(zero).K_r), ("A_0", a0), ("A_1", a1)):
        assert hashlib.sha256(array.tobytes()).hexdigest() == golden[name]
    assert railss.critical_speed(zero, tol=1e-9).speed == pytest.approx(
        railss.critical_speed(seed, tol=1e-9).speed, rel=1e-12)


@pytest.mark.parametrize("params", WHEELSETS[:3])
def test_gravitational_yaw_stiffness_adds_to_the_yaw_stiffness(seed, params):
    """M_z = -c_gpsi psi on a wheelset on springs is a yaw spring: the closed form of
    docs/model.md "Checks" with k_psi + c_gpsi."""
    m, inertia, k_y, k_psi, *contact = params
    c_gpsi = -0.2 * k_psi
    expected, frequency = closed_form_critical_speed(m, inertia, k_y, k_psi + c_gpsi, *contact)
    vehicle = spring_wheelset(seed, *params).replace(c_gpsi=c_gpsi)
    result = railss.critical_speed(vehicle, v_max=4 * expected, tol=1e-6)
    assert result.speed == pytest.approx(expected, rel=1e-5)
    assert result.frequency == pytest.approx(frequency, rel=1e-5)


def test_internal_states_in_the_first_order_form(seed):
    """x = [q, q', u]; c_yd u' = k_yd (d_yd theta - u) in the u rows (docs/model.md "Yaw
    dampers")."""
    vehicle = seed.replace(c_yd=2e5, d_yd=1.25, k_yd=8e6)
    model = railss.linear_model(vehicle)
    a0, a1, b = model.state_matrices
    n = len(model.coordinates)
    assert a0.shape == (36, 36) and model.states[-2:] == ("u_yd1", "u_yd2")
    i = {c: k for k, c in enumerate(model.coordinates)}
    rate = 8e6 / 2e5
    expected_u1 = np.zeros(36)
    expected_u1[i["psi_c"]], expected_u1[i["psi_b1"]] = rate * 1.25, -rate * 1.25
    expected_u1[2 * n] = -rate
    assert np.allclose(a0[2 * n], expected_u1, rtol=1e-14, atol=0)
    assert not a1[2 * n:].any() and not b[2 * n:].any()  # the strokes do not depend on v
    # force on psi_c from the strokes: -2 k d (d theta - u) per bogie, the u part here
    assert a0[n + i["psi_c"], 2 * n] == pytest.approx(2 * 8e6 * 1.25 / seed.I_cz)
    assert a0[n + i["psi_b1"], 2 * n] == pytest.approx(-2 * 8e6 * 1.25 / seed.I_bz)
    with pytest.raises(ValueError, match="no second-order form"):
        model.second_order(30.0)
    sys = railss.state_space(vehicle, 30.0)
    assert sys.nstates == 36 and sys.state_labels[-2:] == ["u_yd1", "u_yd2"]
    assert sys.output_labels[34:37] == ["u_yd1", "u_yd2", "y_c_ddot"]
    x, u = np.random.default_rng(2).normal(size=36), np.ones(4)
    assert np.allclose((sys.C @ x + sys.D @ u)[36:], (sys.A @ x + sys.B @ u)[17:34])
    bogie = railss.linear_model(vehicle.replace(layout="bogie"))
    assert bogie.internal == ("u_yd1",) and bogie.state_matrices[0].shape == (15, 15)


def test_old_vehicle_files_give_bit_identical_matrices(seed):
    """The presets and a file written by to_toml before the new elements existed give exactly
    the matrices the code before them gave (hashes in tests/data, made with that code)."""
    import hashlib
    import json
    from pathlib import Path
    folder = Path(__file__).parent / "data"
    golden = json.loads((folder / "matrices_before_issue8.json").read_text())
    for key, hashes in golden.items():
        name, layout = key.split("|")
        source = folder / Path(name).name if name.endswith(".toml") else name
        model = railss.linear_model(railss.load_vehicle(source).replace(layout=layout))
        a0, a1, b = model.state_matrices
        arrays = dict(M=model.M, C_s=model.C_s, C_r=model.C_r, K_s=model.K_s, K_r=model.K_r,
                      B_eta=model.B_eta, A_0=a0, A_1=a1, B=b)
        for what, array in arrays.items():
            assert hashlib.sha256(array.tobytes()).hexdigest() == hashes[what], (key, what)


@pytest.mark.parametrize("params", WHEELSETS)
def test_hopf_crossings_reproduce_the_wheelset_closed_form(seed, params):
    expected_speed, expected_frequency = closed_form_critical_speed(*params)
    table = railss.hopf_crossings(spring_wheelset(seed, *params), 1.0, 4 * expected_speed)
    assert len(table) == 1, table
    row = table.to_pandas().iloc[0]
    assert row.speed == pytest.approx(expected_speed, rel=1e-9)
    assert row.frequency == pytest.approx(expected_frequency, rel=1e-9)
    assert row.direction == 1


def test_hopf_crossings_of_a_wheelset_stable_at_every_speed(seed):
    params = (1500, 700, 2e7, 1e5, 8e6, 7e6, 0.75, 0.45, 0.05)
    assert len(railss.hopf_crossings(spring_wheelset(seed, *params), 1.0, 1000.0)) == 0


# -- the seam: bodies and suspension apart from the wheel-rail force law (railss.model) -------
LAYOUTS = ("vehicle", "bogie", "wheelset")


def body_variants():
    """Every preset, and the seed with Maxwell or pure yaw dampers and an anti-roll bar."""
    vehicles = [railss.load_vehicle(name) for name in railss.preset_names()]
    seed = railss.load_vehicle("seed")
    vehicles += [seed.replace(c_yd=2.5e5, d_yd=1.3, k_yd=6e6, k_arb=1e6),
                 seed.replace(c_yd=2.5e5, d_yd=1.3, c_gpsi=-2e3)]
    return [(v.replace(layout=layout), f"{v.name}-{k}-{layout}")
            for k, v in enumerate(vehicles) for layout in LAYOUTS]


BODY_VARIANTS = body_variants()


@pytest.mark.parametrize("vehicle", [v for v, _ in BODY_VARIANTS],
                         ids=[i for _, i in BODY_VARIANTS])
def test_linear_model_holds_the_bodies_arrays_themselves(vehicle):
    from railss.model import body_model, linear_wheel_rail
    bodies, model = body_model(vehicle), railss.linear_model(vehicle)
    for name in ("coordinates", "inputs", "internal"):
        assert getattr(model, name) == getattr(bodies, name)
    for name in ("positions", "M", "C_s", "K_s", "K_qu", "K_uu", "C_u"):
        assert getattr(model, name) is getattr(bodies, name), name
        assert not getattr(bodies, name).flags.writeable
    law = linear_wheel_rail(vehicle, bodies)
    for name in ("C_r", "K_r", "B_eta"):
        assert np.array_equal(getattr(model, name), getattr(law, name))
        assert not getattr(law, name).flags.writeable
    assert bodies.coordinates == railss.model.layout_coordinates(vehicle.layout)
    assert body_model(vehicle) is bodies  # cached


@pytest.mark.parametrize("vehicle", [v for v, _ in BODY_VARIANTS],
                         ids=[i for _, i in BODY_VARIANTS])
def test_bodies_are_symmetric_and_positive(vehicle):
    """M positive definite; C_s, K_s and the energy over [q, u] positive semi-definite."""
    bodies = railss.model.body_model(vehicle)
    assert np.array_equal(bodies.M, np.diag(np.diag(bodies.M))) and np.all(np.diag(bodies.M) > 0)
    energy = np.block([[bodies.K_s, bodies.K_qu], [bodies.K_qu.T, bodies.K_uu]])
    for matrix in (bodies.C_s, bodies.K_s, energy):
        assert np.array_equal(matrix, matrix.T)  # sums of r r^T: symmetric to the bit
        eigenvalues = np.linalg.eigvalsh(matrix)
        assert eigenvalues.min() >= -1e-9 * max(eigenvalues.max(), 0)
    assert np.all(np.diag(bodies.K_uu) > 0) and np.all(np.diag(bodies.C_u) > 0)


@pytest.mark.parametrize("vehicle", [v for v, _ in BODY_VARIANTS],
                         ids=[i for _, i in BODY_VARIANTS])
def test_a_zero_force_law_on_the_same_bodies_keeps_the_suspension_part(vehicle):
    """Assembled with a force law of zero matrices, the bodies give exactly the suspension
    rows and columns of the linear model's state matrices; the difference is the contact."""
    from railss.model import LinearModel, LinearWheelRail, body_model
    bodies, model = body_model(vehicle), railss.linear_model(vehicle)
    n, k = len(bodies.coordinates), len(bodies.inputs)
    zero = LinearWheelRail(C_r=np.zeros((n, n)), K_r=np.zeros((n, n)), B_eta=np.zeros((n, k)))
    a0, a1, b = LinearModel.from_bodies(bodies, zero).state_matrices
    r0, r1, rb = model.state_matrices
    m_inv = 1.0 / np.diag(bodies.M)
    assert np.array_equal(a0[:n], r0[:n]) and np.array_equal(a0[2 * n:], r0[2 * n:])
    assert np.array_equal(a0[n:2 * n, n:], r0[n:2 * n, n:])  # C_s and K_qu
    assert np.array_equal(a0[n:2 * n, :n], -m_inv[:, None] * bodies.K_s)
    assert not a1.any() and not b.any()
    scale = np.abs(r0[n:2 * n, :n]).max()
    assert np.allclose(r0[n:2 * n, :n] - a0[n:2 * n, :n], -m_inv[:, None] * model.K_r,
                       rtol=0, atol=1e-13 * scale)
    assert np.array_equal(r1[n:2 * n, n:2 * n], -m_inv[:, None] * model.C_r)
    assert np.array_equal(rb[n:2 * n], m_inv[:, None] * model.B_eta)


@pytest.mark.parametrize("layout", LAYOUTS)
def test_the_force_law_acts_on_the_wheelset_coordinates_only(seed, layout):
    from railss.model import body_model, linear_wheel_rail
    vehicle = seed.replace(layout=layout, c_gpsi=-3e3, c_g=1e6)
    bodies = body_model(vehicle)
    pairs = bodies.wheelset_coordinates
    assert [(bodies.coordinates[y], bodies.coordinates[psi]) for y, psi in pairs] == [
        (f"y_w{i}", f"psi_w{i}") for i in bodies.wheelsets]
    assert bodies.inputs == tuple(f"eta{i}" for i in bodies.wheelsets)
    law = linear_wheel_rail(vehicle, bodies)
    others = [k for k in range(len(bodies.coordinates)) if k not in np.ravel(pairs)]
    for matrix in (law.C_r, law.K_r):
        assert not matrix[others].any() and not matrix[:, others].any()
        for y, psi in pairs:  # each wheelset on its own: no coupling between wheelsets
            block = np.zeros_like(matrix)
            block[np.ix_([y, psi], [y, psi])] = matrix[np.ix_([y, psi], [y, psi])]
            matrix = matrix - block
        assert not matrix.any()
    assert not law.B_eta[others].any()
    for i, (y, psi) in enumerate(pairs):  # the track under wheelset i acts on it alone
        assert np.flatnonzero(law.B_eta[:, i]).tolist() == [y, psi]


def test_the_force_law_closes_the_bodies_equations(seed):
    """M q'' = Q_r - C_s q' - K_s q with Q_r the force law's force is the state space's rate
    rows, for random states and track."""
    from railss.model import body_model, linear_wheel_rail
    bodies = body_model(seed)
    law = linear_wheel_rail(seed, bodies)
    sys = railss.state_space(seed, 35.0)
    n = len(bodies.coordinates)
    rng = np.random.default_rng(5)
    q, q_dot, eta = rng.normal(size=(3, n)), rng.normal(size=(3, n)), rng.normal(size=(3, 4))
    force = law.force(q, q_dot, 35.0, eta)
    assert force.shape == (3, n)
    acceleration = (force - q_dot @ bodies.C_s.T - q @ bodies.K_s.T) / np.diag(bodies.M)
    expected = (np.hstack([q, q_dot]) @ sys.A.T + eta @ sys.B.T)[:, n:]
    assert np.allclose(acceleration, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())
    with pytest.raises(ValueError, match="speed"):
        law.force(q[0], q_dot[0], 0.0, eta[0])


def test_the_seam_refuses_mismatched_parts(seed):
    from railss.model import LinearModel, LinearWheelRail, body_model, linear_wheel_rail
    bogie = body_model(seed.replace(layout="bogie"))
    with pytest.raises(ValueError, match="'bogie' layout"):
        linear_wheel_rail(seed, bogie)
    law = linear_wheel_rail(seed, body_model(seed))
    with pytest.raises(ValueError, match="C_r has shape"):
        LinearModel.from_bodies(bogie, law)
    with pytest.raises(ValueError, match="B_eta has shape"):
        LinearModel.from_bodies(bogie, LinearWheelRail(np.zeros((7, 7)), np.zeros((7, 7)),
                                                       np.zeros((7, 4))))


def test_linear_model_cache_clear_builds_anew(seed):
    from railss.model import body_model
    vehicle = seed.replace(k_px=1.1e6)
    first, bodies = railss.linear_model(vehicle), body_model(vehicle)
    assert railss.linear_model(vehicle) is first
    railss.linear_model.cache_clear()
    again = railss.linear_model(vehicle)
    assert again is not first and body_model(vehicle) is not bodies
    assert np.array_equal(again.state_matrices[0], first.state_matrices[0])
