"""The linear wheel-rail force law: linear Kalker creep forces and gravitational stiffnesses.

What a wheel-rail force law is here: given a vehicle and its :class:`~railss.model.bodies.
Bodies` (one layout), it gives the generalised wheel-rail force ``Q_r`` on the coordinates
``q`` of the bodies, as a function of the state and the track::

    Q_r = force(q, q_dot, v, eta)      [N on y_wi, N m on psi_wi, 0 on every other coordinate]

with ``v`` the speed [m/s] and ``eta`` the lateral track irregularity under each wheelset [m]
(``Bodies.inputs``). It acts on each wheelset's ``y`` and ``psi`` only
(``Bodies.wheelset_coordinates``) and closes the equations of the bodies, ``M q'' + C_s q' +
K_s q + K_qu u = Q_r`` (docs/model.md "Equations of motion"). The suspension, the masses and
the yaw damper strokes are the bodies' business and no force law's.

The linear law (docs/model.md "Wheel-rail forces", "Gravitational yaw stiffness") is
``Q_r = -C_r q' / v - K_r q + B_eta eta``; its three matrices are what
:class:`~railss.model.linear.LinearModel` assembles into the state space. A nonlinear law
(saturating creep, flange contact) provides ``force`` on the same :class:`Bodies`, and may
linearise to these matrices about the centred run.
"""

import dataclasses

import numpy as np

from .. import _validate
from .bodies import Bodies

__all__ = ["LinearWheelRail", "linear_wheel_rail"]


@dataclasses.dataclass(frozen=True, eq=False)
class LinearWheelRail:
    """The linear wheel-rail force law on one :class:`Bodies`: ``Q_r = -C_r q'/v - K_r q +
    B_eta eta`` (docs/model.md "Wheel-rail forces").

    Attributes
    ----------
    C_r : ndarray
        Creep damping times speed, shape ``(n, n)`` [N, N m]: the contact damping at speed
        ``v`` is ``C_r / v``.
    K_r : ndarray
        Contact stiffness (creep coupling, rolling-radius difference, gravitational), shape
        ``(n, n)`` [N/m, N, N m], not symmetric.
    B_eta : ndarray
        Generalised force per metre of track irregularity under each wheelset, shape
        ``(n, len(inputs))`` [N/m, N].
    """

    C_r: np.ndarray
    K_r: np.ndarray
    B_eta: np.ndarray

    def force(self, q, q_dot, v, eta):
        """The generalised wheel-rail force ``Q_r`` [N, N m] on the coordinates.

        Parameters
        ----------
        q, q_dot : array_like
            Coordinates [m, rad] and their rates [m/s, rad/s], shape ``(..., n)``.
        v : float
            Forward speed [m/s], > 0.
        eta : array_like
            Lateral track irregularity under each wheelset [m], shape ``(..., len(inputs))``.

        Returns
        -------
        ndarray
            ``-C_r q_dot / v - K_r q + B_eta eta``, shape ``(..., n)``.
        """
        v = _validate.speed(v)
        q, q_dot, eta = (_validate.array(x, name, unit) for x, name, unit in (
            (q, "q", "m, rad"), (q_dot, "q_dot", "m/s, rad/s"), (eta, "eta", "m")))
        return -(q_dot @ self.C_r.T) / v - q @ self.K_r.T + eta @ self.B_eta.T


def linear_wheel_rail(vehicle, bodies):
    """The linear wheel-rail force law of a vehicle on its bodies, docs/model.md "Wheel-rail
    forces" (seed eq. 12, made consistent).

    Per wheelset, with the generalised forces written as ``-C_r/v q' - K_r q + B_eta eta``::

        F_y = -2 f22 (y'/v - psi) - 2 f23 psi'/v - k_gy (y - eta)
        M_z = -2 f11 e (gamma (y - eta)/r0 + e psi'/v) + 2 f23 (y'/v - psi) - 2 f33 psi'/v
              - c_gpsi psi

    (the last term: docs/model.md, "Gravitational yaw stiffness").

    Parameters
    ----------
    vehicle : Vehicle
        The contact parameters ``f11, f22, f23, f33, e, r0, gamma, k_gy, c_gpsi``.
    bodies : Bodies
        The vehicle's layout (:func:`~railss.model.bodies.body_model`), whose
        ``wheelset_coordinates`` the forces act on.

    Returns
    -------
    LinearWheelRail
        Its arrays are read-only.
    """
    if not isinstance(bodies, Bodies):
        raise TypeError(f"bodies must be a Bodies, got {type(bodies).__name__}")
    if bodies.layout != vehicle.layout:
        raise ValueError(f"the bodies are of the {bodies.layout!r} layout, the vehicle of "
                         f"{vehicle.layout!r}")
    v = vehicle
    n = len(bodies.coordinates)
    creep, stiffness = np.zeros((n, n)), np.zeros((n, n))
    forcing = np.zeros((n, len(bodies.wheelsets)))
    yaw_per_lateral = 2.0 * v.f11 * v.e * v.gamma / v.r0  # rolling-radius difference
    for i, (y, psi) in enumerate(bodies.wheelset_coordinates):
        creep[y, y] = 2.0 * v.f22
        creep[y, psi] = 2.0 * v.f23
        creep[psi, y] = -2.0 * v.f23
        creep[psi, psi] = 2.0 * v.f11 * v.e ** 2 + 2.0 * v.f33
        stiffness[y, y] = v.k_gy
        stiffness[y, psi] = -2.0 * v.f22
        stiffness[psi, y] = yaw_per_lateral
        stiffness[psi, psi] = 2.0 * v.f23
        if v.c_gpsi != 0:  # gravitational yaw stiffness: M_z += -c_gpsi psi (not eta)
            stiffness[psi, psi] += v.c_gpsi
        forcing[y, i] = v.k_gy
        forcing[psi, i] = yaw_per_lateral
    for array in (creep, stiffness, forcing):
        array.flags.writeable = False  # shared through the cached models
    return LinearWheelRail(C_r=creep, K_r=stiffness, B_eta=forcing)
