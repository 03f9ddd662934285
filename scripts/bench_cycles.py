"""Benchmark of the nonlinear critical speed by continuation of the limit cycles (issue 19,
"Fast"): the seed coach with Johnson-Vermeulen creep at friction 0.3 and a flange of clearance
9.1 mm and stiffness 14.6 MN/m.

``railss.nonlinear_critical_speed(..., method="continuation")`` follows the branch of periodic
solutions born at the linear critical speed's Hopf crossing through the flange contacts to the
fold where the cycles turn stable (located to 5e-3 m/s, the target is 0.05 m/s) and on up to
1.2 times the linear critical speed. Prints the numbers, the wall and CPU time (target: under a
minute on a 2-core machine; the CPU time is the one to compare on a shared machine), the
right-hand-side evaluations and the branch's stop reason; ``--plot PATH`` writes the
bifurcation diagram.

Run: ``python scripts/bench_cycles.py [--plot bifurcation.png] [--csv cycles.csv]``.
"""

import argparse
import time

from railss import _files
from railss.hunting import nonlinear_critical_speed

SETTINGS = dict(friction=0.3, flange_clearance=0.0091, flange_stiffness=1.46e7,
                creep_law="johnson-vermeulen")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--plot", help="write the bifurcation diagram to this PNG")
    parser.add_argument("--csv", help="write the branch's table to this CSV file")
    args = parser.parse_args()
    wall, cpu = time.perf_counter(), time.process_time()
    result = nonlinear_critical_speed("seed", **SETTINGS)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    cycles = result.cycles
    folds = cycles.table[cycles.table["kind"] == "fold"]
    print(result)
    print("  folds on the branch [m/s]: "
          + ", ".join(f"{v:.3f}" for v in folds["speed"]))
    print(f"  points {len(cycles)}, right-hand-side evaluations {cycles.evaluations} "
          f"(of {2 * 34 + 5} states at once), largest |trivial multiplier - 1| "
          f"{cycles.table['trivial'].max():.1e}")
    print(f"  stopped: {'; '.join(cycles.stopped)}")
    print(f"time: {wall:.1f} s wall, {cpu:.1f} s CPU (target: under 60 s)")
    if args.plot:
        _files.save_figure(result.plot(), args.plot)
        print(f"wrote {args.plot}")
    if args.csv:
        _files.write_csv(cycles.to_pandas(), args.csv, index=False)
        print(f"wrote {args.csv}")


if __name__ == "__main__":
    main()
