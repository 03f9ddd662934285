"""Plots of the contact geometry: profiles, rolling-radius difference, conicity, critical speed.

Compute, then plot: every function takes the results of :mod:`railss.contact` (or their
``to_pandas()`` frames read back from CSV: the set-up is in their constant columns) and
computes nothing a user could not get from them; each takes ``ax=`` and returns its matplotlib
Figure. docs/contact.md shows what each plot is for.
"""


import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from ._plotting import figure_and_axes
from ._results import context_value
from .contact import inclination_text

__all__ = ["contact_geometry_plot", "equivalent_conicity_plot", "critical_speed_amplitude_plot",
           "profile_plot"]

MM = 1e3  # mm per m
KMH = 3.6  # km/h per m/s


def _setup(result):
    """``S1002 / 60E1 1:40, gauge 1435 mm, flange-back 1360 mm``, as far as it is known."""
    wheel, rail = context_value(result, "wheel"), context_value(result, "rail")
    pair = f"{wheel or '?'} / {rail or '?'}"
    inclination = context_value(result, "inclination")
    if inclination is not None:
        pair += f" {inclination_text(inclination)}"
    gauge, flange_back = context_value(result, "gauge"), context_value(result, "flange_back")
    if gauge is not None and flange_back is not None:
        pair += f", gauge {gauge * MM:g} mm, flange-back {flange_back * MM:g} mm"
    return pair


def contact_geometry_plot(geometry, ax=None):
    """Rolling-radius difference, contact angles, roll and contact points over ``y``.

    Parameters
    ----------
    geometry : ContactGeometry or pandas.DataFrame
        From :func:`railss.contact_geometry`, or its ``to_pandas()`` frame (e.g. read back
        from CSV).
    ax : sequence of 3 matplotlib Axes, optional
        The three panels (top to bottom); a single Axes draws only the rolling-radius
        difference. Default: a new figure of three panels.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if ax is None:
        fig, axes = plt.subplots(3, 1, figsize=(8.0, 9.0), sharex=True, layout="constrained")
    else:
        axes = list(np.ravel(np.asarray(ax, dtype=object)))
        if len(axes) not in (1, 3):
            raise ValueError(f"contact_geometry_plot draws 3 panels: give one Axes or 3, got "
                             f"{len(axes)}")
        fig = axes[0].figure
    y = geometry["y"].to_numpy() * MM
    delta_r = geometry["delta_r"].to_numpy() * MM
    panel = axes[0]
    panel.plot(y, delta_r, color="C0", label=r"$\Delta r = r_L - r_R$")
    two = geometry["two_point"].to_numpy(bool)
    if two.any():
        panel.plot(y[two], delta_r[two], "x", color="C3", label="two-point contact")
    flange = geometry["flange"].to_numpy(bool)
    if flange.any():
        panel.plot(y[flange], delta_r[flange], ".", color="0.4", markersize=3,
                   label="flange contact")
    panel.set_ylabel("rolling-radius difference [mm]")
    panel.legend(fontsize=9)
    panel.set_title(_setup(geometry))
    if len(axes) == 3:
        panel = axes[1]
        panel.plot(y, np.degrees(geometry["angle_left"]), label="left contact angle")
        panel.plot(y, np.degrees(geometry["angle_right"]), label="right contact angle")
        panel.plot(y, np.degrees(geometry["roll"]) * 10, "--", color="0.3",
                   label="wheelset roll x 10")
        panel.set_ylabel("angle [deg]")
        panel.legend(fontsize=9)
        panel = axes[2]
        panel.plot(y, geometry["wheel_left"] * MM,
                   label="on the left wheel (from its taping line)")
        panel.plot(y, geometry["rail_left"] * MM, label="on the left rail (from its centre line)")
        panel.set_ylabel("contact position [mm]\n(+ towards the field side)")
        panel.legend(fontsize=9)
    axes[-1].set_xlabel("lateral wheelset displacement y [mm] (to the left)")
    for panel in axes:
        panel.grid(True, alpha=0.3)
    return fig


def equivalent_conicity_plot(conicity, ax=None):
    """Equivalent conicity versus amplitude: EN 15302 integration and linear regression.

    Parameters
    ----------
    conicity : EquivalentConicity or pandas.DataFrame
        From :func:`railss.equivalent_conicity`, or its ``to_pandas()`` frame (e.g. read back
        from CSV).
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_and_axes(ax, (8.0, 5.0))
    amp = conicity["amplitude"] * MM
    ax.plot(amp, conicity["conicity"], "o-", markersize=3, label="EN 15302 (integration)")
    ax.plot(amp, conicity["conicity_regression"], "s--", markersize=3,
            label="linear regression of $\\Delta r$")
    ax.set_xlabel("wheelset lateral amplitude [mm]")
    ax.set_ylabel(r"equivalent conicity $\tan\gamma_e$ [-]")
    title = "equivalent conicity"
    if context_value(conicity, "wheel") is not None:
        title += f": {_setup(conicity)}"
    ax.set_title(title, fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=9)
    return fig


def critical_speed_amplitude_plot(table, ax=None, v_linear=None):
    """Critical speed (x) versus wheelset amplitude (y), like a bifurcation diagram.

    Parameters
    ----------
    table : AmplitudeSweep or pandas.DataFrame
        From :func:`railss.critical_speed_amplitude`, or its ``to_pandas()`` read back from a
        file (the title's ``vehicle``, ``wheel`` and ``rail`` from its constant columns).
    ax : matplotlib.axes.Axes, optional
    v_linear : float, optional
        The vehicle's own linear critical speed [m/s] (at its ``gamma``), drawn as the
        reference line; default the critical speed at the smallest amplitude.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if hasattr(table, "to_pandas"):  # the result, not a DataFrame read back from CSV
        table = table.to_pandas()

    def context(key):  # a constant column of to_pandas(), else ""
        values = table[key].dropna().unique() if key in table.columns else ()
        return str(values[0]) if len(values) == 1 else ""

    fig, ax = figure_and_axes(ax, (8.0, 5.0))
    ok = table["status"] == "critical"
    speed = table["critical_speed"][ok].astype(float)
    amp = table["amplitude"][ok] * MM
    ax.plot(speed, amp, "o-", markersize=3, label="linear critical speed at the equivalent "
                                                  "conicity of each amplitude")
    if v_linear is not None:
        ax.axvline(v_linear, color="0.5", linestyle=":",
                   label=f"the vehicle's linear critical speed: {v_linear:.1f} m/s")
    elif ok.any():
        smallest = speed.iloc[int(np.argmin(amp.to_numpy()))]
        ax.axvline(smallest, color="0.5", linestyle=":",
                   label=f"at the smallest amplitude: {smallest:.1f} m/s")
    ax.set_xlabel("critical speed [m/s]")
    top = ax.secondary_xaxis("top", functions=(lambda v: v * KMH, lambda k: k / KMH))
    top.set_xlabel("critical speed [km/h]")
    ax.set_ylabel("wheelset lateral amplitude [mm]")
    ax.set_title(f"{context('vehicle')}: critical speed versus amplitude "
                 f"({context('wheel')} / {context('rail')})", fontsize=10)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=9)
    return fig


def profile_plot(*profiles, ax=None):
    """Profiles as given (millimetres, each in its own coordinates).

    Parameters
    ----------
    *profiles : Profile or pandas.DataFrame
        Profiles (:func:`railss.wheel_profile`, :func:`railss.rail_profile`), or their
        ``to_pandas()`` frames (e.g. read back from CSV).
    ax : matplotlib.axes.Axes, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure_and_axes(ax, (8.0, 4.0))
    for profile in profiles:
        points = profile if isinstance(profile, pd.DataFrame) else profile.to_pandas()
        ax.plot(points["y"].to_numpy() * MM, points["z"].to_numpy() * MM,
                label=f"{context_value(points, 'name')} ({context_value(points, 'kind')})")
    ax.set_xlabel("lateral position [mm] (+ towards the field side)")
    ax.set_ylabel("height [mm]")
    ax.set_aspect("equal")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=9)
    return fig
