"""Plots of the response to track irregularity: Bode plots over speed, time responses.

Every function takes ``ax=None`` (or the axes to draw in) and returns its matplotlib Figure.
:func:`time_response_plot` draws data a user computed with :func:`railss.simulate`, and
:func:`track_bode_plot` responses computed with :func:`railss.frequency_response` (or computes
them itself from a vehicle and speeds); :func:`seed_time_plot` and :func:`seed_critical_plot` call
:func:`railss.simulate` (and :func:`railss.critical_speed`), nothing else.
"""

import control
import matplotlib
import numpy as np
from matplotlib import pyplot as plt

from .response import CARBODY_OUTPUTS, WHEELSET_OUTPUTS, frequency_response, simulate
from .stability import critical_speed
from .track import periodic_profile

__all__ = ["track_bode_plot", "bode_gain_phase", "wrapped_phase", "flange_clearance", "time_response_plot", "seed_time_plot", "seed_critical_plot",
           "describe_output", "output_unit",
           # the default outputs of track_bode_plot, defined in railss.response since issue 15
           "WHEELSET_OUTPUTS", "CARBODY_OUTPUTS"]

_COORDINATE = {"y": "lateral", "psi": "yaw", "phi": "roll"}
_DERIVATIVE = {"": "", "dot": " rate", "ddot": " acceleration"}


def _split(name):
    parts = name.split("_")
    order = parts.pop() if parts[-1] in ("dot", "ddot") else ""
    return parts[0], parts[1], order


def describe_output(name):
    """Words for an output name: ``"y_w1_ddot"`` -> ``"wheelset 1 lateral acceleration"``."""
    coordinate, body, order = _split(name)
    where = {"c": "carbody", "b": "bogie", "w": "wheelset"}[body[0]]
    if body[1:]:
        where += f" {body[1:]}"
    return f"{where} {_COORDINATE[coordinate]}{_DERIVATIVE[order]}"


def output_unit(name):
    """SI unit of an output: ``"m"``, ``"rad"``, ``"m/s"``, ``"rad/s^2"`` ..."""
    coordinate, _, order = _split(name)
    base = "m" if coordinate == "y" else "rad"
    return base + {"": "", "dot": "/s", "ddot": "/s^2"}[order]


def _axes_grid(ax, rows, cols, size):
    if ax is None:
        fig, ax = plt.subplots(rows, cols, figsize=size, squeeze=False, layout="constrained")
        return fig, ax
    grid = np.asarray(ax, dtype=object)
    if grid.size != rows * cols:
        raise ValueError(f"ax must hold {rows} x {cols} axes for these outputs, got "
                         f"{grid.size}")
    grid = grid.reshape(rows, cols)
    return grid[0, 0].figure, grid


def bode_gain_phase(response):
    """Gain and unwrapped phase of a track frequency response, as the Bode plots draw them.

    Parameters
    ----------
    response : control.FrequencyResponseData
        From :func:`railss.frequency_response` with one input (``track=True``).

    Returns
    -------
    gain, phase : ndarray
        Shape ``(n_outputs, len(omega))``: ``|H|`` [output unit per m of track] and the phase
        [deg], unwrapped along frequency (so the grid must be dense enough for the delays'
        phase ``w tau`` to change by less than pi from point to point).
    """
    data = np.asarray(response.frdata)[:, 0, :]
    return np.abs(data), np.degrees(np.unwrap(np.angle(data), axis=-1))


def wrapped_phase(phase):
    """A phase [deg] wrapped into [-180, 180), NaN where it wraps (so that a line breaks
    there rather than crossing the axes): what the Bode plots draw.

    Parameters
    ----------
    phase : array_like
        Phase [deg] along frequency (last axis), e.g. :func:`bode_gain_phase`'s.

    Returns
    -------
    ndarray
        Same shape as ``phase`` [deg].
    """
    phase = np.asarray(phase, dtype=float)
    wrapped = (phase + 180.0) % 360.0 - 180.0
    jumps = np.abs(np.diff(wrapped, axis=-1)) > 180.0
    wrapped[..., 1:][jumps] = np.nan
    return wrapped


#: Decades of gain shown below the highest gain of a Bode plot's axes: the notches of the
#: wheelbase filter (zeros of the delays) reach far below and would take the axis.
GAIN_DECADES = 4


def track_bode_plot(vehicle, speeds, outputs=None, omega=None, ax=None):
    """Bode plot of the response to the track profile at one or several speeds (docs/model.md
    "Track input").

    Gain and phase of each output per metre of track alignment under the leading wheelset
    (wheelset delays exact), against frequency [Hz]; secondary axes on top give the matching
    track wavelength ``v / f`` [m] at every speed. The gain axis shows the
    :data:`GAIN_DECADES` decades below the highest gain (the notches of the wheelbase filter
    go deeper), the phase is wrapped into +-180 degrees (:func:`wrapped_phase`; the data
    files keep :func:`bode_gain_phase`'s unwrapped phase). Computes with
    :func:`railss.frequency_response`, or draws responses already computed with it
    (python-control's compute-then-plot): ``track_bode_plot([frd_30, frd_50], [30, 50])``.

    Parameters
    ----------
    vehicle : Vehicle or str, or sequence of control.FrequencyResponseData
        A Vehicle, a preset name or a TOML file path; or the track responses of
        :func:`railss.frequency_response` (one input), one per speed, on the same
        frequencies.
    speeds : float or sequence of float
        Forward speeds [m/s], overlaid (those of the responses, when they are given).
    outputs : sequence of str, optional
        Output names (default :data:`railss.response.WHEELSET_OUTPUTS`;
        :data:`railss.response.CARBODY_OUTPUTS` for the
        carbody). With given responses, some of their outputs (default all of them).
    omega : array_like, optional
        Angular frequencies [rad/s]; default 0.1 to 50 Hz. Not with given responses (they
        have their own).
    ax : array of matplotlib Axes, optional
        Shape ``(2, len(outputs))``: gains on the first row, phases on the second (each gain
        axis then gets its wavelength axes). By default a new figure of one row per output,
        gain left and phase right, the wavelength axes above the first row.

    Returns
    -------
    matplotlib.figure.Figure
    """
    speeds = np.atleast_1d(np.asarray(speeds, dtype=float))
    responses = _given_responses(vehicle, speeds, omega)
    if responses is None:
        outputs = list(WHEELSET_OUTPUTS if outputs is None else outputs)
        omega = 2 * np.pi * np.geomspace(0.1, 50.0, 600) if omega is None else np.asarray(omega)
        responses = [frequency_response(vehicle, v, omega, outputs=outputs) for v in speeds]
    else:
        names = list(responses[0].output_labels)
        outputs = names if outputs is None else list(outputs)
        missing = [name for name in outputs if name not in names]
        if missing:
            raise ValueError(f"track_bode_plot: outputs {missing} are not in the responses "
                             f"(they have {names})")
        rows = [names.index(name) for name in outputs]
        responses = [r[rows, :] for r in responses]
        omega = responses[0].omega
    if ax is None:  # one row per output: page-wide text whatever their number
        fig, grid = plt.subplots(len(outputs), 2, squeeze=False, sharex=True, layout="constrained",
                                 figsize=(9.0, 2.3 * len(outputs) + 0.9 + 0.3 * speeds.size))
        ax = grid.T
        scaled = [ax[0, 0], ax[1, 0]]  # the wavelength axes above the first row
        rows_per_output = True
    else:
        fig, ax = _axes_grid(ax, 2, len(outputs), None)
        scaled = list(ax[0])
        rows_per_output = False
    hz = omega / (2 * np.pi)
    highest = np.zeros(len(outputs))
    for v, frd in zip(speeds, responses):
        gains, phases = bode_gain_phase(frd)
        for k, (gain, phase) in enumerate(zip(gains, wrapped_phase(phases))):
            ax[0, k].loglog(hz, gain, label=f"{v:g} m/s")
            ax[1, k].semilogx(hz, phase)
            highest[k] = max(highest[k], float(np.nanmax(gain)))
    for k, name in enumerate(outputs):
        top, bottom = ax[0, k], ax[1, k]
        if highest[k] > 0:
            top.set_ylim(highest[k] * 10.0 ** -GAIN_DECADES, highest[k] * 2.0)
        top.set_ylabel(f"gain [{output_unit(name)} per m]")
        bottom.set_ylabel("phase [deg]")
        bottom.set_ylim(-180.0, 180.0)
        bottom.set_yticks([-180, -90, 0, 90, 180])
        for axis in (top, bottom):
            axis.grid(True, which="both", alpha=0.3)
        bottom.set_xlabel("frequency [Hz]")
        if rows_per_output:
            top.set_xlabel("frequency [Hz]")
        else:  # gains above phases: the frequency axis below the phases only
            top.sharex(bottom)
            top.tick_params(labelbottom=False)
        title = f"{describe_output(name)}, {name} / eta"
        for axis, what in ((top, "gain"), (bottom, "phase")):
            if axis in scaled:
                for j, v in enumerate(speeds):
                    _wavelength_axis(axis, v, offset=j)
            axis.set_title(f"{title}: {what}", fontsize="medium",
                           **(_above_wavelength_axes(speeds.size) if axis in scaled else {}))
    if rows_per_output:  # the frequency labels on the last row only
        for k in range(len(outputs) - 1):
            for axis in ax[:, k]:
                axis.set_xlabel("")
                axis.tick_params(labelbottom=False)
    ax[0, 0].legend(title="speed", fontsize="small")
    return fig


def _given_responses(first, speeds, omega):
    """The responses passed to :func:`track_bode_plot` in place of a vehicle, checked; or
    None when ``first`` is a vehicle."""
    if isinstance(first, control.FrequencyResponseData):
        first = [first]
    if not (isinstance(first, (list, tuple))
            and all(isinstance(r, control.FrequencyResponseData) for r in first)):
        return None
    responses = list(first)
    if not responses or len(responses) != speeds.size:
        raise ValueError(f"track_bode_plot: {len(responses)} responses for {speeds.size} "
                         f"speeds; give one speed [m/s] per response")
    if omega is not None:
        raise ValueError("track_bode_plot: omega is the responses' own; leave it out")
    for r in responses:
        if r.ninputs != 1:
            raise ValueError(f"track_bode_plot: a response has {r.ninputs} inputs; use "
                             "frequency_response(..., track=True), the single input eta")
        if (list(r.output_labels) != list(responses[0].output_labels)
                or not np.array_equal(r.omega, responses[0].omega)):
            raise ValueError("track_bode_plot: the responses must have the same outputs and "
                             "frequencies")
    return responses


def _above_wavelength_axes(count):
    """``set_title`` arguments that put a title above ``count`` wavelength axes.

    By hand, from the rcParams, rather than matplotlib's automatic placement: that measures
    every stacked axis again at each draw, and was most of the Bode figures' render time. The
    height above the highest spine [pt]: its ticks, tick labels ("small" mathtext, 1.3 em),
    its label (1.2 em), then the title's own pad.
    """
    if not count:
        return {}
    rc = plt.rcParams
    small = matplotlib.font_manager.FontProperties(size="small").get_size_in_points()
    height = (max(rc["xtick.major.size"], 0) + rc["xtick.major.pad"] + 1.3 * small
              + rc["axes.labelpad"] + 1.2 * small + rc["axes.titlepad"])
    return {"y": 1.0 + _WAVELENGTH_AXIS_STEP * (count - 1), "pad": height}


#: Spacing of stacked wavelength axes [fraction of the gain axes' height].
_WAVELENGTH_AXIS_STEP = 0.25


def _wavelength_axis(axis, v, offset):
    """A secondary x-axis of track wavelength ``v / f`` [m] above ``axis`` (f in Hz)."""
    def convert(f):
        return v / np.maximum(f, 1e-12)

    secondary = axis.secondary_xaxis(1.0 + _WAVELENGTH_AXIS_STEP * offset, functions=(convert, convert))
    secondary.set_xlabel(f"wavelength at {v:g} m/s [m]", fontsize="small")
    secondary.tick_params(labelsize="small")
    return secondary


#: A typical flange clearance [m] (wheelset lateral displacement to flange contact) where no
#: wheel/rail pair gives it: a standard wheel in gauge on standard track has 6-10 mm.
TYPICAL_FLANGE_CLEARANCE = 7e-3


def flange_clearance(geometry=None):
    """``(low, high, source)``: the wheelset lateral displacements [m] at which flange contact
    begins, and where they come from.

    Parameters
    ----------
    geometry : ContactGeometry or (float, float), optional
        The contact geometry of the vehicle's wheel/rail pair (:func:`railss.contact_geometry`:
        its ``y_flange``), or the two displacements [m]; by default
        :data:`TYPICAL_FLANGE_CLEARANCE` either side, labelled as such.

    Returns
    -------
    (float, float, str)
        ``low`` < 0 < ``high`` [m]; ``source`` the words for a legend.
    """
    if geometry is None:
        mm = TYPICAL_FLANGE_CLEARANCE * 1e3
        return (-TYPICAL_FLANGE_CLEARANCE, TYPICAL_FLANGE_CLEARANCE,
                f"typical flange clearance \u00b1{mm:g} mm (assumed: no wheel/rail pair)")
    low, high = getattr(geometry, "y_flange", geometry)
    return (float(low), float(high),
            f"flange contact at {low * 1e3:.1f} / {high * 1e3:.1f} mm (wheel/rail pair)")


def _is_wheelset_displacement(name):
    coordinate, body, order = _split(name)
    return coordinate == "y" and body.startswith("w") and not order


def time_response_plot(response, outputs=None, ax=None, label=None, flange=None):
    """Plot outputs of :func:`railss.simulate` against time, one axis per output.

    Parameters
    ----------
    response : control.TimeResponseData or list of them
        From :func:`railss.simulate`; several are overlaid.
    outputs : sequence of str, optional
        Output names to plot (default all of the first response's, at most 6).
    ax : sequence of matplotlib Axes, optional
        One per output.
    label : str or list of str, optional
        Legend entries; default each response's system name (vehicle @ speed).
    flange : ContactGeometry or (float, float) or False, optional
        On the axes of a wheelset's lateral displacement, the flange clearance as two dashed
        lines (gid ``"flange"``): from the wheel/rail pair's contact geometry (or the two
        displacements [m]), by default :data:`TYPICAL_FLANGE_CLEARANCE` labelled as typical
        (:func:`flange_clearance`); False: none. Beyond it the linear model does not hold.

    Returns
    -------
    matplotlib.figure.Figure
    """
    responses = response if isinstance(response, (list, tuple)) else [response]
    outputs = list(responses[0].output_labels[:6] if outputs is None else outputs)
    labels = label if isinstance(label, (list, tuple)) else [label] * len(responses)
    fig, ax = _axes_grid(None if ax is None else np.ravel(ax), len(outputs), 1,
                         (8.0, 1.9 * len(outputs) + 0.6))
    for data, text in zip(responses, labels):
        names = list(data.output_labels)
        for axis, name in zip(ax[:, 0], outputs):
            axis.plot(data.time, data.outputs[names.index(name)],
                      label=data.sysname if text is None else text)
    for axis, name in zip(ax[:, 0], outputs):
        axis.set_ylabel(f"{name} [{output_unit(name)}]")
        axis.set_title(describe_output(name), fontsize="medium", loc="left")
        axis.grid(True, alpha=0.3)
        if flange is not False and _is_wheelset_displacement(name):
            low, high, words = flange_clearance(None if flange is None else flange)
            for k, y in enumerate((low, high)):
                line = axis.axhline(y, color="crimson", linestyle="--", linewidth=1.0,
                                    label=words if k == 0 else None)
                line.set_gid("flange")
            axis.legend(handles=[line for line in axis.lines if line.get_gid() == "flange"][:1],
                        fontsize="x-small", loc="lower right", bbox_to_anchor=(1.0, 1.0),
                        frameon=False, borderaxespad=0.1)
    ax[-1, 0].set_xlabel("time [s]")
    if len(responses) > 1 or label is not None:
        ax[0, 0].legend(fontsize="small")
    return fig


#: The seed's figures at 50 m/s: carbody yaw, bogie and wheelset lateral, wheelset yaw
#: accelerations (seed figs. 9-15).
_SEED_OUTPUTS = ("psi_c_ddot", "y_b1_ddot", "y_w1_ddot", "psi_w1_ddot")


def _seed_profile(profile):
    # The seed does not give the eta_0 and L of its figures; 1 mm (the top of its amplitude
    # range) at a 20 m wavelength is this project's assumption (docs/response.md).
    return periodic_profile(1e-3, 20.0) if profile is None else profile


def seed_time_plot(vehicle="seed", v=50.0, profile=None, duration=6.0, ax=None):
    """The seed's time responses at 50 m/s from rest (seed figs. 9-15; docs/model.md "Track
    input").

    Carbody yaw, bogie 1 lateral, wheelset 1 lateral and yaw accelerations. Computes with
    :func:`railss.simulate`.

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v : float
        Forward speed [m/s].
    profile : TrackProfile, optional
        Default the periodic profile ``eta_0 = 1 mm``, ``L = 20 m`` (an assumption: the seed
        does not say).
    duration : float
        Simulated time [s].
    ax : sequence of 4 matplotlib Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    data = simulate(vehicle, v, _seed_profile(profile), duration, outputs=_SEED_OUTPUTS)
    fig = time_response_plot(data, ax=ax)
    fig.suptitle(f"{v:g} m/s from rest, {_describe_profile(_seed_profile(profile))}")
    return fig


def seed_critical_plot(vehicle="seed", speeds=None, profile=None, duration=10.0,
                       output="y_w1_ddot", ax=None):
    """Wheelset response below, at and above the critical speed (seed figs. 16-18).

    Computes with :func:`railss.critical_speed` (when ``speeds`` is None) and
    :func:`railss.simulate`, from rest.

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    speeds : sequence of float, optional
        Forward speeds [m/s]; default 0.9, 1.0 and 1.05 times the critical speed.
    profile : TrackProfile, optional
        Default as :func:`seed_time_plot`.
    duration : float
        Simulated time [s].
    output : str
        Output name (default wheelset 1 lateral acceleration).
    ax : sequence of matplotlib Axes, optional
        One per speed.

    Returns
    -------
    matplotlib.figure.Figure
    """
    result = critical_speed(vehicle)
    if speeds is None:
        if result.status != "critical":
            raise ValueError(f"no critical speed found ({result.status}); give speeds")
        speeds = [0.9 * result.speed, result.speed, 1.05 * result.speed]
    profile = _seed_profile(profile)
    fig, ax = _axes_grid(None if ax is None else np.ravel(ax), len(speeds), 1,
                         (8.0, 2.0 * len(speeds) + 0.6))
    for axis, v in zip(ax[:, 0], speeds):
        time_response_plot(simulate(vehicle, v, profile, duration, outputs=[output]),
                           ax=[axis])
        where = (f"{v / result.speed:.3g} x the critical speed {result.speed:.4g} m/s"
                 if result.status == "critical" else result.status)
        axis.set_title(f"v = {v:.4g} m/s: {where}", fontsize="medium", loc="left")
    fig.suptitle(f"{describe_output(output)} from rest, {_describe_profile(profile)}")
    return fig


def _describe_profile(profile):
    return f"track {profile!r}"
