"""Nonlinear hunting: where a disturbed vehicle hunts below its linear critical speed.

Modules, each importing only those above it (docs/nonlinear.md, docs/limit_cycles.md):

:mod:`railss.hunting.ramp`
    The ramp-down test (:func:`ramp_down`, :class:`RampDown`): from a large cycle above the
    linear critical speed, the speed falls slowly until the hunting stops.
:mod:`railss.hunting.cycles`
    The limit cycles (:func:`limit_cycles`, :class:`LimitCycles`): periodic solutions by
    shooting, continued in speed from the Hopf crossings, with their Floquet stability.
:mod:`railss.hunting.critical`
    The nonlinear critical speed (:func:`nonlinear_critical_speed`,
    :class:`NonlinearCriticalSpeed`): the lowest speed of a stable cycle, by continuation or
    by the ramp-down.
"""

from .critical import NonlinearCriticalSpeed, hunting_cycle, nonlinear_critical_speed
from .cycles import LimitCycles, limit_cycles
from .ramp import RampDown, ramp_down

__all__ = ["LimitCycles", "NonlinearCriticalSpeed", "RampDown", "hunting_cycle",
           "limit_cycles", "nonlinear_critical_speed", "ramp_down"]
