"""The seed paper's time-response figures, redrawn by railss, written to two PNGs.

Run: ``python scripts/seed_figures.py [--out-dir .] [--vehicle seed]``. Writes
``seed_figs_9_15.png`` (carbody yaw, bogie and wheelset lateral and yaw accelerations at
50 m/s, from rest, on the seed's periodic track: seed figs. 9-15) and ``seed_figs_16_18.png``
(the leading wheelset's lateral acceleration below, at and above the critical speed: seed
figs. 16-18). The seed gives no track amplitude or wavelength for its figures; railss's
defaults (eta_0 = 1 mm, L = 20 m) are printed in the figure titles.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

from railss import response_plot  # noqa: E402
from railss.cli import one_line_warnings  # noqa: E402


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out-dir", type=Path, default=Path("."), help="folder for the PNGs")
    parser.add_argument("--vehicle", default="seed", help="preset name or TOML file")
    args = parser.parse_args(argv)
    with one_line_warnings("seed_figures.py"):  # as the railss command shows them
        figures = {"seed_figs_9_15.png": response_plot.seed_time_plot(args.vehicle),
                   "seed_figs_16_18.png": response_plot.seed_critical_plot(args.vehicle)}
    for name, figure in figures.items():
        figure.savefig(args.out_dir / name, dpi=120, bbox_inches="tight")
        print(f"wrote {args.out_dir / name}")


if __name__ == "__main__":
    main()
