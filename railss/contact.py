"""Wheel-rail contact from geometry: profiles, contact geometry, equivalent conicity, Hertz, Kalker.

The vehicle model takes its contact as numbers (``gamma``, ``c_g``, ``c_gpsi``, ``chi_*``:
docs/model.md); this module derives them from a wheel and a rail profile, a track gauge, a rail
inclination and a wheelset's flange-back distance, with the methods docs/contact.md describes:

- :func:`wheel_profile`, :func:`rail_profile`: the S1002 wheel, the 60E1 and 54E1 rails, plain
  cones and a knife-edge rail for checks, or a user's CSV (:func:`read_profile_csv`);
- :func:`contact_geometry`: rigid contact at the minimum vertical gap over a grid of lateral
  wheelset displacements (a :class:`ContactGeometry` table, docs/contact.md section 2);
- :func:`equivalent_conicity`: EN 15302's integration of the kinematic oscillation on the
  nonlinear rolling-radius difference, and its linear-regression method (section 3);
- :func:`hertz_ellipse`, :func:`kalker_coefficients`, :func:`creep_coefficients`: the contact
  ellipse and Kalker's linear creep coefficients (section 4);
- :func:`contact_parameters`: the vehicle keys for ``Vehicle.replace(**...)`` (section 5), and
  :func:`critical_speed_amplitude`: the linear critical speed as a function of amplitude.

Units: SI throughout the API (m, N, Pa, rad); profile files are in millimetres, as profile
measuring devices write them (docs/contact.md section 1).
"""

import functools
import math
import warnings

import numpy as np
import pandas as pd
from scipy import interpolate, optimize, special

from . import _files, _validate

__all__ = ["Profile", "ContactGeometry", "wheel_profile", "rail_profile", "read_profile_csv",
           "profile_names", "contact_geometry", "equivalent_conicity", "hertz_ellipse",
           "kalker_coefficients", "creep_coefficients", "contact_parameters",
           "critical_speed_amplitude", "KALKER_TABLE"]

#: Fewest points a profile read from a file may have.
MIN_PROFILE_POINTS = 5
#: Sampling step of the built-in analytic profiles [m].
_STEP = 5e-5
#: Coarse and fine sampling of the wheel in the contact search [m], and the fine window.
_COARSE, _FINE, _WINDOW = 5e-4, 2e-5, 6e-4
#: Lateral step of the placed rail's table [m].
_RAIL_STEP = 1e-5
#: Gauge is measured this far below the top of the rail [m] (EN 13848-1).
GAUGE_DEPTH = 0.014
#: Contact at a contact angle above this is flange contact [rad].
FLANGE_ANGLE = math.radians(45.0)


# ---------------------------------------------------------------------------------------------
# 1. Profiles
# ---------------------------------------------------------------------------------------------
class Profile:
    """A wheel or rail profile: height ``z(y)`` over lateral position ``y`` (docs/contact.md 1).

    Wheel profiles: ``y`` [m] from the taping line (the nominal rolling circle), positive
    towards the wheel's outer face (away from the flange); ``z`` [m] the radius above the
    taping-line radius (the flange is positive, S1002's flange tip at +28 mm). ``inner_face``
    is the ``y`` of the flange back (the wheel's inner face; -70 mm for S1002).

    Rail profiles: ``y`` [m] from the head's centre line, positive towards the field side
    (outside the track); ``z`` [m] the height, 0 at the top, negative downwards, in the rail's
    own axes (before inclination).

    The profile is a cubic spline through its points: ``z``, slope and curvature at any ``y``.

    Parameters
    ----------
    name : str
        E.g. ``"S1002"``.
    kind : {"wheel", "rail"}
    y, z : array_like
        Points [m], ``y`` strictly increasing.
    inner_face : float, optional
        Wheels only: the ``y`` of the flange back [m].
    source : str
        Where it comes from (a standard, a file).
    """

    def __init__(self, name, kind, y, z, inner_face=None, source=""):
        if kind not in ("wheel", "rail"):
            raise ValueError(f"profile kind must be 'wheel' or 'rail', got {kind!r}")
        self.name, self.kind, self.source = str(name), kind, source
        self.y, self.z = np.asarray(y, dtype=float), np.asarray(z, dtype=float)
        _check_points(self.y, self.z, [f"point {k}" for k in range(self.y.size)], self.name)
        if kind == "wheel":
            self.inner_face = float(self.y[0] if inner_face is None else inner_face)
        else:
            self.inner_face = None
        self._spline = interpolate.CubicSpline(self.y, self.z)
        self._d1, self._d2 = self._spline.derivative(1), self._spline.derivative(2)
        if kind == "wheel":
            # the flange: inwards of the outermost point steeper than 45 degrees
            steep = np.flatnonzero(np.abs(np.gradient(self.z, self.y)) > 1.0)
            self.flange_root = float(self.y[steep[-1]]) if steep.size else -math.inf
        else:
            self.flange_root = None

    def __repr__(self):
        return (f"Profile({self.name!r}, {self.kind}, {self.y.size} points, "
                f"{self.y[0] * 1e3:g} to {self.y[-1] * 1e3:g} mm)")

    def height(self, y):
        """``z`` at ``y`` [m]."""
        return self._spline(y)

    def slope(self, y):
        """``dz/dy`` at ``y`` [-]."""
        return self._d1(y)

    def second_derivative(self, y):
        """``d2z/dy2`` at ``y`` [1/m]."""
        return self._d2(y)


def _check_points(y, z, rows, name):
    """The track CSV reader's discipline (railss.track), in millimetres."""
    _validate.check_samples(y, z, rows, name, MIN_PROFILE_POINTS,
                            labels=("lateral position", "height"), unit=("mm", 1e3))


def read_profile_csv(path, kind, inner_face=None):
    """A wheel or rail profile from a CSV file of lateral position [mm], height [mm].

    Two comma-separated columns in the conventions of :class:`Profile` (docs/contact.md
    section 1), in millimetres; blank lines and lines starting with ``#`` are skipped and the
    first remaining line may be a header.

    Parameters
    ----------
    path : str or path-like
    kind : {"wheel", "rail"}
    inner_face : float, optional
        Wheels: the lateral position of the flange back in the file's coordinates [mm]
        (default -70 mm, the taping line of EN 13715 profiles).

    Raises
    ------
    ValueError
        A binary file, a malformed line, or unsorted, duplicated, non-finite or too few points
        (naming the line).
    """
    path = str(path)
    y, z, rows = _files.read_pairs(path, "lateral position [mm], height [mm]")
    y, z = np.array(y) * 1e-3, np.array(z) * 1e-3
    _check_points(y, z, rows, path)
    face = -0.070 if inner_face is None else inner_face * 1e-3
    return Profile(path, kind, y, z, inner_face=face if kind == "wheel" else None,
                   source=f"file {path}")


def _s1002(s):
    """S1002 wheel profile, EN 13715 / UIC 510-2: radius above the taping line [mm] at s [mm].

    The standard's sections A..H (polynomials A-C, a straight E, circular arcs D, F, G, H),
    s from the taping line, positive towards the outer face; the coefficients as EN 13715
    prints them (docs/contact.md section 1 gives the source).
    """
    s = np.asarray(s, dtype=float)
    b = (0.0, -3.358537058e-02, 1.565681624e-03, -2.810427944e-05, 5.844240864e-08,
         -1.562379023e-08, 5.309217349e-15, -5.957839843e-12, 2.646656573e-13)
    c = (-4.320221063e+03, -1.038384026e+03, -1.065501873e+02, -6.051367875,
         -2.054332446e-01, -4.169739389e-03, -4.687195829e-05, -2.252755540e-07)

    def arc(a, r, centre):
        return a + np.sqrt(np.maximum(r ** 2 - (s + centre) ** 2, 0.0))

    sections = [
        (s >= 32.15796, 1.364323640 - 0.066666667 * s),                      # A
        (s >= -26.0, np.polyval(b[::-1], s)),                                # B
        (s >= -35.0, np.polyval(c[::-1], s)),                                # C
        (s >= -38.426669071,
         16.446 - np.sqrt(np.maximum(13.0 ** 2 - (s + 26.210665) ** 2, 0.0))),  # D
        (s >= -39.764473993, -93.576667419 - 2.747477419 * s),                # E
        (s >= -49.662510381, arc(8.834924130, 20.0, 58.558326413)),           # F
        (s >= -62.764705882, arc(16.0, 12.0, 55.0)),                          # G
        (np.ones_like(s, dtype=bool), arc(9.519259302, 20.5, 49.5)),          # H
    ]
    return np.select([m for m, _ in sections], [v for _, v in sections])


def _arc_rail(widths, radii):
    """A rail head of tangent circular arcs from the crown outwards, then a 1:20 flank.

    ``widths`` are the half-widths [mm] where the crown arcs end (``radii[:-1]``), the last
    radius runs until the tangent leans 1:20 from the vertical; the flank goes 40 mm down.
    Returns y, z [mm] for the field side (y >= 0); the head is symmetric.
    """
    points_y, points_z = [0.0], [0.0]
    centre = np.array([0.0, -radii[0]])
    angle = 0.0  # of the outward normal from the vertical
    ends = list(widths) + [None]
    for radius, end in zip(radii, ends):
        point = np.array([points_y[-1], points_z[-1]])
        centre = point - radius * np.array([math.sin(angle), math.cos(angle)])
        final = (math.asin((end - centre[0]) / radius) if end is not None
                 else math.pi / 2 - math.atan(1 / 20))
        for a in np.linspace(angle, final, 400)[1:]:
            points_y.append(centre[0] + radius * math.sin(a))
            points_z.append(centre[1] + radius * math.cos(a))
        angle = final
    y0, z0 = points_y[-1], points_z[-1]
    for dz in np.linspace(0.0, 40.0 + z0, 200)[1:]:  # flank down to z = -40 mm
        points_y.append(y0 + dz / 20.0)
        points_z.append(z0 - dz)
    return np.array(points_y), np.array(points_z)


def _rail_from_half(y, z):
    """Mirror a field-side half profile [mm] into a whole head [m], increasing in y and
    without repeated points (the arcs' joints appear twice)."""
    y, z = np.concatenate([-y[:0:-1], y]), np.concatenate([z[:0:-1], z])
    keep = np.concatenate([[True], np.diff(y) > 1e-9])
    return y[keep] * 1e-3, z[keep] * 1e-3


#: Built-in wheels: name -> (builder, source).
_WHEELS = {
    "S1002": "EN 13715 (UIC 510-2) S1002 wheel, analytic sections A-H",
}
_RAILS = {
    "60E1": "EN 13674-1 60E1 (UIC 60) rail head: R300 to 20.456 mm wide, R80 to 52.053 mm, "
            "R13 to a 1:20 flank",
    "54E1": "EN 13674-1 54E1 (UIC 54) rail head: R300 to 20.024 mm wide, R80 to 49.727 mm, "
            "R13 to a 1:20 flank",
    "knife-edge": "a knife-edge rail for checks: a 5 mm crown radius on 20:1 flanks",
}


def profile_names(kind):
    """Names of the built-in profiles of ``kind`` ("wheel" or "rail")."""
    if kind == "wheel":
        return sorted(_WHEELS) + ["cone 1:20", "cone 1:40", "cone 1:N"]
    return sorted(_RAILS)


def parse_inclination(value):
    """A rail inclination or cone taper: ``"1:40"`` or a number (0.025) -> tangent [-]."""
    if isinstance(value, str):
        text = value.strip()
        if ":" in text:
            one, n = text.split(":", 1)
            try:
                one, n = float(one), float(n)
            except ValueError:
                raise ValueError(f"inclination {value!r} is not '1:N' or a number") from None
            if one <= 0 or n <= 0:
                raise ValueError(f"inclination {value!r} must be '1:N' with N > 0")
            return one / n
        try:
            value = float(text)
        except ValueError:
            raise ValueError(f"inclination {value!r} is not '1:N' or a number") from None
    value = float(value)
    if not math.isfinite(value) or not 0 <= value < 0.5:
        raise ValueError(f"inclination {value!r} must be a tangent in [0, 0.5) such as 0.025 "
                         f"or '1:40'")
    return value


def _cone(taper):
    """A plain cone of conicity ``taper`` with a 70-degree flank flange 32 mm inside the taping
    line and 28 mm high (so that cone checks reach flange contact)."""
    s = np.arange(-70.0, 60.0 + 1e-9, _STEP * 1e3)
    flange_slope = math.tan(math.radians(70.0))
    tread = -taper * s
    flank = -taper * -32.0 + flange_slope * (-32.0 - s)
    z = np.where(s >= -32.0, tread, np.minimum(flank, 28.0))
    return s * 1e-3, z * 1e-3


def wheel_profile(name_or_path):
    """A built-in wheel profile by name, or a CSV file of lateral position, height [mm].

    Parameters
    ----------
    name_or_path : str or path-like or Profile
        ``"S1002"`` (EN 13715), ``"cone 1:40"``, ``"cone 1:20"`` (any ``"cone 1:N"``), a CSV
        file (:func:`read_profile_csv`), or a Profile (returned as is).

    Returns
    -------
    Profile
    """
    return _profile(name_or_path, "wheel")


def rail_profile(name_or_path):
    """A built-in rail profile by name, or a CSV file of lateral position, height [mm].

    Parameters
    ----------
    name_or_path : str or path-like or Profile
        ``"60E1"``, ``"54E1"`` (EN 13674-1), ``"knife-edge"`` (for checks), a CSV file
        (:func:`read_profile_csv`), or a Profile (returned as is).

    Returns
    -------
    Profile
    """
    return _profile(name_or_path, "rail")


def _profile(name_or_path, kind):
    if isinstance(name_or_path, Profile):
        if name_or_path.kind != kind:
            raise ValueError(f"{name_or_path.name} is a {name_or_path.kind} profile, not a "
                             f"{kind} profile")
        return name_or_path
    text = str(name_or_path).strip()
    key = text.upper() if kind == "wheel" else text
    if kind == "wheel" and key == "S1002":
        s = np.arange(-70.0, 60.0 + 1e-9, _STEP * 1e3)
        return Profile("S1002", "wheel", s * 1e-3, _s1002(s) * 1e-3, inner_face=-0.070,
                       source=_WHEELS["S1002"])
    if kind == "wheel" and text.lower().startswith("cone"):
        taper = parse_inclination(text[4:])
        y, z = _cone(taper)
        return Profile(f"cone {text[4:].strip()}", "wheel", y, z, inner_face=-0.070,
                       source=f"a plain cone of conicity {taper:g} with a 70-degree flange")
    if kind == "rail" and key.upper() in ("60E1", "UIC60", "54E1", "UIC54"):
        name = "60E1" if "60" in key else "54E1"
        widths = (20.456 / 2, 52.053 / 2) if name == "60E1" else (20.024 / 2, 49.727 / 2)
        y, z = _rail_from_half(*_arc_rail(widths, (300.0, 80.0, 13.0)))
        return Profile(name, "rail", y, z, source=_RAILS[name])
    if kind == "rail" and key.lower() == "knife-edge":
        # a 5 mm crown radius: sharp enough to pin the contact, smooth enough to sample
        radius, u = 5.0, np.arange(-6.0, 6.0 + 1e-9, 0.005)
        crown = radius * 20 / math.sqrt(1 + 20 ** 2)  # where the crown meets the 20:1 flanks
        z = np.where(np.abs(u) <= crown, -(radius - np.sqrt(np.maximum(radius ** 2 - u ** 2, 0))),
                     -(radius - math.sqrt(radius ** 2 - crown ** 2)) - (np.abs(u) - crown) * 20)
        return Profile("knife-edge", "rail", u * 1e-3, z * 1e-3, source=_RAILS["knife-edge"])
    from pathlib import Path
    if Path(text).is_file():
        return read_profile_csv(text, kind)
    names = profile_names(kind)
    import difflib
    close = difflib.get_close_matches(text, names, n=2, cutoff=0.5)
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    raise ValueError(f"unknown {kind} profile {text!r}{hint} (built in: {', '.join(names)}; "
                     f"or a CSV file of lateral position, height in mm)")


# ---------------------------------------------------------------------------------------------
# 2. Contact geometry
# ---------------------------------------------------------------------------------------------
class ContactGeometry(pd.DataFrame):
    """The contact geometry table of :func:`contact_geometry`, one row per lateral position.

    A pandas DataFrame (columns in :func:`contact_geometry`); ``attrs`` holds the set-up
    (profiles, gauge, inclination, flange-back, radii, ``e0`` and ``y_flange``). ``.plot()``
    draws it (:func:`railss.contact_plot.contact_geometry_plot`); slices are plain DataFrames.
    """

    @property
    def _constructor(self):
        return pd.DataFrame

    def plot(self, *args, **kwargs):  # noqa: D102 - documented on the class
        from .contact_plot import contact_geometry_plot
        return contact_geometry_plot(self, *args, **kwargs)


def _check_length(value, name, low, high, unit_hint):
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"{name} must be finite, got {value!r}")
    if not low <= value <= high:
        raise ValueError(f"{name} = {value:g} m is not plausible (expected {low:g} to "
                         f"{high:g} m){unit_hint(value)}")
    return value


def _mm_hint(value):
    return f"; {value:g} looks like millimetres: give {value / 1000:g} m" if value > 10 else ""


class _Side:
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
        grid = np.arange(yt[0], yt[-1], _RAIL_STEP)
        self.rail_y, self.rail_z = grid + self.place, np.interp(grid, yt, zt) - top
        self.top = top
        self.beta, self.rail = beta, rail
        # the wheel as a table every _FINE: fine windows are slices of it, coarse points too
        self.table_s = np.arange(wheel.y[0], wheel.y[-1] + 1e-12, _FINE)
        self.table_Z = -(r0 + wheel.height(self.table_s))
        stride = int(round(_COARSE / _FINE))
        self.coarse_index = np.arange(0, self.table_s.size, stride)
        self.coarse = self.table_s[self.coarse_index]
        self._coarse_Z = self.table_Z[self.coarse_index]
        self._window = np.arange(-int(round(_WINDOW / _FINE)), int(round(_WINDOW / _FINE)) + 1)

    def _rail_height(self, yt):
        """The placed rail's height at track positions yt (-inf off the rail): linear on its
        even grid, by index arithmetic (no search)."""
        x = (yt - self.rail_y[0]) / _RAIL_STEP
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
        coarse = self._gaps(self.coarse, y, phi, self._coarse_Z)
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
        return gap, s[rows, j] + shift * _FINE, coarse, centre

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
        raise ValueError(f"no rigid contact found at y = {y[bad][0] * 1e3:g} mm: the wheels do "
                         f"not touch both rails (check gauge, flange_back and the profiles)")
    if last["phi"] is not p1:  # the search ended on a step not yet evaluated
        f(p1)
    return p1, last["left"], last["right"]


def contact_geometry(wheel, rail, gauge=1.435, inclination=1 / 40, flange_back=1.360,
                     r0=0.46, y=None, r0_right=None, wheel_right=None, rail_right=None,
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
    gauge : float
        Track gauge [m], measured 14 mm below the top of the rails.
    inclination : float or str
        Rail inclination towards the track centre, a tangent or ``"1:40"`` [-].
    flange_back : float
        Distance between the wheels' inner faces [m].
    r0 : float
        Left wheel's rolling radius at its taping line [m].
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
        Columns: ``y`` [m]; ``delta_r`` = ``r_left - r_right`` [m]; ``r_left``, ``r_right``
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
    gauge = _check_length(gauge, "gauge", 0.5, 2.5, _mm_hint)
    flange_back = _check_length(flange_back, "flange_back", 0.4, 2.5, _mm_hint)
    r0 = _check_length(r0, "r0", 0.1, 1.5, _mm_hint)
    r0_r = r0 if r0_right is None else _check_length(r0_right, "r0_right", 0.1, 1.5, _mm_hint)
    incl = parse_inclination(inclination)
    y = np.round(np.linspace(-0.01, 0.01, 1001), 12) if y is None else \
        np.asarray(y, dtype=float).ravel()
    if y.size == 0 or not np.all(np.isfinite(y)):
        raise ValueError("y must be a non-empty array of finite lateral displacements [m]")
    if np.any(np.abs(y) > 0.1):
        raise ValueError(f"lateral displacements up to {np.abs(y).max():g} m: give metres "
                         f"(10 mm is 0.01)")
    left = _Side(wheel, rail, r0, flange_back, gauge, incl)
    right = _Side(wheel_r, rail_r, r0_r, flange_back, gauge, incl)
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
    table = ContactGeometry({
        "y": y, "delta_r": L["r"] - R["r"], "r_left": L["r"], "r_right": R["r"],
        "wheel_left": L["s"], "wheel_right": R["s"], "rail_left": L["u"], "rail_right": R["u"],
        "contact_left": L["yt"], "contact_right": R["yt"],
        "angle_left": L["angle"], "angle_right": R["angle"],
        "angle_difference": L["angle"] - R["angle"], "roll": phi,
        "second_gap": second, "two_point": second < two_point_tol,
        "flange": L["flange"] | R["flange"] | L["edge"] | R["edge"]})
    flange_y = table.y[table.flange]
    table.attrs.update(
        wheel=wheel.name, rail=rail.name, wheel_right=wheel_r.name, rail_right=rail_r.name,
        gauge=gauge, inclination=incl, flange_back=flange_back, r0=r0, r0_right=r0_r,
        e0=centre["e0"], angle0=centre["angle0"],
        y_flange=(float(flange_y[flange_y < 0].max()) if (flange_y < 0).any() else -math.inf,
                  float(flange_y[flange_y > 0].min()) if (flange_y > 0).any() else math.inf),
        units={"y": "m", "delta_r": "m", "r_left": "m", "r_right": "m", "wheel_left": "m",
               "wheel_right": "m", "rail_left": "m", "rail_right": "m", "contact_left": "m",
               "contact_right": "m", "angle_left": "rad", "angle_right": "rad",
               "angle_difference": "rad", "roll": "rad", "second_gap": "m"})
    return table


def _touch_check(left, right, wheel, rail, gauge, flange_back):
    """The centred wheelset: it must touch both rails, and on the tread, not the flange."""
    zero = np.zeros(1)
    try:
        phi = _solve_roll(left, right, zero)[0]
    except ValueError:
        raise ValueError(f"wheel {wheel.name} never touches rail {rail.name} at gauge "
                         f"{gauge:g} m with flange_back {flange_back:g} m: the wheel does not "
                         f"reach the rail head (check gauge and flange_back, both in metres)"
                         ) from None
    out = {}
    for name, side, sign in (("left", left, 1.0), ("right", right, -1.0)):
        gap, s, *_ = side.lowest(zero, sign * phi)
        r, angle, yt, u = side.contact(s, zero, sign * phi, gap)
        if np.isfinite(gap[0]) and side.on_flange(s, angle)[0]:
            raise ValueError(
                f"with the wheelset centred, the {name} contact is on the flange (contact "
                f"angle {math.degrees(angle[0]):.0f} degrees, {s[0] * 1e3:.1f} mm from the "
                f"taping line): flange_back {flange_back:g} m and gauge {gauge:g} m put the "
                f"flange on the rail")
        if not np.isfinite(gap[0]) or side.at_edge(s, u)[0]:
            raise ValueError(
                f"wheel {wheel.name} never touches rail {rail.name} at gauge {gauge:g} m with "
                f"flange_back {flange_back:g} m: the {name} wheel only meets the rail at the "
                f"edge of a profile (check gauge and flange_back, both in metres)")
        out[name] = (yt[0], angle[0])
    return {"e0": (out["left"][0] + out["right"][0]) / 2,
            "angle0": (out["left"][1] + out["right"][1]) / 2}


# ---------------------------------------------------------------------------------------------
# 3. Equivalent conicity (EN 15302)
# ---------------------------------------------------------------------------------------------
def _geometry_arrays(geometry):
    """(y, delta_r, flange limits, e0, r0) from a ContactGeometry or a (y, delta_r) pair."""
    if isinstance(geometry, pd.DataFrame):
        y, dr = geometry["y"].to_numpy(float), geometry["delta_r"].to_numpy(float)
        limits = geometry.attrs.get("y_flange", (-math.inf, math.inf))
        return y, dr, limits, geometry.attrs.get("e0"), geometry.attrs.get("r0")
    try:
        y, dr = (np.asarray(a, dtype=float).ravel() for a in geometry)
    except (TypeError, ValueError):
        raise ValueError("geometry must be a contact_geometry table or a pair of arrays "
                         "(y, delta_r) [m]") from None
    if y.shape != dr.shape or y.size < 3:
        raise ValueError(f"y and delta_r must be 1-D of equal length >= 3, got {y.shape} and "
                         f"{dr.shape}")
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(dr))):
        raise ValueError("y and delta_r must be finite [m]")
    if np.any(np.diff(y) <= 0):
        raise ValueError("y must be strictly increasing [m]")
    return y, dr, (-math.inf, math.inf), None, None


def _potential(y, dr):
    """S(y) = integral of delta_r dy from y[0], exact for delta_r linear between points."""
    seg = np.diff(y) * (dr[:-1] + dr[1:]) / 2
    nodes = np.concatenate([[0.0], np.cumsum(seg)])
    slope = np.diff(dr) / np.diff(y)

    def S(x):
        k = np.clip(np.searchsorted(y, x, side="right") - 1, 0, y.size - 2)
        t = x - y[k]
        return nodes[k] + dr[k] * t + 0.5 * slope[k] * t ** 2
    return S


@functools.lru_cache(maxsize=8)
def _gauss_legendre(n):
    return special.roots_legendre(n)  # (no LAPACK call, unlike numpy's leggauss)


def equivalent_conicity(geometry, amplitudes, n_nodes=256):
    """Equivalent conicity at each amplitude: EN 15302's integration and its linear regression.

    EN 15302 method (docs/contact.md section 3): the wheelset's kinematic oscillation
    ``y'' = -delta_r(y) / (2 e r0)`` is integrated on the nonlinear ``delta_r(y)`` between the
    turning points ``y_c -+ amplitude`` (equal potential ``S = integral delta_r dy`` at both);
    its wavelength ``L`` gives the equivalent conicity by Klingel's formula
    ``tan(gamma_e) = (2 pi / L)^2 e r0``. The product ``e r0`` cancels: the conicity depends on
    ``delta_r(y)`` alone. The regression method fits a straight line to ``delta_r`` over
    ``y_c -+ amplitude`` and takes half its slope.

    Parameters
    ----------
    geometry : ContactGeometry or (array_like, array_like)
        A :func:`contact_geometry` table, or ``(y, delta_r)`` [m] (e.g. a standard's
        tabulated function), ``y`` increasing; linear between points.
    amplitudes : array_like
        Lateral amplitudes of the wheelset [m] (half the peak-to-peak excursion).
    n_nodes : int
        Gauss-Legendre nodes of the wavelength integral.

    Returns
    -------
    pandas.DataFrame
        Columns ``amplitude`` [m], ``conicity`` (EN 15302 integration) [-],
        ``conicity_regression`` [-], ``centre`` (the oscillation's centre ``y_c``) [m] and,
        for a contact_geometry table, ``wavelength`` (Klingel, with its ``e0`` and ``r0``)
        [m]. NaN, with a warning, where the oscillation reaches beyond the table or onto the
        flange, or ``delta_r`` does not restore the wheelset.
    """
    y, dr, (flange_lo, flange_hi), e0, r0 = _geometry_arrays(geometry)
    amplitudes = np.atleast_1d(np.asarray(amplitudes, dtype=float))
    if not np.all(np.isfinite(amplitudes)) or np.any(amplitudes <= 0):
        raise ValueError("amplitudes must be finite and > 0 [m]")
    if np.any(amplitudes > 0.1):
        raise ValueError(f"amplitude {amplitudes.max():g} m: give metres (3 mm is 0.003)")
    low, high = max(y[0], flange_lo), min(y[-1], flange_hi)
    S = _potential(y, dr)
    # oscillation centre: S(c + a) = S(c - a); S is convex where delta_r rises, so bisect on c
    lo_c, hi_c = np.full(amplitudes.size, low), np.full(amplitudes.size, high)
    lo_c, hi_c = lo_c + amplitudes, hi_c - amplitudes
    inside = lo_c <= hi_c
    c = np.where(inside, (lo_c + hi_c) / 2, np.nan)
    a_, b_ = np.where(inside, lo_c, 0.0), np.where(inside, hi_c, 0.0)

    def balance(cc):
        return S(cc + amplitudes) - S(cc - amplitudes)

    fa, fb = balance(a_), balance(b_)
    found = inside & (fa <= 0) & (fb >= 0)
    for _ in range(60):
        mid = (a_ + b_) / 2
        fm = balance(mid)
        up = fm > 0
        b_, a_ = np.where(up, mid, b_), np.where(up, a_, mid)
    c = np.where(found, (a_ + b_) / 2, np.nan)
    nodes, weights = _gauss_legendre(int(n_nodes))
    theta = (nodes + 1) * math.pi / 2  # y = c - a cos(theta): turning points at 0 and pi
    ok = np.isfinite(c)
    cc = np.where(ok, c, 0.0)
    yy = cc[:, None] - amplitudes[:, None] * np.cos(theta)[None, :]
    top = S(cc + amplitudes)
    drop = top[:, None] - S(yy)
    valid = ok & np.all(drop > 0, axis=1)
    integrand = amplitudes[:, None] * np.sin(theta)[None, :] / np.sqrt(np.where(drop > 0, drop,
                                                                                np.nan))
    half = (math.pi / 2) * (integrand @ weights)  # integral dy / sqrt(S_top - S) over a half
    # L / sqrt(e r0) = 2 * half * sqrt(2): psi^2 = (S_top - S) / (e r0) from y'' = -dr/(2 e r0)
    wavelength_unit = 2 * half
    conicity = np.where(valid, (2 * math.pi / wavelength_unit) ** 2, np.nan)
    regression = np.full(amplitudes.size, np.nan)
    for k in np.flatnonzero(valid):
        xs = np.linspace(c[k] - amplitudes[k], c[k] + amplitudes[k], 201)
        regression[k] = np.polyfit(xs, np.interp(xs, y, dr), 1)[0] / 2
    if not np.all(valid):
        bad = amplitudes[~valid]
        warnings.warn(f"equivalent conicity is NaN at amplitude(s) {', '.join(f'{a * 1e3:g}' for a in bad[:5])}"
                      f"{' ...' if bad.size > 5 else ''} mm: the oscillation reaches beyond "
                      f"the table ({low * 1e3:g} to {high * 1e3:g} mm, flange contact "
                      f"excluded) or delta_r does not restore the wheelset", stacklevel=2)
    table = pd.DataFrame({"amplitude": amplitudes, "conicity": conicity,
                          "conicity_regression": regression, "centre": c})
    if e0 is not None and r0 is not None:
        table["wavelength"] = np.where(valid, wavelength_unit * math.sqrt(e0 * r0), np.nan)
    table.attrs.update(units={"amplitude": "m", "conicity": "-", "conicity_regression": "-",
                              "centre": "m", "wavelength": "m"}, method="EN 15302",
                       range=(low, high))
    if isinstance(geometry, pd.DataFrame):
        table.attrs.update({k: geometry.attrs[k] for k in
                            ("wheel", "rail", "gauge", "inclination", "flange_back", "r0")
                            if k in geometry.attrs})
    return table


# ---------------------------------------------------------------------------------------------
# 4. Hertz and Kalker
# ---------------------------------------------------------------------------------------------
def _elastic(E, nu):
    E, nu = float(E), float(nu)
    if not (math.isfinite(E) and E > 0):
        raise ValueError(f"Young's modulus E must be > 0 [Pa], got {E!r}")
    if E < 1e6:
        raise ValueError(f"E = {E:g} Pa is not plausible for steel; give pascals (210e9)")
    if not (math.isfinite(nu) and 0 <= nu <= 0.5):
        raise ValueError(f"Poisson's ratio nu must be in [0, 0.5], got {nu!r}")
    return E, nu


def hertz_ellipse(Q, A, B, E=210e9, nu=0.3):
    """Semi-axes of the Hertz contact ellipse for the gap ``z = A x^2 + B y^2``.

    Two bodies of the same material (Johnson, Contact Mechanics, section 4.2): with
    ``E* = E / (2 (1 - nu^2))``, eccentricity ``e^2 = 1 - (b/a)^2`` of the ellipse (``a`` the
    larger semi-axis) from ``B'/A' = ((a/b)^2 E(e) - K(e)) / (K(e) - E(e))`` and the larger
    semi-axis from ``a^3 = 3 Q (K - E) / (2 pi E* e^2 A')``, with ``A' <= B'`` the curvature
    sums along ``a`` and ``b`` (docs/contact.md section 4).

    Parameters
    ----------
    Q : float or array_like
        Normal load [N], > 0.
    A, B : float
        Curvature sums [1/m] along the rolling direction (``x``) and laterally (``y``), > 0.
    E : float
        Young's modulus [Pa] (steel: 210e9).
    nu : float
        Poisson's ratio [-] (steel: 0.3).

    Returns
    -------
    (a, b) : floats or arrays
        Semi-axes [m], ``a`` along the rolling direction, ``b`` lateral.
    """
    E, nu = _elastic(E, nu)
    A, B = float(A), float(B)
    if not (A > 0 and B > 0 and math.isfinite(A) and math.isfinite(B)):
        raise ValueError(f"curvature sums must be finite and > 0 [1/m] (a Hertzian, "
                         f"non-conformal contact), got A = {A!r}, B = {B!r}")
    Q = np.asarray(Q, dtype=float)
    if not np.all(np.isfinite(Q)) or np.any(Q <= 0):
        raise ValueError(f"normal load Q must be finite and > 0 [N], got {Q!r}")
    small, large = min(A, B), max(A, B)
    ratio = large / small
    e_star = E / (2 * (1 - nu ** 2))
    if ratio - 1 < 1e-7:  # a circle to 1e-7 (the root is below the bracket)
        m, k_minus_e_over_m = 0.0, math.pi / 4  # circle: (K - E)/m -> pi/4
    else:
        def mismatch(m):
            K, Em = special.ellipk(m), special.ellipe(m)
            return (Em / (1 - m) - K) / (K - Em) - ratio
        m = optimize.brentq(mismatch, 1e-7, 1 - 1e-15, xtol=1e-15, rtol=1e-14)
        k_minus_e_over_m = (special.ellipk(m) - special.ellipe(m)) / m
    major = np.cbrt(3 * Q * k_minus_e_over_m / (2 * math.pi * e_star * small))
    minor = major * math.sqrt(1 - m)
    # the larger semi-axis lies along the direction of the smaller curvature sum
    a, b = (major, minor) if A <= B else (minor, major)
    return (float(a), float(b)) if a.ndim == 0 else (a, b)


#: Kalker's linear creep coefficients (Kalker 1990, Three-dimensional elastic bodies in rolling
#: contact, Table E.3; Kalker 1967): ``g`` = a/b for a <= b, then b/a for a > b; for each
#: row C11, C22, C23, C33 at nu = 0, 0.25, 0.5. docs/contact.md section 4 gives the sources.
KALKER_TABLE = {
    "a<=b": {  # g = a/b
        0.1: ((2.51, 3.31, 4.85), (2.51, 2.52, 2.53), (0.334, 0.473, 0.731), (6.42, 8.28, 11.7)),
        0.2: ((2.59, 3.37, 4.81), (2.59, 2.63, 2.66), (0.483, 0.603, 0.809), (3.46, 4.27, 5.66)),
        0.3: ((2.68, 3.44, 4.80), (2.68, 2.75, 2.81), (0.607, 0.715, 0.889), (2.49, 2.96, 3.72)),
        0.4: ((2.78, 3.53, 4.82), (2.78, 2.88, 2.98), (0.720, 0.823, 0.977), (2.02, 2.32, 2.77)),
        0.5: ((2.88, 3.62, 4.83), (2.88, 3.01, 3.14), (0.827, 0.929, 1.07), (1.74, 1.93, 2.22)),
        0.6: ((2.98, 3.72, 4.91), (2.98, 3.14, 3.31), (0.930, 1.03, 1.18), (1.56, 1.69, 1.86)),
        0.7: ((3.09, 3.81, 4.97), (3.09, 3.28, 3.48), (1.03, 1.14, 1.29), (1.43, 1.50, 1.60)),
        0.8: ((3.19, 3.91, 5.05), (3.19, 3.41, 3.65), (1.13, 1.25, 1.40), (1.34, 1.38, 1.43)),
        0.9: ((3.29, 4.01, 5.12), (3.29, 3.54, 3.82), (1.23, 1.36, 1.51), (1.27, 1.27, 1.27)),
        1.0: ((3.40, 4.12, 5.20), (3.40, 3.67, 3.98), (1.33, 1.47, 1.63), (1.21, 1.19, 1.16)),
    },
    "a>b": {  # g = b/a
        0.9: ((3.51, 4.22, 5.30), (3.51, 3.81, 4.16), (1.44, 1.59, 1.77), (1.16, 1.11, 1.06)),
        0.8: ((3.65, 4.36, 5.42), (3.65, 3.99, 4.39), (1.58, 1.75, 1.94), (1.10, 1.04, 0.954)),
        0.7: ((3.82, 4.54, 5.58), (3.82, 4.21, 4.67), (1.76, 1.95, 2.18), (1.05, 0.965, 0.852)),
        0.6: ((4.06, 4.78, 5.80), (4.06, 4.50, 5.04), (2.01, 2.23, 2.50), (1.01, 0.892, 0.751)),
        0.5: ((4.37, 5.10, 6.11), (4.37, 4.90, 5.56), (2.35, 2.62, 2.96), (0.958, 0.819, 0.650)),
        0.4: ((4.84, 5.57, 6.57), (4.84, 5.48, 6.31), (2.88, 3.24, 3.70), (0.912, 0.747, 0.549)),
        0.3: ((5.57, 6.34, 7.34), (5.57, 6.40, 7.51), (3.79, 4.32, 5.01), (0.868, 0.674, 0.446)),
        0.2: ((6.96, 7.78, 8.82), (6.96, 8.14, 9.79), (5.72, 6.63, 7.89), (0.828, 0.601, 0.341)),
        0.1: ((10.7, 11.7, 12.9), (10.7, 12.8, 16.0), (12.2, 14.6, 18.0), (0.795, 0.526, 0.228)),
    },
}


def _kalker_grid():
    """The table on one axis: log(a/b) from log(0.1) to log(10), coefficients (n, 4, 3)."""
    rows = [(g, c) for g, c in KALKER_TABLE["a<=b"].items()]
    rows += [(1 / g, c) for g, c in KALKER_TABLE["a>b"].items()]
    rows.sort(key=lambda item: item[0])
    ratio = np.array([r for r, _ in rows])
    values = np.array([c for _, c in rows])
    return ratio, values


_KALKER_RATIO, _KALKER_VALUES = _kalker_grid()
_KALKER_NU = np.array([0.0, 0.25, 0.5])


def kalker_coefficients(a_over_b, nu=0.3):
    """Kalker's linear creep coefficients ``(C11, C22, C23, C33)`` for an ellipse ``a/b``.

    Interpolated in Kalker's table (:data:`KALKER_TABLE`): linearly in ``g`` (``a/b`` for
    ``a <= b``, ``b/a`` otherwise, as tabulated) and by the parabola through ``nu = 0, 0.25,
    0.5``; the tabulated points are reproduced exactly (docs/contact.md section 4).

    Parameters
    ----------
    a_over_b : float
        Semi-axis ratio, ``a`` along the rolling direction [-], in [0.1, 10].
    nu : float
        Poisson's ratio [-], in [0, 0.5].

    Returns
    -------
    tuple of float
        ``C11, C22, C23, C33`` [-].
    """
    ratio = float(a_over_b)
    if not (math.isfinite(ratio) and 0.1 - 1e-12 <= ratio <= 10 + 1e-9):
        raise ValueError(f"a/b = {a_over_b!r} is outside Kalker's table (0.1 to 10)")
    nu = float(nu)
    if not (math.isfinite(nu) and 0 <= nu <= 0.5):
        raise ValueError(f"Poisson's ratio nu must be in [0, 0.5], got {nu!r}")
    # interpolate in g of the tabulated half (linear in a/b below 1, in b/a above)
    grid = np.where(_KALKER_RATIO <= 1, _KALKER_RATIO, 2 - 1 / _KALKER_RATIO)
    x = ratio if ratio <= 1 else 2 - 1 / ratio
    k = int(np.clip(np.searchsorted(grid, x) - 1, 0, grid.size - 2))
    t = (x - grid[k]) / (grid[k + 1] - grid[k])
    at_g = (1 - t) * _KALKER_VALUES[k] + t * _KALKER_VALUES[k + 1]  # (4, 3) over nu
    weights = np.array([(nu - 0.25) * (nu - 0.5) / 0.125, -nu * (nu - 0.5) / 0.0625,
                        nu * (nu - 0.25) / 0.125])
    return tuple(float(v) for v in at_g @ weights)


def creep_coefficients(Q, A, B, E=210e9, nu=0.3):
    """Kalker's linear creep coefficients ``f11, f22, f23, f33`` of one wheel's contact.

    ``f11 = G a b C11`` [N], ``f22 = G a b C22`` [N], ``f23 = G (ab)^(3/2) C23`` [N m],
    ``f33 = G (ab)^2 C33`` [N m^2], ``G = E / (2 (1 + nu))``, with ``a, b`` from
    :func:`hertz_ellipse` (docs/contact.md section 4).

    Parameters
    ----------
    Q : float
        Normal load [N].
    A, B : float
        Curvature sums [1/m] along and across the rolling direction.
    E, nu : float
        Young's modulus [Pa], Poisson's ratio [-].

    Returns
    -------
    dict
        ``a``, ``b`` [m], ``C11 .. C33`` [-], ``f11`` [N], ``f22`` [N], ``f23`` [N m],
        ``f33`` [N m^2].
    """
    a, b = hertz_ellipse(Q, A, B, E, nu)
    C11, C22, C23, C33 = kalker_coefficients(a / b, nu)
    G = E / (2 * (1 + nu))
    ab = a * b
    return {"a": a, "b": b, "C11": C11, "C22": C22, "C23": C23, "C33": C33,
            "f11": G * ab * C11, "f22": G * ab * C22, "f23": G * ab ** 1.5 * C23,
            "f33": G * ab ** 2 * C33}


def _curvature_sums(geometry, row, side):
    """Hertz curvature sums A, B [1/m] at one contact (docs/contact.md section 4)."""
    wheel = wheel_profile(geometry.attrs["wheel"] if side == "left" else
                          geometry.attrs["wheel_right"])
    rail = rail_profile(geometry.attrs["rail"] if side == "left" else geometry.attrs["rail_right"])
    s, u = row[f"wheel_{side}"], row[f"rail_{side}"]
    radius, angle = row[f"r_{side}"], row[f"angle_{side}"]
    # profile curvatures, positive where the surface is convex towards the other body
    kw = -wheel.second_derivative(s) / (1 + wheel.slope(s) ** 2) ** 1.5
    kr = -rail.second_derivative(u) / (1 + rail.slope(u) ** 2) ** 1.5
    A = 0.5 * math.cos(angle) / radius  # wheel's rolling circle seen along the normal
    B = 0.5 * (float(kw) + float(kr))
    if B <= 0:
        raise ValueError(f"conformal contact on the {side} wheel at y = {row['y'] * 1e3:g} mm "
                         f"(lateral curvature sum {B:g} 1/m <= 0): Hertz does not apply")
    return A, B


# ---------------------------------------------------------------------------------------------
# 5. Into the model
# ---------------------------------------------------------------------------------------------
#: Lateral displacements [m] of the contact geometry :func:`contact_parameters` derives from
#: (and the report shows): -12 to 12 mm every 0.1 mm.
PARAMETER_Y = np.round(np.arange(-0.012, 0.012 + 1e-9, 1e-4), 10)


def contact_parameters(wheel="S1002", rail="60E1", Q=None, amplitude=3e-3, gauge=1.435,
                       inclination=1 / 40, flange_back=1.360, r0=0.46, E=210e9, nu=0.3,
                       y_contact=0.0, geometry=None, details=False):
    """The vehicle's contact keys from a wheel/rail pair (docs/contact.md section 5).

    ``gamma``: the EN 15302 equivalent conicity at ``amplitude``; ``c_g``: the lateral
    gravitational stiffness per wheelset, ``Q d(tan delta_L - tan delta_R)/dy`` by linear
    regression over the same ``-+ amplitude``; ``c_gpsi = -2 Q e delta_0`` (the yaw term of
    docs/model.md "Yaw dampers"; ``delta_0`` the centred contact angle, ``e`` half the centred
    contact distance); ``chi_x = f11/Q``, ``chi_y = f22/Q``, ``chi_s = f23/(Q r0)``,
    ``chi_z = f33/(Q r0^2)`` from Hertz and Kalker at ``y_contact``.

    Parameters
    ----------
    wheel, rail : Profile or str
        Profiles (:func:`wheel_profile`, :func:`rail_profile`).
    Q : float
        Wheel load [N].
    amplitude : float
        Wheelset lateral amplitude of the equivalent conicity [m].
    gauge, inclination, flange_back, r0 : float
        Track gauge [m], rail inclination [-] or ``"1:N"``, flange-back distance [m], rolling
        radius [m].
    E, nu : float
        Young's modulus [Pa] and Poisson's ratio [-].
    y_contact : float
        Lateral displacement [m] of the Hertz/Kalker evaluation (0: centred).
    geometry : ContactGeometry, optional
        A table already computed for these profiles (then the profile arguments are unused).
    details : bool
        Also return a dict of the intermediate values (e, delta_0, a, b, C_ij, f_ij, ...).

    Returns
    -------
    dict
        ``gamma, c_g, c_gpsi, chi_x, chi_y, chi_s, chi_z``; with ``details``, ``(keys, info)``.
    """
    if Q is None:
        raise TypeError("contact_parameters needs the wheel load Q [N]")
    Q = float(Q)
    if not (math.isfinite(Q) and Q > 0):
        raise ValueError(f"wheel load Q must be > 0 [N], got {Q!r}")
    amplitude = float(amplitude)
    if not (math.isfinite(amplitude) and 0 < amplitude <= 0.05):
        raise ValueError(f"amplitude must be in (0, 0.05] m, got {amplitude!r}"
                         + (" (millimetres? give metres)" if amplitude > 0.05 else ""))
    E, nu = _elastic(E, nu)
    if geometry is None:
        geometry = contact_geometry(wheel, rail, gauge=gauge, inclination=inclination,
                                    flange_back=flange_back, r0=r0, y=PARAMETER_Y)
    table = equivalent_conicity(geometry, [amplitude])
    gamma = float(table.conicity.iloc[0])
    if not math.isfinite(gamma):
        raise ValueError(f"no equivalent conicity at amplitude {amplitude * 1e3:g} mm (beyond "
                         f"the flange or the table)")
    c_g, c_gpsi, centre = _gravitational(geometry, table, Q, amplitude)
    e0, delta0 = geometry.attrs["e0"], geometry.attrs["angle0"]
    k = int(np.argmin(np.abs(geometry.y.to_numpy() - y_contact)))
    row = geometry.iloc[k]
    creep = {}
    for side in ("left", "right"):
        A, B = _curvature_sums(geometry, row, side)
        creep[side] = creep_coefficients(Q / math.cos(row[f"angle_{side}"]), A, B, E, nu)
        creep[side].update(A=A, B=B)
    mean = {key: (creep["left"][key] + creep["right"][key]) / 2 for key in creep["left"]}
    r0 = geometry.attrs["r0"]
    keys = {"gamma": gamma, "c_g": c_g, "c_gpsi": c_gpsi, "chi_x": mean["f11"] / Q,
            "chi_y": mean["f22"] / Q, "chi_s": mean["f23"] / (Q * r0),
            "chi_z": mean["f33"] / (Q * r0 ** 2)}
    if details:
        info = {"e": e0, "delta_0": delta0, "amplitude": amplitude, "centre": centre,
                "conicity_regression": float(table.conicity_regression.iloc[0]),
                "y_contact": float(row["y"]), "Q": Q, "E": E, "nu": nu, **mean,
                "left": creep["left"], "right": creep["right"]}
        return keys, info
    return keys


def _gravitational(geometry, conicity, Q, amplitude):
    """c_g by regression of Q (tan delta_L - tan delta_R) over the oscillation, and c_gpsi."""
    centre = float(conicity.centre.iloc[0])
    window = (geometry.y >= centre - amplitude) & (geometry.y <= centre + amplitude)
    tan_diff = np.tan(geometry.angle_left[window]) - np.tan(geometry.angle_right[window])
    c_g = Q * float(np.polyfit(geometry.y[window], tan_diff, 1)[0])
    c_gpsi = -2 * Q * geometry.attrs["e0"] * geometry.attrs["angle0"]
    return c_g, float(c_gpsi), centre


def critical_speed_amplitude(vehicle, conicity, progress=False, **kwargs):
    """The linear critical speed with ``gamma`` set to the equivalent conicity at each amplitude.

    The quasi-linear picture of the nonlinear wheelset (docs/contact.md section 6): where the
    curve dips below the small-amplitude critical speed, a large enough disturbance starts
    hunting at a lower speed.

    Parameters
    ----------
    vehicle : Vehicle or str
        The vehicle (its other parameters unchanged).
    conicity : pandas.DataFrame
        From :func:`equivalent_conicity` (rows with NaN conicity are kept, with NaN speeds).
    progress : bool or None
        A progress bar on stderr: True always, False (default) never, None only on a
        terminal.
    **kwargs
        Passed to :func:`railss.critical_speed` (``v_min``, ``v_max``, ``tol``).

    Returns
    -------
    pandas.DataFrame
        ``amplitude`` [m], ``conicity`` [-], ``critical_speed`` [m/s], ``frequency`` [Hz],
        ``mode``, ``status``.
    """
    from .stability import critical_speed_sweep
    from .vehicle_file import load_vehicle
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
    table.attrs.update(sweep.attrs, units={"amplitude": "m", "conicity": "-",
                                           "critical_speed": "m/s", "frequency": "Hz"})
    table.attrs.update({k: conicity.attrs[k] for k in ("wheel", "rail") if k in conicity.attrs})
    return table
