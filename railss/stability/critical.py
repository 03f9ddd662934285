"""The linear critical speed (docs/stability.md, "Critical speed"; docs/model.md "Track input
and stability"): :func:`critical_speed` by the exact crossings (:func:`hopf_crossings`) or by a
grid search refined by :func:`railss.stability.crossings.newton`, and its result,
:class:`CriticalSpeed`.
"""

import dataclasses
import math
import warnings

import numpy as np
import pandas as pd

from .. import _validate
from ..config import defaults
from ..model import linear_model
from ..vehicle_file import load_vehicle
from .crossings import CROSSING_COLUMNS, CrossingTable, crossing_table, exact_crossings, newton
from .labels import eigenpair_label
from .spectrum import eigenpairs, growth_at, model_floor, off_axis_growth, unstable_count

__all__ = ["CriticalSpeed", "critical_speed"]

#: Eigenvalue solves at most in the grid method's refinement of one sign change (Newton's
#: method safeguarded by bisection); then the middle of the bracket is taken.
REFINE_STEPS = 60


@dataclasses.dataclass(frozen=True)
class CriticalSpeed:
    """The outcome of :func:`critical_speed`.

    Attributes
    ----------
    status : {"critical", "stable", "unstable"}
        ``"critical"``: a pole crosses into the right half-plane within the range;
        ``"stable"``: none does up to ``v_max``; ``"unstable"``: already unstable at ``v_min``.
    speed : float or None
        The lowest crossing speed [m/s]; None unless status is ``"critical"``.
    frequency : float or None
        Frequency ``|Im s|/2pi`` of the crossing pole at that speed [Hz].
    wavelength : float or None
        ``speed / frequency`` [m], the wavelength of the hunting motion along the track.
    intervals : tuple of (float, float)
        Every speed interval of instability found in the range [m/s].
    v_min, v_max : float
        The range searched [m/s].
    tol : float
        Tolerance of the crossing speeds [m/s] (the exact method refines them further).
    n_solves : int
        Number of eigenvalue problems solved.
    mode : str or None
        Label of the crossing mode (docs/stability.md); for ``"unstable"``, of the most
        unstable mode at ``v_min``; None for ``"stable"``.
    method : {"exact", "grid"}
        ``"exact"``: every crossing in the range was found (:func:`hopf_crossings`), so the
        intervals are complete; ``"grid"``: a search on a grid of speeds, which can miss an
        interval narrower than its step.
    crossings : CrossingTable or None
        The crossings the intervals were built from, as :func:`hopf_crossings` returns them
        (for the grid method: the sign changes it found and refined).
    """

    status: str
    speed: float | None
    frequency: float | None
    wavelength: float | None
    intervals: tuple
    v_min: float
    v_max: float
    tol: float
    n_solves: int
    mode: str | None = None
    method: str = "grid"
    crossings: CrossingTable | None = dataclasses.field(default=None, compare=False, repr=False)

    def to_row(self, missing=math.nan):
        """The result as a table row: ``critical_speed`` [m/s], ``frequency`` [Hz],
        ``wavelength`` [m] (each ``missing`` unless the status is ``"critical"``), ``mode`` and
        ``status``: the columns of :func:`railss.critical_speed_sweep` and of the parameter
        studies.
        """
        critical = self.status == "critical"
        return {"critical_speed": self.speed if critical else missing,
                "frequency": self.frequency if critical else missing,
                "wavelength": self.wavelength if critical else missing,
                "mode": self.mode, "status": self.status}

    def to_dict(self):
        """A JSON-ready dict of the result (the crossings as a list of records)."""
        out = {field.name: getattr(self, field.name) for field in dataclasses.fields(self)}
        out["intervals"] = [list(interval) for interval in self.intervals]
        if self.crossings is not None:
            table = self.crossings.to_pandas()[CROSSING_COLUMNS].drop(columns="pole")
            out["crossings"] = table.to_dict(orient="records")
        return out

    #: The context columns of :meth:`to_pandas`, after those of :meth:`to_row`.
    CONTEXT = ("vehicle", "v_min", "v_max", "method", "tol", "n_solves", "n_grid")

    def to_pandas(self):
        """The result as a one-row DataFrame that stands alone: the columns of
        :meth:`to_row` (``critical_speed`` [m/s], ``frequency`` [Hz], ``wavelength`` [m] NaN
        unless critical, ``mode``, ``status``), then the context ``vehicle``, ``v_min`` and
        ``v_max`` [m/s], ``method``, ``tol`` [m/s], ``n_solves`` and ``n_grid`` (0 for the
        exact method). The intervals and the crossings are in :meth:`to_dict` and
        :attr:`crossings` (``crossings.to_pandas()``)."""
        row = self.to_row()
        row.update({key: getattr(self, key) for key in self.CONTEXT})
        return pd.DataFrame([row])

    def plot(self, **kwargs):
        """Plot with :func:`railss.stability_plot.critical_speed_plot`; returns its Figure."""
        from ..stability_plot import critical_speed_plot

        return critical_speed_plot(self, **kwargs)

    @property
    def vehicle(self):
        """Name of the vehicle (that of :attr:`crossings`; None without them)."""
        return None if self.crossings is None else self.crossings.vehicle

    def __str__(self):
        """The result in words, as ``railss critical-speed`` prints it."""
        whole_range = len(self.intervals) == 1 and self.intervals[0][1] >= self.v_max
        spans = "  unstable between (m/s): " + ", ".join(
            f"{start:.1f}-{end:.1f}" for start, end in self.intervals)
        if self.method == "exact":
            how = "  (exact: every crossing of the imaginary axis in the range)"
        else:
            step = (self.v_max - self.v_min) / max(self.n_grid - 1, 1)
            how = (f"  (grid search, step {step:.3g} m/s: an interval of instability narrower "
                   f"than that can be missed)")
        if self.status == "stable":
            return (f"stable over the whole range {self.v_min:g}-{self.v_max:g} m/s (no pole "
                    f"crosses into the right half-plane)\n{how}")
        if self.status == "critical":
            lines = [f"linear critical speed {self.speed:.1f} m/s ({self.speed * 3.6:.1f} km/h)",
                     f"  crossing pole: {self.frequency:.3f} Hz, wavelength "
                     f"{self.wavelength:.2f} m",
                     f"  unstable mode: {self.mode}"]
        else:  # a finding: unstable from the lowest speed, whatever crosses further up
            lines = [f"UNSTABLE already at the lowest speed searched, {self.v_min:g} m/s: a "
                     f"critical speed, if there is one, lies below {self.v_min:g} m/s",
                     f"  most unstable mode there: {self.mode}",
                     self._crossings_text()]
        return "\n".join((lines if whole_range else lines + [spans]) + [how])

    def _crossings_text(self):
        """The crossings above an unstable lowest speed, in words, in order of speed."""
        span = f"{self.v_min:g}-{self.v_max:g} m/s"
        table = None if self.crossings is None else self.crossings.to_pandas()
        if table is None or len(table) == 0:
            return f"  no pole crosses the imaginary axis in {span}"
        table = table.sort_values("speed", kind="stable")
        words = ", ".join(f"{speed:.1f} {'destabilising' if direction > 0 else 'stabilising'}"
                          for speed, direction in zip(table["speed"], table["direction"]))
        count = f"{len(table)} crossing{'s' if len(table) > 1 else ''}"
        return f"  then {count} of the imaginary axis in {span}, at (m/s): {words}"

    @property
    def n_grid(self):
        """Number of grid speeds of a grid search (that of :attr:`crossings`); 0 for the exact
        method."""
        return int(self.crossings.n_grid or 0) if self.crossings is not None else 0


def _method(method, model):
    method = defaults["critical_speed.method"] if method is None else method
    if method not in ("auto", "exact", "grid"):
        raise ValueError(f"method must be 'exact', 'grid' or 'auto', got {method!r}")
    if method == "auto":
        largest = defaults["critical_speed.exact_max_states"]
        return "exact" if model.state_matrices[0].shape[0] <= largest else "grid"
    return method


def critical_speed(vehicle, v_min=None, v_max=None, tol=None, n_grid=None, method=None):
    """The linear critical speed: the lowest speed at which a pole crosses into Re(s) > 0.

    Two methods (docs/stability.md, "Critical speed"; docs/model.md "Track input and stability"):

    - ``"exact"``: every crossing of the imaginary axis in the range (:func:`hopf_crossings`),
      then the number of unstable poles between them, so the intervals of instability are
      complete whatever the range; the crossings' directions must account for every change of
      that number (else a RuntimeWarning).
    - ``"grid"``: the growth ``max Re(s) - RTOL |s|`` over the poles that are not neutral on
      ``n_grid`` speeds (one batched solve), every sign change refined by Newton's method on
      the crossing pole's ``Re s(v)`` with the analytic derivative ``ds/dv = -(w^H A_1 u) /
      (v^2 w^H u)``, safeguarded by bisection. A search: an interval of instability narrower
      than the grid step can be missed. Fast: for parameter studies.

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v_min, v_max : float, optional
        Speed range searched [m/s], ``0 < v_min < v_max`` (default
        ``railss.defaults["critical_speed.v_min"]``, ``["critical_speed.v_max"]``: 1 and
        150 m/s).
    tol : float, optional
        Absolute tolerance of the crossing speeds [m/s] (default ``["critical_speed.tol"]``,
        1e-3 m/s).
    n_grid : int, optional
        Number of grid speeds of the grid method (default ``["critical_speed.n_grid"]``, 8).
    method : {"exact", "grid", "auto"}, optional
        Default ``["critical_speed.method"]``, ``"auto"``: exact for vehicles of at most
        ``["critical_speed.exact_max_states"]`` (40) states, else the grid.

    Returns
    -------
    CriticalSpeed
        ``status`` is ``"stable"`` (not an error) when no pole crosses in the range.

    Examples
    --------
    >>> import railss
    >>> result = railss.critical_speed("seed")
    >>> round(result.speed, 1), result.mode, result.method
    (61.0, 'bogie hunting, in phase', 'exact')
    """
    v_min = defaults["critical_speed.v_min"] if v_min is None else v_min
    v_max = defaults["critical_speed.v_max"] if v_max is None else v_max
    tol = defaults["critical_speed.tol"] if tol is None else tol
    n_grid = defaults["critical_speed.n_grid"] if n_grid is None else n_grid
    v_min, v_max = _validate.speed_range(v_min, v_max)
    tol = _validate.number(tol, "tol", "m/s", positive=True)
    n_grid = _validate.count(n_grid, "n_grid", minimum=2)
    vehicle = load_vehicle(vehicle)
    model = linear_model(vehicle)
    v_min, v_max = float(v_min), float(v_max)
    if _method(method, model) == "exact":
        return _critical_exact(vehicle, model, v_min, v_max, tol)
    # before the grid is made: the speed, then A(v) and its eigen-solve, per grid speed (as
    # LinearModel.state_matrix counts them)
    _validate.check_size("the grid search", n_grid, 8 + 3 * model.state_matrices[0].nbytes,
                         hint="a smaller n_grid", items="grid speeds")
    return _critical_grid(vehicle, model, v_min, v_max, tol, int(n_grid))


def _critical_exact(vehicle, model, v_min, v_max, tol):
    rows, n_solves = exact_crossings(model, v_min, v_max)
    speeds = [row["speed"] for row in rows]
    # One speed inside each stretch between crossings (the ends of the range for the first
    # and the last): its count of unstable poles says whether the stretch is unstable.
    probes = np.array([v_min] + [0.5 * (a + b) for a, b in zip(speeds, speeds[1:])] + [v_max])
    counts = unstable_count(model, probes)
    n_solves += len(probes)
    change = [(2 if row["kind"] == "hopf" else 1) * row["direction"] for row in rows]
    if not rows:  # one stretch, probed at both ends
        change, counts = [0], counts
    if not np.array_equal(np.diff(counts), change):
        warnings.warn(
            f"{vehicle.name}: the unstable pole counts between the crossings "
            f"({counts.tolist()}) do not follow from their directions ({change}) in "
            f"{v_min:g}-{v_max:g} m/s: a crossing may be missing", RuntimeWarning, stacklevel=3)
    edges = [v_min] + speeds + [v_max]
    unstable = counts[: len(edges) - 1] > 0
    intervals = []
    for k in np.flatnonzero(unstable):
        start, end = edges[k], edges[k + 1]
        if intervals and intervals[-1][1] == start:
            intervals[-1] = (intervals[-1][0], end)
        else:
            intervals.append((start, end))
    table = crossing_table(rows, vehicle.name, v_min, v_max, "exact", n_solves)
    common = dict(intervals=tuple(intervals), v_min=v_min, v_max=v_max, tol=tol,
                  method="exact", crossings=table)
    first = rows[speeds.index(intervals[0][0])] if intervals and not unstable[0] else None
    return _result(model, bool(unstable[0]), first, n_solves, **common)


def _result(model, unstable_at_min, first, n_solves, **common):
    """The CriticalSpeed: ``"unstable"`` (labelled by the most unstable mode at ``v_min``),
    else ``"critical"`` at ``first``, the row of the first crossing into the right
    half-plane, else (``first`` None) ``"stable"``.
    """
    if unstable_at_min:
        v_min = common["v_min"]
        values, vectors = eigenpairs(model, v_min)
        k = int(np.argmax(off_axis_growth(values, model_floor(model, v_min))))
        return CriticalSpeed("unstable", None, None, None, n_solves=n_solves + 1,
                             mode=eigenpair_label(model, values, vectors, k), **common)
    if first is None:
        return CriticalSpeed("stable", None, None, None, n_solves=n_solves, **common)
    frequency = first["frequency"]
    wavelength = first["speed"] / frequency if frequency > 0 else math.inf
    return CriticalSpeed("critical", first["speed"], frequency, float(wavelength),
                         n_solves=n_solves, mode=first["mode"], **common)


def _refine_edge(model, lo, hi, growth_lo, growth_hi, tol):
    """:func:`newton` on the crossing pole's ``Re s(v)`` between grid speeds ``lo < hi`` whose
    growth changes sign, safeguarded by bisection on the growth. Returns ``(speed, pole, ds/dv,
    label, n_solves)``.
    """
    a0, a1, _ = model.state_matrices
    up = growth_hi > 0  # unstable at hi: a crossing into the right half-plane

    def growth(v, values):
        return off_axis_growth(values, model_floor(model, v))

    def side(v, values):  # on hi's side of the crossing
        return (np.max(growth(v, values)) > 0) == up

    def pick(v, values, derivative):  # the pole of largest growth: the one crossing
        return int(np.argmax(growth(v, values)))

    v = lo - growth_lo * (hi - lo) / (growth_hi - growth_lo)  # regula falsi start
    root, solves = newton(a0, a1, v, pick, xtol=tol, steps=REFINE_STEPS, bracket=(lo, hi, side))
    label = eigenpair_label(model, root.values, root.vectors, root.index)
    return root.speed, root.pole, root.rate, label, solves


def _critical_grid(vehicle, model, v_min, v_max, tol, n_grid):
    grid = np.linspace(v_min, v_max, n_grid)
    growth = growth_at(model, grid)
    n_solves = len(grid)
    unstable = growth > 0
    rows = []
    for k in np.flatnonzero(unstable[1:] != unstable[:-1]):
        speed, s, ds, label, solves = _refine_edge(model, grid[k], grid[k + 1], growth[k],
                                                   growth[k + 1], tol)
        n_solves += solves
        rows.append({"speed": float(speed), "frequency": float(abs(s.imag) / (2 * math.pi)),
                     "direction": 1 if unstable[k + 1] else -1, "mode": label,
                     "kind": "hopf" if s.imag != 0 else "real",
                     "pole": complex(s if s.imag >= 0 else np.conj(s)),
                     "rate": float(ds.real)})
    edges = [row["speed"] for row in rows]
    # Pair the edges into instability intervals; the range ends close open ones.
    bounds = ([v_min] if unstable[0] else []) + edges + ([v_max] if unstable[-1] else [])
    intervals = tuple(zip(bounds[::2], bounds[1::2]))
    table = crossing_table(rows, vehicle.name, v_min, v_max, "grid", n_solves, n_grid)
    common = dict(intervals=intervals, v_min=v_min, v_max=v_max, tol=tol, method="grid",
                  crossings=table)
    return _result(model, bool(unstable[0]), rows[0] if rows else None, n_solves, **common)
