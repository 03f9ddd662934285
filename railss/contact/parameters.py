"""Into the model: the vehicle's contact keys from a wheel/rail pair (docs/contact.md section 5).

:func:`contact_parameters` gives ``gamma``, ``c_g``, ``c_gpsi`` and ``chi_*`` for
``Vehicle.replace(**...)``; the pair's defaults are the ``contact.*`` keys of
:data:`railss.defaults` (:data:`PAIR_DEFAULTS`, railss.contact.pair).
"""

import math

import numpy as np

from .. import _validate
from .conicity import equivalent_conicity
from .creep import check_load, creep_coefficients, curvature_sums, elastic_constants
from .geometry import ContactGeometry, check_length, contact_geometry
from .pair import PAIR_DEFAULTS, setting

__all__ = ["contact_parameters", "gravitational_stiffness", "PAIR_DEFAULTS", "PARAMETER_Y"]

#: Lateral displacements [m] of the contact geometry :func:`contact_parameters` derives from
#: (and the report shows): -12 to 12 mm every 0.1 mm.
PARAMETER_Y = np.round(np.arange(-0.012, 0.012 + 1e-9, 1e-4), 10)


def contact_parameters(wheel=None, rail=None, Q=None,
                       amplitude=None, gauge=None, inclination=None, flange_back=None,
                       r0=None, E=None, nu=None, y_contact=0.0,
                       geometry=None, details=False):
    """The vehicle's contact keys from a wheel/rail pair (docs/contact.md section 5).

    ``gamma``: the EN 15302 equivalent conicity at ``amplitude``; ``c_g``: the lateral
    gravitational stiffness per wheelset, ``Q d(tan delta_L - tan delta_R)/dy`` by linear
    regression over the same ``-+ amplitude``; ``c_gpsi = -2 Q e delta_0`` (the yaw term of
    docs/model.md "Yaw dampers"; ``delta_0`` the centred contact angle, ``e`` half the centred
    contact distance); ``chi_x = f11/Q``, ``chi_y = f22/Q``, ``chi_s = f23/(Q r0)``,
    ``chi_z = f33/(Q r0^2)`` from Hertz and Kalker at ``y_contact``.

    Parameters
    ----------
    wheel, rail : Profile or str, optional
        Profiles (:func:`wheel_profile`, :func:`rail_profile`); default
        ``railss.defaults["contact.wheel"]``, ``["contact.rail"]``: S1002 on 60E1.
    Q : float
        Wheel load [N].
    amplitude : float, optional
        Wheelset lateral amplitude of the equivalent conicity [m] (default
        ``railss.defaults["contact.amplitude"]``, 3e-3).
    gauge, inclination, flange_back, r0 : float, optional
        Track gauge [m], rail inclination [-] or ``"1:N"``, flange-back distance [m], rolling
        radius [m] (defaults ``railss.defaults["contact.gauge"]``, ``["contact.inclination"]``,
        ``["contact.flange_back"]``, ``["contact.r0"]``: 1.435, 1/40, 1.360, 0.46).
    E, nu : float, optional
        Young's modulus [Pa] and Poisson's ratio [-] (defaults
        ``railss.defaults["contact.E"]``, ``["contact.nu"]``: 210e9, 0.3).
    y_contact : float
        Lateral displacement [m] of the Hertz/Kalker evaluation (0: centred).
    geometry : ContactGeometry, optional
        A table already computed for these profiles (then the profile arguments are unused).
    details : bool
        Also return a dict of the intermediate values (e, delta_0, a, b, C_ij, f_ij, ...).

    Returns
    -------
    dict
        ``gamma, c_g, c_gpsi, chi_x, chi_y, chi_s, chi_z``; with ``details``, ``(keys, info)``.
    """
    if Q is None:
        raise TypeError("contact_parameters needs the wheel load Q [N]")
    Q = float(check_load(_validate.number(Q, "wheel load Q", "N", finite=False),
                         "wheel load Q"))  # one load: an array is no wheel load
    amplitude = check_length(setting("amplitude", amplitude), "amplitude")
    E, nu = elastic_constants(setting("E", E), setting("nu", nu))
    if geometry is None:
        geometry = contact_geometry(setting("wheel", wheel), setting("rail", rail), gauge=gauge,
                                    inclination=inclination,
                                    flange_back=flange_back, r0=r0, y=PARAMETER_Y)
    elif not isinstance(geometry, ContactGeometry):
        raise TypeError(f"geometry must be a ContactGeometry (railss.contact_geometry), got "
                        f"{type(geometry).__name__}")
    table = equivalent_conicity(geometry, [amplitude])
    gamma = float(table["conicity"].iloc[0])
    if not math.isfinite(gamma):
        raise ValueError(f"no equivalent conicity at amplitude {amplitude * 1e3:g} mm (beyond "
                         f"the flange or the table)")
    c_g, c_gpsi, centre = gravitational_stiffness(geometry, table, Q, amplitude)
    e0, delta0 = geometry.e0, geometry.angle0
    y_contact = _validate.number(y_contact, "y_contact", "m")
    k = int(np.argmin(np.abs(geometry["y"].to_numpy() - y_contact)))
    row = geometry.table.iloc[k]
    creep = {}
    for side in ("left", "right"):
        A, B = curvature_sums(geometry, row, side)
        creep[side] = creep_coefficients(Q / math.cos(row[f"angle_{side}"]), A, B, E, nu)
        creep[side].update(A=A, B=B)
    mean = {key: (creep["left"][key] + creep["right"][key]) / 2 for key in creep["left"]}
    r0 = geometry.r0
    keys = {"gamma": gamma, "c_g": c_g, "c_gpsi": c_gpsi, "chi_x": mean["f11"] / Q,
            "chi_y": mean["f22"] / Q, "chi_s": mean["f23"] / (Q * r0),
            "chi_z": mean["f33"] / (Q * r0 ** 2)}
    if details:
        info = {"e": e0, "delta_0": delta0, "amplitude": amplitude, "centre": centre,
                "conicity_regression": float(table["conicity_regression"].iloc[0]),
                "y_contact": float(row["y"]), "Q": Q, "E": E, "nu": nu, **mean,
                "left": creep["left"], "right": creep["right"]}
        return keys, info
    return keys


def gravitational_stiffness(geometry, conicity, Q, amplitude):
    """``c_g`` [N/m] by regression of ``Q (tan delta_L - tan delta_R)`` over the oscillation,
    ``c_gpsi`` [N m] and the oscillation's centre [m] (docs/contact.md section 5).

    Parameters
    ----------
    geometry : ContactGeometry
        From :func:`railss.contact_geometry`.
    conicity : EquivalentConicity or pandas.DataFrame
        From :func:`railss.equivalent_conicity` at ``amplitude`` (its first row is used).
    Q : float
        Wheel load [N].
    amplitude : float
        Wheelset lateral amplitude [m].

    Returns
    -------
    (c_g, c_gpsi, centre) : floats
    """
    centre = float(conicity["centre"].iloc[0])
    y = geometry["y"]
    window = (y >= centre - amplitude) & (y <= centre + amplitude)
    tan_diff = np.tan(geometry["angle_left"][window]) - np.tan(geometry["angle_right"][window])
    c_g = Q * float(np.polyfit(y[window], tan_diff, 1)[0])
    c_gpsi = -2 * Q * geometry.e0 * geometry.angle0
    return c_g, float(c_gpsi), centre

