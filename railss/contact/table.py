"""Contact tables: ``delta_r(y)`` and the two contact angles over the lateral displacement.

The nonlinear wheel-rail forces (docs/nonlinear.md) take the rolling-radius difference
and the contact angles of a wheelset as a table over its lateral displacement ``y``: a
:class:`ContactTable`, from :func:`railss.contact_geometry` (:func:`contact_table`) or from
a CSV file of ``y, delta_r, angle_left, angle_right`` in mm, mm, rad, as other programs and
measuring systems write them (:func:`read_contact_table`; :meth:`ContactTable.to_csv` writes
the same format). A table is checked as profile files are: units, finite numbers, strictly
increasing ``y``, enough rows, rows on both sides of the centre and the centred row.
"""

import csv
import dataclasses
import math
import os
import re

import numpy as np
import pandas as pd

from .. import _files, _validate
from .geometry import FLANGE_ANGLE, ContactGeometry
from .profiles import inclination_text

__all__ = ["ContactTable", "contact_table", "read_contact_table", "MIN_TABLE_ROWS",
           "TABLE_COLUMNS"]

#: Fewest rows a contact table may have.
MIN_TABLE_ROWS = 5
#: The columns of a contact table file, with their units (SI in :class:`ContactTable`).
TABLE_COLUMNS = ("y [mm]", "delta_r [mm]", "angle_left [rad]", "angle_right [rad]")
#: A lateral displacement within this of 0 is the centred row [m] (a file's "-0.000").
_CENTRE_TOL = 1e-9
#: A table in millimetres reaches further than this from the centre [mm]: a smaller reach
#: is a table in metres (0.01 for 10 mm); a wheelset's play is tens of millimetres at most.
_MIN_REACH_MM, _MAX_REACH_MM = 0.1, 100.0
#: No rolling-radius difference of a wheelset reaches this [m] (a flange is about 30 mm high).
_MAX_DELTA_R = 0.1


@dataclasses.dataclass(frozen=True, eq=False)
class ContactTable:
    """A wheelset's rolling-radius difference and contact angles over its lateral displacement.

    Validated on creation (the same checks as :func:`read_contact_table`); the arrays are
    read-only copies. ``len(table)`` is the number of rows.

    Parameters
    ----------
    y : array_like
        Lateral displacements of the wheelset to the left [m], strictly increasing, on both
        sides of the centre, with the centred row ``y = 0``.
    delta_r : array_like
        Rolling-radius difference ``r_left - r_right`` [m] at each ``y``; its centred value
        need not be 0 (the force law takes each value less its centred one).
    angle_left, angle_right : array_like
        Contact angles of the left and right wheels [rad], positive where the contact normal
        leans towards the track centre (docs/nonlinear.md), each in (-pi/2, pi/2).
    flange_clearance : (float or None, float or None) or float, optional
        The displacements nearest the centre where flange contact begins [m]: to the right
        (negative) and to the left (positive), None (or -inf / inf) on a side the table never
        reaches it; a float ``c`` is ``(-c, c)``. Default: where a contact angle first exceeds
        :data:`railss.contact.geometry.FLANGE_ANGLE` (45 degrees) on each side.
    source : str
        Where the table comes from.
    """

    y: np.ndarray
    delta_r: np.ndarray
    angle_left: np.ndarray
    angle_right: np.ndarray
    flange_clearance: tuple = None
    source: str = ""

    def __post_init__(self):
        name = self.source or "contact table"
        arrays = {}
        for field in ("y", "delta_r", "angle_left", "angle_right"):
            unit = "rad" if field.startswith("angle") else "m"
            value = _validate.array(getattr(self, field), f"{name}: {field}", unit,
                                    finite=False)
            if value.ndim != 1:
                raise ValueError(f"{name}: {field} must be 1-D, got shape {value.shape}")
            arrays[field] = value
        y = arrays["y"]
        for field, value in arrays.items():
            if value.shape != y.shape:
                raise ValueError(f"{name}: y and {field} must have the same length, got "
                                 f"{y.size} and {value.size}")
        reach = float(np.max(np.abs(y))) if y.size and np.all(np.isfinite(y)) else 0.0
        if reach > _MAX_REACH_MM * 1e-3:
            raise ValueError(f"{name}: lateral displacements up to {reach:g} m are beyond any "
                             f"wheelset's play: give metres (10 mm is 0.01)")
        _check_table(arrays, [f"row {k}" for k in range(y.size)], name)
        for value in arrays.values():
            value.flags.writeable = False
        for field, value in arrays.items():
            object.__setattr__(self, field, value)
        object.__setattr__(self, "source", str(self.source))
        object.__setattr__(self, "flange_clearance", self._clearance(name))

    def _clearance(self, name):
        """The checked ``(low, high)`` of ``flange_clearance``, found from the angles if None."""
        value = self.flange_clearance
        if value is None:
            on_flange = np.maximum(self.angle_left, self.angle_right) > FLANGE_ANGLE
            low, high = self.y[on_flange & (self.y < 0)], self.y[on_flange & (self.y > 0)]
            return (float(low.max()) if low.size else None,
                    float(high.min()) if high.size else None)
        if not isinstance(value, (tuple, list)):
            value = _validate.number(value, f"{name}: flange_clearance", "m", minimum=0.0)
            value = (-value, value)
        if len(value) != 2:
            raise ValueError(f"{name}: flange_clearance must be (low, high) [m] or one "
                             f"clearance, got {_validate.show(value)}")
        # -inf / inf: never reached, as ContactGeometry.y_flange says it
        low, high = (None if v is None or (isinstance(v, float) and math.isinf(v)) else
                     _validate.number(v, f"{name}: flange_clearance", "m") for v in value)
        if (low is not None and low > 0) or (high is not None and high < 0):
            raise ValueError(f"{name}: flange_clearance (low, high) must have low <= 0 <= "
                             f"high [m], got {_validate.show(tuple(value))}")
        return low, high

    def __len__(self):
        return int(self.y.size)

    def __repr__(self):
        low, high = (f"{v * 1e3:g}" if v is not None else "none" for v in self.flange_clearance)
        return (f"ContactTable({len(self)} rows, y {self.y[0] * 1e3:g} to {self.y[-1] * 1e3:g} "
                f"mm, flange at {low} / {high} mm, source={self.source!r})")

    @property
    def nearest_flange(self):
        """The clearance [m] to the nearer flange, ``min(-low, high)`` of
        :attr:`flange_clearance` over the sides that reach it; None if neither does."""
        sides = [abs(v) for v in self.flange_clearance if v is not None]
        return min(sides) if sides else None

    def to_pandas(self):
        """A new DataFrame of the columns ``y``, ``delta_r`` [m], ``angle_left``,
        ``angle_right`` [rad]."""
        return pd.DataFrame({"y": self.y, "delta_r": self.delta_r,
                             "angle_left": self.angle_left, "angle_right": self.angle_right})

    def to_csv(self, path):
        """Write the table file that :func:`read_contact_table` reads back: a ``#`` line
        naming the source, the header :data:`TABLE_COLUMNS`, then ``y`` and ``delta_r`` in
        mm and the angles in rad (17 significant digits). Atomic (railss._files); returns
        the path."""
        path = _files.check_file(path, "contact table file")
        lines = [f"# railss contact table: {self.source or 'no source given'}",
                 ",".join(TABLE_COLUMNS)]
        lines += [",".join(f"{value:.17g}" for value in row) for row in zip(
            self.y * 1e3, self.delta_r * 1e3, self.angle_left, self.angle_right)]
        return _files.write_text(path, "\n".join(lines) + "\n")


def _check_table(arrays, rows, name, scale=(1.0, "m")):
    """Every check of a contact table (SI arrays), naming the first offending row.

    ``scale`` is how lengths are printed in the messages: (factor from metres, unit).
    """
    y, delta_r = arrays["y"], arrays["delta_r"]
    factor, unit = scale
    if y.size < MIN_TABLE_ROWS:
        raise ValueError(f"{name}: a contact table needs at least {MIN_TABLE_ROWS} rows, got "
                         f"{y.size}")
    # finite numbers and a strictly increasing y, as for profile files (the row named)
    for field, label in (("delta_r", "delta_r"), ("angle_left", "left contact angle"),
                         ("angle_right", "right contact angle")):
        _validate.check_samples(y, arrays[field], rows, name, MIN_TABLE_ROWS,
                                labels=("lateral displacement", label), unit=(unit, factor))
    if not (y[0] < 0 < y[-1]):
        side = ">=" if y[0] >= 0 else "<="
        raise ValueError(f"{name}: the table covers only y {side} 0 ({y[0] * factor:g} to "
                         f"{y[-1] * factor:g} {unit}): one-sided; it needs rows on both sides "
                         f"of the centre and the centred row y = 0")
    centre = np.flatnonzero(np.abs(y) <= _CENTRE_TOL)
    if centre.size == 0:
        k = int(np.searchsorted(y, 0.0))
        raise ValueError(f"{name}: no centred row y = 0 (the rows jump from "
                         f"{y[k - 1] * factor:g} {unit} at {rows[k - 1]} to {y[k] * factor:g} "
                         f"{unit} at {rows[k]}): the force law takes each value less its "
                         f"centred one")
    k0 = int(centre[0])
    for side in ("left", "right"):
        angle = arrays[f"angle_{side}"]
        big = np.flatnonzero(np.abs(angle) >= math.pi / 2)
        if big.size:
            k = int(big[0])
            raise ValueError(f"{name}: {side} contact angle {angle[k]:g} at {rows[k]} is not "
                             f"in (-pi/2, pi/2) rad: degrees? give radians ({angle[k]:g} "
                             f"degrees is {math.radians(angle[k]):.6g} rad)")
        if abs(angle[k0]) > FLANGE_ANGLE:
            raise ValueError(f"{name}: the centred {side} contact angle {angle[k0]:g} rad at "
                             f"{rows[k0]} is steeper than 45 degrees (flange contact with the "
                             f"wheelset centred): degrees? give radians ({angle[k0]:g} degrees "
                             f"is {math.radians(angle[k0]):.6g} rad)")
        low = np.flatnonzero(angle < -FLANGE_ANGLE)
        if low.size:
            k = int(low[0])
            raise ValueError(f"{name}: {side} contact angle {angle[k]:g} rad at {rows[k]} is "
                             f"steeper than -45 degrees: the table's angles have the opposite "
                             f"sign; they are positive where the contact normal leans towards "
                             f"the track centre")
    big = np.flatnonzero(np.abs(delta_r) > _MAX_DELTA_R)
    if big.size:
        k = int(big[0])
        raise ValueError(f"{name}: delta_r {delta_r[k] * factor:g} {unit} at {rows[k]} is beyond "
                         f"any wheel pair's rolling-radius difference (at most "
                         f"{_MAX_DELTA_R * factor:g} {unit}): a table in other units?")
    dy = y - y.mean()
    slope = float(np.dot(dy, delta_r - delta_r.mean()) / np.dot(dy, dy))  # least squares
    if slope < 0:
        raise ValueError(f"{name}: delta_r falls as y grows (slope {slope:.3g}): it must be "
                         f"r_left - r_right with y positive to the left; the table's delta_r "
                         f"or y has the opposite sign")


def _read_rows(path, columns, name):
    """A CSV text file of ``len(columns)`` numeric columns -> (values, rows, header).

    The n-column form of :func:`railss._files.read_pairs` (two columns), with its rules:
    blank and ``#`` lines skipped, header lines allowed before the data, a byte-order mark
    fine, a file that is not UTF-8 text or a malformed line an error naming the file and the
    line (``name``, the path as the messages show it). ``header`` is the text of the header
    lines (for the units they state).
    """
    what = ", ".join(columns)
    n = len(columns)
    try:
        with open(path, "rb") as file:
            text = file.read().decode("utf-8-sig")
    except UnicodeDecodeError as error:
        raise ValueError(f"{name}: not a text CSV file (byte {error.start} is not UTF-8); "
                         f"expected {n} columns of numbers, {what}") from None
    except OSError as error:
        raise ValueError(f"{name}: cannot read the contact table: {error.strerror}") from None
    except ValueError:  # a NUL byte in the name
        raise ValueError(f"{name}: not a file name (it holds a NUL character)") from None
    if "\0" in text:
        raise ValueError(f"{name}: not a text CSV file (it holds NUL bytes); expected {n} "
                         f"columns of numbers, {what}")
    values, rows, header = [], [], []
    for number, fields in enumerate(csv.reader(text.splitlines()), start=1):
        if not fields or not "".join(fields).strip() or fields[0].lstrip().startswith("#"):
            continue
        if len(fields) != n:
            raise ValueError(f"{name}: line {number}: expected {n} columns ({what}), got "
                             f"{len(fields)}: {','.join(fields)!r}")
        try:
            values.append([float(f) for f in fields])
        except ValueError:
            if not rows:  # a header
                header.append(fields)
                continue
            raise ValueError(f"{name}: line {number}: not a number: "
                             f"{','.join(fields)!r}") from None
        rows.append(f"line {number}")
    return np.array(values, dtype=float).reshape(-1, n), rows, header


#: A unit in a header field: "y [mm]", "angle (deg)", "y/mm".
_UNIT = re.compile(r"[\[(/]\s*([^\])/]+?)\s*[\])]?\s*$")
_DEGREES = ("deg", "degree", "degrees", "°", "grad")


def _header_units(name, header):
    """Refuse a header that states metres for the lengths or degrees for the angles."""
    for fields in header:
        for k, field in enumerate(fields):
            match = _UNIT.search(field.strip())
            unit = match.group(1).strip().lower() if match else ""
            if k < 2 and unit == "m":
                raise ValueError(f"{name}: column {k + 1} ({field.strip()!r}) is in metres: "
                                 f"give millimetres (the columns are {', '.join(TABLE_COLUMNS)})")
            if k >= 2 and unit in _DEGREES:
                raise ValueError(f"{name}: column {k + 1} ({field.strip()!r}) is in degrees: "
                                 f"give radians (the columns are {', '.join(TABLE_COLUMNS)})")


def read_contact_table(path):
    """A contact table from a CSV file of ``y, delta_r, angle_left, angle_right``.

    Four comma-separated columns: the wheelset's lateral displacement to the left [mm] (rows
    strictly increasing or strictly decreasing in it), the
    rolling-radius difference ``r_left - r_right`` [mm], the left and right contact angles
    [rad], positive where the contact normal leans towards the track centre (docs/model.md
    section 9). Blank lines and lines starting with ``#`` are skipped, header lines may come
    before the data (a unit they state in brackets is checked), a byte-order mark is fine.

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    ContactTable
        Its flange clearance where a contact angle first exceeds 45 degrees on each side.

    Raises
    ------
    ValueError
        One line naming the file and the row: a binary or malformed file; a table in metres
        or in degrees; a non-finite number; ``y`` not strictly monotone; fewer than
        :data:`MIN_TABLE_ROWS` rows; a one-sided table or one without the centred row
        ``y = 0``; angles or ``delta_r`` of the opposite sign convention.
    """
    if not isinstance(path, (str, os.PathLike)):
        raise ValueError(f"a contact table file is a path, got {_validate.show(path)}")
    path = os.fspath(path)
    name = path if path.isprintable() else repr(path)  # a message stays one line
    values, rows, header = _read_rows(path, TABLE_COLUMNS, name)
    _header_units(name, header)
    y_mm = values[:, 0]
    if np.all(np.isfinite(y_mm)) and y_mm.size >= MIN_TABLE_ROWS:
        reach = float(np.max(np.abs(y_mm)))
        if reach < _MIN_REACH_MM:
            raise ValueError(f"{name}: lateral displacements reach only {reach:g}: the table "
                             f"looks like metres; give millimetres (10 mm is 10, not 0.01)")
        if reach > _MAX_REACH_MM:
            raise ValueError(f"{name}: lateral displacements up to {reach:g} mm are beyond "
                             f"any wheelset's play (the columns are {', '.join(TABLE_COLUMNS)})")
    if y_mm.size > 1 and np.all(np.diff(y_mm) < 0):  # written from left to right: turn it
        values, rows = values[::-1], rows[::-1]
    arrays = {"y": values[:, 0] * 1e-3, "delta_r": values[:, 1] * 1e-3,
              "angle_left": values[:, 2], "angle_right": values[:, 3]}
    _check_table(arrays, rows, name, scale=(1e3, "mm"))
    return ContactTable(**arrays, source=f"file {name}")


def contact_table(geometry):
    """The contact table of a :func:`railss.contact_geometry` result.

    Parameters
    ----------
    geometry : ContactGeometry
        Its ``y``, ``delta_r``, ``angle_left``, ``angle_right`` columns; its ``y`` must hold
        the centred row and both sides of it (the default grid does).

    Returns
    -------
    ContactTable
        With the geometry's :attr:`~ContactGeometry.y_flange` as the flange clearance.
    """
    if not isinstance(geometry, ContactGeometry):
        raise TypeError(f"geometry must be a ContactGeometry (railss.contact_geometry), got "
                        f"{type(geometry).__name__}")
    low, high = geometry.y_flange
    source = (f"contact_geometry of {geometry.wheel} on {geometry.rail} at "
              f"{inclination_text(geometry.inclination)}, gauge {geometry.gauge * 1e3:g} mm, "
              f"flange-back {geometry.flange_back * 1e3:g} mm, r0 {geometry.r0:g} m")
    return ContactTable(*(geometry[c].to_numpy() for c in ("y", "delta_r", "angle_left",
                                                           "angle_right")),
                        flange_clearance=(low if math.isfinite(low) else None,
                                          high if math.isfinite(high) else None),
                        source=source)
