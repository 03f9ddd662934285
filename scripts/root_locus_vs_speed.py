"""Plot the seed coach's root locus versus speed to a PNG file.

Usage::

    python scripts/root_locus_vs_speed.py [OUT.png] [--vehicle NAME|FILE] [--v-min 5] [--v-max 120]

Every pole of the 17-DOF model is followed from speed to speed as one branch by its eigenvector
(:func:`railss.pole_locus`), one colour per mode; every crossing of the imaginary axis is
marked, the critical speed with the label of the mode that goes unstable.
"""

import argparse

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402

import railss  # noqa: E402
from railss.stability_plot import pole_locus_plot  # noqa: E402
from railss.cli import one_line_warnings  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", default="root_locus.png", help="output PNG path")
    parser.add_argument("--vehicle", default="seed", help="preset name or vehicle TOML file")
    parser.add_argument("--v-min", type=float, default=5.0, help="lowest speed [m/s]")
    parser.add_argument("--v-max", type=float, default=120.0, help="highest speed [m/s]")
    parser.add_argument("--n", type=int, default=400, help="number of speeds")
    args = parser.parse_args(argv)

    locus = railss.pole_locus(args.vehicle, np.linspace(args.v_min, args.v_max, args.n))
    fig = pole_locus_plot(locus)
    fig.savefig(args.out, dpi=130)
    crossing = locus.critical
    if crossing.status == "critical":
        print(f"{locus.vehicle}: critical speed {crossing.speed:.2f} m/s "
              f"({crossing.speed * 3.6:.1f} km/h), {crossing.frequency:.3f} Hz, {crossing.mode}")
    else:
        print(f"{locus.vehicle}: {crossing.status} over {args.v_min:g}-{args.v_max:g} m/s")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    with one_line_warnings("root_locus_vs_speed.py"):  # warnings as the railss command shows them
        main()
