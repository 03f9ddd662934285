"""The nonlinear vehicle's right-hand side compiled by numba: the same forces as
:mod:`railss.model.nonlinear` (docs/nonlinear.md "The forces"), one wheel at a time.

Why compiled: the simulation, the ramp-down and the shooting of limit cycles evaluate
``x' = A_s x + P Q_r(x, eta, v)`` hundreds of thousands of times on a few wheelsets, where each
numpy operation costs about a microsecond whatever its size: the numpy force law
(:meth:`railss.model.nonlinear.NonlinearWheelRail.wheelset_forces`) takes about 110 µs a
state, this about 2 µs (``scripts/bench_nonlinear.py``). The numpy law stays the reference: the
Jacobian, the outputs and the tests' comparison (``tests/nonlinear_test.py``) use it.

The constants of one model are packed once (:func:`pack`), so that a call passes five arrays.
"""

import math

import numba
import numpy as np

__all__ = ["LAWS", "pack", "rates"]

#: The creep laws' codes in the packed constants (docs/nonlinear.md "Creep saturation").
LAWS = {"linear": 0, "johnson-vermeulen": 1, "polach": 2}

# the scalars' places in the packed constants
_FRICTION_LOAD, _LAW, _E, _CLEARANCE, _STIFFNESS, _TABLE, _LOW, _HIGH = range(8)
_SMALL_U = 1e-6  # as railss.model.nonlinear: Polach's S(u)/u from its series below this


def pack(law, lateral, yaw, n, inverse_lateral, inverse_yaw):
    """The constants of a force law (a :class:`~railss.model.nonlinear.NonlinearWheelRail`)
    on the state's indices: ``(scalars, indices, inverse_mass, rows, table)`` for
    :func:`rates`."""
    profile = law.profile
    table = hasattr(profile, "coefficients")
    scalars = np.array([law.friction * law.Q, LAWS[law.creep_law], law.e,
                        law.flange_clearance, law.flange_stiffness, float(table),
                        profile.low if table else 0.0, profile.high if table else 0.0])
    indices = np.array([lateral, yaw, n + np.asarray(lateral), n + np.asarray(yaw)],
                       dtype=np.int64)
    inverse_mass = np.array([inverse_lateral, inverse_yaw], dtype=float)
    rows = law._linear_rows.astype(float)
    if table:
        # per piece: the breaks, then for each of the 4 rows its 4 coefficients, then the end
        # slopes (4 rows x low, high) in the first column of two extra rows
        pieces = profile.breaks.size - 1
        data = np.zeros((pieces + 2, 17))
        data[:pieces, 0] = profile.breaks[:-1]
        data[:pieces, 1:] = np.moveaxis(profile.coefficients, -1, 0).reshape(pieces, 16)
        data[pieces, 1:9] = profile.end_slopes.reshape(8)
        data[pieces + 1, 0] = profile.breaks[-1]
    else:
        data = np.zeros((1, 17))
        data[0, 1:5] = profile.rows
    return scalars, indices, inverse_mass, rows, np.ascontiguousarray(data)


@numba.njit(cache=True, error_model="numpy")
def _saturation(u, law):
    """``S(u)/u`` (docs/nonlinear.md "Creep saturation")."""
    if law == 0:
        return 1.0
    if law == 1:  # Johnson-Vermeulen
        return 1.0 + u * (u / 27.0 - 1.0 / 3.0) if u < 3.0 else 1.0 / u
    if u < _SMALL_U:  # Polach
        return 1.0 - math.pi ** 2 * u * u / 24.0
    t = math.pi * u / 4.0
    return (2.0 / math.pi) * (t / (1.0 + t * t) + math.atan(t)) / u


@numba.njit(cache=True, error_model="numpy")
def _geometry(y, scalars, data, out):
    """``delta_r, F_n, s_L sigma_L, s_R sigma_R`` at ``y`` into ``out`` (docs/nonlinear.md
    "Contact geometry"): uniform rows times ``y``, or the table's PCHIP pieces by Horner's rule,
    continued linearly with the end slopes beyond the tread."""
    if scalars[_TABLE] == 0.0:
        for k in range(4):
            out[k] = data[0, 1 + k] * y
        return
    low, high = scalars[_LOW], scalars[_HIGH]
    pieces = data.shape[0] - 2
    inner = min(max(y, low), high)
    lo, hi = 0, pieces - 1  # the piece whose left break is the last at or below inner
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if data[mid, 0] <= inner:
            lo = mid
        else:
            hi = mid - 1
    dx = inner - data[lo, 0]
    for k in range(4):
        c = 1 + 4 * k
        out[k] = ((data[lo, c] * dx + data[lo, c + 1]) * dx + data[lo, c + 2]) * dx \
            + data[lo, c + 3]
        if y < low:
            out[k] += data[pieces, 1 + 2 * k] * (y - low)
        elif y > high:
            out[k] += data[pieces, 2 + 2 * k] * (y - high)


@numba.njit(cache=True, error_model="numpy")
def rates(x, eta, v, a_s, scalars, indices, inverse_mass, rows, data):
    """``x'`` of states ``x`` (shape ``(N, k)``), track irregularities ``eta`` (``(n_w, k)``
    or ``(n_w, 1)`` for all) and speeds ``v`` (``(k,)`` or ``(1,)``): ``A_s x`` plus the wheel-rail forces over the masses on the
    wheelsets' accelerations, the forces as ``NonlinearWheelRail._terms`` (docs/nonlinear.md
    "The forces")."""
    dx = a_s @ x
    n_w, k = indices.shape[1], x.shape[1]
    friction_load, law, e = scalars[_FRICTION_LOAD], int(scalars[_LAW]), scalars[_E]
    clearance, stiffness = scalars[_CLEARANCE], scalars[_STIFFNESS]
    z = np.empty(7)
    for j in range(k):
        inv_v = 1.0 / v[j if v.shape[0] > 1 else 0]
        track = j if eta.shape[1] > 1 else 0
        for i in range(n_w):
            y = x[indices[0, i], j] - eta[i, track]
            _geometry(y, scalars, data, z)
            z[4] = x[indices[1, i], j]
            z[5] = x[indices[2, i], j] * inv_v
            z[6] = x[indices[3, i], j] * inv_v
            x_l = y_l = y_r = moment = 0.0
            for c in range(7):
                x_l += rows[0, c] * z[c]
                y_l += rows[1, c] * z[c]
                y_r += rows[2, c] * z[c]
                moment += rows[3, c] * z[c]
            eps_l = _saturation(math.hypot(x_l, y_l) / friction_load, law)
            eps_r = _saturation(math.hypot(x_l, y_r) / friction_load, law)
            lateral = eps_l * y_l + eps_r * y_r - z[1]
            if abs(y) > clearance:  # the flange's dead band
                lateral -= stiffness * math.copysign(abs(y) - clearance, y)
            moment -= e * x_l * (eps_l + eps_r)
            dx[indices[2, i], j] += lateral * inverse_mass[0, i]
            dx[indices[3, i], j] += moment * inverse_mass[1, i]
    return dx
