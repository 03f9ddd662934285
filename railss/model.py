"""The linear lateral model: M, C, K, B from Lagrange's equations, and the state space in v.

The equations, as docs/model.md states them::

    M q'' + (C_s + C_r / v) q' + (K_s + K_r) q + K_qu u = B_eta eta(t)
    C_u u' + K_qu^T q + K_uu u = 0

``C_s, K_s`` come from the suspension's Rayleigh function and potential energy, ``C_r, K_r,
B_eta`` from the linear Kalker creep forces and the gravitational stiffnesses; ``u`` are the
internal (massless) strokes of yaw dampers in series with a stiffness, absent for most
vehicles. In first-order form, ``x = [q, q', u]``, the state matrix is affine in ``1/v``:
``A(v) = A_0 + A_1 / v``, which :meth:`LinearModel.state_matrix` evaluates for many speeds at
once.
"""

import dataclasses
import functools
import math

import control
import numpy as np

from . import _validate
from .vehicle import Vehicle
from .vehicle_file import load_vehicle

__all__ = ["COORDINATES", "LinearModel", "layout_coordinates", "linear_model", "state_space"]

#: The 17 generalised coordinates of the full vehicle, in the seed's order (eq. 14).
COORDINATES = (
    "y_c", "psi_c", "phi_c",
    "y_b1", "psi_b1", "phi_b1", "y_b2", "psi_b2", "phi_b2",
    "y_w1", "psi_w1", "y_w2", "psi_w2", "y_w3", "psi_w3", "y_w4", "psi_w4",
)

#: Wheelsets (by number) and bodies retained by each layout; the rest are held fixed at zero.
_LAYOUT_WHEELSETS = {"vehicle": (1, 2, 3, 4), "bogie": (1, 2), "wheelset": (1,)}
_LAYOUT_BODIES = {"vehicle": ("c", "b1", "b2"), "bogie": ("b1",), "wheelset": ()}
_BODY_COORDINATES = {"c": ("y_c", "psi_c", "phi_c"), "b1": ("y_b1", "psi_b1", "phi_b1"),
                     "b2": ("y_b2", "psi_b2", "phi_b2")}


def layout_coordinates(layout):
    """The generalised coordinates of a layout, a subsequence of :data:`COORDINATES`."""
    names = [c for body in _LAYOUT_BODIES[layout] for c in _BODY_COORDINATES[body]]
    names += [f"{c}_w{i}" for i in _LAYOUT_WHEELSETS[layout] for c in ("y", "psi")]
    return tuple(names)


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


def _suspension(vehicle):
    """Suspension stiffness and damping of the full vehicle, docs/model.md "Suspension" (seed eq.
    8-9, 11).

    Each suspension location has two identical elements (left, right); an element whose stroke
    is ``delta = r . q`` stores ``k delta^2 / 2``, so it adds ``k r r^T`` to K (and ``c r r^T``
    to C). The longitudinal and vertical strokes are ``+-d`` times a rotation difference, the
    same ``r r^T`` on both sides. The optional yaw dampers (pure, or their series springs
    with ``u = 0``) and anti-roll bars are elements of the same kind: docs/model.md, "Yaw
    dampers, anti-roll bars, gravitational yaw stiffness".
    """
    index = {name: i for i, name in enumerate(COORDINATES)}
    v = vehicle
    elements = []  # (stroke row as {coordinate: coefficient}, stiffness, damping, count)

    for j, s in ((1, 1.0), (2, -1.0)):  # secondary: carbody to bogie j, seed eq. 8
        b = f"b{j}"
        elements += [
            ({"y_c": 1.0, "phi_c": v.h_cs, "psi_c": s * v.l, f"y_{b}": -1.0,
              f"phi_{b}": v.h_sb}, v.k_sy, v.c_sy, 2.0),
            ({"psi_c": v.d_s, f"psi_{b}": -v.d_s}, v.k_sx, v.c_sx, 2.0),
            ({"phi_c": v.d_s, f"phi_{b}": -v.d_s}, v.k_sz, v.c_sz, 2.0),
        ]
        if v.c_yd > 0:  # yaw dampers: a pure damper, or its series spring (u held at 0)
            pure = math.isinf(v.k_yd)
            elements.append(({"psi_c": v.d_yd, f"psi_{b}": -v.d_yd},
                             0.0 if pure else v.k_yd, v.c_yd if pure else 0.0, 2.0))
        if v.k_arb > 0:  # one anti-roll bar per bogie, on the relative roll
            elements.append(({"phi_c": 1.0, f"phi_{b}": -1.0}, v.k_arb, 0.0, 1.0))
    for i, (j, sigma) in enumerate(((1, 1.0), (1, -1.0), (2, 1.0), (2, -1.0)), start=1):
        b, w = f"b{j}", f"w{i}"  # primary: bogie j to its wheelset i, seed eq. 9
        elements += [
            ({f"y_{b}": 1.0, f"psi_{b}": sigma * v.a, f"phi_{b}": v.h_bp, f"y_{w}": -1.0},
             v.k_py, v.c_py, 2.0),
            ({f"psi_{b}": v.d_p, f"psi_{w}": -v.d_p}, v.k_px, v.c_px, 2.0),
            ({f"phi_{b}": v.d_p}, v.k_pz, v.c_pz, 2.0),
        ]

    n = len(COORDINATES)
    stiffness, damping = np.zeros((n, n)), np.zeros((n, n))
    for stroke, k, c, count in elements:
        r = _row(stroke, index)
        rr = np.outer(r, r)
        stiffness += count * k * rr  # count: two elements (left and right), or one
        damping += count * c * rr
    return stiffness, damping


def _row(stroke, index):
    """A stroke ``{coordinate: coefficient}`` as a row over :data:`COORDINATES`."""
    r = np.zeros(len(COORDINATES))
    for name, coefficient in stroke.items():
        r[index[name]] = coefficient
    return r


def _yaw_damper_strokes(vehicle):
    """The internal coordinates of Maxwell yaw dampers: ``(names, K_qu, K_uu, C_u)``.

    docs/model.md, "Yaw dampers ...": per bogie ``j`` the two elements store
    ``V = k_yd (d_yd theta_j - u_j)^2`` and dissipate ``D = c_yd u_j'^2`` (``theta_j = psi_c -
    psi_bj``), so ``K_qu[:, j] = -2 k_yd d_yd r_j`` (``r_j . q = theta_j``), ``K_uu = 2 k_yd``,
    ``C_u = 2 c_yd``; ``K_s`` holds ``2 k_yd d_yd^2 r_j r_j^T`` (:func:`_suspension`). None
    without Maxwell yaw dampers (``c_yd = 0`` or ``k_yd = inf``).
    """
    v = vehicle
    if not (v.c_yd > 0 and math.isfinite(v.k_yd)):
        return (), np.zeros((len(COORDINATES), 0)), np.zeros((0, 0)), np.zeros((0, 0))
    index = {name: i for i, name in enumerate(COORDINATES)}
    k_qu = np.stack([-2.0 * v.k_yd * v.d_yd * _row({"psi_c": 1.0, f"psi_b{j}": -1.0}, index)
                     for j in (1, 2)], axis=1)
    return ("u_yd1", "u_yd2"), k_qu, 2.0 * v.k_yd * np.eye(2), 2.0 * v.c_yd * np.eye(2)


def _contact(vehicle):
    """Wheel-rail terms of the full vehicle, docs/model.md "Wheel-rail forces" (seed eq. 12, made
    consistent).

    Per wheelset, with the generalised forces written as ``-C_r/v q' - K_r q + B_eta eta``::

        F_y = -2 f22 (y'/v - psi) - 2 f23 psi'/v - k_gy (y - eta)
        M_z = -2 f11 e (gamma (y - eta)/r0 + e psi'/v) + 2 f23 (y'/v - psi) - 2 f33 psi'/v
              - c_gpsi psi

    (the last term: docs/model.md, "Gravitational yaw stiffness").
    """
    v = vehicle
    n = len(COORDINATES)
    creep, stiffness, forcing = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, 4))
    yaw_per_lateral = 2.0 * v.f11 * v.e * v.gamma / v.r0  # rolling-radius difference
    for i in range(4):
        y, psi = COORDINATES.index(f"y_w{i + 1}"), COORDINATES.index(f"psi_w{i + 1}")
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
    return creep, stiffness, forcing


@functools.lru_cache(maxsize=256)
def _linear_model(vehicle):
    masses = {"y_c": vehicle.m_c, "psi_c": vehicle.I_cz, "phi_c": vehicle.I_cx}
    for j in (1, 2):
        masses.update({f"y_b{j}": vehicle.m_b, f"psi_b{j}": vehicle.I_bz,
                       f"phi_b{j}": vehicle.I_bx})
    for i in (1, 2, 3, 4):
        masses.update({f"y_w{i}": vehicle.m_w, f"psi_w{i}": vehicle.I_wz})
    k_s, c_s = _suspension(vehicle)
    c_r, k_r, b_eta = _contact(vehicle)
    internal, k_qu, k_uu, c_u = _yaw_damper_strokes(vehicle)

    # A sub-layout holds the other bodies fixed: restricting the energies and forces to the
    # retained coordinates is exactly setting the others to zero.
    names = layout_coordinates(vehicle.layout)
    keep = [COORDINATES.index(c) for c in names]
    wheelsets = _LAYOUT_WHEELSETS[vehicle.layout]
    cols = [i - 1 for i in wheelsets]
    all_positions = np.array([vehicle.l + vehicle.a, vehicle.l - vehicle.a,
                              -vehicle.l + vehicle.a, -vehicle.l - vehicle.a])
    sub = np.ix_(keep, keep)
    # each bogie's yaw damper stroke stays with its bogie (against a fixed carbody in "bogie")
    bogies = [j for j in (0, 1) if internal and f"b{j + 1}" in _LAYOUT_BODIES[vehicle.layout]]
    arrays = dict(M=np.diag([masses[c] for c in names]), C_s=c_s[sub], C_r=c_r[sub],
                  K_s=k_s[sub], K_r=k_r[sub], B_eta=b_eta[np.ix_(keep, cols)],
                  positions=all_positions[cols], K_qu=k_qu[np.ix_(keep, bogies)],
                  K_uu=k_uu[np.ix_(bogies, bogies)], C_u=c_u[np.ix_(bogies, bogies)])
    for array in arrays.values():
        array.flags.writeable = False  # cached and shared: nobody may change them
    return LinearModel(coordinates=names, inputs=tuple(f"eta{i}" for i in wheelsets),
                       internal=tuple(internal[j] for j in bogies), **arrays)


def linear_model(vehicle):
    """The second-order matrices of a vehicle, split by speed (docs/model.md "Wheel-rail forces").

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path (see :func:`railss.load_vehicle`).

    Returns
    -------
    LinearModel
        Cached per vehicle; its arrays are read-only.
    """
    return _linear_model(load_vehicle(vehicle))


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

