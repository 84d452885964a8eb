#!/usr/bin/python3
"""Fits scikit-learn's GaussianMixture to the rows `bopt-gmm-bench em --write-data`
wrote, with the settings FitGmm defaults to, and prints time per fit and the mean
log-likelihood, for comparison with the bench's own table.

Developer tool, not part of CI. Needs the Debian package (apt-get install -y
python3-sklearn) and the system interpreter:

    bopt-gmm-bench em --write-data /tmp/em_rows.csv
    /usr/bin/python3 scripts/compare_sklearn.py /tmp/em_rows.csv [--repeats N]
"""

import argparse
import os
import statistics
import time

# One BLAS thread, as FitGmm uses one core; several threads on a shared
# machine made scikit-learn slower and its timings erratic.
for variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(variable, "1")

import numpy as np  # noqa: E402  (after the thread settings)
import sklearn  # noqa: E402
from sklearn.mixture import GaussianMixture  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("csv", help="rows [s, s_dot], one per line, no header")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--components", type=int, nargs="+", default=[3, 5, 7])
    parser.add_argument("--n-init", type=int, nargs="+", default=[1, 20])
    parser.add_argument("--seed", type=int, default=0, help="random_state of the fits")
    args = parser.parse_args()

    rows = np.loadtxt(args.csv, delimiter=",")
    print(f"scikit-learn {sklearn.__version__}: GaussianMixture on {rows.shape[0]} x "
          f"{rows.shape[1]} rows, {args.repeats} repeats per setting")
    print(f"{'K':<4}{'n_init':<8}{'median ms':<13}{'min ms':<10}{'mean loglik':<14}"
          f"{'iters':<7}converged")
    for k in args.components:
        for n_init in args.n_init:
            times = []
            for _ in range(args.repeats):
                model = GaussianMixture(n_components=k, covariance_type="full", tol=1e-3,
                                        reg_covar=1e-6, max_iter=100, n_init=n_init,
                                        init_params="kmeans", random_state=args.seed)
                begin = time.perf_counter()
                model.fit(rows)
                times.append((time.perf_counter() - begin) * 1e3)
            score = model.score(rows)
            print(f"{k:<4}{n_init:<8}{statistics.median(times):<13.3f}{min(times):<10.3f}"
                  f"{score:<14.6f}{model.n_iter_:<7}{'yes' if model.converged_ else 'no'}")


if __name__ == "__main__":
    main()
