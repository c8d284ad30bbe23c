"""Times scipy.optimize.linear_sum_assignment on a matrix written by
coordinator/examples/bench_assign.rs (n*n little-endian f64, row-major).

Usage: bench_scipy.py N REPS MATRIX_FILE
Prints: scipy n=N reps=REPS median_ms=M min_ms=M cost=C
Only the linear_sum_assignment call is timed (as on the Rust side).
"""
import statistics
import sys
import time

import numpy as np
from scipy.optimize import linear_sum_assignment


def main() -> None:
    n, reps, path = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
    c = np.fromfile(path, dtype="<f8")
    if c.size != n * n:
        sys.exit(f"bench_scipy: {path} holds {c.size} values, expected {n * n}")
    c = c.reshape(n, n)
    times = []
    cost = float("nan")
    for _ in range(reps):
        t = time.perf_counter()
        rows, cols = linear_sum_assignment(c)
        times.append((time.perf_counter() - t) * 1e3)
        cost = float(c[rows, cols].sum())
    times.sort()
    print(f"scipy n={n} reps={reps} median_ms={statistics.median(times):.4f} "
          f"min_ms={times[0]:.4f} cost={cost:.17e}")


if __name__ == "__main__":
    main()
