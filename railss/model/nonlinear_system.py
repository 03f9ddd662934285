"""The nonlinear vehicle: the bodies and linear suspension with the nonlinear wheel-rail forces,
as a right-hand side with its exact Jacobian and as a python-control ``NonlinearIOSystem``.

In first-order form, with the state of the linear model ``x = [q, q', u]`` (docs/model.md
"State space") and the track irregularity ``eta`` under each wheelset::

    x' = A_s x + P Q_r(q, q', v, eta)

``A_s`` is the state matrix of the bodies and suspension alone (the linear model's with no
wheel-rail forces) and ``P`` puts ``M^-1`` times the generalised wheel-rail force of
:mod:`railss.model.nonlinear` on the accelerations (docs/nonlinear.md "The equations"). The
speed enters through the creepages only, as the parameter ``v``.
"""

import dataclasses
import functools

import control
import numpy as np

from .. import _validate
from ..vehicle import Vehicle
from ..vehicle_file import load_vehicle
from ..nonlinear_settings import wheel_rail_settings
from .bodies import body_model
from .linear import LinearModel
from .nonlinear import nonlinear_wheel_rail
from .wheel_rail import LinearWheelRail

__all__ = ["NonlinearModel", "nonlinear_model", "nonlinear_system", "VehicleIOSystem"]


@dataclasses.dataclass(frozen=True, eq=False)
class NonlinearModel:
    """A vehicle's nonlinear equations ``x' = f(x, eta, v)`` (docs/nonlinear.md).

    Attributes
    ----------
    name : str
        The vehicle's name.
    states, inputs : tuple of str
        As :func:`railss.state_space`: ``q``, ``q_dot``, ``u``; ``eta1 ..`` [m].
    outputs : tuple of str
        The states, every coordinate's acceleration (``_ddot``), each wheelset's guiding force
        ``Y_1 ..`` [N] (the lateral wheel-rail force on it, flange included) and their sum
        ``Y_sum`` [N].
    law : NonlinearWheelRail
        The force law.
    A_s : ndarray
        The state matrix of the bodies and suspension alone, shape ``(N, N)``.
    """

    name: str
    states: tuple
    inputs: tuple
    outputs: tuple
    law: object
    A_s: np.ndarray
    n: int
    lateral: np.ndarray  # indices of the wheelsets' y in q
    yaw: np.ndarray
    inv_lateral: np.ndarray  # 1/M of those coordinates
    inv_yaw: np.ndarray

    @functools.cached_property
    def accelerations(self):
        """Indices in the state of the wheelsets' lateral then yaw accelerations."""
        return np.concatenate([self.n + self.lateral, self.n + self.yaw])

    @functools.cached_property
    def inverse_mass(self):
        """``1/M`` of the wheelsets' lateral then yaw coordinates."""
        return np.concatenate([self.inv_lateral, self.inv_yaw])

    @functools.cached_property
    def _gather(self):
        # the wheelsets' y, psi, y_dot, psi_dot in one indexing of the state
        return np.concatenate([self.lateral, self.yaw, self.n + self.lateral, self.n + self.yaw])

    def _forces(self, x, eta, v):
        y, psi, y_dot, psi_dot = x[self._gather].reshape((4, self.lateral.size) + x.shape[1:])
        if x.ndim == 2 and np.ndim(eta) == 1:
            eta = np.asarray(eta)[:, None]  # one track input for every column of states
        return self.law.wheelset_forces(y - eta, psi, y_dot, psi_dot, v)

    def _rates(self, x, f_y, m_z):
        dx = self.A_s @ x
        forces = np.concatenate([f_y, m_z])
        dx[self.accelerations] += forces * (self.inverse_mass if x.ndim == 1
                                            else self.inverse_mass[:, None])
        return dx

    @functools.cached_property
    def kernel_constants(self):
        """The arguments after ``(x, eta, v)`` of the compiled right-hand side
        :func:`railss.model.nonlinear_kernel.rates` for this model (for integrators compiled
        around it)."""
        from . import nonlinear_kernel  # numba: imported (a second) only for nonlinear work

        return (np.ascontiguousarray(self.A_s, dtype=float),) + nonlinear_kernel.pack(
            self.law, self.lateral, self.yaw, self.n, self.inv_lateral, self.inv_yaw)

    @functools.cached_property
    def _compiled(self):
        from .nonlinear_kernel import rates

        return rates, self.kernel_constants

    def rhs(self, x, eta, v):
        """``x'`` at state ``x`` [shape ``(N,)``, or ``(N, k)`` for ``k`` states at once],
        track irregularity ``eta`` [m] under each wheelset [shape ``(n_w,)`` or ``(n_w, k)``]
        and speed ``v`` [m/s] (a number, or shape ``(k,)``).

        Compiled (:mod:`railss.model.nonlinear_kernel`): the same forces as :meth:`output`'s
        numpy law, to rounding."""
        x = np.asarray(x, dtype=float)
        eta, v = np.asarray(eta, dtype=float), np.asarray(v, dtype=float)
        rates, constants = self._compiled
        dx = rates(  # (N, k), (n_w, k or 1), (k or 1,): no copies
            np.ascontiguousarray(x.reshape(x.shape[0], -1)),
            np.ascontiguousarray(eta.reshape(eta.shape[0], -1)),
            np.ascontiguousarray(v.reshape(-1)), *constants)
        return dx.reshape(x.shape)

    def output(self, x, eta, v):
        """The :attr:`outputs` at states ``x``, shapes as :meth:`rhs`."""
        f_y, m_z = self._forces(x, eta, v)
        dx = self._rates(x, f_y, m_z)
        return np.concatenate([x, dx[self.n:2 * self.n], f_y, f_y.sum(axis=0)[None]])

    def state_jacobian(self, x, eta, v):
        """``(A, B)``: the exact derivatives of :meth:`rhs` in ``x`` and ``eta``, with the
        guiding forces' ``(G_x, G_eta)`` (docs/nonlinear.md "Linearisation")."""
        n, lat, yaw = self.n, self.lateral, self.yaw
        _, _, d_f, d_m = self.law.jacobian(x[lat] - eta, x[yaw], x[n + lat], x[n + yaw], v)
        columns = (lat, yaw, n + lat, n + yaw)
        a = self.A_s.copy()
        b = np.zeros((a.shape[0], len(self.inputs)))
        wheelsets = np.arange(lat.size)
        for row, derivative, inverse in ((n + lat, d_f, self.inv_lateral),
                                         (n + yaw, d_m, self.inv_yaw)):
            for k, column in enumerate(columns):
                a[row, column] += derivative[k] * inverse
            b[row, wheelsets] = -derivative[0] * inverse
        guiding = np.zeros((lat.size, a.shape[0]))
        for k, column in enumerate(columns):
            guiding[wheelsets, column] = d_f[k]
        guiding_eta = np.zeros((lat.size, len(self.inputs)))
        guiding_eta[wheelsets, wheelsets] = -d_f[0]
        return a, b, guiding, guiding_eta

    def jacobian(self, x, eta, v):
        """``(A, B, C, D)``: the exact derivatives of :meth:`rhs` and :meth:`output` in ``x``
        and ``eta`` (docs/nonlinear.md "Linearisation")."""
        a, b, guiding, guiding_eta = self.state_jacobian(x, eta, v)
        n = self.n
        c = np.vstack([np.eye(a.shape[0]), a[n:2 * n], guiding, guiding.sum(axis=0)])
        d = np.vstack([np.zeros_like(b), b[n:2 * n], guiding_eta, guiding_eta.sum(axis=0)])
        return a, b, c, d


@functools.lru_cache(maxsize=64)
def _suspension_matrix(vehicle):
    bodies = body_model(vehicle)
    n, m = len(bodies.coordinates), len(bodies.wheelsets)
    free = LinearWheelRail(C_r=np.zeros((n, n)), K_r=np.zeros((n, n)), B_eta=np.zeros((n, m)))
    return bodies, LinearModel.from_bodies(bodies, free).state_matrices[0]


def nonlinear_model(vehicle, *, creep_law, friction, flange_clearance, flange_stiffness,
                    table=None):
    """The nonlinear equations of a vehicle (docs/nonlinear.md), settings given explicitly.

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    creep_law, friction, flange_clearance, flange_stiffness, table
        As :func:`railss.model.nonlinear.nonlinear_wheel_rail`.

    Returns
    -------
    NonlinearModel
    """
    if not isinstance(vehicle, Vehicle):
        vehicle = load_vehicle(vehicle)
    bodies, a_s = _suspension_matrix(vehicle)
    law = nonlinear_wheel_rail(vehicle, bodies, creep_law, friction, flange_clearance,
                               flange_stiffness, table)
    lateral, yaw = law.lateral, law.yaw
    mass = np.diag(bodies.M)
    states = tuple(bodies.coordinates) + tuple(f"{x}_dot" for x in bodies.coordinates) \
        + tuple(bodies.internal)
    outputs = states + tuple(f"{x}_ddot" for x in bodies.coordinates) \
        + tuple(f"Y_{i}" for i in bodies.wheelsets) + ("Y_sum",)
    return NonlinearModel(name=vehicle.name, states=states, inputs=tuple(bodies.inputs),
                          outputs=outputs, law=law, A_s=np.array(a_s), n=len(bodies.coordinates),
                          lateral=lateral, yaw=yaw, inv_lateral=1.0 / mass[lateral],
                          inv_yaw=1.0 / mass[yaw])


class VehicleIOSystem(control.NonlinearIOSystem):
    """A :class:`NonlinearModel` as a python-control ``NonlinearIOSystem`` with parameter
    ``v`` [m/s], whose :meth:`linearize` is exact.

    python-control linearises a ``NonlinearIOSystem`` by forward differences of step ``eps``;
    the creep saturation's ``|R|`` term makes that error ``O(eps)`` (about 2e-4 relative for
    Johnson-Vermeulen creep at ``eps = 1e-6``). The model's own Jacobian has none, and
    python-control's ``linearize`` calls this method, so ``control.linearize(sys, x0, u0,
    params={"v": v})`` gives the exact derivatives; pass ``eps=`` for python-control's
    finite differences.
    """

    def __init__(self, model, v=None):
        self.model = model
        v = None if v is None else _validate.speed(v)

        def update(t, x, u, params):
            return model.rhs(x, u, _speed(params))

        def output(t, x, u, params):
            return model.output(x, u, _speed(params))

        super().__init__(update, output, params={"v": v}, states=list(model.states),
                         inputs=list(model.inputs), outputs=list(model.outputs),
                         name=model.name.replace(".", "_") + "_nonlinear")

    def linearize(self, x0, u0=None, t=0, params=None, eps=None, copy_names=False, **kwargs):
        """The exact linearisation at state ``x0`` and input ``u0`` as a named
        ``control.StateSpace`` (``eps`` given: python-control's finite differences)."""
        if eps is not None:
            return super().linearize(x0, u0, t=t, params=params, eps=eps,
                                     copy_names=copy_names, **kwargs)
        x0 = _vector(x0, self.nstates, "x0")
        u0 = _vector(0.0 if u0 is None else u0, self.ninputs, "u0")
        v = _speed({**self.params, **(params or {})})
        a, b, c, d = self.model.jacobian(x0, u0, v)
        names = dict(states=list(self.model.states), inputs=list(self.model.inputs),
                     outputs=list(self.model.outputs), name=f"{self.name}_linearized")
        return control.ss(a, b, c, d, **{**names, **kwargs})


def _vector(value, size, name):
    array = np.asarray(value, dtype=float)
    if array.ndim == 0:
        return np.full(size, float(array))
    if array.shape != (size,):
        raise ValueError(f"{name} must be a number or {size} values, got shape {array.shape}")
    return array


def _speed(params):
    v = params.get("v") if params else None
    if v is None:
        raise ValueError("the nonlinear system needs the speed: give params={'v': ...} [m/s]")
    return _validate.speed(v)


def nonlinear_system(vehicle, **wheel_rail):
    """The nonlinear vehicle as a ``control.NonlinearIOSystem`` with the speed as its parameter
    ``v`` [m/s] (docs/nonlinear.md).

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path.
    **wheel_rail
        ``friction``, ``creep_law``, ``geometry``, ``flange_clearance`` [m],
        ``flange_stiffness`` [N/m] (docs/nonlinear.md "Settings"): the vehicle file's
        ``[wheel_rail]`` table, overridden by these keywords; and ``v`` [m/s], the default
        of the parameter.

    Returns
    -------
    VehicleIOSystem
        States, inputs and outputs named as :func:`railss.state_space`'s, then outputs
        ``Y_1 ..`` [N] (each wheelset's guiding force) and ``Y_sum`` [N].

    Examples
    --------
    >>> import control, railss
    >>> sys = railss.nonlinear_system("seed", friction=0.3, flange_clearance=0.0091,
    ...                               flange_stiffness=1.46e7)
    >>> lin = control.linearize(sys, 0, 0, params={"v": 50.0})
    >>> bool(abs(lin.A - railss.state_space("seed", 50.0).A).max() < 1e-8)
    True
    """
    v = wheel_rail.pop("v", None)
    model = nonlinear_model_of(vehicle, wheel_rail)
    return VehicleIOSystem(model, v=v)


def nonlinear_model_of(vehicle, wheel_rail):
    """:func:`nonlinear_model` of a vehicle with its ``[wheel_rail]`` settings, overridden by
    the keywords ``wheel_rail`` (:func:`railss.wheel_rail_settings`; docs/nonlinear.md
    "Settings"). Friction is needed unless the creep law is linear; the flange's clearance and
    stiffness always (a table gives its own clearance)."""
    if not isinstance(vehicle, Vehicle):
        vehicle = load_vehicle(vehicle)
    settings = wheel_rail_settings(vehicle, **wheel_rail)
    settings.require("flange_clearance", "flange_stiffness",
                     *(() if settings.creep_law == "linear" else ("friction",)))
    table = None if isinstance(settings.geometry, str) else settings.geometry
    return nonlinear_model(vehicle, creep_law=settings.creep_law, friction=settings.friction,
                           flange_clearance=settings.flange_clearance,
                           flange_stiffness=settings.flange_stiffness, table=table)
