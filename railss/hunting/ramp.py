"""The ramp-down test: the speed at which a hunting vehicle stops hunting as it slows down
(docs/nonlinear.md "The ramp-down test").

The practice of industry and of the published benchmarks: run the nonlinear vehicle on a large
cycle above its linear critical speed, let the speed fall slowly, and note where the hunting
dies. That speed approximates from above the fold of the branch of periodic solutions, the
nonlinear critical speed (a ramp lags it: once the stable cycle is lost, the oscillation dies
over a time that grows near the fold).
"""

import dataclasses
import math

import numpy as np
import pandas as pd

from .. import _validate
from .._results import ResultTable
from ..config import defaults
from ..model.nonlinear_system import nonlinear_model_of
from ..response import simulate_nonlinear
from ..stability import critical_speed
from ..vehicle_file import load_vehicle

__all__ = ["RampDown", "ramp_down"]

#: The statuses of a ramp-down: the hunting stopped during the ramp; it went on to the end
#: speed; the vehicle did not hunt at the start speed (the disturbance died out).
STATUSES = ("stopped", "still hunting", "no hunting")


@dataclasses.dataclass(frozen=True, eq=False)
class RampDown(ResultTable):
    """The outcome of :func:`ramp_down`.

    Columns: ``time`` [s], ``speed`` [m/s], ``amplitude_w1 ..`` [m] (each wheelset's largest
    ``|y_w - eta|`` over the trailing window), ``sum_Y_rms_w1 ..`` [N] (the rms of each
    wheelset's guiding force ``Y_i``, the sum over its two wheels, over the trailing 100 m of
    track, as EN 14363's sum of guiding forces), one row per output sample.

    Attributes
    ----------
    speed : float
        The speed at which the hunting stopped [m/s]: from there on every wheelset's amplitude
        stays below ``threshold``; NaN unless ``status`` is ``"stopped"``.
    status : str
        One of :data:`STATUSES`.
    vehicle : str
        The vehicle's name.
    v_start, v_end : float
        The ramp's start and end speeds [m/s].
    rate : float
        The deceleration [m/s per s].
    threshold : float
        The amplitude below which the vehicle does not hunt [m].
    window : float
        The trailing window of the amplitude [s].
    settle : float
        The time at ``v_start`` before the ramp [s] (the table's first rows).
    linear_speed : float
        The linear critical speed [m/s] (NaN when the linear model is stable in its range).
    creep_law, friction, flange_clearance, flange_stiffness, geometry
        The wheel-rail settings used.
    """

    speed: float
    status: str
    vehicle: str
    v_start: float
    v_end: float
    rate: float
    threshold: float
    window: float
    settle: float
    linear_speed: float
    creep_law: str
    friction: float
    flange_clearance: float
    flange_stiffness: float
    geometry: str
    response: object = dataclasses.field(default=None, repr=False)
    CONTEXT = ("vehicle", "v_start", "v_end", "rate", "threshold", "window", "settle",
               "linear_speed",
               "creep_law", "friction", "flange_clearance", "flange_stiffness", "geometry",
               "status", "stop_speed")  # "speed" is a column: the stop speed is apart

    @property
    def stop_speed(self):
        """:attr:`speed`, under the name of its context column in :meth:`to_pandas`."""
        return self.speed

    def plot(self, **kwargs):
        """Plot with :func:`railss.hunting_plot.ramp_down_plot`; returns its Figure."""
        from ..hunting_plot import ramp_down_plot

        return ramp_down_plot(self, **kwargs)

    def to_dict(self):
        """The headline as plain numbers (JSON-ready: NaN as None)."""
        def plain(value):
            return None if isinstance(value, float) and not math.isfinite(value) else value

        return {"speed": plain(self.speed),
                **{key: plain(getattr(self, key)) for key in self.CONTEXT}}


def _trailing_max(values, size):
    """The largest of each sample and the ``size - 1`` before it, along the last axis."""
    size = max(1, min(size, values.shape[-1]))
    padded = np.concatenate([np.repeat(values[..., :1], size - 1, axis=-1), values], axis=-1)
    return np.lib.stride_tricks.sliding_window_view(padded, size, axis=-1).max(axis=-1)


def _trailing_rms(values, distance, length):
    """The rms of each row of ``values`` over the trailing ``length`` [m] of ``distance``."""
    squares = np.concatenate([np.zeros(values.shape[:-1] + (1,)),
                              np.cumsum(values * values, axis=-1)], axis=-1)
    end = np.arange(distance.size) + 1
    start = np.searchsorted(distance, distance - length, side="left")
    count = np.maximum(end - start, 1)
    return np.sqrt(np.maximum(squares[..., end] - squares[..., start], 0.0) / count)


#: EN 14363's sliding window of the sum of guiding forces [m of track].
GUIDING_WINDOW = 100.0


def ramp_down(vehicle, v_start=None, v_end=None, rate=1.0, disturbance=None, *, threshold=None,
              settle=None, window=None, progress=False, **wheel_rail):
    """The ramp-down test of the nonlinear vehicle (docs/nonlinear.md "The ramp-down test").

    From rest on a perfect track with the leading wheelset displaced by ``disturbance``, the
    vehicle runs ``settle`` seconds at ``v_start`` (onto its large cycle), then slows at
    ``rate`` until ``v_end``, or until the hunting has stopped (every wheelset's amplitude over
    the trailing ``window`` below ``threshold``), where the run ends.

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v_start : float, optional
        Start speed [m/s]; default ``defaults["ramp_down.start"]`` (1.1) times the linear
        critical speed.
    v_end : float, optional
        Lowest speed of the ramp [m/s], below ``v_start``; default
        ``defaults["ramp_down.end"]`` (0.3) times ``v_start``.
    rate : float
        Deceleration [m/s per s], > 0 (1 m/s per s, the published practice).
    disturbance : float, optional
        Initial lateral displacement of the leading wheelset [m]; default the flange
        clearance (or 5 mm without a flange in reach).
    threshold : float, optional
        Amplitude below which the vehicle does not hunt [m]; default
        ``defaults["ramp_down.threshold"]`` (0.5 mm).
    settle : float, optional
        Time at ``v_start`` before the ramp [s]; default ``defaults["ramp_down.settle"]``.
    window : float, optional
        The amplitude's trailing window [s]; default two periods of the linear hunting mode.
    progress : bool or None
        A progress bar over simulated time (True, False, None: on a terminal).
    **wheel_rail
        ``friction``, ``creep_law``, ``geometry``, ``flange_clearance`` [m],
        ``flange_stiffness`` [N/m]: the vehicle file's ``[wheel_rail]``, overridden by these.

    Returns
    -------
    RampDown

    Raises
    ------
    ValueError
        Bad arguments (a ramp whose end is not below its start, a rate <= 0, a ramp too long
        for the memory limit), a missing wheel-rail setting.
    railss.DerailmentError
        A wheelset beyond its flange during the ramp.

    Examples
    --------
    >>> import railss
    >>> ramp = railss.ramp_down("seed", friction=0.3, flange_clearance=0.0091,
    ...                         flange_stiffness=1.46e7)            # doctest: +SKIP
    >>> ramp.status, round(ramp.speed)                               # doctest: +SKIP
    ('stopped', 53)
    """
    vehicle = load_vehicle(vehicle)
    model = nonlinear_model_of(vehicle, wheel_rail)  # refuses a bad or missing setting first
    rate = _validate.number(rate, "rate", "m/s per s", positive=True)
    threshold = _validate.number(defaults["ramp_down.threshold"] if threshold is None
                                 else threshold, "threshold", "m", positive=True)
    settle = _validate.number(defaults["ramp_down.settle"] if settle is None else settle,
                              "settle", "s", minimum=0.0)
    for name, value in (("v_start", v_start), ("v_end", v_end)):
        if value is not None:
            _validate.speed(value, name)
    linear = critical_speed(vehicle)
    linear_speed = linear.speed if linear.status == "critical" else math.nan
    if v_start is None:
        if not math.isfinite(linear_speed):
            raise ValueError(f"{vehicle.name} has no linear critical speed in the range "
                             f"searched ({linear.status}): give v_start [m/s]")
        v_start = defaults["ramp_down.start"] * linear_speed
    v_start = _validate.speed(v_start, "v_start")
    v_end = defaults["ramp_down.end"] * v_start if v_end is None else v_end
    v_end = _validate.speed(v_end, "v_end")
    if v_end >= v_start:
        raise ValueError(f"the ramp must slow down: v_end = {v_end:g} m/s is not below "
                         f"v_start = {v_start:g} m/s")
    frequency = linear.frequency if linear.status == "critical" else 2.0  # Hz, for the window
    if window is None:
        window = 2.0 / frequency
    window = _validate.number(window, "window", "s", positive=True)
    clearance = model.law.flange_clearance
    if disturbance is None:
        disturbance = clearance if math.isfinite(clearance) else 0.005
    disturbance = _validate.number(disturbance, "disturbance", "m")
    duration = settle + (v_start - v_end) / rate
    # 50 samples per period of the hunting: the sampled maximum of a sine within 0.2 %;
    # a whole number of steps, so that the ramp ends at v_end
    count = duration * 50.0 * frequency
    _validate.check_size("the ramp", count, 8 * (2 * len(model.states) + 16),
                         hint="a faster rate or a shorter ramp", items="time steps")
    dt = duration / max(10, math.ceil(count * (1 - 1e-12)))
    n_w = model.lateral.size
    size = max(1, int(round(window / dt)))
    settled = int(round(settle / dt))

    def hunting_stopped(time, states):
        # after the settling, every wheelset's trailing amplitude below the threshold
        if time.size <= settled + size:
            return False
        recent = np.abs(states[model.lateral, -size:]).max()
        return recent < threshold

    def speed(time):
        return np.where(time < settle, v_start, v_start - rate * (time - settle))

    outputs = [model.states[k] for k in model.lateral] + [f"Y_{name[3:]}" for name in (
        model.states[k] for k in model.lateral)] + ["v"]
    response = simulate_nonlinear(
        vehicle, speed, None, duration, {model.states[model.lateral[0]]: disturbance}, dt=dt,
        outputs=outputs, progress=progress, stop=hunting_stopped, **wheel_rail)
    t, values = response.time, response.outputs
    lateral, guiding, v = values[:n_w], values[n_w:2 * n_w], values[-1]
    amplitude = _trailing_max(np.abs(lateral), size)
    from scipy.integrate import cumulative_trapezoid  # noqa: E402

    distance = cumulative_trapezoid(v, t, initial=0.0)
    rms = _trailing_rms(guiding, distance, GUIDING_WINDOW)
    table = pd.DataFrame({"time": t, "speed": v})
    for i in range(n_w):
        table[f"amplitude_w{i + 1}"] = amplitude[i]
    for i in range(n_w):
        table[f"sum_Y_rms_w{i + 1}"] = rms[i]
    status, stop_speed = _outcome(t, v, np.abs(lateral).max(axis=0), threshold, settle, size)
    law = model.law
    return RampDown(
        table=table, speed=stop_speed, status=status, vehicle=vehicle.name, v_start=v_start,
        v_end=v_end, rate=rate, threshold=threshold, window=window, settle=settle,
        linear_speed=linear_speed,
        creep_law=law.creep_law, friction=law.friction, flange_clearance=law.flange_clearance,
        flange_stiffness=law.flange_stiffness, geometry=law.geometry, response=response)


def _outcome(t, v, motion, threshold, settle, size):
    """The status, and the speed at the last instant the motion (the largest ``|y_w|`` of the
    wheelsets at each sample) reaches the threshold: after it, the vehicle no longer hunts."""
    ramp = np.flatnonzero(t >= settle)
    start = ramp[0] if ramp.size else t.size - 1
    if motion[start:start + size].max() < threshold:
        return "no hunting", math.nan
    above = start + np.flatnonzero(motion[start:] >= threshold)
    # counted in samples, as the run's stop test: stopped when the last `size` are below
    if t.size - 1 - above[-1] < size:
        return "still hunting", math.nan  # reached the threshold within the last window
    return "stopped", float(v[above[-1]])
