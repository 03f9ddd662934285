"""Global sensitivity: variance-based (Sobol') indices of the critical speed (docs/study.md).

The first-order index ``S1_i = V(E[Y | X_i]) / V(Y)`` is the share of the variance of the
output Y that parameter ``X_i`` explains alone, the total index ``ST_i = E[V(Y | X_~i)] / V(Y)``
its share with every interaction it takes part in. Both are estimated by SALib from Saltelli's
design (:func:`railss.sample_design` with ``method="saltelli"``) with the estimators of
Saltelli et al. (2010), confidence intervals by bootstrap (docs/study.md, "Sobol' indices"). The inputs are independent, each
mapped from the unit cube by its own inverse transform, so the indices over the unit cube are
those over the distributions. The result is a :class:`SobolIndices`.
"""

import dataclasses

import numpy as np
import pandas as pd

from . import _validate
from ._results import ResultTable
from .config import defaults
from .designs import distributions_of, sample_design, unit_problem
from .variants import ParameterStudy, parameter_study

__all__ = ["SobolIndices", "sobol_analysis", "sobol_indices"]


@dataclasses.dataclass(frozen=True, eq=False)
class SobolIndices(ResultTable):
    """First and total Sobol' indices of one output, one row per parameter.

    Not a DataFrame: ``indices["ST"]`` (a column of :attr:`table`) and ``len(indices)`` (its
    rows) work, anything else DataFrame-like goes through :attr:`table` or
    :meth:`to_pandas`.

    Attributes
    ----------
    table : pandas.DataFrame
        ``parameter``, ``S1`` and ``ST`` [-], and ``S1_conf``, ``ST_conf`` [-], the
        half-widths of their confidence intervals, in the design's parameter order.
    output : str
        The study column analysed, e.g. ``"critical_speed"``.
    conf_level : float
        Confidence level of the intervals [-].
    n_evaluations : int
        Variants the indices were estimated from.
    """

    output: str
    conf_level: float
    n_evaluations: int

    def to_pandas(self):
        """A new DataFrame: the table's columns, then ``output``, ``conf_level`` [-] and
        ``n_evaluations`` as constant columns, so that a CSV of it stands alone."""
        return self.table.assign(output=self.output, conf_level=self.conf_level,
                                 n_evaluations=self.n_evaluations)

    def plot(self, **kwargs):
        """Plot with :func:`railss.variants_plot.sobol_indices_plot`; returns its Figure."""
        from .variants_plot import sobol_indices_plot  # the one upward import: plotting

        return sobol_indices_plot(self, **kwargs)


def sobol_analysis(table, distributions, output="critical_speed", conf_level=None,
                   num_resamples=None, seed=0):
    """Sobol' indices of one output of a study on Saltelli's design (SALib's estimator).

    Parameters
    ----------
    table : ParameterStudy or pandas.DataFrame
        A study on the design of :func:`railss.sample_design` with ``method="saltelli"``,
        rows in the design's order (:func:`railss.parameter_study` keeps them), or its table.
    distributions : mapping or sequence of str
        The design's distributions (only their names and order are used).
    output : str
        The column analysed, e.g. ``"critical_speed"`` [m/s]; every value must be finite.
    conf_level : float, optional
        Confidence level of the intervals, ``0 < conf_level < 1`` [-] (default
        ``railss.defaults["sobol.conf_level"]``, 0.95).
    num_resamples : int, optional
        Bootstrap resamples of the intervals (default
        ``railss.defaults["sobol.num_resamples"]``, 200).
    seed : int or None
        Seed of the bootstrap.

    Returns
    -------
    SobolIndices
        ``output``, ``conf_level``, ``n_evaluations``, and its
        :attr:`~SobolIndices.table`, one row per parameter: ``parameter``, ``S1`` and ``ST``
        [-], and ``S1_conf``, ``ST_conf`` [-], the half-widths of their confidence intervals,
        in the design's parameter order.

    Raises
    ------
    ValueError
        When an output value is not finite (a variant without a critical speed in the range
        or with invalid parameters: the message counts them), or the table is not a Saltelli
        design of these parameters.
    """
    from SALib.analyze import sobol as salib_sobol

    conf_level = _conf_level(conf_level)
    num_resamples = _validate.count(defaults["sobol.num_resamples"] if num_resamples is None
                                    else num_resamples, "num_resamples")
    names = list(distributions)
    if isinstance(table, ParameterStudy):
        table = table.table
    if output not in table.columns:
        raise ValueError(f"no column {output!r} in the table (columns: "
                         f"{', '.join(map(str, table.columns))})")
    y = table[output].to_numpy(dtype=float)
    if len(y) % (len(names) + 2):
        raise ValueError(f"{len(y)} rows is not a Saltelli design of {len(names)} parameters "
                         f"(N (D + 2) rows)")
    bad = ~np.isfinite(y)
    if bad.any():
        statuses = table.loc[bad, "status"].value_counts().to_dict() \
            if "status" in table.columns else {}
        raise ValueError(
            f"{int(bad.sum())} of {len(y)} variants have no finite {output} "
            f"({', '.join(f'{k}: {v}' for k, v in statuses.items())}): widen the speed range "
            f"or narrow the distributions so that every variant has one")
    # SALib seeds its bootstrap only for a truthy seed ("if seed:"): seed 0 would draw from
    # numpy's global state. A Generator is truthy and default_rng passes it through.
    rng = None if seed is None else np.random.default_rng(seed)
    indices = salib_sobol.analyze(unit_problem(names), y, calc_second_order=False,
                                  conf_level=conf_level, num_resamples=num_resamples,
                                  seed=rng)
    frame = pd.DataFrame({"parameter": names, "S1": indices["S1"], "S1_conf": indices["S1_conf"],
                          "ST": indices["ST"], "ST_conf": indices["ST_conf"]})
    return SobolIndices(frame, output=output, conf_level=conf_level, n_evaluations=len(y))


def _conf_level(conf_level):
    """``conf_level`` [-], or ``defaults["sobol.conf_level"]`` when None, checked."""
    conf_level = _validate.number(defaults["sobol.conf_level"] if conf_level is None
                                  else conf_level, "conf_level")
    if not 0 < conf_level < 1:
        raise ValueError(f"conf_level must be between 0 and 1, got {_validate.show(conf_level)}")
    return conf_level


def sobol_indices(vehicle, distributions, n, seed=0, conf_level=None, output="critical_speed",
                  **kwargs):
    """First and total Sobol' indices of the critical speed over parameter distributions.

    A study (:func:`railss.parameter_study`) on Saltelli's design of base count ``n``, that is
    ``n (D + 2)`` variants for D parameters, then SALib's estimator
    (:func:`sobol_analysis`; docs/study.md, "Sobol' indices").

    Parameters
    ----------
    vehicle : Vehicle or str
        The base vehicle: a Vehicle, a preset name or a TOML file path.
    distributions : mapping of str to tuple
        ``{parameter: ("uniform", low, high) | ("normal", mean, sd[, low, high]) |
        ("lognormal", median, sigma[, low, high])}`` (:func:`railss.sample_design`).
    n : int
        Base sample count N (a power of 2 keeps the Sobol' points balanced).
    seed : int or None
        Seed of the design and of the bootstrap.
    conf_level : float, optional
        Confidence level of the intervals [-] (default ``railss.defaults["sobol.conf_level"]``,
        0.95).
    output : str
        The study column analysed (default ``"critical_speed"`` [m/s]).
    **kwargs
        Passed to :func:`railss.parameter_study` (``executor``, ``workers``, ``out``,
        ``resume``, ``progress``, ``v_min``, ``v_max``, ``tol``, ...).

    Returns
    -------
    SobolIndices
        As :func:`sobol_analysis`: columns ``parameter``, ``S1``, ``S1_conf``, ``ST``,
        ``ST_conf``.

    See Also
    --------
    railss.sobol_indices_plot : the bar chart of the indices.

    Examples
    --------
    >>> import railss
    >>> indices = railss.sobol_indices(
    ...     "seed", {"gamma": ("uniform", 0.05, 0.3), "c_sy": ("uniform", 1e4, 4e4)}, 64,
    ...     workers=1)
    >>> indices.table.set_index("parameter")["ST"].idxmax()
    'gamma'
    """
    distributions_of(distributions)
    conf_level = _conf_level(conf_level)  # before the study, not after it
    design = sample_design(distributions, n, method="saltelli", seed=seed)
    table = parameter_study(vehicle, design, **kwargs)
    return sobol_analysis(table, distributions, output=output, conf_level=conf_level,
                          seed=seed)
