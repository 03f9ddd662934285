"""Benchmark of the stability analysis; every ratio is measured in this one run.

Usage::

    python scripts/bench_stability.py [--repeat 7]

1. ``railss.poles`` at 400 speeds against (a) the floor, numpy's batched eigenvalues of the
   pre-built ``A(v)`` matrices, and (b) the naive python-control way, speed by speed:
   ``control.poles(railss.state_space(vehicle, v))`` (the named ``control.ss`` a user gets
   from railss). Targets: within 1.3x the floor, >= 3x faster than (b). For reference also
   (c), the barest python-control loop, ``control.poles(control.ss(A(v), B, I, 0))`` on the
   model's matrices: it is itself within about 1.6x of the floor, because the 34 x 34
   eigenvalue solve dominates. railss beats the floor (numpy's default, OpenBLAS threads
   and all) by splitting the stack over the cores with one BLAS thread each (railss/_dense.py).
2. The eigenvalue solves one critical speed costs (``n_solves``): the grid method (8 grid
   speeds, Newton's method on the crossing pole) to 1e-6 m/s, target <= 12; the exact method
   for comparison.
3. The exact crossings, ``railss.hopf_crossings`` over 1-150 m/s (the bialternate eigenproblem
   of order 561 for the 34-state coach), beside the grid method's critical speed: target < 1 s;
   and for a 38-state pencil of the same structure (the coach plus four first-order damper
   states with random couplings, as Maxwell yaw dampers add them; creep still only in
   ``A_1``), order 703: target < 2 s.
4. A 100 x 100 speed-conicity ``railss.stability_map`` against the floor, the batched
   eigenvalues of all 10 000 pre-built matrices. Target within 1.5x. Every timed map is of a
   vehicle renamed afresh, so that none of its 100 models is in ``railss.linear_model``'s
   cache: building them is part of the time.
5. Cases 1 (floor ratio), 2 and 3 for the seed coach with yaw dampers in series with a
   stiffness (``c_yd``, ``k_yd``: two internal stroke states, 36 in all). Same targets
   (the exact crossings of its order-630 bialternate problem: < 2 s).

Times are the best of ``--repeat`` runs (the least disturbed by other work on the machine).
"""

import argparse
import time
from types import SimpleNamespace

import control
import numpy as np

import railss
from railss.stability.crossings import exact_crossings


def best(run, repeat, setup=None):
    times = []
    for _ in range(repeat):
        if setup is not None:
            setup()
        start = time.perf_counter()
        run()
        times.append(time.perf_counter() - start)
    return min(times)


def main(argv=None):
    parser = argparse.ArgumentParser(description="Benchmark railss's stability analysis.")
    parser.add_argument("--repeat", type=int, default=7, help="timed runs per case (best kept)")
    args = parser.parse_args(argv)
    repeat = args.repeat
    vehicle = railss.load_vehicle("seed")
    model = railss.linear_model(vehicle)
    rows = []

    # 1. Poles at 400 speeds.
    speeds = np.linspace(1.0, 150.0, 400)
    matrices = model.state_matrix(speeds)
    b = model.state_matrices[2]
    n = b.shape[0]
    c, d = np.eye(n), np.zeros((n, b.shape[1]))
    floor = best(lambda: np.linalg.eigvals(matrices), repeat)
    ours = best(lambda: railss.poles(vehicle, speeds), repeat)
    naive = best(lambda: [control.poles(railss.state_space(vehicle, v)) for v in speeds],
                 repeat)
    bare = best(lambda: [control.poles(control.ss(model.state_matrix(v), b, c, d))
                         for v in speeds], repeat)
    rows.append(("poles, 400 speeds", ours, "floor: batched eigvals", floor, ours / floor,
                 "<= 1.3"))
    rows.append(("poles, 400 speeds", ours, "naive: poles(state_space(v)) per v", naive,
                 naive / ours, ">= 3 (speed-up)"))
    rows.append(("poles, 400 speeds", ours, "bare: poles(ss(A(v), B, I, 0)) per v", bare,
                 bare / ours, "(speed-up; see note)"))

    # 2. Eigenvalue solves of one critical speed.
    result = railss.critical_speed(vehicle, tol=1e-6, method="grid")
    t_critical = best(lambda: railss.critical_speed(vehicle, tol=1e-6, method="grid"), repeat)
    exact = railss.critical_speed(vehicle, method="exact")

    # 3. Exact crossings: the coach, and a 38-state pencil of the same structure.
    t_exact = best(lambda: railss.hopf_crossings(vehicle, 1.0, 150.0), repeat)
    rows.append(("hopf_crossings, 34 states", t_exact, "grid critical speed, 1e-6 m/s",
                 t_critical, t_exact / t_critical, "< 1 s"))
    big = _with_damper_states(model, 4)
    t_big = best(lambda: exact_crossings(big, 1.0, 150.0), max(2, repeat // 2))
    rows.append(("exact crossings, 38 states", t_big, "hopf_crossings, 34 states", t_exact,
                 t_big / t_exact, "< 2 s"))

    # 5. The same with yaw dampers in series with a stiffness: 36 states (the two strokes).
    damped = vehicle.replace(name="seed-yaw-dampers", c_yd=2.5e5, d_yd=1.3, k_yd=6e6)
    damped_matrices = railss.linear_model(damped).state_matrix(speeds)
    damped_floor = best(lambda: np.linalg.eigvals(damped_matrices), repeat)
    damped_ours = best(lambda: railss.poles(damped, speeds), repeat)
    rows.append((f"poles, {damped_matrices.shape[-1]} states", damped_ours,
                 "floor: batched eigvals", damped_floor, damped_ours / damped_floor, "<= 1.3"))
    damped_result = railss.critical_speed(damped, v_max=250.0, tol=1e-6, method="grid")
    t_damped_exact = best(lambda: railss.hopf_crossings(damped, 1.0, 150.0), repeat)
    rows.append(("hopf_crossings, 36 states", t_damped_exact, "hopf_crossings, 34 states",
                 t_exact, t_damped_exact / t_exact, "< 2 s"))

    # 4. The 100 x 100 speed-conicity map.
    map_speeds, conicities = np.linspace(5.0, 150.0, 100), np.linspace(0.02, 0.4, 100)
    built = [railss.linear_model(vehicle.replace(gamma=g)).state_matrices for g in conicities]
    a0, a1 = np.stack([m[0] for m in built]), np.stack([m[1] for m in built])
    grid = a0[:, None] + a1[:, None] / map_speeds[:, None, None]
    map_floor = best(lambda: np.linalg.eigvals(grid), max(2, repeat // 2))
    fresh = [vehicle]

    def rename():  # a vehicle of a new name: none of its models is cached yet
        fresh[0] = vehicle.replace(name=f"{vehicle.name}-map-{len(fresh)}")
        fresh.append(None)

    map_ours = best(lambda: railss.stability_map(fresh[0], map_speeds, "gamma", conicities),
                    max(2, repeat // 2), setup=rename)
    rows.append(("stability map, 100 x 100", map_ours, "floor: batched eigvals", map_floor,
                 map_ours / map_floor, "<= 1.5"))

    print(f"{'case':<26}{'railss [ms]':>12}  {'against':<36}{'[ms]':>9}{'ratio':>8}  target")
    for case, t_ours, other, t_other, ratio, target in rows:
        print(f"{case:<26}{t_ours * 1e3:>12.1f}  {other:<36}{t_other * 1e3:>9.1f}"
              f"{ratio:>8.2f}  {target}")
    print(f"{'grid critical speed, 1e-6':<26}{t_critical * 1e3:>12.1f}  "
          f"{'eigenvalue solves (n_solves)':<36}{result.n_solves:>9d}{'':>8}  <= 12")
    print(f"{'exact critical speed':<26}{'':>12}  {'eigenvalue problems (n_solves)':<36}"
          f"{exact.n_solves:>9d}")
    print(f"{'  ... with yaw dampers':<26}{'':>12}  {'eigenvalue solves (n_solves)':<36}"
          f"{damped_result.n_solves:>9d}{'':>8}  <= 12 (issue 8: <= 40)")
    print(f"(critical speed {result.speed:.6f} m/s by the grid, {exact.speed:.6f} m/s exact, "
          f"{result.frequency:.3f} Hz, {result.mode}; {len(exact.crossings)} crossings in "
          f"1-150 m/s; 38-state pencil: {len(exact_crossings(big, 1.0, 150.0)[0])} crossings; with "
          f"yaw dampers {damped_result.speed:.4f} m/s, {damped_result.mode})")


def _with_damper_states(model, count, seed=0):
    """The model's ``A_0``, ``A_1`` extended by ``count`` first-order states: each a damper
    force relaxing at a rate of 50-200 1/s, driven by the velocities and acting on the
    accelerations with random weights; ``A_1`` (creep) unchanged, zero on the new states.
    """
    a0, a1, b = model.state_matrices
    n, rng = a0.shape[0], np.random.default_rng(seed)
    scale = np.abs(a0[n // 2:, n // 2:]).max()
    big0 = np.zeros((n + count, n + count))
    big0[:n, :n] = a0
    big0[n // 2:n, n:] = 0.05 * scale * rng.standard_normal((n // 2, count))
    big0[n:, n // 2:n] = 0.05 * rng.standard_normal((count, n // 2))
    big0[n:, n:] = -np.diag(rng.uniform(50.0, 200.0, count))
    big1 = np.zeros_like(big0)
    big1[:n, :n] = a1
    return SimpleNamespace(state_matrices=(big0, big1, np.zeros((n + count, b.shape[1]))),
                           state_matrix=lambda v: big0 + big1 / np.asarray(v)[..., None, None],
                           coordinates=model.coordinates, M=model.M, internal=())


if __name__ == "__main__":
    main()
