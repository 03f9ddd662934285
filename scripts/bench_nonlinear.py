"""Benchmark of the nonlinear vehicle: simulate_nonlinear against python-control's own
integration of the same system, and the nonlinear critical speed by continuation against the
ramp-down (issues 18 and 19, "Fast").

1. ``railss.simulate_nonlinear`` of 10 s of the seed coach at 50 m/s (Johnson-Vermeulen creep,
   friction 0.3, the flange at 9.1 mm, 14.6 MN/m; the leading wheelset displaced 5 mm at
   rest, a perfect track) against ``control.input_output_response`` on
   ``railss.nonlinear_system`` of the same vehicle with python-control's defaults (scipy's
   RK45, rtol 1e-3). Both are checked against a tight-tolerance run (DOP853, rtol 1e-11): the
   error is the largest over the four wheelsets' lateral displacements, relative to their
   peak. Target: railss at least 10 times faster at equal or better accuracy.
2. The seed coach's nonlinear critical speed, same settings: by continuation of the limit
   cycles (``railss.nonlinear_critical_speed``: the fold located to 5e-3 m/s; target 0.05 m/s,
   under a minute) and by ``railss.ramp_down`` at 1 m/s per s from 1.1 times the linear
   critical speed and at a slower rate, with their wall times. A ramp lags the fold (below it
   the oscillation dies slowly): the lag at both rates, its power law in the rate, and what rate
   (and wall time) a ramp would need to be within 0.05 m/s (docs/nonlinear.md "Continuation and
   the ramp").

Run: ``python scripts/bench_nonlinear.py [--plot bifurcation.png] [--csv cycles.csv]``. Each
time of part 1 is the best of several runs; the baseline runs in the same process, so the
ratio holds on a loaded machine too. The compiled right-hand side is compiled (or loaded from
numba's cache) before any timing.
"""

import argparse
import math
import time

import control
import numpy as np

import railss
from railss import _files
from bench_response import best_time  # scripts/ is on the path of a script run

VEHICLE, V, DURATION, DT = "seed", 50.0, 10.0, 0.005
SETTINGS = dict(friction=0.3, flange_clearance=0.0091, flange_stiffness=1.46e7,
                creep_law="johnson-vermeulen")
START = {"y_w1": 0.005}
RATES = (1.0, 0.25)  # m/s per s: the ramp, and one four times slower
ACCURACY = 0.05  # m/s: the nonlinear critical speed's target accuracy


def wheelsets(states, labels):
    return np.array([states[list(labels).index(f"y_w{i}")] for i in range(1, 5)])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--plot", help="write the bifurcation diagram, the ramps over it, here")
    parser.add_argument("--csv", help="write the branch's table to this CSV file")
    args = parser.parse_args()
    simulation()
    critical_speeds(args)


def simulation():
    system = railss.nonlinear_system(VEHICLE, **SETTINGS)
    x0 = np.zeros(system.nstates)
    x0[system.state_labels.index("y_w1")] = START["y_w1"]
    t = np.linspace(0.0, DURATION, round(DURATION / DT) + 1)
    reference = railss.simulate_nonlinear(VEHICLE, V, None, DURATION, START, dt=DT,
                                          method="DOP853", rtol=1e-11, atol=1e-14, **SETTINGS)
    exact = wheelsets(reference.states, reference.state_labels)
    peak = np.abs(exact).max()

    def error(result):
        return np.abs(wheelsets(result.states, result.state_labels) - exact).max() / peak

    ours_time, ours = best_time(lambda: railss.simulate_nonlinear(
        VEHICLE, V, None, DURATION, START, dt=DT, **SETTINGS), 3)
    theirs_time, theirs = best_time(lambda: control.input_output_response(
        system, t, 0, x0, params={"v": V}), 2)
    ours_error, theirs_error = error(ours), error(theirs)
    ratio = theirs_time / ours_time
    print(f"simulate_nonlinear, {DURATION:g} s of {VEHICLE} at {V:g} m/s (JV creep, flange):")
    print(f"  railss.simulate_nonlinear (odeint, exact Jacobian) {ours_time:7.3f} s   "
          f"error {ours_error:.2e}")
    print(f"  control.input_output_response (RK45, defaults)    {theirs_time:7.3f} s   "
          f"error {theirs_error:.2e}")
    verdict = "met" if ratio >= 10 and ours_error <= theirs_error else "MISSED"
    print(f"  ratio {ratio:.1f}x faster at {'equal or better' if ours_error <= theirs_error else 'WORSE'}"
          f" accuracy (target >= 10x at equal or better accuracy: {verdict})")



def critical_speeds(args):
    wall, cpu = time.perf_counter(), time.process_time()
    result = railss.nonlinear_critical_speed(VEHICLE, **SETTINGS)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    cycles, fold = result.cycles, result.speed
    folds = cycles.table[cycles.table["kind"] == "fold"]
    print(f"nonlinear critical speed of {VEHICLE} (same settings), by continuation:")
    print("  " + str(result).replace("\n", "\n  "))
    print("  folds on the branch [m/s]: " + ", ".join(f"{v:.3f}" for v in folds["speed"]))
    print(f"  {len(cycles)} points, {cycles.evaluations} right-hand sides (of 73 states at "
          f"once), largest |trivial multiplier - 1| {cycles.table['trivial'].max():.1e}; "
          f"stopped: {'; '.join(cycles.stopped)}")
    print(f"  time: {wall:.1f} s wall, {cpu:.1f} s CPU (target: under 60 s: "
          f"{'met' if wall < 60 else 'MISSED'})")
    ramps = []
    for rate in RATES:
        ramp_time, ramp = best_time(lambda: railss.ramp_down(VEHICLE, rate=rate, **SETTINGS), 1)
        ramps.append((rate, ramp_time, ramp))
        print(f"ramp_down at {rate:g} m/s per s from {ramp.v_start:.2f} m/s: {ramp_time:.2f} s "
              f"wall, hunting stops at {ramp.speed:.2f} m/s: {fold - ramp.speed:.2f} m/s "
              f"below the fold")
    (rate_1, time_1, ramp_1), (rate_2, _, ramp_2) = ramps
    verdict = "met" if wall < time_1 else "MISSED"
    print(f"  the continuation against the ramp at {rate_1:g} m/s per s: {wall:.1f} s against "
          f"{time_1:.1f} s wall (target: less: {verdict})")
    lag_1, lag_2 = fold - ramp_1.speed, fold - ramp_2.speed
    if lag_1 > 0 and lag_2 > 0:
        power = math.log(lag_1 / lag_2) / math.log(rate_1 / rate_2)
        needed = rate_1 * (ACCURACY / lag_1) ** (1.0 / power)
        print(f"  lag ~ rate^{power:.2f}; within {ACCURACY:g} m/s a ramp would need "
              f"{needed:.1e} m/s per s, about {time_1 * rate_1 / needed:.0f} s of wall time")
    if args.plot:
        _files.save_figure(railss.bifurcation_plot(result, ramp=ramp_1), args.plot)
        print(f"wrote {args.plot}")
    if args.csv:
        _files.write_csv(cycles.to_pandas(), args.csv, index=False)
        print(f"wrote {args.csv}")


if __name__ == "__main__":
    main()
