#!/usr/bin/python3
"""scikit-learn's GaussianMixture (full covariance) from our initial guess, for bench_fit.sh.

usage: sklearn_gmm.py TRAIN.npy HELD.npy INIT_PREFIX ITERS [SCORE_PREFIX...]

Fits with the initial guess's weights, means and precisions (INIT_PREFIX.weights/means/covs.npy
as written by `fit-bench gmm-npy`), at most ITERS iterations (tol 1e-3, sklearn's default
stopping rule on the lower bound per sample). Times every EM iteration by timestamping the
M-steps. Prints key=value lines:

  sk_iters, sk_converged, sk_total_s, sk_first_iter_s, sk_per_iter_s (mean of the iterations
  after the first, or the first if only one ran), sk_cpu_per_iter_s (the same in process CPU
  time), sk_held (mean held-out log-likelihood per
  sample), and held_<name> for each SCORE_PREFIX (another model scored by the same sklearn
  code, name = the prefix's basename).
"""
import os
import sys
import time
import warnings

import numpy as np
from sklearn.exceptions import ConvergenceWarning
from sklearn.mixture import GaussianMixture


def load_model(prefix):
    return (np.load(prefix + ".weights.npy"), np.load(prefix + ".means.npy"),
            np.load(prefix + ".covs.npy"))


def scorer(weights, means, covs):
    """A GaussianMixture holding the given parameters, so that score() uses sklearn's code."""
    g = GaussianMixture(n_components=len(weights), covariance_type="full")
    g.weights_ = weights / weights.sum()
    g.means_ = means
    g.covariances_ = covs
    g.precisions_cholesky_ = np.linalg.cholesky(np.linalg.inv(covs))
    return g


def main():
    if len(sys.argv) < 5:
        sys.exit(__doc__)
    train, held = np.load(sys.argv[1]), np.load(sys.argv[2])
    w, m, c = load_model(sys.argv[3])
    iters = int(sys.argv[4])
    stamps, cpu = [], []
    orig = GaussianMixture._m_step

    def timed_m_step(self, X, log_resp):
        orig(self, X, log_resp)
        stamps.append(time.perf_counter())
        cpu.append(time.process_time())

    GaussianMixture._m_step = timed_m_step
    gm = GaussianMixture(n_components=len(w), covariance_type="full", max_iter=iters, tol=1e-3,
                         reg_covar=1e-6, means_init=m, weights_init=w / w.sum(),
                         precisions_init=np.linalg.inv(c),
                         # All parameters are given; this only skips a pointless k-means.
                         init_params="random_from_data", random_state=0)
    t0, c0 = time.perf_counter(), time.process_time()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ConvergenceWarning)
        gm.fit(train)
    total = time.perf_counter() - t0
    GaussianMixture._m_step = orig
    steps, csteps = np.diff([t0] + stamps), np.diff([c0] + cpu)
    per = steps[1:].mean() if len(steps) > 1 else steps[0]
    cper = csteps[1:].mean() if len(csteps) > 1 else csteps[0]
    print(f"sk_iters={gm.n_iter_}")
    print(f"sk_converged={int(gm.converged_)}")
    print(f"sk_total_s={total:.3f}")
    print(f"sk_first_iter_s={steps[0]:.3f}")
    print(f"sk_per_iter_s={per:.3f}")
    print(f"sk_cpu_per_iter_s={cper:.3f}")
    print(f"sk_held={gm.score(held):.6f}")
    for prefix in sys.argv[5:]:
        name = os.path.basename(prefix)
        print(f"held_{name}={scorer(*load_model(prefix)).score(held):.6f}")


if __name__ == "__main__":
    main()
