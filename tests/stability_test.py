"""Stability analysis: poles, loci, modes, critical speed, sweeps, maps, sensitivity.

Expected values and their origin:
- 61.0 m/s for the seed preset: the seed paper's linear critical speed (docs/model.md "Track input
and stability"),
  to which the preset's k_px = k_py = 1.189e6 N/m was calibrated (docs/model.md "Presets").
- Klingel wavelength of a free wheelset, 2 pi sqrt(r0 e / gamma) = 18.048 m: docs/model.md
  "Checks".
- Critical speed falling as conicity rises: the seed paper's section 5.
- The sensitivity identity S(r0) + S(gamma) = S(chi_s): gamma and r0 enter the model only as
  gamma / r0 and through f23 = chi_s Q r0 (docs/model.md "Wheel-rail forces"), an exact
  consequence of the
  equations, not of railss's code.
"""

import math
import sys

import control
import numpy as np
import pandas as pd
import pytest

import railss
from railss.stability.labels import eigenpair_label, mode_label
from railss.stability.locus import track
from railss.stability.spectrum import FLOOR, RTOL


@pytest.fixture(scope="module")
def seed():
    return railss.load_vehicle("seed")


@pytest.fixture(scope="module")
def locus(seed):
    return railss.pole_locus(seed, np.linspace(5.0, 120.0, 400))


def unstable(vehicle, v):
    """The documented instability test at speed v, written out here with numpy's eigvals."""
    matrix = railss.linear_model(vehicle).state_matrix(v)
    values = np.linalg.eigvals(matrix)
    floor = FLOOR * np.sqrt(np.finfo(float).eps * np.linalg.norm(matrix, 1))
    at_origin = np.abs(values) <= floor
    return bool(np.any((values.real > RTOL * np.abs(values)) & ~at_origin))


def worst_jump_ratio(branches):
    """Largest jump of a branch divided by the larger of its two neighbouring jumps.

    A branch that follows one pole moves by similar steps on a fine grid; a swap onto another
    branch is one step much longer than the steps either side of it.
    """
    jumps = np.abs(np.diff(branches, axis=0))
    neighbours = np.maximum(jumps[:-2], jumps[2:])
    floor = 1e-6 * np.abs(branches).max()  # poles that do not move at all
    return float(np.max(jumps[1:-1] / (neighbours + floor)))


# -- poles ------------------------------------------------------------------------------------
@pytest.mark.parametrize("layout", ["vehicle", "bogie", "wheelset"])
def test_poles_equal_python_control_poles(seed, layout):
    vehicle = seed.replace(layout=layout)
    speeds = [2.0, 30.0, 61.0, 150.0]
    ours = railss.poles(vehicle, speeds)
    for v, row in zip(speeds, ours):
        theirs = control.poles(railss.state_space(vehicle, v))
        scale = np.abs(theirs).max()
        assert np.allclose(np.sort_complex(row), np.sort_complex(theirs), rtol=0,
                           atol=1e-9 * scale), f"poles differ at {v} m/s ({layout})"


def test_poles_shape_and_bad_speed(seed):
    assert railss.poles(seed, np.linspace(1, 150, 7)).shape == (7, 34)
    assert railss.poles(seed, 50.0).shape == (34,)
    with pytest.raises(ValueError, match="speed must be finite and > 0"):
        railss.poles(seed, [10.0, 0.0])


# -- pole locus -------------------------------------------------------------------------------
def test_locus_rows_are_the_poles_at_each_speed(seed, locus):
    direct = railss.poles(seed, locus.speeds)
    assert locus.poles.shape == direct.shape == (400, 34)
    scale = np.abs(direct).max(axis=1, keepdims=True)
    assert np.allclose(np.sort_complex(locus.poles), np.sort_complex(direct), rtol=0,
                       atol=1e-10 * scale), "a locus row is not a permutation of the poles"


def test_branches_are_continuous(seed, locus):
    ratio = worst_jump_ratio(locus.poles)
    assert ratio < 3.0, f"a branch jumps {ratio:.1f} times further than its neighbours allow"
    # The test has teeth: poles merely sorted per speed swap branches all over.
    naive = worst_jump_ratio(railss.poles(seed, locus.speeds))
    assert naive > 100.0, f"sorted poles should jump between branches (ratio {naive:.1f})"


def nearest_position_track(values):
    """Matching each pole to the nearest one of the previous speed: the rule overlap replaces."""
    from scipy.optimize import linear_sum_assignment
    out = values.copy()
    for k in range(1, len(values)):
        _, cols = linear_sum_assignment(np.abs(out[k - 1][:, None] - values[k][None, :]))
        out[k] = values[k, cols]
    return out


def test_branches_keep_their_eigenvector_where_they_touch():
    # Two modes with fixed, different shapes whose poles meet at t = 0.5 and turn back: by
    # position (nearest or extrapolated) each branch carries on onto the other mode; the
    # eigenvectors say which is which.
    t = np.linspace(0.0, 1.0, 21)
    a = -1.0 + (t - 0.5) ** 2 + 5j
    b = -1.0 - (t - 0.5) ** 2 + 5j
    shape_a, shape_b = np.array([1.0, 0.2]), np.array([0.3, -1.0])
    shape_a, shape_b = shape_a / np.linalg.norm(shape_a), shape_b / np.linalg.norm(shape_b)
    swapped = t > 0.5  # the solver's order changes after the meeting point
    values = np.where(swapped[:, None], np.column_stack([b, a]), np.column_stack([a, b]))
    vectors = np.empty((len(t), 2, 2))
    vectors[:] = np.column_stack([shape_a, shape_b])
    vectors[swapped] = np.column_stack([shape_b, shape_a])
    tracked, _ = track(values, vectors)
    assert np.allclose(tracked[:, 0], a) and np.allclose(tracked[:, 1], b)
    assert not np.allclose(nearest_position_track(values)[:, 0], a), "the test has no teeth"


def per_speed_labels(vehicle, branches, speeds):
    """The label of every branch at every speed, from a fresh eigen-solve at each speed."""
    model = railss.linear_model(vehicle)
    labels = []
    for v, row in zip(speeds, branches):
        values, vectors = np.linalg.eig(model.state_matrix(v))
        labels.append([eigenpair_label(model, values, vectors, int(np.argmin(np.abs(values - s))))
                       for s in row])
    return labels


def label_swaps(labels):
    """Steps at which two branches exchange their labels."""
    swaps = []
    for k in range(len(labels) - 1):
        now, after = labels[k], labels[k + 1]
        for b in range(len(now)):
            for c in range(b + 1, len(now)):
                if now[b] != now[c] and (after[b], after[c]) == (now[c], now[b]):
                    swaps.append((k, b, c, now[b], now[c]))
    return swaps


@pytest.mark.slow
def test_no_label_swap_along_the_seed_locus(seed):
    speeds = np.linspace(1.0, 150.0, 150)
    locus = railss.pole_locus(seed, speeds)
    assert label_swaps(per_speed_labels(seed, locus.poles, speeds)) == []
    # Matching by position swaps the heavily damped wheelset creep poles at low speed.
    by_position = nearest_position_track(railss.poles(seed, speeds))
    assert label_swaps(per_speed_labels(seed, by_position, speeds)), "the test has no teeth"


def test_locus_pole_zero_data_keeps_the_branches(locus):
    data = locus.to_pole_zero_data()
    assert isinstance(data, control.PoleZeroData)
    assert np.array_equal(data.gains, locus.speeds)
    assert np.array_equal(data.loci, locus.poles), "python-control re-sorted the branches"
    assert np.array_equal(data.poles, locus.poles[0]) and data.zeros.size == 0


def test_branch_labels_travel_with_the_branch(locus):
    assert len(locus.labels) == locus.poles.shape[1]
    crossing = locus.critical
    assert crossing.status == "critical"
    k = np.searchsorted(locus.speeds, crossing.speed)  # first grid speed past the crossing
    growth = locus.poles[k].real
    branch = int(np.argmax(growth))
    assert locus.labels[branch] == crossing.mode, (
        f"the crossing branch is labelled {locus.labels[branch]!r}, the critical speed says "
        f"{crossing.mode!r}")
    # Conjugate branches carry the same label.
    for b, row in enumerate(locus.poles.T):
        partner = int(np.argmin(np.abs(locus.poles.T - np.conj(row)).sum(axis=1)))
        assert locus.labels[partner] == locus.labels[b], f"branch {b} and its conjugate differ"


def test_locus_needs_increasing_speeds(seed):
    with pytest.raises(ValueError, match="strictly increasing"):
        railss.pole_locus(seed, [30.0, 20.0, 10.0])
    with pytest.raises(ValueError, match="> 0 m/s"):
        railss.pole_locus(seed, [0.0, 10.0])


# -- modes ------------------------------------------------------------------------------------
def test_mode_table_of_the_seed_at_the_critical_speed(seed):
    result = railss.modes(seed, 61.0)
    assert (result.vehicle, result.speed) == ("seed", 61.0)
    table = result.to_pandas()
    values = railss.poles(seed, 61.0)
    assert len(table) == np.count_nonzero(values.imag >= 0), "one row per pole with Im >= 0"
    assert {"pole", "frequency_hz", "damped_frequency_hz", "damping_ratio", "label",
            "share_carbody", "share_bogies", "share_wheelsets", "dominant",
            "dominant_share"} <= set(table.columns)
    shares = table[["share_carbody", "share_bogies", "share_wheelsets"]].sum(axis=1)
    assert np.allclose(shares, 1.0), "energy shares must add up to one"
    assert table.frequency_hz.is_monotonic_increasing
    least = table.loc[table.damping_ratio.idxmin()]
    assert least.label == "bogie hunting, in phase"
    assert least.damped_frequency_hz == pytest.approx(3.19, abs=0.01)
    lowest = table.iloc[0]  # the carbody on its secondary springs, y_c only
    assert lowest.label == "carbody lateral" and lowest.dominant == "y_c"
    assert not table.attrs and set(table["vehicle"]) == {"seed"} and set(table["speed"]) == {61.0}
    assert len(result) == len(table) and result["label"].equals(table["label"])


def test_free_wheelset_kinematic_mode_is_wheelset_hunting_at_the_klingel_frequency(seed):
    free = seed.replace(layout="wheelset", k_px=0.0, k_py=0.0)
    v = 2.0
    table = railss.modes(free, v).to_pandas()
    kinematic = table[table.damped_frequency_hz > 0].iloc[0]
    assert kinematic.label == "wheelset hunting"
    wavelength = 2 * math.pi * math.sqrt(seed.r0 * seed.e / seed.gamma)  # 18.048 m
    assert kinematic.damped_frequency_hz == pytest.approx(v / wavelength, rel=1e-3)
    assert set(table.label) >= {"wheelset yaw (aperiodic)", "wheelset lateral (aperiodic)"}


@pytest.mark.parametrize("y, phi, expected", [
    # A point z above the centre of mass moves by y - z phi (docs/model.md "Bodies"): the roll
    # centre is at z = y / phi, below the centre of mass when y and phi have opposite signs.
    (1.0, -1.0, "carbody lower sway"),
    (1.0, 1.0, "carbody upper sway"),
    (1.0, 0.01, "carbody lateral"),
    (0.01, 1.0, "carbody roll"),
])
def test_sway_rule(seed, y, phi, expected):
    # Carbody only, lateral and roll energies in the given ratio.
    model = railss.linear_model(seed)
    q = np.zeros(len(model.coordinates), dtype=complex)
    q[0], q[2] = y / math.sqrt(seed.m_c), phi / math.sqrt(seed.I_cx)
    shares = np.diag(model.M) * np.abs(q) ** 2
    assert mode_label(model.coordinates, shares / shares.sum(), q, 1j) == expected


def test_bogie_phase_rule(seed):
    model = railss.linear_model(seed)
    names = model.coordinates
    for sign, phase in ((1, "in phase"), (-1, "out of phase")):
        q = np.zeros(len(names), dtype=complex)
        q[names.index("psi_b1")], q[names.index("psi_b2")] = 1.0, sign * 1.0
        shares = np.diag(model.M) * np.abs(q) ** 2
        assert mode_label(names, shares / shares.sum(), q, -0.1 + 60j) == f"bogie yaw, {phase}"
    q = np.zeros(len(names), dtype=complex)
    q[names.index("psi_b1")] = 1.0
    shares = np.diag(model.M) * np.abs(q) ** 2
    assert mode_label(names, shares / shares.sum(), q, -3.0 + 0j) == "leading bogie yaw (aperiodic)"


def test_modes_bad_speed(seed):
    for bad in (0.0, -5.0, math.nan):
        with pytest.raises(ValueError, match="speed must be finite and > 0"):
            railss.modes(seed, bad)


# -- critical speed ---------------------------------------------------------------------------
def test_seed_critical_speed(seed):
    result = railss.critical_speed(seed)
    assert result.status == "critical"
    assert result.speed == pytest.approx(61.0, abs=0.05)
    assert result.frequency == pytest.approx(3.19, abs=0.01)
    assert result.wavelength == pytest.approx(result.speed / result.frequency)
    assert result.mode == "bogie hunting, in phase"
    assert result.n_solves <= 40, f"{result.n_solves} eigenvalue solves for one critical speed"
    assert result.to_dict()["mode"] == result.mode


def test_critical_speed_meets_its_tolerance(seed):
    result = railss.critical_speed(seed, tol=1e-3)
    grid = result.speed + 1e-3 * np.arange(-5, 6)
    states = [unstable(seed, v) for v in grid]
    first = grid[states.index(True)]
    assert not any(states[:states.index(True)]) and all(states[states.index(True):])
    # The true crossing lies in (first - 1e-3, first]; the reported one within tol of it.
    assert first - 2e-3 <= result.speed <= first + 1e-3, (result.speed, first)


def test_critical_speed_is_where_the_real_part_passes_zero(seed):
    # The tolerances decide only which poles are neutral; they must not bias the crossing.
    from scipy import optimize
    model = railss.linear_model(seed)
    root = optimize.brentq(lambda v: np.linalg.eigvals(model.state_matrix(v)).real.max(),
                           55.0, 65.0, xtol=1e-9)
    # RTOL alone shifts it by about RTOL |s| / (dRe/dv) = 2.5e-6 m/s here.
    assert railss.critical_speed(seed, tol=1e-6).speed == pytest.approx(root, abs=1e-5)


def test_stable_over_the_range(seed):
    result = railss.critical_speed(seed, v_max=55.0)
    assert (result.status, result.speed, result.intervals, result.mode) == (
        "stable", None, (), None)


def test_printed_table_is_unstable_and_restabilises_once(seed):
    result = railss.critical_speed("seed-printed")
    assert result.status == "unstable" and result.speed is None
    assert len(result.intervals) == 2 and result.intervals[0][0] == result.v_min
    (_, up), (down, _) = result.intervals
    middle = 0.5 * (up + down)
    assert not unstable("seed-printed", middle), "the window between is stable"
    assert unstable("seed-printed", up - 0.01)
    assert unstable("seed-printed", down + 0.01)


def test_undamped_speed_independent_mode_is_not_a_crossing(seed):
    # No heights: roll decouples from lateral; no roll damping: the roll modes sit on the
    # imaginary axis at every speed. The lateral dynamics are those of the damped twin.
    flat = dict(h_cs=0.0, h_sb=0.0, h_bp=0.0)
    undamped = seed.replace(**flat, c_sz=0.0, c_pz=0.0)
    twin = railss.critical_speed(seed.replace(**flat))
    raw = railss.poles(undamped, np.linspace(1, 150, 60))
    assert np.any((raw.real > 0) & (raw.real < 1e-9)), "no rounding-level Re > 0 to ignore"
    result = railss.critical_speed(undamped)
    assert result.status == "critical"
    assert result.speed == pytest.approx(twin.speed, abs=2e-3)
    assert result.frequency == pytest.approx(twin.frequency, abs=1e-3), \
        "the reported crossing pole is the undamped roll mode"
    assert "roll" not in result.mode
    assert result.n_solves <= 40, "the neutral mode slows the root finder"


def test_zero_conicity_is_stable_not_a_rounding_instability(seed):
    # gamma = 0 and c_g = 0: the free lateral translation is a double (defective) eigenvalue
    # at the origin, split by rounding into +-sqrt(eps ||A||), about 3e-6 1/s at 1 m/s.
    cylindrical = seed.replace(gamma=0.0)
    values = railss.poles(cylindrical, [1.0])[0]
    assert values.real.max() > 1e-7, "no rounding-level Re > 0 at the origin to ignore"
    result = railss.critical_speed(cylindrical)
    assert (result.status, result.intervals) == ("stable", ()), str(result)
    sweep = railss.critical_speed_sweep(seed, "gamma", [0.0, 1e-4, 0.04])
    assert sweep["status"].tolist() == ["stable", "stable", "critical"]
    smap = railss.stability_map(seed, [1.0, 30.0, 60.0], "gamma", [0.0])
    assert not smap.unstable.any()


@pytest.mark.parametrize("speeds, values, message", [
    ([], [0.04], r"non-empty one-dimensional arrays, got shapes \(0,\) and \(1,\)"),
    ([10.0], [], r"non-empty one-dimensional arrays"),
    ([10.0, -1.0], [0.04], r"speed must be finite and > 0 m/s .* got -1.0"),
])
def test_stability_map_bad_input(seed, speeds, values, message):
    with pytest.raises(ValueError, match=message):
        railss.stability_map(seed, speeds, "gamma", values)


def test_speed_must_be_one_number_for_modes(seed):
    with pytest.raises(ValueError, match=r"speed must be a number \[m/s\], got 'fast'"):
        railss.modes(seed, "fast")
    with pytest.raises(ValueError, match=r"need one speed \[m/s\], got 2"):
        railss.modes(seed, [10.0, 20.0])
    with pytest.raises(ValueError, match=r"no speed given"):
        railss.poles(seed, [])


def test_critical_speed_bad_input(seed):
    with pytest.raises(ValueError, match="v_min must be finite and > 0"):
        railss.critical_speed(seed, v_min=0.0)
    with pytest.raises(ValueError, match="tol must be a positive, finite number"):
        railss.critical_speed(seed, tol=0.0)


# -- sweeps and maps --------------------------------------------------------------------------
def test_critical_speed_falls_with_conicity_and_agrees_with_single_calls(seed):
    values = np.linspace(0.02, 0.4, 8)
    result = railss.critical_speed_sweep(seed, "gamma", values)
    sweep = result.to_pandas()
    assert list(sweep.columns[:6]) == ["value", "critical_speed", "frequency", "wavelength",
                                       "mode", "status"]
    assert (sweep.status == "critical").all()
    assert np.all(np.diff(sweep.critical_speed) < 0), sweep.critical_speed.tolist()
    for row in sweep.itertuples():
        alone = railss.critical_speed(seed.replace(gamma=row.value))
        assert (row.critical_speed, row.frequency, row.mode) == (
            alone.speed, alone.frequency, alone.mode), f"sweep differs at gamma={row.value}"
    assert result.parameter == "gamma" and result.unit == "-" and not sweep.attrs
    assert list(sweep.columns[6:]) == ["parameter", "unit", "description", "vehicle", "v_min",
                                       "v_max"]
    assert (set(sweep["parameter"]), set(sweep["v_max"])) == ({"gamma"}, {150.0})


def test_sweep_statuses_and_names(seed, capsys):
    result = railss.critical_speed_sweep(seed, ("k_px", "k_py"), [0.0, 1.189e6, 3e6],
                                         v_max=65.0, progress=None)
    sweep = result.to_pandas()
    assert sweep.status.tolist() == ["unstable", "critical", "stable"]
    assert np.isnan(sweep.critical_speed[[0, 2]]).all() and pd.isna(sweep["mode"][2])
    assert result.parameter == "k_px=k_py" and result.v_max == 65.0
    assert capsys.readouterr().err == "", "progress=None must be silent when stderr is no TTY"
    railss.critical_speed_sweep(seed, "gamma", [0.05], progress=True)
    assert "1/1" in capsys.readouterr().err, "progress=True shows a bar wherever stderr goes"
    with pytest.raises(railss.VehicleError, match="did you mean 'gamma'"):
        railss.critical_speed_sweep(seed, "gama", [0.1])


def test_progress_line_on_a_terminal(seed, monkeypatch):
    class Terminal:
        text = ""

        def isatty(self):
            return True

        def write(self, text):
            Terminal.text += text

        def flush(self):
            pass

    monkeypatch.setattr(sys, "stderr", Terminal())
    railss.critical_speed_sweep(seed, "gamma", [0.05, 0.1], progress=None)
    assert "2/2" in Terminal.text and Terminal.text.endswith("\n")


def test_stability_map_matches_single_solves(seed):
    speeds, values = np.linspace(10, 120, 12), np.linspace(0.02, 0.4, 7)
    smap = railss.stability_map(seed, speeds, "gamma", values)
    assert smap.max_real.shape == smap.min_damping.shape == (7, 12)
    for i, value in enumerate(values):
        direct = railss.poles(seed.replace(gamma=value), speeds)
        assert np.allclose(smap.max_real[i], direct.real.max(axis=1), atol=1e-9)
        assert np.allclose(smap.min_damping[i], (-direct.real / np.abs(direct)).min(axis=1))
        assert np.array_equal(smap.unstable[i],
                              [unstable(seed.replace(gamma=value), v) for v in speeds])
        # The grid's first unstable speed lies past the refined critical speed.
        critical = railss.critical_speed(seed.replace(gamma=value), v_max=120.0)
        first = speeds[np.argmax(smap.unstable[i])]
        assert speeds[np.argmax(smap.unstable[i]) - 1] < critical.speed <= first
    frame = smap.to_pandas()
    assert len(frame) == 84 and {"value", "speed", "max_real", "min_damping"} <= set(frame)
    assert set(frame["parameter"]) == {"gamma"} and set(frame["vehicle"]) == {"seed"}
    pd.testing.assert_frame_equal(smap.to_frame(), frame)



def test_stability_map_over_values_that_change_the_number_of_states(seed):
    # finite k_yd: the Maxwell yaw dampers add their strokes to the states; inf: rigid
    # mountings, no strokes. One batch per number of states, each value as if alone.
    vehicle = yaw_damped(seed)
    speeds, values = np.linspace(20, 140, 9), [1e6, 1e7, math.inf]
    sizes = {railss.linear_model(vehicle.replace(k_yd=k)).state_matrices[0].shape[0]
             for k in values}
    assert len(sizes) == 2
    smap = railss.stability_map(vehicle, speeds, "k_yd", values)
    assert smap.growth.shape == (3, 9)
    for i, value in enumerate(values):
        single = vehicle.replace(k_yd=value)
        rate = railss.growth_rate(single, speeds)
        np.testing.assert_array_equal(smap.unstable[i], rate > 0)
        alone = railss.stability_map(vehicle, speeds, "k_yd", [value])
        np.testing.assert_array_equal(smap.growth[i], alone.growth[0])
        direct = railss.poles(single, speeds)
        np.testing.assert_allclose(smap.max_real[i], direct.real.max(axis=1), atol=1e-9)
        np.testing.assert_allclose(smap.min_damping[i],
                                   (-direct.real / np.abs(direct)).min(axis=1), atol=1e-12)
    assert smap.unstable.any() and not smap.unstable.all()

# -- solving for a parameter ------------------------------------------------------------------
def test_solve_parameter_rederives_the_seed_calibration(seed):
    value = railss.solve_parameter(seed, ("k_px", "k_py"), 61.0, (3e5, 3e6))
    assert f"{value:.4g}" == "1.189e+06", value
    result = railss.critical_speed(seed.replace(k_px=value, k_py=value))
    assert result.speed == pytest.approx(61.0, abs=result.tol), "no round trip to the target"


def test_solve_parameter_round_trips_on_conicity(seed):
    value = railss.solve_parameter(seed, "gamma", critical_speed=45.0, bracket=(0.03, 0.2))
    assert railss.critical_speed(seed.replace(gamma=value)).speed == pytest.approx(45.0, abs=1e-3)


def test_solve_parameter_default_bracket(seed):
    value = railss.solve_parameter(seed, "k_px", critical_speed=70.0)  # k_px / 10 .. k_px * 10
    assert seed.k_px / 10 < value < seed.k_px * 10
    assert railss.critical_speed(seed.replace(k_px=value)).speed == pytest.approx(70.0, abs=1e-3)
    with pytest.raises(ValueError, match=r"c_px is 0 \[N s/m\]: give a bracket"):
        railss.solve_parameter(seed, "c_px", critical_speed=70.0)


def test_solve_parameter_out_of_reach(seed):
    with pytest.raises(ValueError, match="target out of reach.*200 m/s.*between 0.02 and 0.4"):
        railss.solve_parameter(seed, "gamma", critical_speed=200.0, bracket=(0.02, 0.4))
    with pytest.raises(railss.VehicleError, match="did you mean 'k_px'"):
        railss.solve_parameter(seed, "k_pxx", critical_speed=60.0, bracket=(1e5, 1e6))


# -- sensitivity ------------------------------------------------------------------------------
def test_sensitivity_table(seed):
    result = railss.sensitivity(seed, ["gamma", "r0", "chi_s", "m_c"])
    table = result.to_pandas()
    assert list(table.parameter[:2]) in (["gamma", "r0"], ["r0", "gamma"])
    assert table.sensitivity.abs().is_monotonic_decreasing
    s = dict(zip(table.parameter, table.sensitivity))
    assert -0.7 < s["gamma"] < -0.4, "critical speed should go roughly as 1/sqrt(conicity)"
    assert s["r0"] + s["gamma"] == pytest.approx(s["chi_s"], abs=1e-3)
    assert result.base_critical_speed == pytest.approx(61.0, abs=0.05)
    assert (result.vehicle, result.rel_step) == ("seed", 0.01)
    assert set(table["base_critical_speed"]) == {result.base_critical_speed}


def test_sensitivity_defaults_and_errors(seed):
    # Every non-zero parameter: 63 critical speeds, so the fast grid method (the default list
    # of parameters is what is tested here, not the method).
    table = railss.sensitivity(seed, rel_step=0.02, method="grid").to_pandas()
    assert isinstance(table, pd.DataFrame) and set(table["rel_step"]) == {0.02}
    assert "c_px" not in set(table.parameter) and "gamma" in set(table.parameter)
    assert len(table) == sum(1 for value in seed.parameters().values()
                             if value != 0 and math.isfinite(value))
    with pytest.raises(ValueError, match="c_px are zero"):
        railss.sensitivity(seed, ["c_px"])
    with pytest.raises(ValueError, match="no critical speed in the range"):
        railss.sensitivity(seed, ["gamma"], v_max=50.0)


# -- vehicles with yaw dampers in series with a stiffness (internal states) ------------------
def yaw_damped(vehicle, **changes):
    return vehicle.replace(**{"c_yd": 2.5e5, "d_yd": 1.3, "k_yd": 6e6, **changes})


def test_an_overdamped_maxwell_body_has_a_stroke_mode_and_a_body_mode(seed):
    """One body (bogie 1, nothing else on it) on two stiff Maxwell yaw dampers: the roots of
    I c s^2 + I k s + 2 k c d^2 (tests/model_test.py) are real, the fast one ~ -k/c where the
    damper stroke relaxes with the body nearly still, the slow one ~ -2 c d^2 / I where the
    body's yaw creeps against the damper with the mountings nearly rigid."""
    zero = dict.fromkeys(("k_px", "k_py", "k_pz", "c_px", "c_py", "c_pz", "k_sx", "k_sy",
                          "k_sz", "c_sx", "c_sy", "c_sz"), 0.0)
    c, k, d = 1e5, 1e8, 1.0
    body = seed.replace(layout="bogie", c_yd=c, k_yd=k, d_yd=d, **zero)
    table = railss.modes(body, 10.0).to_pandas()
    fast, slow = sorted(np.roots([seed.I_bz * c, seed.I_bz * k, 2 * k * c * d ** 2]).real)
    labels = {round(p.real, 3): label for p, label in zip(table.pole, table.label)}
    assert labels[round(fast, 3)] == "yaw damper stroke (internal state, aperiodic)"
    assert labels[round(slow, 3)] == "bogie yaw (aperiodic)"
    assert sum("yaw damper" in label for label in table.label) == 1


@pytest.mark.parametrize("layout, internal", [("vehicle", 2), ("bogie", 1), ("wheelset", 0)])
def test_every_consumer_takes_the_internal_states(seed, layout, internal):
    vehicle = yaw_damped(seed, layout=layout)
    n_states = {"vehicle": 34, "bogie": 14, "wheelset": 4}[layout] + internal
    sys = railss.state_space(vehicle, 40.0)
    assert sys.nstates == n_states
    assert [s for s in sys.state_labels if s.startswith("u_yd")] == [
        f"u_yd{j}" for j in range(1, internal + 1)]
    assert railss.poles(vehicle, [30.0, 40.0]).shape == (2, n_states)
    assert np.allclose(np.sort_complex(railss.poles(vehicle, 40.0)),
                       np.sort_complex(control.poles(sys)), rtol=1e-8, atol=1e-8)
    locus = railss.pole_locus(vehicle, np.linspace(5.0, 150.0, 30))
    assert locus.poles.shape == (30, n_states)
    table = railss.modes(vehicle, 40.0)
    assert sum("yaw damper" in label for label in table["label"]) == internal
    result = railss.critical_speed(vehicle, v_max=300.0)
    assert result.status == "critical"
    # the yaw dampers stabilise: the same vehicle without them is critical lower
    if internal:
        assert result.speed > railss.critical_speed(seed.replace(layout=layout)).speed + 5


def test_internal_modes_are_labelled_by_the_energy_in_the_series_springs(seed):
    vehicle = yaw_damped(seed)
    model = railss.linear_model(vehicle)
    values, vectors = np.linalg.eig(model.state_matrix(40.0))
    n = len(model.coordinates)
    d, k = vehicle.d_yd, vehicle.k_yd
    i = {c: j for j, c in enumerate(model.coordinates)}
    for s, x in zip(values, vectors.T):
        theta = x[i["psi_c"]] - np.array([x[i["psi_b1"]], x[i["psi_b2"]]])
        springs = np.sum(k * np.abs(d * theta - x[2 * n:]) ** 2)  # two elements per bogie
        kinetic = 0.5 * abs(s) ** 2 * np.sum(np.diag(model.M) * np.abs(x[:n]) ** 2)
        label = eigenpair_label(model, values, vectors, int(np.flatnonzero(
            values == s)[0]))
        stroke = np.sum(k * np.abs(x[2 * n:]) ** 2)
        assert ("yaw damper" in label) == (springs > kinetic and springs > 1e-6 * stroke)


def test_sensitivity_shows_the_new_elements_when_fitted(seed):
    fitted = yaw_damped(railss.load_vehicle("manchester"), k_arb=1.5e6, layout="bogie")
    table = railss.sensitivity(fitted, rel_step=0.02).to_pandas()
    assert {"c_yd", "d_yd", "k_yd", "k_arb", "c_gpsi"} <= set(table.parameter)
    assert table.set_index("parameter").loc["c_yd", "unit"] == "N s/m"
    pure = railss.sensitivity(fitted.replace(k_yd=math.inf), ["c_yd", "d_yd"])
    assert (pure["sensitivity"] > 0).all()  # more yaw damping, later hunting
    with pytest.raises(ValueError, match="k_yd are zero or infinite"):
        railss.sensitivity(fitted.replace(k_yd=math.inf), ["k_yd"])


# -- exact crossings --------------------------------------------------------------------------
def unstable_count(vehicle, v):
    """Number of unstable poles at v by the documented test, with numpy's eigvals."""
    matrix = railss.linear_model(vehicle).state_matrix(v)
    values = np.linalg.eigvals(matrix)
    floor = FLOOR * np.sqrt(np.finfo(float).eps * np.linalg.norm(matrix, 1))
    return int(np.sum((values.real > RTOL * np.abs(values)) & (np.abs(values) > floor)))


@pytest.mark.parametrize("n", [2, 3, 6, 11])
def test_bialternate_product_has_the_pair_sums_as_eigenvalues(n):
    # The defining property of 2A (.) I (Govaerts 2000): eigenvalues lambda_i + lambda_j, i < j.
    from scipy.optimize import linear_sum_assignment
    from railss.stability.crossings import bialternate
    a = np.random.default_rng(n).standard_normal((n, n))
    values = np.linalg.eigvals(a)
    i, j = np.triu_indices(n, 1)
    expected = values[i] + values[j]
    got = np.linalg.eigvals(bialternate(a))
    assert got.shape == expected.shape == (n * (n - 1) // 2,)
    rows, cols = linear_sum_assignment(np.abs(expected[:, None] - got[None, :]))
    assert np.abs(expected[rows] - got[cols]).max() < 1e-12 * np.abs(values).max() * n


def test_printed_intervals_do_not_depend_on_the_range():
    results = [railss.critical_speed("seed-printed", v_max=v_max, method="exact")
               for v_max in (150.0, 300.0, 400.0)]
    first = results[0].intervals
    assert len(first) == 2 and first[0][0] == 1.0
    for result in results:
        assert result.method == "exact" and result.status == "unstable"
        assert len(result.intervals) == 2
        assert result.intervals[0] == pytest.approx(first[0], abs=1e-8)
        assert result.intervals[1][0] == pytest.approx(first[1][0], abs=1e-8)
        assert result.intervals[1][1] == result.v_max
    (_, up), (down, _) = first
    assert 6.4 < up < 6.6 and 7.8 < down < 8.0, "the stable window near 6.5-7.9 m/s"
    assert not unstable("seed-printed", 0.5 * (up + down))
    # The grid search of the same wide range steps over the window, and says it is a search.
    grid = railss.critical_speed("seed-printed", v_max=300.0, method="grid", n_grid=24)
    assert grid.intervals == ((1.0, 300.0),) and "grid search" in str(grid)


@pytest.mark.parametrize("vehicle, v_max", [("seed", 400.0), ("seed-printed", 400.0)])
def test_each_crossing_is_on_the_axis_and_changes_the_unstable_count(vehicle, v_max):
    table = railss.hopf_crossings(vehicle, 1.0, v_max).to_pandas()
    assert list(table.columns[:4]) == ["speed", "frequency", "direction", "mode"]
    assert len(table) >= 5 and table.speed.is_monotonic_increasing
    model = railss.linear_model(vehicle)
    gaps = np.diff(np.concatenate([[0.0], table.speed, [np.inf]]))
    for k, row in enumerate(table.itertuples()):
        values = np.linalg.eigvals(model.state_matrix(row.speed))
        nearest = values[np.argmin(np.abs(values - row.pole))]
        assert abs(nearest.real) <= 1e-8 * abs(nearest), f"no pole on the axis at {row.speed}"
        assert abs(nearest.imag) / (2 * math.pi) == pytest.approx(row.frequency, rel=1e-6)
        # Far enough for the pole to leave the band |Re s| <= RTOL |s|, before the next one.
        step = min(1e-3 * row.speed, 0.25 * gaps[k], 0.25 * gaps[k + 1])
        assert abs(row.rate) * step > 10 * RTOL * abs(row.pole)
        change = unstable_count(vehicle, row.speed + step) - unstable_count(
            vehicle, row.speed - step)
        assert change == 2 * row.direction, f"count changes by {change} at {row.speed}"
        assert row.kind == "hopf" and np.sign(row.rate) == row.direction


def test_no_crossing_gives_an_empty_table_and_stable(seed):
    table = railss.hopf_crossings(seed, 1.0, 55.0)
    frame = table.to_pandas()
    assert len(table) == 0 and list(frame.columns[:4]) == ["speed", "frequency", "direction",
                                                           "mode"]
    assert set(frame.columns) >= {"vehicle", "v_min", "v_max", "method", "n_solves"}
    result = railss.critical_speed(seed, v_max=55.0, method="exact")
    assert (result.status, result.intervals, result.method) == ("stable", (), "exact")
    assert len(result.crossings) == 0


def test_exact_and_grid_agree_on_the_seed(seed):
    exact = railss.critical_speed(seed, method="exact")
    grid = railss.critical_speed(seed, method="grid", tol=1e-6)
    assert exact.speed == pytest.approx(grid.speed, abs=1e-6)
    assert (exact.mode, exact.frequency) == (grid.mode, pytest.approx(grid.frequency, rel=1e-6))
    assert railss.critical_speed(seed).method == "exact", "34 states: exact by default"
    first = exact.crossings.to_pandas().iloc[0]
    assert (first.speed, first.direction, first["mode"]) == (exact.speed, 1, exact.mode)


def test_newton_agrees_with_bisection_in_few_solves(seed):
    from scipy import optimize
    model = railss.linear_model(seed)
    root = optimize.brentq(lambda v: np.linalg.eigvals(model.state_matrix(v)).real.max(),
                           55.0, 65.0, xtol=1e-10)
    result = railss.critical_speed(seed, tol=1e-6, method="grid")
    assert result.speed == pytest.approx(root, abs=1e-6)
    assert result.n_solves <= 12, f"{result.n_solves} eigenvalue solves"
    # Bisection alone on the same grid needs about log2(21 m/s / 1e-6 m/s) = 25 more.
    assert railss.critical_speed(seed, tol=1e-6).speed == pytest.approx(root, abs=1e-6)


def test_a_missed_crossing_is_reported(seed, monkeypatch):
    # The certificate: the unstable counts between crossings must follow from the directions.
    from railss.stability import crossings
    real_candidates = crossings.candidates
    monkeypatch.setattr(crossings, "candidates",
                        lambda *args: tuple(mu[:-1] for mu in real_candidates(*args)))
    with pytest.warns(RuntimeWarning, match="a crossing may be missing"):
        railss.critical_speed(seed, method="exact")


def test_real_crossing_from_the_determinant_pencil():
    # A(mu) = diag(mu - 1/2, -1, ...): one real pole passes zero at mu = 1/2 (v = 2 m/s); det
    # A is linear in mu, the bialternate pencil has no zero-sum pair in the range.
    from railss.stability import crossings
    a0 = np.diag([-0.5, -1.0, -2.0])
    a1 = np.diag([1.0, 0.0, 0.0])
    pencil = crossings.reduce(a0, a1, 0.3)
    hopf, real = crossings.candidates(pencil, 0.1, 1.0, lambda mu: 1e-6)
    assert hopf.size == 0 and real == pytest.approx([0.5], rel=1e-12)


def test_critical_speed_result_to_json_and_bad_method(seed):
    import json
    data = railss.critical_speed(seed).to_dict()
    assert json.loads(json.dumps(data))["crossings"][0]["direction"] == 1
    with pytest.raises(ValueError, match="method must be 'exact', 'grid' or 'auto'"):
        railss.critical_speed(seed, method="fast")
    with pytest.raises(ValueError, match="need v_min < v_max"):
        railss.hopf_crossings(seed, 10.0, 5.0)


def test_exact_crossings_for_any_state_count(seed):
    # First-order states (yaw dampers) make n odd or larger: one decoupled stable state,
    # relaxing at 5 1/s, leaves every crossing where it was.
    from types import SimpleNamespace
    from railss.stability.crossings import exact_crossings
    model = railss.linear_model(seed)
    a0, a1, b = model.state_matrices
    big0, big1 = np.zeros((35, 35)), np.zeros((35, 35))
    big0[:34, :34], big1[:34, :34], big0[34, 34] = a0, a1, -5.0
    padded = SimpleNamespace(state_matrices=(big0, big1, np.zeros((35, b.shape[1]))),
                             state_matrix=lambda v: big0 + big1 / np.asarray(v)[..., None, None],
                             coordinates=model.coordinates, M=model.M, internal=())
    rows, _ = exact_crossings(padded, 1.0, 150.0)
    expected = railss.hopf_crossings(seed, 1.0, 150.0)
    assert [row["speed"] for row in rows] == pytest.approx(expected["speed"].tolist(), rel=1e-10)
    assert [row["mode"] for row in rows] == expected["mode"].tolist()


def test_hopf_crossings_default_range_and_the_result_row(seed):
    # hopf_crossings reads the range from railss.defaults, as critical_speed does.
    table = railss.hopf_crossings(seed)
    assert (table.v_min, table.v_max) == (railss.defaults["critical_speed.v_min"],
                                          railss.defaults["critical_speed.v_max"])
    assert (table.vehicle, table.method, table.n_grid) == ("seed", "exact", None)
    assert table["speed"].tolist() == railss.hopf_crossings(seed, 1.0, 150.0)["speed"].tolist()
    row = railss.critical_speed(seed).to_row()
    assert list(row) == ["critical_speed", "frequency", "wavelength", "mode", "status"]
    assert row["critical_speed"] == pytest.approx(61.0, abs=0.1)
    stable = railss.critical_speed(seed, v_max=50.0).to_row()
    assert stable["status"] == "stable" and math.isnan(stable["critical_speed"])
    assert railss.critical_speed(seed, v_max=50.0).to_row(missing=None)["wavelength"] is None


# -- the result convention: context as attributes, to_pandas() stands alone ------------------
def _results():
    """One of each stability result, with the context columns its to_pandas() must have."""
    conicity = pd.DataFrame({"amplitude": [1e-3, 2e-3, 3e-3], "conicity": [0.05, np.nan, 0.2],
                             "wheel": "S1002", "rail": "60E1"})
    return {
        "modes": (lambda: railss.modes("seed", 61.0), ("vehicle", "speed")),
        "crossings": (lambda: railss.hopf_crossings("seed", 1.0, 150.0),
                      ("vehicle", "v_min", "v_max", "method", "n_solves", "n_grid")),
        "critical": (lambda: railss.critical_speed("seed", method="grid"),
                     ("vehicle", "v_min", "v_max", "method", "tol", "n_solves", "n_grid")),
        "sweep": (lambda: railss.critical_speed_sweep("seed", "gamma", [0.04, 0.1]),
                  ("parameter", "unit", "description", "vehicle", "v_min", "v_max")),
        "sensitivity": (lambda: railss.sensitivity("seed", ["gamma", "m_w"]),
                        ("vehicle", "base_critical_speed", "rel_step")),
        "amplitude": (lambda: railss.critical_speed_amplitude("seed", conicity),
                      ("vehicle", "v_min", "v_max", "wheel", "rail")),
        "locus": (lambda: railss.pole_locus("seed", np.linspace(40.0, 80.0, 5)), ("vehicle",)),
        "map": (lambda: railss.stability_map("seed", [40.0, 80.0], "gamma", [0.04, 0.1]),
                ("vehicle", "parameter", "unit", "description")),
    }


@pytest.mark.parametrize("name", list(_results()))
def test_every_result_to_pandas_stands_alone(name):
    make, context = _results()[name]
    result = make()
    frame = result.to_pandas()
    assert isinstance(frame, pd.DataFrame) and frame.attrs == {}, "no DataFrame.attrs"
    assert len(frame) > 0
    for key in context:
        expected = getattr(result, key)
        values = frame[key].tolist()
        assert all(v == expected or (v is None and expected is None) for v in values), (
            f"{name}: column {key} {values[:3]} is not the attribute {expected!r}")
    frame["added"] = 1  # a new DataFrame each time: the result does not change with it
    assert "added" not in result.to_pandas()
    if not isinstance(result, (railss.CriticalSpeed, railss.PoleLocus, railss.StabilityMap)):
        column = frame.columns[1]
        assert len(result) == len(frame)
        pd.testing.assert_series_equal(result[column], result.to_pandas()[column])
        with pytest.raises(AttributeError):
            result.loc  # noqa: B018 - column access and len only, nothing else DataFrame-like


def test_context_attributes_of_the_results(seed):
    grid = railss.critical_speed(seed, method="grid", n_grid=12)
    assert (grid.vehicle, grid.n_grid, grid.crossings.n_grid) == ("seed", 12, 12)
    assert grid.crossings.method == "grid" and grid.crossings.v_max == grid.v_max
    exact = railss.critical_speed(seed)
    assert exact.n_grid == 0 and exact.crossings.n_grid is None
    row = exact.to_pandas()
    assert row.shape[0] == 1 and row["critical_speed"][0] == exact.speed
    assert list(row.columns[:5]) == list(exact.to_row())
    amplitude = railss.critical_speed_amplitude(seed, pd.DataFrame(
        {"amplitude": [1e-3], "conicity": [0.1]}))
    assert (amplitude.wheel, amplitude.rail, amplitude.UNITS["amplitude"]) == (None, None, "m")
    sweep = railss.critical_speed_sweep(seed, "gamma", [])
    assert len(sweep) == 0 and (sweep.v_min, sweep.v_max) == (None, None)
