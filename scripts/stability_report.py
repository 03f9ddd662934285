"""A custom stability report for your own vehicle and your own speeds, from the railss API.

Run as is (from the repository, with railss installed)::

    python scripts/stability_report.py                                  # the seed coach
    python scripts/stability_report.py --vehicle my-coach.toml --speeds 20:120:51 \\
        --at 40,55,70 --out my-report

``--speeds`` is the sweep (``START:STOP:COUNT`` evenly, or a comma list) [m/s]; ``--at`` the
speeds of the Bode plots, time responses and mode tables [m/s]. The script first asks the API
for the critical speed over your range and the modes at your speeds, prints them, then writes
the full report (railss.report) with those options and prints where it is. ``--conicities``
(``START:STOP:COUNT`` or a list) is the conicity sweep [-].
"""

import argparse
import shlex
import sys

import numpy as np

import railss
from railss.stability import modes
from railss.cli import one_line_warnings


def speeds_argument(text):
    """``START:STOP:COUNT`` (evenly spaced) or ``v1,v2,...`` -> array of speeds [m/s]."""
    try:
        if ":" in text:
            start, stop, count = text.split(":")
            return np.linspace(float(start), float(stop), int(count))
        return np.array([float(v) for v in text.split(",") if v.strip()])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected START:STOP:COUNT or a comma list of speeds [m/s], got {text!r}") from None


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--vehicle", default="seed", metavar="FILE|NAME",
                        help="vehicle TOML file or preset name (default: seed)")
    parser.add_argument("--speeds", type=speeds_argument, default="10:140:66",
                        metavar="START:STOP:COUNT|LIST",
                        help="speeds of the sweeps [m/s] (default: 10:140:66)")
    parser.add_argument("--at", type=speeds_argument, default=None, metavar="LIST",
                        help="speeds of the Bode plots, time responses and mode tables [m/s] "
                             "(default: chosen from the critical speed)")
    parser.add_argument("--conicities", type=speeds_argument, default=None,
                        metavar="START:STOP:COUNT|LIST",
                        help="conicities of the conicity sweep [-] (default: the report's)")
    parser.add_argument("--track", default="fra5", help="track class (default: fra5)")
    parser.add_argument("--out", default="custom-report", metavar="DIR",
                        help="report directory (default: custom-report)")
    parser.add_argument("--force", action="store_true",
                        help="write into a non-empty directory that is not a report")
    args = parser.parse_args(argv)

    vehicle = railss.load_vehicle(args.vehicle)
    speeds = np.sort(args.speeds)
    result = railss.critical_speed(vehicle, v_min=speeds[0], v_max=speeds[-1])
    if result.status == "critical":
        print(f"{vehicle.name}: critical speed {result.speed:.2f} m/s "
              f"({result.speed * 3.6:.1f} km/h), {result.frequency:.3f} Hz, "
              f"wavelength {result.wavelength:.2f} m")
    else:
        print(f"{vehicle.name}: {result.status} over {speeds[0]:g}-{speeds[-1]:g} m/s")
    for v in args.at if args.at is not None else ():
        least = modes(vehicle, v).to_pandas().nsmallest(1, "damping_ratio").iloc[0]
        print(f"  at {v:g} m/s the least damped mode is {least['label']}: "
              f"{least['damped_frequency_hz']:.3f} Hz, damping ratio {least['damping_ratio']:.4f}")

    command = shlex.join(["python", *sys.argv]) if argv is None else None
    page = railss.report(vehicle, args.out, speeds=speeds, conicities=args.conicities,
                         bode_speeds=args.at, time_speeds=args.at, track=args.track,
                         quiet=False, force=args.force, command=command)
    print(f"report: {page}")
    return 0


if __name__ == "__main__":
    with one_line_warnings("stability_report.py"):  # warnings as the railss command shows them
        sys.exit(main())
