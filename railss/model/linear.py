"""The linear lateral model: M, C, K, B from Lagrange's equations, and the state space in v.

The equations, as docs/model.md states them::

    M q'' + (C_s + C_r / v) q' + (K_s + K_r) q + K_qu u = B_eta eta(t)
    C_u u' + K_qu^T q + K_uu u = 0

``M, C_s, K_s`` and the yaw damper terms ``K_qu, K_uu, C_u`` are the bodies'
(:mod:`railss.model.bodies`: the suspension's Rayleigh function and potential energy), ``C_r,
K_r, B_eta`` the linear wheel-rail force law's (:mod:`railss.model.wheel_rail`: the linear
Kalker creep forces and the gravitational stiffnesses); ``u`` are the internal (massless)
strokes of yaw dampers in series with a stiffness, absent for most vehicles. In first-order form, ``x = [q, q', u]``, the state matrix is affine in ``1/v``:
``A(v) = A_0 + A_1 / v``, which :meth:`LinearModel.state_matrix` evaluates for many speeds at
once.
"""

import dataclasses
import functools

import control
import numpy as np

from .. import _validate
from ..vehicle import Vehicle
from ..vehicle_file import load_vehicle
from .bodies import body_model
from .wheel_rail import linear_wheel_rail

__all__ = ["LinearModel", "linear_model", "state_space"]


@dataclasses.dataclass(frozen=True, eq=False)
class LinearModel:
    """The matrices of one vehicle, split by their dependence on speed (docs/model.md).

    ``M q'' + (C_s + C_r / v) q' + (K_s + K_r) q + K_qu u = B_eta eta`` and, for the internal
    (massless) coordinates ``u`` of the Maxwell yaw dampers, ``C_u u' + K_qu^T q + K_uu u = 0``
    (docs/model.md, "Equations of motion" and "Yaw dampers, anti-roll bars, gravitational yaw
    stiffness"). Without internal coordinates (``internal == ()``, every vehicle without
    yaw dampers in series with a stiffness) this is the second-order model
    ``M q'' + C q' + K q = B_eta eta``.

    Attributes
    ----------
    coordinates : tuple of str
        Names of the generalised coordinates ``q`` (lateral [m], angles [rad]).
    inputs : tuple of str
        ``eta1 ..``: the lateral track irregularity under each wheelset [m].
    positions : ndarray
        Longitudinal position ``b_i`` of each wheelset ahead of the carbody centre [m].
    M : ndarray
        Mass matrix [kg, kg m^2], diagonal.
    C_s, K_s : ndarray
        Suspension damping and stiffness (with ``u = 0``), symmetric positive semi-definite.
    C_r : ndarray
        Creep damping times speed: the contact damping at speed ``v`` is ``C_r / v``.
    K_r : ndarray
        Contact stiffness (creep coupling, rolling-radius difference, gravitational), not
        symmetric.
    B_eta : ndarray
        Generalised force per metre of track irregularity under each wheelset.
    internal : tuple of str
        Names of the internal coordinates ``u`` (``u_yd1``, ``u_yd2``: the yaw damper strokes
        [m] of bogies 1, 2); empty when there are none.
    K_qu : ndarray
        Stiffness coupling ``q`` and ``u``, shape ``(n, m)``: the potential energy over both is
        ``[q, u]^T [[K_s, K_qu], [K_qu^T, K_uu]] [q, u] / 2``, positive semi-definite.
    K_uu, C_u : ndarray
        Stiffness and damping of the internal coordinates, shape ``(m, m)``, diagonal and
        positive.
    """

    coordinates: tuple
    inputs: tuple
    positions: np.ndarray
    M: np.ndarray
    C_s: np.ndarray
    C_r: np.ndarray
    K_s: np.ndarray
    K_r: np.ndarray
    B_eta: np.ndarray
    internal: tuple = ()
    K_qu: np.ndarray = None
    K_uu: np.ndarray = None
    C_u: np.ndarray = None

    def __post_init__(self):
        n, m = len(self.coordinates), len(self.internal)
        for name, shape in (("K_qu", (n, m)), ("K_uu", (m, m)), ("C_u", (m, m))):
            if getattr(self, name) is None:
                empty = np.zeros(shape)
                empty.flags.writeable = False
                object.__setattr__(self, name, empty)

    @classmethod
    def from_bodies(cls, bodies, wheel_rail):
        """The model of a :class:`~railss.model.bodies.Bodies` closed by a linear wheel-rail
        force law (docs/model.md "Equations of motion").

        Parameters
        ----------
        bodies : Bodies
            Coordinates, inputs, positions, ``M``, ``C_s``, ``K_s`` and the yaw damper strokes
            (``internal``, ``K_qu``, ``K_uu``, ``C_u``): taken as they are, not copied.
        wheel_rail : LinearWheelRail
            Or anything with the matrices ``C_r``, ``K_r`` [shape ``(n, n)``] and ``B_eta``
            [shape ``(n, len(bodies.inputs))``] of ``Q_r = -C_r q'/v - K_r q + B_eta eta``.

        Returns
        -------
        LinearModel
        """
        n, inputs = len(bodies.coordinates), len(bodies.inputs)
        for name, shape in (("C_r", (n, n)), ("K_r", (n, n)), ("B_eta", (n, inputs))):
            if np.shape(getattr(wheel_rail, name)) != shape:
                raise ValueError(f"the force law's {name} has shape "
                                 f"{np.shape(getattr(wheel_rail, name))}, the bodies need "
                                 f"{shape}")
        return cls(coordinates=bodies.coordinates, inputs=bodies.inputs,
                   positions=bodies.positions, M=bodies.M, C_s=bodies.C_s,
                   C_r=wheel_rail.C_r, K_s=bodies.K_s, K_r=wheel_rail.K_r,
                   B_eta=wheel_rail.B_eta, internal=bodies.internal, K_qu=bodies.K_qu,
                   K_uu=bodies.K_uu, C_u=bodies.C_u)

    @property
    def states(self):
        """Names of the first-order states: ``q``, then ``q_dot``, then ``u``."""
        return (self.coordinates + tuple(f"{x}_dot" for x in self.coordinates)
                + self.internal)

    @property
    def K(self):
        """Total stiffness ``K_s + K_r`` (with ``u = 0``)."""
        return self.K_s + self.K_r

    def damping(self, v):
        """Total damping ``C_s + C_r / v`` at speed ``v`` [m/s]."""
        return self.C_s + self.C_r / _validate.speeds(v)

    def second_order(self, v):
        """``(M, C, K, B_eta)`` at speed ``v`` [m/s]: ``M q'' + C q' + K q = B_eta eta``.

        Raises ValueError for a model with internal coordinates, which has no such form (use
        :attr:`state_matrices`).
        """
        if self.internal:
            raise ValueError(f"the model has internal coordinates {', '.join(self.internal)} "
                             f"(yaw dampers with series stiffness): it has no second-order "
                             f"form M q'' + C q' + K q; use state_matrices, x = [q, q', u]")
        return self.M, self.damping(v), self.K, self.B_eta

    @functools.cached_property
    def state_matrices(self):
        """``(A_0, A_1, B)`` of the first-order form ``x' = (A_0 + A_1 / v) x + B eta``.

        The state is ``x = [q, q', u]`` (:attr:`states`; ``u`` only with internal
        coordinates), docs/model.md, "State space".
        """
        n, m = len(self.coordinates), len(self.internal)
        m_inv = 1.0 / np.diag(self.M)
        a0 = np.zeros((2 * n + m, 2 * n + m))
        a0[:n, n:2 * n] = np.eye(n)
        a0[n:2 * n, :n] = -m_inv[:, None] * self.K
        a0[n:2 * n, n:2 * n] = -m_inv[:, None] * self.C_s
        if m:
            c_inv = 1.0 / np.diag(self.C_u)
            a0[n:2 * n, 2 * n:] = -m_inv[:, None] * self.K_qu
            a0[2 * n:, :n] = -c_inv[:, None] * self.K_qu.T
            a0[2 * n:, 2 * n:] = -c_inv[:, None] * self.K_uu
        a1 = np.zeros_like(a0)
        a1[n:2 * n, n:2 * n] = -m_inv[:, None] * self.C_r
        b = np.zeros((2 * n + m, len(self.inputs)))
        b[n:2 * n] = m_inv[:, None] * self.B_eta
        for array in (a0, a1, b):
            array.flags.writeable = False
        return a0, a1, b

    def state_matrix(self, speeds):
        """``A(v) = A_0 + A_1 / v`` for one speed or an array of speeds [m/s].

        Returns an array of shape ``(N, N)`` for a scalar speed, else ``speeds.shape + (N,
        N)``, ``N = 2n + m`` the number of states.
        """
        speeds = _validate.speeds(speeds)
        a0, a1, _ = self.state_matrices
        # every analysis passes here: refuse a batch too large, or poles that are noise
        _validate.check_size("the state matrices", speeds.size, 3 * a0.nbytes,
                             hint="fewer speeds", items="speeds")
        _validate.check_conditioning(a0, a1, speeds)
        return a0 + a1 / speeds[..., None, None]


@functools.lru_cache(maxsize=256)
def _cached_linear_model(vehicle):
    bodies = body_model(vehicle)
    return LinearModel.from_bodies(bodies, linear_wheel_rail(vehicle, bodies))


def linear_model(vehicle):
    """The second-order matrices of a vehicle, split by speed (docs/model.md "Wheel-rail forces").

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path (see :func:`railss.load_vehicle`).

    Returns
    -------
    LinearModel
        :meth:`LinearModel.from_bodies` of :func:`~railss.model.bodies.body_model` and
        :func:`~railss.model.wheel_rail.linear_wheel_rail`. Cached per vehicle
        (``linear_model.cache_clear()`` forgets the cache); its arrays are read-only.
    """
    return _cached_linear_model(load_vehicle(vehicle))


def _cache_clear():
    """Forget every cached model (linear models and bodies), e.g. to time their building."""
    _cached_linear_model.cache_clear()
    body_model.cache_clear()


linear_model.cache_clear = _cache_clear


def state_space(vehicle, v):
    """The vehicle at speed ``v`` as a named ``control.StateSpace`` (docs/model.md "Wheel-rail
    forces").

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    v : float
        Forward speed [m/s], > 0.

    Returns
    -------
    control.StateSpace
        States ``q`` and ``q_dot`` (:func:`layout_coordinates` names, then ``<name>_dot``),
        then the yaw damper strokes ``u_yd1 ..`` [m] if the vehicle has yaw dampers with a
        series stiffness (:attr:`LinearModel.states`); inputs ``eta1 ..`` [m], the lateral
        track irregularity under each wheelset; outputs every state, then every coordinate's
        acceleration (``_ddot``, with direct feed-through from the track).

    Examples
    --------
    >>> import railss
    >>> sys = railss.state_space("seed", 50.0)
    >>> sys['y_w1_ddot', 'eta1'].nstates
    34
    """
    if not isinstance(vehicle, Vehicle):
        vehicle = load_vehicle(vehicle)
    v = _validate.speed(v)
    model = linear_model(vehicle)
    a = model.state_matrix(v)
    _, _, b = model.state_matrices
    n, n_states = len(model.coordinates), a.shape[0]
    c = np.vstack([np.eye(n_states), a[n:2 * n]])
    d = np.vstack([np.zeros((n_states, b.shape[1])), b[n:2 * n]])
    states = list(model.states)
    outputs = states + [f"{x}_ddot" for x in model.coordinates]
    return control.ss(a, b, c, d, states=states, inputs=list(model.inputs), outputs=outputs,
                      name=vehicle.name.replace(".", "_"))  # python-control forbids '.'

