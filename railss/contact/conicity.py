"""Equivalent conicity after EN 15302: the integration method and the linear regression.

docs/contact.md section 3. :func:`equivalent_conicity` takes a :func:`contact_geometry`
result or a tabulated ``(y, delta_r)`` pair; its result is an :class:`EquivalentConicity`.
"""

import dataclasses
import functools
import math
import typing
import warnings

import numpy as np
import pandas as pd
from scipy import special

from .. import _validate
from .._results import ResultTable
from .geometry import LENGTHS, ContactGeometry, length_text, length_unit, plausible

__all__ = ["EquivalentConicity", "equivalent_conicity", "PAIR_CONTEXT", "MAX_NODES",
           "BYTES_PER_NODE", "CONICITY_ROUNDING"]

#: Most Gauss-Legendre nodes of the wavelength integral: scipy finds them in O(n^2) time (7 s
#: for 10000), the integral converges with far fewer, and more bring the rounding of the
#: potential near the turning points in (see :data:`CONICITY_ROUNDING`).
MAX_NODES = 4096
#: Memory of one amplitude at one node [bytes]: the rows of nodes the integral holds at once
#: (tracemalloc: 48.5 bytes, for 1000 amplitudes at 256 nodes and 100 at 2560).
BYTES_PER_NODE = 50
#: Largest rounding error [-] an equivalent conicity may carry; smaller amplitudes are refused.
CONICITY_ROUNDING = 1e-7
_EPS = np.finfo(float).eps

#: The wheel/rail pair's set-up an :class:`EquivalentConicity` of a contact geometry keeps,
#: and writes as constant columns in :meth:`EquivalentConicity.to_pandas`.
PAIR_CONTEXT = ("wheel", "rail", "gauge", "inclination", "flange_back", "r0")


@dataclasses.dataclass(frozen=True, eq=False)
class EquivalentConicity(ResultTable):
    """The equivalent conicity of :func:`equivalent_conicity`, one row per amplitude.

    Not a DataFrame: ``conicity["conicity"]`` (a column of :attr:`table`) and
    ``len(conicity)`` (its rows) work, anything else DataFrame-like goes through
    :attr:`table` or :meth:`to_pandas`.

    Attributes
    ----------
    table : pandas.DataFrame
        Columns ``amplitude`` [m], ``conicity`` [-] (EN 15302 integration),
        ``conicity_regression`` [-], ``centre`` [m] and, from a contact geometry,
        ``wavelength`` [m] (units in :attr:`units`).
    y_range : (float, float)
        The lateral displacements [m] the oscillation may span: the table's, without flange
        contact.
    method : str
        ``"EN 15302"``.
    wheel, rail : str or None
        The profiles' names (None for a tabulated ``(y, delta_r)``; likewise below).
    gauge : float or None
        Track gauge [m].
    inclination : float or None
        Rail inclination, a tangent [-].
    flange_back : float or None
        Flange-back distance [m].
    r0 : float or None
        Rolling radius of the left wheel at its taping line [m].
    """

    y_range: tuple
    method: str = "EN 15302"
    wheel: str | None = None
    rail: str | None = None
    gauge: float | None = None
    inclination: float | None = None
    flange_back: float | None = None
    r0: float | None = None

    units: typing.ClassVar[dict] = {"amplitude": "m", "conicity": "-",
                                    "conicity_regression": "-", "centre": "m",
                                    "wavelength": "m"}

    def to_pandas(self):
        """A new DataFrame: the table's columns, then the pair's set-up (:data:`PAIR_CONTEXT`,
        when known) as constant columns, so that a CSV of it stands alone. (Read the profile
        names back as text: ``pandas.read_csv(path, dtype={"rail": str})``.)"""
        return self.table.assign(**{name: getattr(self, name) for name in PAIR_CONTEXT
                                    if getattr(self, name) is not None})

    def plot(self, **kwargs):
        """Plot with :func:`railss.contact_plot.equivalent_conicity_plot`; returns its Figure."""
        from ..contact_plot import equivalent_conicity_plot  # the one upward import: plotting

        return equivalent_conicity_plot(self, **kwargs)


def _column_value(frame, name, default=None):
    """A constant column's value (a context column of a CSV), else ``default``."""
    return frame[name].iloc[0] if name in frame.columns and len(frame) else default


def _geometry_arrays(geometry):
    """(y, delta_r, flange limits, e0, r0) from a ContactGeometry, a DataFrame of its
    :meth:`~ContactGeometry.to_pandas` (e.g. read back from CSV) or a (y, delta_r) pair."""
    if isinstance(geometry, ContactGeometry):
        y, dr = geometry["y"].to_numpy(float), geometry["delta_r"].to_numpy(float)
        return y, dr, geometry.y_flange, geometry.e0, geometry.r0
    if isinstance(geometry, pd.DataFrame):
        missing = [name for name in ("y", "delta_r") if name not in geometry.columns]
        if missing:
            raise ValueError(f"geometry: a frame of contact_geometry(...).to_pandas() needs "
                             f"the columns y and delta_r [m]; it lacks {', '.join(missing)}")
        y, dr = (_validate.array(geometry[name].to_numpy(), f"geometry column {name}", "m",
                                 finite=False) for name in ("y", "delta_r"))
        limits = (float(_column_value(geometry, "y_flange_low", -math.inf)),
                  float(_column_value(geometry, "y_flange_high", math.inf)))
        context = _column_value(geometry, "e0"), _column_value(geometry, "r0")
    else:
        try:
            y, dr = (_validate.array(a, "y, delta_r", "m", finite=False).ravel()
                     for a in geometry)
        except (TypeError, ValueError):
            raise ValueError("geometry must be a contact_geometry table or a pair of arrays "
                             "(y, delta_r) [m]") from None
        limits, context = (-math.inf, math.inf), (None, None)
    _check_table(y, dr)
    return (y, dr, limits, *context)


def _check_table(y, dr):
    """A tabulated delta_r(y) [m]: 1-D, of equal length >= 3, finite, y increasing."""
    if y.shape != dr.shape or y.size < 3:
        raise ValueError(f"y and delta_r must be 1-D of equal length >= 3, got {y.shape} and "
                         f"{dr.shape}")
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(dr))):
        raise ValueError("y and delta_r must be finite [m]")
    if np.any(np.diff(y) <= 0):
        raise ValueError("y must be strictly increasing [m]")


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


def _flat_band(y, dr, amplitudes, low, high, tol=1e-12):
    """Where ``delta_r`` is zero (to ``tol`` [m]) over a band at least ``2 amplitude`` wide
    inside ``[low, high]``: (mask per amplitude, the band's middle [m], NaN elsewhere). Of
    several such bands, the one whose middle is nearest y = 0."""
    zero = np.abs(dr) <= tol
    zero &= (y >= low - tol) & (y <= high + tol)
    bands, k = [], 0
    while k < y.size:
        if zero[k]:
            j = k
            while j + 1 < y.size and zero[j + 1]:
                j += 1
            if j > k:  # two zero points or more: delta_r = 0 on the segments between them
                bands.append((y[k], y[j]))
            k = j + 1
        else:
            k += 1
    flat = np.zeros(amplitudes.size, bool)
    middle = np.full(amplitudes.size, np.nan)
    for lo, hi in sorted(bands, key=lambda band: abs(band[0] + band[1]), reverse=True):
        fits = hi - lo >= 2 * amplitudes - tol
        flat |= fits
        middle = np.where(fits, (lo + hi) / 2, middle)  # the band nearest 0 comes last
    return flat, middle


def _amplitudes(amplitudes):
    """The amplitudes [m] as a 1-D float array, each finite and plausible (geometry.LENGTHS),
    in the units of the interface in the messages (geometry.lengths_in)."""
    values = _validate.array(amplitudes, "amplitudes", length_unit(), finite=False)
    if values.ndim > 1:
        raise ValueError(f"amplitudes must be a number or a 1-D array, got shape "
                         f"{values.shape}")
    values = np.atleast_1d(values)
    if values.size == 0:
        raise ValueError("no amplitudes given: need at least one wheelset amplitude")
    bad = np.flatnonzero(~np.isfinite(values))
    if bad.size:
        raise ValueError(f"amplitudes must be finite lengths [{length_unit()}], got "
                         f"{length_text(values[bad[0]])}")
    low, high = LENGTHS["amplitude"]
    bad = np.flatnonzero(~((values > low) & (values <= high)))
    if bad.size:
        raise ValueError(plausible(float(values[bad[0]]), "amplitude"))
    return values


def _check_resolution(amplitudes, scale, theta, weights):
    """Refuse amplitudes too small for the table's potential ``S`` to resolve.

    ``S`` carries the rounding of its sums, about ``eps max|S|`` (``scale`` = max|S| [m^2]);
    the integral takes ``S_top - S`` at nodes near the turning points, where it is a small
    fraction of ``a^2``. For a linear ``delta_r`` that puts an error of
    ``eps max|S| sum(w / sin^2 theta) / (4 a^2)`` on the conicity (a little algebra on the
    integral; it matches the errors measured on a cone, tests/contact_test.py): below the
    amplitude at which it reaches :data:`CONICITY_ROUNDING` the conicity would be rounding
    noise (or NaN), so it is refused.
    """
    spread = float(np.sum(weights / np.sin(theta) ** 2))
    smallest = math.sqrt(_EPS * scale * spread / (4 * CONICITY_ROUNDING))
    small = amplitudes[amplitudes < smallest]
    if small.size:
        value = float(small.min())
        # metres given where the command line asks millimetres: 1000 times too small
        hint = (f"; {value * 1e3:g} looks like metres: give {value * 1e6:g} mm"
                if length_unit() == "mm" and not plausible(value * 1e3, "amplitude")
                and value * 1e3 >= smallest else "")
        advice = "" if length_unit() == "mm" else " (or fewer n_nodes, or a narrower y)"
        raise ValueError(
            f"amplitude {length_text(value)} is below what this table resolves, about "
            f"{length_text(smallest, 2)}: the rounding of the integral of delta_r (about "
            f"{_EPS * scale:.2g} m^2) would put more than {CONICITY_ROUNDING:g} on the "
            f"conicity; give larger amplitudes{advice}{hint}")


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
    geometry : ContactGeometry or pandas.DataFrame or (array_like, array_like)
        A :func:`contact_geometry` result (or its :meth:`~ContactGeometry.to_pandas` frame,
        e.g. read back from CSV), or ``(y, delta_r)`` [m] (e.g. a standard's tabulated
        function), ``y`` increasing; linear between points.
    amplitudes : array_like
        Lateral amplitudes of the wheelset [m] (half the peak-to-peak excursion).
    n_nodes : int
        Gauss-Legendre nodes of the wavelength integral.

    Returns
    -------
    EquivalentConicity
        The pair's set-up as attributes (from a contact geometry); its
        :attr:`~EquivalentConicity.table` has the columns ``amplitude`` [m], ``conicity``
        (EN 15302 integration) [-], ``conicity_regression`` [-], ``centre`` (the
        oscillation's centre ``y_c``) [m] and, for a contact geometry, ``wavelength``
        (Klingel, with its ``e0`` and ``r0``) [m]. NaN, with a warning, where the oscillation
        reaches beyond the table or onto the flange, or ``delta_r`` does not restore the
        wheelset. Where ``delta_r`` is zero over a band at least ``2 amplitude`` wide, the
        standard's value: conicity 0 (both methods), an infinite wavelength, the centre in the
        band's middle (docs/contact.md section 3).
    """
    y, dr, (flange_lo, flange_hi), e0, r0 = _geometry_arrays(geometry)
    amplitudes = _amplitudes(amplitudes)
    n_nodes = _validate.count(n_nodes, "n_nodes", minimum=2)
    if n_nodes > MAX_NODES:
        raise ValueError(f"n_nodes must be 2 to {MAX_NODES}, got {n_nodes}: the integral "
                         f"converges with far fewer (256 by default), and more nodes only bring "
                         f"the turning points' rounding in")
    # the size first: each amplitude holds a row of n_nodes points, several times over
    _validate.check_size("the equivalent conicity", amplitudes.size * n_nodes,
                         BYTES_PER_NODE, hint="fewer amplitudes or n_nodes",
                         items="amplitudes x nodes")
    low, high = max(y[0], flange_lo), min(y[-1], flange_hi)
    S = _potential(y, dr)
    flat, band_centre = _flat_band(y, dr, amplitudes, low, high)
    nodes, weights = _gauss_legendre(n_nodes)
    theta = (nodes + 1) * math.pi / 2  # y = c - a cos(theta): turning points at 0 and pi
    _check_resolution(amplitudes[~flat], float(np.abs(S(y)).max()), theta, weights)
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
    # a flat band (delta_r = 0) as wide as the oscillation: no restoring force, the wheelset
    # runs straight wherever it is in the band: infinite wavelength, conicity 0 (EN 15302)
    c = np.where(flat, band_centre, c)
    conicity = np.where(flat, 0.0, conicity)
    wavelength_unit = np.where(flat, math.inf, wavelength_unit)
    valid = valid | flat
    regression = np.full(amplitudes.size, np.nan)
    regression[flat] = 0.0
    for k in np.flatnonzero(valid & ~flat):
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
    context = {}
    if isinstance(geometry, ContactGeometry):
        context = {name: getattr(geometry, name) for name in PAIR_CONTEXT}
    elif isinstance(geometry, pd.DataFrame):
        context = {name: _column_value(geometry, name) for name in PAIR_CONTEXT}
    return EquivalentConicity(table, y_range=(low, high), **context)
