"""The study: its numbers are the API's, for the seed and for a user's TOML file; its speed
policy decides stability at each speed from that speed's own poles; its defaults are
railss.config's.

Each study is reduced (few speeds and conicities, a few sensitivity parameters, a coarse
frequency grid): the numbers agree with the API whatever the grid, and small grids keep the
suite fast.
"""

import re

import matplotlib.pyplot
import numpy as np
import pandas as pd
import pytest

import railss
from railss import config
from railss.study import StabilityStudy, conicity_grid, speed_grid

#: A reduced study: a few speeds and conicities, one Bode speed, a stable and a far
#: unstable time speed (200 m/s, beyond the range searched).
SMALL = dict(speeds=speed_grid(20.0, 110.0, 19), conicities=conicity_grid(0.03, 0.3, 4),
             bode_speeds=(40.0,), time_speeds=(50.0, 200.0),
             sensitivity_parameters=("k_px", "c_sy", "gamma"), bode_hz=(0.1, 50.0, 300))


@pytest.fixture(scope="module")
def user_file(tmp_path_factory):
    """A user's own vehicle file: the seed coach stiffer and more conical."""
    vehicle = railss.load_vehicle("seed").replace(
        name="my-coach", gamma=0.08, k_px=2.5e6, k_py=2.0e6, c_sy=40e3, I_cx=53960.0)
    return vehicle.to_toml(tmp_path_factory.mktemp("user") / "my-coach.toml")


@pytest.fixture(scope="module", params=["seed", "user file"])
def studied(request, user_file):
    """(vehicle as given, its results) for the seed and for the user's file."""
    vehicle = "seed" if request.param == "seed" else user_file
    return vehicle, StabilityStudy(vehicle, **SMALL).run(progress=False)


def test_the_numbers_are_the_apis(studied):
    vehicle, results = studied
    lo, hi = SMALL["speeds"][0], SMALL["speeds"][-1]
    expected = railss.critical_speed(vehicle, v_min=lo, v_max=hi)
    assert results.critical_speed == expected and expected.status == "critical"

    sweep = railss.critical_speed_sweep(vehicle, "gamma", SMALL["conicities"], v_min=lo,
                                        v_max=hi)
    pd.testing.assert_frame_equal(results.sweep.to_pandas(), sweep.to_pandas())
    assert (results.sweep.parameter, results.sweep.v_max) == ("gamma", hi)

    np.testing.assert_array_equal(results.locus.poles,
                                  railss.pole_locus(vehicle, SMALL["speeds"]).poles)
    np.testing.assert_array_equal(
        results.stability_map.growth,
        railss.stability_map(vehicle, SMALL["speeds"], "gamma", SMALL["conicities"]).growth)
    table = railss.sensitivity(vehicle, SMALL["sensitivity_parameters"], v_min=lo, v_max=hi)
    pd.testing.assert_frame_equal(results.sensitivity.to_pandas(), table.to_pandas())

    (v,) = SMALL["bode_speeds"]
    ride = results.ride.set_index("speed")
    assert ride.loc[v, "ride_index"] == railss.ride_index(vehicle, v, "fra5")
    vehicle_ = railss.load_vehicle(vehicle)
    assert ride.loc[v, "ride_index_over_bogie"] == railss.ride_index(vehicle, v, "fra5",
                                                                     x=vehicle_.l)
    rms = railss.rms_response(vehicle, v, "fra5", outputs=["y_c_ddot", "y_w1"])
    assert ride.loc[v, "rms_carbody_acceleration"] == rms["y_c_ddot"]

    frd = results.frequency_responses[v]
    omega = 2 * np.pi * np.geomspace(*SMALL["bode_hz"])
    direct = railss.frequency_response(vehicle, v, omega, outputs=["y_w1", "y_c_ddot"])
    labels = list(frd.output_labels)
    np.testing.assert_allclose(frd.frdata[[labels.index("y_w1"), labels.index("y_c_ddot")]],
                               direct.frdata, rtol=1e-12)
    for speed, table in results.modes.items():
        pd.testing.assert_frame_equal(table.to_pandas(), railss.modes(vehicle, speed).to_pandas())


def test_time_responses_are_simulate_and_stop_where_unstable(studied):
    vehicle, results = studied
    profile = railss.random_profile("fra5", seed=config.defaults["study.track_seed"])
    stable = results.time_responses[50.0]
    direct = railss.simulate(vehicle, 50.0, profile, 8.0, outputs=["y_w1", "psi_w1",
                                                                   "y_c_ddot"])
    np.testing.assert_array_equal(stable.outputs, direct.outputs)
    fast = results.time_responses[200.0]
    rate = railss.growth_rate(vehicle, 200.0)
    assert fast.time[-1] == pytest.approx(np.log(100.0) / rate, rel=1e-6)
    assert "200 m/s" in fast.title and "50 m/s" in stable.title  # each knows its speed
    assert "40 m/s" in results.frequency_responses[40.0].title


def test_a_speed_beyond_the_range_is_labelled_from_its_own_poles(studied):
    """200 m/s lies above the 20-110 m/s range searched: the critical speed's intervals say
    nothing there; the label comes from the poles at 200 m/s."""
    vehicle, results = studied
    assert not railss.is_stable(vehicle, 200.0)
    assert results.speed_labels[200.0].endswith("unstable")
    assert results.growth_rate[200.0] == railss.growth_rate(vehicle, 200.0) > 0
    assert results.speed_labels[50.0].endswith(", stable") and results.is_stable(50.0)


def test_growth_rate_agrees_with_the_critical_speed():
    result = railss.critical_speed("seed")
    below, above = result.speed - 2 * result.tol, result.speed + 2 * result.tol
    rates = railss.growth_rate("seed", [below, above])
    assert rates[0] < 0 < rates[1]
    assert railss.is_stable("seed", below) and not railss.is_stable("seed", above)
    np.testing.assert_array_equal(railss.is_stable("seed", [below, above]), [True, False])
    # The largest real part of the poles that are not neutral, nothing shifted.
    poles = railss.poles("seed", above)
    assert rates[1] == poles.real.max()
    with pytest.raises(ValueError, match="speed"):
        railss.growth_rate("seed", 0.0)


def test_default_policy_around_the_critical_speed():
    study = StabilityStudy("seed", speed_grid(20.0, 110.0, 5))
    critical = railss.critical_speed("seed", v_min=20.0, v_max=110.0)
    speeds = [v for v, _ in study.default_mode_speeds(critical)]
    assert speeds == pytest.approx([0.8 * critical.speed, critical.speed,
                                    1.05 * critical.speed])
    assert study.default_bode_speeds(critical) == (30.0, 46.0, 58.0)
    stable = railss.critical_speed("seed", v_min=20.0, v_max=50.0)
    assert stable.status == "stable"
    assert [v for v, _ in StabilityStudy("seed", speed_grid(20.0, 50.0, 5))
            .default_mode_speeds(stable)] == pytest.approx([30.0, 40.0, 50.0])


def test_defaults_come_from_the_config():
    try:
        railss.set_defaults("study", n_speeds=7, gamma_range=(0.05, 0.2), track="fra4")
        study = StabilityStudy("seed")
        assert len(study.speeds) == 7 and study.track == "fra4"
        assert study.conicities[0] == 0.05 and study.conicities[-1] == 0.2
        with pytest.raises(KeyError, match="did you mean 'study.n_speeds'"):
            railss.set_defaults("study", n_speed=3)
    finally:
        railss.reset_defaults()
    assert len(StabilityStudy("seed").speeds) == 150


def test_critical_speed_reads_its_defaults_from_config():
    """critical_speed's left-out arguments are config's values, read at the call."""
    result = railss.critical_speed("seed")
    assert (result.v_min, result.v_max, result.tol, result.method) == (
        config.defaults["critical_speed.v_min"], config.defaults["critical_speed.v_max"],
        config.defaults["critical_speed.tol"], "exact")
    try:
        railss.set_defaults("critical_speed", v_max=50.0, method="grid")
        result = railss.critical_speed("seed")
        assert (result.status, result.v_max, result.method) == ("stable", 50.0, "grid")
        railss.set_defaults("critical_speed", exact_max_states=10, method="auto")
        assert railss.critical_speed("seed").method == "grid"  # 34 states > 10
    finally:
        railss.reset_defaults()


@pytest.mark.parametrize("options, match", [
    (dict(speeds=[50.0, 40.0]), "speeds"), (dict(bode_speeds=[-1.0]), "bode_speeds"),
    (dict(conicities=[-0.1, 0.2]), "conicities"), (dict(duration=0.0), "duration"),
    (dict(track="fra9"), "fra9"), (dict(bode_hz=(0.0, 5.0, 10)), "bode_hz")])
def test_bad_options_are_refused_before_computing(options, match):
    with pytest.raises((ValueError, KeyError), match=match):
        StabilityStudy("seed", **options)
    with pytest.raises(railss.VehicleError):
        StabilityStudy("no-such-coach")


def plotted_context(table):
    """The baseline critical speed [m/s] and the relative step [-] the sensitivity plot of
    ``table`` uses: the step from its legend, the baseline from its first bar, which shows
    ``(critical_speed_minus - base) / base`` in % for the parameter of its tick label."""
    ax = railss.sensitivity_plot(table).axes[0]
    step = float(re.fullmatch(r"parameter -(\S+) %", ax.get_legend_handles_labels()[1][0])[1])
    parameter = ax.get_yticklabels()[0].get_text().split(" (")[0]
    minus = table.set_index("parameter").loc[parameter, "critical_speed_minus"]
    matplotlib.pyplot.close(ax.figure)
    return minus / (1 + ax.patches[0].get_width() / 100), step / 100


def test_a_sweep_and_a_sensitivity_read_back_from_csv_plot_as_they_are(studied, tmp_path):
    _, results = studied
    for table, plot in ((results.sweep, railss.critical_speed_sweep_plot),
                        (results.sensitivity, railss.sensitivity_plot)):
        path = tmp_path / "table.csv"
        table.to_pandas().to_csv(path, index=False)
        back = pd.read_csv(path)
        assert not back.attrs
        figure = plot(back)
        assert figure.axes[0].get_xlabel() and figure.axes[0].get_title()
    back = pd.read_csv(path)  # the sensitivity: its baseline from the column
    base = results.sensitivity.base_critical_speed
    assert plotted_context(back) == pytest.approx((base, 0.01))
    assert plotted_context(back.drop(columns="base_critical_speed")) == pytest.approx(
        (base, 0.01), rel=1e-6)  # the baseline follows from the step and the columns
    with pytest.raises(ValueError, match="base_critical_speed"):
        railss.sensitivity_plot(back.drop(columns=["base_critical_speed", "rel_step"]))
    figure = railss.critical_speed_sweep_plot(pd.DataFrame(results.sweep.to_pandas().to_dict("list")))
    assert figure.axes[0].get_xlabel() == "effective conicity gamma [-]"  # from the columns
