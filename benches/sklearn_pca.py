#!/usr/bin/env python3
"""scikit-learn's PCA on the data sets of `benches/eigen.rs`, as the peer of
`Eigenspace::train`.

One command, from the repository root (the Rust bench writes the data):

    cargo bench --bench eigen && python3 benches/sklearn_pca.py

Arguments, if any, restrict the run to the data sets whose names start with
them (`mask_128`, `grey`, ...).

The script re-runs itself in `benches/.venv` (see `peer_venv.py`), installing
its pinned packages from PyPI where they are missing. For every data set
(masks / grey crops, 64x64 and 128x128, k = 50, 100, 200, l = 8) it times
`PCA(n_components=8).fit` with the 'full' (LAPACK SVD) and 'randomized'
solvers, with BLAS on all cores and on one thread, checks that sklearn's
subspace matches the Rust eigenspace written beside the data, and prints the
ratio to criterion's median for the Rust side.
"""

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import peer_venv

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "target" / "eigen-bench-data"
CRITERION = ROOT / "target" / "criterion" / "eigen_train"
PACKAGES = [peer_venv.NUMPY, "scikit-learn==1.7.2", "threadpoolctl==3.6.0"]
REPEATS = 10


def median_seconds(fn):
    times = []
    for _ in range(REPEATS):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    times.sort()
    return times[len(times) // 2]


def rust_median(kind, size, k):
    # criterion writes the parameter "64x64/k50" as the folder "64x64_k50".
    path = CRITERION / kind / f"{size}x{size}_k{k}" / "new" / "estimates.json"
    if not path.exists():
        return None
    return json.loads(path.read_text())["median"]["point_estimate"] / 1e9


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
    import numpy as np
    from sklearn.decomposition import PCA
    from threadpoolctl import threadpool_limits

    only = sys.argv[1:]
    if not DATA.exists():
        sys.exit(f"no data in {DATA}: run `cargo bench --bench eigen` first")
    print(f"numpy {np.__version__}, cores {os.cpu_count()}, median of {REPEATS}")
    print(f"{'set':<16}{'rust ms':>9}{'full ms':>9}{'full1 ms':>9}{'rand ms':>9}"
          f"{'rand1 ms':>9}{'snap1 ms':>9}{'ratio':>7}{'ratio1':>7}{'snap1':>7}"
          f"{'sin θ':>10}{'Δλ rel':>10}")
    for kind in ["mask", "grey"]:
        for size in [64, 128]:
            for k in [50, 100, 200]:
                name = f"{kind}_{size}_{k}"
                if only and not any(name.startswith(o) for o in only):
                    continue
                m = size * size
                x = np.fromfile(DATA / f"{name}.f64", dtype="<f8").reshape(k, m)
                rust = json.loads((DATA / f"{name}.json").read_text())
                l = len(rust["eigenvalues"])

                def fit(solver):
                    return PCA(n_components=l, svd_solver=solver, random_state=0).fit(x)

                full = median_seconds(lambda: fit("full"))
                rand = median_seconds(lambda: fit("randomized"))
                with threadpool_limits(limits=1):
                    full1 = median_seconds(lambda: fit("full"))
                    rand1 = median_seconds(lambda: fit("randomized"))
                    snap1 = median_seconds(lambda: snapshot(np, x, l))
                # Same subspace: largest principal angle between the spans.
                pca = fit("full")
                ours = np.asarray(rust["basis"]).reshape(m, l)
                theirs = pca.components_.T
                sine = np.linalg.norm(ours - theirs @ (theirs.T @ ours), 2)
                # sklearn divides by k - 1, the paper (and the Rust side) by k.
                lam = pca.explained_variance_ * (k - 1) / k
                dlam = np.max(np.abs(np.asarray(rust["eigenvalues"]) - lam) / lam)
                r = rust_median(kind, size, k)
                best, best1 = min(full, rand), min(full1, rand1)
                ratio = f"{best / r:7.1f}" if r else "      -"
                ratio1 = f"{best1 / r:7.1f}" if r else "      -"
                ratio_snap = f"{snap1 / r:7.2f}" if r else "      -"
                rust_ms = f"{r * 1e3:9.2f}" if r else "        -"
                print(f"{name:<16}{rust_ms}{full * 1e3:9.2f}{full1 * 1e3:9.2f}"
                      f"{rand * 1e3:9.2f}{rand1 * 1e3:9.2f}{snap1 * 1e3:9.2f}"
                      f"{ratio}{ratio1}{ratio_snap}"
                      f"{sine:10.1e}{dlam:10.1e}")
    print("ratio: fastest sklearn solver / Rust median (>1: Rust faster); "
          "ratio1: sklearn on one BLAS thread; snap1: the numpy snapshot on "
          "one BLAS thread / Rust median")


if __name__ == "__main__":
    main()
