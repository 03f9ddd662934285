"""Benchmark of the nonlinear vehicle: simulate_nonlinear against python-control's own
integration of the same system, and the ramp-down's wall time (issue 18, "Fast").

1. ``railss.simulate_nonlinear`` of 10 s of the seed coach at 50 m/s (Johnson-Vermeulen creep,
   friction 0.3, the flange at 9.1 mm, 14.6 MN/m; the leading wheelset displaced 5 mm at
   rest, a perfect track) against ``control.input_output_response`` on
   ``railss.nonlinear_system`` of the same vehicle with python-control's defaults (scipy's
   RK45, rtol 1e-3). Both are checked against a tight-tolerance run (DOP853, rtol 1e-11): the
   error is the largest over the four wheelsets' lateral displacements, relative to their
   peak. Target: railss at least 10 times faster at equal or better accuracy.
2. ``railss.ramp_down`` of the seed coach at 1 m/s per s from 1.1 times its linear critical
   speed: its wall time and where the hunting stops.

Run: ``python scripts/bench_nonlinear.py``. Each time is the best of several runs; the
baseline runs in the same process, so the ratio holds on a loaded machine too.
"""


import control
import numpy as np

import railss
from bench_response import best_time  # scripts/ is on the path of a script run

VEHICLE, V, DURATION, DT = "seed", 50.0, 10.0, 0.005
SETTINGS = dict(friction=0.3, flange_clearance=0.0091, flange_stiffness=1.46e7,
                creep_law="johnson-vermeulen")
START = {"y_w1": 0.005}


def wheelsets(states, labels):
    return np.array([states[list(labels).index(f"y_w{i}")] for i in range(1, 5)])


def main():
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

    ramp_time, ramp = best_time(lambda: railss.ramp_down(VEHICLE, **SETTINGS), 1)
    print(f"ramp_down of {VEHICLE} at {ramp.rate:g} m/s per s from {ramp.v_start:.2f} m/s: "
          f"{ramp_time:.2f} s wall, hunting stops at {ramp.speed:.2f} m/s (linear critical "
          f"speed {ramp.linear_speed:.2f} m/s)")


if __name__ == "__main__":
    main()
