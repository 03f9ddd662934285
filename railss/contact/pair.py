"""The wheel/rail pair's settings and their defaults, read from :mod:`railss.config`.

:func:`railss.contact_geometry`, :func:`railss.contact_parameters`, the creep functions and a
vehicle file's ``[contact]`` table (railss.vehicle_file) take their defaults from the
``contact.*`` keys of :data:`railss.defaults` when they are called (docs/contact.md sections 2
and 5); :data:`PAIR_DEFAULTS` is a read-only view of the pair's keys. The bottom of the contact
package: it imports only railss.config.
"""

from collections.abc import Mapping

from ..config import defaults

__all__ = ["PAIR_DEFAULTS", "setting"]

#: The settings of a pair a vehicle file's ``[contact]`` table may give (``r0`` is the
#: vehicle's ``wheelset.r0`` there, not a pair setting).
_PAIR_KEYS = ("inclination", "gauge", "flange_back", "amplitude", "E", "nu")


def setting(name, value=None):
    """``value``, or ``railss.defaults["contact.<name>"]`` when it is None."""
    return defaults[f"contact.{name}"] if value is None else value


class _PairDefaults(Mapping):
    """A read-only view of the pair's defaults, read from :data:`railss.defaults` each time."""

    def __getitem__(self, key):
        if key not in _PAIR_KEYS:
            raise KeyError(key)
        return defaults[f"contact.{key}"]

    def __iter__(self):
        return iter(_PAIR_KEYS)

    def __len__(self):
        return len(_PAIR_KEYS)

    def __repr__(self):
        return f"PAIR_DEFAULTS({dict(self)!r})"


#: Defaults of a wheel/rail pair, a read-only view of ``railss.defaults["contact.<key>"]``:
#: rail ``inclination`` (a tangent [-], 1:40), track ``gauge`` [m] (14 mm below the rail tops),
#: wheelset ``flange_back`` distance [m], ``amplitude`` of the equivalent conicity and ``c_g``
#: [m], steel's Young's modulus ``E`` [Pa] and Poisson's ratio ``nu`` [-]. Change them with
#: ``railss.set_defaults("contact", ...)``.
PAIR_DEFAULTS = _PairDefaults()
