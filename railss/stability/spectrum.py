"""The spectrum of ``A(v)``: poles over speed, growth and the neutral-pole test (docs/model.md
"Track input and stability"; docs/stability.md).

The poles at speed ``v`` are the eigenvalues of ``A(v) = A_0 + A_1 / v`` (docs/model.md
"Wheel-rail forces"),
so every function here evaluates many speeds in one batched eigenvalue solve.

A pole counts as unstable when its real part exceeds ``RTOL * |s|``, and as neutral when
``|Re s|`` is within that band (on the imaginary axis) or ``|s|`` is below an absolute floor
(at the origin). The eigenvalues of A(v) carry rounding errors of order ``eps * ||A||``
amplified by the eigenvalue's condition number, so an undamped mode (a pair on the imaginary
axis) comes out with a real part of either sign at about 1e-12 of its size; a tolerance
relative to the pole's size (a damping ratio of -1e-8, physically zero) keeps such a mode from
being reported as a crossing. A rigid-body mode (the free lateral translation at zero conicity
and no gravitational stiffness) is a double, defective eigenvalue at the origin, which
rounding splits into ``+-sqrt(eps ||A||)``; poles smaller than the floor
``FLOOR * sqrt(eps ||A(v)||_1)`` are taken as such. The root finder works on the growth of the
poles that are not neutral, so a neutral mode neither hides nor slows the refinement of a real
crossing. docs/stability.md has the reasoning and the mode-labelling rule.

The helpers without underscore (:func:`origin_floor`, :func:`model_floor`,
:func:`max_growth`, :func:`off_axis_growth`, :func:`growth_at`, :func:`unstable_count`,
:func:`eigenpairs`) are shared by the modules of this package; they are not exported from
``railss``.
"""

import numpy as np

from .. import _dense, _validate
from ..model import linear_model

__all__ = ["RTOL", "FLOOR", "poles", "growth_rate", "is_stable", "damping_ratio",
           "origin_floor", "model_floor", "max_growth", "off_axis_growth", "growth_at",
           "unstable_count", "eigenpairs", "SOLVER_RTOL", "zero_to_solver_accuracy"]

#: A pole is unstable when Re(s) > RTOL * |s|: a damping ratio below -RTOL.
RTOL = 1e-8
#: Poles with ``|s| <= FLOOR * sqrt(eps * ||A(v)||_1)`` [1/s] sit at the origin (neutral): ten
#: times the rounding spread of a double eigenvalue there (about 3e-5 1/s for the seed coach at
#: 1 m/s, a time constant of ten hours).
FLOOR = 10.0


# -- poles ------------------------------------------------------------------------------------
def poles(vehicle, speeds):
    """Poles of the vehicle at each speed, by batched eigenvalue solves of A(v) = A_0 + A_1/v.

    docs/model.md "Wheel-rail forces" and "Track input and stability": the poles at speed ``v``
    are the eigenvalues of ``A(v)``.

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    speeds : float or array_like
        Forward speeds [m/s], each > 0.

    Returns
    -------
    ndarray of complex
        Shape ``(len(speeds), n_states)`` (``(n_states,)`` for a scalar speed) [rad/s], each
        row sorted by imaginary part, then real part.

    See Also
    --------
    pole_locus : the same poles, ordered into continuous branches.
    """
    model = linear_model(vehicle)
    values = _dense.eigvals(model.state_matrix(speeds))
    return _sorted(values)


def _sorted(values):
    order = np.lexsort((values.real, values.imag), axis=-1)
    return np.take_along_axis(values, order, axis=-1)


def origin_floor(a0, a1, speeds):
    """The size below which a pole of ``A = a0 + a1 / v`` sits at the origin [1/s] (FLOOR).

    ``a0``, ``a1`` may be stacks ``(..., n, n)``; the result broadcasts ``a0.shape[:-2]``
    against ``speeds``. The norm is bounded by ``||a0|| + ||a1|| / v`` (no matrix built).
    """
    norm = (np.linalg.norm(a0, 1, axis=(-2, -1))[..., None]
            + np.linalg.norm(a1, 1, axis=(-2, -1))[..., None] / np.atleast_1d(speeds))
    floor = FLOOR * np.sqrt(np.finfo(float).eps * norm)
    return floor.reshape(np.shape(a0)[:-2] + np.shape(speeds))


def model_floor(model, speeds):
    """:func:`origin_floor` of a LinearModel's ``A_0``, ``A_1`` at the speeds [m/s]: [1/s]."""
    a0, a1, _ = model.state_matrices
    return origin_floor(a0, a1, speeds)


def max_growth(values, floor):
    """Largest ``Re(s) - RTOL |s|`` over the poles that are not neutral (last axis).

    > 0 means unstable. Neutral poles are left out: those on the imaginary axis
    (``|Re s| <= RTOL |s|``), so that an undamped mode does not put a plateau at ``-RTOL |s|``
    under the root finder, and those at the origin (``|s| <= floor``, a rigid-body mode split
    by rounding). With every pole neutral the growth is ``-floor`` (stable). ``floor`` [1/s]
    broadcasts against ``values.shape[:-1]``.
    """
    floor = np.asarray(floor)
    growth = np.max(off_axis_growth(values, floor[..., None]), axis=-1)
    return np.where(np.isneginf(growth), -floor, growth)


def off_axis_growth(values, floor):
    """``Re(s) - RTOL |s|`` of each pole; ``-inf`` for the neutral ones (see :func:`max_growth`).

    The floor only decides which poles sit at the origin; it does not shift the test for the
    others, so a crossing is found where ``Re s = RTOL |s|``, a damping ratio of -1e-8.
    """
    size = np.abs(values)
    band = RTOL * size
    neutral = (np.abs(values.real) <= band) | (size <= floor)
    return np.where(neutral, -np.inf, values.real - band)


def growth_at(model, speeds):
    """The growth (see :func:`max_growth`) of a model at one speed or an array of speeds."""
    return max_growth(_dense.eigvals(model.state_matrix(speeds)), model_floor(model, speeds))


def growth_rate(vehicle, speeds):
    """The largest real part of the poles that are not neutral, at each speed [1/s].

    The vehicle is unstable at ``v`` exactly where this is > 0, the test of
    :func:`critical_speed` (a pole within ``RTOL |s|`` of the imaginary axis, or smaller than
    the floor at the origin, is neutral and left out; see the module notes and
    docs/stability.md). ``exp(growth_rate * t)`` is how fast the fastest mode grows (> 0) or
    decays (< 0). One batched eigenvalue solve (docs/model.md, "Track input and stability").

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    speeds : float or array_like
        Forward speeds [m/s], each > 0.

    Returns
    -------
    float or ndarray
        ``max Re(s)`` over the non-neutral poles [1/s], the shape of ``speeds``; ``-inf``
        where every pole is neutral (no mode grows or decays).

    Examples
    --------
    >>> import railss
    >>> bool(railss.growth_rate("seed", 50.0) < 0 < railss.growth_rate("seed", 70.0))
    True
    """
    model = linear_model(vehicle)
    speeds = _validate.speeds(speeds)
    values = _dense.eigvals(model.state_matrix(speeds))
    neutral = np.isneginf(off_axis_growth(values, model_floor(model, speeds)[..., None]))
    rate = np.max(np.where(neutral, -np.inf, values.real), axis=-1)
    return float(rate) if rate.ndim == 0 else rate


def is_stable(vehicle, v):
    """Whether the vehicle is stable at speed ``v``: no non-neutral pole in Re(s) > 0.

    Decided from the poles at ``v`` itself (:func:`growth_rate` <= 0), the test of
    :func:`critical_speed`, so it holds at any speed, inside a searched range or not.

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v : float or array_like
        Forward speed(s) [m/s], each > 0.

    Returns
    -------
    bool or ndarray of bool

    Examples
    --------
    >>> import railss
    >>> railss.is_stable("seed", 50.0), railss.is_stable("seed", 70.0)
    (True, False)
    """
    stable = np.asarray(growth_rate(vehicle, v)) <= 0
    return bool(stable) if stable.ndim == 0 else stable


def damping_ratio(values):
    """The damping ratio ``-Re(s) / |s|`` [-] of poles, as python-control's ``damp``.

    Parameters
    ----------
    values : array_like of complex
        Poles [rad/s].

    Returns
    -------
    ndarray
        One damping ratio per pole, 0 for a pole at the origin.
    """
    values = np.asarray(values)
    size = np.abs(values)
    return np.divide(-values.real, size, out=np.zeros(values.shape), where=size > 0)


def unstable_count(model, speeds):
    """Number of unstable poles (not neutral, ``Re s > RTOL |s|``) at each speed."""
    values = _dense.eigvals(model.state_matrix(speeds))
    growth = off_axis_growth(values, model_floor(model, speeds)[..., None])
    return np.sum(growth > 0, axis=-1)


def eigenpairs(model, v):
    """Eigenvalues and eigenvectors of A(v) at a scalar speed [m/s]."""
    return np.linalg.eig(model.state_matrix(v))


#: A real part below this fraction of the largest |pole| of a table is zero to the
#: eigensolver's accuracy (its error is a few machine epsilons of the matrix's norm, which
#: the largest |pole| bounds from below).
SOLVER_RTOL = 1e-10


def zero_to_solver_accuracy(poles, damping, scale=None):
    """The poles and damping ratios of one speed's modes, with real parts and damping ratios
    that are zero to the eigensolver's accuracy (``|Re s| <= SOLVER_RTOL * scale``, ``scale``
    [1/s] by default the largest ``|s|`` given: give the whole spectrum's when showing a
    part of it) set to
    exactly 0 (``+0.0``): at a crossing of the imaginary axis the solver gives rounding noise
    such as a damping ratio of 4.4e-17, which a table should print as 0.

    Returns ``(poles, damping)`` as new arrays (complex [1/s], [-]); only for display, the
    data files keep the solver's numbers.
    """
    poles = np.asarray(poles, dtype=complex)
    damping = np.asarray(damping, dtype=float)
    if scale is None:
        scale = np.abs(poles).max() if poles.size else 0.0
    noise = np.abs(poles.real) <= SOLVER_RTOL * scale
    return (np.where(noise, 0.0 + 1j * poles.imag, poles),
            np.where(noise, 0.0, damping))
