"""Tests of railss.response_plot: the figures draw the API's numbers, with units and labels."""

import matplotlib.pyplot as plt
import numpy as np
import pytest

import railss
from railss import response, response_plot, track


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def test_track_bode_plot_draws_the_frequency_response_in_hz():
    omega = 2 * np.pi * np.geomspace(0.5, 20.0, 50)
    fig = response_plot.track_bode_plot("seed", [30.0, 50.0], omega=omega)
    gains = fig.axes[0:6:2]  # one row per output: gain, phase
    assert len(fig.axes) >= 6, "three gain and three phase axes"
    line = gains[0].lines[1]  # 50 m/s, y_w1
    expected = np.abs(response.frequency_response("seed", 50.0, omega, outputs=["y_w1"])
                      .frdata[0, 0])
    np.testing.assert_allclose(line.get_xdata(), omega / (2 * np.pi), err_msg="x not in Hz")
    np.testing.assert_allclose(line.get_ydata(), expected, err_msg="gain is not |H|")
    assert [t.get_text() for t in gains[0].get_legend().get_texts()] == ["30 m/s", "50 m/s"]
    assert gains[1].get_ylabel() == "gain [rad per m]", gains[1].get_ylabel()
    assert gains[2].get_ylabel() == "gain [m/s^2 per m]", gains[2].get_ylabel()
    assert fig.axes[5].get_xlabel() == "frequency [Hz]", fig.axes[5].get_xlabel()
    tops = [a.get_xlabel() for a in gains[0].child_axes]
    assert tops == ["wavelength at 30 m/s [m]", "wavelength at 50 m/s [m]"], tops


def test_track_bode_plot_draws_into_given_axes():
    fig, ax = plt.subplots(2, 3)
    out = response_plot.track_bode_plot("seed", 40.0, outputs=railss.response.CARBODY_OUTPUTS,
                                        omega=np.logspace(0, 2, 20), ax=ax)
    assert out is fig and ax[0, 2].get_title().startswith("carbody lateral acceleration"), (
        ax[0, 2].get_title())


def test_track_bode_plot_draws_precomputed_responses_as_it_computes_them():
    """Compute-then-plot: the responses of frequency_response, with their speeds, give the
    same lines (gain and phase) as the vehicle and speeds."""
    omega = 2 * np.pi * np.geomspace(0.5, 20.0, 80)
    responses = [response.frequency_response("seed", v, omega, outputs=list(
        railss.response.WHEELSET_OUTPUTS)) for v in (30.0, 50.0)]
    given = response_plot.track_bode_plot(responses, [30.0, 50.0])
    computed = response_plot.track_bode_plot("seed", [30.0, 50.0], omega=omega)
    for ours, theirs in zip(given.axes[:6], computed.axes[:6]):
        assert len(ours.lines) == len(theirs.lines) == 2, (len(ours.lines), len(theirs.lines))
        for a, b in zip(ours.lines, theirs.lines):
            np.testing.assert_array_equal(a.get_ydata(), b.get_ydata(),
                                          err_msg=f"{ours.get_ylabel()}: lines differ")
    assert [a.get_title() for a in given.axes[:6]] == [a.get_title() for a in computed.axes[:6]]
    one = response_plot.track_bode_plot(responses[1], 50.0, outputs=["psi_w1"])
    np.testing.assert_array_equal(one.axes[0].lines[0].get_ydata(),
                                  computed.axes[2].lines[1].get_ydata(),
                                  err_msg="one response, one output chosen")


def test_bode_gain_phase_is_the_gain_and_the_unwrapped_phase():
    omega = 2 * np.pi * np.geomspace(0.1, 50.0, 2400)
    frd = response.frequency_response("seed", 50.0, omega, outputs=["y_w1", "psi_c"])
    gain, phase = response_plot.bode_gain_phase(frd)
    np.testing.assert_array_equal(gain, np.abs(frd.frdata[:, 0, :]), err_msg="gain != |H|")
    np.testing.assert_allclose(np.exp(1j * np.radians(phase)),
                               frd.frdata[:, 0, :] / np.abs(frd.frdata[:, 0, :]), atol=1e-12,
                               err_msg="phase is not the angle of H")
    assert np.abs(np.diff(phase, axis=1)).max() < 180, "phase not unwrapped"
    assert phase[0, -1] < -180, f"y_w1 phase at 50 Hz: {phase[0, -1]} deg (delays lag)"


@pytest.mark.parametrize("call, message", [
    (lambda r: response_plot.track_bode_plot(r, [30.0]), r"2 responses for 1 speeds"),
    (lambda r: response_plot.track_bode_plot(r, [30.0, 50.0], omega=[1.0, 2.0]),
     r"omega is the responses' own"),
    (lambda r: response_plot.track_bode_plot(r, [30.0, 50.0], outputs=["y_c"]),
     r"outputs \['y_c'\] are not in the responses"),
    (lambda r: response_plot.track_bode_plot([r[0], r[0][[0], :]], [30.0, 50.0]),
     r"the responses must have the same outputs and frequencies"),
])
def test_track_bode_plot_refuses_responses_that_do_not_fit(call, message):
    omega = np.logspace(0, 2, 20)
    responses = [response.frequency_response("seed", v, omega, outputs=["y_w1", "psi_w1"])
                 for v in (30.0, 50.0)]
    with pytest.raises(ValueError, match=f"track_bode_plot: {message}"):
        call(responses)
    with pytest.raises(ValueError, match="has 4 inputs; use frequency_response"):
        response_plot.track_bode_plot(
            response.frequency_response("seed", 30.0, omega, track=False), 30.0)


def test_time_response_plot_draws_simulated_outputs():
    data = response.simulate("seed", 50.0, track.periodic_profile(1e-3, 20.0), 0.5,
                             outputs=["y_w1_ddot", "psi_c_ddot"])
    fig = response_plot.time_response_plot(data)
    assert [a.get_ylabel() for a in fig.axes] == ["y_w1_ddot [m/s^2]",
                                                  "psi_c_ddot [rad/s^2]"]
    np.testing.assert_array_equal(fig.axes[1].lines[0].get_ydata(), data.outputs[1])
    assert fig.axes[-1].get_xlabel() == "time [s]"


def test_seed_critical_plot_runs_below_at_and_above_the_critical_speed(tmp_path):
    fig = response_plot.seed_critical_plot(duration=2.0)
    titles = [a.get_title(loc="left") for a in fig.axes]
    assert titles[0].startswith("v = 54.89 m/s: 0.9 x the critical speed 60.99"), titles
    growth = [np.max(np.abs(a.lines[0].get_ydata()[-200:])) for a in fig.axes]
    assert growth[2] > growth[0], f"above critical should grow most: {growth}"
    fig.savefig(tmp_path / "critical.png")
    assert (tmp_path / "critical.png").stat().st_size > 10_000


def test_seed_time_plot_has_the_seeds_four_outputs():
    fig = response_plot.seed_time_plot(duration=0.5)
    assert [a.get_ylabel().split()[0] for a in fig.axes] == [
        "psi_c_ddot", "y_b1_ddot", "y_w1_ddot", "psi_w1_ddot"]


@pytest.mark.parametrize("name, words, unit", [
    ("y_w1_ddot", "wheelset 1 lateral acceleration", "m/s^2"),
    ("psi_c", "carbody yaw", "rad"),
    ("phi_b2_dot", "bogie 2 roll rate", "rad/s"),
])
def test_output_descriptions(name, words, unit):
    assert response_plot.describe_output(name) == words
    assert response_plot.output_unit(name) == unit
    assert name in railss.state_space("seed", 10.0).output_labels


def test_bode_phase_is_wrapped_gain_readable_and_every_speed_has_its_wavelength_axis():
    """Issue 16, item 17: on main the carbody's phase was unwrapped to -2500 degrees, its gain
    axis spanned ten decades of the wheelbase filter's notches, and only the first two of
    three speeds had a wavelength axis."""
    speeds = [36.6, 48.8, 54.9]
    fig = response_plot.track_bode_plot("seed", speeds, outputs=railss.response.CARBODY_OUTPUTS)
    gains = [a for a in fig.axes if a.get_ylabel().startswith("gain")]
    phases = [a for a in fig.axes if a.get_ylabel() == "phase [deg]"]
    assert len(gains) == len(phases) == 3
    for axis in phases:
        assert len(axis.lines) == 3
        for line in axis.lines:
            y = np.asarray(line.get_ydata(), float)
            assert np.isfinite(y).sum() > 0.9 * y.size
            assert np.nanmin(y) >= -180.0 and np.nanmax(y) <= 180.0, axis.get_title()
        assert axis.get_ylim() == (-180.0, 180.0)
    for axis in gains:
        low, high = axis.get_ylim()
        assert np.log10(high / low) <= response_plot.GAIN_DECADES + 0.5, axis.get_ylabel()
        assert high >= max(np.nanmax(line.get_ydata()) for line in axis.lines)
    tops = sorted(child.get_xlabel() for child in gains[0].child_axes)
    assert tops == sorted(f"wavelength at {v:g} m/s [m]" for v in speeds), tops
    # The text at page width: a figure no wider than a page's figure, no text below 7 pt.
    assert fig.get_figwidth() <= 9.5
    fig.canvas.draw()
    for axis in gains[0].child_axes + [gains[0]]:
        for text in axis.get_xticklabels() + [axis.xaxis.label, axis.title]:
            if text.get_text():
                assert text.get_fontsize() >= 7, text.get_text()
    # The wrapped phase is the unwrapped one modulo 360 degrees.
    frd = response.frequency_response("seed", 54.9, 2 * np.pi * np.geomspace(0.1, 50.0, 600),
                                      outputs=list(railss.response.CARBODY_OUTPUTS))
    unwrapped = response_plot.bode_gain_phase(frd)[1][0]
    drawn = np.asarray(phases[0].lines[2].get_ydata(), float)
    ok = np.isfinite(drawn)
    np.testing.assert_allclose(np.cos(np.radians(drawn[ok])), np.cos(np.radians(unwrapped[ok])),
                               atol=1e-9)


def test_time_response_plot_draws_the_flange_clearance_on_wheelset_displacements():
    """Issue 16, item 18: the pair's flange clearance where it is known, else a typical one
    labelled as such; only on a wheelset's lateral displacement."""
    import types

    import control
    time = np.linspace(0.0, 1.0, 11)
    data = control.TimeResponseData(time, np.vstack([0.01 * np.sin(time), 0.002 * time,
                                                     np.cos(time)]),
                                    output_labels=["y_w1", "psi_w1", "y_w1_ddot"],
                                    issiso=False, sysname="seed")
    pair = types.SimpleNamespace(y_flange=(-6.5e-3, 7.25e-3))  # a ContactGeometry's field
    for flange, expected, words in ((pair, [-6.5e-3, 7.25e-3], "wheel/rail pair"),
                                    ((-5e-3, 5e-3), [-5e-3, 5e-3], "wheel/rail pair"),
                                    (None, [-7e-3, 7e-3], "typical flange clearance")):
        fig = response_plot.time_response_plot(data, flange=flange)
        drawn = [sorted(line.get_ydata()[0] for line in axis.lines if line.get_gid() == "flange")
                 for axis in fig.axes]
        assert drawn[0] == pytest.approx(expected) and drawn[1:] == [[], []]
        assert words in fig.axes[0].get_legend().get_texts()[0].get_text()
    fig = response_plot.time_response_plot(data, flange=False)
    assert not [line for line in fig.axes[0].lines if line.get_gid() == "flange"]
