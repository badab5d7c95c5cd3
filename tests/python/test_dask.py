# SPDX-License-Identifier: MIT
"""kinetrack.dask: a LocalCluster, and a real dask-scheduler with two
dask-worker processes, give the single-process result; a worker killed
mid-run has its tasks rerun and the result stays complete and identical."""

import json
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
import unittest

import distributed

import kinetrack
import kinetrack.dask
import support
from test_eval import read_csv, read_json, without_timings

OBJECTS = ["creamer", "tv_remote"]
VARIANTS = ["a_regular", "c_noisy"]
SETTINGS = {"n_divides": 1}


class DaskTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="kinetrack_py_dask_")
        root = cls.tmp.name
        cls.dataset = support.make_dataset(os.path.join(root, "dataset"),
                                           frames=16, objects=OBJECTS,
                                           variants=VARIANTS)
        cls.reference_out = os.path.join(root, "single_process")
        support.run_cli("eval", cls.dataset, "--variants", ",".join(VARIANTS),
                        "--n-divides", "1", "--out", cls.reference_out)

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def assert_same_as_single_process(self, out):
        self.assertEqual(read_csv(os.path.join(out, "results.csv")),
                         read_csv(os.path.join(self.reference_out, "results.csv")))
        self.assertEqual(read_json(os.path.join(out, "results.json")),
                         read_json(os.path.join(self.reference_out,
                                                "results.json")))

    def test_local_cluster(self):
        out = os.path.join(self.tmp.name, "local_cluster")
        with distributed.LocalCluster(n_workers=2, threads_per_worker=1,
                                      processes=True, dashboard_address=None) \
                as cluster, distributed.Client(cluster) as client:
            result = kinetrack.dask.evaluate(self.dataset, SETTINGS, client,
                                             variants=VARIANTS, out=out)
            # A parameter study: two settings, one result each.
            study = kinetrack.dask.evaluate(
                self.dataset, [SETTINGS, dict(SETTINGS, n_corr_iterations=2)],
                client, objects=["tv_remote"], variants=["c_noisy"])
            # The same through a grid file, on the cluster and locally.
            grid = os.path.join(self.tmp.name, "grid.yaml")
            with open(grid, "w") as f:
                f.write(f'%YAML:1.2\ndataset: "{self.dataset}"\n'
                        "objects: [ tv_remote ]\nvariants: [ c_noisy ]\n"
                        "n_divides: 1\n"
                        "grid:\n  Tracker: { n_corr_iterations: [ 5, 2 ] }\n")
            on_dask = kinetrack.study(grid, out=os.path.join(self.tmp.name, "sd"),
                                      client=client)
        local = kinetrack.study(grid, out=os.path.join(self.tmp.name, "sl"))
        self.assertEqual([without_timings([r]) for r in on_dask],
                         [without_timings([r]) for r in local])
        self.assertEqual(on_dask[1]["success_rate"], study[1].success_rate())
        self.assert_same_as_single_process(out)
        self.assertEqual(len(result.rows()), 4)
        self.assertEqual(len(study), 2)
        self.assertNotEqual(study[0].settings, study[1].settings)
        self.assertEqual(
            without_timings(study[1].rows()),
            without_timings(kinetrack.eval(self.dataset, objects=["tv_remote"],
                                           variants=["c_noisy"], n_divides=1,
                                           n_corr_iterations=2)))

    def start_cluster(self, root):
        scheduler_file = os.path.join(root, "scheduler.json")
        env = dict(os.environ)
        processes = {"scheduler": subprocess.Popen(
            ["dask-scheduler", "--scheduler-file", scheduler_file, "--port", "0",
             "--dashboard-address", ":0", "--host", "127.0.0.1"],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
            start_new_session=True)}
        deadline = time.time() + 60
        while not os.path.exists(scheduler_file) and time.time() < deadline:
            time.sleep(0.1)
        for name in ("worker_a", "worker_b"):
            processes[name] = subprocess.Popen(
                ["dask-worker", "--scheduler-file", scheduler_file,
                 "--nthreads", "1", "--nworkers", "1", "--name", name,
                 "--no-dashboard", "--host", "127.0.0.1"],
                env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                start_new_session=True)
        return scheduler_file, processes

    def stop_cluster(self, processes):
        for process in processes.values():
            if process.poll() is None:
                os.killpg(process.pid, signal.SIGKILL)
            process.wait()

    def test_real_scheduler_and_workers_and_a_killed_worker(self):
        root = os.path.join(self.tmp.name, "real_cluster")
        os.makedirs(root)
        scheduler_file, processes = self.start_cluster(root)
        try:
            with distributed.Client(scheduler_file=scheduler_file,
                                    timeout=60) as client:
                client.wait_for_workers(2, timeout=60)
                out = os.path.join(root, "out")
                kinetrack.dask.evaluate(self.dataset, SETTINGS, client,
                                        variants=VARIANTS, out=out)
                self.assert_same_as_single_process(out)

                # Again, killing worker_a (and its nanny) while it runs a
                # task; the scheduler reruns its tasks on worker_b.
                out_killed = os.path.join(root, "out_killed")
                finished = {}

                def run():
                    try:
                        finished["result"] = kinetrack.dask.evaluate(
                            self.dataset, dict(SETTINGS, frames=15), client,
                            variants=VARIANTS, out=out_killed)
                    except BaseException as error:  # reported below
                        finished["error"] = error

                thread = threading.Thread(target=run)
                thread.start()
                killed = False
                deadline = time.time() + 120
                while not killed and time.time() < deadline and thread.is_alive():
                    workers = client.scheduler_info()["workers"]
                    processing = client.processing()
                    for address, info in workers.items():
                        if info.get("name") == "worker_a" and processing.get(address):
                            os.killpg(processes["worker_a"].pid, signal.SIGKILL)
                            killed = True
                            break
                    time.sleep(0.01)
                thread.join(timeout=300)
                self.assertTrue(killed, "worker_a never ran a task")
                self.assertNotIn("error", finished, finished.get("error"))
                self.assertEqual(len(finished["result"].rows()), 4)
                self.assertEqual(processes["worker_a"].wait(timeout=10), -9)
                reference = kinetrack.evaluate(self.dataset, variants=VARIANTS,
                                               n_divides=1, frames=15)
                self.assertEqual(without_timings(finished["result"].rows()),
                                 without_timings(reference.rows()))
                self.assertEqual([f["translation_error_m"].tolist()
                                  for f in finished["result"].frames()],
                                 [f["translation_error_m"].tolist()
                                  for f in reference.frames()])
        finally:
            self.stop_cluster(processes)


if __name__ == "__main__":
    unittest.main()
