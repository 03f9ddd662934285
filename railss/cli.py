"""The ``railss`` command line: parse, call the API, print. No analysis lives here.

Exit codes: 0 success, 1 a failure the message explains (bad vehicle file, bad value), 2 a
usage error (argparse's own), 130 interrupted (Ctrl-C). Every failure is one line on stderr;
:func:`main` is the one place that turns exceptions into messages and exit codes, so every
command gets the same handling (README, "Reliability").
"""

import argparse
import contextlib
import json
import math
import os
import shlex
import sys
import warnings

# Only what parsing the command line needs: numpy, python-control, matplotlib and the
# analysis are imported by the command that uses them, so ``railss --help`` and
# ``railss --version`` answer at once (issue 16; tests/cli_test.py checks the modules).
from . import __version__, _files
from .config import defaults

__all__ = ["main"]


def load_vehicle(name_or_path):
    """:func:`railss.load_vehicle`, imported when a command first needs a vehicle."""
    from .vehicle_file import load_vehicle
    return load_vehicle(name_or_path)


def _add_vehicle(parser):
    parser.add_argument("--vehicle", "-V", default="seed", metavar="NAME|FILE",
                        help="built-in preset name or vehicle TOML file (default: seed)")


def _add_speed_range(parser, low, high):
    parser.add_argument("--v-min", type=float, default=low, metavar="M/S",
                        help=f"lowest speed searched [m/s] (default: {low:g})")
    parser.add_argument("--v-max", type=float, default=high, metavar="M/S",
                        help=f"highest speed searched [m/s] (default: {high:g})")


def _strict(value):
    """``value`` made strict JSON: a NaN or infinite number is None (``null``; the reason is a
    field beside it), numpy scalars and arrays plain Python."""
    if isinstance(value, dict):
        return {str(key): _strict(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_strict(item) for item in value]
    if hasattr(value, "tolist"):  # a numpy scalar or array
        return _strict(value.tolist())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if value is None or isinstance(value, (str, bool, int, float)):
        return value
    return str(value)  # e.g. a complex pole: said, not dropped


def _print_json(data):
    """Every ``--json`` output: strict JSON (RFC 8259), no bare NaN or Infinity."""
    print(json.dumps(_strict(data), indent=2, allow_nan=False))


def _critical_speed_text(vehicle, result):
    text = f"{vehicle.name}: {result}"
    note = vehicle.notes.get("general")
    # Unstable from (nearly) standstill says something about the vehicle: show its note.
    if result.status == "unstable" and result.v_min <= defaults["critical_speed.v_min"] and note:
        text += f"\n  vehicle note: {note}"
    return text


def _cmd_critical_speed(args):
    from .stability import critical_speed
    vehicle = load_vehicle(args.vehicle)
    if args.nonlinear:
        return _nonlinear_critical_speed(vehicle, args)
    v_min, v_max = (defaults[f"critical_speed.{end}"] if value is None else value
                    for end, value in (("v_min", args.v_min), ("v_max", args.v_max)))
    result = critical_speed(vehicle, v_min=v_min, v_max=v_max, tol=args.tol,
                            method=args.method)
    if args.json:
        _print_json({"vehicle": vehicle.name, **result.to_dict()})
    else:
        print(_critical_speed_text(vehicle, result))
    return 0


def _nonlinear_critical_speed(vehicle, args):
    """``railss critical-speed --nonlinear``: the lowest speed of a stable cycle."""
    from .hunting import nonlinear_critical_speed
    result = nonlinear_critical_speed(vehicle, method=args.nonlinear, v_min=args.v_min,
                                      v_max=args.v_max, progress=False if args.quiet else None,
                                      **_wheel_rail(args))
    if args.json:
        _print_json({"vehicle": vehicle.name, **result.to_dict()})
    else:
        print(f"{vehicle.name}: {result}")
    return 0


def _values(text, what="the values", unit=""):
    """``START:STOP:N`` (N values, ends included) or a comma-separated list of numbers: the one
    range syntax of every command (and of the study files), :func:`railss._validate.value_range`."""
    from . import _validate
    try:
        return _validate.value_range(text, what, unit)
    except _validate.SettingError as error:  # the environment is wrong, not this option:
        raise _Setting(str(error)) from None  # not argparse's "argument --values: ..."
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _speeds(args):
    import numpy as np

    from . import _validate
    v_min, v_max = _validate.speed(args.v_min, "v_min"), _validate.speed(args.v_max, "v_max")
    _validate.check_size("the speeds", args.n_speeds, 8, items="speeds")
    return np.linspace(v_min, v_max, args.n_speeds)


def _save(figure, path):
    _files.save_figure(figure, path, dpi=150, bbox_inches="tight")


def _cmd_locus(args):
    from .stability import pole_locus
    from .stability_plot import pole_locus_plot
    if args.n_speeds < 2 or not 0 < args.v_min < args.v_max:
        raise ValueError(f"need 0 < v_min < v_max and --n-speeds >= 2, got {args.v_min:g}, "
                         f"{args.v_max:g}, {args.n_speeds}")
    locus = pole_locus(load_vehicle(args.vehicle), _speeds(args))
    if args.csv:
        _files.write_csv(locus.to_pandas(), args.csv, index=False)
    _save(pole_locus_plot(locus), args.out)
    return 0


def _cmd_sweep(args):
    from .stability import critical_speed_sweep
    from .stability_plot import critical_speed_sweep_plot
    vehicle = load_vehicle(args.vehicle)
    sweep = critical_speed_sweep(vehicle, tuple(args.parameter.split("=")), args.values,
                                 progress=None if not args.quiet else False, v_min=args.v_min, v_max=args.v_max)
    table = sweep.to_pandas()  # the context as columns: the file says what it is
    if args.out:
        _files.write_csv(table, args.out, index=False)
    else:
        print(table.to_csv(index=False), end="")
    if args.plot:
        _save(critical_speed_sweep_plot(sweep), args.plot)
    return 0


def _cmd_modes(args):
    from .stability import modes
    from .stability.spectrum import zero_to_solver_accuracy
    result = modes(load_vehicle(args.vehicle), args.speed)
    table = result.to_pandas()
    # rounding noise at a crossing (a damping ratio of 4e-17) is printed as the 0 it is
    _, table["damping_ratio"] = zero_to_solver_accuracy(table["pole"], table["damping_ratio"])
    if not args.all:
        table = table[table["damping_ratio"] < 1.0]  # oscillatory modes only
    columns = ["frequency_hz", "damping_ratio", "label", "dominant", "dominant_share"]
    if args.json:
        _print_json(table[columns].to_dict(orient="records"))
    else:
        print(f"modes of {result.vehicle} at {result.speed:g} m/s "
              f"({result.speed * 3.6:.1f} km/h)")
        print(table[columns].to_string(index=False, float_format=lambda x: f"{x:.4g}"))
    return 0


def _profile(args):
    """The track profile that ``--track`` and its options name."""
    from . import track
    if args.track == "periodic":
        return track.periodic_profile(args.eta0, args.wavelength)
    if args.track.lower().endswith(".csv"):
        return track.read_profile(args.track)
    return track.random_profile(args.track, length=args.length, seed=args.seed)


def _cmd_bode(args):
    from .response_plot import track_bode_plot
    figure = track_bode_plot(load_vehicle(args.vehicle), args.speed, outputs=args.output)
    _save(figure, args.out)
    return 0


#: ``railss simulate`` says so before it writes a CSV larger than this [bytes].
LARGE_CSV = 100e6


def _cmd_simulate(args):
    from .response import WHEELSET_OUTPUTS, simulate
    from .response_plot import time_response_plot
    result = simulate(load_vehicle(args.vehicle), args.speed, _profile(args), args.duration,
                      dt=args.dt, outputs=args.output, x_start=args.x_start)
    frame = result.to_pandas()  # time, inputs, outputs and states: keep the first three
    frame = frame[["time", *result.input_labels, *result.output_labels]]
    sample = frame.head(200).to_numpy(dtype=float)  # a CSV cell: the number's repr and a comma
    size = sum(len(repr(float(x))) + 1 for x in sample.flat) / max(len(sample), 1) * len(frame)
    if size > LARGE_CSV:
        warnings.warn(f"writing about {size / 1e6:.3g} MB to {args.out} ({len(frame)} rows of "
                      f"{frame.shape[1]} columns); --output NAME .. keeps fewer columns, a "
                      f"shorter --duration or a longer --dt fewer rows", stacklevel=2)
    _files.write_csv(frame, args.out, index=False)
    if args.plot:  # by default the leading wheelset's lateral, yaw and acceleration
        _save(time_response_plot(result, outputs=args.output or list(WHEELSET_OUTPUTS)),
              args.plot)
    return 0


def _cmd_ride(args):
    from .response import ride_index
    from .track import track_psd
    vehicle = load_vehicle(args.vehicle)
    index = ride_index(vehicle, args.speed, track_psd(args.track), x=args.x, z=args.z)
    if args.json:
        _print_json({"vehicle": vehicle.name, "speed": args.speed, "track": args.track,
                     "x": args.x, "z": args.z, "ride_index": index})
    else:
        print(f"{vehicle.name} at {args.speed:g} m/s on {args.track}: Sperling ride index "
              f"Wz = {index:.2f} (carbody lateral, {args.x:g} m ahead of its centre, "
              f"{args.z:g} m above its centre of mass)")
    return 0


def _cmd_report(args):
    from . import _validate
    from .report_html import report
    from .study import conicity_grid, speed_grid
    _validate.speed_range(args.v_min, args.v_max)
    report(args.vehicle, args.out, speeds=speed_grid(args.v_min, args.v_max),
                  conicities=conicity_grid(args.gamma_min, args.gamma_max),
                  bode_speeds=args.bode_speeds, time_speeds=args.time_speeds,
                  track=args.track, quiet=args.quiet, force=args.force,
                  nonlinear=args.nonlinear, ramp_rate=args.ramp_rate,
                  command=shlex.join(["railss"] + args.argv))
    return 0  # quiet: the report is where --out says (README, "Command line")


# -- railss conicity (railss.contact; docs/contact.md) ----------------------------------------
def _mm_range(text):
    """``START:STOP:N`` in mm (N values, ends included) or a comma-separated list of mm."""
    return _values(text, "the amplitudes", "mm")


def _cmd_conicity(args):
    from .contact import contact_geometry, equivalent_conicity
    from .contact.geometry import check_length, lengths_in
    with lengths_in("mm"):  # the messages in the millimetres the options are given in
        gauge, flange_back, r0 = (check_length(value / 1000.0, name, f"--{option}") for
                                  value, name, option in (
                                      (args.gauge, "gauge", "gauge"),
                                      (args.flange_back, "flange_back", "flange-back"),
                                      (args.r0, "r0", "r0")))
        geometry = contact_geometry(args.wheel, args.rail, gauge=gauge,
                                    inclination=args.inclination, flange_back=flange_back, r0=r0)
        # NaN beyond the flange warns: main shows it as one line on stderr
        table = equivalent_conicity(geometry, args.amplitudes / 1000.0)
    if args.plot:
        from .contact_plot import equivalent_conicity_plot
        _save(equivalent_conicity_plot(table), args.plot)
    low, high = (v * 1e3 for v in geometry.y_flange)
    rows = [{"amplitude_mm": a * 1e3, "conicity": c, "conicity_regression": r,
             "note": _conicity_note(a * 1e3, c, low, high)}
            for a, c, r in zip(table["amplitude"], table["conicity"],
                               table["conicity_regression"])]
    if args.json:
        _print_json({"wheel": geometry.wheel, "rail": geometry.rail,
                     "inclination": geometry.inclination, "gauge_mm": args.gauge,
                     "flange_back_mm": args.flange_back, "r0_mm": args.r0,
                     "e0_mm": geometry.e0 * 1e3, "contact_angle0": geometry.angle0,
                     "flange_contact_mm": [low, high], "method": table.method,
                     "table": rows})
        return 0
    print(f"{geometry.wheel} on {geometry.rail} at {args.inclination}, gauge {args.gauge:g} mm, "
          f"flange-back {args.flange_back:g} mm: contact points {2 * geometry.e0 * 1e3:.1f} mm "
          f"apart, flange contact at y = {low:.2f} / {high:.2f} mm")
    print("amplitude [mm]  conicity (EN 15302)  linear regression")
    for row in rows:
        print(f"{row['amplitude_mm']:14.2f}  {row['conicity']:19.4f}  "
              f"{row['conicity_regression']:17.4f}")
    return 0


def _conicity_note(amplitude, conicity, low, high):
    """Why a conicity is missing (None where it is not): the reason beside the ``null``."""
    if math.isfinite(conicity):
        return None
    if amplitude >= min(-low, high):
        return (f"no value: the oscillation reaches the flange contact (y = {low:.2f} / "
                f"{high:.2f} mm)")
    return "no value: the oscillation reaches beyond the table or delta_r does not restore " \
           "the wheelset"


def _add_conicity(commands):
    p = commands.add_parser(
        "conicity", help="equivalent conicity of a wheel/rail pair (EN 15302)",
        description="The EN 15302 equivalent conicity of a wheel profile on a rail profile, "
                    "by integration of the wheelset's kinematic oscillation on the rolling-"
                    "radius difference, with the linear-regression method beside it. "
                    "Lengths in millimetres, as rail engineers write them.")
    wheel, rail = defaults["contact.wheel"], defaults["contact.rail"]
    p.add_argument("--wheel", default=wheel, metavar="NAME|FILE.csv",
                   help=f"wheel profile: S1002, 'cone 1:40', ... or a CSV of lateral position, "
                        f"height [mm] (default: {wheel})")
    p.add_argument("--rail", default=rail, metavar="NAME|FILE.csv",
                   help=f"rail profile: 60E1, 54E1 or a CSV [mm] (default: {rail})")
    # the pair of railss.defaults["contact.*"], in the millimetres of the command line
    tangent = defaults["contact.inclination"]
    inclination = f"1:{1 / tangent:g}" if tangent else "0"
    gauge, flange_back, r0 = (defaults[f"contact.{name}"] * 1e3
                              for name in ("gauge", "flange_back", "r0"))
    p.add_argument("--inclination", default=inclination, metavar="1:N",
                   help=f"rail inclination (default: {inclination})")
    p.add_argument("--gauge", type=float, default=gauge, metavar="MM",
                   help=f"track gauge [mm], 14 mm below the rail tops (default: {gauge:g})")
    p.add_argument("--flange-back", type=float, default=flange_back, metavar="MM",
                   help="wheelset flange-back (back-to-back) distance [mm] (default: "
                        f"{flange_back:g})")
    p.add_argument("--r0", type=float, default=r0, metavar="MM",
                   help=f"rolling radius at the taping line [mm] (default: {r0:g})")
    p.add_argument("--amplitudes", type=_mm_range, default="1:8:15",
                   metavar="START:STOP:N|A,B,..",
                   help="wheelset lateral amplitudes [mm]: N values from START to STOP, both "
                        "included, or a list (default: 1:8:15, every 0.5 mm)")
    p.add_argument("--json", action="store_true",
                   help="print machine-readable JSON (null, with a note, where the conicity "
                        "has no value)")
    p.add_argument("--plot", metavar="FILE.png", help="also draw conicity versus amplitude")
    p.set_defaults(run=_cmd_conicity, outputs=(("plot", "figure"),))


def _cmd_study(args):
    from .study_file import load_study_spec, study_report
    if not args.out:  # "" would be the working directory: say it, as single outputs do
        raise ValueError("--out: '' names no directory; give a study directory such as study")
    spec = load_study_spec(args.spec)
    client = None
    if args.scheduler:
        try:
            from distributed import Client  # an unreachable scheduler raises OSError: exit 1
        except ImportError:  # dask is the optional extra "cluster" (pyproject.toml)
            print("railss study: error: the Dask scheduler needs dask.distributed: "
                  "pip install 'railss[cluster]'", file=sys.stderr)
            return 1
        client = Client(args.scheduler, timeout="30s")
    try:
        study_report(spec, args.out, executor=client, workers=args.workers,
                            resume=args.resume, progress=None if not args.quiet else False,
                            command=shlex.join(["railss"] + args.argv))
    except KeyboardInterrupt:
        print(f"railss study: interrupted; the finished chunks are kept in {args.out}: run "
              f"the same command with --resume to compute only the rest", file=sys.stderr)
        return 130
    except RuntimeError as error:  # the executor failed; what finished is kept
        print(f"railss study: error: {error}", file=sys.stderr)
        return 1
    finally:
        if client is not None:
            client.close()
    return 0  # quiet: the study is where --out says


def build_parser():
    """The argument parser of the ``railss`` command; its defaults are
    :data:`railss.config.defaults`, read when it is built."""
    search = defaults["critical_speed.v_min"], defaults["critical_speed.v_max"]
    parser = argparse.ArgumentParser(
        prog="railss", description="Lateral dynamics and hunting stability of railway vehicles.")
    parser.add_argument("--version", action="version", version=f"railss {__version__}")
    parser.add_argument("--max-memory", metavar="SIZE", action=_MaxMemory,
                        help="largest memory one computation may claim: bytes (2e9) or a "
                             "number with K, M, G or T, powers of 1000 (500M, 8G); larger "
                             "ones are refused at once (default: RAILSS_MAX_MEMORY, else 2G; "
                             "this option wins over the variable)")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = commands.add_parser("critical-speed", help="the linear critical speed of a vehicle",
                            description="Find the lowest speed at which a pole crosses into "
                                        "the right half-plane.")
    _add_vehicle(p)
    _add_speed_range(p, *search)
    tol = defaults["critical_speed.tol"]
    p.add_argument("--tol", type=float, default=tol, metavar="M/S",
                   help=f"tolerance of the crossing speed [m/s] (default: {tol:g})")
    p.add_argument("--method", choices=("exact", "grid"), default=None,
                   help="exact: every crossing of the imaginary axis (bialternate "
                        "eigenproblem); grid: a faster search that can miss an interval "
                        "narrower than its step (default: exact for vehicles of up to "
                        f"{defaults['critical_speed.exact_max_states']} states)")
    p.add_argument("--nonlinear", nargs="?", const="continuation",
                   choices=("continuation", "ramp-down"),
                   help="the nonlinear critical speed instead (docs/nonlinear.md): the lowest "
                        "speed of a stable hunting cycle, by continuation of the cycles from "
                        "the Hopf points (default; --v-min/--v-max bound the continuation, "
                        "by default up to 1.2 times the linear critical speed) or by a "
                        "ramp-down (its own range: railss ramp-down)")
    p.add_argument("--quiet", "-q", action="store_true",
                   help="no progress bar on stderr (--nonlinear)")
    _add_wheel_rail(p)
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    # None: the linear search's defaults, or --nonlinear's own range
    p.set_defaults(run=_cmd_critical_speed, v_min=None, v_max=None)

    p = commands.add_parser("locus", help="root locus versus speed, as a figure",
                            description="Plot every pole of the vehicle as speed rises, "
                                        "one colour per mode, the crossings marked.")
    _add_vehicle(p)
    _add_speed_range(p, *search)
    n_speeds = defaults["cli.locus_n_speeds"]
    p.add_argument("--n-speeds", type=int, default=n_speeds, metavar="N",
                   help=f"number of speeds (default: {n_speeds})")
    p.add_argument("--out", "-o", required=True, metavar="FILE.png", help="figure to write")
    p.add_argument("--csv", metavar="FILE.csv", help="also write the branches as CSV")
    p.set_defaults(run=_cmd_locus, outputs=(("out", "figure"), ("csv", "file")))

    p = commands.add_parser("sweep", help="critical speed versus a parameter (e.g. conicity)",
                            description="The critical speed for each value of one numeric "
                                        "parameter; 'k_px=k_py' sets both together.")
    _add_vehicle(p)
    _add_speed_range(p, *search)
    p.add_argument("--parameter", "-p", default="gamma", metavar="NAME",
                   help="parameter name (default: gamma, the effective conicity)")
    values = defaults["cli.sweep_values"]
    p.add_argument("--values", type=_values, default=values,
                   metavar="START:STOP:N|A,B,..",
                   help=f"values: N from START to STOP, both included, or a list (default: "
                        f"{values})")
    p.add_argument("--out", "-o", metavar="FILE.csv", help="write the table here "
                                                           "(default: print it as CSV)")
    p.add_argument("--plot", metavar="FILE.png", help="also draw critical speed versus value")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress line on stderr")
    p.set_defaults(run=_cmd_sweep, outputs=(("out", "file"), ("plot", "figure")))

    p = commands.add_parser("modes", help="the mode table at one speed",
                            description="Frequency, damping ratio and label of each mode.")
    _add_vehicle(p)
    p.add_argument("--speed", "-s", type=float, required=True, metavar="M/S",
                   help="forward speed [m/s]")
    p.add_argument("--all", action="store_true", help="include the real (overdamped) poles")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.set_defaults(run=_cmd_modes)

    p = commands.add_parser("bode", help="Bode plot of the response to the track",
                            description="Gain and phase per metre of lateral track "
                                        "irregularity, the wheelset delays exact.")
    _add_vehicle(p)
    p.add_argument("--speed", "-s", type=float, nargs="+", required=True, metavar="M/S",
                   help="one or more forward speeds [m/s], overlaid")
    p.add_argument("--output", nargs="+", default=["y_w1", "psi_w1", "y_w1_ddot"],
                   metavar="NAME", help="outputs (default: y_w1 psi_w1 y_w1_ddot)")
    p.add_argument("--out", "-o", required=True, metavar="FILE.png", help="figure to write")
    p.set_defaults(run=_cmd_bode, outputs=(("out", "figure"),))

    p = commands.add_parser("simulate", help="time response to a track profile",
                            description="forced response with the four delayed wheelset "
                                        "inputs exact; writes a CSV of time and outputs.")
    _add_vehicle(p)
    _add_track(p, default="periodic")
    p.add_argument("--speed", "-s", type=float, required=True, metavar="M/S",
                   help="forward speed [m/s]")
    p.add_argument("--duration", type=float, default=10.0, metavar="S",
                   help="simulated time [s] (default: 10)")
    p.add_argument("--dt", type=float, metavar="S", help="time step [s] (default: chosen "
                                                         "from the poles and the track)")
    p.add_argument("--output", nargs="+", metavar="NAME",
                   help="outputs to keep (default: all)")
    p.add_argument("--x-start", type=float, metavar="M",
                   help="carbody centre's position on the track at t = 0 [m] (default: 0, "
                        "or for a measured FILE.csv the last wheelset on its first point)")
    p.add_argument("--out", "-o", required=True, metavar="FILE.csv", help="CSV to write")
    p.add_argument("--plot", metavar="FILE.png",
                   help="also plot the outputs (default: those of --output, else the leading "
                        "wheelset's y_w1 psi_w1 y_w1_ddot)")
    p.set_defaults(run=_cmd_simulate, outputs=(("out", "file"), ("plot", "figure")))

    p = commands.add_parser("ride", help="Sperling ride index on a track class",
                            description="Sperling's Wz of the carbody lateral acceleration "
                                        "for a random track of a PSD class.")
    _add_vehicle(p)
    p.add_argument("--speed", "-s", type=float, default=50.0, metavar="M/S",
                   help="forward speed [m/s] (default: 50)")
    p.add_argument("--track", default=defaults["study.track"], metavar="CLASS",
                   help="track PSD: fra1..fra6, erri-low, erri-high (default: "
                        f"{defaults['study.track']})")
    p.add_argument("--x", type=float, default=0.0, metavar="M",
                   help="position ahead of the carbody centre [m] (default: 0)")
    p.add_argument("--z", type=float, default=0.0, metavar="M",
                   help="height above the carbody centre of mass [m] (default: 0)")
    p.add_argument("--json", action="store_true", help="print machine-readable JSON")
    p.set_defaults(run=_cmd_ride)

    p = commands.add_parser("report", help="the stability report (HTML, figures, data)",
                            description="Write a self-contained stability report of a "
                                        "vehicle: DIR/report.html, DIR/figures, DIR/data.")
    _add_vehicle(p)
    p.add_argument("--out", "-o", default="report", metavar="DIR",
                   help="report directory (default: report)")
    _add_speed_range(p, *defaults["study.v_range"])
    gamma = defaults["study.gamma_range"]
    p.add_argument("--gamma-min", type=float, default=gamma[0], metavar="GAMMA",
                   help=f"lowest conicity of the sweeps (default: {gamma[0]:g})")
    p.add_argument("--gamma-max", type=float, default=gamma[1], metavar="GAMMA",
                   help=f"highest conicity of the sweeps (default: {gamma[1]:g})")
    p.add_argument("--bode-speeds", type=_values, metavar="A,B,..",
                   help="speeds of the Bode plots [m/s] (default: below the critical speed)")
    p.add_argument("--time-speeds", type=_values, metavar="A,B,..",
                   help="speeds of the time responses [m/s] (default: below, at and above "
                        "the critical speed)")
    track = defaults["study.track"]
    p.add_argument("--track", default=track, metavar="CLASS",
                   help=f"track class of the ride index and random input (default: {track})")
    p.add_argument("--no-nonlinear", dest="nonlinear", action="store_false", default=None,
                   help="leave out the section \"Nonlinear hunting\" of a vehicle with a "
                        "[wheel_rail] table (limit cycles, a ramp-down: a minute and more)")
    p.add_argument("--ramp-rate", type=float, metavar="M/S/S",
                   help="deceleration of the report's ramp-down [m/s per s] (default 1)")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar on stderr")
    p.add_argument("--force", action="store_true",
                   help="write into a non-empty directory that is not an earlier report")
    p.set_defaults(run=_cmd_report)
    _add_conicity(commands)

    p = commands.add_parser("study", help="a parameter study from a study file (TOML)",
                            description="Critical speed (and ride index, and with nonlinear "
                                        "= true the nonlinear critical speed) of every vehicle "
                                        "variant of a design, Sobol' indices, figures and an "
                                        "HTML summary; every finished chunk is kept, so an "
                                        "interrupted study resumes.")
    p.add_argument("spec", metavar="SPEC.toml",
                   help="the study file: vehicle, distributions or grid, samples, outputs")
    p.add_argument("--out", "-o", default="study", metavar="DIR",
                   help="study directory (default: study)")
    p.add_argument("--resume", action="store_true",
                   help="continue the study in DIR: compute only the variants not there yet")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="tcp://HOST:PORT",
                       help="run on this dask.distributed scheduler (default: local processes)")
    where.add_argument("--workers", type=int, metavar="N",
                       help="number of local worker processes (default: the usable cores)")
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar on stderr")
    p.set_defaults(run=_cmd_study)
    _add_ramp_down(commands)
    _add_bifurcation(commands)
    return parser


def _add_wheel_rail(parser):
    """The nonlinear wheel-rail settings (docs/nonlinear.md "Settings"): each overrides the
    vehicle file's ``[wheel_rail]`` key of the same name."""
    group = parser.add_argument_group(
        "wheel-rail forces", "override the vehicle file's [wheel_rail] table")
    group.add_argument("--friction", type=float, metavar="MU", help="friction coefficient")
    group.add_argument("--creep-law", choices=("johnson-vermeulen", "polach", "linear"),
                       help="creep saturation law")
    group.add_argument("--geometry", metavar="uniform|pair|FILE.csv",
                       help="contact geometry: uniform (gamma, c_g), pair (the [contact] "
                            "pair's tables) or a table file (y, delta_r mm; angles rad)")
    group.add_argument("--flange-clearance", type=float, metavar="M",
                       help="lateral displacement where the flange starts [m], e.g. 0.0091")
    group.add_argument("--flange-stiffness", type=float, metavar="N/M",
                       help="the flange's lateral stiffness [N/m], e.g. 1.46e7")


def _wheel_rail(args):
    """The ``--friction ..`` options given, as the nonlinear functions' keywords."""
    keys = ("friction", "creep_law", "geometry", "flange_clearance", "flange_stiffness")
    return {key: getattr(args, key) for key in keys if getattr(args, key) is not None}


def _cmd_ramp_down(args):
    from .hunting import ramp_down
    ramp = ramp_down(load_vehicle(args.vehicle), v_start=args.v_start, v_end=args.v_end,
                     rate=args.rate, disturbance=args.disturbance, threshold=args.threshold,
                     progress=False if args.quiet else None, **_wheel_rail(args))
    if _hunting_outputs(args, ramp):
        return 0
    if ramp.status == "stopped":
        print(f"{ramp.vehicle}: hunting stops at {ramp.speed:.1f} m/s on a ramp-down from "
              f"{ramp.v_start:.1f} m/s at {ramp.rate:g} m/s per s (linear critical speed "
              f"{ramp.linear_speed:.1f} m/s)")
    elif ramp.status == "still hunting":
        print(f"{ramp.vehicle}: still hunting at {ramp.v_end:.1f} m/s, the end of the ramp "
              f"from {ramp.v_start:.1f} m/s (give a lower --v-end)")
    else:
        print(f"{ramp.vehicle}: no hunting at {ramp.v_start:.1f} m/s: the disturbance died "
              f"out before the ramp (give a higher --v-start or a larger --disturbance)")
    return 0


def _cmd_bifurcation(args):
    from .hunting import limit_cycles
    cycles = limit_cycles(load_vehicle(args.vehicle), v_min=args.v_min, v_max=args.v_max,
                          progress=False if args.quiet else None, **_wheel_rail(args))
    if not _hunting_outputs(args, cycles):
        print(f"{cycles.vehicle}: {cycles.summary()}")
    return 0


def _hunting_outputs(args, result):
    """``--csv`` (the result's ``to_pandas()``) and ``--plot`` (its ``plot()``) of a ramp-down
    or of the limit cycles, and ``--json`` (its ``to_dict()``): True when that was printed."""
    if args.csv:
        _files.write_csv(result.to_pandas(), args.csv, index=False)
    if args.plot:
        _save(result.plot(), args.plot)
    if args.json:
        _print_json(result.to_dict())
    return args.json


def _add_bifurcation(commands):
    p = commands.add_parser(
        "bifurcation", help="the nonlinear vehicle's branches of hunting cycles",
        description="Periodic solutions of the nonlinear vehicle continued in speed from every "
                    "Hopf point of the centred run: the bifurcation diagram, the folds, the "
                    "nonlinear critical speed (docs/nonlinear.md).")
    _add_vehicle(p)
    _add_speed_range(p, defaults["critical_speed.v_min"], defaults["critical_speed.v_max"])
    _add_wheel_rail(p)
    _add_hunting_outputs(p, _cmd_bifurcation, "print the branches' summary as JSON",
                         "write the points of every branch", "draw the bifurcation diagram")


def _add_hunting_outputs(p, run, json, csv, plot):
    """The options of :func:`_hunting_outputs` (helps ``json``, ``csv``, ``plot``),
    ``--quiet``, and the command ``run``."""
    p.add_argument("--json", action="store_true", help=json)
    p.add_argument("--csv", metavar="FILE.csv", help=csv)
    p.add_argument("--plot", metavar="FILE.png", help=plot)
    p.add_argument("--quiet", "-q", action="store_true", help="no progress bar on stderr")
    p.set_defaults(run=run, outputs=(("csv", "file"), ("plot", "figure")))


def _add_ramp_down(commands):
    p = commands.add_parser(
        "ramp-down", help="the nonlinear vehicle's ramp-down test: where hunting stops",
        description="Run the nonlinear vehicle (saturating creep, the flange) on a large "
                    "cycle above its linear critical speed, slow down at --rate and report "
                    "the speed at which the hunting stops.")
    _add_vehicle(p)
    _add_wheel_rail(p)
    p.add_argument("--v-start", type=float, metavar="M/S",
                   help="start speed [m/s] (default: 1.1 times the linear critical speed)")
    p.add_argument("--v-end", type=float, metavar="M/S",
                   help="lowest speed of the ramp [m/s] (default: 0.3 times --v-start)")
    p.add_argument("--rate", type=float, default=1.0, metavar="M/S/S",
                   help="deceleration [m/s per s] (default: 1)")
    p.add_argument("--disturbance", type=float, metavar="M",
                   help="initial lateral offset of the leading wheelset [m] (default: the "
                        "flange clearance)")
    p.add_argument("--threshold", type=float, metavar="M",
                   help="amplitude below which the vehicle does not hunt [m] (default: "
                        f"{defaults['ramp_down.threshold']:g})")
    _add_hunting_outputs(p, _cmd_ramp_down, "print the result as JSON",
                         "write the ramp's table",
                         "draw amplitude and guiding force against speed")


def _add_track(parser, default):
    parser.add_argument("--track", default=default, metavar="KIND",
                        help="'periodic', a PSD class for a random profile (fra1..fra6, "
                             "erri-low, erri-high) or a measured profile FILE.csv "
                             f"(default: {default})")
    parser.add_argument("--eta0", type=float, default=1e-3, metavar="M",
                        help="periodic amplitude [m] (default: 0.001)")
    parser.add_argument("--wavelength", type=float, default=20.0, metavar="M",
                        help="periodic wavelength [m] (default: 20)")
    length = defaults["track.length"]
    parser.add_argument("--length", type=float, default=length, metavar="M",
                        help=f"random profile period [m] (default: {length:g})")
    parser.add_argument("--seed", type=int, default=0, metavar="N",
                        help="random profile seed (default: 0)")


def _one_line_warnings(prog):
    """Show warnings as ``PROG: warning: ...``, one line each, on stderr."""
    def show(message, category, filename, lineno, file=None, line=None):
        text = " ".join(str(message).split())
        print(f"{prog}: warning: {text}", file=sys.stderr)
    return show


@contextlib.contextmanager
def one_line_warnings(prog):
    """Within it, warnings are shown as the ``railss`` command shows them: ``PROG: warning:
    ...``, one line each on stderr, no source line (for scripts: ``with
    one_line_warnings("seed_figures.py"): ...``)."""
    with warnings.catch_warnings():
        warnings.showwarning = _one_line_warnings(prog)
        yield


#: Failures a message explains: exit 1, one line, no traceback.
EXPECTED = (ValueError, OSError)  # a VehicleError and a ReportError are ValueErrors too


def main(argv=None):
    """Run the command line; returns the exit code (0, 1, 2 or 130; README "Reliability")."""
    argv = sys.argv[1:] if argv is None else list(argv)
    command = "?"
    limit = os.environ.get("RAILSS_MAX_MEMORY")  # --max-memory sets it for this command only
    try:
        args = build_parser().parse_args(argv)
        args.argv = argv
        command = args.command
        with one_line_warnings(f"railss {command}"):
            _check_outputs(args)
            return args.run(args)
    except _Setting as error:  # found while parsing: the command is the first word
        command = next((a for a in argv if not a.startswith("-")), "?")
        print(f"railss {command}: error: {error}", file=sys.stderr)
        return 1
    except BrokenPipeError:  # the reader went away (| head): not an error of ours
        sys.stdout = None
        return 0
    except KeyboardInterrupt:
        print(f"railss {command}: interrupted", file=sys.stderr)
        return 130
    except MemoryError:  # a size railss.check_size should have refused first
        print(f"railss {command}: error: out of memory {_limit_text()}; ask for a smaller "
              "computation (railss should have refused it with an estimate: please report "
              "it)", file=sys.stderr)
        return 1
    except EXPECTED as error:
        print(f"railss {command}: error: {' '.join(str(error).split())}", file=sys.stderr)
        return 1
    except Exception as error:  # a bug of ours: still one line, and how to see the rest
        if os.environ.get("RAILSS_DEBUG"):
            raise
        print(f"railss {command}: internal error: {type(error).__name__}: "
              f"{' '.join(str(error).split())} (a bug in railss; RAILSS_DEBUG=1 shows the "
              "traceback)", file=sys.stderr)
        return 1
    finally:
        if limit is None:
            os.environ.pop("RAILSS_MAX_MEMORY", None)
        else:
            os.environ["RAILSS_MAX_MEMORY"] = limit


def _check_outputs(args):
    """Refuse an output path that cannot be written (a directory, no file name, an unknown
    figure format) before any computing: every command declares its ``outputs``."""
    for name, kind in getattr(args, "outputs", ()):
        path = getattr(args, name)
        if path is not None:
            check = _files.check_figure if kind == "figure" else _files.check_file
            check(path, f"--{name}")


class _Setting(Exception):
    """A bad setting of the environment (``RAILSS_MAX_MEMORY``) met while parsing: not a
    ValueError, which argparse would turn into a usage error of the option being parsed."""


class _MaxMemory(argparse.Action):
    """``--max-memory SIZE``: checked, and set as RAILSS_MAX_MEMORY at once, so that the
    values parsed after it (``--values``' size check) and the worker processes of the command
    see it, and a bad RAILSS_MAX_MEMORY is never read; :func:`main` restores the variable."""

    def __call__(self, parser, namespace, values, option_string=None):
        from . import _validate
        try:
            _validate.memory_size(values, name=None)
        except ValueError as error:
            raise argparse.ArgumentError(self, str(error)) from None
        os.environ["RAILSS_MAX_MEMORY"] = values.strip()
        setattr(namespace, self.dest, values)


def _limit_text():
    """Where a MemoryError came, against the size limit in force."""
    from . import _validate
    try:
        return f"before the size limit of {_validate.size_text(_validate.memory_limit())}"
    except ValueError:
        return "(RAILSS_MAX_MEMORY is not a size)"


if __name__ == "__main__":
    sys.exit(main())
