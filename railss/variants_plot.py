"""Plots of parameter studies: the spread of the critical speed and what drives it.

Compute, then plot: each function takes the result of :func:`railss.parameter_study` or of
:func:`railss.sobol_indices`, or its ``to_pandas()`` frame (also read back from its CSV: the
context is in its columns), takes ``ax=`` and returns its matplotlib Figure. docs/study.md shows
what each is for.
"""

import matplotlib.pyplot as plt
from matplotlib import ticker
import numpy as np
import pandas as pd

from .designs import COLUMN_UNITS

__all__ = ["critical_speed_histogram_plot", "critical_speed_scatter_plot",
           "sobol_indices_plot"]

KMH = 3.6  # km/h per m/s


def _axes(ax, size):
    if ax is None:
        return plt.subplots(figsize=size, layout="constrained")
    return ax.figure, ax


def _table(result):
    """The table of a ParameterStudy or SobolIndices, or the DataFrame given."""
    return result if isinstance(result, pd.DataFrame) else result.table


def _label(column):
    """``k_px=k_py [N/m]``: a design column and its unit."""
    unit = COLUMN_UNITS.get(str(column).split("=")[0])
    return f"{column} [{unit}]" if unit else str(column)


def _not_critical(table, status="status"):
    """``3 stable, 1 invalid``: the variants without a critical speed, by status."""
    counts = table.loc[table[status] != "critical", status].value_counts()
    return ", ".join(f"{count} {status}" for status, count in counts.items())


#: The speeds a histogram draws: ``{column: (its status column, its name)}``.
_SPEEDS = {"critical_speed": ("status", "critical speed"),
           "nonlinear_critical_speed": ("nonlinear_status", "nonlinear critical speed")}


def critical_speed_histogram_plot(table, ax=None, bins="auto", column="critical_speed"):
    """Histogram of the critical speed (or the nonlinear one) over the variants of a study.

    Parameters
    ----------
    table : ParameterStudy or pandas.DataFrame
        From :func:`railss.parameter_study`, or its table (columns ``critical_speed`` [m/s],
        ``status``; or those of ``column``).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on.
    bins : int or str
        Passed to ``numpy.histogram_bin_edges``.
    column : {"critical_speed", "nonlinear_critical_speed"}
        The speed drawn: the linear one, or a nonlinear study's (its status column
        ``nonlinear_status``).

    Returns
    -------
    matplotlib.figure.Figure
    """
    if column not in _SPEEDS:
        raise ValueError(f"column must be one of {', '.join(map(repr, _SPEEDS))}, got "
                         f"{column!r}")
    status, what = _SPEEDS[column]
    table = _table(table)
    fig, ax = _axes(ax, (8.0, 4.5))
    speeds = table[column].dropna().to_numpy(dtype=float)
    if speeds.size:
        ax.hist(speeds, bins=np.histogram_bin_edges(speeds, bins), color="C0",
                edgecolor="white", label=f"{speeds.size} variants with a {what}")
        for q, style in ((0.05, ":"), (0.5, "--"), (0.95, ":")):
            value = float(np.quantile(speeds, q))
            ax.axvline(value, color="k", linestyle=style, linewidth=1.0,
                       label=f"{q * 100:g} % quantile: {value:.1f} m/s ({value * KMH:.0f} km/h)")
    rest = _not_critical(table, status)
    ax.set_title(f"{what.capitalize()} over the variants"
                 + (f"\nwithout one: {rest}" if rest else ""), fontsize=10)
    ax.set_xlabel(f"{what} [m/s]")
    ax.set_ylabel("variants")
    extra = ax.secondary_xaxis("top", functions=(lambda v: v * KMH, lambda k: k / KMH))
    extra.set_xlabel(f"{what} [km/h]")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return fig


def _readable_ticks(axis):
    """At most 5 ticks, short labels: a power of ten beside the axis for large or small values
    (1.2 and x10^6, not 1200000), never an offset (+1.1e6)."""
    axis.set_major_locator(ticker.MaxNLocator(nbins=5))
    formatter = ticker.ScalarFormatter(useOffset=False, useMathText=True)
    formatter.set_powerlimits((-3, 4))
    axis.set_major_formatter(formatter)


def critical_speed_scatter_plot(table, parameters, color=None, ax=None):
    """The critical speed against each of a few parameters, one panel each.

    Parameters
    ----------
    table : ParameterStudy or pandas.DataFrame
        From :func:`railss.parameter_study`, or its table.
    parameters : sequence of str
        Design columns, one panel each (e.g. the two of largest total Sobol' index).
    color : str, optional
        A column the points are coloured by (default: the next parameter of ``parameters``).
    ax : matplotlib Axes or sequence of them, optional
        One Axes per parameter (default: a new figure of one row of panels).

    Returns
    -------
    matplotlib.figure.Figure
    """
    table = _table(table)
    parameters = list(parameters)
    if not parameters:
        raise ValueError("give at least one parameter to plot against")
    if ax is None:
        fig, axes = plt.subplots(1, len(parameters),
                                 figsize=(5.0 * len(parameters) + 1.0, 4.5),
                                 layout="constrained", sharey=True, squeeze=False)
        axes = axes[0]
    else:
        axes = list(np.ravel(np.asarray(ax, dtype=object)))
        if len(axes) != len(parameters):
            raise ValueError(f"give one Axes per parameter: {len(parameters)} parameters, "
                             f"{len(axes)} axes")
        fig = axes[0].figure
    rows = table.dropna(subset=["critical_speed"])
    for k, (ax, parameter) in enumerate(zip(axes, parameters)):
        by = color or (parameters[(k + 1) % len(parameters)] if len(parameters) > 1 else None)
        points = ax.scatter(rows[parameter], rows["critical_speed"], s=8, alpha=0.7,
                            **({} if by is None else {"c": rows[by], "cmap": "viridis"}))
        if by is not None:
            fig.colorbar(points, ax=ax, label=_label(by))
        ax.set_xlabel(_label(parameter))
        _readable_ticks(ax.xaxis)
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("critical speed [m/s]")
    rest = _not_critical(table)
    fig.suptitle("Critical speed against the parameters"
                 + (f" (not shown, no critical speed: {rest})" if rest else ""), fontsize=10)
    return fig


def sobol_indices_plot(indices, ax=None):
    """Bar chart of first and total Sobol' indices with their confidence intervals.

    The global counterpart of :func:`railss.sensitivity_plot` (a local derivative at one
    vehicle): the share of the variance of the output each parameter explains over its whole
    distribution, alone (first order) and with its interactions (total).

    Parameters
    ----------
    indices : SobolIndices or pandas.DataFrame
        From :func:`railss.sobol_indices`, or its ``to_pandas()`` frame (columns
        ``parameter``, ``S1``, ``S1_conf``, ``ST``, ``ST_conf``; ``output`` names the output
        in the title, default the critical speed).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if isinstance(indices, pd.DataFrame):
        output = (str(indices["output"].iloc[0]) if "output" in indices.columns and len(indices)
                  else "critical_speed")
    else:
        output = indices.output
    rows = _table(indices).sort_values("ST", kind="stable")
    fig, ax = _axes(ax, (8.0, 0.5 * len(rows) + 2.0))
    where, height = np.arange(len(rows)), 0.38
    ax.barh(where + height / 2, rows["S1"], height, xerr=rows["S1_conf"], color="C0",
            capsize=3, label="first order S1 (alone)")
    ax.barh(where - height / 2, rows["ST"], height, xerr=rows["ST_conf"], color="C3",
            capsize=3, label="total ST (with interactions)")
    ax.set_yticks(where, [_label(p) for p in rows["parameter"]], fontsize=8)
    ax.axvline(0.0, color="k", linewidth=0.8)
    ax.set_xlabel("Sobol' index [-] (share of the variance; bars: confidence interval)")
    ax.set_title(f"Global sensitivity of the {output.replace('_', ' ')}", fontsize=10)
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(True, axis="x", alpha=0.3)
    return fig
