"""Plots of the nonlinear hunting analyses: the ramp-down and the bifurcation diagram of the
limit cycles.

Compute, then plot: the functions take the results of :mod:`railss.hunting` (or a
:class:`~railss.hunting.cycles.LimitCycles` table's ``to_pandas()`` read back from a CSV file:
its context is in constant columns) and computes nothing a user could not get from that API;
each takes ``ax=`` and returns its matplotlib Figure.
"""

import math
import re

import numpy as np
import pandas as pd
from matplotlib.lines import Line2D
from matplotlib.ticker import MaxNLocator

from . import _validate
from ._plotting import figure_and_axes
from ._results import context_value

__all__ = ["bifurcation_plot", "limit_cycle_plot", "ramp_down_plot"]

KMH = 3.6  # km/h per m/s
_MARKERS = {"hopf": ("o", "white", "Hopf point"), "fold": ("D", "gold", "fold"),
            "period-doubling": ("s", "tab:purple", "period doubling"),
            "torus": ("^", "tab:cyan", "torus (Neimark-Sacker)")}


def _speed_text(speed):
    return f"{speed:.2f} m/s ({speed * KMH:.1f} km/h)"


def _runs(stable):
    """Index ranges ``(start, stop)`` (inclusive ends, shared at the changes) of the runs of
    one stability along a branch's points, so that solid and dashed pieces meet."""
    runs, start = [], 0
    for k in range(1, len(stable) + 1):
        if k == len(stable) or stable[k] != stable[start]:
            runs.append((start, min(k, len(stable) - 1), bool(stable[start])))
            start = k
    return runs


def bifurcation_plot(cycles, ramp=None, ax=None):
    """The bifurcation diagram: each branch's cycle amplitude against speed, stable solid,
    unstable dashed, its Hopf and fold points (and any period doubling or torus) marked, the
    linear and nonlinear critical speeds drawn as vertical lines, and a ramp-down over it.

    Parameters
    ----------
    cycles : LimitCycles, NonlinearCriticalSpeed or pandas.DataFrame
        From :func:`railss.limit_cycles` or :func:`railss.nonlinear_critical_speed`, or the
        cycles' ``to_pandas()`` read back from a file (``vehicle`` and ``linear_speed`` [m/s]
        from its constant columns). The nonlinear critical speed is a
        NonlinearCriticalSpeed's, else the lowest speed of a stable cycle in the table.
    ramp : RampDown or pandas.DataFrame, optional
        A :func:`railss.ramp_down` (its ``to_pandas()`` columns ``speed`` [m/s] and
        ``amplitude_w1`` [m]), drawn over the branches.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on.

    Returns
    -------
    matplotlib.figure.Figure
        The branches' lines have gid ``"stable"`` or ``"unstable"`` (x: speed [m/s], y:
        amplitude [mm]), the markers gid ``"hopf"``, ``"fold"`` ..., the critical speeds'
        lines ``"linear_speed"`` and ``"nonlinear_speed"``, the ramp ``"ramp"``.
    """
    speed = linear = vehicle = None
    linear_text = "linear critical speed of the centred run"  # a branch's own Hopf speed
    if hasattr(cycles, "cycles"):  # a NonlinearCriticalSpeed: its own (the vehicle's) speeds
        speed, linear, vehicle = cycles.speed, cycles.linear_speed, cycles.vehicle
        linear_text = "linear critical speed"
        if cycles.cycles is None:
            raise ValueError("bifurcation_plot: a ramp-down result has no branches to draw; "
                             "plot its ramp (railss.ramp_down_plot)")
        cycles = cycles.cycles
    elif not isinstance(cycles, pd.DataFrame):  # a LimitCycles (an empty table has no context)
        linear, vehicle = cycles.linear_speed, cycles.vehicle
    table = (cycles if isinstance(cycles, pd.DataFrame) else cycles.to_pandas()).reset_index(
        drop=True)
    needed = {"branch", "speed", "amplitude", "stable", "kind"}
    if not needed <= set(table.columns):
        raise ValueError("bifurcation_plot: give railss.limit_cycles's result, "
                         "railss.nonlinear_critical_speed's or the cycles' to_pandas(); got a "
                         f"table with columns {list(table.columns)}")
    vehicle = context_value(table, "vehicle", "") if vehicle is None else vehicle
    linear = context_value(table, "linear_speed") if linear is None else linear
    linear = None if linear is None or not math.isfinite(float(linear)) else float(linear)
    stable = table["stable"].astype(str).str.lower().isin(("true", "1")).to_numpy()
    if speed is None and stable.any():
        speed = float(table["speed"].to_numpy(float)[stable].min())
    fig, ax = figure_and_axes(ax, (9.5, 5.5))
    handles = _branches(ax, table, stable)
    handles += [Line2D([], [], color="0.3", linestyle="-", linewidth=2.0, label="stable cycles"),
                Line2D([], [], color="0.3", linestyle="--", linewidth=1.3,
                       label="unstable cycles")]
    frame = None
    if ramp is not None:
        frame = ramp if isinstance(ramp, pd.DataFrame) else ramp.to_pandas()
        settle = context_value(frame, "settle")
        if settle is not None and "time" in frame:
            frame = frame[frame["time"] >= settle]  # the ramp itself, not its run-in at v_start
        line, = ax.plot(frame["speed"].to_numpy(float),
                        1000.0 * frame["amplitude_w1"].to_numpy(float), color="0.55",
                        linewidth=0.9, alpha=0.9, zorder=1)
        line.set_gid("ramp")
        handles.append(Line2D([], [], color="0.55", linewidth=0.9, label="ramp-down: "
                              "amplitude of y_w1"))
    for value, gid, colour, style, text in (
            (linear, "linear_speed", "crimson", ":", linear_text),
            (speed, "nonlinear_speed", "tab:green", "-.", "nonlinear critical speed")):
        if value is not None:
            line = ax.axvline(value, color=colour, linestyle=style, linewidth=1.2, zorder=2)
            line.set_gid(gid)
            handles.append(Line2D([], [], color=colour, linestyle=style,
                                  label=f"{text} {_speed_text(value)}"))
    if not len(table):
        ax.text(0.5, 0.5, "no branch of limit cycles found", transform=ax.transAxes,
                ha="center", va="center")
    else:
        _limits(ax, table, [s for s in (linear, speed) if s is not None], frame)
        _zoom(ax, table, stable, [(linear, "crimson", ":"), (speed, "tab:green", "-.")])
    ax.set_xlabel("speed [m/s]")
    ax.set_ylabel("amplitude of y_w1 [mm]")
    title = f"{vehicle}: limit cycles" if vehicle else "limit cycles"
    if linear is not None and speed is not None:
        title += f", nonlinear critical speed {linear - speed:.2f} m/s below the linear one"
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    return fig


def _branches(ax, table, stable):
    """Draw each branch (stable runs solid, unstable dashed) and its special points; the
    legend's handles."""
    handles = []
    for k, (branch, rows) in enumerate(table.groupby("branch", sort=True)):
        v = rows["speed"].to_numpy(float)
        a = 1000.0 * rows["amplitude"].to_numpy(float)
        colour = f"C{k % 10}"
        for start, stop, is_stable in _runs(stable[rows.index.to_numpy()]):
            line, = ax.plot(v[start:stop + 1], a[start:stop + 1], color=colour,
                            linestyle="-" if is_stable else "--",
                            linewidth=2.0 if is_stable else 1.3)
            line.set_gid("stable" if is_stable else "unstable")
        handles.append(Line2D([], [], color=colour, label=f"branch {branch} (from "
                              f"{v[0]:.2f} m/s)"))
    kinds = table["kind"].fillna("").astype(str).to_numpy()
    for kind, (marker, colour, label) in _MARKERS.items():
        where = kinds == kind
        if where.any():
            points, = ax.plot(table["speed"].to_numpy(float)[where],
                              1000.0 * table["amplitude"].to_numpy(float)[where], marker,
                              color=colour, markeredgecolor="k", markersize=8, linestyle="",
                              zorder=5)
            points.set_gid(kind)
            handles.append(Line2D([], [], marker=marker, color=colour, markeredgecolor="k",
                                  markersize=7, linestyle="", label=label))
    return handles


#: The folds are shown enlarged when they fill less than this share of the speed axis.
_ZOOM = 0.2


def _zoom(ax, table, stable, speeds):
    """An enlarged view of the folds when they crowd a corner of the diagram (a flange's
    contacts fold a branch many times within a fraction of 1 m/s), in the quarter of the axes
    that the branches leave emptiest."""
    folds = table[table["kind"].fillna("").astype(str) == "fold"]
    if len(folds) < 2:
        return
    low, high = ax.get_xlim()
    v_low, v_high = folds["speed"].min(), folds["speed"].max()
    if v_high - v_low >= _ZOOM * (high - low):
        return
    a_low, a_high = 1000.0 * folds["amplitude"].min(), 1000.0 * folds["amplitude"].max()
    pad_v, pad_a = max(0.15 * (v_high - v_low), 0.02), max(0.15 * (a_high - a_low), 0.05)
    # the quarter of the axes with fewest points of the branches
    points = ax.transAxes.inverted().transform(ax.transData.transform(np.column_stack(
        [table["speed"].to_numpy(float), 1000.0 * table["amplitude"].to_numpy(float)])))
    corners = [(0.5, 0.05), (0.05, 0.05), (0.5, 0.45), (0.05, 0.45)]
    counts = [np.sum((points[:, 0] >= x) & (points[:, 0] <= x + 0.45) & (points[:, 1] >= y)
                     & (points[:, 1] <= y + 0.45)) for x, y in corners]
    x, y = corners[int(np.argmin(counts))]
    inset = ax.inset_axes([x, y, 0.45, 0.45])
    _branches(inset, table, stable)
    for value, colour, style in speeds:
        if value is not None:
            inset.axvline(value, color=colour, linestyle=style, linewidth=1.2)
    inset.set_xlim(v_low - pad_v, v_high + pad_v)
    inset.set_ylim(a_low - pad_a, a_high + pad_a)
    inset.tick_params(labelsize=7)
    inset.xaxis.set_major_locator(MaxNLocator(4))  # speeds of five digits: few ticks
    inset.grid(True, alpha=0.3)
    inset.set_title("the folds, enlarged", fontsize=7)
    ax.indicate_inset_zoom(inset, edgecolor="0.4")


def _limits(ax, table, speeds, ramp):
    """Axis limits around the branches, the critical speeds and the ramp."""
    v = [table["speed"].to_numpy(float), speeds]
    a = [table["amplitude"].to_numpy(float)]
    if ramp is not None:
        v.append(ramp["speed"].to_numpy(float))
        a.append(ramp["amplitude_w1"].to_numpy(float))
    v, a = np.concatenate(v), np.concatenate(a)
    low, high = float(np.nanmin(v)), float(np.nanmax(v))
    pad = 0.05 * (high - low) if high > low else 1.0
    ax.set_xlim(low - pad, high + pad)
    top = 1000.0 * float(np.nanmax(a))
    ax.set_ylim(0.0, 1.12 * top if top > 0 else 1.0)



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


def limit_cycle_plot(cycles, i=None, ax=None, *, orbit=None):
    """One limit cycle over one period: every wheelset's lateral displacement ``y_w1`` ..
    [mm] against time [s], the flange clearance marked.

    Parameters
    ----------
    cycles : LimitCycles, NonlinearCriticalSpeed or pandas.DataFrame
        From :func:`railss.limit_cycles` or :func:`railss.nonlinear_critical_speed`; or the
        cycles' ``to_pandas()`` (read back from a file) when ``orbit`` is given.
    i : int, optional
        The row of the table to draw; default :func:`railss.hunting.hunting_cycle`: the stable
        cycle nearest the middle between the nonlinear and the linear critical speeds, where
        the linear model says the vehicle is stable but it hunts on this cycle.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on.
    orbit : control.TimeResponseData, optional
        Row ``i``'s periodic solution, ``cycles.orbit(i)``, when already computed (the
        report's); else it is computed here (one period of :func:`railss.simulate_nonlinear`).

    Returns
    -------
    matplotlib.figure.Figure
        Each wheelset's line has gid ``"y_w1"`` .. (x: time [s], y: displacement [mm]), the
        flange clearance's lines gid ``"flange"``.

    Raises
    ------
    ValueError
        No stable cycle to draw by default, a row not in the table, a table without orbits
        and no ``orbit``.
    """
    from .hunting import hunting_cycle  # the report's choice of cycle, one policy for both

    linear = None
    if hasattr(cycles, "cycles"):  # a NonlinearCriticalSpeed
        if cycles.cycles is None:
            raise ValueError("limit_cycle_plot: a ramp-down result has no limit cycles; give "
                             "railss.limit_cycles's result or the continuation's")
        if i is None:
            i = hunting_cycle(cycles)
        linear, cycles = cycles.linear_speed, cycles.cycles
    table = (cycles if isinstance(cycles, pd.DataFrame) else cycles.to_pandas()).reset_index(
        drop=True)
    if not {"speed", "period", "stable", "kind"} <= set(table.columns):
        raise ValueError("limit_cycle_plot: give railss.limit_cycles's result, "
                         "railss.nonlinear_critical_speed's or the cycles' to_pandas(); got a "
                         f"table with columns {list(table.columns)}")
    if i is None:
        i = hunting_cycle(table)
        if i is None:
            raise ValueError("limit_cycle_plot: no stable cycle to draw (none on the branches "
                             "found); give i= to draw an unstable one")
    i = _validate.count(i, "i", minimum=0)
    if i >= len(table):
        raise ValueError(f"i must be a row of the table, 0 .. {len(table) - 1}, got {i}")
    if orbit is None:
        if isinstance(cycles, pd.DataFrame):
            raise ValueError("limit_cycle_plot: a table read back from a file has no orbits; "
                             "give orbit= (LimitCycles.orbit(i)) or the LimitCycles")
        orbit = cycles.orbit(i)
    labels = list(orbit.output_labels)
    wheelsets = sorted((name for name in labels if re.fullmatch(r"y_w\d+", name)),
                       key=lambda name: int(name[3:]))
    if not wheelsets:
        raise ValueError(f"limit_cycle_plot: the orbit has no wheelset displacement y_w1 ..; "
                         f"its outputs are {labels}")
    row = table.iloc[i]
    speed, period = float(row["speed"]), float(row["period"])
    fig, ax = figure_and_axes(ax, (9.5, 5.0))
    time = np.asarray(orbit.time, dtype=float)
    for k, name in enumerate(wheelsets):
        # each later wheelset thinner and dashed: in-phase bogies' wheelsets coincide
        line, = ax.plot(time, 1000.0 * np.asarray(orbit.outputs[labels.index(name)]),
                        color=f"C{k}", linewidth=max(2.8 - 0.55 * k, 0.8),
                        linestyle=("-", "--", "-.", ":")[k % 4],
                        label=f"wheelset {name[3:]} ({name})")
        line.set_gid(name)
    clearance = context_value(table, "flange_clearance")
    if clearance is not None and math.isfinite(float(clearance)):
        for sign in (1, -1):
            line = ax.axhline(sign * 1000.0 * float(clearance), color="0.4", linestyle="--",
                              linewidth=0.9, label=(f"flange clearance \u00b1"
                                                    f"{1000.0 * float(clearance):.1f} mm"
                                                    if sign > 0 else None))
            line.set_gid("flange")
    ax.axhline(0.0, color="0.75", linewidth=0.6)
    ax.set_xlim(time[0], time[-1])
    ax.set_xlabel("time over one period [s]")
    ax.set_ylabel("lateral displacement of the wheelsets [mm]")
    stable = str(row["stable"]).lower() in ("true", "1")
    vehicle = context_value(table, "vehicle", "")
    if linear is None:
        linear = context_value(table, "linear_speed")
    where = ""
    if linear is not None and math.isfinite(float(linear)):
        gap = float(linear) - speed
        where = (f", {gap:.2f} m/s below the linear critical speed" if gap > 0 else
                 f", {-gap:.2f} m/s above the linear critical speed")
    ax.set_title(f"{vehicle + ': ' if vehicle else ''}{'stable' if stable else 'unstable'} "
                 f"limit cycle at {_speed_text(speed)}{where}\nperiod {period:.4f} s "
                 f"({1.0 / period:.3f} Hz), largest |y_w1| "
                 f"{1000.0 * float(row['amplitude']):.2f} mm (row {i} of the table)",
                 fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    return fig
