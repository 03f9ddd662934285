"""Stability over parameters (docs/model.md "Track input and stability"): the critical speed
over one parameter (:func:`critical_speed_sweep`) or over the amplitude-dependent equivalent
conicity (:func:`critical_speed_amplitude`, docs/contact.md section 6), the stability map over
(parameter x speed), the parameter value giving a wanted critical speed
(:func:`solve_parameter`) and the elasticities of the critical speed (:func:`sensitivity`).
Their results: :class:`CriticalSpeedSweep`, :class:`AmplitudeSweep`, :class:`StabilityMap` and
:class:`SensitivityTable`.
"""

import dataclasses
import math

import numpy as np
import pandas as pd
from scipy import optimize

from .. import _dense, _validate
from .._progress import progress_bar
from ..config import defaults
from ..model import linear_model
from ..vehicle import PARAMETER_GROUPS, PARAMETER_UNITS, parameter_names
from ..vehicle_file import load_vehicle
from .critical import critical_speed
from .spectrum import damping_ratio, max_growth, origin_floor
from .._results import ResultTable, context_value

__all__ = ["CriticalSpeedSweep", "AmplitudeSweep", "StabilityMap", "SensitivityTable",
           "critical_speed_sweep", "critical_speed_amplitude", "stability_map",
           "solve_parameter", "sensitivity"]

#: Largest number of state matrices eigen-solved in one batched call of :func:`stability_map`.
BATCH = 8192


_DESCRIPTIONS = {k: text for group in PARAMETER_GROUPS.values() for k, (_, text) in group.items()}
_critical = critical_speed  # solve_parameter's argument critical_speed hides the function


def _with(vehicle, names, value):
    return vehicle.replace(**dict.fromkeys(names, float(value)))


def _describe(names):
    """``name`` or ``name1=name2``, its unit and meaning, for messages and plot labels."""
    return "=".join(names), PARAMETER_UNITS[names[0]], _DESCRIPTIONS[names[0]]


@dataclasses.dataclass(frozen=True, eq=False)
class CriticalSpeedSweep(ResultTable):
    """The critical speed over the values of one parameter (:func:`critical_speed_sweep`).

    Column access ``sweep["critical_speed"]`` (a copy, ``pandas.Series``) and ``len(sweep)``
    work on the rows; for anything else DataFrame-like take :meth:`to_pandas`.

    Columns: ``value`` (in ``unit``); ``critical_speed`` [m/s], ``frequency`` [Hz] and
    ``wavelength`` [m] (NaN unless the status is ``"critical"``); ``mode``; ``status``.

    Attributes
    ----------
    parameter : str
        The parameter name (``"k_px=k_py"`` for several set together).
    unit : str
        Its unit.
    description : str
        What it is (:data:`railss.vehicle.PARAMETER_GROUPS`).
    vehicle : str
        Name of the vehicle.
    v_min, v_max : float or None
        The speed range searched [m/s] (None for a sweep over no values).
    """

    parameter: str
    unit: str
    description: str
    vehicle: str
    v_min: float | None = None
    v_max: float | None = None
    CONTEXT = ("parameter", "unit", "description", "vehicle", "v_min", "v_max")

    def plot(self, **kwargs):
        """Plot with :func:`railss.stability_plot.critical_speed_sweep_plot`; returns its
        Figure."""
        from ..stability_plot import critical_speed_sweep_plot

        return critical_speed_sweep_plot(self, **kwargs)


def critical_speed_sweep(vehicle, parameter, values, progress=False, **kwargs):
    """The critical speed for each value of one numeric parameter (the seed paper's section 5).

    Each value is a :func:`critical_speed` call of its own, so the sweep agrees with it point
    by point. docs/model.md "Track input and stability".

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    parameter : str or tuple of str
        Numeric parameter name (e.g. ``"gamma"``, the effective conicity [-]); several names are
        all set to the same value (e.g. ``("k_px", "k_py")``).
    values : array_like of float
        The parameter values, in the parameter's unit (:data:`railss.vehicle.PARAMETER_UNITS`).
    progress : bool or None
        A progress bar on stderr: True always, False (default) never, None only on a
        terminal.
    **kwargs
        Passed to :func:`critical_speed` (``v_min``, ``v_max`` [m/s], ``tol`` [m/s], ``n_grid``,
        ``method``: ``"grid"`` for speed over many values).

    Returns
    -------
    CriticalSpeedSweep
        Columns ``value``; ``critical_speed`` [m/s] and ``frequency`` [Hz] and ``wavelength``
        [m] (NaN unless the status is ``"critical"``); ``mode``; ``status``. ``parameter``,
        ``unit``, ``description``, ``vehicle``, ``v_min`` and ``v_max`` [m/s] are its
        attributes, and constant columns of ``to_pandas()``.

    Examples
    --------
    >>> import railss
    >>> sweep = railss.critical_speed_sweep("seed", "gamma", [0.02, 0.04, 0.1])
    >>> sweep["critical_speed"].round(1).tolist()
    [88.9, 61.0, 37.7]
    """
    vehicle = load_vehicle(vehicle)
    names = parameter_names(parameter)
    values = np.atleast_1d(_validate.array(values, "values", finite=False))
    rows, result = [], None
    for value in progress_bar(values, desc=f"critical speed over {'='.join(names)}",
                              progress=progress):
        result = critical_speed(_with(vehicle, names, value), **kwargs)
        rows.append({"value": float(value), **result.to_row()})
    table = pd.DataFrame(rows, columns=["value", "critical_speed", "frequency", "wavelength",
                                        "mode", "status"])
    name, unit, description = _describe(names)
    speeds = {} if result is None else {"v_min": result.v_min, "v_max": result.v_max}
    return CriticalSpeedSweep(table, parameter=name, unit=unit, description=description,
                              vehicle=vehicle.name, **speeds)


@dataclasses.dataclass(frozen=True, eq=False)
class StabilityMap:
    """Stability over a (parameter value x speed) grid (:func:`stability_map`).

    Attributes
    ----------
    vehicle : str
        Name of the vehicle.
    parameter : str
        The parameter name (``"k_px=k_py"`` for several set together).
    unit : str
        Its unit.
    description : str
        What it is (:data:`railss.vehicle.PARAMETER_GROUPS`).
    values : ndarray
        Parameter values, shape ``(n_values,)``.
    speeds : ndarray
        Forward speeds [m/s], shape ``(n_speeds,)``.
    max_real : ndarray
        Largest real part of the poles [1/s], shape ``(n_values, n_speeds)``.
    min_damping : ndarray
        Least damping ratio ``-Re(s)/|s|`` of the poles [-], same shape.
    growth : ndarray
        Largest ``Re(s) - RTOL |s|`` of the poles that are not neutral [1/s], same
        shape: > 0 unstable, the test :func:`critical_speed` uses. Its zero level is the
        stability boundary.
    """

    vehicle: str
    parameter: str
    unit: str
    description: str
    values: np.ndarray
    speeds: np.ndarray
    max_real: np.ndarray
    min_damping: np.ndarray
    growth: np.ndarray

    @property
    def unstable(self):
        """Boolean grid: True where a pole is in the right half-plane."""
        return self.growth > 0

    def to_pandas(self):
        """A long DataFrame that stands alone: one row per (value, speed) with ``value``,
        ``speed`` [m/s], ``max_real`` [1/s], ``min_damping`` [-] and ``unstable``, then the
        context ``vehicle``, ``parameter``, ``unit`` and ``description`` as constant
        columns."""
        value, speed = np.meshgrid(self.values, self.speeds, indexing="ij")
        return pd.DataFrame({"value": value.ravel(), "speed": speed.ravel(),
                             "max_real": self.max_real.ravel(),
                             "min_damping": self.min_damping.ravel(),
                             "unstable": self.unstable.ravel(), "vehicle": self.vehicle,
                             "parameter": self.parameter, "unit": self.unit,
                             "description": self.description})

    def to_frame(self):
        """The same as :meth:`to_pandas` (the older name)."""
        return self.to_pandas()

    def plot(self, **kwargs):
        """Plot with :func:`railss.stability_plot.stability_map_plot`; returns its Figure."""
        from ..stability_plot import stability_map_plot

        return stability_map_plot(self, **kwargs)


def check_map_size(model, n_values, n_speeds):
    """Refuse, before anything is built, a :func:`stability_map` too large for the memory
    limit (:func:`railss._validate.check_size`): per grid point its three results [8 bytes
    each], per value its ``A_0`` and ``A_1``, and the batch eigen-solved at once (at most
    :data:`BATCH` matrices, or one value's row of speeds): each ``A(v)``, the temporary it is
    summed from, the solver's copy, and its eigenvalues.

    ``model`` is the base vehicle's LinearModel (its number of states stands for every
    value's).
    """
    a0 = model.state_matrices[0]
    # in integers: the counts may be beyond a float (n_speeds = 10**400)
    points, n_values = int(n_values) * int(n_speeds), int(n_values)
    batch = min(points, max(BATCH, int(n_speeds))) * (3 * a0.nbytes + 16 * a0.shape[0])
    need = 3 * 8 * points + 2 * a0.nbytes * n_values + batch
    _validate.check_size("the stability map", points, need / points if points else 0.0,
                         hint="fewer speeds or values", items="grid points")


def stability_map(vehicle, speeds, parameter, values):
    """Largest real part and least damping ratio over a grid of parameter values and speeds.

    One linear model per value; then every ``A = A_0 + A_1 / v`` of the grid is built by
    broadcasting and eigen-solved in batched calls of at most :data:`BATCH` matrices (one call
    for grids up to that size; the limit bounds the memory). Values that change the number of
    states (a yaw damper's ``k_yd``: finite adds the dampers' strokes, ``inf`` removes them) are
    solved in one batch per number of states. docs/model.md "Wheel-rail forces" and
    "Track input and stability".

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    speeds : array_like of float
        Forward speeds [m/s], each > 0.
    parameter : str or tuple of str
        Numeric parameter name, e.g. ``"gamma"`` [-]; several names are set together.
    values : array_like of float
        Parameter values, in the parameter's unit.

    Returns
    -------
    StabilityMap

    Examples
    --------
    >>> import numpy as np, railss
    >>> smap = railss.stability_map("seed", np.linspace(10, 120, 50), "gamma",
    ...                             np.linspace(0.02, 0.4, 40))
    >>> smap.max_real.shape
    (40, 50)
    """
    vehicle = load_vehicle(vehicle)
    names = parameter_names(parameter)
    values = np.atleast_1d(_validate.array(values, "values", finite=False))
    speeds = np.atleast_1d(_validate.array(speeds, "speeds", "m/s", finite=False))
    if values.ndim != 1 or speeds.ndim != 1 or not (values.size and speeds.size):
        raise ValueError(f"speeds and values must be non-empty one-dimensional arrays, got "
                         f"shapes {speeds.shape} and {values.shape}")
    _validate.speeds(speeds)
    check_map_size(linear_model(vehicle), values.size, speeds.size)
    matrices = [linear_model(_with(vehicle, names, value)).state_matrices for value in values]
    inv_speed = 1.0 / speeds
    shape = (len(values), len(speeds))
    max_real, min_damping, growth = np.empty(shape), np.empty(shape), np.empty(shape)
    step = max(1, BATCH // len(speeds))
    # values may change the number of states (a yaw damper's k_yd: finite adds the dampers'
    # strokes, inf removes them): one stack, and its batches, per number of states
    sizes = np.array([m[0].shape[0] for m in matrices])
    for size in dict.fromkeys(sizes):
        rows = np.flatnonzero(sizes == size)
        a0 = np.stack([matrices[k][0] for k in rows])
        a1 = np.stack([matrices[k][1] for k in rows])
        for i in range(0, len(rows), step):
            block, at = slice(i, i + step), rows[i:i + step]
            poles_ = _dense.eigvals(a0[block, None] + a1[block, None] * inv_speed[:, None, None])
            max_real[at] = poles_.real.max(axis=-1)
            min_damping[at] = damping_ratio(poles_).min(axis=-1)
            growth[at] = max_growth(poles_, origin_floor(a0[block], a1[block], speeds))
    name, unit, description = _describe(names)
    return StabilityMap(vehicle.name, name, unit, description, values, speeds, max_real,
                        min_damping, growth)


def _status_text(result):
    if result.status == "critical":
        return f"{result.speed:.6g} m/s"
    if result.status == "stable":
        return f"stable up to {result.v_max:g} m/s"
    return f"unstable from {result.v_min:g} m/s"


def solve_parameter(vehicle, parameter, critical_speed, bracket=None, tol=None, **kwargs):
    """The value of a parameter for which the vehicle's critical speed is a given one.

    Brent's method on the parameter, each step a :func:`critical_speed` to ``tol / 10``
    (docs/model.md "Presets": the seed preset's ``k_px = k_py`` is calibrated this way).

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    parameter : str or tuple of str
        Parameter name; several names are all set to the same value.
    critical_speed : float
        The wanted critical speed [m/s], > 0.
    bracket : (float, float), optional
        Values of the parameter (in its unit) between which the critical speed passes the
        target. Default: a tenth and ten times the vehicle's value (which must then be > 0).
    tol : float, optional
        The critical speed at the returned value is within ``tol`` of the target [m/s]
        (default ``railss.defaults["critical_speed.tol"]``, 1e-3).
    **kwargs
        Passed to :func:`critical_speed` (``v_min``, ``v_max`` [m/s], ``n_grid``); ``v_max``
        defaults to ``max(2 * critical_speed, 150)``.

    Returns
    -------
    float
        The parameter value.

    Raises
    ------
    ValueError
        When the critical speed does not pass the target between the bracket's ends (the
        message gives the critical speed at each end); VehicleError for an unknown name.

    Examples
    --------
    >>> import railss
    >>> value = railss.solve_parameter("seed", ("k_px", "k_py"), 61.0, (3e5, 3e6))
    >>> float(f"{value:.4g}")
    1189000.0
    """
    vehicle = load_vehicle(vehicle)
    names = parameter_names(parameter)
    tol = _validate.number(defaults["critical_speed.tol"] if tol is None else tol, "tol", "m/s",
                           positive=True)
    target = _validate.number(critical_speed, "the wanted critical speed", "m/s", positive=True)
    kwargs.setdefault("v_max", max(2 * target, 150.0))
    name, unit, _ = _describe(names)

    if bracket is None:
        value = getattr(vehicle, names[0])
        if value <= 0:
            raise ValueError(f"{name} is {value:g} [{unit}]: give a bracket of values to "
                             f"search between")
        bracket = (value / 10, value * 10)

    def result_at(value):
        return _critical(_with(vehicle, names, value), tol=tol / 10, **kwargs)

    def miss(result):
        # Below the range counts as slower than any target, above it as faster.
        if result.status == "critical":
            return result.speed - target
        return -math.inf if result.status == "unstable" else math.inf

    low, high = (float(x) for x in bracket)
    ends = [result_at(x) for x in (low, high)]
    if not (miss(ends[0]) * miss(ends[1]) < 0):
        raise ValueError(
            f"target out of reach: the critical speed does not pass {target:g} m/s for {name}"
            f" between {low:g} and {high:g} [{unit}] (critical speed there: "
            f"{_status_text(ends[0])} and {_status_text(ends[1])}); widen or move the bracket")
    return optimize.brentq(lambda x: miss(result_at(x)), low, high,
                           xtol=1e-12 * max(abs(low), abs(high)), rtol=1e-7)


@dataclasses.dataclass(frozen=True, eq=False)
class SensitivityTable(ResultTable):
    """The elasticities of the critical speed (:func:`sensitivity`).

    Column access ``table["sensitivity"]`` (a copy, ``pandas.Series``) and ``len(table)``
    work on the rows; for anything else DataFrame-like take :meth:`to_pandas`.

    Columns: ``parameter``, ``value`` (its unit), ``unit``, ``description``,
    ``critical_speed_minus`` and ``critical_speed_plus`` [m/s] (at ``p (1 -+ h)``, NaN when
    not critical) and ``sensitivity`` [-], by ``|sensitivity|``, largest first.

    Attributes
    ----------
    vehicle : str
        Name of the vehicle.
    base_critical_speed : float
        The vehicle's own critical speed ``v_cr(p)`` [m/s].
    rel_step : float
        The relative step ``h`` [-].
    """

    vehicle: str
    base_critical_speed: float
    rel_step: float
    CONTEXT = ("vehicle", "base_critical_speed", "rel_step")

    def plot(self, **kwargs):
        """Plot with :func:`railss.stability_plot.sensitivity_plot`; returns its Figure."""
        from ..stability_plot import sensitivity_plot

        return sensitivity_plot(self, **kwargs)


def sensitivity_parameters(vehicle, parameters=None):
    """The parameters of :func:`sensitivity` as a list of names, checked (an unknown name, or
    one whose value is zero or infinite, is refused); None: every numeric parameter of
    ``vehicle`` that is not zero and finite."""
    values = vehicle.parameters()
    if parameters is None:
        return [p for p, value in values.items() if value != 0 and math.isfinite(value)]
    if not isinstance(parameters, (str, list, tuple)):
        raise ValueError(f"parameters must be a parameter name or a sequence of names, got "
                         f"{_validate.show(parameters)}")
    names = list(parameter_names(parameters))
    zero = [p for p in names if values[p] == 0 or not math.isfinite(values[p])]
    if zero:
        raise ValueError(f"parameter(s) {', '.join(zero)} are zero or infinite: a "
                         "relative change of them is undefined")
    return names


def sensitivity(vehicle, parameters=None, rel_step=None, tol=None, progress=False, **kwargs):
    """Relative change of the critical speed per relative change of each parameter.

    The elasticity ``(p / v_cr) d v_cr / d p`` by central differences: ``(v_cr(p (1 + h)) -
    v_cr(p (1 - h))) / (2 h v_cr(p))``, ``h = rel_step``. docs/model.md "Track input and
    stability".

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    parameters : sequence of str, optional
        Numeric parameter names; default every numeric parameter that is not zero and finite
        (so the optional elements appear when fitted; ``k_yd = inf``, rigid mountings, does
        not).
    rel_step : float, optional
        Relative step ``h`` [-], ``0 < h < 1`` (default
        ``railss.defaults["sensitivity.rel_step"]``, 0.01).
    tol : float, optional
        Tolerance of each critical speed [m/s]; small, since differences of them are taken
        (default ``railss.defaults["sensitivity.tol"]``, 1e-6).
    progress : bool or None
        A progress bar on stderr: True always, False (default) never, None only on a
        terminal.
    **kwargs
        Passed to :func:`critical_speed` (``v_min``, ``v_max`` [m/s], ``n_grid``).

    Returns
    -------
    SensitivityTable
        Columns ``parameter``, ``value`` (its unit), ``unit``, ``description``,
        ``critical_speed_minus`` and ``critical_speed_plus`` [m/s] (at ``p (1 -+ h)``, NaN
        when not critical) and ``sensitivity`` [-], sorted by ``|sensitivity|``, largest
        first. ``vehicle``, ``base_critical_speed`` [m/s] (``v_cr(p)``) and ``rel_step`` are
        its attributes, and constant columns of ``to_pandas()``.

    Raises
    ------
    ValueError
        When the vehicle has no critical speed in the range, or a parameter given is zero or
        infinite.
    """
    vehicle = load_vehicle(vehicle)
    rel_step = _validate.number(defaults["sensitivity.rel_step"] if rel_step is None
                                else rel_step, "rel_step")
    tol = _validate.number(defaults["sensitivity.tol"] if tol is None else tol, "tol", "m/s",
                           positive=True)
    if not (0 < rel_step < 1):
        raise ValueError(f"rel_step must be between 0 and 1, got {_validate.show(rel_step)}")
    values = vehicle.parameters()
    names = sensitivity_parameters(vehicle, parameters)
    base = critical_speed(vehicle, tol=tol, **kwargs)
    if base.status != "critical":
        raise ValueError(f"vehicle {vehicle.name!r} has no critical speed in the range "
                         f"({_status_text(base)}): its sensitivity is undefined")

    def speed_at(name, factor):
        result = critical_speed(vehicle.replace(**{name: values[name] * factor}), tol=tol,
                                **kwargs)
        return result.speed if result.status == "critical" else math.nan

    rows = []
    for name in progress_bar(names, desc="sensitivity", progress=progress):
        minus, plus = speed_at(name, 1 - rel_step), speed_at(name, 1 + rel_step)
        rows.append({"parameter": name, "value": values[name], "unit": PARAMETER_UNITS[name],
                     "description": _DESCRIPTIONS[name], "critical_speed_minus": minus,
                     "critical_speed_plus": plus,
                     "sensitivity": (plus - minus) / (2 * rel_step * base.speed)})
    table = pd.DataFrame(rows)
    table = table.iloc[np.argsort(-table["sensitivity"].abs().fillna(-1).to_numpy(),
                                  kind="stable")].reset_index(drop=True)
    return SensitivityTable(table, vehicle=vehicle.name, base_critical_speed=base.speed,
                            rel_step=rel_step)


@dataclasses.dataclass(frozen=True, eq=False)
class AmplitudeSweep(ResultTable):
    """The critical speed at the equivalent conicity of each wheelset amplitude
    (:func:`critical_speed_amplitude`).

    Column access ``table["critical_speed"]`` (a copy, ``pandas.Series``) and ``len(table)``
    work on the rows; for anything else DataFrame-like take :meth:`to_pandas`.

    Columns (units in :attr:`UNITS`): ``amplitude`` [m], ``conicity`` [-], ``critical_speed``
    [m/s], ``frequency`` [Hz], ``mode``, ``status`` (NaN where the conicity is).

    Attributes
    ----------
    vehicle : str
        Name of the vehicle.
    v_min, v_max : float or None
        The speed range searched [m/s] (None when no amplitude has a conicity).
    wheel, rail : str or None
        The profiles of the conicity, when it names them.
    """

    vehicle: str
    v_min: float | None = None
    v_max: float | None = None
    wheel: str | None = None
    rail: str | None = None
    CONTEXT = ("vehicle", "v_min", "v_max", "wheel", "rail")
    #: The units of the columns.
    UNITS = {"amplitude": "m", "conicity": "-", "critical_speed": "m/s", "frequency": "Hz"}

    def plot(self, **kwargs):
        """Plot with :func:`railss.contact_plot.critical_speed_amplitude_plot`; returns its
        Figure."""
        from ..contact_plot import critical_speed_amplitude_plot

        return critical_speed_amplitude_plot(self, **kwargs)


def _profile_name(conicity, key):
    """``wheel`` or ``rail`` of an equivalent-conicity result or of its frame read back from
    CSV (:func:`railss._results.context_value`), as text; else None."""
    value = context_value(conicity, key)
    return None if value is None else str(value)


def critical_speed_amplitude(vehicle, conicity, progress=False, **kwargs):
    """The linear critical speed with ``gamma`` set to the equivalent conicity at each amplitude.

    The quasi-linear picture of the nonlinear wheelset (docs/contact.md section 6): where the
    curve dips below the small-amplitude critical speed, a large enough disturbance starts
    hunting at a lower speed.

    Parameters
    ----------
    vehicle : Vehicle or str
        The vehicle (its other parameters unchanged).
    conicity : EquivalentConicity or pandas.DataFrame
        From :func:`railss.equivalent_conicity`, or a frame of its columns ``amplitude`` [m]
        and ``conicity`` [-] (e.g. its ``to_pandas()`` read back from CSV; ``wheel`` and
        ``rail`` from its constant columns); rows with NaN conicity are kept, with NaN speeds.
    progress : bool or None
        A progress bar on stderr: True always, False (default) never, None only on a
        terminal.
    **kwargs
        Passed to :func:`railss.critical_speed` (``v_min``, ``v_max``, ``tol``).

    Returns
    -------
    AmplitudeSweep
        ``amplitude`` [m], ``conicity`` [-], ``critical_speed`` [m/s], ``frequency`` [Hz],
        ``mode``, ``status``; ``vehicle``, ``v_min``, ``v_max`` [m/s], ``wheel`` and ``rail``
        are its attributes, and constant columns of ``to_pandas()``.
    """
    vehicle = load_vehicle(vehicle)
    values = conicity["conicity"].to_numpy(float)
    finite = np.isfinite(values)
    sweep = critical_speed_sweep(vehicle, "gamma", values[finite], progress=progress, **kwargs)
    table = pd.DataFrame({"amplitude": conicity["amplitude"].to_numpy(float),
                          "conicity": values})
    for column in ("critical_speed", "frequency", "mode", "status"):
        full = np.full(values.size, np.nan, dtype=object if column in ("mode", "status")
                       else float)
        full[finite] = sweep[column].to_numpy()
        table[column] = full
    return AmplitudeSweep(table, vehicle=vehicle.name, v_min=sweep.v_min, v_max=sweep.v_max,
                          wheel=_profile_name(conicity, "wheel"),
                          rail=_profile_name(conicity, "rail"))
