"""The wheel/rail pair's settings and their defaults, in one place.

:func:`railss.contact_geometry`, :func:`railss.contact_parameters` and a vehicle file's
``[contact]`` table (railss.vehicle_file) take their defaults from :data:`PAIR_DEFAULTS`
(docs/contact.md sections 2 and 5). The bottom of the contact package: it imports nothing.
"""

__all__ = ["PAIR_DEFAULTS"]

#: Defaults of a wheel/rail pair: rail ``inclination`` (a tangent [-], 1:40), track ``gauge``
#: [m] (14 mm below the rail tops), wheelset ``flange_back`` distance [m], ``amplitude`` of the
#: equivalent conicity and ``c_g`` [m], steel's Young's modulus ``E`` [Pa] and Poisson's ratio
#: ``nu`` [-].
PAIR_DEFAULTS = {"inclination": 1 / 40, "gauge": 1.435, "flange_back": 1.360,
                 "amplitude": 3e-3, "E": 210e9, "nu": 0.3}
