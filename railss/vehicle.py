"""Vehicle parameters: the immutable :class:`Vehicle`, its validation and TOML in and out.

A vehicle file is TOML with the attribute names of :class:`Vehicle` as keys, grouped in the
tables of :data:`PARAMETER_GROUPS`, plus ``name``, ``layout`` and a ``[notes]`` table that says
where each value came from (docs/model.md "Presets" for the built-in presets). The tables of
:data:`OPTIONAL_TABLES` and the keys ``c_gpsi``, ``k_yd`` may be left out: absent means "not
fitted" (:data:`OPTIONAL_PARAMETERS`), so a file written before those elements existed reads
the same. The optional ``[wheel_rail]`` table (:data:`WHEEL_RAIL_KEYS`) holds the settings of the
nonlinear wheel-rail forces (docs/nonlinear.md); it is not a set of model parameters but
is kept, checked, as :attr:`Vehicle.wheel_rail`.

Every numeric parameter is one row of :data:`PARAMETERS` (name, table, unit, valid range,
meaning, default). Everything else derives from that table: the fields of :class:`Vehicle`
and their validation, the TOML tables, :data:`PARAMETER_GROUPS`, :data:`PARAMETER_UNITS`,
:data:`OPTIONAL_TABLES`, :data:`OPTIONAL_PARAMETERS` and :func:`parameter_names`. **Adding a
parameter is adding one row** (and using it in the model; a required one also goes into every
preset file, which tests/vehicle_test.py checks).
"""

import dataclasses
import difflib
import math
import re
from collections.abc import Mapping
from pathlib import PurePath
from types import MappingProxyType

import tomli_w

from . import _files, _validate

__all__ = ["Vehicle", "VehicleError", "Parameter", "PARAMETERS", "parameter_names",
           "PARAMETER_GROUPS", "PARAMETER_UNITS", "LAYOUTS", "OPTIONAL_TABLES",
           "OPTIONAL_PARAMETERS", "CONTACT_DERIVED", "WHEEL_RAIL_KEYS", "WHEEL_RAIL_PARAMETERS",
           "CREEP_LAWS", "WHEEL_RAIL_GEOMETRIES", "wheel_rail_value"]


@dataclasses.dataclass(frozen=True)
class Parameter:
    """One numeric vehicle parameter: a row of :data:`PARAMETERS`.

    Parameters
    ----------
    name : str
        The attribute of :class:`Vehicle`, and the key in its vehicle file table.
    group : str
        The table of the vehicle file that holds it (:data:`PARAMETER_GROUPS`).
    unit : str
        Its SI unit, ``"-"`` for a ratio.
    valid : str
        The valid range as an interval: ``"(0, inf)"`` positive, ``"[0, inf)"`` not negative,
        ``"(-inf, inf)"`` any finite value, ``"(0, inf]"`` positive or +inf. Only a closed
        ``inf]`` admits an infinite value; nan is never valid.
    description : str
        What it is (the report's parameter table, the sensitivity tables).
    default : float, optional
        The value when the key is left out of the vehicle file, meaning "not fitted"
        (docs/model.md, "Yaw dampers, anti-roll bars, gravitational yaw stiffness"). None
        (the default): required.
    whole_table : bool
        The default holds only when the whole table is left out; a table that is given needs
        the key (a yaw damper needs its spacing and damping).
    hint : str
        Advice added to the message of a value out of range.
    """

    name: str
    group: str
    unit: str
    valid: str
    description: str
    default: "float | None" = None
    whole_table: bool = False
    hint: str = ""

    def __post_init__(self):
        # The bounds, parsed once from the interval notation of the table.
        low, high = (float(text) for text in self.valid[1:-1].split(","))
        if self.valid[0] not in "([" or self.valid[-1] not in ")]" or not low < high:
            raise ValueError(f"parameter {self.name}: bad range {self.valid!r}")
        object.__setattr__(self, "low", low)
        object.__setattr__(self, "high", high)

    @property
    def required(self):
        """True if a vehicle file must give it (no default)."""
        return self.default is None

    @property
    def positive(self):
        """True if the range is ``value > 0``."""
        return self.low == 0 and self.valid[0] == "("

    @property
    def may_be_infinite(self):
        """True if +inf is valid (``k_yd``: rigid yaw damper mountings)."""
        return self.high == math.inf and self.valid[-1] == "]"

    def contains(self, value):
        """True if the float ``value`` lies in the valid range (never for nan)."""
        above = value > self.low if self.valid[0] == "(" else value >= self.low
        below = value < self.high if self.valid[-1] == ")" else value <= self.high
        return above and below

    def check(self, value):
        """``value`` as a float in the valid range, else ValueError naming the parameter, its
        range, the value and its unit (numpy scalars are numbers; bools and strings are not).
        """
        value = _validate.number(value, self.name, self.unit, finite=not self.may_be_infinite)
        if self.contains(value):
            return value
        if self.positive and self.high == math.inf:
            rule = "be positive"
        elif (self.low, self.high, self.valid[0]) == (0, math.inf, "["):
            rule = "not be negative"
        else:
            rule = f"lie in {self.valid}"
        unit = f" {self.unit}" if self.unit != "-" and math.isfinite(value) else ""
        hint = f" ({self.hint})" if self.hint else ""
        raise ValueError(f"{self.name} must {rule}, got {_validate.show(value)}{unit}{hint}")


_POSITIVE, _NOT_NEGATIVE, _ANY = "(0, inf)", "[0, inf)", "(-inf, inf)"

#: The numeric parameters, one row each, in vehicle file order (rows of a table together).
PARAMETERS = (
    Parameter("m_c", "carbody", "kg", _POSITIVE, "carbody mass"),
    Parameter("I_cx", "carbody", "kg m^2", _POSITIVE, "carbody roll inertia"),
    Parameter("I_cz", "carbody", "kg m^2", _POSITIVE, "carbody yaw inertia"),

    Parameter("m_b", "bogie", "kg", _POSITIVE, "bogie frame mass"),
    Parameter("I_bx", "bogie", "kg m^2", _POSITIVE, "bogie roll inertia"),
    Parameter("I_bz", "bogie", "kg m^2", _POSITIVE, "bogie yaw inertia"),

    Parameter("m_w", "wheelset", "kg", _POSITIVE, "wheelset mass"),
    Parameter("I_wz", "wheelset", "kg m^2", _POSITIVE, "wheelset yaw inertia"),
    Parameter("r0", "wheelset", "m", _POSITIVE, "rolling radius"),
    Parameter("e", "wheelset", "m", _POSITIVE, "half the distance between the contact points"),
    Parameter("gamma", "wheelset", "-", _NOT_NEGATIVE, "effective conicity"),

    Parameter("k_sx", "secondary", "N/m", _NOT_NEGATIVE,
              "secondary longitudinal stiffness, per element"),
    Parameter("k_sy", "secondary", "N/m", _NOT_NEGATIVE,
              "secondary lateral stiffness, per element"),
    Parameter("k_sz", "secondary", "N/m", _NOT_NEGATIVE,
              "secondary vertical stiffness, per element"),
    Parameter("c_sx", "secondary", "N s/m", _NOT_NEGATIVE,
              "secondary longitudinal damping, per element"),
    Parameter("c_sy", "secondary", "N s/m", _NOT_NEGATIVE,
              "secondary lateral damping, per element"),
    Parameter("c_sz", "secondary", "N s/m", _NOT_NEGATIVE,
              "secondary vertical damping, per element"),
    Parameter("d_s", "secondary", "m", _NOT_NEGATIVE,
              "lateral half-spacing of the secondary elements"),

    Parameter("k_px", "primary", "N/m", _NOT_NEGATIVE,
              "primary longitudinal stiffness, per element"),
    Parameter("k_py", "primary", "N/m", _NOT_NEGATIVE, "primary lateral stiffness, per element"),
    Parameter("k_pz", "primary", "N/m", _NOT_NEGATIVE,
              "primary vertical stiffness, per element"),
    Parameter("c_px", "primary", "N s/m", _NOT_NEGATIVE,
              "primary longitudinal damping, per element"),
    Parameter("c_py", "primary", "N s/m", _NOT_NEGATIVE, "primary lateral damping, per element"),
    Parameter("c_pz", "primary", "N s/m", _NOT_NEGATIVE, "primary vertical damping, per element"),
    Parameter("d_p", "primary", "m", _NOT_NEGATIVE, "lateral half-spacing of the primary elements"),

    Parameter("l", "geometry", "m", _NOT_NEGATIVE, "half the distance between bogie centres"),
    Parameter("a", "geometry", "m", _NOT_NEGATIVE, "half wheelbase"),
    Parameter("h_cs", "geometry", "m", _ANY,
              "carbody centre of mass above the secondary suspension"),
    Parameter("h_sb", "geometry", "m", _ANY,
              "secondary suspension above the bogie centre of mass"),
    Parameter("h_bp", "geometry", "m", _ANY,
              "bogie centre of mass above the primary suspension"),

    Parameter("Q", "contact", "N", _POSITIVE, "wheel load"),
    Parameter("chi_x", "contact", "-", _POSITIVE, "longitudinal creep coefficient, f11 = chi_x Q"),
    Parameter("chi_y", "contact", "-", _POSITIVE, "lateral creep coefficient, f22 = chi_y Q"),
    Parameter("chi_s", "contact", "-", _NOT_NEGATIVE,
              "lateral/spin creep coefficient, f23 = chi_s Q r0"),
    Parameter("chi_z", "contact", "-", _NOT_NEGATIVE,
              "spin creep coefficient, f33 = chi_z Q r0^2"),
    Parameter("c_g", "contact", "N/m", _NOT_NEGATIVE,
              "lateral gravitational stiffness before spin reduction"),
    # Negative on real profiles (docs/model.md), so any sign.
    Parameter("c_gpsi", "contact", "N m/rad", _ANY, "gravitational yaw stiffness, per wheelset",
              default=0.0),

    # The optional elements of docs/model.md, "Yaw dampers, anti-roll bars, gravitational yaw
    # stiffness": a table left out of a vehicle file means the element is not fitted.
    Parameter("d_yd", "yaw_damper", "m", _NOT_NEGATIVE,
              "lateral half-spacing of the yaw dampers", default=0.0, whole_table=True),
    Parameter("c_yd", "yaw_damper", "N s/m", _NOT_NEGATIVE, "yaw damper damping, per element",
              default=0.0, whole_table=True),
    Parameter("k_yd", "yaw_damper", "N/m", "(0, inf]",
              "yaw damper end-mounting (series) stiffness, per element",
              default=math.inf, hint="leave it out, or inf, for rigid mountings"),

    Parameter("k_arb", "anti_roll_bar", "N m/rad", _NOT_NEGATIVE,
              "anti-roll bar torsional stiffness, per bogie", default=0.0, whole_table=True),
)

_BY_NAME = MappingProxyType({p.name: p for p in PARAMETERS})
_NUMERIC = tuple(_BY_NAME)

# -- views derived from PARAMETERS (read-only; other modules read them) --------------------
#: The numeric parameters grouped as in a vehicle file: ``{table: {name: (unit, meaning)}}``.
PARAMETER_GROUPS = MappingProxyType({
    group: MappingProxyType({p.name: (p.unit, p.description)
                             for p in PARAMETERS if p.group == group})
    for group in dict.fromkeys(p.group for p in PARAMETERS)})

#: Unit of every numeric parameter.
PARAMETER_UNITS = MappingProxyType({p.name: p.unit for p in PARAMETERS})

#: Keys that may be left out of a vehicle file, with the value that means "not fitted"
#: (docs/model.md, "Yaw dampers, anti-roll bars, ...").
OPTIONAL_PARAMETERS = MappingProxyType({p.name: p.default for p in PARAMETERS if not p.required})

#: Tables that a vehicle file may leave out: all their keys are optional.
OPTIONAL_TABLES = tuple(group for group, keys in PARAMETER_GROUPS.items()
                        if set(keys) <= set(OPTIONAL_PARAMETERS))
# Keys that may be left out of a table that is given.
_OPTIONAL_IN_TABLE = tuple(p.name for p in PARAMETERS if not p.required and not p.whole_table)

#: The model layouts: which bodies move (docs/model.md "Bodies"; docs/model.md).
LAYOUTS = ("vehicle", "bogie", "wheelset")

_TEXT_KEYS = ("name", "layout", "notes")

#: The keys derived from a vehicle file's wheel/rail pair (railss.vehicle_file, docs/contact.md
#: section 5), and the words that begin their notes.
CONTACT_DERIVED = ("gamma", "c_g", "c_gpsi", "chi_x", "chi_y", "chi_s", "chi_z")
_DERIVED_NOTE = "derived (railss.contact)"

# -- the [wheel_rail] table: settings of the nonlinear forces (docs/nonlinear.md) -------------
#: The creep saturation laws of docs/nonlinear.md.
CREEP_LAWS = ("johnson-vermeulen", "polach", "linear")
#: The named geometries of ``[wheel_rail] geometry``: ``delta_r = 2 gamma y`` and ``c_g``
#: (uniform), or the tables of the vehicle's ``[contact]`` pair; any other value is a contact
#: table file (railss.contact.table).
WHEEL_RAIL_GEOMETRIES = ("uniform", "pair")
#: The numeric keys of ``[wheel_rail]``, rows of the same schema as :data:`PARAMETERS` (but
#: not vehicle parameters: they change no linear model).
WHEEL_RAIL_PARAMETERS = (
    Parameter("friction", "wheel_rail", "-", "(0, 1]", "wheel-rail friction coefficient mu",
              hint="the friction coefficient mu, e.g. 0.3"),
    Parameter("flange_clearance", "wheel_rail", "m", "(0, inf]",
              "lateral displacement of the wheelset at which the flange spring begins "
              "(inf: no flange in reach)"),
    Parameter("flange_stiffness", "wheel_rail", "N/m", _NOT_NEGATIVE,
              "flange spring stiffness, the rail's lateral stiffness, per wheelset"),
)
#: The keys a vehicle file's ``[wheel_rail]`` table may hold, in file order.
WHEEL_RAIL_KEYS = ("friction", "creep_law", "geometry", "flange_clearance", "flange_stiffness")
_WHEEL_RAIL_NUMBERS = MappingProxyType({p.name: p for p in WHEEL_RAIL_PARAMETERS})
#: Plausibility limits that catch a unit mistake: a clearance above this is not in metres [m],
#: a rail's lateral stiffness below this is not in N/m (it is about 1e7 to 3e7 N/m).
_CLEARANCE_LIMIT, _STIFFNESS_FLOOR = 0.1, 1e4


def wheel_rail_value(key, value):
    """One ``[wheel_rail]`` value checked, in the form the force law uses.

    Parameters
    ----------
    key : str
        One of :data:`WHEEL_RAIL_KEYS` (an unknown one: ValueError with a did-you-mean).
    value : object
        ``friction`` a number in (0, 1] [-]; ``creep_law`` one of :data:`CREEP_LAWS` (any
        case, spaces or underscores for the hyphen); ``geometry`` ``"uniform"``, ``"pair"``
        or a contact table file path (a string with a file suffix, e.g. ``"table.csv"``; it
        is not opened here); ``flange_clearance`` [m] in (0, 0.1], or inf (no flange in reach);
        ``flange_stiffness``
        [N/m], 0 or at least 1e4.

    Returns
    -------
    float or str
        The number as a float, the law and the named geometry in lower case, a path without
        surrounding blanks.

    Raises
    ------
    ValueError
        One line naming the key and the value, with a unit hint or a did-you-mean.
    """
    if key not in WHEEL_RAIL_KEYS:
        raise ValueError(f"unknown [wheel_rail] key {key!r}" + _validate.suggest(str(key),
                         WHEEL_RAIL_KEYS) + f" (keys: {', '.join(WHEEL_RAIL_KEYS)})")
    if key == "creep_law":
        # "Johnson Vermeulen", "johnson_vermeulen": the one law
        law = re.sub(r"[\s_]+", "-", value.strip().lower()) if isinstance(value, str) else value
        if law not in CREEP_LAWS:
            raise ValueError(f"creep_law {_validate.show(value)} is not one of "
                             f"{', '.join(CREEP_LAWS)}"
                             + _validate.suggest(str(law), CREEP_LAWS))
        return law
    if key == "geometry":
        named = " or ".join(repr(g) for g in WHEEL_RAIL_GEOMETRIES)
        if not isinstance(value, str) or not value.strip():
            raise ValueError(f"geometry must be {named} or a contact table file path, got "
                             f"{_validate.show(value)}")
        text = value.strip()
        if text.lower() in WHEEL_RAIL_GEOMETRIES:
            return text.lower()
        if not PurePath(text).suffix:  # no file suffix: a misspelt name, not a table file
            raise ValueError(f"geometry {value!r} is not {named} or a contact table file "
                             f"path (with its suffix, e.g. table.csv)"
                             + _validate.suggest(text.lower(), WHEEL_RAIL_GEOMETRIES))
        return text
    number = _WHEEL_RAIL_NUMBERS[key].check(value)
    if key == "flange_clearance" and _CLEARANCE_LIMIT < number < math.inf:
        raise ValueError(f"flange_clearance = {number:g} m is not plausible (a wheelset's "
                         f"play to the flange is a few millimetres): give metres, e.g. 0.0091 "
                         f"for 9.1 mm")
    if key == "flange_stiffness" and 0 < number < _STIFFNESS_FLOOR:
        raise ValueError(f"flange_stiffness = {number:g} N/m is not plausible for a rail's "
                         f"lateral stiffness (about 1e7 to 3e7 N/m): give N/m, e.g. 1.46e7 "
                         f"for 14.6 MN/m")
    return number


def _wheel_rail_table(table):
    """A ``[wheel_rail]`` mapping checked key by key (an error names the key)."""
    if not isinstance(table, Mapping):
        raise ValueError(f"[wheel_rail] must be a table of settings ({', '.join(WHEEL_RAIL_KEYS)}"
                         f"), got {_validate.show(table)}")
    checked = {}
    for key, value in table.items():
        if key not in WHEEL_RAIL_KEYS:
            raise ValueError(f"unknown key 'wheel_rail.{key}'"
                             + _validate.suggest(str(key), WHEEL_RAIL_KEYS)
                             + f" (keys: {', '.join(WHEEL_RAIL_KEYS)})")
        try:
            checked[key] = wheel_rail_value(key, value)
        except ValueError as error:
            raise ValueError(f"[wheel_rail] {error}") from None
    return {key: checked[key] for key in WHEEL_RAIL_KEYS if key in checked}


class VehicleError(ValueError):
    """A vehicle's parameters or file are invalid; the message names the key and the source."""


def _parameter_dataclass(cls):
    """``cls`` made a frozen dataclass whose fields come from :data:`PARAMETERS`.

    Positional order: ``name``, ``layout``, the required parameters, ``notes``, the optional
    parameters with their "not fitted" defaults, ``contact_pair`` (as before the table).
    ``make_dataclass`` is the dataclasses way to build fields from data; written out, each
    parameter would be a second row to keep in step with the table.
    """
    fields = [("name", str), ("layout", str)]
    fields += [(p.name, float) for p in PARAMETERS if p.required]
    fields += [("notes", "MappingProxyType[str, str]",
                dataclasses.field(default_factory=dict, hash=False))]
    fields += [(p.name, float, dataclasses.field(default=p.default))
               for p in PARAMETERS if not p.required]
    # The wheel/rail pair the contact keys were derived from (railss.vehicle_file), or empty;
    # like notes, not part of the vehicle's value.
    fields += [("contact_pair", "MappingProxyType[str, object]",
                dataclasses.field(default_factory=dict, compare=False, hash=False))]
    # The [wheel_rail] settings of the nonlinear forces as given, or empty; not part of the
    # vehicle's value either (no linear model depends on them).
    fields += [("wheel_rail", "MappingProxyType[str, object]",
                dataclasses.field(default_factory=dict, compare=False, hash=False))]
    namespace = {k: v for k, v in vars(cls).items() if k not in ("__dict__", "__weakref__")}
    return dataclasses.make_dataclass(cls.__name__, fields, namespace=namespace, frozen=True)


@_parameter_dataclass
class Vehicle:
    """A railway vehicle's parameters for the lateral model (SI units).

    Every numeric attribute is a row of :data:`PARAMETERS` (its unit, range and meaning),
    which also makes the dataclass fields (``_parameter_dataclass``); "per element"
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
    wheel_rail : mapping, optional
        The settings of the nonlinear wheel-rail forces that a vehicle file's ``[wheel_rail]``
        gives, only those given (:data:`WHEEL_RAIL_KEYS`, checked by
        :func:`wheel_rail_value`); empty when it has none. Read-only, not part of equality;
        :func:`railss.nonlinear_settings.wheel_rail_settings` merges it with keywords and
        defaults.
    m_c, I_cx, ... : float
        The numeric parameters of :data:`PARAMETERS`, in their units and valid ranges, all
        required but those of :data:`OPTIONAL_PARAMETERS`. ``k_yd`` may be ``inf`` (rigid
        mountings); ``c_gpsi`` may be negative (it is on real profiles); a finite ``k_yd``
        needs ``c_yd > 0``.
    """

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name:
            raise VehicleError(f"vehicle name must be a non-empty string, got {self.name!r}")
        source = f"vehicle {self.name!r}"
        if self.layout not in LAYOUTS:
            raise VehicleError(f"{source}: layout {self.layout!r} is not one of {LAYOUTS}"
                               + _validate.suggest(str(self.layout), LAYOUTS))
        for parameter in PARAMETERS:
            try:
                value = parameter.check(getattr(self, parameter.name))
            except ValueError as error:
                raise VehicleError(f"{source}: {error}") from None
            object.__setattr__(self, parameter.name, value)
        if self.c_yd == 0 and math.isfinite(self.k_yd):
            raise VehicleError(f"{source}: yaw damper with k_yd = {self.k_yd!r} N/m but no "
                               f"damping (c_yd = 0): give c_yd > 0, or leave k_yd out (no yaw "
                               f"damper)")
        notes = dict(self.notes or {})
        for key, text in notes.items():
            if key != "general" and key not in _NUMERIC + WHEEL_RAIL_KEYS:
                raise VehicleError(f"{source}: note for unknown parameter {key!r}"
                                   + _validate.suggest(key, _NUMERIC + WHEEL_RAIL_KEYS
                                                       + ("general",)))
            if not isinstance(text, str):
                raise VehicleError(f"{source}: note for {key} must be a string, got {text!r}")
        object.__setattr__(self, "notes", MappingProxyType(notes))
        object.__setattr__(self, "contact_pair", MappingProxyType(dict(self.contact_pair or {})))
        try:
            wheel_rail = _wheel_rail_table(self.wheel_rail or {})
        except ValueError as error:
            raise VehicleError(f"{source}: {error}") from None
        if wheel_rail.get("geometry") == "pair" and not self.contact_pair:
            raise VehicleError(f"{source}: [wheel_rail] geometry = 'pair' needs the vehicle's "
                               f"wheel/rail pair (a [contact] table naming wheel and rail), "
                               f"and it has none: give 'uniform' or a contact table file")
        object.__setattr__(self, "wheel_rail", MappingProxyType(wheel_rail))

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
        their derivation): the values no longer come from the profiles. With it goes a
        :attr:`wheel_rail` ``geometry = "pair"`` (unless ``wheel_rail`` is given too): the
        pair's tables no longer match the changed keys, so the nonlinear forces fall back to
        the uniform geometry of the vehicle's ``gamma`` and ``c_g``.
        """
        valid = _NUMERIC + _TEXT_KEYS + ("wheel_rail",)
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
            if "wheel_rail" not in changes and self.wheel_rail.get("geometry") == "pair":
                changes["wheel_rail"] = {k: v for k, v in self.wheel_rail.items()
                                         if k != "geometry"}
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
        if self.wheel_rail:
            data["wheel_rail"] = dict(self.wheel_rail)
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
            elif key in _TEXT_KEYS or key == "wheel_rail":
                values[key] = item
            else:
                unknown.append((key, key))
        if unknown:
            where, key = unknown[0]
            valid = (_NUMERIC + _TEXT_KEYS + tuple(PARAMETER_GROUPS) + ("wheel_rail",)
                     + WHEEL_RAIL_KEYS)
            hint = _validate.suggest(key, valid)
            close = difflib.get_close_matches(key, _NUMERIC + WHEEL_RAIL_KEYS, n=1, cutoff=0.6)
            home = (f" (in table [{_BY_NAME[close[0]].group}])" if close and close[0] in _BY_NAME
                    else " (in table [wheel_rail])" if close else "")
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


def parameter_names(parameter):
    """The numeric parameter name(s) as a tuple; an unknown name is a VehicleError with a
    suggestion. ``parameter`` is a name (``"gamma"``) or a sequence of names set together.
    """
    names = (parameter,) if isinstance(parameter, str) else tuple(parameter)
    if not names:
        raise ValueError("give at least one parameter name")
    for name in names:
        if name not in _BY_NAME:
            raise VehicleError(f"unknown numeric parameter {name!r}"
                               + _validate.suggest(str(name), _NUMERIC)
                               + f" (parameters: {', '.join(_NUMERIC)})")
    return names


#: Loading moved to railss.vehicle_file (issue 15): this layer holds parameters and knows no
#: contact mechanics, so it cannot import the loader; asking here says where it went.
_MOVED = ("load_vehicle", "preset_names")


def __getattr__(name):
    if name in _MOVED:
        raise AttributeError(f"railss.vehicle.{name} has moved: use railss.vehicle_file.{name} "
                             f"(or railss.{name})")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
