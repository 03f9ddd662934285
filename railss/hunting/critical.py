"""The nonlinear critical speed: the lowest speed at which the vehicle hunts on a stable cycle
(docs/limit_cycles.md), by continuation of the limit cycles from the linear critical speed's
Hopf crossing (:func:`railss.limit_cycles`) or by the ramp-down test
(:func:`railss.ramp_down`).
"""

import dataclasses
import math

import numpy as np
import pandas as pd

from .. import _validate
from .._results import context_value
from ..config import defaults
from ..stability import critical_speed
from ..vehicle_file import load_vehicle
from ..model.nonlinear_system import nonlinear_model_of
from .cycles import NO_BRANCH, LimitCycles, centre_vehicle, limit_cycles
from .ramp import ramp_down

__all__ = ["NonlinearCriticalSpeed", "nonlinear_critical_speed", "hunting_cycle", "METHODS"]

#: The methods of :func:`nonlinear_critical_speed`.
METHODS = ("continuation", "ramp-down")


@dataclasses.dataclass(frozen=True)
class NonlinearCriticalSpeed:
    """The outcome of :func:`nonlinear_critical_speed`.

    Attributes
    ----------
    vehicle : str
        Name of the vehicle.
    method : {"continuation", "ramp-down"}
        How it was found.
    status : str
        ``"critical"``: a stable cycle was found (continuation) or the ramp's hunting stopped
        (ramp-down); ``"no stable cycle"``: the branches found have none; ``"no branch
        found"``: there is no branch (:attr:`LimitCycles.stopped` says why); ``"still
        hunting"`` or ``"no hunting"``: the ramp's own status (:class:`RampDown`).
    speed : float or None
        The nonlinear critical speed [m/s]: the lowest speed of a stable cycle on the branches
        found (continuation), or where the ramp's hunting stopped (ramp-down).
    amplitude : float or None
        That cycle's largest ``|y_w1|`` [m] (continuation).
    frequency : float or None
        That cycle's frequency [Hz] (continuation).
    linear_speed : float or None
        The vehicle's linear critical speed [m/s] (:func:`railss.critical_speed`).
    hopf : {"subcritical", "supercritical"} or None
        The centred run's Hopf bifurcation, from its branch's first cycles: a subcritical one
        has unstable cycles below its speed, and hunting may start there after a disturbance.
    centre_speed : float or None
        Where the branch starts (continuation) [m/s]: the linear critical speed of the
        nonlinear model's centred run (:func:`railss.hunting.cycles.centre_vehicle`), equal to
        ``linear_speed`` with uniform geometry; with a contact table, that of the table's
        conicity at the centre (``manchester``: 90.0 m/s at 0.111, where its linear model's
        equivalent conicity at 3 mm, 0.177, gives 77.4 m/s).
    cycles : LimitCycles or None
        The branches (continuation).
    ramp : RampDown or None
        The ramp-down (ramp-down).
    """

    vehicle: str
    method: str
    status: str
    speed: float | None
    amplitude: float | None
    frequency: float | None
    linear_speed: float | None
    hopf: str | None
    centre_speed: float | None = None
    cycles: LimitCycles | None = dataclasses.field(default=None, repr=False, compare=False)
    ramp: object = dataclasses.field(default=None, repr=False, compare=False)

    @property
    def gap(self):
        """``linear_speed - speed`` [m/s]: how far below the linear critical speed the
        vehicle can hunt (None unless both are known)."""
        if self.speed is None or self.linear_speed is None:
            return None
        return self.linear_speed - self.speed

    def to_pandas(self):
        """The result as a one-row DataFrame: ``vehicle``, ``method``, ``status``, ``speed``,
        ``linear_speed`` and ``gap`` [m/s], ``amplitude`` [m], ``frequency`` [Hz], ``hopf``
        (NaN where unknown)."""
        row = {key: getattr(self, key) for key in ("vehicle", "method", "status", "speed",
                                                   "linear_speed", "gap", "amplitude",
                                                   "frequency", "hopf", "centre_speed")}
        table = pd.DataFrame([{key: (math.nan if value is None else value)
                               for key, value in row.items()}])
        return table.astype({key: float for key in ("speed", "linear_speed", "gap",
                                                    "amplitude", "frequency",
                                                    "centre_speed")})

    def to_dict(self):
        """The result as plain values, JSON-ready (unknowns as None): the columns of
        :meth:`to_pandas`."""
        def plain(value):
            value = value.item() if hasattr(value, "item") else value  # numpy to Python
            return None if isinstance(value, float) and not math.isfinite(value) else value

        return {key: plain(value) for key, value in self.to_pandas().iloc[0].items()}

    def plot(self, **kwargs):
        """The bifurcation diagram with both critical speeds,
        :func:`railss.hunting_plot.bifurcation_plot` (continuation only); returns its
        Figure."""
        if self.cycles is None:
            raise ValueError("plot: a ramp-down result has no branches to draw; plot its "
                             "ramp (result.ramp.plot())")
        from ..hunting_plot import bifurcation_plot

        return bifurcation_plot(self, **kwargs)

    def __str__(self):
        """The result in words."""
        def speed(v):
            return f"{v:.2f} m/s ({v * 3.6:.1f} km/h)"

        lines = []
        if self.status == "critical":
            lines.append(f"nonlinear critical speed {speed(self.speed)} ({self.method})")
            if self.amplitude is not None:
                lines.append(f"  stable cycle there: {1000 * self.amplitude:.2f} mm of y_w1, "
                             f"{self.frequency:.3f} Hz")
        else:
            lines.append(f"no nonlinear critical speed: {self.status}")
        centre = self.centre_speed
        differs = centre is not None and self.linear_speed is not None and \
            abs(centre - self.linear_speed) > 1e-6 * centre
        if self.linear_speed is not None:
            lines.append(f"linear critical speed {speed(self.linear_speed)}"
                         + (f", {self.hopf} Hopf bifurcation" if self.hopf and not differs
                            else ""))
        if differs:
            lines.append(f"  the centred run of the contact table (its conicity at the centre) "
                         f"loses stability at {speed(centre)}"
                         + (f", {self.hopf} Hopf bifurcation" if self.hopf else ""))
        if self.gap is not None:
            lines.append(f"  gap {self.gap:.2f} m/s")
        return "\n".join(lines)


def nonlinear_critical_speed(vehicle, method="continuation", v_min=None, v_max=None, *,
                             branches="critical", max_points=None, max_evaluations=None,
                             progress=False,
                             **wheel_rail):
    """The nonlinear critical speed: the lowest speed at which the vehicle hunts on a stable
    limit cycle (docs/limit_cycles.md).

    ``"continuation"`` follows the branch of periodic solutions born at the centred run's
    critical Hopf crossing (:func:`railss.limit_cycles`; every crossing's with
    ``branches="all"``; the linear critical speed's with uniform geometry, the table's
    conicity at the centre with a contact table) and takes the lowest speed of a stable cycle
    on it: where the branch is subcritical this is its fold, found to 5e-3 m/s. ``"ramp-down"`` runs
    :func:`railss.ramp_down` and takes the speed at which its hunting stops (a ramp lags the
    fold).

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    method : {"continuation", "ramp-down"}
        How to find it.
    v_min, v_max : float, optional
        The continuation's speed range [m/s]: ``v_min`` as :func:`railss.limit_cycles`,
        ``v_max`` by default ``defaults["limit_cycles.range_above"]`` (1.2) times the centred
        run's critical speed: a stable branch that has climbed above it would give a lower
        stable cycle only by turning back, which a larger ``v_max`` follows.
    branches : {"critical", "all"}
        The centred run's critical crossing's branch only, or those of every Hopf crossing in
        the range.
    max_points : int, optional
        Points at most per branch; default ``defaults["limit_cycles.max_points"]`` (200).
    max_evaluations : int, optional
        The continuation's work limit in right-hand sides (:func:`railss.limit_cycles`).
    progress : bool or None
        A progress bar (True, False, None: on a terminal).
    **wheel_rail
        ``friction``, ``creep_law``, ``geometry``, ``flange_clearance`` [m],
        ``flange_stiffness`` [N/m]: the vehicle file's ``[wheel_rail]``, overridden by these.

    Returns
    -------
    NonlinearCriticalSpeed
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {_validate.show(method)}"
                         f"{_validate.suggest(str(method), METHODS)} (one of "
                         f"{', '.join(METHODS)})")
    vehicle = load_vehicle(vehicle)
    if method == "ramp-down":
        # the ramp's own range: v_min, v_max bound the continuation only (docs/limit_cycles.md)
        ramp = ramp_down(vehicle, progress=progress, **wheel_rail)
        stopped = ramp.status == "stopped"
        return NonlinearCriticalSpeed(
            vehicle=vehicle.name, method=method, status="critical" if stopped else ramp.status,
            speed=float(ramp.speed) if stopped else None, amplitude=None, frequency=None,
            linear_speed=(ramp.linear_speed if math.isfinite(ramp.linear_speed) else None),
            hopf=None, ramp=ramp)
    linear = critical_speed(vehicle, v_min=v_min)
    linear_speed = linear.speed if linear.status == "critical" else None
    if v_max is None:  # above where the branch starts: the centred run's critical speed
        centred = centre_vehicle(vehicle, nonlinear_model_of(vehicle, wheel_rail))
        centre = linear if centred is vehicle else critical_speed(centred, v_min=v_min)
        if centre.status == "critical":
            v_max = defaults["limit_cycles.range_above"] * centre.speed
    cycles = limit_cycles(vehicle, v_min, v_max, branches=branches, max_points=max_points,
                          max_evaluations=max_evaluations,
                          progress=progress, **wheel_rail)
    table = cycles.table
    hopf = None
    first = table[(table["kind"] == "hopf") & (table["speed"] == cycles.linear_speed)]
    if len(first):
        hopf = cycles.hopf[int(first["branch"].iloc[0])]
    found = dict(vehicle=vehicle.name, method=method, linear_speed=linear_speed, hopf=hopf,
                 centre_speed=cycles.linear_speed, cycles=cycles)
    stable = table[table["stable"]]  # a supercritical Hopf point with its stable cycles
    if cycles.status == NO_BRANCH or not len(stable):
        return NonlinearCriticalSpeed(
            status=NO_BRANCH if cycles.status == NO_BRANCH else "no stable cycle", speed=None,
            amplitude=None, frequency=None, **found)
    lowest = stable.loc[stable["speed"].idxmin()]
    return NonlinearCriticalSpeed(
        status="critical", speed=float(lowest["speed"]), amplitude=float(lowest["amplitude"]),
        frequency=float(lowest["frequency"]), **found)


def hunting_cycle(cycles):
    """The row of the limit cycle that the report draws (:func:`railss.hunting_plot.limit_cycle_plot`'s
    default): a stable cycle where the linear model says the vehicle is stable.

    Among the stable cycles below the linear critical speed (Hopf and fold points aside), the
    one whose speed is nearest the middle of the gap between the nonlinear and the linear
    critical speeds: there the centred run is stable to small disturbances by a margin of half
    the gap, yet the vehicle hunts on that cycle after a large one, and its Floquet multipliers
    are away from the fold's +1. Without such a cycle (a supercritical Hopf bifurcation: the
    stable cycles lie above the linear critical speed), the stable cycle of the lowest speed.

    Parameters
    ----------
    cycles : LimitCycles, NonlinearCriticalSpeed or pandas.DataFrame
        From :func:`railss.limit_cycles` or :func:`railss.nonlinear_critical_speed`, or the
        cycles' ``to_pandas()`` (read back from a file: ``linear_speed`` [m/s] from its
        constant column).

    Returns
    -------
    int or None
        A row of the table (for :meth:`LimitCycles.orbit`), or None when no cycle is stable.
    """
    linear = None
    if isinstance(cycles, NonlinearCriticalSpeed):  # its own (the vehicle's) linear speed
        linear, cycles = cycles.linear_speed, cycles.cycles
    table = (cycles if isinstance(cycles, pd.DataFrame) else cycles.to_pandas()).reset_index(
        drop=True)
    if not len(table):
        return None
    speed = table["speed"].to_numpy(float)
    stable = table["stable"].astype(str).str.lower().isin(("true", "1")).to_numpy()
    kind = table["kind"].fillna("").astype(str).to_numpy()
    candidates = stable & (kind != "hopf")  # a Hopf point's orbit is the centred run
    if not candidates.any():
        return None
    if linear is None:
        linear = context_value(table, "linear_speed")
    if linear is not None and math.isfinite(float(linear)):
        between = candidates & (kind == "") & (speed < float(linear))
        if between.any():
            middle = (speed[stable].min() + float(linear)) / 2
            return int(np.flatnonzero(between)[np.argmin(np.abs(speed[between] - middle))])
    return int(np.flatnonzero(candidates)[np.argmin(speed[candidates])])
