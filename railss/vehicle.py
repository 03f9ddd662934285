"""Vehicle parameters: the immutable :class:`Vehicle`, its validation and TOML in and out.

A vehicle file is TOML with the attribute names of :class:`Vehicle` as keys, grouped in the
tables of :data:`PARAMETER_GROUPS`, plus ``name``, ``layout`` and a ``[notes]`` table that says
where each value came from (docs/model.md "Presets" for the built-in presets). The tables of
:data:`OPTIONAL_TABLES` and the keys ``c_gpsi``, ``k_yd`` may be left out: absent means "not
fitted" (:data:`OPTIONAL_PARAMETERS`), so a file written before those elements existed reads
the same.
"""

import dataclasses
import difflib
import math
from types import MappingProxyType

import tomli_w

from . import _files, _validate

__all__ = ["Vehicle", "VehicleError", "parameter_names",
           "PARAMETER_GROUPS", "PARAMETER_UNITS", "LAYOUTS", "OPTIONAL_TABLES",
           "OPTIONAL_PARAMETERS", "CONTACT_DERIVED"]

#: The numeric parameters, grouped as in a vehicle file, each with its unit and meaning.
PARAMETER_GROUPS = {
    "carbody": {
        "m_c": ("kg", "carbody mass"),
        "I_cx": ("kg m^2", "carbody roll inertia"),
        "I_cz": ("kg m^2", "carbody yaw inertia"),
    },
    "bogie": {
        "m_b": ("kg", "bogie frame mass"),
        "I_bx": ("kg m^2", "bogie roll inertia"),
        "I_bz": ("kg m^2", "bogie yaw inertia"),
    },
    "wheelset": {
        "m_w": ("kg", "wheelset mass"),
        "I_wz": ("kg m^2", "wheelset yaw inertia"),
        "r0": ("m", "rolling radius"),
        "e": ("m", "half the distance between the contact points"),
        "gamma": ("-", "effective conicity"),
    },
    "secondary": {
        "k_sx": ("N/m", "secondary longitudinal stiffness, per element"),
        "k_sy": ("N/m", "secondary lateral stiffness, per element"),
        "k_sz": ("N/m", "secondary vertical stiffness, per element"),
        "c_sx": ("N s/m", "secondary longitudinal damping, per element"),
        "c_sy": ("N s/m", "secondary lateral damping, per element"),
        "c_sz": ("N s/m", "secondary vertical damping, per element"),
        "d_s": ("m", "lateral half-spacing of the secondary elements"),
    },
    "primary": {
        "k_px": ("N/m", "primary longitudinal stiffness, per element"),
        "k_py": ("N/m", "primary lateral stiffness, per element"),
        "k_pz": ("N/m", "primary vertical stiffness, per element"),
        "c_px": ("N s/m", "primary longitudinal damping, per element"),
        "c_py": ("N s/m", "primary lateral damping, per element"),
        "c_pz": ("N s/m", "primary vertical damping, per element"),
        "d_p": ("m", "lateral half-spacing of the primary elements"),
    },
    "geometry": {
        "l": ("m", "half the distance between bogie centres"),
        "a": ("m", "half wheelbase"),
        "h_cs": ("m", "carbody centre of mass above the secondary suspension"),
        "h_sb": ("m", "secondary suspension above the bogie centre of mass"),
        "h_bp": ("m", "bogie centre of mass above the primary suspension"),
    },
    "contact": {
        "Q": ("N", "wheel load"),
        "chi_x": ("-", "longitudinal creep coefficient, f11 = chi_x Q"),
        "chi_y": ("-", "lateral creep coefficient, f22 = chi_y Q"),
        "chi_s": ("-", "lateral/spin creep coefficient, f23 = chi_s Q r0"),
        "chi_z": ("-", "spin creep coefficient, f33 = chi_z Q r0^2"),
        "c_g": ("N/m", "lateral gravitational stiffness before spin reduction"),
        "c_gpsi": ("N m/rad", "gravitational yaw stiffness, per wheelset"),
    },
    # The optional elements of docs/model.md, "Yaw dampers, anti-roll bars, gravitational yaw
    # stiffness": a table left out of a vehicle file means the element is not fitted.
    "yaw_damper": {
        "d_yd": ("m", "lateral half-spacing of the yaw dampers"),
        "c_yd": ("N s/m", "yaw damper damping, per element"),
        "k_yd": ("N/m", "yaw damper end-mounting (series) stiffness, per element"),
    },
    "anti_roll_bar": {
        "k_arb": ("N m/rad", "anti-roll bar torsional stiffness, per bogie"),
    },
}

#: Tables that a vehicle file may leave out, and keys that may be left out of their table:
#: the value that means "not fitted" (docs/model.md, "Yaw dampers, anti-roll bars, ...").
OPTIONAL_TABLES = ("yaw_damper", "anti_roll_bar")
OPTIONAL_PARAMETERS = MappingProxyType({"c_gpsi": 0.0, "d_yd": 0.0, "c_yd": 0.0,
                                        "k_yd": math.inf, "k_arb": 0.0})
_OPTIONAL_IN_TABLE = ("c_gpsi", "k_yd")

#: Unit of every numeric parameter.
PARAMETER_UNITS = MappingProxyType(
    {key: unit for group in PARAMETER_GROUPS.values() for key, (unit, _) in group.items()})

#: The model layouts: which bodies move (docs/model.md "Bodies"; docs/model.md).
LAYOUTS = ("vehicle", "bogie", "wheelset")

_NUMERIC = tuple(PARAMETER_UNITS)
_POSITIVE = ("m_c", "I_cx", "I_cz", "m_b", "I_bx", "I_bz", "m_w", "I_wz", "r0", "e", "Q",
             "chi_x", "chi_y")
_NON_NEGATIVE = tuple(k for k in _NUMERIC if k[:2] in ("k_", "c_") and k != "c_gpsi") + (
    "gamma", "chi_s", "chi_z", "d_s", "d_p", "l", "a", "d_yd")
#: May be +inf: the yaw damper's series stiffness (rigid mountings, a pure damper).
_MAY_BE_INFINITE = ("k_yd",)
_TEXT_KEYS = ("name", "layout", "notes")
#: The keys derived from a vehicle file's wheel/rail pair (railss.vehicle_file, docs/contact.md
#: section 5), and the words that begin their notes.
CONTACT_DERIVED = ("gamma", "c_g", "c_gpsi", "chi_x", "chi_y", "chi_s", "chi_z")
_DERIVED_NOTE = "derived (railss.contact)"


class VehicleError(ValueError):
    """A vehicle's parameters or file are invalid; the message names the key and the source."""


@dataclasses.dataclass(frozen=True)
class Vehicle:
    """A railway vehicle's parameters for the lateral model (SI units).

    Every numeric attribute is listed with its unit in :data:`PARAMETER_GROUPS`; "per element"
    is one of the two identical left/right spring-damper elements at each suspension location
    (docs/model.md "Suspension"). Instances are immutable and validated on creation; use
    :meth:`replace` for a changed copy.

    The optional elements (yaw dampers, anti-roll bars, gravitational yaw stiffness,
    docs/model.md) default to :data:`OPTIONAL_PARAMETERS`, "not fitted".

    Parameters
    ----------
    name : str
        A short name, e.g. ``"seed"``.
    layout : {"vehicle", "bogie", "wheelset"}
        Which bodies the model moves: the whole coach (17 DOF), bogie 1 with its two wheelsets
        under a fixed carbody (7 DOF), or wheelset 1 in a fixed bogie frame (2 DOF).
    notes : mapping of str to str
        Where values came from, keyed by parameter name (``"general"`` for the vehicle).
    contact_pair : mapping, optional
        The wheel/rail pair of a vehicle file's ``[contact]`` (``wheel``, ``rail``,
        ``inclination``, ``gauge`` [m], ``flange_back`` [m], ``amplitude`` [m], ``E`` [Pa],
        ``nu`` [-]) that the contact keys :data:`CONTACT_DERIVED` were derived from on load
        (docs/contact.md section 5); empty when they were given as numbers. Read-only, not
        part of equality; :meth:`replace` drops it when it changes a derived key or an input
        of the derivation (``Q``, ``r0``).
    m_c, I_cx, ... : float
        The numeric parameters of :data:`PARAMETER_GROUPS`, all required but those of
        :data:`OPTIONAL_PARAMETERS`. ``k_yd`` may be ``inf`` (rigid mountings); ``c_gpsi``
        may be negative (it is on real profiles); a finite ``k_yd`` needs ``c_yd > 0``.
    """

    name: str
    layout: str
    # [carbody]  (units and meanings: PARAMETER_GROUPS)
    m_c: float
    I_cx: float
    I_cz: float
    # [bogie]  (units and meanings: PARAMETER_GROUPS)
    m_b: float
    I_bx: float
    I_bz: float
    # [wheelset]  (units and meanings: PARAMETER_GROUPS)
    m_w: float
    I_wz: float
    r0: float
    e: float
    gamma: float
    # [secondary]  (units and meanings: PARAMETER_GROUPS)
    k_sx: float
    k_sy: float
    k_sz: float
    c_sx: float
    c_sy: float
    c_sz: float
    d_s: float
    # [primary]  (units and meanings: PARAMETER_GROUPS)
    k_px: float
    k_py: float
    k_pz: float
    c_px: float
    c_py: float
    c_pz: float
    d_p: float
    # [geometry]  (units and meanings: PARAMETER_GROUPS)
    l: float
    a: float
    h_cs: float
    h_sb: float
    h_bp: float
    # [contact]  (units and meanings: PARAMETER_GROUPS)
    Q: float
    chi_x: float
    chi_y: float
    chi_s: float
    chi_z: float
    c_g: float
    notes: "MappingProxyType[str, str]" = dataclasses.field(
        default_factory=dict, hash=False)
    # Optional elements, default not fitted (after notes: positional use stays valid).
    c_gpsi: float = OPTIONAL_PARAMETERS["c_gpsi"]  # [contact]
    d_yd: float = OPTIONAL_PARAMETERS["d_yd"]  # [yaw_damper]
    c_yd: float = OPTIONAL_PARAMETERS["c_yd"]
    k_yd: float = OPTIONAL_PARAMETERS["k_yd"]
    k_arb: float = OPTIONAL_PARAMETERS["k_arb"]  # [anti_roll_bar]
    # The wheel/rail pair the contact keys were derived from (railss.contact), or empty;
    # like notes, not part of the vehicle's value.
    contact_pair: "MappingProxyType[str, object]" = dataclasses.field(
        default_factory=dict, compare=False, hash=False)

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise VehicleError(f"vehicle name must be a non-empty string, got {self.name!r}")
        source = f"vehicle {self.name!r}"
        if self.layout not in LAYOUTS:
            raise VehicleError(f"{source}: layout {self.layout!r} is not one of {LAYOUTS}"
                               + _validate.suggest(str(self.layout), LAYOUTS))
        for key in _NUMERIC:
            try:  # numpy scalars are numbers too; bools, strings and 10**400 are not
                value = _validate.number(getattr(self, key), key, PARAMETER_UNITS[key],
                                         finite=key not in _MAY_BE_INFINITE)
            except ValueError as error:
                raise VehicleError(f"{source}: {error}") from None
            if math.isnan(value) or value == -math.inf:  # k_yd: +inf (rigid) only
                raise VehicleError(f"{source}: {key} must be positive (inf: rigid), got "
                                   f"{value!r}")
            if key in _POSITIVE and value <= 0:
                raise VehicleError(f"{source}: {key} must be positive, got {value!r}")
            if key in _NON_NEGATIVE and value < 0:
                raise VehicleError(f"{source}: {key} must not be negative, got {value!r}")
            object.__setattr__(self, key, value)
        if self.k_yd <= 0:
            raise VehicleError(f"{source}: k_yd must be positive, got {self.k_yd!r} (leave it "
                               f"out, or inf, for rigid mountings)")
        if self.c_yd == 0 and math.isfinite(self.k_yd):
            raise VehicleError(f"{source}: yaw damper with k_yd = {self.k_yd!r} N/m but no "
                               f"damping (c_yd = 0): give c_yd > 0, or leave k_yd out (no yaw "
                               f"damper)")
        notes = dict(self.notes or {})
        for key, text in notes.items():
            if key != "general" and key not in _NUMERIC:
                raise VehicleError(f"{source}: note for unknown parameter {key!r}"
                                   + _validate.suggest(key, _NUMERIC + ("general",)))
            if not isinstance(text, str):
                raise VehicleError(f"{source}: note for {key} must be a string, got {text!r}")
        object.__setattr__(self, "notes", MappingProxyType(notes))
        object.__setattr__(self, "contact_pair", MappingProxyType(dict(self.contact_pair or {})))

    # -- derived contact coefficients (docs/model.md "Wheel-rail forces")
    # --------------------------------
    @property
    def f11(self):
        """Longitudinal creep coefficient ``chi_x Q`` [N]."""
        return self.chi_x * self.Q

    @property
    def f22(self):
        """Lateral creep coefficient ``chi_y Q`` [N]."""
        return self.chi_y * self.Q

    @property
    def f23(self):
        """Lateral/spin creep coefficient ``chi_s Q r0`` [N m]."""
        return self.chi_s * self.Q * self.r0

    @property
    def f33(self):
        """Spin creep coefficient ``chi_z Q r0^2`` [N m^2]."""
        return self.chi_z * self.Q * self.r0 ** 2

    @property
    def k_gy(self):
        """Lateral gravitational stiffness less its spin reduction, ``c_g (1 - chi_s)`` [N/m]."""
        return self.c_g * (1.0 - self.chi_s)

    # -- copies and I/O -------------------------------------------------------------------
    def parameters(self):
        """The numeric parameters as a dict ``{name: value}`` in file order."""
        return {key: getattr(self, key) for key in _NUMERIC}

    def replace(self, **changes):
        """Return a new, validated Vehicle with some attributes changed.

        An unknown name raises :class:`VehicleError` naming it and the closest valid names.
        Changing a derived contact key (:data:`CONTACT_DERIVED`) or ``Q`` or ``r0`` of a
        vehicle with a :attr:`contact_pair` drops the pair (and the changed keys' notes of
        their derivation): the values no longer come from the profiles.
        """
        valid = _NUMERIC + _TEXT_KEYS
        for key in changes:
            if key not in valid:
                raise VehicleError(f"vehicle {self.name!r}: unknown parameter {key!r}"
                                   + _validate.suggest(key, valid))
        touched = set(changes) & set(CONTACT_DERIVED + ("Q", "r0"))
        if self.contact_pair and touched:
            notes = dict(changes.get("notes", self.notes))
            for key in touched & set(CONTACT_DERIVED):
                if "notes" not in changes and _DERIVED_NOTE in notes.get(key, ""):
                    del notes[key]
            changes = {**changes, "notes": notes, "contact_pair": {}}
        return dataclasses.replace(self, **changes)

    def to_dict(self):
        """The vehicle as the nested dict of its TOML file.

        With a :attr:`contact_pair`, ``[contact]`` names the pair instead of holding the
        derived keys, so that the file re-derives the same numbers on load.
        """
        data = {"name": self.name, "layout": self.layout}
        derived = CONTACT_DERIVED if self.contact_pair else ()
        for group, keys in PARAMETER_GROUPS.items():
            table = {key: getattr(self, key) for key in keys if key not in derived}
            unfitted = {k for k, value in table.items() if value == OPTIONAL_PARAMETERS.get(k)}
            if group in OPTIONAL_TABLES and unfitted == set(table):
                continue  # not fitted: the file of a vehicle without it stays as it was
            data[group] = {key: value for key, value in table.items()
                           if not (key in _OPTIONAL_IN_TABLE and key in unfitted)}
        if self.contact_pair:
            data["contact"].update(self.contact_pair)
        if self.notes:
            data["notes"] = dict(self.notes)
        return data

    def to_toml(self, path):
        """Write the vehicle to a TOML file that :func:`load_vehicle` reads back equal.

        Refuses to overwrite an existing file (nothing is lost); remove it first.
        """
        return _files.write_bytes(path, tomli_w.dumps(self.to_dict()).encode("utf-8"),
                                  overwrite=False)

    @classmethod
    def from_dict(cls, data, source="<dict>", contact_pair=None):
        """Build a Vehicle from the nested dict of a vehicle file, checking every key.

        The dict holds numbers only; a ``[contact]`` that names a wheel/rail pair is derived
        first by :func:`railss.vehicle_from_dict` (which passes the pair as
        ``contact_pair``, the :attr:`contact_pair` of the result).
        """
        if not isinstance(data, dict):
            raise VehicleError(f"{source}: expected a table, got {type(data).__name__}")
        if isinstance(data.get("contact"), dict) and "wheel" in data["contact"]:
            raise VehicleError(f"{source}: [contact] names a wheel/rail pair, whose keys are "
                               f"derived from the profiles: read it with "
                               f"railss.vehicle_from_dict or railss.load_vehicle")
        values, unknown = {}, []
        for key, item in data.items():
            if key in PARAMETER_GROUPS:
                if not isinstance(item, dict):
                    raise VehicleError(f"{source}: [{key}] must be a table of parameters")
                for sub, value in item.items():
                    if sub in PARAMETER_GROUPS[key]:
                        values[sub] = value
                    else:
                        unknown.append((f"{key}.{sub}", sub))
            elif key in _TEXT_KEYS:
                values[key] = item
            else:
                unknown.append((key, key))
        if unknown:
            where, key = unknown[0]
            valid = _NUMERIC + _TEXT_KEYS + tuple(PARAMETER_GROUPS)
            hint = _validate.suggest(key, valid)
            home = _group_of(difflib.get_close_matches(key, _NUMERIC, n=1, cutoff=0.6))
            raise VehicleError(f"{source}: unknown key {where!r}{hint}{home}")
        missing = [f"{group}.{key}" for group, keys in PARAMETER_GROUPS.items()
                   if group not in OPTIONAL_TABLES or group in data
                   for key in keys if key not in values and key not in _OPTIONAL_IN_TABLE]
        missing += [key for key in ("name", "layout") if key not in values]
        if missing:
            optional = sorted({m.split(".")[0] for m in missing} & set(OPTIONAL_TABLES))
            hint = "".join(
                f" ([{group}] is optional, but when given needs "
                f"{', '.join(k for k in PARAMETER_GROUPS[group] if k not in _OPTIONAL_IN_TABLE)})"
                for group in optional)
            raise VehicleError(f"{source}: missing key(s): {', '.join(missing)}{hint}")
        try:
            return cls(**values, contact_pair=contact_pair or {})
        except VehicleError as error:
            raise VehicleError(f"{source}: {error}") from None


def _group_of(matches):
    for group, keys in PARAMETER_GROUPS.items():
        if matches and matches[0] in keys:
            return f" (in table [{group}])"
    return ""


def parameter_names(parameter):
    """The numeric parameter name(s) as a tuple; an unknown name is a VehicleError with a
    suggestion. ``parameter`` is a name (``"gamma"``) or a sequence of names set together.
    """
    names = (parameter,) if isinstance(parameter, str) else tuple(parameter)
    if not names:
        raise ValueError("give at least one parameter name")
    for name in names:
        if name not in PARAMETER_UNITS:
            raise VehicleError(f"unknown numeric parameter {name!r}"
                               + _validate.suggest(str(name), tuple(PARAMETER_UNITS))
                               + f" (parameters: {', '.join(PARAMETER_UNITS)})")
    return names
