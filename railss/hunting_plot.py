"""Figures of the nonlinear hunting results (the plots layer: they compute nothing)."""

import math

import pandas as pd

from ._plotting import figure_and_axes
from ._results import context_value

__all__ = ["ramp_down_plot"]


def ramp_down_plot(ramp, ax=None):
    """The ramp-down test: each wheelset's amplitude [mm] and sum of guiding forces' rms [kN]
    against the falling speed, the stop speed and the linear critical speed marked.

    Parameters
    ----------
    ramp : RampDown or pandas.DataFrame
        From :func:`railss.ramp_down`, or its ``to_pandas()`` read back from a file (context
        from its constant columns).
    ax : matplotlib.axes.Axes, optional
        Axes to draw the amplitudes on (the guiding forces go on a twin axis).

    Returns
    -------
    matplotlib.figure.Figure
    """
    table = ramp.to_pandas() if hasattr(ramp, "to_pandas") else pd.DataFrame(ramp)
    if not {"speed", "amplitude_w1"} <= set(table.columns):
        raise ValueError("ramp_down_plot: give a RampDown (railss.ramp_down) or its "
                         f"to_pandas(); got a table with columns {list(table.columns)}")
    settle = context_value(table, "settle")
    if settle is not None and "time" in table:
        table = table[table["time"] >= settle]  # the ramp itself, not the run-in at v_start
    fig, ax = figure_and_axes(ax, (9.5, 5.5))
    wheelsets = [c for c in table.columns if c.startswith("amplitude_w")]
    forces = ax.twinx()
    for i, column in enumerate(wheelsets):
        colour, number = f"C{i}", column.removeprefix("amplitude_w")  # "10" too
        ax.plot(table["speed"], 1000 * table[column], color=colour,
                label=f"wheelset {number}: amplitude")
        rms = f"sum_Y_rms_w{number}"
        if rms in table:
            forces.plot(table["speed"], table[rms] / 1000, color=colour, linestyle=":",
                        linewidth=1, label=f"wheelset {number}: rms of ΣY over 100 m")
    threshold = context_value(table, "threshold")
    if threshold is not None:
        ax.axhline(1000 * threshold, color="grey", linewidth=0.8, linestyle="--",
                   label=f"threshold {1000 * threshold:g} mm")
    stop = context_value(ramp, "speed") if not isinstance(ramp, pd.DataFrame) else \
        context_value(table, "stop_speed")
    linear = context_value(table, "linear_speed")
    for speed, colour, text in ((stop, "crimson", "hunting stops"),
                                (linear, "black", "linear critical speed")):
        if speed is not None and math.isfinite(speed):
            ax.axvline(speed, color=colour, linewidth=1.2, linestyle="-.",
                       label=f"{text}: {speed:.1f} m/s")
    ax.set_xlabel("speed [m/s] (falling)")
    ax.set_ylabel("amplitude over the trailing window [mm]")
    forces.set_ylabel("rms of ΣY over 100 m [kN]")
    ax.invert_xaxis()  # the ramp runs from high to low speed: time goes left to right
    ax.set_ylim(bottom=0)
    forces.set_ylim(bottom=0)
    vehicle = context_value(table, "vehicle", "")
    rate = context_value(table, "rate")
    ax.set_title(f"Ramp-down of {vehicle}" + (f" at {rate:g} m/s per s" if rate else ""))
    lines, labels = ax.get_legend_handles_labels()
    more, more_labels = forces.get_legend_handles_labels()
    ax.legend(lines + more, labels + more_labels, loc="upper right", fontsize="small")
    ax.grid(True, alpha=0.3)
    return fig
