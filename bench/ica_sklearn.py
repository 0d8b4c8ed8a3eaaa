#!/usr/bin/python3
"""scikit-learn's FastICA on the same data as bench/ica_bench.cpp (the peer in docs/ica.md).

usage: ica_sklearn.py DATA.npy A_TRUE.npy COMPONENTS SEEDS MAX_ITER TOL
DATA is m x N (rows = signals, columns = samples); sklearn gets its transpose (samples x
features). Prints a SEED line per seed and one line: RESULT cpu_mean=.. cpu_first=.. seconds_first=.. seconds_mean=.. amari_first=.. amari_worst=..
worst_seed=.. converged_all=.. peak_mb=..  Run single-threaded: OPENBLAS_NUM_THREADS=1.
"""
import os

for var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(var, "1")

import resource  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import warnings  # noqa: E402

import numpy as np  # noqa: E402
from sklearn.decomposition import FastICA  # noqa: E402
from sklearn.exceptions import ConvergenceWarning  # noqa: E402


def amari_index(p):
    """Same normalisation as clothmix::ica::amari_index: 0 = perfect, 1 = worst."""
    q = np.abs(p)
    n = q.shape[0]
    rows = (q.sum(axis=1) / q.max(axis=1) - 1.0).sum()
    cols = (q.sum(axis=0) / q.max(axis=0) - 1.0).sum()
    return (rows + cols) / (2.0 * n * (n - 1))


def worst_match(p):
    """Same as worst_match in ica_bench.cpp: min over true sources of max |P_ij| / |P_i|."""
    q = np.abs(p) / np.linalg.norm(p, axis=1, keepdims=True)
    return q.max(axis=0).min()


def main():
    data, a_true_path, k, seeds, max_iter, tol = sys.argv[1:7]
    x = np.load(data)
    a_true = np.load(a_true_path)
    k, seeds, max_iter, tol = int(k), int(seeds), int(max_iter), float(tol)
    xt = np.ascontiguousarray(x.T)  # samples x features
    del x
    times, cpus, amaris, converged = [], [], [], []
    for seed in range(1, seeds + 1):
        ica = FastICA(n_components=k, algorithm="parallel", whiten="unit-variance",
                      fun="logcosh", max_iter=max_iter, tol=tol, random_state=seed)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", ConvergenceWarning)
            t0, c0 = time.perf_counter(), time.process_time()
            ica.fit(xt)
            times.append(time.perf_counter() - t0)
            cpus.append(time.process_time() - c0)
        converged.append(not any(issubclass(w.category, ConvergenceWarning) for w in caught))
        p = ica.components_ @ a_true
        amaris.append(amari_index(p))
        print(f"SEED seed={seed} amari={amaris[-1]:.5f} match={worst_match(p):.3f} "
              f"converged={int(converged[-1])} iterations={ica.n_iter_} seconds={times[-1]:.4f}",
              flush=True)
    worst = int(np.argmax(amaris))
    peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    print(f"RESULT cpu_mean={np.mean(cpus):.4f} cpu_first={cpus[0]:.4f} seconds_first={times[0]:.4f} seconds_mean={np.mean(times):.4f} "
          f"amari_first={amaris[0]:.5f} amari_mean={np.mean(amaris):.5f} amari_worst={amaris[worst]:.5f} worst_seed={worst + 1} "
          f"converged_all={int(all(converged))} peak_mb={peak_mb:.1f}", flush=True)


if __name__ == "__main__":
    main()
