"""The nonlinear wheel-rail force law: saturating creep, contact geometry tables and the flange.

The second force law on the model's seam (:mod:`railss.model.wheel_rail` says what a force law
is): the same :class:`~railss.model.bodies.Bodies` and linear suspension, and per wheelset the
forces of docs/nonlinear.md "The forces" (docs/model.md "Nonlinear wheel-rail forces"). With
``y = y_w - eta``, ``psi = psi_w`` and, per wheel ``w = L, R`` (``s_L = +1``, ``s_R = -1``)::

    kappa = delta_r(y) / (2 r0) + e psi'/v       xi = y'/v - psi
    phi_w = psi'/v - s_w sigma_w(y)
    X_w = s_w f11 kappa    Y_w = -f22 xi - f23 phi_w    N_w = f23 xi - f33 psi'/v
    eps_w = S(u_w) / u_w,  u_w = sqrt(X_w^2 + Y_w^2) / (mu Q)
    F_y = eps_L Y_L + eps_R Y_R - F_n(y) - F_f(y)
    M_z = -e (eps_L X_L - eps_R X_R) + N_L + N_R - c_gpsi psi

``S`` is the creep law (:func:`creep_saturation`), ``delta_r``, ``F_n`` and the spins
``s_w sigma_w`` the contact geometry (uniform, from ``gamma`` and ``c_g``, or a table), ``F_f``
the flange's dead-band spring. Every function here is vectorised over the wheelsets, and
:meth:`NonlinearWheelRail.jacobian` gives the forces' exact derivatives, which the implicit
solvers, the linearisation and the shooting of periodic orbits use.
"""

import dataclasses
import functools
import math

import numpy as np
from scipy import interpolate

from .. import _validate
from ..contact.geometry import FLANGE_ANGLE
from ..vehicle import CREEP_LAWS
from .bodies import Bodies

__all__ = ["CREEP_LAWS", "creep_saturation", "NonlinearWheelRail", "nonlinear_wheel_rail"]


# Below this u, eps = S(u)/u and its slope come from their series (no 0/0).
_SMALL_U = 1e-6


def _saturation(u, law, slope=True):
    """``(S(u)/u, d(S(u)/u)/du)`` for ``u >= 0``, elementwise (docs/nonlinear.md); the slope is
    None when not asked (the right-hand side does not need it)."""
    if law == "linear":
        return np.ones_like(u), (np.zeros_like(u) if slope else None)
    if law == "johnson-vermeulen":
        # S = u - u^2/3 + u^3/27 below 3 (value 1, slope 0 at 3), else 1
        below = u < 3.0
        above = np.maximum(u, 3.0)
        eps = np.where(below, 1.0 + u * (u / 27.0 - 1.0 / 3.0), 1.0 / above)
        if not slope:
            return eps, None
        return eps, np.where(below, 2.0 * u / 27.0 - 1.0 / 3.0, -1.0 / (above * above))
    # Polach with constant friction and no spin: S = (2/pi) (t/(1 + t^2) + arctan t), t = pi u/4
    small = u < _SMALL_U
    safe = np.where(small, 1.0, u)
    t = np.pi * safe / 4.0
    s = (2.0 / np.pi) * (t / (1.0 + t * t) + np.arctan(t))
    eps = np.where(small, 1.0 - np.pi ** 2 * u * u / 24.0, s / safe)
    if not slope:
        return eps, None
    ds = 1.0 / (1.0 + t * t) ** 2
    return eps, np.where(small, -np.pi ** 2 * u / 12.0, (ds * safe - s) / (safe * safe))


def creep_saturation(u, law="johnson-vermeulen"):
    """The saturation ``S(u)`` of a creep force, in units of ``mu Q`` (docs/nonlinear.md
    "Creep saturation"; docs/model.md "Nonlinear wheel-rail forces").

    ``S(u) = u`` for ``"linear"``; ``u - u^2/3 + u^3/27`` below 3 and 1 above for
    ``"johnson-vermeulen"`` (Shen, Hedrick and Elkins 1983); ``(2/pi) (t/(1 + t^2) + arctan
    t)``, ``t = pi u / 4``, for ``"polach"`` (Polach 1999, constant friction, no spin). The
    saturated force is ``S(u) mu Q`` where ``u mu Q`` is the linear (Kalker) one: slope 1 at 0
    and, for the saturating laws, never above 1.

    Parameters
    ----------
    u : array_like
        Linear creep force over ``mu Q`` [-], >= 0.
    law : str
        One of :data:`CREEP_LAWS`.

    Returns
    -------
    ndarray
        ``S(u)`` [-], the shape of ``u``.

    Examples
    --------
    >>> float(creep_saturation(3.0))
    1.0
    >>> round(float(creep_saturation(1.0, "polach")), 4)
    0.7331
    """
    law = _check_law(law)
    u = np.asarray(_validate.array(u, "u", "-"), dtype=float)
    if np.any(u < 0):
        raise ValueError("u must be >= 0 (a creep force over mu Q)")
    return _saturation(u, law)[0] * u


def _check_law(law):
    if law not in CREEP_LAWS:
        raise ValueError(f"unknown creep_law {law!r}{_validate.suggest(str(law), CREEP_LAWS)} "
                         f"(one of {', '.join(CREEP_LAWS)})")
    return law


class _UniformGeometry:
    """``delta_r = 2 gamma y``, ``F_n = c_g y``, ``s_w sigma_w = c_g y / (2 Q r0)`` on both
    wheels (docs/nonlinear.md "Contact geometry")."""

    def __init__(self, gamma, c_g, Q, r0):
        self.rows = np.array([2.0 * gamma, c_g, c_g / (2.0 * Q * r0), c_g / (2.0 * Q * r0)])

    def __call__(self, y, slopes=False):
        """``(values, slopes)`` at displacements ``y`` (any shape ``S``), each shape ``(4,) +
        S``: ``delta_r, F_n, s_L sigma_L, s_R sigma_R`` and their derivatives in ``y`` (None
        when not asked)."""
        rows = self.rows.reshape((4,) + (1,) * np.ndim(y))
        values = rows * y
        return values, (np.broadcast_to(rows, values.shape) if slopes else None)


class _TableGeometry:
    """A contact geometry table (docs/nonlinear.md "Contact geometry"): ``delta_r(y)``, ``F_n
    = Q (tan delta_L - tan delta_R)``, ``s_w sigma_w = s_w sin delta_w / r0``, each less its
    value at ``y = 0``; scipy's ``PchipInterpolator`` (shape-preserving and C1, where a
    rigid-contact table jumps) over the tread, and continued linearly with the end slopes.

    The tread is the run of rows about the centre within the flange clearance and below the
    flange's contact angle: the flange itself is the dead-band spring's (its rows' slopes,
    continued, would be a stiffness of 1e10 N/m). The polynomial pieces are evaluated here
    (a search and Horner's rule) rather than by the interpolator's ``__call__``, whose
    overhead is most of the right-hand side's time.
    """

    def __init__(self, y, delta_r, angle_left, angle_right, Q, r0, low, high):
        rows = np.array([delta_r, Q * (np.tan(angle_left) - np.tan(angle_right)),
                         np.sin(angle_left) / r0, -np.sin(angle_right) / r0])
        tread = (y >= low) & (y <= high) & (np.maximum(np.abs(angle_left), np.abs(angle_right))
                                            <= FLANGE_ANGLE)
        centre = int(np.argmin(np.abs(y)))
        first, last = centre, centre  # the contiguous tread about the centre
        while first > 0 and tread[first - 1]:
            first -= 1
        while last < y.size - 1 and tread[last + 1]:
            last += 1
        if last - first < 2:
            raise ValueError(f"the contact table has fewer than 3 rows of tread contact about "
                             f"the centre within the flange clearance ({low:g}, {high:g}) m")
        curve = interpolate.PchipInterpolator(y[first:last + 1], rows[:, first:last + 1], axis=1)
        self.low, self.high = float(y[first]), float(y[last])
        self.breaks = curve.x
        # (4 rows, 4 powers, pieces), each row less its centred value (the constant term)
        self.coefficients = np.moveaxis(curve.c, -1, 0).copy()
        self.coefficients[:, 3] -= curve(0.0)[:, None]
        self.end_slopes = curve.derivative()([self.low, self.high])  # (4, 2)

    def __call__(self, y, slopes=False):
        y = np.asarray(y, dtype=float)
        inner = np.minimum(np.maximum(y, self.low), self.high)
        piece = np.minimum(np.searchsorted(self.breaks, inner, side="right") - 1,
                           self.breaks.size - 2)
        dx = inner - self.breaks[piece]
        c = self.coefficients[:, :, piece]  # (4, 4, *y.shape): Horner's rule on each row
        values = ((c[:, 0] * dx + c[:, 1]) * dx + c[:, 2]) * dx + c[:, 3]
        d_values = ((3.0 * c[:, 0] * dx + 2.0 * c[:, 1]) * dx + c[:, 2]) if slopes else None
        if not np.array_equal(inner, y):  # beyond the tread: continued with the end slopes
            shape = (4,) + (1,) * y.ndim
            low, high = (self.end_slopes[:, k].reshape(shape) for k in (0, 1))
            values = values + low * np.minimum(y - self.low, 0.0) \
                + high * np.maximum(y - self.high, 0.0)
            if slopes:
                d_values = np.where(y > self.high, high, np.where(y < self.low, low, d_values))
        return values, d_values


@dataclasses.dataclass(frozen=True, eq=False)
class NonlinearWheelRail:
    """The nonlinear wheel-rail force law on one :class:`Bodies` (docs/nonlinear.md).

    Attributes
    ----------
    bodies : Bodies
        The layout whose ``wheelset_coordinates`` the forces act on.
    creep_law : str
        One of :data:`CREEP_LAWS`.
    friction : float
        Friction coefficient mu [-] (unused by the ``"linear"`` law).
    flange_clearance : float
        Lateral displacement where the flange spring starts [m] (``inf``: no flange).
    flange_stiffness : float
        The flange's lateral stiffness [N/m] (0: no flange).
    geometry : str
        ``"uniform"`` or the source of the contact table.
    f11, f22, f23, f33, e, r0, Q, c_gpsi : float
        The vehicle's contact parameters (docs/model.md "Wheel-rail forces").
    """

    bodies: Bodies
    creep_law: str
    friction: float
    flange_clearance: float
    flange_stiffness: float
    geometry: str
    f11: float
    f22: float
    f23: float
    f33: float
    e: float
    r0: float
    Q: float
    c_gpsi: float
    profile: object = dataclasses.field(repr=False)

    @property
    def lateral(self):
        """Indices of the wheelsets' ``y`` in the coordinates."""
        return np.array([y for y, _ in self.bodies.wheelset_coordinates])

    @property
    def yaw(self):
        """Indices of the wheelsets' ``psi`` in the coordinates."""
        return np.array([psi for _, psi in self.bodies.wheelset_coordinates])

    def centre_parameters(self, chi_s):
        """The contact keys of the linear model that equals this law's linearisation at the
        centred run (docs/nonlinear.md "The equations, and the linearisation"): none for the
        uniform geometry (the vehicle's own); for a table ``gamma = delta_r'(0)/2`` and ``c_g
        = k_gy / (1 - chi_s)``, ``k_gy = F_n'(0) - f23 d(s_L sigma_L + s_R sigma_R)/dy (0)``.

        Parameters
        ----------
        chi_s : float
            The vehicle's spin reduction factor [-].

        Returns
        -------
        dict
            ``{}`` or ``{"gamma": [-], "c_g": [N/m]}``, for :meth:`railss.Vehicle.replace`.
        """
        if self.geometry == "uniform":
            return {}
        _, slopes = self.profile(np.zeros(()), slopes=True)
        k_gy = float(slopes[1]) - self.f23 * float(slopes[2] + slopes[3])
        return {"gamma": float(slopes[0]) / 2.0, "c_g": k_gy / (1.0 - chi_s)}

    @functools.cached_property
    def _linear_rows(self):
        """The creep forces before saturation and the yaw moment's unsaturated part as one
        matrix on ``z = [delta_r, F_n, s_L sigma_L, s_R sigma_R, psi, y'/v, psi'/v]``:
        rows ``X_L``, ``Y_L``, ``Y_R``, ``2 f23 xi - 2 f33 psi'/v - c_gpsi psi``
        (docs/nonlinear.md "The forces"; ``xi = y'/v - psi``)."""
        f11, f22, f23, f33 = self.f11, self.f22, self.f23, self.f33
        return np.array([
            [f11 / (2.0 * self.r0), 0, 0, 0, 0, 0, f11 * self.e],  # X_L = f11 kappa
            [0, 0, f23, 0, f22, -f22, -f23],  # Y_L = -f22 xi - f23 (psi'/v - s_L sigma_L)
            [0, 0, 0, f23, f22, -f22, -f23],
            [0, 0, 0, 0, -2.0 * f23 - self.c_gpsi, 2.0 * f23, -2.0 * f33]])

    def _terms(self, y, psi, y_dot, psi_dot, v, slopes):
        """The forces and their intermediates over the wheelsets, the two wheels stacked on a
        first axis (left, right): docs/nonlinear.md "The forces". The right-hand side's hot
        path: the linear combinations are one matrix product, so that a call is few numpy
        operations (each costs about a microsecond on a few wheelsets)."""
        geometry, d_geometry = self.profile(y, slopes)
        inv_v = 1.0 / v
        z = np.empty((7,) + np.shape(y))
        z[:4], z[4], z[5], z[6] = geometry, psi, y_dot * inv_v, psi_dot * inv_v
        combined = (self._linear_rows @ z.reshape(7, -1)).reshape((4,) + np.shape(y))
        x_l, y_w = combined[0], combined[1:3]  # the right wheel's X is -x_l
        r = np.hypot(x_l, y_w)
        eps, d_eps = _saturation(r * (1.0 / (self.friction * self.Q)), self.creep_law, slopes)
        lateral = eps[0] * y_w[0] + eps[1] * y_w[1] - geometry[1]
        y_f = self.flange_clearance
        if np.any(np.abs(y) > y_f):  # the flange's dead band
            lateral -= self.flange_stiffness * np.copysign(np.maximum(np.abs(y) - y_f, 0.0), y)
        yaw = combined[3] - self.e * x_l * (eps[0] + eps[1])
        return lateral, yaw, (d_geometry, x_l, y_w, r, eps, d_eps)

    def wheelset_forces(self, y, psi, y_dot, psi_dot, v):
        """``(F_y, M_z)`` on each wheelset [N, N m], arrays over the wheelsets.

        ``y`` is the displacement relative to the track, ``y_w - eta`` [m]; ``psi`` the yaw
        [rad]; ``y_dot, psi_dot`` their rates [m/s, rad/s]; ``v`` the speed [m/s].
        """
        lateral, yaw, _ = self._terms(y, psi, y_dot, psi_dot, v, False)
        return lateral, yaw

    def jacobian(self, y, psi, y_dot, psi_dot, v):
        """``(F_y, M_z, dF, dM)``: the forces and their derivatives, shape ``(4, n_w)``, in
        ``(y, psi, y_dot, psi_dot)`` (``y`` relative to the track: the derivative in the track
        irregularity ``eta`` is minus the first row).

        Exact: the creep laws' slopes and the geometry's; at zero creep the saturation's own
        derivative vanishes, so at the centred run this is the linear law's stiffness and
        damping (docs/nonlinear.md, "Linearisation").
        """
        lateral, yaw, (d_geometry, x_l, y_w, r, eps, d_eps) = self._terms(
            y, psi, y_dot, psi_dot, v, True)
        zero, one = np.zeros_like(lateral), np.ones_like(lateral)
        # derivatives in z = (y, psi, y_dot, psi_dot), shape (4, n_w)
        d_kappa = np.array([d_geometry[0] / (2.0 * self.r0), zero, zero, self.e / v * one])
        d_xi = np.array([zero, -one, one / v, zero])
        d_psi_rate = np.array([zero, zero, zero, one / v])
        d_x_l = self.f11 * d_kappa
        # per wheel, shape (2, 4, n_w): the spin term acts through y only
        d_y_w = np.repeat((-self.f22 * d_xi - self.f23 * d_psi_rate)[None], 2, axis=0)
        d_y_w[:, 0] += self.f23 * d_geometry[2:]
        # d eps = eps'(u) du, du = (X dX + Y dY) / (R mu Q); 0 where R = 0 (the limit there)
        with np.errstate(invalid="ignore", divide="ignore"):
            scale = np.where(r > 0, d_eps / (r * self.friction * self.Q), 0.0)
        d_eps_w = scale[:, None] * (x_l * d_x_l + y_w[:, None] * d_y_w)
        y_f = self.flange_clearance
        d_flange = np.where(np.abs(y) > y_f, self.flange_stiffness, 0.0)
        d_lateral = (eps[:, None] * d_y_w + y_w[:, None] * d_eps_w).sum(axis=0)
        d_lateral[0] -= d_geometry[1] + d_flange
        d_yaw = (-self.e * (d_x_l * (eps[0] + eps[1]) + x_l * d_eps_w.sum(axis=0))
                 + 2.0 * self.f23 * d_xi - 2.0 * self.f33 * d_psi_rate)
        d_yaw[1] -= self.c_gpsi
        return lateral, yaw, d_lateral, d_yaw

    def force(self, q, q_dot, v, eta):
        """The generalised wheel-rail force ``Q_r`` [N, N m] on the coordinates (the seam's
        call, :mod:`railss.model.wheel_rail`).

        Parameters
        ----------
        q, q_dot : array_like
            Coordinates [m, rad] and their rates [m/s, rad/s], shape ``(n,)``.
        v : float
            Forward speed [m/s], > 0.
        eta : array_like
            Lateral track irregularity under each wheelset [m], shape ``(len(inputs),)``.
        """
        v = _validate.speed(v)
        q, q_dot, eta = (_validate.array(x, name, unit) for x, name, unit in (
            (q, "q", "m, rad"), (q_dot, "q_dot", "m/s, rad/s"), (eta, "eta", "m")))
        lat, yaw = self.lateral, self.yaw
        f_y, m_z = self.wheelset_forces(q[lat] - eta, q[yaw], q_dot[lat], q_dot[yaw], v)
        out = np.zeros_like(q)
        out[lat], out[yaw] = f_y, m_z
        return out


def nonlinear_wheel_rail(vehicle, bodies, creep_law, friction, flange_clearance,
                         flange_stiffness, table=None):
    """The nonlinear wheel-rail force law of a vehicle on its bodies (docs/nonlinear.md).

    Parameters
    ----------
    vehicle : Vehicle
        The contact parameters ``f11, f22, f23, f33, e, r0, Q, c_gpsi`` and, for uniform
        geometry, ``gamma`` and ``c_g``.
    bodies : Bodies
        The vehicle's layout (:func:`~railss.model.bodies.body_model`).
    creep_law : str
        One of :data:`CREEP_LAWS`.
    friction : float
        Friction coefficient mu [-], in (0, 1]; ignored by the ``"linear"`` law (may be None).
    flange_clearance : float
        Lateral displacement at which the flange spring starts [m], > 0 (``inf``: none).
    flange_stiffness : float
        Flange stiffness [N/m], >= 0.
    table : ContactTable, optional
        A contact geometry table (``y`` [m], ``delta_r`` [m], ``angle_left``, ``angle_right``
        [rad]); default the uniform geometry of ``gamma`` and ``c_g``.

    Returns
    -------
    NonlinearWheelRail
    """
    if not isinstance(bodies, Bodies):
        raise TypeError(f"bodies must be a Bodies, got {type(bodies).__name__}")
    creep_law = _check_law(creep_law)
    if creep_law == "linear" and friction is None:
        friction = 1.0  # unused: the linear law never saturates
    friction = _validate.number(friction, "friction", "-", positive=True)
    if friction > 1:
        raise ValueError(f"friction must be in (0, 1], got {friction!r}")
    clearance = _validate.number(flange_clearance, "flange_clearance", "m", finite=False,
                                 positive=True)
    stiffness = _validate.number(flange_stiffness, "flange_stiffness", "N/m", minimum=0.0)
    v = vehicle
    if table is None:
        profile, source = _UniformGeometry(v.gamma, v.c_g, v.Q, v.r0), "uniform"
    else:
        reach = clearance if math.isfinite(clearance) else math.inf
        profile = _TableGeometry(np.asarray(table.y), np.asarray(table.delta_r),
                                 np.asarray(table.angle_left), np.asarray(table.angle_right),
                                 v.Q, v.r0, -reach, reach)
        source = str(getattr(table, "source", "table"))
    return NonlinearWheelRail(
        bodies=bodies, creep_law=creep_law, friction=friction, flange_clearance=clearance,
        flange_stiffness=stiffness, geometry=source, f11=v.f11, f22=v.f22, f23=v.f23,
        f33=v.f33, e=v.e, r0=v.r0, Q=v.Q, c_gpsi=v.c_gpsi, profile=profile)
