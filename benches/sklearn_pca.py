#!/usr/bin/env python3
"""numpy's snapshot PCA and scikit-learn's PCA on the data sets of
`benches/eigen.rs`, as the peers of `Eigenspace::train`.

One command, from the repository root (the Rust bench writes the data):

    cargo bench --bench eigen && python3 benches/sklearn_pca.py

Arguments, if any, restrict the run to the data sets whose names start with
them (`mask_128`, `grey`, ...); `--one-thread` leaves out the runs with BLAS
on all cores, which on a machine busy with other work mostly time the BLAS
threads waiting for each other.

The script re-runs itself in `benches/.venv` (see `peer_venv.py`), installing
its pinned packages from PyPI where they are missing. For every data set
(masks / grey crops, 64x64 and 128x128, k = 50, 100, 200, l = 8, and the
sets that are not mostly zero) it times the numpy snapshot (one BLAS
thread) and `PCA(n_components=8).fit` with the 'full' (LAPACK SVD) and
'randomized' solvers, with BLAS on all cores and on one thread, checks that
numpy's and sklearn's eigenvalues and subspaces match the Rust eigenspace
written beside the data, and prints the ratios to criterion's figures for
the Rust side. OPENBLAS_CORETYPE and OPENBLAS_L2_SIZE, which some machines
set for old OpenBLAS builds, are dropped before numpy loads, so that
OpenBLAS picks its kernel for this CPU (printed first).
"""

import json
import os
import sys
import time
from pathlib import Path

import peer_venv

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "target" / "eigen-bench-data"
CRITERION = ROOT / "target" / "criterion" / "eigen_train"
PACKAGES = [peer_venv.NUMPY, "scikit-learn==1.7.2", "threadpoolctl==3.6.0"]
REPEATS = 10


KINDS = ["mask", "grey", "mask_random", "grey_binary", "grey_random", "grey_rendered"]


def seconds(fn, clock=time.perf_counter):
    """The median and the fastest of REPEATS runs by `clock`."""
    times = []
    for _ in range(REPEATS):
        t0 = clock()
        fn()
        times.append(clock() - t0)
    times.sort()
    return times[len(times) // 2], times[0]


def rust_seconds(kind, size, k):
    """criterion's median and its fastest sample (time per iteration)."""
    # criterion writes the parameter "64x64/k50" as the folder "64x64_k50".
    folder = CRITERION / kind / f"{size}x{size}_k{k}" / "new"
    if not (folder / "estimates.json").exists():
        return None, None
    median = json.loads((folder / "estimates.json").read_text())["median"]["point_estimate"]
    sample = json.loads((folder / "sample.json").read_text())
    fastest = min(t / n for t, n in zip(sample["times"], sample["iters"]))
    return median / 1e9, fastest / 1e9


def agreement(np, ours, values, theirs, lam):
    """Largest principal angle's sine between the spans, and the largest
    relative eigenvalue difference."""
    sine = np.linalg.norm(ours - theirs @ (theirs.T @ ours), 2)
    return sine, np.max(np.abs(values - lam) / lam)


def snapshot(np, x, l):
    """The method of snapshots in numpy, the same algorithm as the Rust
    side: centre, Gram matrix X Xᵀ (numpy hands `a @ a.T` to BLAS syrk),
    LAPACK `eigh`, then the l leading components Xᵀ v / ‖Xᵀ v‖."""
    xc = x - x.mean(axis=0)
    w, v = np.linalg.eigh(xc @ xc.T)
    u = xc.T @ v[:, -l:]
    return w[-l:], u / np.linalg.norm(u, axis=0)


def main():
    peer_venv.ensure(PACKAGES)
    for name in ["OPENBLAS_CORETYPE", "OPENBLAS_L2_SIZE"]:
        os.environ.pop(name, None)
    import numpy as np
    from sklearn.decomposition import PCA
    from threadpoolctl import threadpool_info, threadpool_limits

    one_thread = "--one-thread" in sys.argv[1:]
    only = [a for a in sys.argv[1:] if a != "--one-thread"]
    if not DATA.exists():
        sys.exit(f"no data in {DATA}: run `cargo bench --bench eigen` first")
    blas = ", ".join(f"{i['internal_api']} {i.get('version')} {i.get('architecture')}"
                     for i in threadpool_info() if i["user_api"] == "blas")
    print(f"numpy {np.__version__} ({blas}), cores {os.cpu_count()}, "
          f"median and fastest of {REPEATS}")
    print(f"{'set':<24}{'rust ms':>8}{'min':>7}{'snap1':>7}{'min':>7}{'full':>7}"
          f"{'full1':>7}{'rand':>7}{'rand1':>7}{'np/rs':>7}{'min':>6}{'full1/rs':>9}"
          f"{'full/rs':>8}{'sin np':>9}{'dλ np':>9}{'sin sk':>9}{'dλ sk':>9}")
    for kind in KINDS:
        for size in [64, 128]:
            for k in [50, 100, 200]:
                name = f"{kind}_{size}_{k}"
                if only and not any(name.startswith(o) for o in only):
                    continue
                if not (DATA / f"{name}.f64").exists():
                    continue
                m = size * size
                x = np.fromfile(DATA / f"{name}.f64", dtype="<f8").reshape(k, m)
                rust = json.loads((DATA / f"{name}.json").read_text())
                l = len(rust["eigenvalues"])

                def fit(solver):
                    return PCA(n_components=l, svd_solver=solver, random_state=0).fit(x)

                full = rand = None
                if not one_thread:
                    full, _ = seconds(lambda: fit("full"))
                    rand, _ = seconds(lambda: fit("randomized"))
                # One BLAS thread computes in this one: its CPU time, as the
                # Rust bench measures.
                with threadpool_limits(limits=1):
                    full1, _ = seconds(lambda: fit("full"), time.thread_time)
                    rand1, _ = seconds(lambda: fit("randomized"), time.thread_time)
                    snap1, snap1_min = seconds(lambda: snapshot(np, x, l), time.thread_time)
                ours = np.asarray(rust["basis"]).reshape(m, l)
                values = np.asarray(rust["eigenvalues"])
                # The numpy snapshot's Gram eigenvalues are k times the
                # covariance's, as the Rust side's (1/k) are.
                w, u = snapshot(np, x, l)
                sine_np, dlam_np = agreement(np, ours, values, u[:, ::-1], w[::-1] / k)
                # sklearn divides by k - 1, the paper (and the Rust side) by k.
                pca = fit("full")
                lam = pca.explained_variance_ * (k - 1) / k
                sine_sk, dlam_sk = agreement(np, ours, values, pca.components_.T, lam)
                r, r_min = rust_seconds(kind, size, k)

                def ratio(a, b, width, digits=2):
                    return f"{a / b:{width}.{digits}f}" if a and b else " " * (width - 1) + "-"

                def ms(t, width):
                    return f"{t * 1e3:{width}.1f}" if t else " " * (width - 1) + "-"

                rust_ms = f"{r * 1e3:8.2f}{r_min * 1e3:7.2f}" if r else f"{'-':>8}{'-':>7}"
                print(f"{name:<24}{rust_ms}{snap1 * 1e3:7.2f}{snap1_min * 1e3:7.2f}"
                      f"{ms(full, 7)}{ms(full1, 7)}{ms(rand, 7)}{ms(rand1, 7)}"
                      f"{ratio(snap1, r, 7)}{ratio(snap1_min, r_min, 6)}"
                      f"{ratio(full1, r, 9, 1)}{ratio(full, r, 8, 1)}"
                      f"{sine_np:9.1e}{dlam_np:9.1e}{sine_sk:9.1e}{dlam_sk:9.1e}")
    print("ms: medians (min: fastest); snap1: the numpy snapshot on one BLAS thread; "
          "full, rand: sklearn's solvers on all cores, wall clock (full1, rand1: one "
          "thread); one-thread runs and Rust in the thread's CPU time; "
          "np/rs: snap1 / Rust median (min: fastest / fastest); full1/rs, full/rs: "
          "sklearn full on one thread, on all cores / Rust median (>1: Rust faster); "
          "sin, dλ: largest "
          "principal angle and relative eigenvalue difference against numpy (np) "
          "and sklearn full (sk)")


if __name__ == "__main__":
    main()
