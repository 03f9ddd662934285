"""Draw the exact crossings on the root locus for docs/stability.md.

Usage::

    python scripts/crossings_figure.py [OUT.png]   (default docs/crossings_on_root_locus.png)

Left: the seed coach over 1-150 m/s; right: the seed paper's table as printed over 1-40 m/s,
zoomed on the imaginary axis, where its wheelset hunting leaves the right half-plane twice and
re-enters (the stable window near 6.5-7.9 m/s). Every marker on the axis is a row of
:func:`railss.hopf_crossings`; branches are coloured by mode (:func:`railss.pole_locus`).
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import railss  # noqa: E402
from railss.stability_plot import pole_locus_plot  # noqa: E402
from railss.cli import one_line_warnings  # noqa: E402

DEFAULT = Path(__file__).resolve().parents[1] / "docs" / "crossings_on_root_locus.png"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", default=str(DEFAULT), help="output PNG path")
    args = parser.parse_args(argv)
    fig, (left, right) = plt.subplots(1, 2, figsize=(18.0, 7.0), layout="constrained")
    seed = railss.pole_locus("seed", np.linspace(1.0, 150.0, 450))
    pole_locus_plot(seed, ax=left)
    printed = railss.pole_locus("seed-printed", np.linspace(1.0, 40.0, 600))
    pole_locus_plot(printed, ax=right, xlim=(-0.6, 0.7), ylim=(0.0, 14.0))
    fig.savefig(args.out, dpi=110)
    for locus in (seed, printed):
        table = locus.critical.crossings.to_pandas()
        print(f"{locus.vehicle}: {len(table)} crossings, "
              + ", ".join(f"{row.speed:.3f} m/s ({row.direction:+d})"
                          for row in table.itertuples()))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    with one_line_warnings("crossings_figure.py"):  # warnings as the railss command shows them
        main()
