"""Draw the figures of docs/nonlinear.md: the three creep laws, and the ramp-down of the seed
coach.

Usage::

    python scripts/nonlinear_figures.py [DIR]   (default docs/)

``creep_laws.png``: the lateral creep force of one wheel of the seed coach (f22 = chi_y Q, mu
0.3) against the lateral creepage, for the three laws of :func:`railss.creep_saturation`.
``ramp_down_seed.png``: :func:`railss.ramp_down` of the seed coach (friction 0.3, flange
clearance 9.1 mm, flange stiffness 14.6 MN/m) at 1 m/s per s.
"""

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import railss  # noqa: E402
from railss.cli import one_line_warnings  # noqa: E402

DEFAULT = Path(__file__).resolve().parents[1] / "docs"
FLANGE = dict(friction=0.3, flange_clearance=0.0091, flange_stiffness=1.46e7)


def creep_laws_figure(path):
    seed = railss.load_vehicle("seed")
    mu = FLANGE["friction"]
    creepage = np.linspace(0.0, 0.006, 601)
    u = seed.f22 * creepage / (mu * seed.Q)
    fig, ax = plt.subplots(figsize=(8, 4.8), layout="constrained")
    styles = {"linear": ":", "johnson-vermeulen": "-", "polach": "--"}
    for law, style in styles.items():
        force = railss.creep_saturation(u, law) * mu * seed.Q
        ax.plot(1000 * creepage, force / 1000, style, label=law)
    ax.axhline(mu * seed.Q / 1000, color="grey", linewidth=0.8)
    ax.annotate(f"mu Q = {mu * seed.Q / 1000:.1f} kN", (0.1, mu * seed.Q / 1000),
                textcoords="offset points", xytext=(0, 4), color="grey")
    ax.axvline(1000 * 3 * mu * seed.Q / seed.f22, color="grey", linewidth=0.8, linestyle="-.")
    ax.annotate("u = 3: Johnson-Vermeulen saturates", (1000 * 3 * mu * seed.Q / seed.f22, 2),
                textcoords="offset points", xytext=(-4, 0), ha="right", color="grey")
    ax.set_ylim(0, 2.2 * mu * seed.Q / 1000)
    ax.set_xlabel("lateral creepage xi [per mille]")
    ax.set_ylabel("lateral creep force of one wheel [kN]")
    ax.set_title(f"Creep laws of the seed coach's wheel (f22 = {seed.f22 / 1e6:.2f} MN, "
                 f"Q = {seed.Q / 1000:.1f} kN, mu = {mu:g})")
    ax.legend(title="creep_law")
    ax.grid(True, alpha=0.3)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def ramp_figure(path):
    ramp = railss.ramp_down("seed", **FLANGE)
    fig = ramp.plot()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return ramp


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out", nargs="?", type=Path, default=DEFAULT, help="folder to write to")
    args = parser.parse_args(argv)
    with one_line_warnings("nonlinear_figures.py"):
        creep_laws_figure(args.out / "creep_laws.png")
        ramp = ramp_figure(args.out / "ramp_down_seed.png")
    print(f"ramp-down of seed: hunting stops at {ramp.speed:.2f} m/s "
          f"(linear critical speed {ramp.linear_speed:.2f} m/s)")


if __name__ == "__main__":
    main()
