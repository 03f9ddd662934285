"""The settings of the nonlinear wheel-rail forces: a vehicle's ``[wheel_rail]`` and keywords.

:func:`wheel_rail_settings` merges a vehicle file's ``[wheel_rail]`` table
(:attr:`railss.Vehicle.wheel_rail`) with keyword arguments (keywords win) and the defaults,
checks each value (:func:`railss.vehicle.wheel_rail_value`, the one check of the file and of
the keywords) and resolves the geometry into a :class:`railss.contact.table.ContactTable`:
``"pair"`` from the vehicle's ``[contact]`` wheel/rail pair (:func:`railss.contact_geometry`),
a file by :func:`railss.contact.table.read_contact_table`. The result is a
:class:`WheelRailSettings`; the force law (docs/nonlinear.md) asks it for what it needs
with :meth:`WheelRailSettings.require`.

It sits above the loading layer (it loads a vehicle by name and knows the contact package),
below the model that uses it (docs/architecture.md).
"""

import dataclasses
import functools
import os
from types import MappingProxyType

from . import _validate
from .contact import ContactGeometry, contact_geometry
from .contact.table import ContactTable, contact_table, read_contact_table
from .vehicle import WHEEL_RAIL_KEYS, wheel_rail_value
from .vehicle_file import load_vehicle

__all__ = ["WheelRailSettings", "wheel_rail_settings", "WHEEL_RAIL_DEFAULTS"]

#: The defaults of the keys that have one; ``friction`` has none (it must be given), nor,
#: with uniform geometry, the flange's clearance and stiffness (None: not given).
WHEEL_RAIL_DEFAULTS = MappingProxyType({"creep_law": "johnson-vermeulen", "geometry": "uniform"})

#: Where each value came from, as :attr:`WheelRailSettings.source` says it.
FROM_FILE, FROM_KEYWORD, FROM_DEFAULT, FROM_TABLE, NOT_GIVEN = (
    "vehicle file", "keyword", "default", "table", "not given")


@dataclasses.dataclass(frozen=True)
class WheelRailSettings:
    """The checked settings of the nonlinear wheel-rail forces (docs/nonlinear.md).

    Attributes
    ----------
    friction : float or None
        Friction coefficient ``mu`` [-], in (0, 1]; None if not given (it has no default).
    creep_law : str
        One of :data:`railss.vehicle.CREEP_LAWS`.
    geometry : str or ContactTable
        ``"uniform"`` (``delta_r = 2 gamma y``, ``F_n = c_g y``) or a contact table.
    flange_clearance : float or None
        Flange clearance ``y_f`` [m]: given, or a table's clearance to its nearer flange
        (:attr:`ContactTable.nearest_flange`); None if neither.
    flange_stiffness : float or None
        Flange spring stiffness ``k_f`` [N/m]; None if not given.
    source : mapping of str to str
        For each key, where its value came from: ``"vehicle file"``, ``"keyword"``,
        ``"default"``, ``"table"`` (the clearance from the contact table) or ``"not given"``.
    """

    friction: "float | None"
    creep_law: str
    geometry: "str | ContactTable"
    flange_clearance: "float | None"
    flange_stiffness: "float | None"
    source: "MappingProxyType[str, str]" = dataclasses.field(compare=False)

    def require(self, *names):
        """Refuse, in one line, the settings among ``names`` that are not given.

        Parameters
        ----------
        *names : str
            Keys of :data:`railss.vehicle.WHEEL_RAIL_KEYS`, e.g. ``"friction"``,
            ``"flange_clearance"``, ``"flange_stiffness"``.

        Returns
        -------
        WheelRailSettings
            Itself, when all are given.

        Raises
        ------
        ValueError
            Naming the missing keys and both ways to give them (a keyword, the vehicle
            file's ``[wheel_rail]`` table).
        """
        for name in names:
            if name not in WHEEL_RAIL_KEYS:
                raise ValueError(f"unknown wheel-rail setting {name!r}"
                                 + _validate.suggest(str(name), WHEEL_RAIL_KEYS))
        missing = [name for name in names if getattr(self, name) is None]
        if missing:
            keywords = ", ".join(f"{name}=" for name in missing)
            keys = ", ".join(missing)
            need = "is" if len(missing) == 1 else "are"
            raise ValueError(f"{keys} {need} needed: give {keywords} or {keys} in the vehicle "
                             f"file's [wheel_rail] table")
        return self


def wheel_rail_settings(vehicle, **overrides):
    """The settings of the nonlinear wheel-rail forces of a vehicle, keywords over its file.

    Parameters
    ----------
    vehicle : Vehicle or str or path-like
        A vehicle, a preset name or a vehicle file (:func:`railss.load_vehicle`); its
        :attr:`~railss.Vehicle.wheel_rail` holds the file's ``[wheel_rail]`` table.
    **overrides
        Any of :data:`railss.vehicle.WHEEL_RAIL_KEYS`; None means "not given" (the vehicle
        file's value or the default then holds). ``friction`` [-] in (0, 1];
        ``creep_law`` ``"johnson-vermeulen"`` (default), ``"polach"`` or ``"linear"``;
        ``geometry`` ``"uniform"`` (default), ``"pair"`` (the vehicle's ``[contact]`` pair),
        a contact table file path (relative to the working directory), a
        :class:`~railss.contact.table.ContactTable` or a :class:`railss.ContactGeometry`;
        ``flange_clearance`` [m] (default: a table's); ``flange_stiffness`` [N/m].

    Returns
    -------
    WheelRailSettings
        Every value checked; ``friction`` and, with uniform geometry, the flange's keys may be
        None (not given): :meth:`WheelRailSettings.require` refuses what a caller needs.

    Raises
    ------
    TypeError
        An unknown keyword (with a did-you-mean).
    ValueError
        A bad value (one line naming it), ``geometry="pair"`` for a vehicle without a
        wheel/rail pair, or a bad table file.
    """
    for key in overrides:
        if key not in WHEEL_RAIL_KEYS:
            raise TypeError(f"wheel_rail_settings: unknown keyword {key!r}"
                            + _validate.suggest(str(key), WHEEL_RAIL_KEYS)
                            + f" (the settings: {', '.join(WHEEL_RAIL_KEYS)})")
    vehicle = load_vehicle(vehicle)
    values, source = {}, {}
    for key in WHEEL_RAIL_KEYS:
        given = overrides.get(key)
        if given is not None:
            values[key], source[key] = _keyword(key, given), FROM_KEYWORD
        elif key in vehicle.wheel_rail:
            values[key], source[key] = vehicle.wheel_rail[key], FROM_FILE
        elif key in WHEEL_RAIL_DEFAULTS:
            values[key], source[key] = WHEEL_RAIL_DEFAULTS[key], FROM_DEFAULT
        else:
            values[key], source[key] = None, NOT_GIVEN
    geometry = _geometry(values["geometry"], vehicle)
    if isinstance(geometry, ContactTable) and values["flange_clearance"] is None \
            and geometry.nearest_flange is not None:
        values["flange_clearance"], source["flange_clearance"] = (geometry.nearest_flange,
                                                                  FROM_TABLE)
    return WheelRailSettings(friction=values["friction"], creep_law=values["creep_law"],
                             geometry=geometry, flange_clearance=values["flange_clearance"],
                             flange_stiffness=values["flange_stiffness"],
                             source=MappingProxyType(source))


def _keyword(key, value):
    """A keyword's value checked as the file's would be; a table object passes as it is."""
    if key == "geometry":
        if isinstance(value, (ContactTable, ContactGeometry)):
            return value
        if isinstance(value, os.PathLike):
            value = os.fspath(value)
    try:
        return wheel_rail_value(key, value)
    except ValueError as error:
        raise ValueError(f"wheel_rail_settings: {key}={_validate.show(value)}: {error}"
                         ) from None


def _geometry(value, vehicle):
    """``"uniform"``, or the ContactTable of ``"pair"``, a file path, a ContactGeometry."""
    if isinstance(value, ContactTable) or value == "uniform":
        return value
    if isinstance(value, ContactGeometry):
        return contact_table(value)
    if value == "pair":
        pair = vehicle.contact_pair
        if not pair:
            raise ValueError(f"geometry 'pair' needs the vehicle's wheel/rail pair, but vehicle "
                             f"{vehicle.name!r} has none (its contact keys are numbers): give "
                             f"'uniform', a contact table file or a ContactTable")
        return _pair_table(pair["wheel"], pair["rail"], pair["gauge"], pair["inclination"],
                           pair["flange_back"], vehicle.r0, _stamp(pair["wheel"]),
                           _stamp(pair["rail"]))
    return read_contact_table(value)


def _stamp(profile):
    """A profile file's modification time (so that the cache sees an edited file), else None."""
    try:
        return os.stat(profile).st_mtime_ns if os.path.isfile(profile) else None
    except (OSError, TypeError, ValueError):
        return None


@functools.lru_cache(maxsize=16)
def _pair_table(wheel, rail, gauge, inclination, flange_back, r0, *stamps):
    """The contact table of a wheel/rail pair on :func:`railss.contact_geometry`'s default
    grid (-10 to 10 mm every 0.02 mm); cached, as the geometry takes a quarter of a second."""
    try:
        geometry = contact_geometry(wheel, rail, gauge=gauge, inclination=inclination,
                                    flange_back=flange_back, r0=r0)
    except ValueError as error:
        raise ValueError(f"geometry 'pair' ({wheel} on {rail}): {error}") from None
    return contact_table(geometry)
