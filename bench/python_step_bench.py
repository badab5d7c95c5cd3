#!/usr/bin/env python3
# SPDX-License-Identifier: MIT
"""Overhead of a Python-driven tracking step against the C++ step.

Renders (once) a 640x512 RGB-D sequence, wires a region + depth tracker with
external cameras (tests/python/support.py's wiring), loads every frame into memory,
then per frame pushes colour and depth from numpy and steps. The C++ cost is
the cycle's own total (CycleReport.timings.total, measured inside RunCycle);
the Python cost is the wall time of push_color + push_depth + step(). Their
difference is what Python adds.

  PYTHONPATH=build/python python3 bench/python_step_bench.py \
      --objects-dir build/test_data/objects [--frames 120] [--repeats 3]
"""

import argparse
import os
import statistics
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "python"))
import kinetrack  # noqa: E402
import support  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--objects-dir", required=True)
    parser.add_argument("--frames", type=int, default=120)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--work", default=os.path.join(tempfile.gettempdir(),
                                                       "kinetrack_python_bench"))
    args = parser.parse_args()
    support.OBJECTS_DIR = args.objects_dir
    dataset = os.path.join(args.work, "dataset")
    if not os.path.exists(os.path.join(dataset, "dataset.yaml")):
        support.make_dataset(dataset, frames=args.frames)
    start = support.first_pose(dataset)
    config = support.wire(kinetrack.Config(), dataset,
                          os.path.join(args.work, "models"), start,
                          external=True, n_divides=4)
    sequence = os.path.join(dataset, support.OBJECT)
    frames = []
    for i in range(args.frames):
        color = kinetrack.read_image(os.path.join(sequence, "frames",
                                                  f"{support.VARIANT}{i:04d}.png"))
        depth = kinetrack.read_image(os.path.join(sequence, "depth",
                                                  f"{support.VARIANT}{i:04d}.png"))
        frames.append((np.ascontiguousarray(color), np.ascontiguousarray(depth)))
    python_ms, cpp_ms = [], []
    for _ in range(args.repeats):
        tracker = kinetrack.Tracker.from_config(config)
        tracker.detect_and_start()
        for color, depth in frames:
            begin = time.perf_counter()
            tracker.push_color("color_camera", color, order="bgr")
            tracker.push_depth("depth_camera", depth)
            report = tracker.step()
            python_ms.append(1000.0 * (time.perf_counter() - begin))
            cpp_ms.append(report.timings_ms["total"])
    py_median = statistics.median(python_ms)
    cpp_median = statistics.median(cpp_ms)
    print(f"frames: {len(python_ms)} ({args.repeats} x {args.frames}), 640x512, "
          "region + depth")
    print(f"C++ cycle (inside RunCycle): median {cpp_median:.3f} ms")
    print(f"Python push + push + step:   median {py_median:.3f} ms")
    print(f"overhead: {py_median - cpp_median:.3f} ms per frame, "
          f"{100.0 * (py_median - cpp_median) / cpp_median:.1f}%")


if __name__ == "__main__":
    main()
