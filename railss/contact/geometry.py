"""Rigid wheel-rail contact over lateral wheelset displacements (docs/contact.md section 2).

:func:`contact_geometry` rolls and lowers the wheelset at each lateral displacement until both
wheels touch their rails at the minimum vertical gap (EN 15302's rigid contact), and detects
two-point contact; the result is a :class:`ContactGeometry`, the table and its set-up.
"""

import contextlib
import contextvars
import dataclasses
import math
import typing

import numpy as np
import pandas as pd

from .. import _validate
from .pair import setting
from .._results import ResultTable
from .profiles import parse_inclination, rail_profile, wheel_profile

__all__ = ["ContactGeometry", "contact_geometry", "GAUGE_DEPTH", "FLANGE_ANGLE", "UNITS",
           "CONTEXT", "LENGTHS", "lengths_in", "length_unit", "length_text", "check_length",
           "plausible"]

#: Coarse and fine sampling of the wheel in the contact search [m], and the fine window.
COARSE, FINE, WINDOW = 5e-4, 2e-5, 6e-4
#: Lateral step of the placed rail's table [m].
RAIL_STEP = 1e-5
#: Gauge is measured this far below the top of the rail [m] (EN 13848-1).
GAUGE_DEPTH = 0.014
#: Contact at a contact angle above this is flange contact [rad].
FLANGE_ANGLE = math.radians(45.0)


#: Units of the :class:`ContactGeometry` table's columns (``two_point``, ``flange``: flags).
UNITS = {"y": "m", "delta_r": "m", "r_left": "m", "r_right": "m", "wheel_left": "m",
         "wheel_right": "m", "rail_left": "m", "rail_right": "m", "contact_left": "m",
         "contact_right": "m", "angle_left": "rad", "angle_right": "rad",
         "angle_difference": "rad", "roll": "rad", "second_gap": "m"}

#: The set-up that :meth:`ContactGeometry.to_pandas` writes as constant columns: column ->
#: attribute (the right-hand profiles' columns are named apart from the table's
#: ``wheel_right``/``rail_right``, the contact positions; ``y_flange`` is two columns).
CONTEXT = {"wheel": "wheel", "rail": "rail", "wheel_profile_right": "wheel_right",
           "rail_profile_right": "rail_right", "gauge": "gauge", "inclination": "inclination",
           "flange_back": "flange_back", "r0": "r0", "r0_right": "r0_right", "e0": "e0",
           "angle0": "angle0"}


@dataclasses.dataclass(frozen=True, eq=False)
class ContactGeometry(ResultTable):
    """The rigid contact of :func:`contact_geometry`: a table over ``y`` and its set-up.

    Not a DataFrame: ``geometry["delta_r"]`` (a column of :attr:`table`) and
    ``len(geometry)`` (its rows) work, anything else DataFrame-like goes through
    :attr:`table` or :meth:`to_pandas`.

    Attributes
    ----------
    table : pandas.DataFrame
        One row per lateral wheelset displacement; columns in :func:`contact_geometry`,
        units in :data:`UNITS`.
    wheel, rail : str
        Names of the left wheel and rail profiles.
    wheel_right, rail_right : str
        Names of the right-hand profiles (the left ones unless given).
    gauge : float
        Track gauge [m].
    inclination : float
        Rail inclination, a tangent [-].
    flange_back : float
        Flange-back distance [m].
    r0, r0_right : float
        Rolling radii at the taping lines, left and right [m].
    e0 : float
        Half the lateral distance between the two contacts of the centred wheelset [m].
    angle0 : float
        Mean contact angle of the centred wheelset [rad].
    y_flange : (float, float)
        The displacements [m] nearest to the centre where flange contact begins, to the right
        (negative) and to the left (positive); -inf / inf where the table never reaches it.
    profiles : tuple of Profile or None
        The left wheel and rail, the right wheel and rail the table was computed for (the
        curvature sums of :func:`railss.contact_parameters` read them; not in the frame).
    """

    wheel: str
    rail: str
    wheel_right: str
    rail_right: str
    gauge: float
    inclination: float
    flange_back: float
    r0: float
    r0_right: float
    e0: float
    angle0: float
    y_flange: tuple
    profiles: tuple | None = dataclasses.field(default=None, repr=False)

    units: typing.ClassVar[dict] = UNITS

    def to_pandas(self):
        """A new DataFrame: the table's columns, then the set-up as constant columns
        (:data:`CONTEXT`, then ``y_flange_low`` and ``y_flange_high`` [m]), so that a CSV
        of it stands alone. (Read the profile names back as text:
        ``pandas.read_csv(path, dtype={"rail": str})``; "60E1" would be the number 600.)"""
        low, high = self.y_flange
        values = {column: getattr(self, name) for column, name in CONTEXT.items()}
        return self.table.assign(**values, y_flange_low=low, y_flange_high=high)

    def plot(self, **kwargs):
        """Plot with :func:`railss.contact_plot.contact_geometry_plot`; returns its Figure."""
        from ..contact_plot import contact_geometry_plot  # the one upward import: plotting

        return contact_geometry_plot(self, **kwargs)


#: Plausible values of the pair's lengths [m]: (low, high) of each (a low of 0: above 0);
#: ``amplitude`` is the wheelset's lateral amplitude of the equivalent conicity, ``y`` a
#: lateral displacement.
LENGTHS = {"gauge": (0.5, 2.5), "flange_back": (0.4, 2.5), "r0": (0.1, 1.5),
           "r0_right": (0.1, 1.5), "amplitude": (0.0, 0.1), "y": (-0.1, 0.1)}

#: The unit the messages show lengths in: metres in the Python API; millimetres while the
#: command line, which takes millimetres, computes (:func:`lengths_in`).
_UNIT = contextvars.ContextVar("railss.contact length unit", default="m")
_SCALE = {"m": 1.0, "mm": 1e3}


@contextlib.contextmanager
def lengths_in(unit):
    """Within it, the contact's messages show lengths in ``unit`` (``"m"`` or ``"mm"``):
    ``railss conicity`` takes millimetres, and its messages say millimetres."""
    token = _UNIT.set(unit)
    try:
        yield
    finally:
        _UNIT.reset(token)


def length_unit():
    """The unit of lengths in messages: ``"m"``, or ``"mm"`` within :func:`lengths_in`."""
    return _UNIT.get()


def length_text(value, digits=6):
    """A length [m] as the messages show it: ``"1.435 m"``, or ``"1435 mm"`` within
    :func:`lengths_in` ``("mm")``; ``digits`` significant digits at most."""
    unit = _UNIT.get()
    return f"{value * _SCALE[unit]:.{digits}g} {unit}"


def plausible(value, name, label=None):
    """``""`` where the length ``value`` [m] is plausible for ``name`` (:data:`LENGTHS`), else
    what is wrong with it, naming ``label`` (default ``name``): in the units of the interface
    (:func:`lengths_in`), with a unit mix-up suggested only where the value, read in the other
    unit, would be plausible."""
    low, high = LENGTHS[name]
    if low < value <= high if low == 0 else low <= value <= high:
        return ""
    unit = _UNIT.get()
    shown = length_text(value)
    range_text = (f"up to {length_text(high)}" if low == 0 else
                  f"{length_text(low)} to {length_text(high)}")
    if low >= 0 and value <= 0:
        what = "must be positive"
    elif low < 0:
        what = "is out of range"
    elif value > high:
        what = "is implausibly large"
    else:
        what = "is implausibly small"
    # metres given where millimetres are asked are 1000 times too small; mm as m, too large
    other = value * 1e3 if unit == "mm" else value / 1e3
    mix_up = (low < other <= high) if low == 0 else (low <= other <= high)
    hint = ""
    if mix_up and unit == "mm":
        hint = f"; {value * 1e3:g} looks like metres: give {other * 1e3:g} mm"
    elif mix_up:
        hint = f"; {value:g} looks like millimetres: give {other:g} m"
    return f"{label or name} {shown} {what} (expected {range_text}){hint}"


def check_length(value, name, label=None):
    """The pair's length ``value`` [m] as a float, finite and plausible for ``name``
    (:data:`LENGTHS`); else ValueError naming ``label`` (default ``name``, e.g. ``"--gauge"``)
    and saying what is wrong, in the units of the interface (:func:`lengths_in`)."""
    label = label or name
    unit = _UNIT.get()
    metres = _validate.number(value, label, unit, finite=False)
    if not math.isfinite(metres):
        raise ValueError(f"{label} must be a finite length [{unit}], got "
                         f"{metres * _SCALE[unit]!r}")
    problem = plausible(metres, name, label)
    if problem:
        raise ValueError(problem)
    return metres


def _bytes_per_position(wheel):
    """Memory [bytes] of one lateral position in the contact search, measured: about 11
    float rows over the coarse wheel points (the gaps of both wheels, kept and trial) and 6
    over the fine window (tracemalloc: 23.5 kB for S1002's 261 coarse points, 25.9 estimated)."""
    coarse = math.floor((wheel.y[-1] - wheel.y[0]) / COARSE) + 1
    return 8 * (11 * coarse + 6 * (2 * round(WINDOW / FINE) + 1))


class Side:
    """One wheel on one rail, in the coordinates of the left side (the right side mirrored)."""

    def __init__(self, wheel, rail, r0, flange_back, gauge, inclination):
        self.wheel, self.r0 = wheel, r0
        self.offset = flange_back / 2 - wheel.inner_face  # wheel y -> wheelset lateral Y
        beta = math.atan(inclination)
        c, s = math.cos(beta), math.sin(beta)
        # the inclined rail (head tilted towards the track centre), before placing it
        u = np.linspace(rail.y[0], rail.y[-1], int((rail.y[-1] - rail.y[0]) / 2e-6))
        w = rail.height(u)
        yt, zt = u * c - w * s, u * s + w * c
        top = zt.max()
        inner = np.flatnonzero(zt >= top - GAUGE_DEPTH)
        if inner.size == 0 or inner[0] == 0:
            raise ValueError(f"rail {rail.name} does not reach {GAUGE_DEPTH * 1e3:g} mm below "
                             f"its top on the gauge side: cannot place it at the gauge")
        k = inner[0]  # first point at or above the gauge depth, from the gauge side
        t = (top - GAUGE_DEPTH - zt[k - 1]) / (zt[k] - zt[k - 1])
        gauge_point = yt[k - 1] + t * (yt[k] - yt[k - 1])
        self.place = gauge / 2 - gauge_point
        if np.any(np.diff(yt) <= 0):
            raise ValueError(f"rail {rail.name} at inclination {inclination:g} is not a "
                             f"function of the lateral position (an overhanging head)")
        # the placed rail on an even 10 micrometre lateral grid: a short table to interpolate
        grid = np.arange(yt[0], yt[-1], RAIL_STEP)
        self.rail_y, self.rail_z = grid + self.place, np.interp(grid, yt, zt) - top
        self.top = top
        self.beta, self.rail = beta, rail
        # the wheel as a table every FINE: fine windows are slices of it, coarse points too
        self.table_s = np.arange(wheel.y[0], wheel.y[-1] + 1e-12, FINE)
        self.table_Z = -(r0 + wheel.height(self.table_s))
        stride = int(round(COARSE / FINE))
        self.coarse_index = np.arange(0, self.table_s.size, stride)
        self.coarse = self.table_s[self.coarse_index]
        self.coarse_Z = self.table_Z[self.coarse_index]
        self._window = np.arange(-int(round(WINDOW / FINE)), int(round(WINDOW / FINE)) + 1)

    def _rail_height(self, yt):
        """The placed rail's height at track positions yt (-inf off the rail): linear on its
        even grid, by index arithmetic (no search)."""
        x = (yt - self.rail_y[0]) / RAIL_STEP
        k = np.floor(x)
        inside = (k >= 0) & (k < self.rail_y.size - 1)
        k = np.where(inside, k, 0).astype(np.intp)
        t = x - k
        z = self.rail_z[k] * (1 - t) + self.rail_z[k + 1] * t
        return np.where(inside, z, -np.inf)

    def _gaps(self, s, y, phi, Z=None):
        """Vertical gaps [m] (before the axle height) of wheel points s (1-D, or one row per y)
        at displacements y and roll angles phi."""
        Y = s + self.offset
        Z = -(self.r0 + self.wheel.height(s)) if Z is None else Z
        c, sn = np.cos(phi)[:, None], np.sin(phi)[:, None]
        yt = y[:, None] + Y * c - Z * sn
        zt = Y * sn + Z * c
        return zt - self._rail_height(yt)

    @np.errstate(invalid="ignore")  # inf - inf where a wheel point has no rail under it
    def lowest(self, y, phi):
        """Minimum gap and the wheel coordinate where it is, refined on a fine local grid."""
        coarse = self._gaps(self.coarse, y, phi, self.coarse_Z)
        k = np.argmin(coarse, axis=1)
        centre = self.coarse[k]
        index = np.clip(self.coarse_index[k][:, None] + self._window[None, :], 0,
                        self.table_s.size - 1)
        s = self.table_s[index]
        fine = self._gaps(s, y, phi, self.table_Z[index])
        j = np.clip(np.argmin(fine, axis=1), 1, self._window.size - 2)
        rows = np.arange(y.size)
        g0, g1, g2 = fine[rows, j - 1], fine[rows, j], fine[rows, j + 1]
        smooth = np.isfinite(g0) & np.isfinite(g2)  # a parabola through three finite gaps
        g0, g2 = np.where(smooth, g0, g1), np.where(smooth, g2, g1)
        curv = g0 - 2 * g1 + g2
        shift = np.where(curv > 0, 0.5 * (g0 - g2) / np.where(curv > 0, curv, 1.0), 0.0)
        shift = np.clip(shift, -1.0, 1.0)
        gap = g1 - 0.25 * (g0 - g2) * shift
        return gap, s[rows, j] + shift * FINE, coarse, centre

    def contact(self, s, y, phi, gap):
        """Contact point quantities at wheel coordinate s: radius, angle, track and rail y.

        ``gap`` is the minimum gap: the axle sits at height ``-gap`` above the rail tops.
        """
        Y = s + self.offset
        F = self.wheel.height(s)
        dF = self.wheel.slope(s)
        Z = -(self.r0 + F)
        c, sn = np.cos(phi), np.sin(phi)
        yt = y + Y * c - Z * sn
        zt = Y * sn + Z * c - gap  # the contact's height in the track
        slope = (sn - dF * c) / (c + dF * sn)
        rail_u = (yt - self.place) * math.cos(self.beta) + (zt + self.top) * math.sin(self.beta)
        return self.r0 + F, np.arctan(slope), yt, rail_u

    def on_flange(self, s, angle):
        return (angle > FLANGE_ANGLE) | (s < self.wheel.flange_root)

    def at_edge(self, s, u):
        """Contact within 0.5 mm of the end of the wheel or the rail profile: no real contact."""
        return ((s < self.wheel.y[0] + 5e-4) | (s > self.wheel.y[-1] - 5e-4)
                | (u < self.rail.y[0] + 5e-4) | (u > self.rail.y[-1] - 5e-4))


def _solve_roll(left, right, y, tol=1e-9, evaluations=40):
    """Roll angle at which both wheels touch (equal minimum gaps), for every y at once.

    ``f(phi) = gap_left - gap_right`` rises with ``phi`` (about ``2 e`` per radian, kinked
    where a contact jumps): secant steps from ``phi = 0``, kept inside the bracket of signs
    found so far, bisecting when a step leaves it.
    """
    last = {}

    def f(phi):
        last.update(phi=phi, left=left.lowest(y, phi), right=right.lowest(-y, -phi))
        with np.errstate(invalid="ignore"):
            return last["left"][0] - last["right"][0]

    n = y.size
    lo, hi = np.full(n, -0.08), np.full(n, 0.08)  # roll bounds, refined as signs are seen
    p0 = np.zeros(n)
    f0 = f(p0)
    p1 = np.clip(-f0 / 1.5, -0.02, 0.02)
    done = ~np.isfinite(f0) | (np.abs(f0) < tol)
    p1 = np.where(done, p0, p1)
    for _ in range(evaluations):
        lo, hi = np.where(f0 < 0, np.maximum(lo, p0), lo), np.where(f0 > 0, np.minimum(hi, p0), hi)
        f1 = f(p1)
        lo, hi = np.where(f1 < 0, np.maximum(lo, p1), lo), np.where(f1 > 0, np.minimum(hi, p1), hi)
        converged = np.isfinite(f1) & (np.abs(f1) < tol)
        if np.all(converged | done):
            break
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(f1 != f0, (p1 - p0) / (f1 - f0) * f1, 0.0)
        candidate = p1 - step
        outside = ~np.isfinite(candidate) | (candidate <= lo) | (candidate >= hi) | \
            ~np.isfinite(f1)
        candidate = np.where(outside, (lo + hi) / 2, candidate)
        keep = converged | done
        p0, f0 = np.where(keep, p0, p1), np.where(keep, f0, f1)
        p1 = np.where(keep, p1, candidate)
    bad = ~(np.isfinite(f1) & (np.abs(f1) < max(tol, 1e-7)))
    if np.any(bad):
        k = np.flatnonzero(bad)[0]
        if np.isfinite(f1[k]) and hi[k] - lo[k] < 1e-9:
            # both signs seen on a vanishing bracket: the gap difference jumps, no root
            raise ValueError(
                f"no rigid contact found at y = {y[k] * 1e3:g} mm: the difference of the two "
                f"wheels' gaps jumps by about {abs(f1[k]) * 1e6:.2g} micrometres as the "
                f"wheelset rolls, as on a profile rough on a scale below the "
                f"{COARSE * 1e3:g} mm search grid (a measured profile's noise? smooth it)")
        raise ValueError(f"no rigid contact found at y = {y[k] * 1e3:g} mm: the wheels do "
                         f"not touch both rails (check gauge, flange_back and the profiles)")
    if last["phi"] is not p1:  # the search ended on a step not yet evaluated
        f(p1)
    return p1, last["left"], last["right"]


def contact_geometry(wheel, rail, gauge=None, inclination=None, flange_back=None, r0=None,
                     y=None, r0_right=None, wheel_right=None, rail_right=None,
                     two_point_tol=1e-5):
    """Rigid wheel-rail contact over lateral wheelset displacements (docs/contact.md section 2).

    At each lateral displacement ``y`` the wheelset is rolled and lowered until both wheels
    touch their rails, each at the minimum vertical gap between wheel and rail (EN 15302's
    rigid contact); the table gives the contact points, rolling radii, contact angles and roll.

    Parameters
    ----------
    wheel, rail : Profile or str
        Left wheel and rail (:func:`wheel_profile`, :func:`rail_profile`); the right ones are
        their mirror images unless ``wheel_right`` / ``rail_right`` are given.
    gauge : float, optional
        Track gauge [m], measured 14 mm below the top of the rails (default
        ``railss.defaults["contact.gauge"]``, 1.435).
    inclination : float or str, optional
        Rail inclination towards the track centre, a tangent or ``"1:40"`` [-] (default
        ``railss.defaults["contact.inclination"]``, 1/40).
    flange_back : float, optional
        Distance between the wheels' inner faces [m] (default
        ``railss.defaults["contact.flange_back"]``, 1.360).
    r0 : float, optional
        Left wheel's rolling radius at its taping line [m] (default
        ``railss.defaults["contact.r0"]``, 0.46).
    y : array_like, optional
        Lateral displacements of the wheelset to the left [m] (default -10..10 mm, 0.02 mm).
    r0_right : float, optional
        Right wheel's radius at its taping line [m] (default ``r0``): unequal diameters.
    wheel_right, rail_right : Profile or str, optional
        Right-hand profiles, in their own (mirrored) coordinates.
    two_point_tol : float
        A second separate local minimum of the gap within this [m] is two-point contact.

    Returns
    -------
    ContactGeometry
        The set-up as attributes (``e0``, ``y_flange``, ...); its :attr:`~ContactGeometry.table`
        has the columns ``y`` [m]; ``delta_r`` = ``r_left - r_right`` [m]; ``r_left``, ``r_right``
        [m]; ``wheel_left``, ``wheel_right`` (contact on each wheel profile, its own ``y``)
        [m]; ``rail_left``, ``rail_right`` (on each rail profile) [m]; ``contact_left``,
        ``contact_right`` (lateral track position of the contact, both positive outwards)
        [m]; ``angle_left``, ``angle_right`` (contact angles, positive for a normal tilted
        towards the track centre) [rad]; ``angle_difference`` = left - right [rad]; ``roll``
        (wheelset roll, left side up positive) [rad]; ``second_gap`` [m] and ``two_point``;
        ``flange`` (a contact angle above 45 degrees).

    Raises
    ------
    ValueError
        Implausible gauge, flange-back or radius (a value in mm where m is asked), wheels that
        never touch the rails, or the flange on the rail at the centred position.
    """
    wheel, rail = wheel_profile(wheel), rail_profile(rail)
    wheel_r = wheel if wheel_right is None else wheel_profile(wheel_right)
    rail_r = rail if rail_right is None else rail_profile(rail_right)
    gauge, flange_back, r0, inclination = (setting(name, value) for name, value in (
        ("gauge", gauge), ("flange_back", flange_back), ("r0", r0), ("inclination", inclination)))
    gauge = check_length(gauge, "gauge")
    flange_back = check_length(flange_back, "flange_back")
    r0 = check_length(r0, "r0")
    r0_r = r0 if r0_right is None else check_length(r0_right, "r0_right")
    if not gauge > flange_back:
        raise ValueError(f"gauge {length_text(gauge)} must exceed flange_back "
                         f"{length_text(flange_back)}: the flanges and their play lie between "
                         f"the wheels' inner faces and the rails (standard gauge: "
                         f"{length_text(1.435)} with {length_text(1.360)})")
    incl = parse_inclination(inclination)
    two_point_tol = _validate.number(two_point_tol, "two_point_tol", "m", minimum=0.0)
    if y is None:
        y = np.round(np.linspace(-0.01, 0.01, 1001), 12)
    else:
        y = _validate.array(y, "y (lateral displacements)", "m", finite=False).ravel()
    if y.size == 0 or not np.all(np.isfinite(y)):
        raise ValueError("y must be a non-empty array of finite lateral displacements [m]")
    problem = plausible(float(y[np.argmax(np.abs(y))]), "y")
    if problem:
        raise ValueError(f"lateral displacements: {problem}")
    # the size first: every position holds a row of gaps per coarse wheel point at once
    _validate.check_size("the contact geometry", y.size,
                         max(_bytes_per_position(w) for w in (wheel, wheel_r)),
                         hint="fewer lateral positions y", items="lateral positions")
    left = Side(wheel, rail, r0, flange_back, gauge, incl)
    right = Side(wheel_r, rail_r, r0_r, flange_back, gauge, incl)
    centre = _touch_check(left, right, wheel, rail, gauge, flange_back)
    phi, *lowest = _solve_roll(left, right, y)
    rows = {}
    for name, side, ys, ph, low in (("left", left, y, phi, lowest[0]),
                                    ("right", right, -y, -phi, lowest[1])):
        gap, s, coarse, _ = low
        r, angle, yt, u = side.contact(s, ys, ph, gap)
        # a second, separate local minimum of the gap: two-point contact when it touches too
        local = np.zeros_like(coarse, dtype=bool)
        local[:, 1:-1] = (coarse[:, 1:-1] <= coarse[:, :-2]) & (coarse[:, 1:-1] <= coarse[:, 2:])
        apart = np.abs(side.coarse[None, :] - s[:, None]) > 2e-3
        second = np.where(local & apart, coarse, np.inf).min(axis=1) - gap
        rows[name] = dict(r=r, s=s, u=u, yt=yt, angle=angle, second=second,
                          flange=side.on_flange(s, angle), edge=side.at_edge(s, u))
    L, R = rows["left"], rows["right"]
    second = np.minimum(L["second"], R["second"])
    table = pd.DataFrame({
        "y": y, "delta_r": L["r"] - R["r"], "r_left": L["r"], "r_right": R["r"],
        "wheel_left": L["s"], "wheel_right": R["s"], "rail_left": L["u"], "rail_right": R["u"],
        "contact_left": L["yt"], "contact_right": R["yt"],
        "angle_left": L["angle"], "angle_right": R["angle"],
        "angle_difference": L["angle"] - R["angle"], "roll": phi,
        "second_gap": second, "two_point": second < two_point_tol,
        "flange": L["flange"] | R["flange"] | L["edge"] | R["edge"]})
    flange_y = table.y[table.flange]
    return ContactGeometry(
        table, wheel=wheel.name, rail=rail.name, wheel_right=wheel_r.name,
        rail_right=rail_r.name, gauge=gauge, inclination=incl, flange_back=flange_back, r0=r0,
        r0_right=r0_r, e0=float(centre["e0"]), angle0=float(centre["angle0"]),
        profiles=(wheel, rail, wheel_r, rail_r),
        y_flange=(float(flange_y[flange_y < 0].max()) if (flange_y < 0).any() else -math.inf,
                  float(flange_y[flange_y > 0].min()) if (flange_y > 0).any() else math.inf))


def _touch_check(left, right, wheel, rail, gauge, flange_back):
    """The centred wheelset: it must touch both rails, and on the tread, not the flange."""
    zero = np.zeros(1)
    try:
        phi = _solve_roll(left, right, zero)[0]
    except ValueError:
        raise ValueError(f"wheel {wheel.name} never touches rail {rail.name} at gauge "
                         f"{length_text(gauge)} with flange_back {length_text(flange_back)}: "
                         f"the wheel does not reach the rail head (check gauge and "
                         f"flange_back)") from None
    out = {}
    for name, side, sign in (("left", left, 1.0), ("right", right, -1.0)):
        gap, s, *_ = side.lowest(zero, sign * phi)
        r, angle, yt, u = side.contact(s, zero, sign * phi, gap)
        if np.isfinite(gap[0]) and side.on_flange(s, angle)[0]:
            root = side.wheel.flange_root
            where = (f", inside the flange root at {root * 1e3:.1f} mm" if s[0] < root else
                     ", steeper than 45 degrees")
            raise ValueError(
                f"with the wheelset centred, the {name} contact is on the flange (contact "
                f"angle {math.degrees(angle[0]):.0f} degrees, {s[0] * 1e3:.1f} mm from the "
                f"taping line{where}): flange_back {length_text(flange_back)} and gauge "
                f"{length_text(gauge)} put the flange on the rail")
        if not np.isfinite(gap[0]) or side.at_edge(s, u)[0]:
            raise ValueError(
                f"wheel {wheel.name} never touches rail {rail.name} at gauge "
                f"{length_text(gauge)} with flange_back {length_text(flange_back)}: the {name} "
                f"wheel only meets the rail at the edge of a profile (check gauge and "
                f"flange_back)")
        out[name] = (yt[0], angle[0])
    return {"e0": (out["left"][0] + out["right"][0]) / 2,
            "angle0": (out["left"][1] + out["right"][1]) / 2}

