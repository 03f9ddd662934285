"""Loading vehicles: presets and TOML files, and the ``[contact]`` derivation from profiles.

A vehicle file is TOML with the keys of :class:`railss.Vehicle` (railss.vehicle, which holds
the parameters and their checks). Its ``[contact]`` table may instead name a wheel/rail pair
(``wheel``, ``rail`` and the pair's settings): then the contact keys
:data:`railss.vehicle.CONTACT_DERIVED` are derived from the profiles on load by
:func:`railss.contact_parameters` (docs/contact.md section 5), and the pair is remembered in
:attr:`railss.Vehicle.contact_pair`. This module sits above both railss.vehicle and
railss.contact, so that neither of them knows the other (docs/architecture.md).
"""

import tomllib
from importlib import resources
from pathlib import Path

from . import _validate
from .contact import PAIR_DEFAULTS, contact_parameters, inclination_text
from .contact.profiles import profile_beside
from .contact.table import read_contact_table
from .vehicle import (CONTACT_DERIVED, PARAMETER_GROUPS, WHEEL_RAIL_GEOMETRIES, Vehicle,
                      VehicleError, wheel_rail_value)

__all__ = ["load_vehicle", "preset_names", "vehicle_from_dict"]


def preset_names():
    """Names of the built-in vehicles (``railss/presets/*.toml``)."""
    folder = resources.files("railss") / "presets"
    return sorted(p.name[:-5] for p in folder.iterdir() if p.name.endswith(".toml"))

def load_vehicle(name_or_path):
    """Load a built-in preset by name or a vehicle TOML file by path.

    Parameters
    ----------
    name_or_path : str or path-like or Vehicle
        A preset name (see :func:`preset_names`), a path to a ``.toml`` file, or a Vehicle
        (returned as is).

    Returns
    -------
    Vehicle

    Raises
    ------
    VehicleError
        Unknown preset (with the closest names), unreadable TOML, or invalid contents.
    """
    if isinstance(name_or_path, Vehicle):
        return name_or_path
    text = str(name_or_path)
    path = Path(text)
    folder = None  # a file's: its [contact] profile files lie beside it
    if path.suffix == ".toml" or path.exists():
        if not path.is_file():
            raise VehicleError(f"vehicle file {text!r} does not exist")
        source, raw, folder = str(path), path.read_bytes(), path.parent
    else:
        names = preset_names()
        if text not in names:
            raise VehicleError(f"unknown vehicle preset {text!r}{_validate.suggest(text, names)}"
                               f" (presets: {', '.join(names)}; or give a .toml file path)")
        source = f"preset {text!r}"
        raw = (resources.files("railss") / "presets" / f"{text}.toml").read_bytes()
    try:
        data = tomllib.loads(raw.decode("utf-8-sig"))  # editors may prepend a BOM
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as error:
        raise VehicleError(f"{source}: not valid TOML: {error}") from None
    data = _wheel_rail_geometry_file(data, source, path if path.is_file() else None)
    contact = data.get("contact")
    if folder is not None and isinstance(contact, dict):
        # a relative profile path is relative to the vehicle file, as a study file's vehicle
        # is to the study file (a built-in name is no path; absolute, so the pair's path
        # holds wherever the vehicle is written)
        beside = {key: profile_beside(contact[key], key, folder) for key in ("wheel", "rail")
                  if key in contact}
        data = {**data, "contact": {**contact, **beside}}
    return vehicle_from_dict(data, source=source)


def vehicle_from_dict(data, source="<dict>"):
    """Build a Vehicle from the nested dict of a vehicle file, deriving a named contact pair.

    Parameters
    ----------
    data : dict
        The vehicle file's tables (as :func:`tomllib.loads` reads them; not modified). When
        ``[contact]`` holds ``wheel`` and ``rail``, the contact keys are derived from that
        pair (docs/contact.md section 5); otherwise this is :meth:`railss.Vehicle.from_dict`.
    source : str
        Where the dict came from, for messages.

    Returns
    -------
    Vehicle
    """
    pair = None
    if isinstance(data, dict) and isinstance(data.get("contact"), dict) \
            and "wheel" in data["contact"]:
        pair = _pair_settings(data["contact"])
        data = _derive_contact(data, source)
    return Vehicle.from_dict(data, source=source, contact_pair=pair)


#: Keys a vehicle file's [contact] table may hold to name its wheel/rail pair.
_PAIR_KEYS = ("wheel", "rail", "inclination", "gauge", "flange_back", "amplitude",
                     "E", "nu")


def _pair_settings(contact):
    """The wheel/rail pair a vehicle file's ``[contact]`` table names, defaults filled in.

    Parameters
    ----------
    contact : mapping
        The ``[contact]`` table (its other keys are ignored).

    Returns
    -------
    dict
        ``wheel``, ``rail`` as given, and ``inclination`` [-] or ``"1:N"``, ``gauge`` [m],
        ``flange_back`` [m], ``amplitude`` [m], ``E`` [Pa], ``nu`` [-] (given, or the
        defaults, :data:`railss.contact.PAIR_DEFAULTS`): the :attr:`railss.Vehicle.contact_pair`.
    """
    return {"wheel": contact.get("wheel"), "rail": contact.get("rail"),
            **{key: contact.get(key, default) for key, default in PAIR_DEFAULTS.items()}}


#: What joins a derived key's note to the note the file had for it.
_FILE_NOTE = "; the file's note (for a value now derived) was: "


def _derive_contact(data, source):
    """Derive a vehicle file's contact keys from the wheel/rail pair its [contact] names.

    Called by :func:`vehicle_from_dict` when ``[contact]`` holds ``wheel`` and ``rail``
    (docs/contact.md section 5). The profile keys are taken out; the derived keys
    (``gamma`` into ``[wheelset]``, ``c_g``, ``chi_*`` and ``c_gpsi`` where the vehicle knows
    it into ``[contact]``) are put in, each with a note saying it was derived and from what
    (a note the file has for such a key follows it, as "the file's note ... was: ...").

    Parameters
    ----------
    data : dict
        The vehicle file's nested dict (not modified).
    source : str
        Where it came from, for messages.

    Returns
    -------
    dict
        A new nested dict for :meth:`railss.Vehicle.from_dict`, without the pair's keys.
    """
    data = {k: (dict(v) if isinstance(v, dict) else v) for k, v in data.items()}
    contact = data.get("contact", {})
    raw = {k: contact.pop(k) for k in _PAIR_KEYS if k in contact}
    missing = [k for k in ("wheel", "rail") if k not in raw]
    if missing:
        raise VehicleError(f"{source}: [contact] names profiles but lacks {', '.join(missing)}")
    wheelset = data.get("wheelset", {})
    if "r0" not in wheelset or "Q" not in contact:
        raise VehicleError(f"{source}: deriving the contact from profiles needs wheelset.r0 "
                           f"and contact.Q")
    for table, key, unit in (("wheelset", "r0", "m"), ("contact", "Q", "N")):
        try:  # named as the file names them (the derivation's messages say "wheel load Q")
            _validate.number((wheelset if table == "wheelset" else contact)[key],
                             f"[{table}] {key}", unit)
        except ValueError as error:
            raise VehicleError(f"{source}: {error}") from None
    known = {key for group in PARAMETER_GROUPS.values() for key in group}
    derive = [k for k in CONTACT_DERIVED if k in known]
    given = [k for k in derive if k in contact or k in wheelset]
    if given:
        raise VehicleError(f"{source}: {', '.join(given)} given and also derived from the "
                           f"[contact] profiles; remove one or the other")
    settings = _pair_settings(raw)
    try:
        keys = contact_parameters(settings["wheel"], settings["rail"], Q=contact["Q"],
                                  amplitude=settings["amplitude"], gauge=settings["gauge"],
                                  inclination=settings["inclination"],
                                  flange_back=settings["flange_back"], r0=wheelset["r0"],
                                  E=settings["E"], nu=settings["nu"])
    except (ValueError, TypeError) as error:
        raise VehicleError(f"{source}: [contact] {error}") from None
    origin = (f"derived (railss.contact) from {settings['wheel']} on {settings['rail']} at "
              f"{inclination_text(settings['inclination'])}, gauge "
              f"{settings['gauge'] * 1e3:g} mm, flange-back {settings['flange_back'] * 1e3:g} "
              f"mm, r0 {wheelset['r0']:g} m, Q {contact['Q']:g} N")
    what = {"gamma": f"EN 15302 equivalent conicity at {settings['amplitude'] * 1e3:g} mm",
            "c_g": "lateral gravitational stiffness from the contact-angle difference",
            "c_gpsi": "gravitational yaw stiffness -2 Q e delta_0",
            "chi_x": "Kalker C11 on the Hertz ellipse", "chi_y": "Kalker C22 on the Hertz "
            "ellipse", "chi_s": "Kalker C23 on the Hertz ellipse",
            "chi_z": "Kalker C33 on the Hertz ellipse"}
    notes = dict(data.get("notes", {}))
    for key in derive:
        (wheelset if key == "gamma" else contact)[key] = keys[key]
        # the derivation is the note; a note the file kept for the key (of a value given
        # before the pair was named, e.g. "Measured on ...") follows, marked as the file's;
        # an earlier derivation's note (a written file's) is replaced
        note = f"{what[key]}; {origin}, E {settings['E']:g} Pa, nu {settings['nu']:g}"
        old = notes.get(key)
        if old is not None and not isinstance(old, str):
            continue  # Vehicle refuses it, naming the key
        if old and "derived (railss.contact)" in old:  # a written file's: keep its tail
            old = old.partition(_FILE_NOTE)[2]
        if old and old.strip():
            note += _FILE_NOTE + old.strip()
        notes[key] = note
    data["wheelset"], data["contact"], data["notes"] = wheelset, contact, notes
    return data


def _wheel_rail_geometry_file(data, source, vehicle_path):
    """A vehicle file's ``[wheel_rail] geometry`` table file, found and checked on load.

    A path relative to the vehicle file is resolved against the file's folder (a preset's:
    railss/presets) and the table read (:func:`railss.contact.table.read_contact_table`), so
    that a missing or bad table is refused when the vehicle loads, naming the file; the
    resolved absolute path replaces the value, so that the vehicle finds it from any working
    directory and writes it back that way. Any other value is left to
    :class:`railss.Vehicle`'s checks.

    Parameters
    ----------
    data : dict
        The vehicle file's tables (not modified).
    source : str
        Where it came from, for messages.
    vehicle_path : Path or None
        The vehicle file; None for a preset.

    Returns
    -------
    dict
        ``data``, or a copy with the geometry path resolved.
    """
    table = data.get("wheel_rail") if isinstance(data, dict) else None
    geometry = table.get("geometry") if isinstance(table, dict) else None
    if not isinstance(geometry, str) or geometry.strip().lower() in WHEEL_RAIL_GEOMETRIES:
        return data
    try:
        geometry = wheel_rail_value("geometry", geometry)  # 'unifrom' is no missing file
    except ValueError as error:
        raise VehicleError(f"{source}: [wheel_rail] {error}") from None
    folder = (vehicle_path.parent if vehicle_path is not None
              else Path(str(resources.files("railss") / "presets")))
    path = Path(geometry).expanduser()
    path = (path if path.is_absolute() else folder / path).absolute()
    if not path.is_file():
        raise VehicleError(f"{source}: [wheel_rail] geometry: contact table file {geometry!r} "
                           f"not found (looked for {str(path)!r}; a relative path is taken "
                           f"from the vehicle file's folder)")
    try:
        read_contact_table(path)
    except ValueError as error:
        raise VehicleError(f"{source}: [wheel_rail] geometry: {error}") from None
    return {**data, "wheel_rail": {**table, "geometry": str(path)}}
