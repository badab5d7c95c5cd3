#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Throughput of a parameter study on 1 and 2 Dask workers (LocalCluster,
one thread per worker) against the single-process evaluation.

  PYTHONPATH=build/python python3 bench/dask_study_bench.py \
      --objects-dir build/test_data/objects [--frames 60]
"""

import argparse
import os
import sys
import tempfile
import time

import distributed

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "python"))
import kinetrack  # noqa: E402
import kinetrack.dask  # noqa: E402
import support  # noqa: E402

OBJECTS = ["creamer", "tv_remote", "milk_carton"]
VARIANTS = ["a_regular", "c_noisy"]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects-dir", required=True)
    parser.add_argument("--frames", type=int, default=60)
    parser.add_argument("--work", default=os.path.join(tempfile.gettempdir(),
                                                       "kinetrack_dask_bench"))
    args = parser.parse_args()
    support.OBJECTS_DIR = args.objects_dir
    dataset = os.path.join(args.work, "dataset")
    if not os.path.exists(os.path.join(dataset, "dataset.yaml")):
        support.make_dataset(dataset, frames=args.frames, objects=OBJECTS,
                             variants=VARIANTS)
    study = [{"n_divides": 2, "n_corr_iterations": n} for n in (3, 5, 7)]
    n_sequences = len(study) * len(OBJECTS) * len(VARIANTS)
    # Models once, so that every run measures tracking only.
    kinetrack.evaluate(dataset, variants=VARIANTS, n_divides=2, frames=2)
    begin = time.perf_counter()
    for setting in study:
        kinetrack.evaluate(dataset, variants=VARIANTS, **setting)
    serial = time.perf_counter() - begin
    print(f"study: {len(study)} settings x {len(OBJECTS)} objects x "
          f"{len(VARIANTS)} variants = {n_sequences} sequences of "
          f"{args.frames - 1} tracked frames")
    print(f"single process: {serial:.1f} s, {n_sequences / serial:.2f} sequences/s")
    for n_workers in (1, 2):
        with distributed.LocalCluster(n_workers=n_workers, threads_per_worker=1,
                                      processes=True,
                                      dashboard_address=None) as cluster, \
                distributed.Client(cluster) as client:
            client.wait_for_workers(n_workers)
            begin = time.perf_counter()
            kinetrack.dask.evaluate(dataset, study, client, variants=VARIANTS)
            seconds = time.perf_counter() - begin
        print(f"dask, {n_workers} worker(s): {seconds:.1f} s, "
              f"{n_sequences / seconds:.2f} sequences/s")


if __name__ == "__main__":
    main()
