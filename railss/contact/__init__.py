"""Wheel-rail contact from geometry: profiles, contact geometry, equivalent conicity, Hertz, Kalker.

The vehicle model takes its contact as numbers (``gamma``, ``c_g``, ``c_gpsi``, ``chi_*``:
docs/model.md); this package derives them from a wheel and a rail profile, a track gauge, a rail
inclination and a wheelset's flange-back distance, with the methods docs/contact.md describes.
One module per job, each importing only those listed before it:

- :mod:`.pair`: :data:`PAIR_DEFAULTS`, a read-only view of the wheel/rail pair's default
  settings (the ``contact.*`` keys of :data:`railss.defaults`; it imports nothing of the
  package);
- :mod:`.profiles`: :func:`wheel_profile`, :func:`rail_profile` (S1002, 60E1, 54E1, cones, a
  knife edge), :func:`read_profile_csv` (section 1);
- :mod:`.geometry`: :func:`contact_geometry`, rigid contact at the minimum vertical gap over a
  grid of lateral displacements, with two-point detection (a :class:`ContactGeometry`,
  section 2);
- :mod:`.conicity`: :func:`equivalent_conicity`, EN 15302's integration and its
  linear-regression method (an :class:`EquivalentConicity`, section 3);
- :mod:`.creep`: :func:`hertz_ellipse`, :func:`kalker_coefficients`, :func:`creep_coefficients`
  (section 4);
- :mod:`.parameters`: :func:`contact_parameters`, the vehicle keys for
  ``Vehicle.replace(**...)`` (section 5).

A leaf of railss: it imports only the utilities (railss._validate, railss._files,
railss.config), never the vehicle, the model or the stability analysis; the critical speed
versus amplitude is :func:`railss.critical_speed_amplitude` (railss.stability). Units: SI
throughout the API (m, N, Pa, rad); profile files are in millimetres, as profile measuring
devices write them (docs/contact.md section 1).
"""

from .pair import PAIR_DEFAULTS
from .profiles import (Profile, inclination_text, parse_inclination, profile_names, rail_profile,
                       read_profile_csv, wheel_profile)
from .geometry import ContactGeometry, contact_geometry
from .conicity import EquivalentConicity, equivalent_conicity
from .creep import creep_coefficients, hertz_ellipse, kalker_coefficients
from .parameters import contact_parameters

__all__ = ["Profile", "ContactGeometry", "EquivalentConicity", "wheel_profile", "rail_profile",
           "read_profile_csv", "profile_names", "parse_inclination", "inclination_text", "contact_geometry", "equivalent_conicity",
           "hertz_ellipse", "kalker_coefficients", "creep_coefficients", "contact_parameters",
           "PAIR_DEFAULTS"]

#: Names this package held before it became a leaf (issue 15), and where they are now.
_MOVED = {"critical_speed_amplitude": "railss.stability.critical_speed_amplitude (a stability "
                                      "analysis; also railss.critical_speed_amplitude)",
          "KALKER_TABLE": "railss.contact.creep.KALKER_TABLE",
          "contact_pair_settings": "railss.vehicle_from_dict, which derives a vehicle file's "
                                   "wheel/rail pair"}


def __getattr__(name):
    if name in _MOVED:  # a message only: contact imports nothing above it
        raise AttributeError(f"railss.contact.{name} has moved: use {_MOVED[name]}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
