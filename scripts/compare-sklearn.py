#!/usr/bin/env python3
"""scikit-learn's randomized_svd on the matrix written by btf-model's rsvd_compare example.

Loads tensor ``A`` (f32, shape [rows, cols]) with safetensors' numpy API, runs
``sklearn.utils.extmath.randomized_svd(A, k, n_oversamples=..., n_iter=...,
power_iteration_normalizer=..., random_state=0)`` best of ``--runs`` with the BLAS pool
limited to ``--threads`` threads, and prints one JSON object: the times, the relative
projection error ||A - U U^T A||_F / ||A||_F (in float64, 256 columns at a time, the same
computation as the Rust side) and the library versions.

Run by scripts/compare-sklearn.sh; usable on its own:
    python compare-sklearn.py --matrix target/experiments/sklearn/matrix.safetensors \
        --k 200 --oversample 20 --iterations 3
"""

import argparse
import json
import os
import sys
import time


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--matrix", default="target/experiments/sklearn/matrix.safetensors")
    p.add_argument("--k", type=int, default=200)
    p.add_argument("--oversample", type=int, default=20)
    p.add_argument("--iterations", type=int, default=3)
    p.add_argument(
        "--normalizer",
        default="auto",
        choices=["auto", "QR", "LU", "none"],
        help="power_iteration_normalizer (sklearn's 'auto': LU for n_iter > 2)",
    )
    p.add_argument("--runs", type=int, default=3)
    p.add_argument("--threads", type=int, default=2)
    args = p.parse_args()

    # Before numpy loads its BLAS: the pool size is read at load time.
    for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(args.threads)

    import numpy as np
    import scipy
    import sklearn
    from safetensors.numpy import load_file
    from sklearn.utils.extmath import randomized_svd
    from threadpoolctl import threadpool_info, threadpool_limits

    t = time.perf_counter()
    a = load_file(args.matrix)["A"]
    load_s = time.perf_counter() - t
    if a.dtype != np.float32 or a.ndim != 2:
        print(f"compare-sklearn: {args.matrix}: want a 2-D float32 A, got {a.dtype} {a.shape}",
              file=sys.stderr)
        return 1
    print(f"compare-sklearn: {a.shape[0]}x{a.shape[1]} read in {load_s:.1f} s", file=sys.stderr)

    # What sklearn's 'auto' resolves to (sklearn/utils/extmath.py, NumPy inputs).
    normalizer = args.normalizer
    if normalizer == "auto":
        normalizer = "auto = " + ("none" if args.iterations <= 2 else "LU")
    times = []
    with threadpool_limits(limits=args.threads):
        pools = [
            {k: d.get(k) for k in ("internal_api", "version", "num_threads")}
            for d in threadpool_info()
        ]
        for run in range(max(args.runs, 1)):
            t = time.perf_counter()
            u, s, vt = randomized_svd(
                a,
                args.k,
                n_oversamples=args.oversample,
                n_iter=args.iterations,
                power_iteration_normalizer=args.normalizer,
                random_state=0,
            )
            times.append(time.perf_counter() - t)
            print(f"compare-sklearn: run {run + 1} of {args.runs}: {times[-1]:.3f} s",
                  file=sys.stderr)

        # ||A - U U^T A||_F / ||A||_F in float64, block by block.
        u64 = u.astype(np.float64)
        res = total = 0.0
        for start in range(0, a.shape[1], 256):
            blk = a[:, start:start + 256].astype(np.float64)
            total += float(np.sum(blk * blk))
            r = blk - u64 @ (u64.T @ blk)
            res += float(np.sum(r * r))

    print(json.dumps({
        "implementation": "sklearn.utils.extmath.randomized_svd",
        "rows": a.shape[0],
        "cols": a.shape[1],
        "k": args.k,
        "oversample": args.oversample,
        "power_iterations": args.iterations,
        "normalizer": normalizer,
        "u_dtype": str(u.dtype),
        "threads": args.threads,
        "blas": pools,
        "versions": {
            "python": sys.version.split()[0],
            "numpy": np.__version__,
            "scipy": scipy.__version__,
            "scikit-learn": sklearn.__version__,
        },
        "times_s": times,
        "best_s": min(times),
        "projection_error": (res / total) ** 0.5,
    }))
    return 0


if __name__ == "__main__":
    sys.exit(main())
