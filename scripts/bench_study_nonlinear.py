"""Benchmark of a nonlinear parameter study (issue 19, "Fast"): two local workers against one.

Usage::

    python scripts/bench_study_nonlinear.py [--variants 100] [--method continuation]
                                            [--creep-law johnson-vermeulen] [--dask]

The study is ``--variants`` variants of the seed coach's wheelset on springs (layout
``wheelset``: a few seconds of continuation each, where the whole coach takes a minute), a
Latin hypercube over conicity (0.3-0.4) and friction (0.2-0.4), with the flange of the
issue (clearance 9.1 mm, stiffness 14.6 MN/m): ``railss.parameter_study(...,
nonlinear=True)``, the linear and the nonlinear critical speed of every variant. It runs on
1 local worker, then on 2 (the default executor, spawned processes, the workers' start
included in the times); target: at least 1.7x faster on 2. ``--dask`` times a dask
LocalCluster of two single-threaded workers too (started before the clock, as a user keeps
one running). The tables must be equal bit for bit (checked). The load average of the
machine is printed with each case: on a shared 2-core machine another job's load decides a
ratio as much as railss does.
"""

import argparse
import logging
import os
import sys
import time

import pandas as pd

import railss

FLANGE = dict(flange_clearance=0.0091, flange_stiffness=1.46e7)


def timed(run):
    start = time.perf_counter()
    result = run()
    return time.perf_counter() - start, result


def load():
    return "load average {:.2f} {:.2f} {:.2f}".format(*os.getloadavg())


def main(argv=None):
    parser = argparse.ArgumentParser(description="Benchmark a nonlinear parameter study.")
    parser.add_argument("--variants", type=int, default=100, help="variants in the study")
    parser.add_argument("--method", default="continuation",
                        choices=("continuation", "ramp-down"))
    parser.add_argument("--creep-law", default="johnson-vermeulen",
                        choices=("johnson-vermeulen", "polach", "linear"))
    parser.add_argument("--dask", action="store_true", help="time a dask LocalCluster too")
    args = parser.parse_args(argv)
    n = args.variants
    vehicle = railss.load_vehicle("seed").replace(layout="wheelset")
    design = railss.sample_design({"gamma": ("uniform", 0.3, 0.4),
                                   "friction": ("uniform", 0.2, 0.4)}, n, "lhs", seed=0)
    settings = dict(nonlinear=args.method, wheel_rail={**FLANGE, "creep_law": args.creep_law})

    print(f"{n} variants of the seed wheelset, nonlinear={args.method!r}, creep law "
          f"{args.creep_law}; {os.cpu_count()} cores; {load()}", flush=True)
    one, table_1 = timed(lambda: railss.parameter_study(vehicle, design, workers=1, **settings))
    print(f"1 local worker:  {one:7.1f} s ({one / n:.2f} s a variant); {load()}", flush=True)
    two, table_2 = timed(lambda: railss.parameter_study(vehicle, design, workers=2, **settings))
    print(f"2 local workers: {two:7.1f} s; {load()}", flush=True)
    dask = None
    if args.dask:
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            sys.exit("--dask needs dask.distributed: pip install 'railss[cluster]'")
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                          dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
                Client(cluster) as client:
            dask, table_d = timed(lambda: railss.parameter_study(vehicle, design, client,
                                                                 **settings))
        print(f"dask LocalCluster (2 workers): {dask:7.1f} s; {load()}", flush=True)
        pd.testing.assert_frame_equal(table_1.table, table_d.table, check_exact=True)

    statuses = table_2["nonlinear_status"].value_counts().to_dict()
    speeds = table_2["nonlinear_critical_speed"].dropna()
    gap = table_2["nonlinear_gap"].dropna()
    print(f"nonlinear statuses {statuses}; nonlinear critical speed {speeds.min():.2f}-"
          f"{speeds.max():.2f} m/s, gap {gap.min():.3f}-{gap.max():.3f} m/s")
    print(f"{'case':<36}{'time':>10}{'ratio':>10}{'target':>10}")
    print(f"{'1 local worker vs 2 local workers':<36}{one:>9.1f}s{one / two:>10.2f}"
          f"{'>= 1.7':>10}")
    if dask is not None:
        print(f"{'dask LocalCluster vs 2 local':<36}{dask:>9.1f}s{dask / two:>10.2f}"
              f"{'<= 1.3':>10}")
    pd.testing.assert_frame_equal(table_1.table, table_2.table, check_exact=True)
    print("the tables are equal bit for bit")


if __name__ == "__main__":
    main()
