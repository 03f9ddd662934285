"""Stability: poles over speed, pole loci, modes and the linear critical speed (docs/model.md
"Track input and stability"; docs/stability.md).

The poles at speed ``v`` are the eigenvalues of ``A(v) = A_0 + A_1 / v``, evaluated for many
speeds in one batched eigenvalue solve. A pole is unstable when ``Re s > RTOL |s|`` and neutral
(left out of every test) when it is within that band of the imaginary axis or smaller than a
floor at the origin: rounding must not make an undamped or a rigid-body mode a crossing
(:mod:`railss.stability.spectrum` explains the test).

The modules, each importing only those before it:

- :mod:`~railss.stability.spectrum`: ``RTOL``, ``FLOOR``, :func:`poles`, :func:`growth_rate`,
  :func:`is_stable`, :func:`damping_ratio` and the neutral-pole test;
- :mod:`~railss.stability.labels`: the mode-labelling rule (docs/stability.md, "The labelling
  rule"), :class:`ModeTable` and :func:`modes`;
- :mod:`~railss.stability.crossings`: the exact crossings of the imaginary axis (bialternate
  and determinant pencils), :class:`CrossingTable`, :func:`hopf_crossings` and the one Newton
  refiner;
- :mod:`~railss.stability.critical`: :class:`CriticalSpeed`, :func:`critical_speed` (exact or
  grid);
- :mod:`~railss.stability.locus`: branch tracking by eigenvector overlap, :class:`PoleLocus`,
  :func:`pole_locus`;
- :mod:`~railss.stability.parametric`: :class:`CriticalSpeedSweep`,
  :func:`critical_speed_sweep`, :class:`AmplitudeSweep`, :func:`critical_speed_amplitude`,
  :class:`StabilityMap`, :func:`stability_map`, :func:`solve_parameter`,
  :class:`SensitivityTable`, :func:`sensitivity`.

Every result is a frozen dataclass with its context as attributes, ``to_pandas()`` (a new
DataFrame with that context as constant columns, no ``DataFrame.attrs``) and ``plot()``
(python-control's convention). The table results give column access ``result["column"]`` and
``len(result)``, nothing else DataFrame-like.
"""

from . import spectrum
from .spectrum import damping_ratio, growth_rate, is_stable, poles
from .labels import ModeTable, modes
from .crossings import CrossingTable, hopf_crossings
from .critical import CriticalSpeed, critical_speed
from .locus import PoleLocus, pole_locus
from .parametric import (AmplitudeSweep, CriticalSpeedSweep, SensitivityTable, StabilityMap,
                         critical_speed_amplitude, critical_speed_sweep, sensitivity,
                         solve_parameter, stability_map)

#: The tolerances of the neutral-pole test, here as before the package was split.
RTOL, FLOOR = spectrum.RTOL, spectrum.FLOOR

__all__ = ["AmplitudeSweep", "CriticalSpeed", "CriticalSpeedSweep", "CrossingTable",
           "ModeTable", "PoleLocus", "SensitivityTable", "StabilityMap", "critical_speed",
           "critical_speed_amplitude", "critical_speed_sweep", "damping_ratio", "growth_rate",
           "hopf_crossings", "is_stable", "modes", "pole_locus", "poles", "sensitivity",
           "solve_parameter", "stability_map"]
