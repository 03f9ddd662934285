"""The bodies and their suspension: what every wheel-rail force law acts on.

For a vehicle's layout (docs/model.md "Bodies, frame and coordinates", "Layouts"), the
generalised coordinates ``q``, the mass matrix (docs/model.md "Mass"), the suspension's
stiffness and damping (docs/model.md "Suspension") and the internal strokes ``u`` of Maxwell
yaw dampers (docs/model.md "Yaw dampers, anti-roll bars, gravitational yaw stiffness")::

    M q'' + C_s q' + K_s q + K_qu u = Q_r        C_u u' + K_qu^T q + K_uu u = 0

where ``Q_r`` is the generalised wheel-rail force, the business of a force law
(:mod:`railss.model.wheel_rail`); :class:`Bodies` also says where the wheelsets are in ``q``,
which is all a force law needs to know of the bodies.
"""

import dataclasses
import functools
import math

import numpy as np

from .. import _validate
from ..vehicle_file import load_vehicle

__all__ = ["COORDINATES", "Bodies", "body_model", "layout_coordinates"]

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
    """The generalised coordinates of a layout, a subsequence of :data:`COORDINATES`.

    ``layout`` is ``"vehicle"``, ``"bogie"`` or ``"wheelset"``; another raises ValueError.
    """
    if not isinstance(layout, str) or layout not in _LAYOUT_BODIES:
        hint = _validate.suggest(layout, list(_LAYOUT_BODIES)) if isinstance(layout, str) else ""
        raise ValueError(f"unknown layout {layout!r}{hint} (layouts: "
                         f"{', '.join(_LAYOUT_BODIES)})")
    names = [c for body in _LAYOUT_BODIES[layout] for c in _BODY_COORDINATES[body]]
    names += [f"{c}_w{i}" for i in _LAYOUT_WHEELSETS[layout] for c in ("y", "psi")]
    return tuple(names)


@dataclasses.dataclass(frozen=True, eq=False)
class Bodies:
    """The bodies and suspension of one vehicle's layout, without the wheel-rail forces.

    ``M q'' + C_s q' + K_s q + K_qu u = Q_r`` and ``C_u u' + K_qu^T q + K_uu u = 0``
    (docs/model.md, "Equations of motion"), ``Q_r`` the generalised wheel-rail force of a
    force law (:mod:`railss.model.wheel_rail`), which acts on the coordinates
    :attr:`wheelset_coordinates` only.

    Attributes
    ----------
    layout : str
        ``"vehicle"``, ``"bogie"`` or ``"wheelset"`` (docs/model.md "Layouts").
    coordinates : tuple of str
        Names of the generalised coordinates ``q`` (lateral [m], angles [rad]),
        :func:`layout_coordinates`.
    wheelsets : tuple of int
        Numbers (1 to 4) of the wheelsets of the layout, in the order of :attr:`inputs`.
    inputs : tuple of str
        ``eta1 ..``: the lateral track irregularity under each wheelset [m].
    positions : ndarray
        Longitudinal position ``b_i`` of each wheelset ahead of the carbody centre [m].
    M : ndarray
        Mass matrix [kg, kg m^2], diagonal (docs/model.md "Mass").
    C_s, K_s : ndarray
        Suspension damping [N s/m, N m s] and stiffness [N/m, N m] with ``u = 0``, symmetric
        positive semi-definite (docs/model.md "Suspension").
    internal : tuple of str
        Names of the internal coordinates ``u`` (``u_yd1``, ``u_yd2``: the yaw damper strokes
        [m] of bogies 1, 2); empty when there are none.
    K_qu : ndarray
        Stiffness coupling ``q`` and ``u``, shape ``(n, m)``: the potential energy over both is
        ``[q, u]^T [[K_s, K_qu], [K_qu^T, K_uu]] [q, u] / 2``, positive semi-definite.
    K_uu, C_u : ndarray
        Stiffness [N/m] and damping [N s/m] of the internal coordinates, shape ``(m, m)``,
        diagonal and positive.
    """

    layout: str
    coordinates: tuple
    wheelsets: tuple
    inputs: tuple
    positions: np.ndarray
    M: np.ndarray
    C_s: np.ndarray
    K_s: np.ndarray
    internal: tuple
    K_qu: np.ndarray
    K_uu: np.ndarray
    C_u: np.ndarray

    @property
    def wheelset_coordinates(self):
        """``((y, psi), ..)``: the indices in :attr:`coordinates` of each wheelset's lateral
        displacement and yaw, in the order of :attr:`wheelsets` (and of :attr:`inputs`)."""
        return tuple((self.coordinates.index(f"y_w{i}"), self.coordinates.index(f"psi_w{i}"))
                     for i in self.wheelsets)


def _masses(vehicle):
    """The mass [kg] or moment of inertia [kg m^2] of each of :data:`COORDINATES`,
    docs/model.md "Mass"."""
    masses = {"y_c": vehicle.m_c, "psi_c": vehicle.I_cz, "phi_c": vehicle.I_cx}
    for j in (1, 2):
        masses.update({f"y_b{j}": vehicle.m_b, f"psi_b{j}": vehicle.I_bz,
                       f"phi_b{j}": vehicle.I_bx})
    for i in (1, 2, 3, 4):
        masses.update({f"y_w{i}": vehicle.m_w, f"psi_w{i}": vehicle.I_wz})
    return masses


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


@functools.lru_cache(maxsize=256)
def _body_model(vehicle):
    masses = _masses(vehicle)
    k_s, c_s = _suspension(vehicle)
    internal, k_qu, k_uu, c_u = _yaw_damper_strokes(vehicle)

    # A sub-layout holds the other bodies fixed: restricting the energies and forces to the
    # retained coordinates is exactly setting the others to zero.
    layout = vehicle.layout
    names = layout_coordinates(layout)
    keep = [COORDINATES.index(c) for c in names]
    wheelsets = _LAYOUT_WHEELSETS[layout]
    cols = [i - 1 for i in wheelsets]
    all_positions = np.array([vehicle.l + vehicle.a, vehicle.l - vehicle.a,
                              -vehicle.l + vehicle.a, -vehicle.l - vehicle.a])
    sub = np.ix_(keep, keep)
    # each bogie's yaw damper stroke stays with its bogie (against a fixed carbody in "bogie")
    bogies = [j for j in (0, 1) if internal and f"b{j + 1}" in _LAYOUT_BODIES[layout]]
    arrays = dict(M=np.diag([masses[c] for c in names]), C_s=c_s[sub], K_s=k_s[sub],
                  positions=all_positions[cols], K_qu=k_qu[np.ix_(keep, bogies)],
                  K_uu=k_uu[np.ix_(bogies, bogies)], C_u=c_u[np.ix_(bogies, bogies)])
    for array in arrays.values():
        array.flags.writeable = False  # cached and shared: nobody may change them
    return Bodies(layout=layout, coordinates=names, wheelsets=wheelsets,
                  inputs=tuple(f"eta{i}" for i in wheelsets),
                  internal=tuple(internal[j] for j in bogies), **arrays)


def body_model(vehicle):
    """The bodies and suspension of a vehicle's layout (docs/model.md "Mass", "Suspension").

    Parameters
    ----------
    vehicle : Vehicle or str
        A Vehicle, a preset name or a TOML file path (see :func:`railss.load_vehicle`).

    Returns
    -------
    Bodies
        Cached per vehicle; its arrays are read-only.
    """
    return _body_model(load_vehicle(vehicle))


body_model.cache_clear = _body_model.cache_clear
