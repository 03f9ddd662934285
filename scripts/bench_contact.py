"""Benchmark of railss.contact: contact geometry at 1000 lateral positions and the EN 15302
equivalent conicity at 60 amplitudes, against the same algorithm in plain Python.

Target (issue 9): S1002 on 60E1 at 1:40, gauge 1435 mm, flange-back 1360 mm, the contact
geometry at 1000 lateral positions and its equivalent conicity at 60 amplitudes together in
under 1 s.

Baseline: the same method written as plain Python loops (``math``, ``bisect``, lists): for
each position, bisection on the roll angle, and at each trial roll the minimum vertical gap
over the same coarse and fine wheel points; for each amplitude, the same wavelength quadrature.
It is slow, so it is timed on a subset of positions and amplitudes and scaled to the full
count (said in the output). Both run in this process, one after the other.

Run: ``python scripts/bench_contact.py``. Each railss time is the best of 3 runs.
"""

import bisect
import math
import time

import numpy as np

import railss
from railss.contact.geometry import FINE, WINDOW, Side

N_POSITIONS, N_AMPLITUDES = 1000, 60
BASELINE_POSITIONS, BASELINE_AMPLITUDES = 8, 6


def best_time(function, repeat=3):
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return min(times), result


def railss_run():
    y = np.linspace(-0.01, 0.01, N_POSITIONS)
    geometry = railss.contact_geometry("S1002", "60E1", gauge=1.435, inclination=1 / 40,
                                       flange_back=1.360, r0=0.46, y=y)
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # amplitudes onto the flange are NaN, by design
        table = railss.equivalent_conicity(geometry, np.linspace(2e-4, 8e-3, N_AMPLITUDES))
    return geometry, table


class PlainSide:
    """One side of the contact search as plain Python lists (the baseline)."""

    def __init__(self, side):
        self.offset, self.r0 = side.offset, side.r0
        self.rail_y, self.rail_z = side.rail_y.tolist(), side.rail_z.tolist()
        self.coarse = side.coarse.tolist()
        self.coarse_z = side.coarse_Z.tolist()
        wheel = side.wheel
        fine = np.arange(wheel.y[0], wheel.y[-1], FINE)
        self.fine_s, self.fine_z = fine.tolist(), (-(side.r0 + wheel.height(fine))).tolist()

    def rail(self, y):
        k = bisect.bisect_right(self.rail_y, y) - 1
        if k < 0 or k >= len(self.rail_y) - 1:
            return -math.inf
        t = (y - self.rail_y[k]) / (self.rail_y[k + 1] - self.rail_y[k])
        return self.rail_z[k] + t * (self.rail_z[k + 1] - self.rail_z[k])

    def gap(self, s, Z, y, c, sn):
        Y = s + self.offset
        return Y * sn + Z * c - self.rail(y + Y * c - Z * sn)

    def lowest(self, y, phi):
        c, sn = math.cos(phi), math.sin(phi)
        best, where = math.inf, 0.0
        for s, Z in zip(self.coarse, self.coarse_z):
            g = self.gap(s, Z, y, c, sn)
            if g < best:
                best, where = g, s
        k = bisect.bisect_left(self.fine_s, where - WINDOW)
        while k < len(self.fine_s) and self.fine_s[k] <= where + WINDOW:
            g = self.gap(self.fine_s[k], self.fine_z[k], y, c, sn)
            best = min(best, g)
            k += 1
        return best


def baseline_geometry(left, right, ys):
    rolls = []
    for y in ys:
        lo, hi = -0.02, 0.02
        for _ in range(40):
            mid = (lo + hi) / 2
            if left.lowest(y, mid) - right.lowest(-y, -mid) > 0:
                hi = mid
            else:
                lo = mid
        rolls.append((lo + hi) / 2)
    return rolls


def baseline_conicity(y, dr, amplitudes, n=256):
    S = [0.0]
    for k in range(1, len(y)):
        S.append(S[-1] + (y[k] - y[k - 1]) * (dr[k] + dr[k - 1]) / 2)

    def potential(x):
        k = min(max(bisect.bisect_right(y, x) - 1, 0), len(y) - 2)
        t = x - y[k]
        slope = (dr[k + 1] - dr[k]) / (y[k + 1] - y[k])
        return S[k] + dr[k] * t + 0.5 * slope * t * t

    out = []
    for a in amplitudes:  # symmetric case: centred oscillation
        top = potential(a)
        total = 0.0
        for j in range(n):  # midpoint rule in theta on the same substitution
            theta = (j + 0.5) * math.pi / n
            drop = top - potential(-a * math.cos(theta))
            total += a * math.sin(theta) / math.sqrt(drop) * math.pi / n
        out.append((2 * math.pi / (2 * total)) ** 2)
    return out


def main():
    railss_run()  # warm up (imports, caches)
    t_railss, (geometry, table) = best_time(railss_run)
    left = Side(railss.wheel_profile("S1002"), railss.rail_profile("60E1"), 0.46,
                         1.360, 1.435, 1 / 40)
    plain = PlainSide(left)
    ys = np.linspace(-0.005, 0.005, BASELINE_POSITIONS).tolist()
    start = time.perf_counter()
    rolls = baseline_geometry(plain, plain, ys)
    t_geometry = (time.perf_counter() - start) * N_POSITIONS / BASELINE_POSITIONS
    check = railss.contact_geometry("S1002", "60E1", y=np.array(ys))
    roll_error = float(np.max(np.abs(np.array(rolls) - check["roll"].to_numpy())))
    start = time.perf_counter()
    amps = np.linspace(1e-3, 5e-3, BASELINE_AMPLITUDES)
    plain_conicity = baseline_conicity(geometry["y"].tolist(), geometry["delta_r"].tolist(), amps)
    t_conicity = (time.perf_counter() - start) * N_AMPLITUDES / BASELINE_AMPLITUDES
    ours = railss.equivalent_conicity(geometry, amps)["conicity"].to_numpy()
    conicity_error = float(np.max(np.abs(np.array(plain_conicity) - ours)))
    t_base = t_geometry + t_conicity
    print(f"contact geometry ({N_POSITIONS} positions) + equivalent conicity "
          f"({N_AMPLITUDES} amplitudes), S1002 / 60E1 1:40")
    print(f"  railss (numpy, vectorised)        {t_railss:8.3f} s   target < 1 s: "
          f"{'met' if t_railss < 1 else 'NOT met'}")
    print(f"  plain-Python baseline             {t_base:8.3f} s   (scaled from "
          f"{BASELINE_POSITIONS} positions and {BASELINE_AMPLITUDES} amplitudes)")
    print(f"  speed-up                          {t_base / t_railss:8.1f}x")
    print(f"  agreement: roll {roll_error:.1e} rad, conicity {conicity_error:.1e}")
    print(f"  equivalent conicity at 3 mm: "
          f"{np.interp(3e-3, table['amplitude'], table['conicity']):.4f}")


if __name__ == "__main__":
    main()
