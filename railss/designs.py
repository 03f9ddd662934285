"""Designs of parameter studies: which vehicle variants to evaluate (docs/study.md, "Designs").

A design is a pandas DataFrame with one row per vehicle variant and one column per parameter
(a numeric key of :data:`railss.vehicle.PARAMETER_GROUPS`, or several joined by ``=`` that take the
same value, e.g. ``"k_px=k_py"``; in a nonlinear study also a numeric ``[wheel_rail]`` setting,
:data:`WHEEL_RAIL_COLUMNS`). :func:`factorial_design` builds the full grid of given
values; :func:`sample_design` draws quasi-random or random points from per-parameter
distributions by the inverse transform of points in the unit cube (scipy.stats.qmc for Sobol'
and Latin hypercube points, SALib for Saltelli's scheme of the Sobol' indices).
"""

import math

import numpy as np
import pandas as pd
from scipy import stats
from scipy.stats import qmc

from types import MappingProxyType

from . import _validate
from .vehicle import PARAMETER_UNITS, WHEEL_RAIL_PARAMETERS, parameter_names

__all__ = ["DISTRIBUTIONS", "METHODS", "WHEEL_RAIL_COLUMNS", "COLUMN_UNITS", "factorial_design",
           "sample_design"]

#: The numeric ``[wheel_rail]`` settings a nonlinear study's design may vary, each a column of
#: its own: they change the nonlinear forces only, not the vehicle (nor its linear model).
WHEEL_RAIL_COLUMNS = tuple(p.name for p in WHEEL_RAIL_PARAMETERS)
#: The unit of every name a design column may hold: the vehicle's parameters and
#: :data:`WHEEL_RAIL_COLUMNS`.
COLUMN_UNITS = MappingProxyType({**PARAMETER_UNITS,
                                 **{p.name: p.unit for p in WHEEL_RAIL_PARAMETERS}})

#: The distribution kinds and their parameters: ``(kind, a, b[, low, high])``; ``low, high``
#: truncate the distribution (not for ``uniform``, whose ``a, b`` are its bounds).
DISTRIBUTIONS = {
    "uniform": "low, high: uniform between the two",
    "normal": "mean, sd [, low, high]: normal, optionally truncated to [low, high]",
    "lognormal": "median, sigma [, low, high]: ln x normal with mean ln(median) and standard "
                 "deviation sigma, optionally truncated",
}

#: The sampling methods of :func:`sample_design`.
METHODS = ("sobol", "lhs", "random", "saltelli")


def parameter_columns(columns, wheel_rail=False):
    """``{column: (name, ...)}`` for design columns; an unknown name raises with a suggestion.

    A column ``"k_px=k_py"`` sets both parameters to its value. With ``wheel_rail`` (a
    nonlinear study) a column may also be one of :data:`WHEEL_RAIL_COLUMNS`, alone; without,
    such a column is refused saying that it needs a nonlinear study.
    """
    columns = list(columns)
    if not columns:
        raise ValueError("a design needs at least one parameter column")
    if len(set(columns)) != len(columns):
        raise ValueError(f"design columns repeat: {columns}")
    names = {}
    for column in map(str, columns):
        parts = tuple(column.split("="))
        settings = [part for part in parts if part in WHEEL_RAIL_COLUMNS]
        if settings and not wheel_rail:
            raise ValueError(f"design column {column!r}: {settings[0]} is a [wheel_rail] "
                             f"setting of the nonlinear forces, not a vehicle parameter: "
                             f"vary it in a nonlinear study (nonlinear=True; in a study file "
                             f"nonlinear = true)")
        if settings and len(parts) > 1:
            raise ValueError(f"design column {column!r}: a [wheel_rail] setting is a column of "
                             f"its own ({settings[0]}), not joined to others by '='")
        names[column] = parts if settings else parameter_names(parts)
    flat = [n for group in names.values() for n in group]
    twice = sorted({n for n in flat if flat.count(n) > 1})
    if twice:
        raise ValueError(f"parameter(s) {', '.join(twice)} appear in more than one column")
    return names


def grid_values(grid):
    """The checked values of a full-factorial grid: ``{parameter: 1-D float array}``, each
    non-empty, finite real numbers (never bools or strings); nothing of the grid is built."""
    grid = dict(grid)
    if not grid:
        raise ValueError("a grid needs at least one parameter")
    values = {}
    for name, items in grid.items():
        items = np.atleast_1d(_validate.array(items, f"grid values of {name}"))
        if items.ndim != 1 or not items.size:
            raise ValueError(f"grid values of {name} must be a non-empty list of numbers")
        values[str(name)] = items
    return values


def check_design_size(n_rows, n_parameters, what="the design", hint="fewer points"):
    """Refuse, before building it, a design of ``n_rows`` rows that would pass the memory
    limit (:func:`railss._validate.check_size`): the points, their transform and the frame."""
    _validate.check_size(what, n_rows, 3 * 8 * n_parameters, hint=hint, items="rows")


def factorial_design(grid):
    """The full-factorial design: every combination of the given values.

    Parameters
    ----------
    grid : mapping of str to sequence of float
        ``{parameter: values}`` in the parameter's unit (:data:`railss.vehicle.PARAMETER_UNITS`);
        ``"k_px=k_py"`` sets both together.

    Returns
    -------
    pandas.DataFrame
        One row per combination, the first parameter varying slowest.

    Examples
    --------
    >>> import railss
    >>> railss.factorial_design({"gamma": [0.1, 0.2], "c_sy": [1e4, 2e4, 3e4]}).shape
    (6, 2)
    """
    values = grid_values(grid)
    check_design_size(math.prod(v.size for v in values.values()), len(values),
                      "the full-factorial design", "fewer values")
    # the first parameter slowest: numpy's "ij" order of the combinations
    mesh = np.meshgrid(*values.values(), indexing="ij")
    rows = np.stack([m.ravel() for m in mesh], axis=1)
    return pd.DataFrame(rows, columns=list(values), dtype=float)


def _distribution(name, spec):
    """The frozen scipy distribution of ``spec`` and its truncation bounds."""
    def fail(why):
        return ValueError(f"distribution of {name}: {why}; expected one of "
                          + "; ".join(f"({k!r}, {v})" for k, v in DISTRIBUTIONS.items()))

    if isinstance(spec, str) or not hasattr(spec, "__len__") or not spec:
        raise fail(f"got {spec!r}")
    kind, *numbers = spec
    if kind not in DISTRIBUTIONS:
        raise fail(f"unknown kind {kind!r}")
    try:
        numbers = [_validate.number(x, f"distribution of {name}: a parameter", finite=False)
                   for x in numbers]
    except ValueError:
        raise fail(f"parameters must be numbers, got {numbers!r}") from None
    if len(numbers) not in ((2,) if kind == "uniform" else (2, 4)):
        raise fail(f"{kind} takes {DISTRIBUTIONS[kind].split(':')[0]}, got {numbers!r}")
    a, b = numbers[:2]
    low, high = numbers[2:] or (-math.inf, math.inf)
    if not (math.isfinite(a) and math.isfinite(b)) or math.isnan(low) or math.isnan(high):
        raise fail(f"parameters must be finite, got {numbers!r}")
    if kind == "uniform":
        if not a < b:
            raise fail(f"need low < high, got {a!r}, {b!r}")
        return stats.uniform(loc=a, scale=b - a), (a, b)
    if not b > 0:
        raise fail(f"the spread must be > 0, got {b!r}")
    if kind == "lognormal" and not a > 0:
        raise fail(f"the median must be > 0, got {a!r}")
    if not low < high:
        raise fail(f"need low < high, got {low!r}, {high!r}")
    frozen = stats.norm(loc=a, scale=b) if kind == "normal" else stats.lognorm(s=b, scale=a)
    if not frozen.cdf(high) - frozen.cdf(low) > 0:
        raise fail(f"no probability between {low!r} and {high!r}")
    return frozen, (low, high)


def distributions_of(distributions):
    """Check a ``{parameter: spec}`` mapping; returns ``{parameter: (frozen, (low, high))}``.

    The names are checked where the variants are built (:func:`railss.parameter_study`), so
    a design can also serve a function of other inputs (the tests' Ishigami function).
    """
    distributions = dict(distributions)
    if not distributions:
        raise ValueError("give at least one parameter distribution")
    return {str(name): _distribution(name, spec) for name, spec in distributions.items()}


def from_unit(distributions, unit):
    """Map points of the unit cube to the distributions by the inverse transform.

    ``x = F^-1(F(low) + u (F(high) - F(low)))`` per column: exact truncation of each
    distribution to its bounds. ``unit`` has one column per parameter, in the mapping's order.
    """
    checked = distributions_of(distributions)
    columns = {}
    for j, (name, (frozen, (low, high))) in enumerate(checked.items()):
        floor, top = frozen.cdf(low), frozen.cdf(high)
        columns[name] = frozen.ppf(floor + unit[:, j] * (top - floor))
    return pd.DataFrame(columns, dtype=float)


def unit_problem(names):
    """SALib's problem definition over the unit cube (the transform is :func:`from_unit`)."""
    names = list(names)
    return {"num_vars": len(names), "names": names, "bounds": [[0.0, 1.0]] * len(names)}


def sample_design(distributions, n, method="sobol", seed=0):
    """Points drawn from per-parameter distributions: quasi-random, random or Saltelli's.

    Each parameter is independent. Points of the unit cube (scrambled Sobol' sequence or Latin
    hypercube from scipy.stats.qmc, pseudo-random from numpy, or Saltelli's scheme from SALib)
    are mapped to the distributions by the inverse transform, truncated exactly where bounds
    are given (docs/study.md, "Designs").

    Parameters
    ----------
    distributions : mapping of str to tuple
        ``{parameter: ("uniform", low, high) | ("normal", mean, sd[, low, high]) |
        ("lognormal", median, sigma[, low, high])}`` in the parameter's unit
        (:data:`railss.vehicle.PARAMETER_UNITS`; ``sigma`` is the standard deviation of ``ln x`` [-]).
        ``"k_px=k_py"`` sets both together.
    n : int
        Number of points; for ``"saltelli"`` the base count N, giving ``N (D + 2)`` rows for
        D parameters. Sobol' points keep their balance when n is a power of 2 (scipy warns
        otherwise).
    method : {"sobol", "lhs", "random", "saltelli"}
        ``"saltelli"`` is the design :func:`railss.sobol_analysis` needs, rows in its order.
    seed : int or None
        Seed of the scrambling or random draw: the same seed gives the same design (a study
        resumes only on the same design).

    Returns
    -------
    pandas.DataFrame
        One row per point, one column per parameter.

    Examples
    --------
    >>> import railss
    >>> design = railss.sample_design({"gamma": ("uniform", 0.1, 0.3)}, 8, "lhs")
    >>> len(design), bool(design.gamma.between(0.1, 0.3).all())
    (8, True)
    """
    checked = distributions_of(distributions)
    n, d = _validate.count(n, "n", minimum=1), len(checked)
    seed = _validate.seed(seed)
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}: one of {', '.join(METHODS)}"
                         + _validate.suggest(str(method), METHODS))
    check_design_size(design_rows(method, n, d), d, f"the {method} design", "a smaller n")
    if method == "sobol":
        unit = qmc.Sobol(d, scramble=True, seed=seed).random(n)
    elif method == "lhs":
        unit = qmc.LatinHypercube(d, seed=seed).random(n)
    elif method == "random":
        unit = np.random.default_rng(seed).random((n, d))
    else:  # saltelli
        from SALib.sample import sobol as salib_sobol

        unit = salib_sobol.sample(unit_problem(checked), n, calc_second_order=False,
                                  seed=seed)
    return from_unit(distributions, unit)


def design_rows(method, n, d):
    """Rows of a :func:`sample_design` of ``n`` points of ``d`` parameters: ``n (d + 2)``
    for Saltelli's, else ``n``."""
    return n * (d + 2) if method == "saltelli" else n
