"""Hertz's contact ellipse and Kalker's linear creep coefficients (docs/contact.md section 4).

:func:`hertz_ellipse` gives the ellipse of two steel bodies from the normal load and the
curvature sums; :func:`kalker_coefficients` interpolates Kalker's table (:data:`KALKER_TABLE`,
kept here, not exported from railss); :func:`creep_coefficients` combines them into ``f11 ..
f33``. :func:`curvature_sums` reads the curvature sums at one row of a contact geometry.
"""

import math

import numpy as np
from scipy import optimize, special

from .. import _validate
from .pair import setting
from .profiles import rail_profile, wheel_profile

__all__ = ["hertz_ellipse", "kalker_coefficients", "creep_coefficients",
           "MAX_CURVATURE_RATIO", "E_RANGE", "CURVATURE_RANGE", "LOAD_RANGE",
           "check_load"]

#: Largest ratio of the curvature sums :func:`hertz_ellipse` computes: an ellipse with
#: b/a = 3e-6 (the eccentricity's root nears the end of its bracket, m = 1 - 1e-15, at 6e13).
MAX_CURVATURE_RATIO = 1e10
#: Young's moduli [Pa] accepted: from rubber-like to diamond (1.2e12), the stiffest solid.
E_RANGE = (1e6, 1.2e12)
#: Curvature sums [1/m] accepted: every radius from 0.5 nm to 500,000 km (beyond them the
#: semi-axes leave the floats).
CURVATURE_RANGE = (1e-9, 1e9)
#: Normal loads [N] accepted: from 1 N (below it the semi-axes underflow long before 1e-300)
#: to 1000 t on one wheel, 40 times the heaviest axles'.
LOAD_RANGE = (1.0, 1e7)


def check_load(Q, name="normal load Q"):
    """The normal load(s) ``Q`` [N] as a float array, finite and inside :data:`LOAD_RANGE`."""
    Q = (np.asarray(_validate.number(Q, name, "N", finite=False)) if np.ndim(Q) == 0
         else _validate.array(Q, name, "N", finite=False))
    bad = np.flatnonzero(~(np.isfinite(Q) & (Q > 0)).ravel())
    if bad.size:
        raise ValueError(f"{name} must be finite and > 0 [N], got "
                         f"{_validate.show(float(Q.ravel()[bad[0]]))}")
    low, high = LOAD_RANGE
    bad = np.flatnonzero(~((Q >= low) & (Q <= high)).ravel())
    if bad.size:
        value = float(Q.ravel()[bad[0]])
        raise ValueError(f"{name} = {value:g} N is implausibly "
                         f"{'small' if value < low else 'large'} (expected {low:g} to {high:g} "
                         f"N; a 25 t axle puts 1.2e5 N on each wheel)")
    return Q


def elastic_constants(E, nu):
    """Young's modulus ``E`` [Pa] and Poisson's ratio ``nu`` [-] as floats, checked."""
    E = _validate.number(E, "Young's modulus E", "Pa", finite=False)
    nu = _validate.number(nu, "Poisson's ratio nu", "-", finite=False)
    if not (math.isfinite(E) and E > 0):
        raise ValueError(f"Young's modulus E must be > 0 [Pa], got {E!r}")
    low, high = E_RANGE
    if E < low:
        hint = f"; {E:g} looks like GPa: give {E * 1e9:g} Pa" if low <= E * 1e9 <= high else ""
        raise ValueError(f"Young's modulus E = {E:g} Pa is implausibly small (expected "
                         f"{low:g} to {high:g} Pa; steel 210e9){hint}")
    if E > high:
        raise ValueError(f"Young's modulus E = {E:g} Pa is implausibly large (expected "
                         f"{low:g} to {high:g} Pa, diamond the stiffest; steel 210e9)")
    if not (math.isfinite(nu) and 0 <= nu <= 0.5):
        raise ValueError(f"Poisson's ratio nu must be in [0, 0.5], got {nu!r}")
    return E, nu


def hertz_ellipse(Q, A, B, E=None, nu=None):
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
    E : float, optional
        Young's modulus [Pa] (default ``railss.defaults["contact.E"]``, 210e9: steel).
    nu : float, optional
        Poisson's ratio [-] (default ``railss.defaults["contact.nu"]``, 0.3: steel).

    Returns
    -------
    (a, b) : floats or arrays
        Semi-axes [m], ``a`` along the rolling direction, ``b`` lateral.
    """
    E, nu = elastic_constants(setting("E", E), setting("nu", nu))
    A = _validate.number(A, "curvature sum A", "1/m", finite=False)
    B = _validate.number(B, "curvature sum B", "1/m", finite=False)
    if not (A > 0 and B > 0 and math.isfinite(A) and math.isfinite(B)):
        raise ValueError(f"curvature sums must be finite and > 0 [1/m] (a Hertzian, "
                         f"non-conformal contact), got A = {A!r}, B = {B!r}")
    low, high = CURVATURE_RANGE
    for name, value in (("A", A), ("B", B)):
        if not low <= value <= high:
            raise ValueError(f"curvature sum {name} = {value:g} 1/m is implausibly "
                             f"{'small' if value < low else 'large'} (expected {low:g} to "
                             f"{high:g} 1/m: half the inverse of a radius of 500,000 km to "
                             f"0.5 nm)")
    Q = check_load(Q)
    small, large = min(A, B), max(A, B)
    ratio = large / small
    if not ratio <= MAX_CURVATURE_RATIO:
        raise ValueError(f"curvature sums A = {A:g} and B = {B:g} [1/m] differ by a factor of "
                         f"{ratio:.3g}, beyond the {MAX_CURVATURE_RATIO:g} up to which the "
                         f"Hertz ellipse is computed (its semi-axes' ratio b/a would be below "
                         f"3e-6, far outside Kalker's 0.1 to 10); check A and B")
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


def kalker_coefficients(a_over_b, nu=None):
    """Kalker's linear creep coefficients ``(C11, C22, C23, C33)`` for an ellipse ``a/b``.

    Interpolated in Kalker's table (:data:`KALKER_TABLE`): linearly in ``g`` (``a/b`` for
    ``a <= b``, ``b/a`` otherwise, as tabulated) and by the parabola through ``nu = 0, 0.25,
    0.5``; the tabulated points are reproduced exactly (docs/contact.md section 4).

    Parameters
    ----------
    a_over_b : float
        Semi-axis ratio, ``a`` along the rolling direction [-], in [0.1, 10].
    nu : float, optional
        Poisson's ratio [-], in [0, 0.5] (default ``railss.defaults["contact.nu"]``, 0.3).

    Returns
    -------
    tuple of float
        ``C11, C22, C23, C33`` [-].
    """
    ratio = _validate.number(a_over_b, "a/b", "-", finite=False)
    if not (math.isfinite(ratio) and 0.1 - 1e-12 <= ratio <= 10 + 1e-9):
        raise ValueError(f"a/b = {a_over_b!r} is outside Kalker's table (0.1 to 10)")
    nu = _validate.number(setting("nu", nu), "Poisson's ratio nu", "-", finite=False)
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


def creep_coefficients(Q, A, B, E=None, nu=None):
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
    E, nu : float, optional
        Young's modulus [Pa], Poisson's ratio [-] (defaults ``railss.defaults["contact.E"]``,
        ``["contact.nu"]``: 210e9, 0.3).

    Returns
    -------
    dict
        ``a``, ``b`` [m], ``C11 .. C33`` [-], ``f11`` [N], ``f22`` [N], ``f23`` [N m],
        ``f33`` [N m^2].
    """
    E, nu = elastic_constants(setting("E", E), setting("nu", nu))
    a, b = hertz_ellipse(Q, A, B, E, nu)
    C11, C22, C23, C33 = kalker_coefficients(a / b, nu)
    G = E / (2 * (1 + nu))
    ab = a * b
    return {"a": a, "b": b, "C11": C11, "C22": C22, "C23": C23, "C33": C33,
            "f11": G * ab * C11, "f22": G * ab * C22, "f23": G * ab ** 1.5 * C23,
            "f33": G * ab ** 2 * C33}


def curvature_sums(geometry, row, side):
    """Hertz curvature sums A, B [1/m] at one contact (docs/contact.md section 4)."""
    if geometry.profiles is not None:  # the profiles themselves: a Profile has no file
        wheel, rail = geometry.profiles[:2] if side == "left" else geometry.profiles[2:]
    else:
        wheel = wheel_profile(geometry.wheel if side == "left" else geometry.wheel_right)
        rail = rail_profile(geometry.rail if side == "left" else geometry.rail_right)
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

