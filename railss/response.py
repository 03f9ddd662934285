"""Response to track irregularity: frequency response, simulation, RMS and ride index.

One track profile reaches the wheelsets one after another (docs/model.md "Track input"): wheelset
``i``
sees the profile ``tau_i = (b_1 - b_i) / v`` later than the leading one. The input "eta" of
:func:`frequency_response` is the alignment under wheelset 1, and the response to it is

    H(j w) = sum_i H_i(j w) exp(-j w tau_i)

with the delays exact (no Pade approximation). :func:`simulate` feeds the four delayed signals
of :func:`railss.wheelset_inputs` to python-control's ``forced_response`` algorithm.
:func:`rms_response` and :func:`ride_index` integrate ``|H|^2`` times a track PSD; the PSD
convention is one-sided in the spatial wavenumber Omega [rad/m], S in [m^2/(rad/m)]
(docs/response.md "PSD convention"), and docs/response.md states every convention of this module.
"""

import contextlib
import math
import os
import sys
import warnings

import control
import numpy as np
import pandas as pd
from scipy import linalg

from . import _dense, _progress, _validate
from .config import defaults
from .model import linear_model, state_space
from .stability import growth_rate, poles
from .track import band_or_default, track_psd, wheelset_inputs
from .vehicle_file import load_vehicle

__all__ = ["frequency_response", "simulate", "default_dt", "rms_response", "ride_index",
           "sperling_weight", "sperling_index", "track_delays", "UnstableWarning",
           "WHEELSET_OUTPUTS", "CARBODY_OUTPUTS", "simulate_nonlinear", "DerailmentError"]

#: The wheelset's responses of the report and the default Bode plot: lateral, yaw, lateral
#: acceleration of wheelset 1.
WHEELSET_OUTPUTS = ("y_w1", "psi_w1", "y_w1_ddot")
#: The carbody's: lateral, yaw, lateral acceleration at its centre.
CARBODY_OUTPUTS = ("y_c", "psi_c", "y_c_ddot")

# The default time step's choices are railss.config.defaults["simulate.samples_per_wavelength"]
# and ["simulate.pole_step"]; the old names read them there.
_MOVED = {"SAMPLES_PER_WAVELENGTH": "simulate.samples_per_wavelength",
          "POLE_STEP": "simulate.pole_step"}


def __getattr__(name):
    if name in _MOVED:
        return defaults[_MOVED[name]]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")

#: A user's dt is too coarse (warning) beyond these: samples per shortest wavelength, dt |p|.
_COARSE_SAMPLES, _COARSE_POLE = 10, 2.0
#: Frequencies solved at once (bounds the memory of the batched solve).
_CHUNK = 256
#: Memory of one simulated sample [bytes per state]: the states, twice, and the block inputs.
_SAMPLE_BYTES = 8 * 3


class UnstableWarning(UserWarning):
    """The vehicle is unstable at the speed asked: a response there grows without bound
    (the linear model's hunting), so it is a formal result, not a steady motion."""


def _warn_unstable(vehicle, v, what):
    growth = growth_rate(vehicle, v)
    if growth > 0:
        warnings.warn(f"{what} at {v:g} m/s: the vehicle is unstable there (a mode grows at "
                      f"{growth:.3g} 1/s, by a factor of 10 every {math.log(10) / growth:.3g} "
                      "s); the response is not a steady motion", UnstableWarning, stacklevel=3)
    return growth


def track_delays(vehicle, v):
    """Delay of each wheelset behind the leading one, ``tau_i = (b_1 - b_i) / v`` [s].

    docs/model.md "Track input". Parameters: ``vehicle`` (Vehicle or str), ``v`` forward speed
    [m/s] > 0.
    """
    positions = linear_model(vehicle).positions
    return (positions[0] - positions) / _validate.speed(v)


def _output_rows(names, outputs):
    """Indices of named outputs among ``names`` (all when None), with a did-you-mean error."""
    names = list(names)
    if outputs is None:
        return list(range(len(names))), names
    if isinstance(outputs, str):
        outputs = [outputs]
    rows = []
    for name in outputs:
        if name not in names:
            raise ValueError(f"unknown output {name!r}{_validate.suggest(str(name), names)} (outputs: "
                             f"the coordinates of the layout, with _dot and _ddot)")
        rows.append(names.index(name))
    return rows, list(outputs)


def _solve(a, b, c, d, omega, inputs):
    """``C (j w I - A)^-1 B U(w) + D U(w)`` for every frequency: shape (n_out, k, len(omega)).

    ``inputs(w)`` gives ``k`` input vectors at each frequency, shape ``(len(w), n_in, k)``.
    One batched LU solve per chunk of frequencies, with the ``k`` right-hand sides ``B U(w)``.
    """
    n = a.shape[0]
    out = None
    diagonal = np.arange(n)
    for start in range(0, omega.size, _CHUNK):
        w = omega[start:start + _CHUNK]
        u = inputs(w)
        if out is None:
            out = np.empty((c.shape[0], u.shape[-1], omega.size), dtype=complex)
        matrices = np.empty((w.size, n, n), dtype=complex)
        matrices[:] = -a
        matrices[:, diagonal, diagonal] += 1j * w[:, None]
        x = _dense.solve(matrices, b @ u)
        out[:, :, start:start + _CHUNK] = (c @ x + d @ u).transpose(1, 2, 0)
    return out


def _track_inputs(tau):
    """The inputs of the track profile at each frequency: ``exp(-j w tau_i)``, one column."""
    return lambda w: np.exp(-1j * np.outer(w, tau))[:, :, None]


def _check_omega(omega):
    omega = np.atleast_1d(_validate.array(omega, "omega", "rad/s"))
    if omega.ndim != 1 or omega.size == 0 or not np.all(omega >= 0):
        raise ValueError("omega must be a 1-D array of finite frequencies >= 0 [rad/s]")
    return omega


def check_frequency_response_size(n_frequencies, n_outputs, n_inputs=1,
                                  what="the frequency response"):
    """The memory guard of :func:`frequency_response` (:func:`railss._validate.check_size`):
    a complex gain [16 bytes] per frequency, output and input, twice (the solve's and
    python-control's copy; the batched solve itself works in chunks of frequencies), and the
    frequency [8 bytes]; ``what`` names it in the message (a study's several responses)."""
    _validate.check_size(what, n_frequencies, 8 + 2 * 16 * n_outputs * n_inputs,
                         hint="fewer frequencies", items="frequencies")


def check_simulation_size(sys, n_steps, n_outputs, what="the simulation",
                          hint="a shorter duration or a longer dt"):
    """The memory guard of :func:`simulate` (:func:`railss._validate.check_size`): per time
    step the states (twice) and the inputs of the recursion [:data:`_SAMPLE_BYTES` each], and
    the ``n_outputs`` kept [8 bytes each]; ``sys`` is the vehicle's :func:`state_space`."""
    _validate.check_size(what, n_steps, _SAMPLE_BYTES * (sys.nstates + sys.ninputs)
                         + 8 * n_outputs, hint=hint, items="time steps")


def frequency_response(vehicle, v, omega, track=True, outputs=None):
    """Frequency response to the track profile, wheelset delays exact (docs/model.md "Track
    input").

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v : float
        Forward speed [m/s], > 0.
    omega : array_like
        Angular frequencies [rad/s] (python-control's convention), each >= 0. The track
        wavelength at ``w`` is ``2 pi v / w`` [m].
    track : bool
        True: one input ``"eta"``, the track alignment [m] under the leading wheelset, reaching
        wheelset ``i`` with the factor ``exp(-j w tau_i)``, ``tau_i = (b_1 - b_i) / v``. False:
        the inputs ``eta1 ..`` of :func:`railss.state_space`, one per wheelset.
    outputs : list of str, optional
        Output names of :func:`railss.state_space` (default all): coordinates [m or rad] per
        metre of track, their rates ``_dot`` and accelerations ``_ddot``.

    Returns
    -------
    control.FrequencyResponseData
        Complex gains, shape ``(n_outputs, n_inputs, len(omega))``, with named inputs and
        outputs; ``control.bode_plot`` works on it. Its ``title`` (python-control's plot
        title) names the vehicle and the speed: ``"seed at 50 m/s"``.

    Warns
    -----
    UnstableWarning
        When the vehicle is unstable at ``v``: a formal response with no steady state.

    Notes
    -----
    The state matrix is formed once at ``v`` and ``(j w I - A) X = B u`` is solved for all
    frequencies by batched LU factorisations (numpy), about as fast as python-control's own
    frequency response of the four-input system and exact in the delays.

    Examples
    --------
    >>> import numpy as np
    >>> from railss.response import frequency_response
    >>> frd = frequency_response("seed", 50.0, np.logspace(-1, 2, 200), outputs=["y_w1"])
    >>> frd.ninputs, frd.noutputs
    (1, 1)
    """
    sys = state_space(vehicle, v)
    omega = _check_omega(omega)
    rows, names = _output_rows(sys.output_labels, outputs)
    check_frequency_response_size(omega.size, len(rows), 1 if track else sys.ninputs)
    _warn_unstable(vehicle, float(v), "frequency response")
    a, b, c, d = sys.A, sys.B, sys.C[rows], sys.D[rows]
    if track:
        data = _solve(a, b, c, d, omega, _track_inputs(track_delays(vehicle, v)))
        inputs = ["eta"]
    else:  # each wheelset's input alone: the identity as the k = n_in input vectors
        identity = np.eye(b.shape[1])
        data = _solve(a, b, c, d, omega, lambda w: np.broadcast_to(identity, (w.size,) +
                                                                     identity.shape))
        inputs = list(sys.input_labels)
    return control.FrequencyResponseData(data, omega, inputs=inputs, outputs=names,
                                         name=f"{sys.name} track" if track else sys.name,
                                         title=f"{sys.name} at {float(v):g} m/s")


def _fastest_pole(vehicle, v):
    return float(np.max(np.abs(poles(vehicle, v))))


def default_dt(vehicle, v, profile):
    """A time step for :func:`simulate` [s]: fine for the fastest pole and shortest wavelength.

    ``dt = min(L_min / (n v), s / |p|_max)`` with ``n = defaults["simulate.samples_per_wavelength"]``
    and ``s = defaults["simulate.pole_step"]`` (:mod:`railss.config`): by default 40 samples
    per period of the shortest wavelength ``L_min`` in the profile (the linear interpolation
    of the input between samples then changes a sine's amplitude by ``(w dt)^2 / 12 < 0.2
    %``), and half a time constant of the fastest pole ``p`` of ``A(v)``.

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v : float
        Forward speed [m/s], > 0.
    profile : TrackProfile
        Its ``shortest_wavelength`` [m] is used (if it has none, only the pole counts).

    Returns
    -------
    float
        Time step [s].
    """
    v = _validate.speed(v)
    return _default_dt(v, profile, _fastest_pole(vehicle, v))


def _default_dt(v, profile, pole):
    """:func:`default_dt` given the fastest pole's ``|p|`` [1/s] (one eigen-solve per call)."""
    dt = _validate.number(defaults["simulate.pole_step"], 'defaults["simulate.pole_step"]',
                          positive=True) / pole
    shortest = getattr(profile, "shortest_wavelength", math.nan)
    if math.isfinite(shortest) and shortest > 0:
        samples = _validate.number(defaults["simulate.samples_per_wavelength"],
                                   'defaults["simulate.samples_per_wavelength"]', positive=True)
        dt = min(dt, shortest / (samples * v))
    return dt


def _check_dt(v, profile, dt, pole):
    """Refuse a bad dt, warn of a coarse one; ``pole`` is the fastest pole's ``|p|`` [1/s]."""
    dt = _validate.number(dt, "dt", "s", positive=True)
    shortest = getattr(profile, "shortest_wavelength", math.nan)
    samples = shortest / (v * dt) if math.isfinite(shortest) else math.inf
    if samples < _COARSE_SAMPLES or dt * pole > _COARSE_POLE:
        warnings.warn(
            f"dt = {dt:g} s is too coarse at {v:g} m/s: {samples:.3g} samples per shortest "
            f"wavelength ({shortest:g} m; want >= {_COARSE_SAMPLES}) and dt |p|max = "
            f"{dt * pole:.3g} (want <= {_COARSE_POLE:g}); default_dt gives "
            f"{_default_dt(v, profile, pole):.3g} s", stacklevel=3)


def _initial_state(names, initial_state):
    """The state at t = 0 from an array or a dict of state ``names`` (default zero)."""
    names = list(names)
    n = len(names)
    if initial_state is None:
        return np.zeros(n)
    if isinstance(initial_state, dict):
        x0 = np.zeros(n)
        for name, value in initial_state.items():
            if name not in names:
                raise ValueError(f"unknown state {name!r}{_validate.suggest(str(name), names)}")
            x0[names.index(name)] = _validate.number(value, f"initial_state[{name!r}]")
        return x0
    x0 = _validate.array(initial_state, "initial_state", "m, rad, m/s, rad/s")
    if x0.shape != (n,):
        raise ValueError(f"initial_state must be {n} finite values (the states [q, q_dot]) or "
                         f"a dict of state names, got shape {x0.shape}")
    return x0


def simulate(vehicle, v, profile, duration, dt=None, outputs=None, initial_state=None,
             x_start=None):
    """Time response to a track profile, as ``control.forced_response`` (docs/model.md "Track
    input").

    The inputs ``eta1 ..`` are the profile under each wheelset, each delayed exactly by its
    position (:func:`railss.wheelset_inputs`), sampled every ``dt``.

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v : float
        Forward speed [m/s], > 0.
    profile : TrackProfile
        The track alignment eta(x) [m].
    duration : float
        Simulated time [s], > 0.
    dt : float, optional
        Time step [s]; default :func:`default_dt`, shrunk so that a whole number of steps ends
        exactly at ``duration``. A user's dt that does not divide the duration simulates the
        whole steps that fit (ending up to one step early) and warns of the end time. A
        warning also says when dt is too coarse (fewer than 10 samples per shortest
        wavelength, or more than 2 time constants of the fastest pole).
    outputs : list of str, optional
        Output names of :func:`railss.state_space` (default all).
    initial_state : array_like or dict, optional
        State ``[q, q_dot]`` at ``t = 0`` [m, rad, m/s, rad/s], as an array or a dict of state
        names; default zero (the seed's choice).
    x_start : float, optional
        Position of the carbody centre on the track at ``t = 0`` [m]. Default 0, or for a
        profile that covers a finite stretch of track (a measured one) the position that puts
        the last wheelset on its first point, so that the profile is used from its start.

    Returns
    -------
    control.TimeResponseData
        With named outputs, states and inputs; ``.to_pandas()`` gives a table. Its ``title``
        names the vehicle and the speed: ``"Forced response for seed at 50 m/s"``.

    Raises
    ------
    ValueError
        Bad arguments; a simulation larger than the memory limit (railss._validate, README
        "Reliability"); or a response that overflows (an unstable speed simulated too long):
        the message says when, and no result with non-finite values is returned.

    Warns
    -----
    UnstableWarning
        When the vehicle is unstable at ``v``: the response grows without bound.

    Notes
    -----
    The result is that of ``control.forced_response`` on the named system (the tests check it
    to 1e-12): its discretisation, a matrix exponential with the inputs linear between samples
    (exact for piecewise-linear inputs, so the only error is the interpolation of the profile
    between samples, see :func:`default_dt`), and its ``TimeResponseData``. Only the
    recursion ``x[k+1] = Ad x[k] + Bd0 u[k] + Bd1 u[k+1]`` runs in vectorised blocks instead
    of python-control's Python loop over samples: about 10 times faster for 100 000 samples.
    """
    v = _validate.speed(v)
    vehicle = load_vehicle(vehicle)
    duration = _validate.number(duration, "duration", "s", positive=True)
    if not callable(profile):
        raise ValueError(f"profile must be a track profile (a callable eta(x) [m] of "
                         f"distance), got {_validate.show(profile)}")
    if x_start is None:
        low = getattr(profile, "extent", (-math.inf, math.inf))[0]
        x_start = low - float(np.min(linear_model(vehicle).positions)) if math.isfinite(
            low) else 0.0
    x_start = _validate.number(x_start, "x_start", "m")
    values = poles(vehicle, v)  # the one eigen-solve of a simulation
    pole = float(np.max(np.abs(values)))
    if dt is None:
        # the largest step <= default_dt that a whole number of times makes the duration
        steps = math.ceil(duration / _default_dt(v, profile, pole) * (1 - 1e-12))
        dt = duration / steps
    else:
        _check_dt(v, profile, dt, pole)
        steps = math.floor(duration / dt * (1 + 1e-12))
        if steps < 1:
            raise ValueError(f"dt = {dt!r} s is longer than the duration {duration!r} s")
        if abs(steps * dt - duration) > 1e-9 * duration:
            warnings.warn(f"dt = {dt:g} s does not divide the duration {duration:g} s: "
                          f"simulating {steps} steps, to t = {steps * dt:.10g} s (leave dt "
                          f"out for a step that ends exactly at the duration)", stacklevel=2)
    n_steps = steps + 1
    full = state_space(vehicle, v)
    check_simulation_size(full, n_steps, full.noutputs if outputs is None else len(outputs))
    growth = _warn_unstable(vehicle, v, "simulation")
    rows, names = _output_rows(full.output_labels, outputs)
    sys = control.ss(full.A, full.B, full.C[rows], full.D[rows], states=full.state_labels,
                     inputs=full.input_labels, outputs=names, name=full.name)
    t = np.arange(n_steps) * dt
    u = wheelset_inputs(vehicle, profile, v, t, x_start=x_start)
    with _dense.single_threaded_blas(), np.errstate(over="ignore", invalid="ignore"):
        result = _forced_response(sys, t, u, _initial_state(sys.state_labels, initial_state))
    _check_finite(result, v, growth)
    result.title = f"Forced response for {sys.name} at {v:g} m/s"  # the response's own speed
    return result


def _check_finite(result, v, growth):
    """Refuse a response that overflowed: never hand on non-finite numbers as data."""
    finite = np.all(np.isfinite(result.states), axis=0) & np.all(
        np.isfinite(result.outputs.reshape(-1, result.time.size)), axis=0)
    if finite.all():
        return
    k = int(np.argmin(finite))
    reason = (f"the vehicle is unstable there, a mode growing at {growth:.3g} 1/s"
              if growth > 0 else "the response grew beyond the range of a float")
    raise ValueError(f"the simulation at {v:g} m/s overflows at t = {result.time[k]:.4g} s "
                     f"({reason}); simulate less than {result.time[k]:.4g} s, "
                     "or a stable speed")


def _forced_response(sys, t, u, x0, block=None):
    """``control.forced_response(sys, t, u, x0, return_x=True)``, its recursion vectorised.

    The discretisation is python-control's (a matrix exponential with the inputs linear
    between samples): ``x[k+1] = Ad x[k] + Bd0 u[k] + Bd1 u[k+1]``. python-control runs that
    recursion as a Python loop over the samples; here it runs in blocks of ``m`` samples:
    the response of every block from rest at once (``m`` matrix products over all blocks),
    the blocks' initial states in sequence (``Ad^m``), then their free responses (``m`` more
    products): ``2 m + n / m`` Python steps instead of ``n``, the same arithmetic otherwise.
    """
    a, b = sys.A, sys.B
    n, m = a.shape[0], b.shape[1]
    dt = t[1] - t[0]
    big = np.zeros((n + 2 * m, n + 2 * m))
    big[:n, :n], big[:n, n:n + m], big[n:n + m, n + m:] = a * dt, b * dt, np.eye(m)
    exp_big = linalg.expm(big)
    ad, bd1 = exp_big[:n, :n], exp_big[:n, n + m:]
    bd0 = exp_big[:n, n:n + m] - bd1
    # Time-major arrays [step in block, block, state]: each step's slice over all blocks is
    # contiguous, and the final reordering moves whole rows.
    steps = t.size - 1
    block = block or max(1, int(math.sqrt(steps / 2)))
    n_blocks = -(-steps // block)

    # the inputs at both ends of every step, [j, k, :] for step k * block + j
    pairs = np.zeros((n_blocks * block, 2 * m))
    pairs[:steps, :m], pairs[:steps, m:] = u[:, :-1].T, u[:, 1:].T
    pairs = np.ascontiguousarray(pairs.reshape(n_blocks, block, 2 * m).transpose(1, 0, 2))
    ad_t, bd_t = ad.T.copy(), np.vstack([bd0.T, bd1.T])
    # from rest within each block: states[j, k] is first the state j + 1 steps into block k
    states = np.empty((block, n_blocks, n))
    state = np.zeros((n_blocks, n))
    for j in range(block):
        state = state @ ad_t + pairs[j] @ bd_t
        states[j] = state
    # the state at the start of every block
    starts = np.empty((n_blocks + 1, n))
    starts[0] = x0
    ad_block = np.linalg.matrix_power(ad, block)
    for k in range(n_blocks):
        starts[k + 1] = ad_block @ starts[k] + states[-1, k]
    # the state j steps into block k: Ad^j starts[k] + (state j steps in from rest)
    states[1:] = states[:-1]
    states[0] = 0.0
    free = starts[:-1]
    for j in range(block):
        states[j] += free
        free = free @ ad_t
    states = np.concatenate([states.transpose(1, 0, 2).reshape(-1, n), starts[-1:]])
    states = states[:steps + 1].T
    outputs = sys.C @ states + sys.D @ u
    return control.TimeResponseData(
        t, outputs, states, u, issiso=sys.issiso(), output_labels=sys.output_labels,
        input_labels=sys.input_labels, state_labels=sys.state_labels, sysname=sys.name,
        plot_inputs=True, title="Forced response for " + sys.name, trace_types=["forced"],
        return_x=True)


def _check_stable(vehicle, v):
    """The poles at ``v``, or ValueError when the vehicle is unstable there (is_stable)."""
    rate = growth_rate(vehicle, v)
    if rate > 0:
        raise ValueError(f"the vehicle is unstable at {v:g} m/s (a pole has Re(s) = "
                         f"{rate:.3g} 1/s > 0): a random input has no stationary "
                         f"response; use a speed below the critical speed")
    return poles(vehicle, v)


def _frequency_grid(poles, low, high, n_base=1500, n_peak=81):
    """Frequencies [rad/s] for integrating over a band: a log grid plus points mapped by
    ``w = w_d + sigma tan(theta)``, uniform in theta, about every lightly damped pole: the
    trapezoid rule then integrates each pole's Lorentzian peak almost exactly."""
    grids = [np.geomspace(low, high, n_base)]
    for p in poles[poles.imag >= 0]:
        sigma, centre = max(-p.real, 1e-12 * abs(p)), p.imag
        theta = np.linspace(np.arctan((low - centre) / sigma),
                            np.arctan((high - centre) / sigma), n_peak)
        grids.append(np.clip(centre + sigma * np.tan(theta), low, high))
    return np.unique(np.concatenate(grids))


def _mean_square(vehicle, v, sys, psd, band, combination, weight=None,
                 who="rms_response"):
    """``integral |H(w)|^2 S_t(w) W(w) dw`` of combinations of outputs (docs/model.md "Track
    input").

    ``sys`` is ``state_space(vehicle, v)``; each row of ``combination`` weighs its outputs into
    one signal. With the one-sided spatial PSD S(Omega) [m^2/(rad/m)], Omega = w / v, the
    integral over frequency is ``integral |H|^2 S(w / v) dw / v``; ``weight(f)`` (f [Hz])
    multiplies it.
    """
    psd = track_psd(psd)
    omega_low, omega_high = _validate.wavenumber_band(band_or_default(band))
    poles = _check_stable(vehicle, v)
    tau = track_delays(vehicle, v)
    omega = _frequency_grid(poles, v * omega_low, v * omega_high)
    h = _solve(sys.A, sys.B, combination @ sys.C, combination @ sys.D, omega,
               _track_inputs(tau))[:, 0]
    spectrum = _validate.psd_values(psd, omega / v, who) / v
    if weight is not None:
        spectrum = spectrum * weight(omega / (2 * np.pi))
    return np.trapezoid(np.abs(h) ** 2 * spectrum, omega, axis=-1)


def rms_response(vehicle, v, psd, outputs=None, band=None):
    """RMS of outputs for a random track of a given PSD, by integrating ``|H|^2 S``.

    ``sigma^2 = integral |H(j w)|^2 S_t(w) dw`` over the band, with ``H`` the track frequency
    response of :func:`frequency_response` (wheelset delays exact, so the coherence between
    the wheelsets' inputs is right) and the spatial PSD converted to a temporal one at speed v:
    ``S(f) = S(Omega) 2 pi / v`` [m^2/Hz], ``Omega = 2 pi f / v`` (docs/response.md "PSD
    convention").

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v : float
        Forward speed [m/s], > 0 and below the critical speed.
    psd : str or callable
        Track PSD: a name for :func:`railss.track_psd` or a callable S(Omega), one-sided,
        Omega [rad/m], S [m^2/(rad/m)].
    outputs : list of str, optional
        Output names of :func:`railss.state_space` (default all).
    band : (float, float), optional
        Shortest and longest track wavelength [m]; default ``defaults["track.band"]``
        (:mod:`railss.config`; 1 to 120 m).

    Returns
    -------
    pandas.Series
        RMS of each output, indexed by name, in the output's unit ([m], [rad], [m/s^2] ...).

    Raises
    ------
    ValueError
        Unstable vehicle at v (no stationary response), bad band, unknown output, or a PSD
        callable returning a negative, NaN or infinite value (the wavenumber named).
    """
    sys = state_space(vehicle, v)
    rows, names = _output_rows(sys.output_labels, outputs)
    mean_square = _mean_square(vehicle, v, sys, psd, band, np.eye(sys.noutputs)[rows])
    return pd.Series(np.sqrt(mean_square), index=names, name="rms")


def sperling_weight(f):
    """Sperling's lateral weighting ``B_h(f)`` [-] at frequencies ``f`` [Hz] (docs/response.md
    "Sperling's ride index").

    ``B_h = 0.737 sqrt((1.911 f^2 + (0.25 f^2)^2) / ((1 - 0.277 f^2)^2 + (1.563 f
    - 0.0368 f^3)^2))``.
    """
    f = _validate.array(f, "sperling_weight: f", "Hz")
    f2 = f ** 2
    return 0.737 * np.sqrt((1.911 * f2 + (0.25 * f2) ** 2)
                           / ((1 - 0.277 * f2) ** 2 + (1.563 * f - 0.0368 * f * f2) ** 2))


#: Sperling's exponent: ``Wz = (...)^(1 / SPERLING_EXPONENT)``.
SPERLING_EXPONENT = 6.67


def _sperling(weighted_mean_square):
    """Wz from ``integral G_a(f) B_h(f)^2 df`` of the ONE-SIDED acceleration PSD [(m/s^2)^2].

    The peak-amplitude convention (docs/response.md): Sperling's sinusoid formula has the peak
    amplitude b, and a one-sided PSD integrates to the variance b^2 / 2, so the integral is
    doubled; in (cm/s^2)^2, hence the factor 2e4.
    """
    return np.asarray(2e4 * weighted_mean_square) ** (1 / SPERLING_EXPONENT)


def sperling_index(f, psd):
    """Sperling's ride index Wz of a lateral acceleration given its one-sided PSD.

    ``Wz = (2 integral G_a(f) B_h(f)^2 df)^(1 / 6.67)``, the acceleration in cm/s^2, the
    integral by the trapezoid rule over the samples. The factor 2 is the peak-amplitude
    convention of Sperling's original formula ``Wz = 0.896 (b^3 F(f) / f)^0.1`` (b the peak
    amplitude of a sinusoid [cm/s^2]), which this reproduces within 3 % from 0.7 to 20 Hz: a
    one-sided PSD integrates to the variance ``b^2 / 2``, not ``b^2`` (docs/response.md).
    Using the one-sided PSD as is, as some texts do, gives values 2^0.15 = 11 % lower.

    Parameters
    ----------
    f : array_like
        Frequencies [Hz], increasing.
    psd : array_like
        One-sided PSD of the lateral acceleration at ``f`` [(m/s^2)^2/Hz]: its integral over
        f is the mean square [(m/s^2)^2] (scipy.signal's ``scaling="density"``).

    Returns
    -------
    float
        Wz [-].
    """
    f = _validate.array(f, "sperling_index: f", "Hz")
    psd = _validate.array(psd, "sperling_index: psd", "(m/s^2)^2/Hz", finite=False)
    if f.ndim != 1 or f.shape != psd.shape or f.size < 2 or np.any(np.diff(f) <= 0):
        raise ValueError("sperling_index: f must be increasing frequencies [Hz] and psd the "
                         "same number of PSD values [(m/s^2)^2/Hz]")
    if not np.all(np.isfinite(psd) & (psd >= 0)):
        k = int(np.flatnonzero(~(np.isfinite(psd) & (psd >= 0)))[0])
        raise ValueError(f"sperling_index: the PSD must be finite and >= 0, got {float(psd[k])!r} at "
                         f"{f[k]:g} Hz")
    return float(_sperling(np.trapezoid(psd * sperling_weight(f) ** 2, f)))


#: Largest distance of the ride-index point from the carbody's centre [m]: a point of any
#: carbody lies within this; far beyond, the acceleration overflows.
_POINT_RANGE = 100.0


def _check_position(value, name, meaning):
    """A finite real number [m] (not a string or a bool) within ``_POINT_RANGE``, as a float."""
    value = _validate.number(value, f"ride_index: {name} ({meaning})", "m")
    if abs(value) > _POINT_RANGE:
        raise ValueError(f"ride_index: {name} ({meaning}) must be within {_POINT_RANGE:g} m of "
                         f"the carbody's centre, got {value:g} m")
    return value


def ride_index(vehicle, v, psd, x=0.0, z=0.0, band=None):
    """Sperling's ride index Wz of the carbody's lateral acceleration (docs/response.md
    "Sperling's ride index").

    ``Wz = (2 integral G_a(f) B_h(f)^2 df)^(1 / 6.67)`` with ``G_a`` the one-sided PSD of the
    lateral acceleration in (cm/s^2)^2/Hz, f in Hz, integrated over the track band at speed v,
    and ``B_h`` :func:`sperling_weight`. The factor 2 is the peak-amplitude convention
    (:func:`sperling_index`, docs/response.md): with it the formula reproduces Sperling's
    original ``Wz = 0.896 (b^3 F(f) / f)^0.1`` for a sinusoid of peak amplitude b within 3 %;
    the one-sided PSD as is would give 11 % less (the seed coach at 50 m/s on fra5: 2.39
    instead of 2.66). The acceleration is that of a point ``x`` ahead of the
    carbody centre and ``z`` above its centre of mass: ``y_c_ddot + x psi_c_ddot - z
    phi_c_ddot`` (docs/model.md "Bodies": a point ``h`` below moves by ``+h phi``).

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle with a carbody (layout ``"vehicle"``), a preset name or a TOML file path.
    v : float
        Forward speed [m/s], > 0 and below the critical speed.
    psd : str or callable
        Track PSD: a name for :func:`railss.track_psd` or a callable S(Omega), one-sided,
        Omega [rad/m], S [m^2/(rad/m)].
    x : float
        Position ahead of the carbody centre [m] (e.g. ``+-l`` over a bogie), finite.
    z : float
        Height above the carbody centre of mass [m] (negative: the floor, usually), finite.
    band : (float, float), optional
        Shortest and longest track wavelength [m]; default ``defaults["track.band"]``
        (:mod:`railss.config`; 1 to 120 m).

    Returns
    -------
    float
        Wz [-]: 1 just noticeable, 2.5 pronounced, 3 strong but tolerable, 4 extremely
        unpleasant.
    """
    x, z = _check_position(x, "x", "ahead of the carbody centre"), _check_position(
        z, "z", "above the carbody's centre of mass")
    vehicle = load_vehicle(vehicle)
    if vehicle.layout != "vehicle":
        raise ValueError(f"the ride index needs a carbody: layout {vehicle.layout!r} has none "
                         f"(use layout 'vehicle')")

    sys = state_space(vehicle, v)
    names = list(sys.output_labels)
    point = np.zeros((1, sys.noutputs))  # y_c'' + x psi_c'' - z phi_c''
    point[0, [names.index(n) for n in ("y_c_ddot", "psi_c_ddot", "phi_c_ddot")]] = 1.0, x, -z
    weighted = _mean_square(vehicle, v, sys, psd, band, point,
                            weight=lambda f: sperling_weight(f) ** 2,  # (m/s^2)^2
                            who="ride_index")
    return float(_sperling(weighted[0]))


class DerailmentError(ValueError):
    """A wheelset of the nonlinear vehicle went beyond its flange clearance by more than
    ``defaults["nonlinear.derailment"]``: the wheel has climbed the rail, and the simulation
    stops there (docs/nonlinear.md "Simulation"). Derailment is not a result."""


def _speed_signal(v, t):
    """The speed [m/s] at the times ``t``: ``v`` a number or a function of time."""
    if not callable(v):
        return np.full(t.size, _validate.speed(v))
    try:
        values = np.asarray(v(t), dtype=float)
        if values.shape != t.shape:
            values = np.array([float(v(time)) for time in t])
    except (TypeError, ValueError) as error:
        raise ValueError(f"v must be a speed [m/s] or a function of time t [s] giving one; "
                         f"v(t) failed: {error}") from None
    bad = ~(np.isfinite(values) & (values > 0))
    if bad.any():
        k = int(np.argmax(bad))
        raise ValueError(f"v(t) must be a finite speed > 0 m/s at every time; v({t[k]:g}) = "
                         f"{values[k]!r}")
    return values


def _nonlinear_dt(vehicle, speed, profile, duration):
    """The output step of :func:`simulate_nonlinear`: :func:`default_dt` at the top speed,
    shrunk to end exactly at ``duration`` (the solver's own steps adapt)."""
    top = float(speed.max())
    pole = _fastest_pole(vehicle, top)
    steps = math.ceil(duration / _default_dt(top, profile, pole) * (1 - 1e-12))
    return duration / steps


def _ivp_options(method, rtol, atol):
    method = defaults["nonlinear.method"] if method is None else method
    if method not in _IVP_METHODS:
        raise ValueError(f"unknown method {method!r}{_validate.suggest(str(method), _IVP_METHODS)}"
                         f" (scipy's odeint, or solve_ivp's {', '.join(_IVP_METHODS[1:])})")
    rtol = _validate.number(defaults["nonlinear.rtol"] if rtol is None else rtol, "rtol",
                            positive=True)
    atol = _validate.number(defaults["nonlinear.atol"] if atol is None else atol, "atol",
                            positive=True)
    return method, rtol, atol


#: The integrators: scipy's odeint (LSODA with its own Fortran loop over steps: the default,
#: docs/nonlinear.md "Simulation" says why) and solve_ivp's methods; the implicit ones, and
#: LSODA's stiff mode, get the model's exact Jacobian.
_IVP_METHODS = ("odeint", "LSODA", "Radau", "BDF", "RK45", "DOP853", "RK23")


@contextlib.contextmanager
def _fortran_output_to_stderr():
    """odeint's LSODA writes its warnings from Fortran to file descriptor 1: send them to
    stderr, so that a command's stdout (its JSON) stays clean."""
    try:
        sys.stdout.flush()
        saved = os.dup(1)
        os.dup2(2, 1)
    except (OSError, ValueError, AttributeError):  # no real descriptors (a notebook): leave them
        yield
        return
    try:
        yield
    finally:
        os.dup2(saved, 1)
        os.close(saved)


class _Signals:
    """The speed and the track irregularity under each wheelset, linear between the samples of
    a uniform time grid (as :func:`simulate`'s inputs), read fast at any time."""

    def __init__(self, t, speed, eta):
        self.t0, self.step, self.last = t[0], t[1] - t[0], t.size - 2
        self.speed, self.eta = speed, eta
        # a constant speed on a perfect track: nothing to interpolate (the common case)
        self.constant = ((np.zeros(eta.shape[0]), float(speed[0]))
                         if not eta.any() and np.all(speed == speed[0]) else None)

    def __call__(self, time):
        if self.constant is not None:
            return self.constant
        where = (time - self.t0) / self.step
        k = min(max(int(where), 0), self.last)
        w = where - k
        return ((1.0 - w) * self.eta[:, k] + w * self.eta[:, k + 1],
                (1.0 - w) * self.speed[k] + w * self.speed[k + 1])


class _Derailed(Exception):
    """Raised from the right-hand side at the first state beyond the derailment limit: odeint
    and solve_ivp pass it on, so the integration stops there."""

    def __init__(self, time, x):
        super().__init__(time)
        self.time, self.x = time, x


def _integrate(model, t, signals, x0, method, rtol, atol, progress=False, stop=None,
               segment=None, limit=math.inf):
    """The nonlinear model integrated (:func:`_solve_nonlinear`), the states at every time of the grid
    ``t``; in segments of ``segment`` seconds when a progress bar is shown or ``stop(times,
    states)`` (those so far) may end the run early. A wheelset beyond ``limit`` [m] from the
    track raises :class:`_Derailed`. Returns ``(states, k_end)``."""
    lateral = model.lateral

    def rhs(time, x):
        eta, v = signals(time)
        if np.abs(x[lateral] - eta).max() > limit:
            raise _Derailed(time, x.copy())
        return model.rhs(x, eta, v)

    def jac(time, x):
        eta, v = signals(time)
        return model.state_jacobian(x, eta, v)[0]

    states = np.empty((x0.size, t.size))
    states[:, 0] = x0
    per = t.size - 1 if segment is None else max(1, int(round(segment / (t[1] - t[0]))))
    bar = None if progress is False else _progress.progress_bar(
        desc="simulating", progress=progress, total=round(t[-1] - t[0], 3), unit="s")
    k, x = 0, x0
    try:
        while k < t.size - 1:
            end = min(k + per, t.size - 1)
            states[:, k + 1:end + 1] = _solve_nonlinear(rhs, jac, x, t[k:end + 1], method,
                                                        rtol, atol)
            if bar is not None:
                bar.update(round(t[end] - t[k], 3))
            k, x = end, states[:, end]
            if stop is not None and stop(t[:k + 1], states[:, :k + 1]):
                break
    finally:
        if bar is not None:
            bar.close()
    return states, k


def _solve_nonlinear(rhs, jac, x, t, method, rtol, atol):
    """The states at the times ``t[1:]`` from ``x`` at ``t[0]``, shape ``(n, len(t) - 1)``."""
    from scipy.integrate import odeint, solve_ivp  # noqa: E402  (simulation only)

    with np.errstate(over="ignore", invalid="ignore"):
        if method == "odeint":
            with _fortran_output_to_stderr():
                y, info = odeint(rhs, x, t, Dfun=jac, tfirst=True, rtol=rtol, atol=atol,
                                 full_output=True, mxstep=100_000)
            ok, reached, message = info["message"] == "Integration successful.", t[-1], \
                info["message"]
            y = y[1:].T
        else:
            options = dict(jac=jac) if method in ("LSODA", "Radau", "BDF") else {}
            solution = solve_ivp(rhs, (t[0], t[-1]), x, method=method, rtol=rtol, atol=atol,
                                 t_eval=t[1:], **options)
            ok, y, message = solution.status == 0, solution.y, solution.message
            reached = solution.t[-1] if solution.t.size else t[0]
    if not ok or y.shape[1] != t.size - 1 or not np.all(np.isfinite(y)):
        raise ValueError(f"the nonlinear simulation failed between t = {t[0]:.4g} and "
                         f"{reached:.4g} s: {' '.join(str(message).split())}")
    return y


def simulate_nonlinear(vehicle, v, profile, duration, initial_state=None, *, dt=None,
                       outputs=None, x_start=None, method=None, rtol=None, atol=None,
                       progress=False, stop=None, **wheel_rail):
    """Time response of the nonlinear vehicle (saturating creep, contact geometry, flange)
    to a track profile, by scipy's ``solve_ivp`` (docs/nonlinear.md "Simulation").

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v : float or callable
        Forward speed [m/s], > 0, or a function of time ``v(t)`` [m/s] (a ramp).
    profile : TrackProfile or None
        The track alignment eta(x) [m]; None is a perfect track.
    duration : float
        Simulated time [s], > 0.
    initial_state : array_like or dict, optional
        State at ``t = 0`` [m, rad, m/s, rad/s], as an array or a dict of state names (e.g.
        ``{"y_w1": 0.005}``); default zero.
    dt : float, optional
        Output step [s]; default :func:`default_dt` at the highest speed, shrunk to end at the
        duration. The track input is linear between these samples, as in :func:`simulate`;
        the solver chooses its own steps.
    outputs : list of str, optional
        Output names (default all): the states, ``_ddot`` accelerations, each wheelset's
        guiding force ``Y_1 ..`` [N] and ``Y_sum``, and ``v`` [m/s].
    x_start : float, optional
        Position of the carbody centre on the track at ``t = 0`` [m], as :func:`simulate`.
    method, rtol, atol : optional
        The integrator: ``"odeint"`` (scipy's LSODA, the default: ``defaults["nonlinear.
        method"]``) or a method of scipy's ``solve_ivp``; the implicit ones get the exact
        Jacobian. Its tolerances (``defaults["nonlinear.rtol"]``, ``["nonlinear.atol"]`` [m,
        rad, ...]).
    progress : bool or None
        A progress bar over simulated time (True, False, None: on a terminal).
    stop : callable, optional
        ``stop(times, states)``, called after every second of simulated time with the times
        [s] and states so far (shape ``(n_states, len(times))``): True ends the run there, and
        the result ends early (:func:`railss.ramp_down` stops when the hunting has).
    **wheel_rail
        ``friction``, ``creep_law``, ``geometry``, ``flange_clearance`` [m],
        ``flange_stiffness`` [N/m]: the vehicle file's ``[wheel_rail]``, overridden by these.

    Returns
    -------
    control.TimeResponseData
        Named outputs, states and inputs (``eta1 ..``), like :func:`simulate`'s; the speed is
        the output ``v``.

    Raises
    ------
    DerailmentError
        A wheelset beyond its flange clearance by more than ``defaults["nonlinear.derailment"]``:
        the message says when and where.
    ValueError
        Bad arguments, a missing setting, a simulation beyond the memory limit.
    """
    from .model.nonlinear_system import nonlinear_model_of  # noqa: E402

    vehicle = load_vehicle(vehicle)
    duration = _validate.number(duration, "duration", "s", positive=True)
    if profile is not None and not callable(profile):
        raise ValueError(f"profile must be a track profile (a callable eta(x) [m] of "
                         f"distance) or None (a perfect track), got {_validate.show(profile)}")
    method, rtol, atol = _ivp_options(method, rtol, atol)
    model = nonlinear_model_of(vehicle, wheel_rail)
    names = list(model.outputs) + ["v"]
    rows, names = _output_rows(names, outputs)
    probe = _speed_signal(v, np.array([0.0, duration]))  # refuse a bad speed before any work
    if dt is None:
        dt = _nonlinear_dt(vehicle, probe, profile, duration)
    dt = _validate.number(dt, "dt", "s", positive=True)
    steps = max(1, math.floor(duration / dt * (1 + 1e-12)))
    _validate.check_size("the simulation", steps + 1, 8 * (2 * len(model.states) + len(names)),
                         hint="a shorter duration or a longer dt", items="time steps")
    t = np.arange(steps + 1) * dt
    speed = _speed_signal(v, t)
    positions = linear_model(vehicle).positions
    if x_start is None:
        low = getattr(profile, "extent", (-math.inf, math.inf))[0]
        x_start = low - float(np.min(positions)) if math.isfinite(low) else 0.0
    x_start = _validate.number(x_start, "x_start", "m")
    if profile is None:
        eta = np.zeros((len(model.inputs), t.size))
    else:
        # the distance travelled, exact for a speed linear in time; wheelset_inputs at unit
        # speed over distance is the profile under each wheelset
        from scipy.integrate import cumulative_trapezoid  # noqa: E402

        distance = cumulative_trapezoid(speed, t, initial=0.0)
        eta = wheelset_inputs(vehicle, profile, 1.0, distance, x_start=x_start)
    x0 = _initial_state(model.states, initial_state)
    signals = _Signals(t, speed, eta)
    if stop is not None and not callable(stop):
        raise ValueError(f"stop must be a function stop(times, states) -> bool, got "
                         f"{_validate.show(stop)}")
    limit, margin = derailment_limit(model)
    try:
        states, k = _integrate(model, t, signals, x0, method, rtol, atol, progress=progress,
                               stop=stop, limit=limit,
                               segment=None if progress is False and stop is None else 1.0)
    except _Derailed as derailed:
        raise _derailment(model, derailed, signals, t, speed, x_start, margin) from None
    t, states, eta, speed = t[:k + 1], states[:, :k + 1], eta[:, :k + 1], speed[:k + 1]
    values = model.output(states, eta, speed)
    values = np.vstack([values, speed[None]])[rows]
    title = (f"Nonlinear response for {model.name} at {speed[0]:g} m/s" if not callable(v)
             else f"Nonlinear response for {model.name} from {speed[0]:.4g} to {speed[-1]:.4g} m/s")
    return control.TimeResponseData(
        t, values, states, eta, issiso=False, output_labels=names,
        input_labels=list(model.inputs), state_labels=list(model.states), sysname=model.name,
        plot_inputs=True, title=title, trace_types=["forced"], return_x=True)


#: Without a flange in reach, a wheelset this far from the track centre line [m] has left it.
NO_RAIL = 0.1


def derailment_limit(model):
    """The lateral offset from the track centre line [m] beyond which a wheelset of ``model``
    (a :class:`~railss.model.nonlinear_system.NonlinearModel`) has left the rail, and the
    margin [m] beyond the flange clearance it allows (``defaults["nonlinear.derailment"]``):
    the clearance plus that margin, or :data:`NO_RAIL` with no flange in reach
    (docs/nonlinear.md "Simulation")."""
    margin = _validate.number(defaults["nonlinear.derailment"], 'defaults["nonlinear.derailment"]',
                              "m", positive=True)
    clearance = model.law.flange_clearance
    return (clearance + margin if math.isfinite(clearance) else NO_RAIL), margin


def _derailment(model, derailed, signals, t, speed, x_start, margin):
    """The :class:`DerailmentError` of a run that reached the derailment limit: when (time),
    where (position on the track, speed) and which wheelset (docs/nonlinear.md)."""
    from scipy.integrate import cumulative_trapezoid  # noqa: E402

    time, x = derailed.time, derailed.x
    eta, v = signals(time)
    offsets = np.abs(x[model.lateral] - eta)
    i = int(np.argmax(offsets))
    distance = x_start + float(np.interp(time, t, cumulative_trapezoid(speed, t, initial=0.0)))
    wheelset = model.states[model.lateral[i]].removeprefix("y_w")
    clearance = model.law.flange_clearance
    where = (f"beyond its flange clearance {1000 * clearance:.1f} mm by more than "
             f"{1000 * margin:.0f} mm" if math.isfinite(clearance)
             else f"more than {1000 * NO_RAIL:.0f} mm, with no flange in reach")
    return DerailmentError(
        f"derailment: wheelset {wheelset} is {1000 * offsets[i]:.1f} mm from the track "
        f"centre line at t = {time:.3f} s (x = {distance:.1f} m, v = {v:.4g} m/s), "
        f"{where}; the simulation stops there (a derailment is not a result)")
