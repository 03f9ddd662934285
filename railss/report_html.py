"""The stability report: a results object in, one self-contained HTML page and its files out.

:func:`report` is the one-line convenience: it runs a :class:`railss.StabilityStudy` and
renders its results with :func:`write_report`, which computes nothing: it draws the results
with the ``*_plot`` functions, renders the page from the jinja2 templates shipped in
``railss/templates/`` and writes::

    DIR/report.html          one page: figures embedded as base64 PNG, no network access
    DIR/figures/NAME.png     every figure, also as NAME.svg
    DIR/data/NAME.csv        every table and curve shown, also as NAME.json
    DIR/data/summary.json    the headline numbers, versions and the reproducing command
    DIR/data/manifest.json   which figure shows which data files
    DIR/data/vehicle.toml    the vehicle exactly as analysed
    DIR/.railss-report       marker: this directory is a railss report

The report is built in a temporary directory beside ``DIR`` and moved into place only when
complete, so a failure never leaves half a report over a good one.

Its steps, for those who build on it (and the tests, which replace the drawing by a stand-in):
:data:`SECTIONS` (the section builders, in page order), :func:`save_figure` (one figure to its
PNG and SVG), :func:`render_page` (the page from the templates) and
:func:`reproducing_command` (the command line that makes the same report).

The module is named ``report_html`` (not ``report``) so that ``railss.report`` is the function
and hides no module: ``from railss import report`` and ``import railss.report_html`` both mean
one thing.
"""

import base64
import dataclasses
import importlib.metadata
import io
import json
import math
import platform
import re
import shlex
import sys
import time
from pathlib import Path

import jinja2
import matplotlib
import numpy as np
import pandas as pd
from matplotlib import pyplot as plt

from . import _files, contact_plot, hunting_plot, response_plot, stability_plot
from ._progress import progress_bar
from .config import defaults
from .response import CARBODY_OUTPUTS, WHEELSET_OUTPUTS
from .contact import inclination_text
from .stability.spectrum import zero_to_solver_accuracy
from .study import StabilityStudy
from .vehicle import CONTACT_DERIVED, PARAMETER_GROUPS, PARAMETER_UNITS
from .vehicle_file import load_vehicle, preset_names

__all__ = ["report", "write_report", "ReportError", "MARKER", "SECTIONS", "save_figure",
           "render_page", "reproducing_command"]

#: Name of the marker file that identifies a directory as a railss report.
MARKER = ".railss-report"
#: Words in a parameter's note that flag a value a reader must know was changed or doubted.
FLAGS = ("REPAIRED", "CALIBRATED", "SUSPECT", "PROVISIONAL")
_FLAG_RE = re.compile(r"\b(" + "|".join(FLAGS) + r")\b", re.IGNORECASE)
#: The flag of a contact key derived from the vehicle's wheel/rail pair (railss.contact):
#: set from :attr:`railss.Vehicle.contact_pair`, not from the note's words.
DERIVED_FLAG = "DERIVED"
_DERIVED_RE = re.compile(r"\b(" + "|".join(FLAGS + (DERIVED_FLAG,)) + r")\b", re.IGNORECASE)


class ReportError(_files.OutputError):
    """The report cannot be written where asked (a non-report directory, a file in the way)."""


# -- the pieces of a page --------------------------------------------------------------------

@dataclasses.dataclass
class _Text:
    """Prose: the template macro ``macro`` of templates/sections.html, given ``values``."""

    macro: str
    values: dict = dataclasses.field(default_factory=dict)


@dataclasses.dataclass
class _Figure:
    """A figure of a section: written to figures/NAME.{png,svg} and embedded."""

    name: str
    caption: str
    figure: matplotlib.figure.Figure
    data: tuple = ()  # names of the data files that hold its curves


@dataclasses.dataclass
class _Table:
    """A table shown on the page and written to data/NAME.{csv,json}."""

    name: str
    caption: str
    frame: pd.DataFrame
    shown: pd.DataFrame = None  # the formatted version shown (default: frame)


@dataclasses.dataclass
class _Data:
    """Data written to data/NAME.{csv,json} but not shown as a table (a figure's curves)."""

    name: str
    frame: pd.DataFrame


@dataclasses.dataclass
class _Section:
    key: str
    title: str
    parts: list  # _Text, _Figure, _Table, _Data, in page order


# -- formatting (the template's filters) -----------------------------------------------------

def _num(value, digits=4):
    """A number for the page: ``digits`` significant figures; "–" for None/NaN."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "\u2013"
    if isinstance(value, float) and math.isinf(value):
        return "\u221e" if value > 0 else "\u2212\u221e"
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool):
        return f"{value:d}"
    return f"{value:.{digits}g}"


def _fixed(value, decimals):
    return f"{value:.{decimals}f}"


def _full(value):
    """A parameter value in full: integers of five or more digits grouped by thousands."""
    if not math.isfinite(value):  # k_yd = inf: rigid yaw damper mountings
        return f"{value:g}"
    if value == int(value) and abs(value) >= 1e4 and abs(value) < 1e15:
        return f"{int(value):,d}".replace(",", "\u2009")  # thin space
    return f"{value:.6g}"


def _unit(unit):
    return str(unit).replace("^2", "\u00b2").replace("^3", "\u00b3")


def _cell(value):
    """A table cell for the template: its text and whether it is a number (right-aligned)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(
            value, (int, float, np.integer, np.floating)):
        return {"text": str(value), "number": False}
    value = int(value) if isinstance(value, (int, np.integer)) else float(value)
    return {"text": _num(value), "number": True}


def _flag_pieces(note, pattern=_FLAG_RE):
    """A note split into plain text and flag words, for <mark> in the template."""
    pieces, at = [], 0
    for match in pattern.finditer(note):
        pieces += [{"text": note[at:match.start()], "flag": False},
                   {"text": match.group(0), "flag": True}]
        at = match.end()
    return pieces + [{"text": note[at:], "flag": False}]


def _environment():
    env = jinja2.Environment(loader=jinja2.PackageLoader("railss", "templates"),
                             autoescape=True, undefined=jinja2.StrictUndefined,
                             trim_blocks=True, lstrip_blocks=True)
    env.filters.update(num=_num, g="{:g}".format, fixed=_fixed, full=_full, unit=_unit)
    return env


# -- the sections: each reads the results, computes nothing ----------------------------------

def _no_critical(results):
    """The values of the "no critical speed to be below, at or above" sentence, or {}."""
    critical = results.critical_speed
    if critical.status == "critical" or results.study.mode_speeds:
        return {"no_critical": False}
    return {"no_critical": True, "status": critical.status, "v_min": critical.v_min,
            "v_max": critical.v_max}


def _headline(results):
    result = results.critical_speed
    windows = [(b, a) for (_, b), (a, _) in zip(result.intervals, result.intervals[1:])]
    return _Section("headline", "Headline: the critical speed", [_Text("headline", {
        "result": result, "windows": windows,
        "default_v_min": defaults["study.v_range"][0],
        "nonlinear": results.nonlinear_critical_speed, "ramp": results.nonlinear_ramp})])


def _parameters(results):
    vehicle = results.vehicle
    notes = vehicle.notes
    derived = CONTACT_DERIVED if vehicle.contact_pair else ()
    records, groups = [], []
    for group, keys in PARAMETER_GROUPS.items():
        rows = []
        for key, (unit, meaning) in keys.items():
            note = notes.get(key, "")
            flags = {m.upper() for m in _FLAG_RE.findall(note)}
            flags |= {DERIVED_FLAG} if key in derived else set()
            record = {"group": group, "name": key, "value": getattr(vehicle, key),
                      "unit": unit, "meaning": meaning, "note": note,
                      "flags": " ".join(sorted(flags))}
            records.append(record)
            rows.append({**record, "note": _flag_pieces(
                note, _DERIVED_RE if key in derived else _FLAG_RE)})
        groups.append((group, rows))
    general = notes.get("general")
    return _Section("vehicle", "The vehicle", [
        _Text("vehicle", {"name": vehicle.name, "layout": vehicle.layout, "groups": groups,
                          "general": _flag_pieces(general) if general else None,
                          "flags": FLAGS + ((DERIVED_FLAG,) if derived else ()),
                          "derived": derived,
                          "flagged": [r["name"] for r in records if r["flags"]]}),
        _Data("vehicle_parameters", pd.DataFrame.from_records(records))])


def _assumptions(results):
    vehicle = results.vehicle
    return _Section("assumptions", "Model assumptions and limits", [_Text("assumptions", {
        "gamma": vehicle.gamma, "Q": vehicle.Q, "k_gy": vehicle.k_gy, "c_g": vehicle.c_g,
        "nonlinear": results.nonlinear_critical_speed is not None})])


def _provenance(results, command, generated, versions):
    frame = pd.DataFrame({"package": list(versions), "version": list(versions.values())})
    return _Section("provenance", "Software and reproduction", [
        _Text("provenance", {"generated": generated, "command": command}),
        _Table("versions", "Software versions", frame)])


def _pole_locus(results):
    speeds = results.study.speeds
    return _Section("locus", "Root locus versus speed", [
        _Text("locus", {"v_min": speeds[0], "v_max": speeds[-1], "n": len(speeds)}),
        _Figure("pole_locus", "Poles versus speed, one colour per mode (named in the "
                "legend); the star marks the critical speed, the first crossing into the "
                "right half-plane.",
                stability_plot.pole_locus_plot(results.locus), ("pole_locus",)),
        _Data("pole_locus", results.locus.to_pandas())])


def _damping(results):
    return _Section("damping", "Damping ratio versus speed, per mode", [
        _Text("damping"),
        _Figure("damping", "Damping ratio (top) and damped frequency (bottom) of each mode "
                "versus speed; a sharp bend is where the frequencies of two modes meet and "
                "the modes couple (a finer speed grid draws the same bend).", stability_plot.damping_plot(results.locus), ("pole_locus",))])


def _speed_name(v):
    """A file-name-safe speed: 60.989 -> ``60p99mps``."""
    return f"{v:.2f}".rstrip("0").rstrip(".").replace(".", "p") + "mps"


def _frame(result):
    """A result's stand-alone DataFrame (``to_pandas()``: context as constant columns), or the
    DataFrame given."""
    return result.to_pandas() if hasattr(result, "to_pandas") else result


def _mode_tables(results):
    shown = defaults["report.n_modes_shown"]
    parts = [_Text("modes", {"shown": shown, **_no_critical(results)})]
    for v in results.mode_speeds:
        table = _frame(results.modes[v])
        least = table.nsmallest(shown, "damping_ratio")
        poles, damping = zero_to_solver_accuracy(
            least["pole"].to_numpy(complex), least["damping_ratio"].to_numpy(float),
            scale=np.abs(table["pole"].to_numpy(complex)).max())
        view = pd.DataFrame({
            "mode": least["label"], "damped frequency [Hz]": least["damped_frequency_hz"],
            "natural frequency [Hz]": least["frequency_hz"],
            "damping ratio [-]": damping,
            "pole [1/s]": [f"{p.real:.4g} {'+' if p.imag >= 0 else '-'} {abs(p.imag):.4g}j"
                           for p in poles]})
        parts += [_Text("speed_heading", {"speed": v, "label": results.speed_labels[v]}),
                  _Table(f"modes_{_speed_name(v)}", f"The {shown} least damped of "
                         f"{len(table)} modes at {v:.4g} m/s", table, view)]
    title = "Modes" + (" below, at and above the critical speed"
                       if results.critical_speed.status == "critical" else " at three speeds")
    return _Section("modes", title, parts)


def _conicity(results):
    sweep, conicities = _frame(results.sweep), results.study.conicities
    counts = sweep["status"].value_counts()
    missing = [(status, int(n)) for status, n in counts.items() if status != "critical"]
    return _Section("conicity", "Critical speed versus conicity", [
        _Text("conicity", {"low": conicities[0], "high": conicities[-1], "n": len(conicities),
                           "gamma": results.vehicle.gamma, "missing": missing}),
        _Figure("critical_speed_vs_conicity", "Linear critical speed versus effective "
                "conicity.", stability_plot.critical_speed_sweep_plot(sweep),
                ("critical_speed_vs_conicity",)),
        _Table("critical_speed_vs_conicity", "Critical speed versus conicity", sweep,
               pd.DataFrame({"conicity [-]": sweep["value"],
                             "critical speed [m/s]": sweep["critical_speed"],
                             "[km/h]": sweep["critical_speed"] * 3.6,
                             "frequency [Hz]": sweep["frequency"],
                             "wavelength [m]": sweep["wavelength"],
                             "mode": sweep["mode"], "status": sweep["status"]}))])


def _map(results):
    smap = results.stability_map
    return _Section("map", "Stability map: speed and conicity", [
        _Text("map"),
        _Figure("stability_map", "Least damping ratio over speed and conicity; unstable where "
                "red.", stability_plot.stability_map_plot(smap, sweep=results.sweep),
                ("stability_map", "critical_speed_vs_conicity")),
        _Data("stability_map", smap.to_pandas())])


def _sensitivity(results):
    if results.sensitivity is None:
        return _Section("sensitivity", "Sensitivity of the critical speed",
                        [_Text("sensitivity", {"step": None})])
    table, shown = _frame(results.sensitivity), defaults["report.n_sensitivity_shown"]
    return _Section("sensitivity", "Sensitivity of the critical speed", [
        _Text("sensitivity", {"step": float(table["rel_step"].iloc[0]), "shown": shown}),
        _Figure("sensitivity", "Tornado chart of the critical speed's sensitivity.",
                stability_plot.sensitivity_plot(table, top=shown), ("sensitivity",)),
        _Data("sensitivity", table)])


def _bode(results):
    study, speeds = results.study, results.bode_speeds
    listed = [f"{v:g}" for v in speeds]
    missing, parts = [], []
    responses = [results.frequency_responses[v] for v in speeds]
    for body, names in (("wheelset", WHEELSET_OUTPUTS),
                        ("carbody", CARBODY_OUTPUTS)):
        outputs = study.outputs(names)
        if not outputs:
            missing.append(body)
            continue
        rows = []
        for v, frd in zip(speeds, responses):
            omega = frd.omega
            row = {"speed": np.full(omega.size, v), "frequency": omega / (2 * np.pi)}
            labels = list(frd.output_labels)
            gains, phases = response_plot.bode_gain_phase(frd)
            for name in outputs:
                row[f"{name}_gain"] = gains[labels.index(name)]
                row[f"{name}_phase_deg"] = phases[labels.index(name)]
            rows.append(pd.DataFrame(row))
        name = f"bode_{body}"
        figure = response_plot.track_bode_plot(responses, speeds, outputs=outputs)
        parts += [_Figure(name, f"Bode plot of the {body} response to track alignment "
                                f"({', '.join(outputs)}) at {', '.join(listed)} m/s; the "
                                "phase wrapped into +-180 degrees (the data file has it "
                                f"unwrapped), the gain over the {response_plot.GAIN_DECADES}"
                                " decades below its highest.", figure,
                          (name,)),
                  _Data(name, pd.concat(rows, ignore_index=True))]
    unstable = [f"{v:g}" for v in speeds if not results.is_stable(v)]
    return _Section("bode", "Frequency response to the track", [
        _Text("bode", {"speeds": listed, "unstable": unstable, "missing": missing,
                       "layout": results.vehicle.layout})] + parts)


def _time_responses(results):
    study, speeds = results.study, results.time_speeds
    data = [results.time_responses[v] for v in speeds]
    outputs = list(data[0].output_labels)
    figure, axes = plt.subplots(len(speeds), len(outputs), squeeze=False, sharex=True,
                                figsize=(3.6 * len(outputs) + 1, 2.1 * len(speeds) + 0.8),
                                layout="constrained")
    frames, cut, beyond = [], [], []
    geometry = results.contact_geometry
    low, high, _ = response_plot.flange_clearance(geometry)
    for row, v, response in zip(axes, speeds, data):
        if response.time[-1] < study.duration * (1 - 1e-9):
            cut.append((v, float(response.time[-1])))
        response_plot.time_response_plot(response, outputs=outputs, ax=row, flange=geometry)
        for name, values in zip(response.output_labels, response.outputs):
            past = (values < low) | (values > high)
            if name.startswith("y_w") and name.count("_") == 1 and past.any():
                beyond.append({"speed": v, "output": name, "time": float(response.time[
                    np.argmax(past)]), "peak_mm": float(np.max(np.abs(values))) * 1e3})
        for axis in row:
            axis.set_title(f"{v:.4g} m/s, {results.speed_labels[v]}:\n"
                           f"{axis.get_title(loc='left')}", fontsize="small", loc="left")
            axis.set_xlabel("")
        frame = pd.DataFrame({"speed": v, "time": response.time})
        for name, values in zip(response.output_labels, response.outputs):
            frame[name] = values
        frames.append(frame)
    flange = [line for axis in axes.ravel() for line in axis.lines if line.get_gid() == "flange"]
    for axis in axes.ravel():  # one legend for the figure: the axes' titles need the room
        if flange and axis.get_legend() is not None:
            axis.get_legend().remove()
    if flange:
        figure.legend(handles=flange[:1], loc="outside lower center", fontsize="small",
                      frameon=False)
    for axis in axes[-1]:
        axis.set_xlabel("time [s]")
    figure.suptitle(f"From rest on a random {study.track} track (seed {study.track_seed})",
                    fontsize="medium")
    no_critical = _no_critical(results) if not study.time_speeds else {"no_critical": False}
    title = "Time responses" + (" below, at and above the critical speed"
                                if results.critical_speed.status == "critical" else "")
    return _Section("time", title, [
        _Text("time", {"duration": study.duration, "track": study.track,
                       "seed": study.track_seed, "cut": cut, "limit": study.growth_limit,
                       "flange": {"low_mm": low * 1e3, "high_mm": high * 1e3,
                                  "known": geometry is not None,
                                  "typical_mm": response_plot.TYPICAL_FLANGE_CLEARANCE * 1e3},
                       "beyond": beyond, **no_critical}),
        _Figure("time_responses", "Time responses at " + ", ".join(
            f"{v:.4g} m/s ({results.speed_labels[v]})" for v in speeds) + ".", figure,
                ("time_responses",)),
        _Data("time_responses", pd.concat(frames, ignore_index=True))])


def _ride(results):
    study, frame = results.study, results.ride
    if frame is None:
        return _Section("ride", "Ride index", [
            _Text("ride", {"track": None, "layout": results.vehicle.layout})])
    from .track import track_psd

    note = getattr(track_psd(study.track), "note", "") or ""
    # A linear response means nothing where the wheelset would run into its flange: say so
    # where three standard deviations of its lateral motion pass the flange clearance.
    low, high, source = response_plot.flange_clearance(results.contact_geometry)
    clearance_mm = 1e3 * min(-low, high)
    beyond = 3 * frame["rms_wheelset_lateral_mm"] > clearance_mm
    comment = np.where(beyond, f"3 x RMS beyond the flange ({source}): the linear model does "
                               f"not hold here, the nonlinear one applies", "")
    shown = pd.DataFrame({
        "speed [m/s]": frame["speed"], "speed [km/h]": frame["speed_kmh"],
        "Wz, carbody centre": frame["ride_index"],
        "Wz, over bogie 1": frame["ride_index_over_bogie"],
        "RMS carbody lateral acceleration [m/s^2]": frame["rms_carbody_acceleration"],
        "RMS wheelset 1 lateral [mm]": frame["rms_wheelset_lateral_mm"],
        "status": frame["status"], "comment": comment})
    return _Section("ride", f"Ride index on track {study.track}", [
        _Text("ride", {"track": study.track, "note": note}),
        _Table("ride_index", f"Ride index on track {study.track}", frame, shown)])


def _contact(results):
    """The contact from the vehicle's wheel/rail pair, or None (no section) without one."""
    geometry, conicity, speeds = (results.contact_geometry, results.contact_conicity,
                                  _frame(results.contact_critical_speed))
    if geometry is None:
        return None
    vehicle, pair = results.vehicle, results.vehicle.contact_pair
    mm = 1e3
    rows = [("wheel / rail", f"{pair['wheel']} / {pair['rail']}", ""),
            ("rail inclination", inclination_text(pair["inclination"]), "-"),
            ("track gauge", pair["gauge"] * mm, "mm"),
            ("flange-back distance", pair["flange_back"] * mm, "mm"),
            ("amplitude of gamma", pair["amplitude"] * mm, "mm"),
            ("Young's modulus E", pair["E"], "Pa"), ("Poisson's ratio nu", pair["nu"], "-"),
            ("rolling radius r0", vehicle.r0, "m"), ("wheel load Q", vehicle.Q, "N")]
    rows += [(key, getattr(vehicle, key), PARAMETER_UNITS[key]) for key in CONTACT_DERIVED]
    table = pd.DataFrame(rows, columns=["quantity", "value", "unit"])
    ok = speeds[speeds["status"] == "critical"]
    lowest = None if not len(ok) else ok.loc[ok["critical_speed"].astype(float).idxmin()]
    missing = conicity["amplitude"][conicity["conicity"].isna()]
    critical = results.critical_speed
    shown = pd.DataFrame({
        "amplitude [mm]": speeds["amplitude"] * mm, "equivalent conicity [-]":
        speeds["conicity"], "regression conicity [-]": conicity["conicity_regression"],
        "critical speed [m/s]": speeds["critical_speed"],
        "[km/h]": speeds["critical_speed"].astype(float) * 3.6,
        "frequency [Hz]": speeds["frequency"], "mode": speeds["mode"].fillna("\u2013"),
        "status": speeds["status"].fillna("no conicity")})
    return _Section("contact", "Contact from the wheel and rail profiles", [
        _Text("contact", {
            "wheel": pair["wheel"], "rail": pair["rail"], "derived": CONTACT_DERIVED,
            "amplitude": pair["amplitude"], "y_flange": geometry.y_flange,
            "e0": geometry.e0, "low": conicity["amplitude"].iloc[0],
            "high": conicity["amplitude"].iloc[-1], "n": len(conicity),
            "missing": [float(a) for a in missing], "gamma": vehicle.gamma,
            "critical": critical.speed if critical.status == "critical" else None,
            "lowest": None if lowest is None else {
                "speed": float(lowest["critical_speed"]),
                "amplitude": float(lowest["amplitude"])}}),
        _Table("contact_pair", "The wheel/rail pair and the contact keys derived from it",
               table),
        _Figure("contact_geometry", "Contact geometry over the lateral wheelset displacement: "
                "rolling-radius difference (top), contact angles and roll (middle), contact "
                "positions (bottom).", contact_plot.contact_geometry_plot(geometry),
                ("contact_geometry",)),
        _Data("contact_geometry", geometry.to_pandas()),
        _Figure("equivalent_conicity", "Equivalent conicity versus wheelset amplitude (EN "
                "15302 integration and linear regression).",
                contact_plot.equivalent_conicity_plot(conicity), ("equivalent_conicity",)),
        _Data("equivalent_conicity", conicity.to_pandas()),
        _Figure("critical_speed_vs_amplitude", "Linear critical speed at the equivalent "
                "conicity of each amplitude, like a bifurcation diagram.",
                contact_plot.critical_speed_amplitude_plot(speeds, v_linear=critical.speed),
                ("critical_speed_vs_amplitude",)),
        _Table("critical_speed_vs_amplitude", "Critical speed versus wheelset amplitude",
               speeds, shown)])


def _orbit_frame(orbit, row, i):
    """The drawn cycle's data: ``time`` [s] and every output of the orbit (``y_w1`` .. [m],
    ``psi_w1`` .. [rad], their rates, the guiding forces ``Y_1`` .. [N], ``v`` [m/s]), with
    its row of the branch table (``row``, ``branch``, ``speed`` [m/s], ``period`` [s])."""
    frame = pd.DataFrame({"time": orbit.time})
    for name, values in zip(orbit.output_labels, orbit.outputs):
        frame[name] = values
    frame["row"], frame["branch"] = i, int(row["branch"])
    frame["cycle_speed"], frame["period"] = float(row["speed"]), float(row["period"])
    return frame


def _nonlinear(results):
    """The nonlinear hunting (docs/limit_cycles.md), or None (no section) when the study had
    it off: the vehicle has no ``[wheel_rail]`` table, or ``nonlinear=False``."""
    study, result = results.study, results.nonlinear_critical_speed
    title = "Nonlinear hunting"
    if result is None:
        if study.nonlinear_skipped is None:
            return None
        return _Section("nonlinear", title, [_Text("nonlinear_skipped", {
            "why": study.nonlinear_skipped, "vehicle": results.vehicle.name})])
    cycles, ramp, i = result.cycles, results.nonlinear_ramp, results.nonlinear_cycle
    table = cycles.to_pandas()
    frame = result.to_pandas()
    frame["ramp_status"] = ramp.status if ramp is not None else "not run"
    frame["ramp_speed"] = ramp.speed if ramp is not None else math.nan
    frame["ramp_rate"] = ramp.rate if ramp is not None else math.nan
    kmh = 3.6
    rows = [("linear critical speed", result.linear_speed, "m/s",
             "the linear model's Hopf crossing (railss.critical_speed)")]
    centre = result.centre_speed
    if centre is not None and (result.linear_speed is None
                               or abs(centre - result.linear_speed) > 1e-6 * centre):
        rows.append(("the centred run's critical speed", centre, "m/s",
                     "where the branch starts: the contact table's conicity at the centre"))
    rows += [("nonlinear critical speed", result.speed, "m/s",
             "the lowest speed of a stable cycle (continuation)"),
            ("gap", result.gap, "m/s", "linear minus nonlinear"),
            ("Hopf bifurcation", result.hopf or "\u2013", "", "from the branch's first cycles"),
            ("stable cycle at the nonlinear critical speed: amplitude of y_w1",
             math.nan if result.amplitude is None else result.amplitude * 1e3, "mm", ""),
            ("its frequency", result.frequency, "Hz", ""),
            ("ramp-down: hunting stops at", math.nan if ramp is None or ramp.status != "stopped"
             else ramp.speed, "m/s", ramp.status if ramp is not None else "not run")]
    decimals = {"m/s": 2, "km/h": 1, "mm": 2, "Hz": 3}

    def text(value, unit, scale=1.0):  # speeds to 0.01 m/s, as the headline gives them
        if value is None or isinstance(value, float) and not math.isfinite(value):
            return "\u2013"
        return value if isinstance(value, str) else f"{value * scale:.{decimals[unit]}f}"

    shown = pd.DataFrame({
        "quantity": [r[0] for r in rows], "value": [text(v, u) for _, v, u, _ in rows],
        "[km/h]": [text(v, "km/h", kmh) if u == "m/s" else "" for _, v, u, _ in rows],
        "unit": [r[2] for r in rows], "note": [r[3] for r in rows]})
    special = table[table["kind"].fillna("") != ""]
    cycle = None
    if i is not None:
        row = table.iloc[i]
        cycle = {"i": i, "speed": float(row["speed"]), "amplitude": float(row["amplitude"]),
                 "frequency": float(row["frequency"]), "floquet": float(row["floquet"]),
                 "kind": row["kind"] or "", "below": (result.linear_speed is not None
                                                      and row["speed"] < result.linear_speed)}
    values = {
        "result": result, "cycles": cycles, "ramp": ramp, "note": results.nonlinear_ramp_note,
        "cycle": cycle, "n": len(table), "folds": int((special["kind"] == "fold").sum()),
        "start": defaults["ramp_down.start"],
        "clearance_mm": (cycles.flange_clearance * 1e3 if math.isfinite(cycles.flange_clearance)
                         else None)}
    parts = [_Text("nonlinear", values),
             _Table("nonlinear_critical_speed", "Linear and nonlinear critical speeds",
                    frame, shown),
             _Figure("bifurcation", "Bifurcation diagram: the amplitude of the leading "
                     "wheelset's limit cycles against speed, stable solid, unstable dashed, "
                     "the Hopf and fold points marked, both critical speeds drawn"
                     + (", and the ramp-down (grey; its vertical piece is the run-in at the "
                        "start speed) over it." if ramp is not None else "."),
                     hunting_plot.bifurcation_plot(result, ramp=ramp),
                     ("limit_cycles",) + (("ramp_down",) if ramp is not None else ())),
             _Data("limit_cycles", table)]
    if ramp is not None:
        parts.append(_Data("ramp_down", ramp.to_pandas()))
    if cycle is not None:
        row = table.iloc[i]
        parts += [_Figure("limit_cycle", f"The {'stable' if row['stable'] else 'unstable'} "
                          f"limit cycle at {row['speed']:.2f} m/s (row {i} of "
                          "data/limit_cycles.csv) over one period: the lateral displacement "
                          "of every wheelset; dashed, the flange clearance.",
                          hunting_plot.limit_cycle_plot(result, i,
                                                        orbit=results.nonlinear_orbit),
                          ("limit_cycle",)),
                  _Data("limit_cycle", _orbit_frame(results.nonlinear_orbit, row, i))]
    return _Section("nonlinear", title, parts)


#: The sections of the page, in order: (key, builder); the provenance section comes last.
#: A builder may return None: no such section for these results (no contact pair, no
#: nonlinear hunting).
SECTIONS = [
    ("headline", _headline),
    ("vehicle", _parameters),
    ("locus", _pole_locus),
    ("damping", _damping),
    ("modes", _mode_tables),
    ("conicity", _conicity),
    ("map", _map),
    ("contact", _contact),
    ("nonlinear", _nonlinear),
    ("sensitivity", _sensitivity),
    ("bode", _bode),
    ("time", _time_responses),
    ("ride", _ride),
    ("assumptions", _assumptions),
]


# -- files -----------------------------------------------------------------------------------

def _for_file(frame):
    """A copy of ``frame`` fit for CSV/JSON: complex columns split into ``_real``/``_imag``."""
    out = {}
    for column in frame.columns:
        values = frame[column]
        if np.iscomplexobj(values.to_numpy()):
            out[f"{column}_real"] = np.real(values.to_numpy())
            out[f"{column}_imag"] = np.imag(values.to_numpy())
        else:
            out[column] = values
    return pd.DataFrame(out, index=frame.index)


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, complex):
        return {"real": value.real, "imag": value.imag}
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def _write_json(path, data):
    text = json.dumps(data, indent=2, default=_json_default, allow_nan=False)
    Path(path).write_text(text + "\n", encoding="utf-8")


def _finite(value):
    """JSON has no NaN or infinity: None instead."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def save_figure(item, folder):
    """Write figures/NAME.png and .svg; return the PNG's bytes for embedding."""
    figure = item.figure
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=defaults["report.dpi"])
    png = buffer.getvalue()
    # The layout found for the PNG serves the SVG too: constrained layout is the slow part.
    if figure.get_layout_engine() is not None:
        figure.set_layout_engine("none")
    (folder / f"{item.name}.png").write_bytes(png)
    with matplotlib.rc_context({"svg.hashsalt": "railss"}):  # reproducible element ids
        figure.savefig(folder / f"{item.name}.svg", format="svg", metadata={"Date": None})
    plt.close(figure)
    return png


def _save_data(name, frame, folder):
    """data/NAME.csv and data/NAME.json (``{column: [values]}``, NaN as null, infinities as
    "inf", as in the CSV), both with the same 10 significant figures."""
    frame = _for_file(frame)
    frame.to_csv(folder / f"{name}.csv", index=False, float_format="%.10g")
    columns = {str(c): [_cell_json(v) for v in frame[c].tolist()] for c in frame.columns}
    Path(folder / f"{name}.json").write_text(
        json.dumps(columns, allow_nan=False, separators=(",", ":")) + "\n", encoding="utf-8")


def _cell_json(value):
    if isinstance(value, float):
        if math.isinf(value):  # k_yd = inf (rigid mountings): strict JSON has no infinity
            return "inf" if value > 0 else "-inf"
        return float(f"{value:.10g}") if math.isfinite(value) else None
    return value


def _render_parts(section, folder, manifest):
    """The template's view of a section's parts, writing its figures and data on the way."""
    parts = []
    figures_dir, data_dir = folder / "figures", folder / "data"
    for part in section.parts:
        if isinstance(part, _Text):
            parts.append({"kind": "text", "macro": part.macro, "args": part.values})
        elif isinstance(part, _Figure):
            png = save_figure(part, figures_dir)
            files = ([f"figures/{part.name}.png", f"figures/{part.name}.svg"]
                     + [f"data/{d}.csv" for d in part.data])
            parts.append({"kind": "figure", "name": part.name, "caption": part.caption,
                          "png": base64.b64encode(png).decode("ascii"), "files": files})
            manifest["figures"].append({"name": part.name, "section": section.key,
                                        "caption": part.caption, "png": files[0],
                                        "svg": files[1], "data": files[2:]})
        elif isinstance(part, _Table):
            _save_data(part.name, part.frame, data_dir)
            shown = part.frame if part.shown is None else part.shown
            parts.append({"kind": "table", "name": part.name, "caption": part.caption,
                          "columns": [str(c) for c in shown.columns],
                          "rows": [[_cell(v) for v in row]
                                   for row in shown.itertuples(index=False)]})
            manifest["tables"].append({"name": part.name, "section": section.key,
                                       "caption": part.caption,
                                       "csv": f"data/{part.name}.csv",
                                       "json": f"data/{part.name}.json"})
        elif isinstance(part, _Data):
            _save_data(part.name, part.frame, data_dir)
            manifest["data"].append({"name": part.name, "section": section.key,
                                     "csv": f"data/{part.name}.csv",
                                     "json": f"data/{part.name}.json"})
        else:  # pragma: no cover - a programming error in a section builder
            raise TypeError(f"unknown report part {part!r}")
    return parts


def _versions():
    versions = {"railss": sys.modules["railss"].__version__}
    for package in ("control", "numpy", "scipy", "matplotlib", "pandas"):
        name = "python-control" if package == "control" else package
        try:
            versions[name] = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "not installed"
    versions["python"] = platform.python_version()
    versions["platform"] = platform.platform()
    return versions


def _summary(results):
    """The headline numbers of data/summary.json."""
    result = results.critical_speed
    return {"vehicle": results.vehicle.name, **result.to_row(missing=None),
            "critical_speed_kmh": None if result.speed is None else result.speed * 3.6,
            "v_min": result.v_min, "v_max": result.v_max,
            "unstable_intervals": [list(i) for i in result.intervals],
            "tol": result.tol, "mode_table_speeds": list(results.mode_speeds),
            "bode_speeds": list(results.bode_speeds),
            "time_speeds": list(results.time_speeds), "ride_index": results.ride_headline,
            "nonlinear": _nonlinear_summary(results),
            "compute_s": round(results.elapsed, 3)}


def _nonlinear_summary(results):
    """The nonlinear headline of data/summary.json, or None without the nonlinear part."""
    result, ramp = results.nonlinear_critical_speed, results.nonlinear_ramp
    if result is None:
        return None
    row = {key: getattr(result, key) for key in ("status", "speed", "linear_speed", "gap",
                                                 "amplitude", "frequency", "hopf", "method")}
    row.update(ramp_status=ramp.status if ramp is not None else "not run",
               ramp_speed=ramp.speed if ramp is not None else None,
               ramp_rate=ramp.rate if ramp is not None else None)
    return {key: _finite(value) if isinstance(value, float) else value
            for key, value in row.items()}


# -- the reproducing command -----------------------------------------------------------------

def _grid_code(values):
    values = np.asarray(values, dtype=float)
    if len(values) > 2 and np.allclose(np.diff(values), values[1] - values[0], rtol=1e-9,
                                       atol=0):
        return f"np.linspace({values[0]!r}, {values[-1]!r}, {len(values)})"
    return repr([float(v) for v in values])


def reproducing_command(vehicle_arg, out, study):
    """The shell command that reproduces the report: ``railss report ...`` when the options
    are the command line's, else the equivalent Python call."""
    cli = ["railss", "report", "--vehicle", vehicle_arg, "--out", str(out)]
    # the nonlinear options are the API's (the command line's report has them at default)
    representable = (study.mode_speeds is None and study.sensitivity_parameters is None
                     and study.ramp_rate is None
                     and study.nonlinear == bool(study.vehicle.wheel_rail
                                                 and study.nonlinear_skipped is None))
    for grid, (flag_lo, flag_hi), n, default in (
            (study.speeds, ("--v-min", "--v-max"), defaults["study.n_speeds"],
             defaults["study.v_range"]),
            (study.conicities, ("--gamma-min", "--gamma-max"), defaults["study.n_conicities"],
             defaults["study.gamma_range"])):
        if len(grid) != n or not np.allclose(grid, np.linspace(grid[0], grid[-1], n),
                                             rtol=1e-12, atol=0):
            representable = False
        for flag, value, given in ((flag_lo, grid[0], default[0]),
                                   (flag_hi, grid[-1], default[1])):
            if value != given:
                cli += [flag, f"{value:g}" if float(f"{value:g}") == value else repr(value)]
    for flag, values in (("--bode-speeds", study.bode_speeds),
                         ("--time-speeds", study.time_speeds)):
        if values is not None:
            cli += [flag, ",".join(f"{v:g}" if float(f"{v:g}") == v else repr(float(v))
                                   for v in values)]
    if study.track != defaults["study.track"]:
        cli += ["--track", study.track]
    if representable:
        return shlex.join(cli)
    args = [repr(vehicle_arg), repr(str(out)), f"speeds={_grid_code(study.speeds)}",
            f"conicities={_grid_code(study.conicities)}"]
    for key in ("bode_speeds", "time_speeds", "mode_speeds", "sensitivity_parameters"):
        if getattr(study, key) is not None:
            args.append(f"{key}={list(getattr(study, key))!r}")
    args.append(f"track={study.track!r}")
    if study.vehicle.wheel_rail and not study.nonlinear and study.nonlinear_skipped is None:
        args.append("nonlinear=False")
    if study.ramp_rate is not None:
        args.append(f"ramp_rate={study.ramp_rate!r}")
    code = f"import numpy as np; from railss import report; report({', '.join(args)})"
    return shlex.join(["python", "-c", code])


def _vehicle_argument(study, out):
    """How the command line names the vehicle: as given, a preset name, or the report's copy."""
    vehicle = study.vehicle
    if study.source is not None:
        return study.source
    if vehicle.name in preset_names() and load_vehicle(vehicle.name) == vehicle:
        return vehicle.name
    return str(Path(out) / "data" / "vehicle.toml")


# -- the directory: checked, built aside, installed through railss._files --------------------

def _check_target(out, force):
    """Refuse a target that is a file (or a device, a FIFO), a directory in which nothing can
    be written (read-only, no permission), or a non-empty directory that is not a report."""
    try:
        _files.check_folder(out, "the report directory")
    except _files.OutputError as error:
        raise ReportError(str(error)) from None
    real = out.resolve() if out.is_symlink() else out  # a link to a report: its target
    if (real.is_dir() and any(real.iterdir()) and not (real / MARKER).is_file()
            and not force):
        raise ReportError(f"{out} is a non-empty directory that is not a railss report (no "
                          f"{MARKER} marker); choose an empty or new directory, or force "
                          "(files of the report's names in it are then replaced)")


def _write_directory(out, force, fill):
    """Check ``out``, let ``fill(tmp)`` write the report into a staging directory beside it,
    and install that at ``out`` (:class:`railss._files.Staging`: files an earlier report wrote
    are replaced or removed, every other file is kept); on any failure the staging directory
    goes and ``out`` stays as it was: the install is checked whole before anything moves,
    and put back should a move still fail. The one place the report touches the file system."""
    _check_target(out, force)
    staging = _files.Staging(out)  # beside out; stale ones of killed runs are removed
    try:
        (staging.path / "figures").mkdir()
        (staging.path / "data").mkdir()
        fill(staging.path)
        try:
            staging.install(MARKER)
        except _files.OutputError as error:  # a user's folder where a file goes, say
            raise ReportError(str(error)) from None
    except BaseException:
        staging.discard()
        plt.close("all")
        raise


# -- rendering -------------------------------------------------------------------------------

def render_page(results, sections, generated, versions):
    study = results.study
    model = "railss linear lateral model" + (
        " and its nonlinear hunting" if results.nonlinear_critical_speed is not None else "")
    return _environment().get_template("report.html").render(
        title=f"Lateral stability report: {results.vehicle.name}",
        subtitle=f"{model}, layout {results.vehicle.layout}, "
                 f"{len(study.speeds)} speeds over {study.v_min:g}-{study.v_max:g} m/s",
        versions=versions, generated=generated, sections=sections)


def _fill(results, tmp, command, started, progress):
    """Write every file of the report of ``results`` into the directory ``tmp``."""
    generated = time.strftime("%Y-%m-%d %H:%M:%S %Z")
    versions = _versions()
    manifest = {"figures": [], "tables": [], "data": [], "sections": []}
    sections = []
    builders = [builder for _, builder in SECTIONS] + [
        lambda r: _provenance(r, command, generated, versions)]
    bar = progress_bar(builders, desc="railss report", unit="section", leave=False,
                       progress=progress)
    for builder in bar:
        section = builder(results)
        if section is None:
            continue
        sections.append({"key": section.key, "title": section.title,
                         "parts": _render_parts(section, tmp, manifest)})
        manifest["sections"].append({"key": section.key, "title": section.title})
    bar.close()
    results.vehicle.to_toml(tmp / "data" / "vehicle.toml")
    summary = {**_summary(results), "generated": generated, "versions": versions,
               "command": command, "render_s": round(time.perf_counter() - started, 3)}
    _write_json(tmp / "data" / "summary.json",
                {k: _finite(v) if isinstance(v, float) else v for k, v in summary.items()})
    _write_json(tmp / "data" / "manifest.json", manifest)
    (tmp / "report.html").write_text(render_page(results, sections, generated, versions),
                                     encoding="utf-8")
    _write_json(tmp / MARKER, {"railss_report": 1, "railss": versions["railss"],
                               "vehicle": results.vehicle.name})


def write_report(results, out="report", *, force=False, command=None, progress=False):
    """Write the report of a study's results: one self-contained HTML page with its data.

    Computes nothing: draws ``results`` with the ``*_plot`` functions, renders the page from
    the package's jinja2 templates and writes the files listed in the module notes.

    Parameters
    ----------
    results : StabilityResults
        From :meth:`railss.StabilityStudy.run`.
    out : str or path-like
        The report directory [default ``"report"``]. Created, or updated if it holds an
        earlier report (its marker file :data:`MARKER`, which lists every file the report
        wrote): those files are replaced or removed, any other file is kept. A non-empty
        directory that is not a report is refused unless ``force``; a symlink to a report
        updates its target.
    force : bool
        Write into a non-empty directory that is not a railss report; its files of the
        report's names (``report.html``, ``figures/...``, ``data/...``) are replaced, every
        other file is kept.
    command : str, optional
        The command line to print as the one that reproduces the report (the CLI passes its
        own); default: ``railss report ...`` with the study's options, or the equivalent
        Python call when the command line cannot give them.
    progress : bool or None
        A tqdm progress bar over the sections on stderr: False (default) never, True always,
        None when stderr is a terminal.

    Returns
    -------
    pathlib.Path
        The report's page, ``out/report.html``.

    Raises
    ------
    ReportError
        ``out`` is a file, or a non-empty directory that is not a report (without ``force``).
    """
    started = time.perf_counter()
    out = Path(out)
    command = command or reproducing_command(_vehicle_argument(results.study, out), out,
                                             results.study)
    _write_directory(out, force, lambda tmp: _fill(results, tmp, command, started, progress))
    return out / "report.html"


def report(vehicle, out="report", *, speeds=None, conicities=None, bode_speeds=None,
           time_speeds=None, track=None, quiet=True, force=False, progress=None,
           command=None, **study_options):
    """Write the stability report of a vehicle: a :class:`railss.StabilityStudy` run and
    rendered by :func:`write_report`, in one call.

    Parameters
    ----------
    vehicle : Vehicle or str or path-like
        A Vehicle, a preset name or a vehicle TOML file path.
    out : str or path-like
        The report directory [default ``"report"``] (see :func:`write_report`).
    speeds, conicities, bode_speeds, time_speeds, track, **study_options
        The choices of :class:`railss.StabilityStudy` (speeds [m/s], conicities [-]); a
        vehicle with a ``[wheel_rail]`` table gets the section "Nonlinear hunting", a minute
        and more of computing for a coach (``nonlinear=False`` leaves it out).
    quiet : bool
        Print nothing (default). Otherwise a progress bar on stderr when it is a terminal.
    force : bool
        Write into a non-empty directory that is not a railss report (see
        :func:`write_report`).
    progress : bool, optional
        None: a progress bar when not ``quiet`` and stderr is a terminal; True/False: always
        / never.
    command : str, optional
        The command that reproduces the report (see :func:`write_report`).

    Returns
    -------
    pathlib.Path
        The report's page, ``out/report.html``.

    Raises
    ------
    ReportError
        ``out`` is a file, or a non-empty directory that is not a report (without ``force``);
        checked before anything is computed.
    ValueError, railss.VehicleError
        Invalid options or vehicle; nothing is written.

    Examples
    --------
    >>> import railss
    >>> page = railss.report("seed", "seed-report",
    ...                      speeds=railss.speed_grid(20, 120, 51))  # doctest: +SKIP
    """
    study = StabilityStudy(vehicle, speeds, conicities, bode_speeds=bode_speeds,
                           time_speeds=time_speeds, track=track, **study_options)
    _check_target(Path(out), force)  # refuse before the minutes of computing
    if progress is None:
        progress = None if not quiet else False
    results = study.run(progress=progress)
    return write_report(results, out, force=force, command=command, progress=progress)
