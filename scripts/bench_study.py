"""Benchmark of parameter studies; every ratio is measured in this one run.

Usage::

    python scripts/bench_study.py [--variants 10000] [--baseline 300] [--repeat 1]

The study is ``--variants`` variants of the seed coach (a Latin hypercube over conicity,
primary stiffness, secondary lateral damping and bogie mass, +-10 % to +-50 %), critical speed
only (``railss.parameter_study``'s default), evaluated three ways:

1. on 2 local worker processes (the default executor) against the ideal: the single-vehicle
   cost (one ``railss.critical_speed`` of a variant, its model built, the mean over the first
   ``--baseline`` variants run one by one in this process with one BLAS thread) times the
   variant count divided by the 2 workers. Target: within 1.25x of the ideal.
2. on 1 local worker against 2: at least 1.7x faster on 2.
3. on a dask ``LocalCluster`` (scheduler and two single-threaded worker processes, loopback)
   against the 2 local workers: within 1.3x. The cluster is started before the clock starts
   (it is infrastructure a user keeps running); importing railss on its workers is timed,
   as is starting the local processes.

The three tables must be equal bit for bit (checked). With ``--repeat R`` the cases run R
times, interleaved, and the best time of each is kept: on a machine shared with other work
that keeps a change of load between the cases from deciding a ratio.
"""

import argparse
import sys
import logging
import math
import time

import pandas as pd

import railss
from railss import _dense


def timed(run):
    start = time.perf_counter()
    result = run()
    return time.perf_counter() - start, result


def main(argv=None):
    parser = argparse.ArgumentParser(description="Benchmark railss's parameter studies.")
    parser.add_argument("--variants", type=int, default=10_000, help="variants in the study")
    parser.add_argument("--baseline", type=int, default=300,
                        help="variants timed one by one for the single-vehicle cost")
    parser.add_argument("--repeat", type=int, default=1,
                        help="runs of each case, interleaved (best kept)")
    args = parser.parse_args(argv)
    n = args.variants
    vehicle = railss.load_vehicle("seed")
    spread = {"gamma": 0.5, "k_px=k_py": 0.2, "c_sy": 0.3, "m_b": 0.1}
    base = vehicle.parameters()
    design = railss.sample_design(
        {name: ("uniform", base[name.split("=")[0]] * (1 - s), base[name.split("=")[0]] * (1 + s))
         for name, s in spread.items()}, n, "lhs", seed=0)

    try:
        from distributed import Client, LocalCluster
    except ImportError:  # dask is the optional extra "cluster" (pyproject.toml)
        sys.exit("bench_study.py times a Dask cluster too, which needs dask.distributed: "
                 "pip install 'railss[cluster]'")

    def single_cost():
        with _dense.single_threaded_blas():
            start = time.perf_counter()
            for row in design.head(args.baseline).itertuples(index=False):
                gamma, k_p, c_sy, m_b = row
                # the call each variant of a study makes (railss.variants: the grid method)
                railss.critical_speed(vehicle.replace(gamma=gamma, k_px=k_p, k_py=k_p,
                                                      c_sy=c_sy, m_b=m_b), method="grid",
                                      n_grid=railss.defaults["parameter_study.n_grid"])
            return (time.perf_counter() - start) / args.baseline

    best = dict(single=math.inf, one=math.inf, two=math.inf, dask=math.inf)
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None, silence_logs=logging.ERROR) as cluster, \
            Client(cluster) as client:
        for _ in range(args.repeat):
            best["single"] = min(best["single"], single_cost())
            print(f"single-vehicle critical speed: {best['single'] * 1e3:.2f} ms", flush=True)
            one, table_1 = timed(lambda: railss.parameter_study(vehicle, design, workers=1))
            best["one"] = min(best["one"], one)
            print(f"1 local worker: {one:.1f} s", flush=True)
            two, table_2 = timed(lambda: railss.parameter_study(vehicle, design, workers=2))
            best["two"] = min(best["two"], two)
            print(f"2 local workers: {two:.1f} s", flush=True)
            dask, table_d = timed(lambda: railss.parameter_study(vehicle, design, client))
            best["dask"] = min(best["dask"], dask)
            print(f"dask LocalCluster: {dask:.1f} s", flush=True)
    single, one, two, dask = best["single"], best["one"], best["two"], best["dask"]
    ideal = single * n / 2

    statuses = table_2["status"].value_counts().to_dict()
    print(f"{n} variants of the seed coach ({statuses}); single-vehicle critical speed "
          f"{single * 1e3:.2f} ms (mean of {args.baseline}); best of {args.repeat}")
    print(f"{'case':<44}{'time':>10}{'ratio':>10}{'target':>12}")
    rows = [
        ("2 local workers vs ideal (single x n / 2)", two, two / ideal, "<= 1.25"),
        ("1 local worker vs 2 local workers", one, one / two, ">= 1.7"),
        ("dask LocalCluster (2 workers) vs 2 local", dask, dask / two, "<= 1.3"),
    ]
    for name, seconds, ratio, target in rows:
        print(f"{name:<44}{seconds:>9.1f}s{ratio:>10.2f}{target:>12}")
    print(f"throughput on 2 local workers: {n / two:.0f} variants/s (ideal {n / ideal:.0f})")
    pd.testing.assert_frame_equal(table_1.table, table_2.table, check_exact=True)
    pd.testing.assert_frame_equal(table_1.table, table_d.table, check_exact=True)
    print("the three tables are equal bit for bit")


if __name__ == "__main__":
    main()
