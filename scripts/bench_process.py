#!/usr/bin/env python3
"""The 10 s weave as a user runs it, one process each time, for builds side by side.

    python3 scripts/bench_process.py N STEERLAB [STEERLAB ...]

Runs `taskset -c 0 STEERLAB run weave --duration 10 --quiet` N rounds, the builds
alternating within each round (so a host that changes speed changes it for all), and
/bin/true spawned the same way for the cost of a process alone. Prints the wall time
min / median / max of each and the factor faster than real time (docs/BENCHMARKS.md,
"## vehicle"). A benchmark, not a test.
"""
import os
import statistics
import subprocess
import sys
import time


def timed(argv, out):
    t0 = time.perf_counter_ns()
    subprocess.run(["taskset", "-c", "0"] + argv, stdout=out, check=True)
    return (time.perf_counter_ns() - t0) / 1e6


def main():
    if len(sys.argv) < 3 or not sys.argv[1].isdigit() or int(sys.argv[1]) < 1:
        sys.exit("usage: bench_process.py N STEERLAB [STEERLAB ...]  (N rounds, N >= 1)")
    n, bins = int(sys.argv[1]), sys.argv[2:]
    for b in bins:
        if not os.access(b, os.X_OK):
            sys.exit(f"bench_process.py: {b}: not an executable")
    res = {b: [] for b in bins}
    true_ms = []
    with open(os.devnull, "w") as out:
        for _ in range(n):
            for b in bins:
                res[b].append(timed([b, "run", "weave", "--duration", "10", "--quiet"], out))
            true_ms.append(timed(["/bin/true"], out))
    for b in bins:
        x = sorted(res[b])
        med = statistics.median(x)
        print(f"{b}: min {x[0]:.2f} / median {med:.2f} / max {x[-1]:.2f} ms "
              f"({n} runs): {10000 / med:.0f}x faster than real time (median)")
    x = sorted(true_ms)
    print(f"/bin/true: min {x[0]:.2f} / median {statistics.median(x):.2f} ms")


if __name__ == "__main__":
    main()
