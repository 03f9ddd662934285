"""Benchmark of the command line's start: ``railss --help``, ``railss --version`` and
``import railss`` against ``python -c pass``.

Target (issue 16): ``railss --help`` under 0.3 s and ``import railss`` under 1 s. The command
line parses its arguments before importing numpy, python-control or matplotlib; which modules
those commands load is a test (tests/cli_test.py), the times are here.

Run: ``python scripts/bench_cli.py``. Each time is the best of 5 fresh interpreters.
"""

import subprocess
import sys
import time

CASES = {
    "python -c pass": ["-c", "pass"],
    "import railss": ["-c", "import railss"],
    "railss --help": ["-m", "railss.cli", "--help"],
    "railss --version": ["-m", "railss.cli", "--version"],
    "railss sweep --help": ["-m", "railss.cli", "sweep", "--help"],
}
TARGETS = {"import railss": 1.0, "railss --help": 0.3, "railss --version": 0.3}


def best_time(arguments, repeat=5):
    best = float("inf")
    for _ in range(repeat):
        start = time.perf_counter()
        subprocess.run([sys.executable, *arguments], check=True, stdout=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - start)
    return best


def main():
    best_time(CASES["python -c pass"])  # warm the file cache first
    base = best_time(CASES["python -c pass"])
    for name, arguments in CASES.items():
        seconds = best_time(arguments)
        target = f"  (target < {TARGETS[name]:g} s)" if name in TARGETS else ""
        print(f"{name:22s} {seconds:6.3f} s  {seconds / base:5.1f} x python -c pass{target}")


if __name__ == "__main__":
    main()
