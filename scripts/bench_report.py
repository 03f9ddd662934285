"""Benchmark of the default report: its time split between computing and rendering.

Usage::

    python scripts/bench_report.py [--vehicle seed] [--repeat 1] [--no-nonlinear]

Runs ``railss.StabilityStudy(vehicle).run()`` (every number of the report, through the API)
and ``railss.write_report(results, DIR)`` (figures, PNG and SVG, the page, the data files) on
the default grids, and prints each time, their shares and the total against the target: the
default report (``railss report``) in under 60 s. Times are the best of ``--repeat`` runs;
on a machine shared with other work they are upper bounds, the shares still mean something.
A vehicle with a ``[wheel_rail]`` table (``manchester``) gets the nonlinear hunting too (its
continuation and ramp-down, a minute and more); ``--no-nonlinear`` leaves it out, to compare.
"""

import argparse
import tempfile
import time
from pathlib import Path

import railss

TARGET = 60.0  # [s], the default report


def main(argv=None):
    parser = argparse.ArgumentParser(description="Time the default report: compute, render.")
    parser.add_argument("--vehicle", default="seed", help="preset name or TOML file")
    parser.add_argument("--repeat", type=int, default=1, help="timed runs (best kept)")
    parser.add_argument("--no-nonlinear", action="store_true",
                        help="leave out the nonlinear hunting of a vehicle with [wheel_rail]")
    args = parser.parse_args(argv)
    options = {"nonlinear": False} if args.no_nonlinear else {}
    computes, renders = [], []
    with tempfile.TemporaryDirectory() as folder:
        for k in range(args.repeat):
            start = time.perf_counter()
            results = railss.StabilityStudy(args.vehicle, **options).run(progress=False)
            computes.append(time.perf_counter() - start)
            start = time.perf_counter()
            railss.write_report(results, Path(folder) / f"report-{k}")
            renders.append(time.perf_counter() - start)
    compute, render = min(computes), min(renders)
    total = compute + render
    print(f"default report of {args.vehicle!r} ({len(results.study.speeds)} speeds, "
          f"{len(results.study.conicities)} conicities, nonlinear hunting "
          f"{'on' if results.study.nonlinear else 'off'}), best of {args.repeat}:")
    print(f"  compute (StabilityStudy.run)  {compute:7.2f} s  {compute / total:6.1%}")
    print(f"  render  (write_report)        {render:7.2f} s  {render / total:6.1%}")
    print(f"  total                         {total:7.2f} s  target < {TARGET:g} s: "
          f"{'met' if total < TARGET else 'MISSED'} ({total / TARGET:.2f} of it)")


if __name__ == "__main__":
    main()
