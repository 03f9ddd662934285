"""Bode plot of the seed coach's leading wheelset at two speeds, written to a PNG.

Run: ``python scripts/bode_wheelset.py [OUTPUT.png] [--speeds 30 50]`` (default
``bode_wheelset.png``, speeds 30 and 50 m/s). Gain and phase of y_w1, psi_w1 and y_w1_ddot per
metre of track alignment, with the four wheelset delays exact (docs/model.md "Track input").
"""

import argparse

import matplotlib

matplotlib.use("Agg")

from railss import response_plot  # noqa: E402
from railss.cli import one_line_warnings  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("output", nargs="?", default="bode_wheelset.png", help="PNG path")
    parser.add_argument("--speeds", nargs="+", type=float, default=[30.0, 50.0],
                        help="forward speeds [m/s]")
    parser.add_argument("--vehicle", default="seed", help="preset name or TOML file")
    args = parser.parse_args(argv)
    fig = response_plot.track_bode_plot(args.vehicle, args.speeds)
    fig.suptitle(f"{args.vehicle}: leading wheelset per metre of track alignment")
    fig.savefig(args.output, dpi=120)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    with one_line_warnings("bode_wheelset.py"):  # warnings as the railss command shows them
        main()
