# SPDX-License-Identifier: MIT
"""Shared fixtures of the Python tests: a small synthetic RGB-D sequence and
configurations that track it."""

import os
import subprocess
import tempfile

import numpy as np

import kinetrack

CLI = os.environ.get("KINETRACK_CLI", "kinetrack")
OBJECTS_DIR = os.environ.get("KINETRACK_TEST_OBJECTS_DIR", "")
OBJECT = "creamer"
VARIANT = "a_regular"


def make_dataset(root, frames=8, objects=(OBJECT,), variants=(VARIANT,)):
    """Renders an RBOT-style dataset (CPU, a few seconds)."""
    return kinetrack.synth(root, list(objects), objects_dir=OBJECTS_DIR,
                           variants=list(variants), frames=frames,
                           supersampling=1, speed=1.5)


def first_pose(dataset, object_name=OBJECT, frame=0):
    """body2camera of `frame` (RBOT's poses_first.txt, millimetres)."""
    with open(os.path.join(dataset, object_name, "poses_first.txt")) as f:
        f.readline()
        for _ in range(frame):
            f.readline()
        values = [float(v) for v in f.readline().split()]
    pose = np.eye(4)
    pose[:3, :3] = np.array(values[:9]).reshape(3, 3)
    pose[:3, 3] = np.array(values[9:12]) / 1000.0
    return pose


def intrinsics(dataset):
    """The dataset's intrinsics as M3T's keys (read from its camera file)."""
    path = os.path.join(dataset, OBJECT, VARIANT + "_color_camera.yaml")
    keys = {}
    with open(path) as f:
        for line in f:
            name, _, value = line.strip().partition(":")
            if name in ("f_u", "f_v", "pp_x", "pp_y", "width", "height"):
                keys[name] = float(value) if "." in value or "e" in value \
                    else int(value)
    return keys


def wire(config, dataset, models, start_pose, external, n_divides=1):
    """The same region + depth tracker, with loader or external cameras."""
    sequence = os.path.join(dataset, OBJECT)
    if external:
        config.ExternalColorCamera("color_camera",
                                   intrinsics=intrinsics(dataset))
        config.ExternalDepthCamera("depth_camera",
                                   intrinsics=intrinsics(dataset),
                                   depth_scale=0.001)
    else:
        config.LoaderColorCamera(
            "color_camera",
            metafile_path=os.path.join(sequence, VARIANT + "_color_camera.yaml"))
        config.LoaderDepthCamera(
            "depth_camera",
            metafile_path=os.path.join(sequence, VARIANT + "_depth_camera.yaml"))
    config.Body(OBJECT, geometry_path=os.path.join(sequence, OBJECT + ".obj"),
                geometry_unit_in_meter=0.001)
    config.RegionModel("region_model", body=OBJECT, n_divides=n_divides,
                       model_path=os.path.join(models, "region_model.bin"))
    config.DepthModel("depth_model", body=OBJECT, n_divides=n_divides,
                      model_path=os.path.join(models, "depth_model.bin"))
    config.RegionModality("region_modality", body=OBJECT,
                          color_camera="color_camera",
                          region_model="region_model",
                          measure_occlusions={"depth_camera": "depth_camera"})
    config.DepthModality("depth_modality", body=OBJECT,
                         depth_camera="depth_camera", depth_model="depth_model")
    config.Link("link", body=OBJECT,
                modalities=["region_modality", "depth_modality"])
    config.Optimizer("optimizer", root_link="link")
    config.StaticDetector("detector", optimizer="optimizer",
                          link2world_pose=start_pose)
    config.Tracker("tracker", optimizers=["optimizer"], detectors=["detector"])
    return config


def run_cli(*arguments):
    return subprocess.run([CLI, *arguments], check=True, capture_output=True,
                          text=True)


class TemporaryDirectory(tempfile.TemporaryDirectory):
    pass
