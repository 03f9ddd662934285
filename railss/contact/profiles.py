"""Wheel and rail profiles: the built-in S1002, 60E1, 54E1, cones and a knife edge, or CSV files.

docs/contact.md section 1. A :class:`Profile` is a height ``z(y)`` over a lateral position
``y`` [m], a cubic spline through its points; files are in millimetres, as profile measuring
devices write them.
"""

import difflib
import math
import os
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import interpolate

from .. import _files, _validate

__all__ = ["Profile", "wheel_profile", "rail_profile", "read_profile_csv", "profile_names",
           "is_builtin", "profile_beside", "parse_inclination", "MIN_PROFILE_POINTS", "PROFILE_EXTENT",
           "MIN_PROFILE_SPAN", "FLANGE_RUN"]

#: Fewest points a profile read from a file may have.
MIN_PROFILE_POINTS = 5
#: A profile's points lie within this of its origin (a wheel's taping line, a rail's centre
#: line) [m]: the largest wheels are 1.25 m across, a rail 0.2 m high.
PROFILE_EXTENT = 1.0
#: A profile spans at least this laterally [m]: a wheel spans about 130 mm, a rail head 70 mm,
#: and the wheelset's excursions need more than 10 mm of both.
MIN_PROFILE_SPAN = 0.010
#: A wheel's flange is steeper than 45 degrees over at least this length [m] (a measured
#: profile's noise makes single steep points, no flange).
FLANGE_RUN = 1e-3
#: Sampling step of the built-in analytic profiles [m].
_STEP = 5e-5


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
        self.y = _validate.array(y, f"{self.name}: lateral positions y", "m", finite=False)
        self.z = _validate.array(z, f"{self.name}: heights z", "m", finite=False)
        _check_points(self.y, self.z, [f"point {k}" for k in range(self.y.size)], self.name,
                      kind)
        if kind == "wheel":
            self.inner_face = (float(self.y[0]) if inner_face is None
                               else _validate.number(inner_face, "inner_face", "m"))
        else:
            self.inner_face = None
        self._spline = interpolate.CubicSpline(self.y, self.z)
        self._d1, self._d2 = self._spline.derivative(1), self._spline.derivative(2)
        self.flange_root = _flange_root(self.y, self.z) if kind == "wheel" else None

    def __repr__(self):
        return (f"Profile({self.name!r}, {self.kind}, {self.y.size} points, "
                f"{self.y[0] * 1e3:g} to {self.y[-1] * 1e3:g} mm)")

    def to_pandas(self):
        """The points as a new DataFrame: ``y``, ``z`` [m], then ``name``, ``kind`` and (wheels)
        ``inner_face`` [m] as constant columns, so that a CSV of it stands alone."""
        frame = pd.DataFrame({"y": self.y, "z": self.z, "name": self.name, "kind": self.kind})
        if self.kind == "wheel":
            frame["inner_face"] = self.inner_face
        return frame

    def plot(self, **kwargs):
        """Plot with :func:`railss.contact_plot.profile_plot`; returns its Figure."""
        from ..contact_plot import profile_plot  # the one upward import: plotting

        return profile_plot(self, **kwargs)

    def height(self, y):
        """``z`` at ``y`` [m]."""
        return self._spline(y)

    def slope(self, y):
        """``dz/dy`` at ``y`` [-]."""
        return self._d1(y)

    def second_derivative(self, y):
        """``d2z/dy2`` at ``y`` [1/m]."""
        return self._d2(y)


def _flange_root(y, z):
    """The flange root [m]: the outermost point steeper than 45 degrees whose steepness is
    sustained, the profile rising (or falling) by at least :data:`FLANGE_RUN` over the
    :data:`FLANGE_RUN` inwards of it; -inf for a wheel without a flange."""
    steep = np.flatnonzero(np.abs(np.gradient(z, y)) > 1.0)
    start = y[steep] - FLANGE_RUN
    inside = start >= y[0]
    rise = np.abs(np.interp(start, y, z) - z[steep])
    flange = steep[inside & (rise >= FLANGE_RUN)]
    return float(y[flange[-1]]) if flange.size else -math.inf


def _check_points(y, z, rows, name, kind, file=False):
    """The track CSV reader's discipline (railss.track), in millimetres, and magnitudes a
    profile can have: within :data:`PROFILE_EXTENT`, at least :data:`MIN_PROFILE_SPAN` wide.
    ``file``: the points came from a file in millimetres (else from the API, in metres), for
    the unit of the messages."""
    _validate.check_samples(y, z, rows, name, MIN_PROFILE_POINTS,
                            labels=("lateral position", "height"), unit=("mm", 1e3))
    unit, scale = ("mm", 1e3) if file else ("m", 1.0)
    given = "a profile file is in millimetres" if file else "a Profile takes metres"
    for label, values in (("lateral position", y), ("height", z)):
        k = int(np.argmax(np.abs(values)))
        if abs(values[k]) > PROFILE_EXTENT:
            # millimetres given as metres: the values are 1000 times a profile's
            hint = (f"; the values look like millimetres: {given}"
                    if not file and np.abs(values).max() / 1e3 <= PROFILE_EXTENT else "")
            raise ValueError(f"{name}: {label} {values[k] * scale:g} {unit} at {rows[k]} is "
                             f"implausible for a {kind} profile (its points lie within "
                             f"{PROFILE_EXTENT * scale:g} {unit} of its origin){hint}")
    span = y[-1] - y[0]
    if span < MIN_PROFILE_SPAN:
        hint = ("; the file looks like metres: a profile file is in millimetres"
                if file and span * 1e3 >= MIN_PROFILE_SPAN else "")
        raise ValueError(f"{name}: the lateral positions span only {span * scale:g} {unit} "
                         f"({y[0] * scale:g} to {y[-1] * scale:g} {unit}): a {kind} profile "
                         f"spans {'about 130 mm' if kind == 'wheel' else 'a rail head, about 70 mm'}"
                         f", at least {MIN_PROFILE_SPAN * scale:g} {unit}{hint}")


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
        (naming the line); a value beyond :data:`PROFILE_EXTENT` or a lateral span below
        :data:`MIN_PROFILE_SPAN` (a file in metres, say).
    """
    path = str(path)
    y, z, rows = _files.read_pairs(path, "lateral position [mm], height [mm]")
    if kind not in ("wheel", "rail"):
        raise ValueError(f"profile kind must be 'wheel' or 'rail', got {kind!r}")
    y, z = np.array(y) * 1e-3, np.array(z) * 1e-3
    _check_points(y, z, rows, path, kind, file=True)
    face = (-0.070 if inner_face is None
            else _validate.number(inner_face, "inner_face", "mm") * 1e-3)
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
            if not (one > 0 and n > 0):  # also refuses nan
                raise ValueError(f"inclination {value!r} must be '1:N' with N > 0")
            tangent = one / n  # 1:inf is 0, an upright rail
            if not tangent < 0.5:
                raise ValueError(f"inclination {value!r} is steeper than 1:2 (a tangent of "
                                 f"{tangent:g}); rails lean 1:20 or 1:40, cones 1:10 to 1:40")
            return tangent
        try:
            value = float(text)
        except ValueError:
            raise ValueError(f"inclination {value!r} is not '1:N' or a number") from None
    value = _validate.number(value, "inclination", "-", finite=False)
    if not math.isfinite(value) or not 0 <= value < 0.5:
        raise ValueError(f"inclination {value!r} must be a tangent in [0, 0.5) such as 0.025 "
                         f"or '1:40'")
    return value


def inclination_text(value):
    """A rail inclination as people write it: ``"1:40"`` for a tangent of 0.025, ``"0
    (upright)"`` for an upright rail (``value`` as :func:`parse_inclination` takes it)."""
    tangent = parse_inclination(value)
    return f"1:{1 / tangent:g}" if tangent > 0 else "0 (upright)"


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


#: Names of the built-in rails, with their UIC aliases.
_RAIL_NAMES = {"60E1": "60E1", "UIC60": "60E1", "54E1": "54E1", "UIC54": "54E1",
               "KNIFE-EDGE": "knife-edge"}


def _is_file(text):
    try:
        return Path(text).is_file()
    except (OSError, ValueError):  # a name too long for a path, a NUL byte: no such file
        return False


def _is_cone(text):
    """``"cone 1:40"`` names a cone (and ``"cone 1:0"`` a bad one); ``"cone_measured.csv"``
    or any file not named as a cone does not."""
    if not text.lower().startswith("cone"):
        return False
    try:
        parse_inclination(text[4:])
    except ValueError:
        return not (text.lower().endswith(".csv") or _is_file(text))
    return True


def is_builtin(name, kind):
    """Whether ``name`` names a built-in ``kind`` profile (``"S1002"``, ``"cone 1:40"``,
    ``"60E1"``, ...) rather than a file: a built-in name wins over a file of that name."""
    if not isinstance(name, str):
        return False
    text = name.strip()
    if kind == "wheel":
        return text.upper() == "S1002" or _is_cone(text)
    return text.upper() in _RAIL_NAMES


def profile_beside(name, kind, folder):
    """What a profile ``name`` given in a file in ``folder`` means: a relative path to a file
    in ``folder`` (there, or named ``.csv``) becomes that path, absolute; a built-in name, an
    absolute path or anything else is returned as it is.

    Parameters
    ----------
    name : object
        A ``wheel`` or ``rail`` as a file gives it (e.g. a vehicle file's ``[contact]``).
    kind : {"wheel", "rail"}
    folder : path-like
        The file's folder.
    """
    if not isinstance(name, str) or is_builtin(name, kind):
        return name
    text = name.strip()
    try:
        path = Path(folder).absolute() / text
    except ValueError:  # a NUL byte: no path
        return name
    if Path(text).is_absolute() or not (_is_file(path) or text.lower().endswith(".csv")):
        return name
    return str(path)


def _builtin(text, kind):
    """The built-in profile ``text`` names (see :func:`is_builtin`)."""
    if kind == "wheel" and text.upper() == "S1002":
        s = np.arange(-70.0, 60.0 + 1e-9, _STEP * 1e3)
        return Profile("S1002", "wheel", s * 1e-3, _s1002(s) * 1e-3, inner_face=-0.070,
                       source=_WHEELS["S1002"])
    if kind == "wheel":
        taper = parse_inclination(text[4:])
        y, z = _cone(taper)
        return Profile(f"cone {text[4:].strip()}", "wheel", y, z, inner_face=-0.070,
                       source=f"a plain cone of conicity {taper:g} with a 70-degree flange")
    name = _RAIL_NAMES[text.upper()]
    if name != "knife-edge":
        widths = (20.456 / 2, 52.053 / 2) if name == "60E1" else (20.024 / 2, 49.727 / 2)
        y, z = _rail_from_half(*_arc_rail(widths, (300.0, 80.0, 13.0)))
        return Profile(name, "rail", y, z, source=_RAILS[name])
    # a 5 mm crown radius: sharp enough to pin the contact, smooth enough to sample
    radius, u = 5.0, np.arange(-6.0, 6.0 + 1e-9, 0.005)
    crown = radius * 20 / math.sqrt(1 + 20 ** 2)  # where the crown meets the 20:1 flanks
    z = np.where(np.abs(u) <= crown, -(radius - np.sqrt(np.maximum(radius ** 2 - u ** 2, 0))),
                 -(radius - math.sqrt(radius ** 2 - crown ** 2)) - (np.abs(u) - crown) * 20)
    return Profile("knife-edge", "rail", u * 1e-3, z * 1e-3, source=_RAILS["knife-edge"])


def _profile(name_or_path, kind):
    if isinstance(name_or_path, Profile):
        if name_or_path.kind != kind:
            raise ValueError(f"{name_or_path.name} is a {name_or_path.kind} profile, not a "
                             f"{kind} profile")
        return name_or_path
    if not isinstance(name_or_path, (str, os.PathLike)):
        raise ValueError(f"a {kind} profile is a name, a CSV file path or a Profile, got "
                         f"{_validate.show(name_or_path)}")
    text = str(name_or_path).strip()
    if is_builtin(text, kind):
        return _builtin(text, kind)
    if _is_file(text):
        return read_profile_csv(text, kind)
    if text.lower().endswith(".csv"):
        raise ValueError(f"{kind} profile file {text!r} does not exist")
    names = profile_names(kind)
    close = difflib.get_close_matches(text, names, n=2, cutoff=0.5)
    hint = f"; did you mean {' or '.join(repr(c) for c in close)}?" if close else ""
    raise ValueError(f"unknown {kind} profile {text!r}{hint} (built in: {', '.join(names)}; "
                     f"or a CSV file of lateral position, height in mm)")
