"""Global sensitivity: variance-based (Sobol') indices of the critical speed, or of another
numeric output of a study such as the nonlinear critical speed (docs/study.md).

The first-order index ``S1_i = V(E[Y | X_i]) / V(Y)`` is the share of the variance of the
output Y that parameter ``X_i`` explains alone, the total index ``ST_i = E[V(Y | X_~i)] / V(Y)``
its share with every interaction it takes part in. Both are estimated by SALib from Saltelli's
design (:func:`railss.sample_design` with ``method="saltelli"``) with the estimators of
Saltelli et al. (2010), confidence intervals by bootstrap (docs/study.md, "Sobol' indices"). The inputs are independent, each
mapped from the unit cube by its own inverse transform, so the indices over the unit cube are
those over the distributions. The result is a :class:`SobolIndices`.
"""

import dataclasses
import math
import warnings

import numpy as np
import pandas as pd

from . import _validate
from ._results import ResultTable
from .config import defaults
from .designs import distributions_of, sample_design, unit_problem
from .variants import NONLINEAR_COLUMNS, RESULT_COLUMNS, ParameterStudy, parameter_study

__all__ = ["SobolIndices", "sobol_analysis", "sobol_indices", "MIN_SAMPLES", "WIDE_CONF"]

#: Fewest base points N of a Saltelli design that estimate anything. The indices divide by
#: the variance of the 2N rows of A and B, and their intervals are the spread over bootstrap
#: resamples of the N points, of which there are only C(2N - 1, N) distinct ones: 1 for N = 1
#: (an interval of exactly 0), 3 for N = 2, 10 for N = 3, too few to measure a spread; 35 for
#: N = 4. From there on the intervals are measured, and said to be wide when they are.
MIN_SAMPLES = 4
#: A confidence interval of half-width above this is wide [-]: a tenth of the range [0, 1]
#: of an index, so that indices closer than twice it cannot be ranked. A wide interval, or an
#: index outside [0, 1] by more than its interval, is a warning and a note in the table.
WIDE_CONF = 0.1
#: The output varies by no more than rounding when its spread is within this fraction of its
#: magnitude: its variance is then 0, and the indices (shares of it) are undefined.
CONSTANT = 1e-12
#: Memory of the bootstrap per base point and resample [bytes]: the resample indices and the
#: resampled A, B and AB_i outputs, with the temporaries of SALib's estimators.
_BOOTSTRAP_BYTES = 8 * 8
#: Memory per variant of a study on Saltelli's design [bytes]: per parameter the base points
#: (2 D of them per N), the design and the study's table (32 bytes), and the result row.
_VARIANT_BYTES = (32, 200)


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
        half-widths of their confidence intervals, in the design's parameter order, and
        ``note``: why an index is NaN (an output that does not vary), or that its interval is
        wide (:data:`WIDE_CONF`) or it lies outside [0, 1] beyond it; None otherwise.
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
        rows in the design's order (:func:`railss.parameter_study` keeps them), or its table;
        at least :data:`MIN_SAMPLES` base points (``N (D + 2)`` rows).
    distributions : mapping or sequence of str
        The design's distributions (only their names and order are used).
    output : str
        The column analysed, e.g. ``"critical_speed"`` [m/s]; every value must be finite.
    conf_level : float, optional
        Confidence level of the intervals, ``0 < conf_level < 1`` [-] (default
        ``railss.defaults["sobol.conf_level"]``, 0.95).
    num_resamples : int, optional
        Bootstrap resamples of the intervals, at least 2 (default
        ``railss.defaults["sobol.num_resamples"]``, 200).
    seed : int or None
        Seed of the bootstrap.

    Returns
    -------
    SobolIndices
        ``output``, ``conf_level``, ``n_evaluations``, and its
        :attr:`~SobolIndices.table`, one row per parameter: ``parameter``, ``S1`` and ``ST``
        [-], and ``S1_conf``, ``ST_conf`` [-], the half-widths of their confidence intervals,
        in the design's parameter order, and ``note``. Where the output does not vary over
        the design (its variance is 0) the indices are undefined: NaN, with the reason in
        ``note``.

    Raises
    ------
    ValueError
        When an output value is not finite (a variant without a critical speed in the range
        or with invalid parameters: the message counts them), the table is not a Saltelli
        design of these parameters or has fewer than :data:`MIN_SAMPLES` base points, or an
        argument is invalid (all checked before anything is estimated).

    Warns
    -----
    UserWarning
        When the indices are undefined (NaN), or an interval is wide (half-width above
        :data:`WIDE_CONF`) or an index lies outside [0, 1] by more than its interval: too few
        base points.
    """
    from SALib.analyze import sobol as salib_sobol

    conf_level, num_resamples = _conf_level(conf_level), _num_resamples(num_resamples)
    seed = _validate.seed(seed)
    names = _names(distributions)
    if isinstance(table, ParameterStudy):
        table = table.table
    if not isinstance(table, pd.DataFrame):
        raise ValueError(f"table must be a ParameterStudy or a pandas DataFrame, got "
                         f"{_validate.show(table)}")
    if not isinstance(output, str) or output not in table.columns:
        raise ValueError(f"no column {output!r} in the table"
                         f"{_validate.suggest(str(output), list(map(str, table.columns)))} "
                         f"(columns: {', '.join(map(str, table.columns))})")
    column = table[output]
    if column.dtype == bool or not pd.api.types.is_numeric_dtype(column):
        raise ValueError(f"column {output!r} must hold numbers, got {column.dtype} values")
    y = column.to_numpy(dtype=float)
    if len(y) % (len(names) + 2):
        raise ValueError(f"{len(y)} rows is not a Saltelli design of {len(names)} parameters "
                         f"(N (D + 2) rows)")
    n = len(y) // (len(names) + 2)
    _check_samples(n, f"{len(y)} rows, a Saltelli design of {len(names)} parameters")
    _check_bootstrap(n, num_resamples)
    bad = ~np.isfinite(y)
    if bad.any():
        # a nonlinear output's own status says why it is missing
        status = "nonlinear_status" if output in NONLINEAR_COLUMNS else "status"
        statuses = table.loc[bad, status].value_counts().to_dict() \
            if status in table.columns else {}
        counted = f" ({', '.join(f'{k}: {v}' for k, v in statuses.items())})" if statuses else ""
        raise ValueError(
            f"{int(bad.sum())} of {len(y)} variants have no finite {output}{counted}: widen "
            f"the speed range or narrow the distributions so that every variant has one")
    # The estimators divide by the variance of the A and B rows (the first and the last of
    # each base point's D + 2): zero, or rounding, and no index is defined.
    ends = np.r_[y[::len(names) + 2], y[len(names) + 1::len(names) + 2]]
    spread = float(np.ptp(ends))
    if not spread > CONSTANT * float(np.max(np.abs(ends))):
        why = (f"{output} does not vary over the design's A and B rows beyond rounding (all "
               f"{ends.mean():.10g}, spread {spread:.3g}): its variance, which the indices "
               "divide, is 0")
        warnings.warn(f"Sobol' indices of {output} undefined (NaN): {why}", UserWarning,
                      stacklevel=2)
        frame = pd.DataFrame({"parameter": names, "S1": math.nan, "S1_conf": math.nan,
                              "ST": math.nan, "ST_conf": math.nan, "note": f"undefined: {why}"})
        return SobolIndices(frame, output=output, conf_level=conf_level, n_evaluations=len(y))
    # SALib's normalisation (y - mean) / std squares y: scaled by a power of 2 (exact, and the
    # normalised values are the same bits) where the squares would overflow or underflow
    exponent = np.frexp(np.max(np.abs(y)))[1]
    if abs(exponent) > 500:
        y = np.ldexp(y, -exponent)
    # SALib seeds its bootstrap only for a truthy seed ("if seed:"): seed 0 would draw from
    # numpy's global state. A Generator is truthy and default_rng passes it through.
    rng = None if seed is None else np.random.default_rng(seed)
    indices = salib_sobol.analyze(unit_problem(names), y, calc_second_order=False,
                                  conf_level=conf_level, num_resamples=num_resamples,
                                  seed=rng)
    frame = pd.DataFrame({"parameter": names, "S1": indices["S1"], "S1_conf": indices["S1_conf"],
                          "ST": indices["ST"], "ST_conf": indices["ST_conf"]})
    frame["note"] = _notes(frame, output, n)
    return SobolIndices(frame, output=output, conf_level=conf_level, n_evaluations=len(y))


def _notes(frame, output, n):
    """Per parameter, the indices whose interval is wide (half-width above
    :data:`WIDE_CONF`) or that lie outside [0, 1] by more than it (None where none); one
    warning says them all."""
    notes, wide, outside = [], [], []
    for row in frame.itertuples():
        pairs = {index: (getattr(row, index), getattr(row, f"{index}_conf"))
                 for index in ("S1", "ST")}
        too_wide = [f"{k} +- {half:.2g}" for k, (_, half) in pairs.items() if half > WIDE_CONF]
        beyond = [f"{k} {value:.3g} +- {half:.2g}" for k, (value, half) in pairs.items()
                  if value + half < 0 or value - half > 1]
        found = ([f"wide interval ({', '.join(too_wide)} > {WIDE_CONF:g})"] if too_wide else [])
        found += [f"outside [0, 1] beyond its interval ({', '.join(beyond)})"] if beyond else []
        notes.append("; ".join(found) or None)
        wide += [f"{row.parameter} ({', '.join(too_wide)})"] if too_wide else []
        outside += [f"{row.parameter} {', '.join(beyond)}"] if beyond else []
    said = ([f"wide confidence intervals (half-width > {WIDE_CONF:g}) for {', '.join(wide)}"]
            if wide else [])
    said += [f"outside [0, 1] beyond their interval: {', '.join(outside)}"] if outside else []
    if said:
        warnings.warn(f"Sobol' indices of {output} from N = {n} base points: "
                      f"{'; '.join(said)}; more base points narrow the intervals (about as "
                      "1 / sqrt(N))", UserWarning, stacklevel=3)
    return notes


def _names(distributions):
    """The parameter names of a design's distributions (a mapping, or a sequence of names)."""
    if isinstance(distributions, (str, bytes)) or not hasattr(distributions, "__iter__"):
        raise ValueError(f"distributions must be a mapping or a sequence of parameter names, "
                         f"got {_validate.show(distributions)}")
    names = [str(name) for name in distributions]
    if not names or len(set(names)) != len(names):
        raise ValueError(f"distributions must name each parameter once, got {names}")
    return names


def _check_samples(n, what):
    """Refuse fewer than :data:`MIN_SAMPLES` base points; ``what`` says where N came from."""
    if n < MIN_SAMPLES:
        raise ValueError(
            f"{what}: Sobol' indices need at least {MIN_SAMPLES} base points N (their "
            f"intervals resample the N points, and fewer have too few distinct resamples to "
            f"measure a spread: N = 1 gives an interval of exactly 0), got N = {n}")


def _check_bootstrap(n, num_resamples):
    _validate.check_size("the bootstrap of the Sobol' intervals", n * num_resamples,
                         _BOOTSTRAP_BYTES, hint="fewer num_resamples or base points",
                         items="resampled points")


def _conf_level(conf_level):
    """``conf_level`` [-], or ``defaults["sobol.conf_level"]`` when None, checked."""
    conf_level = _validate.number(defaults["sobol.conf_level"] if conf_level is None
                                  else conf_level, "conf_level")
    if not 0 < conf_level < 1:
        raise ValueError(f"conf_level must be between 0 and 1, got {_validate.show(conf_level)}")
    return conf_level


def _num_resamples(num_resamples):
    """``num_resamples``, or ``defaults["sobol.num_resamples"]`` when None, checked: the
    standard deviation of fewer than 2 resamples is undefined."""
    return _validate.count(defaults["sobol.num_resamples"] if num_resamples is None
                           else num_resamples, "num_resamples", minimum=2)


#: The numeric columns of a nonlinear study (:data:`railss.variants.NONLINEAR_COLUMNS`).
_NONLINEAR_NUMBERS = [c for c in NONLINEAR_COLUMNS if c not in ("hopf", "nonlinear_status")]


def _numeric_outputs(ride_speeds, nonlinear=False):
    """The numeric columns of a :func:`railss.parameter_study` with these ride speeds (and the
    nonlinear ones of a nonlinear study)."""
    numeric = [c for c in RESULT_COLUMNS if c not in ("mode", "status")]
    try:  # the study's own ride_index_<speed> columns; bad speeds are the study's to refuse
        numeric += [f"ride_index_{float(v):g}" for v in np.atleast_1d(ride_speeds)]
    except (TypeError, ValueError):
        pass
    return numeric + (_NONLINEAR_NUMBERS if nonlinear else [])


def sobol_indices(vehicle, distributions, n, seed=0, conf_level=None, output="critical_speed",
                  **kwargs):
    """First and total Sobol' indices of the critical speed over parameter distributions.

    A study (:func:`railss.parameter_study`) on Saltelli's design of base count ``n``, that is
    ``n (D + 2)`` variants for D parameters, then SALib's estimator
    (:func:`sobol_analysis`; docs/study.md, "Sobol' indices"). Every argument is checked
    before the first variant is computed.

    Parameters
    ----------
    vehicle : Vehicle or str
        The base vehicle: a Vehicle, a preset name or a TOML file path.
    distributions : mapping of str to tuple
        ``{parameter: ("uniform", low, high) | ("normal", mean, sd[, low, high]) |
        ("lognormal", median, sigma[, low, high])}`` (:func:`railss.sample_design`).
    n : int
        Base sample count N, at least :data:`MIN_SAMPLES` (a power of 2 keeps the Sobol'
        points balanced; the intervals narrow about as 1 / sqrt(N)).
    seed : int or None
        Seed of the design and of the bootstrap.
    conf_level : float, optional
        Confidence level of the intervals [-] (default ``railss.defaults["sobol.conf_level"]``,
        0.95).
    output : str
        The study column analysed (default ``"critical_speed"`` [m/s]; ``"frequency"``,
        ``"wavelength"`` or a ``"ride_index_<speed>"`` of the ride speeds; with
        ``nonlinear=`` also ``"nonlinear_critical_speed"`` [m/s], ``"nonlinear_gap"`` [m/s],
        ``"nonlinear_amplitude"`` [m] or ``"nonlinear_frequency"`` [Hz]).
    **kwargs
        Passed to :func:`railss.parameter_study` (``executor``, ``workers``, ``out``,
        ``resume``, ``progress``, ``v_min``, ``v_max``, ``tol``, ``nonlinear``,
        ``wheel_rail``, ...). The distributions of a nonlinear study may include
        ``friction``, ``flange_clearance`` and ``flange_stiffness``.

    Returns
    -------
    SobolIndices
        As :func:`sobol_analysis`: columns ``parameter``, ``S1``, ``S1_conf``, ``ST``,
        ``ST_conf``, ``note``.

    Warns
    -----
    UserWarning
        As :func:`sobol_analysis`: undefined indices, or wide intervals.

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
    # every argument before the study, not after it
    checked = distributions_of(distributions)
    n = _validate.count(n, "n")
    _check_samples(n, "n")
    seed = _validate.seed(seed)
    conf_level, resamples = _conf_level(conf_level), _num_resamples(None)
    nonlinear = kwargs.get("nonlinear", False)
    nonlinear = nonlinear is not None and not (isinstance(nonlinear, (bool, np.bool_))
                                               and not nonlinear)  # a bad one: the study's
    outputs = _numeric_outputs(kwargs.get("ride_speeds", ()), nonlinear)
    if output in _NONLINEAR_NUMBERS and not nonlinear:
        raise ValueError(f"output {output!r} is a column of a nonlinear study: give "
                         f"nonlinear=True (and the wheel_rail settings it needs)")
    if output not in outputs:
        raise ValueError(f"output must be a numeric column of the study, one of "
                         f"{', '.join(outputs)}, got {_validate.show(output)}"
                         f"{_validate.suggest(str(output), outputs)}")
    d = len(checked)
    _validate.check_size("the Saltelli design and its study", n * (d + 2),
                         _VARIANT_BYTES[0] * d + _VARIANT_BYTES[1], hint="a smaller n",
                         items="variants")
    _check_bootstrap(n, resamples)
    design = sample_design(distributions, n, method="saltelli", seed=seed)
    table = parameter_study(vehicle, design, **kwargs)
    return sobol_analysis(table, distributions, output=output, conf_level=conf_level,
                          seed=seed)
