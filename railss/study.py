"""The stability study: every number of the report, computed through the public API, as data.

:class:`StabilityStudy` holds the choices (speed and conicity grids, the speeds of the Bode
plots and time responses, the track class, and the policy that picks speeds from the critical
speed); :meth:`StabilityStudy.run` computes and returns a :class:`StabilityResults`, the way
pvlib's ``ModelChain`` fills its results. Nothing here draws or writes: the report
(:mod:`railss.report_html`) renders a results object.

    >>> import railss
    >>> results = railss.StabilityStudy("seed", n_speeds=40).run()   # doctest: +SKIP
    >>> results.critical_speed.speed                                  # doctest: +SKIP
    60.98...
"""

import dataclasses
import math
import os
import time
import typing
import warnings

import numpy as np
import pandas as pd

from . import _validate
from ._progress import progress_bar
from .config import defaults
from .contact import (ContactGeometry, EquivalentConicity, contact_geometry,
                      equivalent_conicity)
from .contact.parameters import PARAMETER_Y
from .model import layout_coordinates, linear_model, state_space
from .model.nonlinear_system import nonlinear_model_of
from .response import (CARBODY_OUTPUTS, WHEELSET_OUTPUTS, DerailmentError, UnstableWarning,
                       check_frequency_response_size, check_simulation_size, default_dt,
                       frequency_response, rms_response, ride_index, simulate)
from .stability import (AmplitudeSweep, critical_speed, critical_speed_amplitude,
                        critical_speed_sweep, growth_rate, modes, pole_locus, sensitivity,
                        stability_map)
from .stability.parametric import check_map_size, sensitivity_parameters as sensitivity_names
from .track import random_profile, track_psd
from .vehicle_file import load_vehicle

if typing.TYPE_CHECKING:  # for the annotations: railss.hunting imports numba, when needed
    from .hunting import NonlinearCriticalSpeed, RampDown

__all__ = ["StabilityStudy", "StabilityResults", "speed_grid", "conicity_grid",
           "TIME_OUTPUTS"]

#: Outputs of the time responses (those the vehicle's layout has).
TIME_OUTPUTS = ("y_w1", "psi_w1", "y_c_ddot")


def speed_grid(v_min=None, v_max=None, n=None):
    """The study's speed grid: ``n`` speeds evenly from ``v_min`` to ``v_max``.

    Parameters
    ----------
    v_min, v_max : float, optional
        Lowest and highest speed [m/s]; default ``defaults["study.v_range"]``.
    n : int, optional
        Number of speeds; default ``defaults["study.n_speeds"]``.

    Returns
    -------
    ndarray
        Speeds [m/s], the ``speeds`` of :class:`StabilityStudy` (``railss report --v-min
        --v-max``).
    """
    low, high = defaults["study.v_range"]
    low, high = _validate.speed_range(low if v_min is None else v_min,
                                      high if v_max is None else v_max)
    n = _validate.count(defaults["study.n_speeds"] if n is None else n, "n", minimum=2)
    _validate.check_size("the speed grid", n, 8, hint="fewer speeds", items="speeds")
    return np.linspace(low, high, n)


def conicity_grid(gamma_min=None, gamma_max=None, n=None):
    """The study's conicity grid: ``n`` values evenly from ``gamma_min`` to ``gamma_max``.

    Parameters
    ----------
    gamma_min, gamma_max : float, optional
        Lowest and highest effective conicity [-]; default ``defaults["study.gamma_range"]``.
    n : int, optional
        Number of values; default ``defaults["study.n_conicities"]``.

    Returns
    -------
    ndarray
        Conicities [-], the ``conicities`` of :class:`StabilityStudy` (``--gamma-min
        --gamma-max``).
    """
    low, high = defaults["study.gamma_range"]
    low = _validate.number(low if gamma_min is None else gamma_min, "gamma_min", "-", minimum=0)
    high = _validate.number(high if gamma_max is None else gamma_max, "gamma_max", "-",
                            minimum=0)
    n = _validate.count(defaults["study.n_conicities"] if n is None else n, "n", minimum=2)
    _validate.check_size("the conicity grid", n, 8, hint="fewer conicities",
                         items="conicities")
    return np.linspace(low, high, n)


def _grid(values, name, positive):
    grid = _validate.array(values, name, finite=False).ravel()
    if len(grid) < 2 or not np.all(np.isfinite(grid)) or np.any(np.diff(grid) <= 0):
        ends = f"{grid[0]:g} to {grid[-1]:g}, {grid.size} values" if grid.size else "none"
        raise ValueError(f"{name} must be at least two increasing finite values, got {ends}")
    if positive:
        _validate.speeds(grid, name)
    if not positive and grid[0] < 0:
        raise ValueError(f"{name} must not be negative, got {grid[0]:g}")
    return grid


def _bode_hz(value):
    """``(lowest [Hz], highest [Hz], count)`` of the frequency responses, checked."""
    message = (f"bode_hz must be (lowest > 0, highest, count >= 2) [Hz], got "
               f"{_validate.show(value)}")
    if isinstance(value, (str, bytes)) or not hasattr(value, "__len__") or len(value) != 3:
        raise ValueError(message)
    low = _validate.number(value[0], "bode_hz: the lowest frequency", "Hz", positive=True)
    high = _validate.number(value[1], "bode_hz: the highest frequency", "Hz", positive=True)
    count = _validate.count(value[2], "bode_hz: the count", minimum=2)
    if not low < high:
        raise ValueError(message + ": need lowest < highest")
    return low, high, count


def _tuple_of_speeds(values, name):
    if values is None:
        return None
    return tuple(float(v) for v in np.atleast_1d(_validate.speeds(values, name)))


@dataclasses.dataclass(frozen=True, eq=False)
class StabilityResults:
    """What :meth:`StabilityStudy.run` computed; every field is a public API result.

    Attributes
    ----------
    study : StabilityStudy
        The choices the results were computed with (``study.vehicle`` the vehicle).
    critical_speed : CriticalSpeed
        :func:`railss.critical_speed` over the study's speed range [m/s].
    locus : PoleLocus
        :func:`railss.pole_locus` over ``study.speeds`` [m/s]; poles [1/s].
    modes : dict of float to ModeTable
        :func:`railss.modes` at each of ``mode_speeds``, keyed by speed [m/s].
    sweep : CriticalSpeedSweep
        :func:`railss.critical_speed_sweep` over ``study.conicities`` ("gamma"): ``value``
        [-], ``critical_speed`` [m/s], ``frequency`` [Hz], ``wavelength`` [m], ``mode``,
        ``status``; its ``to_pandas()`` has the context as constant columns, so that a copy
        read back from CSV plots as it is: ``parameter``, ``unit``, ``description``,
        ``vehicle``, ``v_min``, ``v_max`` [m/s].
    stability_map : StabilityMap
        :func:`railss.stability_map` over ``study.speeds`` x ``study.conicities``.
    sensitivity : SensitivityTable or None
        :func:`railss.sensitivity` (elasticities [-], critical speeds [m/s]; its
        ``to_pandas()`` has the columns ``vehicle``, ``base_critical_speed`` [m/s] and
        ``rel_step`` [-]); None when the vehicle has no critical speed in the range (the
        sensitivity is then undefined).
    frequency_responses : dict of float to control.FrequencyResponseData
        :func:`railss.frequency_response` (track input, every wheelset and carbody output the
        layout has, per metre of track) at each of ``bode_speeds``, keyed by speed [m/s];
        frequencies ``study.bode_hz`` [Hz]. Each one's ``title`` names its speed.
    time_responses : dict of float to control.TimeResponseData
        :func:`railss.simulate` from rest on the study's random track, at each of
        ``time_speeds``, keyed by speed [m/s]; time [s], outputs :data:`TIME_OUTPUTS` [m,
        rad, m/s^2]. Each one's ``title`` names its speed. Where the vehicle is unstable it
        stops once its fastest mode has grown by ``study.growth_limit``.
    ride : pandas.DataFrame or None
        At each of ``bode_speeds``: ``speed`` [m/s], ``speed_kmh`` [km/h], ``status``,
        :func:`railss.ride_index` ``ride_index`` (carbody centre) and
        ``ride_index_over_bogie`` (x = l) [-], :func:`railss.rms_response`
        ``rms_carbody_acceleration`` [m/s^2] and ``rms_wheelset_lateral_mm`` [mm]; NaN where
        unstable. None for a layout without a carbody.
    mode_speeds, bode_speeds, time_speeds : tuple of float
        The speeds [m/s] chosen (given, or by the policy of :class:`StabilityStudy`).
    speed_labels : dict of float to str
        Where each of those speeds lies: ``"below critical, 0.8 v_c"``, ``"1.05 v_c,
        unstable"``, ``"top of the range, stable"``.
    growth_rate : dict of float to float
        :func:`railss.growth_rate` at each of those speeds [1/s]: the vehicle is stable at a
        speed where it is <= 0, decided from that speed's own poles.
    elapsed : float
        Wall time of :meth:`StabilityStudy.run` [s].
    contact_geometry : ContactGeometry or None
        When the vehicle has a :attr:`railss.Vehicle.contact_pair`: :func:`railss.contact_geometry`
        of that pair with the vehicle's ``r0``, over lateral displacements ``y`` [m] from -12 to
        12 mm (the geometry its contact keys were derived from); lengths [m], angles [rad].
        None otherwise.
    contact_conicity : EquivalentConicity or None
        :func:`railss.equivalent_conicity` of that geometry at ``study.contact_amplitudes``:
        columns ``amplitude`` [m], ``conicity`` and ``conicity_regression`` [-], ``centre``
        [m], ``wavelength`` [m]; NaN beyond the flange or the table. None without a pair.
    contact_critical_speed : AmplitudeSweep or None
        :func:`railss.critical_speed_amplitude` on that conicity over the study's speed range:
        ``amplitude`` [m], ``conicity`` [-], ``critical_speed`` [m/s], ``frequency`` [Hz],
        ``mode``, ``status``. None without a pair.
    nonlinear_critical_speed : NonlinearCriticalSpeed or None
        When the study's ``nonlinear`` is on (the vehicle has a ``[wheel_rail]`` table):
        :func:`railss.nonlinear_critical_speed` by continuation from ``study.v_min`` (its
        ``cycles`` the branches, its ``speed``, ``linear_speed`` and ``gap`` [m/s]). None
        otherwise.
    nonlinear_ramp : RampDown or None
        :func:`railss.ramp_down` from 1.1 times that linear critical speed
        (``defaults["ramp_down.start"]``) at ``study.ramp_rate``; None when the nonlinear part
        is off, or when the ramp was not run or derailed (``nonlinear_ramp_note`` says which).
    nonlinear_ramp_note : str or None
        Why there is no ramp-down although the nonlinear part is on, else None.
    nonlinear_cycle : int or None
        The row of the branch table whose cycle is drawn (:func:`railss.hunting.hunting_cycle`); None without
        a stable cycle.
    nonlinear_orbit : control.TimeResponseData or None
        That cycle over one period (:meth:`railss.LimitCycles.orbit`): time [s], outputs
        ``y_w1 ..`` [m], ``psi_w1 ..`` [rad], their rates, the guiding forces ``Y_1 ..`` [N].
    """

    study: "StabilityStudy"
    critical_speed: object
    locus: object
    modes: dict
    sweep: object
    stability_map: object
    sensitivity: object
    frequency_responses: dict
    time_responses: dict
    ride: pd.DataFrame | None
    mode_speeds: tuple
    bode_speeds: tuple
    time_speeds: tuple
    speed_labels: dict
    growth_rate: dict
    elapsed: float = math.nan
    contact_geometry: ContactGeometry | None = None
    contact_conicity: EquivalentConicity | None = None
    contact_critical_speed: AmplitudeSweep | None = None
    nonlinear_critical_speed: "NonlinearCriticalSpeed | None" = None
    nonlinear_ramp: "RampDown | None" = None
    nonlinear_ramp_note: str | None = None
    nonlinear_cycle: int | None = None
    nonlinear_orbit: object = None

    @property
    def vehicle(self):
        """The vehicle studied (``study.vehicle``)."""
        return self.study.vehicle

    def is_stable(self, v):
        """Whether the vehicle is stable at one of the study's speeds ``v`` [m/s]."""
        return self.growth_rate[float(v)] <= 0

    @property
    def ride_headline(self):
        """The ride index at the highest stable Bode speed: ``{"speed" [m/s], "track",
        "value" [-], "x" [m], "z" [m]}``, or None."""
        if self.ride is None:
            return None
        stable = self.ride[self.ride["status"] == "stable"]
        if not len(stable):
            return None
        best = stable.iloc[-1]
        return {"speed": float(best["speed"]), "track": self.study.track,
                "value": float(best["ride_index"]), "x": 0.0, "z": 0.0}


class StabilityStudy:
    """Every choice of a vehicle's stability study, and :meth:`run` to compute it.

    Defaults come from :data:`railss.config.defaults` (keys ``study.*``) when the study is
    made.

    Parameters
    ----------
    vehicle : Vehicle or str or path-like
        A Vehicle, a preset name or a vehicle TOML file path.
    speeds : array_like, optional
        Increasing speeds [m/s] of the speed sweeps (pole locus, damping, stability map);
        their ends are the range searched for the critical speed. Default :func:`speed_grid`
        (``n_speeds`` speeds over ``study.v_range``).
    conicities : array_like, optional
        Increasing effective conicities [-] of the critical speed sweep and the stability map.
        Default :func:`conicity_grid`.
    bode_speeds : sequence of float, optional
        Speeds of the frequency responses and the ride index [m/s]. Default: 0.5, 0.75 and
        0.95 of the critical speed (rounded to 1 m/s, at least the lowest speed), or a third,
        two thirds and the top of the range when there is no critical speed.
    time_speeds : sequence of float, optional
        Speeds of the time responses [m/s]. Default: the mode speeds.
    mode_speeds : sequence of float, optional
        Speeds of the mode tables [m/s]. Default: 0.8, 1.0 and 1.05 times the critical speed
        (the last only when within the range), or a third, two thirds and the top of the
        range when there is none.
    track : str, optional
        Track class of the ride index and the random time input (:func:`railss.track_psd`);
        default ``defaults["study.track"]``.
    n_speeds : int, optional
        Number of speeds of the default grid (``speeds`` not given).
    sensitivity_parameters : sequence of str, optional
        Parameters of the sensitivity; default every non-zero numeric parameter.
    bode_hz : (float, float, int), optional
        Lowest and highest frequency [Hz] and count (log-spaced) of the frequency responses.
    duration : float, optional
        Simulated time of each time response [s].
    growth_limit : float, optional
        Where unstable, a time response stops when its fastest mode has grown by this factor
        [-], > 1.
    track_seed : int, optional
        Seed of the random track of the time responses.
    contact_amplitudes : array_like, optional
        Wheelset lateral amplitudes [m] of the equivalent conicity and the critical speed
        versus amplitude, computed only when the vehicle has a contact pair (docs/contact.md
        section 6). Default 0.5 to 8 mm every 0.5 mm.
    nonlinear : bool or None, optional
        The nonlinear hunting (limit cycles by continuation, the nonlinear critical speed, a
        ramp-down; docs/limit_cycles.md) with the settings of the vehicle's ``[wheel_rail]``
        table. None (default): when the vehicle has that table; its settings incomplete, the
        part is skipped and :attr:`nonlinear_skipped` says why. True: needs the table and
        complete settings (refused otherwise). False: never. Slow: seconds to minutes.
    ramp_rate : float, optional
        Deceleration of the ramp-down [m/s per s], > 0; default :func:`railss.ramp_down`'s
        (1 m/s per s, the published practice; a faster ramp is shorter and lags the fold
        more).

    Raises
    ------
    ValueError, railss.VehicleError
        Invalid options or vehicle, before anything is computed.
    """

    def __init__(self, vehicle, speeds=None, conicities=None, *, bode_speeds=None,
                 time_speeds=None, mode_speeds=None, track=None, n_speeds=None,
                 sensitivity_parameters=None, bode_hz=None, duration=None, growth_limit=None,
                 track_seed=None, contact_amplitudes=None, nonlinear=None, ramp_rate=None):
        #: How the vehicle was given, when by name or file (the report's command repeats it).
        self.source = str(vehicle) if isinstance(vehicle, (str, os.PathLike)) else None
        self.vehicle = load_vehicle(vehicle)
        # Every argument is checked here, sizes included, so that run() refuses nothing that
        # could have been refused before the first computation.
        if n_speeds is not None:
            n_speeds = _validate.count(n_speeds, "n_speeds", minimum=2)
        self.conicities = _grid(conicity_grid() if conicities is None else conicities,
                                "conicities", positive=False)
        model = linear_model(self.vehicle)
        if speeds is None:  # the map's size before its speed grid is made
            check_map_size(model, len(self.conicities), defaults["study.n_speeds"]
                           if n_speeds is None else n_speeds)
        self.speeds = _grid(speed_grid(n=n_speeds) if speeds is None else speeds, "speeds",
                            positive=True)
        check_map_size(model, len(self.conicities), len(self.speeds))
        self.bode_speeds = _tuple_of_speeds(bode_speeds, "bode_speeds")
        self.time_speeds = _tuple_of_speeds(time_speeds, "time_speeds")
        self.mode_speeds = _tuple_of_speeds(mode_speeds, "mode_speeds")
        self.track = str(defaults["study.track"] if track is None else track)
        track_psd(self.track)  # an unknown class fails here, not half-way through run()
        self.sensitivity_parameters = (None if sensitivity_parameters is None else tuple(
            sensitivity_names(self.vehicle, sensitivity_parameters)))
        self.bode_hz = _bode_hz(defaults["study.bode_hz"] if bode_hz is None else bode_hz)
        # every frequency response of the study, kept together: at most three default speeds
        check_frequency_response_size(
            self.bode_hz[2] * len(self.bode_speeds or (0, 0, 0)),
            len(self.outputs(WHEELSET_OUTPUTS + CARBODY_OUTPUTS)),
            what="the frequency responses of the study")
        self.duration = _validate.number(
            defaults["study.duration"] if duration is None else duration, "duration", "s",
            positive=True)
        self.growth_limit = _validate.number(
            defaults["study.growth_limit"] if growth_limit is None else growth_limit,
            "growth_limit", "-")
        if not self.growth_limit > 1:  # log(growth_limit) is the time it may grow for
            raise ValueError(f"growth_limit must be a factor > 1 [-] (an unstable time "
                             f"response stops when its fastest mode has grown by it; default "
                             f"{defaults['study.growth_limit']:g}), got "
                             f"{_validate.show(self.growth_limit)}")
        self.track_seed = _validate.count(
            defaults["study.track_seed"] if track_seed is None else track_seed, "track_seed",
            minimum=0)
        self.contact_amplitudes = _grid(np.arange(1, 17) * 0.5e-3 if contact_amplitudes is None
                                        else contact_amplitudes, "contact_amplitudes",
                                        positive=False)
        if not 0 < self.contact_amplitudes[0] <= self.contact_amplitudes[-1] <= 0.05:
            raise ValueError(f"contact_amplitudes must be in (0, 0.05] m, got "
                             f"{self.contact_amplitudes[0]:g} to "
                             f"{self.contact_amplitudes[-1]:g} (millimetres? give metres)")
        #: Whether run() computes the nonlinear hunting, and why not when the vehicle's
        #: [wheel_rail] settings are incomplete (None otherwise).
        self.nonlinear, self.nonlinear_skipped = self._nonlinear(nonlinear)
        #: The work limit of the continuation [right-hand sides]: a contact table's steep
        #: pieces make each point costly (docs/limit_cycles.md "Speed").
        self.nonlinear_evaluations = _validate.count(defaults["study.nonlinear_evaluations"],
                                                     'defaults["study.nonlinear_evaluations"]')
        self.ramp_rate = (None if ramp_rate is None else _validate.number(
            ramp_rate, "ramp_rate", "m/s per s", positive=True))

    def _nonlinear(self, nonlinear):
        """``(on, why skipped)``: the nonlinear option resolved against the vehicle's
        ``[wheel_rail]`` table, its settings checked now (not after the linear results)."""
        if not (nonlinear is None or isinstance(nonlinear, (bool, np.bool_))):
            raise ValueError(f"nonlinear must be True, False or None (when the vehicle has a "
                             f"[wheel_rail] table), got {_validate.show(nonlinear)}")
        nonlinear, vehicle = None if nonlinear is None else bool(nonlinear), self.vehicle
        if nonlinear is False or (nonlinear is None and not vehicle.wheel_rail):
            return False, None
        if not vehicle.wheel_rail:
            raise ValueError(f"nonlinear=True needs the vehicle's [wheel_rail] table (the "
                             f"settings of the nonlinear wheel-rail forces: friction, "
                             f"creep_law, geometry, flange_clearance, flange_stiffness); "
                             f"{vehicle.name!r} has none")
        try:
            nonlinear_model_of(vehicle, {})
        except ValueError as error:
            if nonlinear:
                raise ValueError(f"nonlinear=True: {error}") from None
            return False, str(error)
        return True, None

    def __repr__(self):
        return (f"StabilityStudy({self.vehicle.name!r}, {len(self.speeds)} speeds "
                f"{self.speeds[0]:g}-{self.speeds[-1]:g} m/s, {len(self.conicities)} "
                f"conicities {self.conicities[0]:g}-{self.conicities[-1]:g}, "
                f"track {self.track!r})")

    @property
    def v_min(self):
        """Lowest speed of the study [m/s]."""
        return float(self.speeds[0])

    @property
    def v_max(self):
        """Highest speed of the study [m/s]."""
        return float(self.speeds[-1])

    @property
    def omega(self):
        """Angular frequencies of the frequency responses [rad/s] (``bode_hz``)."""
        low, high, count = self.bode_hz
        return 2 * np.pi * np.geomspace(low, high, count)

    # -- the speed-choice policy ------------------------------------------------------------
    def default_mode_speeds(self, critical):
        """``[(speed [m/s], where)]`` below, at and above the critical speed, or at a third,
        two thirds and the top of the range when there is none (``where`` is a label)."""
        v_lo, v_hi = self.v_min, self.v_max
        if critical.status == "critical":
            v_c = critical.speed
            pairs = [(max(v_lo, 0.8 * v_c), "below critical, 0.8 v_c"), (v_c, "at critical, v_c")]
            above = min(v_hi, 1.05 * v_c)
            if above > v_c * (1 + 1e-6):
                pairs.append((above, "above critical, 1.05 v_c"))
            return pairs
        where = ("a third of the range", "two thirds of the range", "top of the range")
        return [(v_lo + (v_hi - v_lo) * f, text) for f, text in zip((1 / 3, 2 / 3, 1), where)]

    def default_bode_speeds(self, critical):
        """Speeds of the frequency responses and the ride index [m/s]: below the critical
        speed, or spread over the range when there is none."""
        v_lo, v_hi = self.v_min, self.v_max
        if critical.status == "critical":
            return tuple(sorted({max(v_lo, float(round(f * critical.speed)))
                                 for f in (0.5, 0.75, 0.95)}))
        return tuple(round(v_lo + (v_hi - v_lo) * f, 1) for f in (1 / 3, 2 / 3, 1.0))

    def outputs(self, names):
        """The outputs among ``names`` that the vehicle's layout has (a bogie has no
        carbody)."""
        have = set(layout_coordinates(self.vehicle.layout))
        return [n for n in names if n.removesuffix("_ddot").removesuffix("_dot") in have]

    # -- computing ----------------------------------------------------------------------------
    def run(self, progress=None):
        """Compute every result of the study.

        Parameters
        ----------
        progress : bool or None
            A tqdm progress bar on stderr: None (default) only when stderr is a terminal;
            True always; False never.

        Returns
        -------
        StabilityResults
        """
        started = time.perf_counter()
        vehicle, lo, hi = self.vehicle, self.v_min, self.v_max
        steps = ["critical speed", "pole locus", "conicity sweep", "stability map",
                 "sensitivity", "modes", "frequency responses", "time responses", "ride index"]
        if vehicle.contact_pair:
            steps.append("contact")
        if self.nonlinear:
            steps += ["limit cycles", "ramp-down"]
        bar = progress_bar(total=len(steps), desc="railss study", unit="step", leave=False,
                           progress=progress)
        begun = []

        def next_step():  # the previous step is done; show the next one's name
            if begun:
                bar.update(1)
            bar.set_postfix_str(steps[len(begun)])
            begun.append(True)

        try:
            next_step()
            critical = critical_speed(vehicle, v_min=lo, v_max=hi)
            # the speeds follow from the critical speed; then the time responses' sizes are
            # known: refused now, not after the sweeps
            policy = dict((v, where) for v, where in self.default_mode_speeds(critical))
            mode_speeds = self.mode_speeds or tuple(policy)
            time_speeds = self.time_speeds or mode_speeds
            bode_speeds = self.bode_speeds or self.default_bode_speeds(critical)
            every = sorted(set(mode_speeds) | set(time_speeds) | set(bode_speeds))
            rates = dict(zip(every, np.atleast_1d(growth_rate(vehicle, every)).tolist()))
            labels = {v: self._label(v, critical, policy.get(v), rates[v]) for v in every}
            profile = random_profile(self.track, seed=self.track_seed)
            self._check_time_responses(time_speeds, rates, profile)
            next_step()
            locus = pole_locus(vehicle, self.speeds)
            next_step()
            sweep = critical_speed_sweep(vehicle, "gamma", self.conicities, v_min=lo, v_max=hi)
            next_step()
            smap = stability_map(vehicle, self.speeds, "gamma", self.conicities)
            next_step()
            table = None
            if critical.status == "critical":
                table = sensitivity(vehicle, self.sensitivity_parameters, v_min=lo, v_max=hi)

            next_step()
            mode_tables = {v: modes(vehicle, v) for v in mode_speeds}
            next_step()
            outputs = self.outputs(WHEELSET_OUTPUTS + CARBODY_OUTPUTS)
            with warnings.catch_warnings():  # the labels say where it is unstable
                warnings.simplefilter("ignore", UnstableWarning)
                responses = {v: frequency_response(vehicle, v, self.omega, outputs=outputs)
                             for v in bode_speeds}
                next_step()
                simulations = {v: simulate(vehicle, v, profile, self._duration(rates[v]),
                                           outputs=self.outputs(TIME_OUTPUTS))
                               for v in time_speeds}
            next_step()
            ride = self._ride(bode_speeds, rates)
            contact = (None, None, None)
            if vehicle.contact_pair:
                next_step()
                contact = self._contact()
            nonlinear = dict.fromkeys(("nonlinear_critical_speed", "nonlinear_ramp",
                                       "nonlinear_ramp_note", "nonlinear_cycle",
                                       "nonlinear_orbit"))
            if self.nonlinear:
                nonlinear.update(self._hunting(next_step))
            bar.update(1)
        finally:
            bar.close()
        return StabilityResults(
            study=self, critical_speed=critical, locus=locus, modes=mode_tables, sweep=sweep,
            stability_map=smap, sensitivity=table, frequency_responses=responses,
            time_responses=simulations, ride=ride, mode_speeds=tuple(mode_speeds),
            bode_speeds=tuple(bode_speeds), time_speeds=tuple(time_speeds),
            speed_labels=labels, growth_rate=rates, elapsed=time.perf_counter() - started,
            contact_geometry=contact[0], contact_conicity=contact[1],
            contact_critical_speed=contact[2], **nonlinear)

    def _hunting(self, next_step):
        """The nonlinear hunting: the branches and the nonlinear critical speed, the cycle the
        report draws, and the ramp-down (docs/limit_cycles.md)."""
        # numba and the continuation: imported for a vehicle with [wheel_rail] only
        from .hunting import hunting_cycle, nonlinear_critical_speed, ramp_down

        vehicle = self.vehicle
        next_step()
        result = nonlinear_critical_speed(vehicle, v_min=self.v_min,
                                          max_evaluations=self.nonlinear_evaluations)
        cycle = hunting_cycle(result)
        orbit = None if cycle is None else result.cycles.orbit(cycle)
        next_step()
        ramp, note = None, None
        if result.linear_speed is None:
            note = (f"no linear critical speed from {self.v_min:g} m/s up to "
                    f"{defaults['critical_speed.v_max']:g} m/s, so no speed above it to "
                    f"start from")
        else:
            options = {} if self.ramp_rate is None else {"rate": self.ramp_rate}
            try:
                ramp = ramp_down(vehicle, defaults["ramp_down.start"] * result.linear_speed,
                                 **options)
            except DerailmentError as error:  # a result in words, not a failed report
                note = f"it derailed: {error}"
        return {"nonlinear_critical_speed": result, "nonlinear_ramp": ramp,
                "nonlinear_ramp_note": note, "nonlinear_cycle": cycle,
                "nonlinear_orbit": orbit}

    def _contact(self):
        """The vehicle's wheel/rail pair: its geometry, conicity and critical speed versus
        amplitude (docs/contact.md sections 2, 3 and 6)."""
        vehicle, pair = self.vehicle, self.vehicle.contact_pair
        geometry = contact_geometry(pair["wheel"], pair["rail"], gauge=pair["gauge"],
                                    inclination=pair["inclination"],
                                    flange_back=pair["flange_back"], r0=vehicle.r0,
                                    y=PARAMETER_Y)
        with warnings.catch_warnings():  # NaN beyond the flange: the report says where
            warnings.simplefilter("ignore", UserWarning)
            conicity = equivalent_conicity(geometry, self.contact_amplitudes)
        speeds = critical_speed_amplitude(vehicle, conicity, v_min=self.v_min,
                                          v_max=self.v_max)
        return geometry, conicity, speeds

    @staticmethod
    def _label(v, critical, where, rate):
        """Where a speed lies: the policy's label, or its ratio to v_c; and its stability
        (from its own poles)."""
        state = "stable" if rate <= 0 else "unstable"
        if where is not None:  # a policy speed: around v_c it says where, else how it is
            return where if critical.status == "critical" else f"{where}, {state}"
        if critical.status == "critical":
            return f"{v / critical.speed:.3g} v_c, {state}"
        return state

    def _check_time_responses(self, speeds, rates, profile):
        """Refuse time responses that together would outgrow the memory limit (the guard of
        :func:`railss.simulate`, each at its duration and default time step)."""
        steps = sum(self._duration(rates[v]) / default_dt(self.vehicle, v, profile) + 1
                    for v in speeds)
        check_simulation_size(state_space(self.vehicle, speeds[0]), steps,
                              len(self.outputs(TIME_OUTPUTS)),
                              what="the time responses of the study",
                              hint="a shorter duration or fewer time_speeds")

    def _duration(self, rate):
        """The simulated time [s]: shorter where the fastest mode grows beyond the limit."""
        if rate > 0 and math.log(self.growth_limit) / rate < self.duration:
            return math.log(self.growth_limit) / rate
        return self.duration

    def _ride(self, speeds, rates):
        vehicle = self.vehicle
        if vehicle.layout != "vehicle":
            return None
        psd = track_psd(self.track)
        rows = []
        for v in speeds:
            row = {"speed": v, "speed_kmh": v * 3.6}
            if rates[v] <= 0:
                rms = rms_response(vehicle, v, psd, outputs=["y_c_ddot", "y_w1"])
                row.update(status="stable", ride_index=ride_index(vehicle, v, psd),
                           ride_index_over_bogie=ride_index(vehicle, v, psd, x=vehicle.l),
                           rms_carbody_acceleration=rms["y_c_ddot"],
                           rms_wheelset_lateral_mm=1e3 * rms["y_w1"])
            else:
                row.update(status="unstable: no stationary response", ride_index=math.nan,
                           ride_index_over_bogie=math.nan, rms_carbody_acceleration=math.nan,
                           rms_wheelset_lateral_mm=math.nan)
            rows.append(row)
        return pd.DataFrame(rows)
