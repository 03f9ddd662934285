"""Nonlinear hunting: where a disturbed vehicle hunts below its linear critical speed.

Modules, each importing only those above it (docs/nonlinear.md):

:mod:`railss.hunting.ramp`
    The ramp-down test (:func:`ramp_down`, :class:`RampDown`): from a large cycle above the
    linear critical speed, the speed falls slowly until the hunting stops.
"""

from .ramp import RampDown, ramp_down

__all__ = ["RampDown", "ramp_down"]
