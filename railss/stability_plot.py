"""Plots of the stability analysis: root locus versus speed, pole map, damping, sweeps, maps.

Compute, then plot: every function takes the result objects of :mod:`railss.stability` (or a
vehicle and a speed, for the pole map), or the table results' ``to_pandas()`` read back from a
CSV file (their context is in constant columns), and computes nothing a user could not get from
that API; each takes ``ax=`` and returns its matplotlib Figure. docs/stability.md shows what
each plot is for.
"""

import math

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.collections import LineCollection
from matplotlib.colors import Normalize, TwoSlopeNorm
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from . import stability
from ._plotting import figure_and_axes
from ._results import context_value
from .stability import damping_ratio
from .vehicle_file import load_vehicle

__all__ = ["critical_speed_plot", "critical_speed_sweep_plot", "damping_plot",
           "pole_locus_plot", "pole_map_plot", "sensitivity_plot", "stability_map_plot"]

KMH = 3.6  # km/h per m/s
_FOCUS_DAMPING = 0.5  # default view: the poles with a damping ratio below this


def _kmh(axis, which, label="speed"):
    """Add a km/h scale to a speed axis in m/s (``which``: "x" or "y" of ``axis``)."""
    convert = (lambda v: v * KMH, lambda k: k / KMH)
    if which == "x":
        extra = axis.secondary_xaxis("top", functions=convert)
        extra.set_xlabel(f"{label} [km/h]")
    else:
        extra = axis.secondary_yaxis("right", functions=convert)
        extra.set_ylabel(f"{label} [km/h]")
    return extra


def _speed_text(speed):
    return f"{speed:.1f} m/s ({speed * KMH:.1f} km/h)"


def _focus(values, damping=_FOCUS_DAMPING):
    """Axis limits around the poles of damping ratio below ``damping`` (upper half-plane).

    Heavily damped creep poles lie hundreds of 1/s to the left; they are left out of the view,
    not out of the data.
    """
    values = np.asarray(values).ravel()
    near = values[damping_ratio(values) < damping]
    if near.size == 0:
        near = values
    left = min(near.real.min(), -1.0)
    right = max(near.real.max(), 0.0)
    top = max(near.imag.max(), 1.0)
    pad = 0.08 * (right - left)
    return (left - pad, right + pad), (-0.04 * top, 1.06 * top)


def _mode_colours(labels):
    """One colour per mode label, in order of first appearance (tab10, then tab20's pale half)."""
    palette = list(plt.cm.tab10.colors) + list(plt.cm.tab20.colors[1::2])
    colours = {}
    for label in labels:
        colours.setdefault(label, palette[len(colours) % len(palette)])
    return colours


def _branch_styles(locus):
    """``(colour, linestyle)`` of every branch of a locus, the same in every plot of it.

    One colour per mode label (:func:`_mode_colours`, the least damped first); a second or third branch of the same
    label (in the same half-plane: a pole and its conjugate look alike) gets a colour of its
    own and a dashed or dotted line, so that no two branches look alike.
    """
    keys, seen, least = [], {}, {}
    for branch, label, damping in zip(locus.poles.T, locus.labels, locus.damping_ratio.T):
        half = label, bool(np.mean(branch.imag) >= 0)
        seen[half] = seen.get(half, -1) + 1
        keys.append((label, seen[half]))
        least[keys[-1]] = min(least.get(keys[-1], np.inf), float(np.nanmin(damping)))
    # The strong colours first to the least damped branches: those a reader looks for.
    colours = _mode_colours(sorted(least, key=lambda key: (least[key], keys.index(key))))
    return [(colours[key], ["-", "--", ":", "-."][key[1] % 4]) for key in keys]


_MOVES = 0.01  # a branch whose part in view spans less than this (axes fraction) is a dot
_COVERED = 0.004  # a branch within this (axes fraction) of another everywhere is under it
_ON_AXIS = 0.05  # a real pole's branch, drawn on the real axis, shows if it spans this


def _to_axes(points, xlim, ylim):
    """Complex poles as (n, 2) axes-fraction coordinates of a view."""
    return np.column_stack([(points.real - xlim[0]) / (xlim[1] - xlim[0]),
                            (points.imag - ylim[0]) / (ylim[1] - ylim[0])])


def _distance_to_path(points, path):
    """Distance of each of ``points`` (n, 2) to the polyline ``path`` (m, 2)."""
    a, b = path[:-1], path[1:]
    if len(a) == 0:
        return np.linalg.norm(points - path[0], axis=1)
    ab = b - a
    length = np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300)
    t = np.clip(np.einsum("pij,ij->pi", points[:, None, :] - a[None], ab) / length, 0, 1)
    nearest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(points[:, None, :] - nearest, axis=2).min(axis=1)


def branches_in_view(locus, xlim, ylim):
    """The branches a reader can see in a view of the locus: ``{branch: under}``.

    A branch is in view when its part inside the limits (upper half-plane) is a line, not a
    dot (it spans at least ``_MOVES`` of the axes; a real pole's, on the real axis and its
    line, ``_ON_AXIS``); ``under`` is True for a branch that lies
    everywhere within ``_COVERED`` of another one in view (the two coincide): it is drawn
    wider, beneath it, so that both show.
    """
    shown = {}
    for b, branch in enumerate(locus.poles.T):
        inside = ((branch.real >= xlim[0]) & (branch.real <= xlim[1])
                  & (branch.imag >= max(ylim[0], 0.0)) & (branch.imag <= ylim[1]))
        if not inside.any():
            continue
        points = _to_axes(branch[inside], xlim, ylim)
        on_axis = np.all(np.abs(branch[inside].imag) / (ylim[1] - ylim[0]) < _COVERED)
        if np.ptp(points, axis=0).max() >= (_ON_AXIS if on_axis else _MOVES):
            shown[b] = points
    under = {}
    for b, points in shown.items():
        under[b] = any(not under.get(other, False) and other != b
                       and _distance_to_path(points, shown[other]).max() < _COVERED
                       for other in shown if other not in under or other < b)
    return under


def _crossing_markers(ax, critical, xlim, ylim):
    """Mark every crossing of the critical-speed result on the imaginary axis, each with its
    own marker and note: the critical speed (the first crossing into Re s > 0) a star, the
    others numbered triangles (up: into Re s > 0 as the speed rises, down: out of it). The
    markers are made small enough not to cover one another where crossings lie close.
    """
    table = getattr(critical, "crossings", None)
    table = None if table is None else table.to_pandas()
    rows = [] if table is None else list(table[table.frequency > 0].itertuples())
    rows.sort(key=lambda row: row.frequency)
    omegas = np.array([2 * np.pi * row.frequency for row in rows])
    height = ax.get_position().height * ax.figure.get_figheight() * 72  # axes height [pt]
    at = (omegas - ylim[0]) / (ylim[1] - ylim[0]) * height  # [pt] from the bottom
    gaps = np.diff(at)
    size = float(np.clip(0.9 * gaps.min(), 6.0, 13.0)) if len(gaps) else 13.0
    placed = -np.inf
    for k, (row, omega, y) in enumerate(zip(rows, omegas, at)):
        first = critical.status == "critical" and row.speed == critical.speed
        into = row.direction > 0
        colour = "crimson" if into else "seagreen"
        face = "gold" if first else colour
        what = ("critical speed: first crossing into Re s > 0" if first else
                f"{'into' if into else 'out of'} Re s > 0")
        line, = ax.plot(0.0, omega, "*" if first else ("^" if into else "v"), color=face,
                        markersize=size, markeredgecolor="k", markeredgewidth=0.6,
                        zorder=6 if first else 5, linestyle="", label=f"{k + 1}: {what}")
        line.set_gid("crossing")
        text = (f"{k + 1}: {_speed_text(row.speed)}, {row.frequency:.2f} Hz"
                + (f"\ncritical speed, {critical.mode}" if first else
                   f"\n{what}, {row.mode}" if getattr(row, "mode", None) else f"\n{what}"))
        placed = max(y + 14.0, placed + 34.0)  # two lines of 8 pt text, one above the other
        ax.annotate(text, (0.0, omega), xytext=(-14, placed - y), textcoords="offset points",
                    ha="right", va="bottom", fontsize=8,
                    bbox=dict(boxstyle="round", facecolor="white", alpha=0.9,
                              edgecolor=colour),
                    arrowprops=dict(arrowstyle="->", color=colour))


def pole_locus_plot(locus, ax=None, xlim=None, ylim=None, color="mode", cmap="viridis"):
    """Root locus versus speed: every branch drawn, every crossing of the axis marked.

    Parameters
    ----------
    locus : PoleLocus
        From :func:`railss.pole_locus`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on; a new figure otherwise.
    xlim, ylim : (float, float), optional
        Limits of the real [1/s] and imaginary [rad/s] axes; by default the upper half-plane
        around the poles with damping ratio below 0.5.
    color : {"mode", "speed"}
        ``"mode"``: one colour per mode label (a branch is one physical mode: it is followed by
        its eigenvector; a second branch of the same label in a shade of it, dashed), the
        legend naming the branches in view (those that are more than a dot there), a cross at
        the lowest speed and a dot at the highest; ``"speed"``: every branch coloured by speed,
        with a colour bar.
    cmap : str
        Colour map of the speed (``color="speed"``).

    Returns
    -------
    matplotlib.figure.Figure
        Each crossing is a marker line of gid ``"crossing"``, numbered in its legend entry
        and its note.
    """
    if color not in ("mode", "speed"):
        raise ValueError(f"color must be 'mode' or 'speed', got {color!r}")
    fig, ax = figure_and_axes(ax, (9.5, 6.5) if color == "mode" else (8.5, 6.0))
    speeds = locus.speeds
    default_x, default_y = _focus(locus.poles)
    xlim, ylim = xlim or default_x, ylim or default_y
    norm = Normalize(speeds[0], speeds[-1])
    middle = 0.5 * (speeds[1:] + speeds[:-1])
    styles = _branch_styles(locus)
    in_view = branches_in_view(locus, xlim, ylim)
    for b, (branch, label) in enumerate(zip(locus.poles.T, locus.labels)):
        points = np.column_stack([branch.real, branch.imag])
        segments = np.stack([points[:-1], points[1:]], axis=1)
        if color == "speed":
            lines = LineCollection(segments, cmap=cmap, norm=norm, linewidth=1.6)
            lines.set_array(middle)
        else:
            under = in_view.get(b, False)
            colour, style = styles[b]
            lines = LineCollection(segments, colors=[colour], linewidth=4.5 if under else 1.8,
                                   linestyles=style, zorder=1.5 if under else 2,
                                   label=f"branch {b}: {label}" if b in in_view else None)
        ax.add_collection(lines)
    ax.plot(locus.poles[0].real, locus.poles[0].imag, "x", color="0.3", markersize=5,
            label=f"poles at {speeds[0]:g} m/s")
    if color == "mode":
        ax.plot(locus.poles[-1].real, locus.poles[-1].imag, "o", color="0.3", markersize=3,
                label=f"poles at {speeds[-1]:g} m/s")
    ax.axvline(0.0, color="k", linewidth=0.8)
    ax.axhline(0.0, color="0.6", linewidth=0.6)
    if color == "speed":
        bar = fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap=cmap), ax=ax, pad=0.1)
        bar.set_label("speed [m/s]")
        extra = bar.ax.secondary_yaxis("left", functions=(lambda v: v * KMH, lambda k: k / KMH))
        extra.set_ylabel("speed [km/h]")
    ax.set_xlim(xlim)
    ax.set_ylim(ylim)
    _crossing_markers(ax, locus.critical, xlim, ylim)
    ax.set_xlabel("real part Re s [1/s]")
    ax.set_ylabel("imaginary part Im s [rad/s]")
    ax.set_title(f"{locus.vehicle}: poles versus speed, {speeds[0]:g}-{speeds[-1]:g} m/s")
    if color == "speed":
        ax.legend(loc="lower left", fontsize=9)
    else:
        ax.legend(loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8,
                  title="branches in view: mode label; crossings", title_fontsize=8)
    ax.grid(True, alpha=0.3)
    return fig


def _frame(result):
    """The DataFrame of a result (its ``to_pandas()``, context in constant columns) or the
    DataFrame given (one read back from CSV)."""
    return result if isinstance(result, pd.DataFrame) else result.to_pandas()


def _complex(values):
    """Complex poles from a column: as computed, or as text read back from CSV."""
    return np.array([complex(str(v).replace(" ", "")) if isinstance(v, str) else complex(v)
                     for v in values])


def pole_map_plot(modes, v=None, ax=None, labels=3, **kwargs):
    """python-control's pole-zero plot of the vehicle at one speed, least damped modes named.

    Parameters
    ----------
    modes : ModeTable or pandas.DataFrame or Vehicle or str
        The modes at one speed (:func:`railss.modes`, or its ``to_pandas()`` read back from a
        file, with the constant columns ``vehicle`` and ``speed`` [m/s]); or a vehicle (a
        Vehicle, a preset name or a TOML file path), whose modes at ``v`` are computed.
    v : float, optional
        Forward speed [m/s], > 0: only with a vehicle.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on.
    labels : int
        Name this many least damped oscillatory modes.
    **kwargs
        Passed to ``control.pole_zero_plot`` (``xlim`` [1/s], ``ylim`` [rad/s], ``grid``, ...);
        by default the view is the upper half-plane around the poles of damping ratio < 0.5.

    Returns
    -------
    matplotlib.figure.Figure
        Every pole (a pair drawn at ``s`` and its conjugate).
    """
    import control

    if isinstance(modes, (pd.DataFrame, stability.ModeTable)):
        if v is not None:
            raise TypeError("pole_map_plot: v is the speed of a vehicle; a table of modes "
                            "has its own")
        table = _frame(modes)
    else:
        if v is None:
            raise TypeError("pole_map_plot: give the modes (railss.modes) or a vehicle and "
                            "a speed v [m/s]")
        table = stability.modes(load_vehicle(modes), v).to_pandas()
    name = context_value(table, "vehicle", "")
    speed = float(context_value(table, "speed", math.nan))
    upper = _complex(table["pole"])
    values = np.concatenate([upper, upper[upper.imag > 0].conj()])
    data = control.PoleZeroData(values, np.array([], dtype=complex),
                                sysname=f"{name} at {speed:g} m/s")
    default_x, default_y = _focus(values)
    kwargs.setdefault("xlim", default_x)
    kwargs.setdefault("ylim", (default_y[0], default_y[1] * 1.3))  # a band for the names
    title = kwargs.pop("title", f"{name}: poles at {_speed_text(speed)}")
    if ax is None:
        _, ax = figure_and_axes(None, (8.0, 6.0))
    control.pole_zero_plot(data, ax=ax, title=title, **kwargs)
    ax.set_title(title)
    ax.axvline(0.0, color="k", linewidth=0.8)
    ax.axhline(0.0, color="0.6", linewidth=0.6)
    ax.grid(True, alpha=0.3)
    table = table.assign(pole=upper)
    named = table[table.damped_frequency_hz > 0].nsmallest(labels, "damping_ratio")
    named = named.iloc[np.argsort(named.pole.to_numpy().real, kind="stable")]  # no crossings
    for k, (_, row) in enumerate(named.iterrows()):
        ax.annotate(f"{row.label}\n{row.damped_frequency_hz:.2f} Hz, damping ratio "
                    f"{row.damping_ratio:.3g}", (row.pole.real, row.pole.imag),
                    xytext=(0.01 + k / max(labels, 1), 0.98), textcoords="axes fraction",
                    va="top", fontsize=8, arrowprops=dict(arrowstyle="->", color="0.4"),
                    bbox=dict(boxstyle="round", facecolor="white", alpha=0.85))
    ax.set_xlabel("real part Re s [1/s]")
    ax.set_ylabel("imaginary part Im s [rad/s]")
    return ax.figure


def damping_plot(locus, ax=None, max_damping=0.5):
    """Damping ratio and frequency of each mode versus speed, one line per branch.

    Colours and line styles are the branches' in :func:`pole_locus_plot` (the mode label's
    colour; a second branch of the same label a shade of it, dashed). A branch that lies on
    another one all along (in both axes) is drawn wider, beneath it, so that both show.
    Sharp bends where the frequencies of two modes meet (e.g. the kinematic frequency of
    hunting, rising with speed, passing a carbody mode's at 5-15 m/s) are the modes
    coupling there, not the speed grid: a finer grid draws the same bends.

    Parameters
    ----------
    locus : PoleLocus
        From :func:`railss.pole_locus`.
    ax : pair of matplotlib.axes.Axes, optional
        Axes for the damping ratio and the frequency (sharing the speed axis).
    max_damping : float
        Show only the oscillatory branches (Im s > 0) whose damping ratio falls below this
        somewhere in the range [-].

    Returns
    -------
    matplotlib.figure.Figure
    """
    if ax is None:
        fig, ax = plt.subplots(2, 1, sharex=True, figsize=(9.0, 7.0), layout="constrained")
    fig = ax[0].figure
    top, bottom = ax
    damping, frequency = locus.damping_ratio, locus.damped_frequency_hz
    show = [b for b in range(locus.poles.shape[1])
            if np.mean(locus.poles[:, b].imag) > 0 and damping[:, b].min() < max_damping]
    handles = []
    styles = _branch_styles(locus)  # the same as pole_locus_plot's
    low = max(damping[:, show].min() * 1.1, -1.0) if show else -0.1
    span_d = max_damping - low
    span_f = max(float(np.nanmax(frequency[:, show])), 1e-9) if show else 1.0
    under = set()
    for b in show:  # lies on another shown branch (not itself beneath one) everywhere
        if any(other != b and other not in under
               and np.nanmax(np.abs(damping[:, b] - damping[:, other])) < _COVERED * span_d
               and np.nanmax(np.abs(frequency[:, b] - frequency[:, other])) < _COVERED * span_f
               for other in show):
            under.add(b)
    for b in show:
        label = locus.labels[b]
        colour, style = styles[b]
        width, order = (4.5, 1.5) if b in under else (1.6, 2)
        oscillating = np.where(locus.poles[:, b].imag > 0, 1.0, np.nan)
        line, = top.plot(locus.speeds, damping[:, b] * oscillating, color=colour,
                         linestyle=style, linewidth=width, zorder=order,
                         label=f"branch {b}: {label}")
        bottom.plot(locus.speeds, frequency[:, b] * oscillating, color=colour,
                    linestyle=style, linewidth=width, zorder=order)
        handles.append(line)
    top.axhline(0.0, color="k", linewidth=0.8)
    critical = locus.critical
    for axis in ax:
        axis.grid(True, alpha=0.3)
        if critical.status == "critical":
            axis.axvline(critical.speed, color="crimson", linestyle=":", linewidth=1.2)
    if critical.status == "critical":
        handles.append(Line2D([], [], color="crimson", linestyle=":",
                              label=f"critical speed {_speed_text(critical.speed)}"))
    top.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8,
               title="branch: mode label", title_fontsize=8)
    top.set_ylabel("damping ratio [-]")
    top.set_ylim(low, max_damping)
    bottom.set_ylabel("damped frequency [Hz]")
    bottom.set_xlabel("speed [m/s]")
    _kmh(top, "x")
    top.set_title(f"{locus.vehicle}: modes with damping ratio below {max_damping:g}")
    return fig


def critical_speed_plot(result, ax=None):
    """The speed axis of a critical-speed search: every crossing of the imaginary axis marked
    at its speed and frequency and labelled with its mode, the intervals of instability shaded.

    Parameters
    ----------
    result : CriticalSpeed or CrossingTable or pandas.DataFrame
        From :func:`railss.critical_speed` (its intervals of instability are shaded, its
        critical speed starred), or the crossings alone: :func:`railss.hopf_crossings`, or
        their ``to_pandas()`` read back from a file (context from the constant columns
        ``vehicle``, ``v_min``, ``v_max`` [m/s] and ``method``). The crossings alone do not
        say how many poles are unstable at ``v_min``, so nothing is shaded then.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on.

    Returns
    -------
    matplotlib.figure.Figure
        Each crossing is one marker line of gid ``"crossing"`` (x: speed [m/s], y: frequency
        [Hz]): a triangle up into Re s > 0 as the speed rises, down out of it, a star at the
        critical speed.
    """
    critical = result if isinstance(result, stability.CriticalSpeed) else None
    if critical is not None:
        table = (pd.DataFrame(columns=["speed", "frequency", "direction", "mode", "kind"])
                 if critical.crossings is None else critical.crossings.to_pandas())
        vehicle, method = critical.vehicle or "", critical.method
        v_min, v_max, intervals = critical.v_min, critical.v_max, critical.intervals
    else:
        table = _frame(result)
        if not {"speed", "frequency", "direction", "mode"} <= set(table.columns):
            raise ValueError("critical_speed_plot: give a CriticalSpeed (railss.critical_speed)"
                             ", the crossings of railss.hopf_crossings or their to_pandas(); "
                             f"got a table with columns {list(table.columns)}")
        vehicle, method = context_value(table, "vehicle", ""), context_value(table, "method", "")
        speeds = table["speed"].to_numpy(float)
        v_min = float(context_value(table, "v_min", speeds.min() if len(speeds) else 0.0))
        v_max = float(context_value(table, "v_max", speeds.max() if len(speeds) else 1.0))
        intervals = None
    fig, ax = figure_and_axes(ax, (9.5, 5.5))
    handles = []
    for start, end in intervals or ():
        ax.axvspan(start, end, color="crimson", alpha=0.12, linewidth=0)
    if intervals:
        handles.append(Patch(color="crimson", alpha=0.12,
                             label="unstable: a pole in Re s > 0"))
    top = float(table["frequency"].max()) if len(table) else 0.0
    first = (critical.speed if critical is not None and critical.status == "critical"
             else None)
    styles = {1: ("^", "crimson", "into Re s > 0 as the speed rises"),
              -1: ("v", "seagreen", "out of Re s > 0 as the speed rises")}
    shown = set()
    for k, row in enumerate(table.itertuples()):
        marker, colour, text = styles[1 if row.direction > 0 else -1]
        star = first is not None and row.speed == first
        ax.axvline(row.speed, color=colour, linestyle=":", linewidth=0.8, zorder=1)
        line, = ax.plot([row.speed], [row.frequency], "*" if star else marker, color=colour,
                        markersize=16 if star else 10, markeredgecolor="k", zorder=5,
                        linestyle="")
        line.set_gid("crossing")
        if star:
            handles.append(Line2D([], [], marker="*", color=colour, markeredgecolor="k",
                                  markersize=12, linestyle="",
                                  label=f"critical speed {_speed_text(row.speed)}"))
        elif row.direction not in shown:
            shown.add(row.direction)
            handles.append(Line2D([], [], marker=marker, color=colour, markeredgecolor="k",
                                  markersize=8, linestyle="", label=f"crossing {text}"))
        kind = f"{row.frequency:.2f} Hz" if row.frequency > 0 else "real pole, 0 Hz"
        right = row.speed > 0.5 * (v_min + v_max)  # the text on the side with room
        ax.annotate(f"{row.mode}\n{kind}, {row.speed:.1f} m/s", (row.speed, row.frequency),
                    xytext=(-8 if right else 8, 12 + 24 * (k % 4)), textcoords="offset points",
                    ha="right" if right else "left", fontsize=8,
                    bbox=dict(boxstyle="round", facecolor="white", alpha=0.85),
                    arrowprops=dict(arrowstyle="-", color="0.5"))
    if not len(table):
        ax.text(0.5, 0.5, "no pole crosses the imaginary axis in the range",
                transform=ax.transAxes, ha="center", va="center")
    if intervals is None:
        handles.append(Line2D([], [], linestyle="", label="crossings only: the intervals of "
                              "instability\nneed the count of unstable poles, not shaded\n"
                              "(railss.critical_speed shades them)"))
    ax.set_xlim(v_min, v_max)
    ax.set_ylim(0.0, 1.5 * top if top > 0 else 1.0)
    ax.set_xlabel("speed [m/s]")
    _kmh(ax, "x")
    ax.set_ylabel("frequency of the crossing pole |Im s|/2\u03c0 [Hz]")
    how = {"exact": "exact crossings", "grid": "grid search"}.get(method, method)
    title = f"{vehicle}: crossings of the imaginary axis, {v_min:g}-{v_max:g} m/s"
    title += f" ({how})" if how else ""
    if critical is not None and critical.status != "critical":
        title += ("\nstable over the whole range" if critical.status == "stable" else
                  f"\nunstable already at {v_min:g} m/s ({critical.mode})")
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    if handles:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8)
    return fig


def critical_speed_sweep_plot(sweep, ax=None):
    """Critical speed versus a parameter (the seed paper's section 5 study: conicity).

    Parameters
    ----------
    sweep : CriticalSpeedSweep or pandas.DataFrame
        From :func:`railss.critical_speed_sweep`, or its ``to_pandas()`` read back from a
        file: its ``parameter``, ``unit``, ``description``, ``vehicle``, ``v_min`` and
        ``v_max`` [m/s] are read from constant columns of those names (the labels are left
        out where it has none).
    ax : matplotlib.axes.Axes, optional
        Axes to draw on.

    Returns
    -------
    matplotlib.figure.Figure
    """
    sweep = _frame(sweep)
    fig, ax = figure_and_axes(ax, (8.0, 5.5))
    parameter, unit = context_value(sweep, "parameter", "value"), context_value(sweep, "unit", "")
    critical = sweep[sweep.status == "critical"]
    ax.plot(critical.value, critical.critical_speed, color="0.5", linewidth=1.0, zorder=1)
    for k, (mode, rows) in enumerate(critical.groupby("mode", sort=False)):
        ax.plot(rows.value, rows.critical_speed, "o", color=f"C{k}", markersize=5,
                label=f"crossing mode: {mode}")
    for status, marker, where in (("stable", "^", "v_max"), ("unstable", "v", "v_min")):
        rows, at = sweep[sweep.status == status], context_value(sweep, where)
        if len(rows) and at is not None:
            ax.plot(rows.value, np.full(len(rows), at), marker, color="0.3",
                    linestyle="", label=f"{status} over the whole range")
    ax.set_xlabel(f"{context_value(sweep, 'description', '')} {parameter} [{unit}]".strip())
    ax.set_ylabel("critical speed [m/s]")
    _kmh(ax, "y", "critical speed")
    ax.set_title(f"{context_value(sweep, 'vehicle', '')}: linear critical speed versus {parameter}")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=9)
    return fig


def _two_sided_ticks(low, high, steps_per_tick=3):
    """Round colour-bar ticks for data from ``low`` to ``high`` about zero, each side of zero
    on its own scale: ``(ticks, levels)``, the levels ``steps_per_tick`` per tick interval
    from a round value at or below ``low`` (at most 0) to one at or above ``high``."""
    from matplotlib.ticker import MaxNLocator

    low, high = min(low, -1e-6), max(high, 1e-6)
    locator = MaxNLocator(nbins=5, steps=[1, 2, 2.5, 5, 10])
    below = locator.tick_values(low, 0.0)
    below = below[below <= 0]
    below = below[np.searchsorted(below, low, side="right") - 1:]  # from the tick below low
    above = locator.tick_values(0.0, high)
    above = above[above >= 0]
    above = above[:np.searchsorted(above, high, side="left") + 1]  # to the tick above high
    ticks = np.unique(np.round(np.r_[below, above], 12))
    levels = np.unique(np.concatenate([np.linspace(a, b, steps_per_tick + 1)
                                       for a, b in zip(ticks[:-1], ticks[1:])]))
    return ticks, levels


def stability_map_plot(smap, ax=None, quantity="min_damping", sweep=None):
    """The stability map as a filled contour, with the stability boundary on it.

    Parameters
    ----------
    smap : StabilityMap
        From :func:`railss.stability_map`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on.
    quantity : {"min_damping", "max_real"}
        Fill with the least damping ratio [-] or the largest real part [1/s].
    sweep : CriticalSpeedSweep or pandas.DataFrame, optional
        A :func:`railss.critical_speed_sweep` over the same parameter (or its
        ``to_pandas()``), drawn as points.

    Returns
    -------
    matplotlib.figure.Figure
    """
    names = {"min_damping": "least damping ratio [-]", "max_real": "largest real part [1/s]"}
    if quantity not in names:
        raise ValueError(f"quantity must be one of {tuple(names)}, got {quantity!r}")
    fig, ax = figure_and_axes(ax, (8.5, 6.0))
    data = getattr(smap, quantity)
    # Each side of zero its own scale (TwoSlopeNorm), with round ticks on each side.
    ticks, levels = _two_sided_ticks(float(np.min(data)), float(np.max(data)))
    cmap = "RdBu" if quantity == "min_damping" else "RdBu_r"  # unstable is red
    filled = ax.contourf(smap.speeds, smap.values, data, levels=levels, cmap=cmap,
                         norm=TwoSlopeNorm(0.0, levels[0], levels[-1]))
    bar = fig.colorbar(filled, ax=ax, ticks=ticks)
    bar.set_label(names[quantity])
    if np.any(smap.growth > 0) and np.any(smap.growth <= 0):
        ax.contour(smap.speeds, smap.values, smap.growth, levels=[0.0], colors="k",
                   linewidths=1.8)
    handles = [Line2D([], [], color="k", linewidth=1.8,
                      label="stability boundary (a pole on the imaginary axis)")]
    if sweep is not None:
        sweep = _frame(sweep)
        points = sweep[sweep.status == "critical"]
        ax.plot(points.critical_speed, points.value, "o", color="gold", markeredgecolor="k",
                markersize=4)
        handles.append(Line2D([], [], marker="o", color="gold", markeredgecolor="k",
                              linestyle="", label="critical speed (refined)"))
    # Below the axes: inside, any corner would cover part of the map.
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncols=2,
              fontsize=9, frameon=False)
    ax.set_xlabel("speed [m/s]")
    ax.set_ylabel(f"{smap.description} {smap.parameter} [{smap.unit}]".strip())
    _kmh(ax, "x")
    ax.set_title(f"{smap.vehicle}: stability over speed and {smap.parameter} "
                 "(unstable where red)")
    return fig


def sensitivity_plot(table, ax=None, top=12):
    """Tornado chart: change of the critical speed for a small change of each parameter.

    Parameters
    ----------
    table : SensitivityTable or pandas.DataFrame
        From :func:`railss.sensitivity`, or its ``to_pandas()`` read back from a file: the
        baseline critical speed [m/s] and the relative step [-] are read from its constant
        columns ``base_critical_speed`` and ``rel_step``; given one, the other follows from
        the columns ``sensitivity = (plus - minus) / (2 rel_step base)``.
    ax : matplotlib.axes.Axes, optional
        Axes to draw on.
    top : int
        Show the ``top`` parameters of largest ``|sensitivity|``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    table = _frame(table)
    rows = table.dropna(subset=["sensitivity"]).head(top).iloc[::-1]
    fig, ax = figure_and_axes(ax, (9.0, 0.45 * len(rows) + 2.0))
    base, step = _sensitivity_context(table)
    minus = (rows.critical_speed_minus - base) / base * 100
    plus = (rows.critical_speed_plus - base) / base * 100
    where = np.arange(len(rows))
    ax.barh(where, minus, color="C0", label=f"parameter -{step * 100:g} %")
    ax.barh(where, plus, color="C3", label=f"parameter +{step * 100:g} %")
    ax.set_yticks(where, [f"{p} ({d})" for p, d in zip(rows.parameter, rows.description)],
                  fontsize=8)
    ax.axvline(0.0, color="k", linewidth=0.8)
    reach = max(float(np.nanmax(np.abs(np.r_[minus, plus]))), 1e-9)
    for y, (s, m, p) in enumerate(zip(rows.sensitivity, minus, plus)):
        ax.text(max(m, p) + 0.04 * reach, y, f"{s:+.3f}", va="center", fontsize=8)
    ax.set_xlim(-1.25 * reach, 1.25 * reach)
    ax.set_xlabel("change of the critical speed [%]")
    ax.set_title(f"{context_value(table, 'vehicle', '')}: sensitivity of the critical speed "
                 f"v_cr = {_speed_text(base)}\nnumbers: elasticity (relative change of v_cr per "
                 "relative change of the parameter)", fontsize=10)
    ax.legend(loc="lower right", fontsize=8)
    ax.grid(True, axis="x", alpha=0.3)
    return fig


def _sensitivity_context(table):
    """``(baseline critical speed [m/s], relative step [-])`` of a sensitivity table."""
    base = context_value(table, "base_critical_speed")
    step = context_value(table, "rel_step")
    rows = table.dropna(subset=["critical_speed_minus", "critical_speed_plus", "sensitivity"])
    rows = rows[rows.sensitivity != 0]
    spread = (rows.critical_speed_plus - rows.critical_speed_minus) / (2 * rows.sensitivity)
    if base is None and step is not None and len(rows):
        base = float(np.median(spread)) / step  # spread = rel_step * base on every row
    elif step is None and base is not None and len(rows):
        step = float(np.median(spread)) / base
    if base is None or step is None:
        raise ValueError("sensitivity_plot: the table has neither a base_critical_speed nor a "
                         "rel_step column: give the result of railss.sensitivity (or its "
                         "to_pandas()), or add the column base_critical_speed [m/s]")
    return float(base), float(step)
