# SPDX-License-Identifier: MIT
"""kinetrack.Tracker driven from Python: pushed numpy frames against
`kinetrack track` on the same sequence, Python wiring against YAML, errors,
image views and the GIL."""

import json
import os
import tempfile
import threading
import time
import unittest

import numpy as np

import kinetrack
import support


def frame_paths(dataset, index):
    sequence = os.path.join(dataset, support.OBJECT)
    return (os.path.join(sequence, "frames", f"{support.VARIANT}{index:04d}.png"),
            os.path.join(sequence, "depth", f"{support.VARIANT}{index:04d}.png"))


class TrackerTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory(prefix="kinetrack_py_")
        root = cls.tmp.name
        cls.dataset = support.make_dataset(os.path.join(root, "dataset"), frames=8)
        cls.models = os.path.join(root, "models")
        cls.start = support.first_pose(cls.dataset)
        cls.loader_config = support.wire(
            kinetrack.Config(), cls.dataset, cls.models, cls.start,
            external=False).write(os.path.join(root, "loader"))
        cls.external_config = support.wire(
            kinetrack.Config(), cls.dataset, cls.models, cls.start,
            external=True).write(os.path.join(root, "external"))
        # The reference: the command-line tool on the loader configuration.
        poses = os.path.join(root, "cli_poses.jsonl")
        support.run_cli("track", cls.loader_config, "--headless", "--poses", poses)
        with open(poses) as f:
            cls.cli_poses = [
                np.array(json.loads(line)["optimizers"][0]["links"][0]
                         ["link2world_pose"]).reshape(4, 4) for line in f]

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def track_pushed(self, depth_in_metres=False):
        tracker = kinetrack.Tracker.from_config(self.external_config)
        tracker.detect_and_start()
        poses = []
        for index in range(len(self.cli_poses)):
            color, depth = frame_paths(self.dataset, index)
            tracker.push_color("color_camera", kinetrack.read_image(color),
                               order="bgr")
            depth_image = np.array(kinetrack.read_image(depth))
            if depth_in_metres:
                depth_image = depth_image.astype(np.float32) * np.float32(0.001)
                depth_image[depth_image == 0] = np.nan
            tracker.push_depth("depth_camera", depth_image)
            report = tracker.step()
            self.assertEqual(report.states["optimizer"], "tracking")
            # Every step of the structure moved it: its last one in words.
            self.assertTrue(report.steps["optimizer"].startswith(
                "step accepted: "), report.steps)
            self.assertIn("optimizer: tracking, quality ", report.brief_report)
            poses.append(tracker.link2world_pose("link"))
        return tracker, poses

    def test_pushed_frames_track_as_the_command_line_tool(self):
        self.assertEqual(len(self.cli_poses), 8)
        _, poses = self.track_pushed()
        for index, (mine, cli) in enumerate(zip(poses, self.cli_poses)):
            np.testing.assert_allclose(mine, cli, atol=1e-6,
                                       err_msg=f"frame {index}")
        # And the tracking is real, not two runs frozen at the start: the
        # last pose is within RBOT's 5 cm / 5 deg of the ground truth, which
        # moved by more than that from the start.
        truth = support.first_pose(self.dataset, frame=len(poses) - 1)
        self.assertGreater(np.linalg.norm(truth[:3, 3] - self.start[:3, 3]), 0.05)
        self.assertLess(np.linalg.norm(poses[-1][:3, 3] - truth[:3, 3]), 0.05)
        rotation = poses[-1][:3, :3].T @ truth[:3, :3]
        angle = np.degrees(np.arccos(np.clip((np.trace(rotation) - 1) / 2, -1, 1)))
        self.assertLess(angle, 5.0)

    def test_the_command_line_tool_refuses_external_cameras_at_once(self):
        result = support.subprocess.run(
            [support.CLI, "track", self.external_config, "--headless"],
            capture_output=True, text=True)
        self.assertEqual(result.returncode, 1)
        self.assertIn("ExternalColorCamera, whose images are pushed from code",
                      result.stderr)

    def test_depth_in_metres_equals_depth_units(self):
        _, poses_units = self.track_pushed()
        _, poses_metres = self.track_pushed(depth_in_metres=True)
        for mine, other in zip(poses_metres, poses_units):
            np.testing.assert_allclose(mine, other, atol=1e-6)

    def test_python_wiring_equals_the_yaml_file(self):
        # The same tracker written by hand in M3T's format.
        root = os.path.join(self.tmp.name, "yaml")
        os.makedirs(root, exist_ok=True)
        sequence = os.path.join(self.dataset, support.OBJECT)

        def write(name, text):
            with open(os.path.join(root, name), "w") as f:
                f.write("%YAML:1.2\n" + text)

        write("body.yaml", f'geometry_path: "{sequence}/{support.OBJECT}.obj"\n'
                           "geometry_unit_in_meter: 0.001\n")
        write("region_model.yaml",
              f'model_path: "{self.models}/region_model.bin"\nn_divides: 1\n')
        write("depth_model.yaml",
              f'model_path: "{self.models}/depth_model.bin"\nn_divides: 1\n')
        pose = ", ".join(repr(float(v)) for v in self.start.reshape(-1))
        write("detector.yaml", "link2world_pose: !!opencv-matrix\n  rows: 4\n"
              f"  cols: 4\n  dt: d\n  data: [{pose}]\n")
        write("tracker.yaml", f"""
LoaderColorCamera:
  - name: color_camera
    metafile_path: "{sequence}/{support.VARIANT}_color_camera.yaml"
LoaderDepthCamera:
  - name: depth_camera
    metafile_path: "{sequence}/{support.VARIANT}_depth_camera.yaml"
Body:
  - name: {support.OBJECT}
    metafile_path: body.yaml
RegionModel:
  - name: region_model
    metafile_path: region_model.yaml
    body: {support.OBJECT}
DepthModel:
  - name: depth_model
    metafile_path: depth_model.yaml
    body: {support.OBJECT}
RegionModality:
  - name: region_modality
    body: {support.OBJECT}
    color_camera: color_camera
    region_model: region_model
    measure_occlusions: {{depth_camera: depth_camera}}
DepthModality:
  - name: depth_modality
    body: {support.OBJECT}
    depth_camera: depth_camera
    depth_model: depth_model
Link:
  - name: link
    body: {support.OBJECT}
    modalities: [region_modality, depth_modality]
Optimizer:
  - name: optimizer
    root_link: link
StaticDetector:
  - name: detector
    metafile_path: detector.yaml
    optimizer: optimizer
Tracker:
  - name: tracker
    optimizers: [optimizer]
    detectors: [detector]
""")
        from_yaml = kinetrack.Tracker.from_config(os.path.join(root, "tracker.yaml"))
        from_python = kinetrack.Tracker.from_config(support.wire(
            kinetrack.Config(), self.dataset, self.models, self.start,
            external=False))
        reports_yaml = from_yaml.run()
        reports_python = from_python.run()
        self.assertEqual(len(reports_yaml), 8)
        self.assertEqual(len(reports_python), 8)
        np.testing.assert_array_equal(from_yaml.body2world_pose(support.OBJECT),
                                      from_python.body2world_pose(support.OBJECT))
        np.testing.assert_allclose(from_python.body2world_pose(support.OBJECT),
                                   self.cli_poses[-1], atol=1e-6)

    def test_bad_images_raise_value_errors_naming_camera_and_layout(self):
        tracker = kinetrack.Tracker.from_config(self.external_config)
        info = tracker.camera_info("color_camera")
        h, w = info["intrinsics"]["height"], info["intrinsics"]["width"]
        with self.assertRaises(ValueError) as error:
            tracker.push_color("color_camera", np.zeros((h, w), np.uint8),
                               order="bgr")
        self.assertIn("camera 'color_camera' expects an array of shape "
                      f"({h}, {w}, 3) uint8 (BGR), got shape ({h}, {w}) uint8",
                      str(error.exception))
        with self.assertRaises(ValueError) as error:
            tracker.push_color("color_camera", np.zeros((h, w, 3), np.float32),
                               order="rgb")
        self.assertIn("(RGB), got shape", str(error.exception))
        with self.assertRaises(ValueError) as error:
            tracker.push_color("color_camera", np.zeros((h + 1, w, 3), np.uint8),
                               order="bgr")
        self.assertIn(f"got shape ({h + 1}, {w}, 3)", str(error.exception))
        with self.assertRaises(ValueError):
            tracker.push_color("color_camera", np.zeros((h, w, 3), np.uint8),
                               order="bgra")
        with self.assertRaises(TypeError):  # the order must be named
            tracker.push_color("color_camera", np.zeros((h, w, 3), np.uint8))
        with self.assertRaises(ValueError) as error:
            tracker.push_depth("depth_camera", np.zeros((h, w), np.int32))
        self.assertIn("camera 'depth_camera' expects an array of shape "
                      f"({h}, {w}) uint16 (units of depth_scale) or float32 "
                      "(metres), got shape", str(error.exception))
        with self.assertRaises(ValueError) as error:
            tracker.push_depth("color_camera", np.zeros((h, w), np.uint16))
        self.assertIn("not an ExternalDepthCamera", str(error.exception))
        with self.assertRaises(kinetrack.Error) as error:
            tracker.push_color("no_such_camera", np.zeros((h, w, 3), np.uint8),
                               order="bgr")
        self.assertIn("no camera named 'no_such_camera'", str(error.exception))
        # A step before any image says which camera lacks one.
        with self.assertRaises(kinetrack.Error) as error:
            tracker.step()
        self.assertIn("has no image yet", str(error.exception))

    def test_bad_configurations_raise_with_the_command_line_message(self):
        root = os.path.join(self.tmp.name, "bad")
        os.makedirs(root, exist_ok=True)
        path = os.path.join(root, "bad.yaml")
        with open(path, "w") as f:
            f.write("%YAML:1.2\nBody:\n  - name: b\n    metafile_path: missing.yaml\n"
                    "Tracker:\n  - name: t\n    optimizers: [o]\n")
        with self.assertRaises(kinetrack.Error) as error:
            kinetrack.Tracker.from_config(path)
        self.assertIsInstance(error.exception, RuntimeError)
        cli = support.subprocess.run([support.CLI, "track", path, "--headless"],
                                     capture_output=True, text=True)
        self.assertEqual(cli.returncode, 1)
        self.assertIn(str(error.exception), cli.stderr)
        self.assertIn("missing.yaml", str(error.exception))
        # Python wiring checks class and key names at once.
        config = kinetrack.Config()
        with self.assertRaises(ValueError) as error:
            config.Body("b", geometry_pth="x.obj")
        self.assertIn("unknown key 'geometry_pth'", str(error.exception))
        self.assertIn("geometry_path", str(error.exception))
        with self.assertRaises(AttributeError):
            config.NoSuchClass("x")
        with self.assertRaises(ValueError):
            config.add("NoSuchClass", "x")

    def test_poses_get_and_set(self):
        tracker = kinetrack.Tracker.from_config(self.external_config)
        pose = tracker.body2world_pose(support.OBJECT)
        self.assertEqual(pose.shape, (4, 4))
        moved = self.start.copy()
        moved[:3, 3] += [0.01, -0.02, 0.03]
        tracker.set_body2world_pose(support.OBJECT, moved)
        np.testing.assert_allclose(tracker.body2world_pose(support.OBJECT), moved,
                                   atol=1e-6)
        np.testing.assert_allclose(tracker.link2world_pose("link"), moved,
                                   atol=1e-6)
        with self.assertRaises(ValueError):
            tracker.set_link2world_pose("link", np.ones((4, 4)))
        with self.assertRaises(ValueError):
            tracker.set_link2world_pose("link", np.eye(3))
        with self.assertRaises(kinetrack.Error):
            tracker.body2world_pose("nobody")
        self.assertEqual(tracker.links, ["link"])
        self.assertEqual(tracker.optimizers, ["optimizer"])
        self.assertEqual(tracker.state("optimizer"), "idle")

    def test_images_are_shared_not_copied(self):
        tracker = kinetrack.Tracker.from_config(self.external_config)
        color, depth = frame_paths(self.dataset, 0)
        image = np.ascontiguousarray(kinetrack.read_image(color))
        tracker.push_color("color_camera", image, order="bgr")
        view = tracker.image("color_camera")
        self.assertTrue(np.shares_memory(view, image))
        self.assertFalse(view.flags.writeable)
        # RGB input is converted: the camera holds BGR.
        tracker.push_color("color_camera", image[:, :, ::-1], order="rgb")
        np.testing.assert_array_equal(tracker.image("color_camera"), image)
        depth_image = kinetrack.read_image(depth)
        self.assertEqual(depth_image.dtype, np.uint16)
        tracker.push_depth("depth_camera", depth_image)
        self.assertTrue(np.shares_memory(tracker.image("depth_camera"),
                                         depth_image))

    def test_the_gil_is_released_during_model_generation(self):
        counter = [0]
        stop = threading.Event()

        def count():
            while not stop.is_set():
                counter[0] += 1

        config = support.wire(kinetrack.Config(), self.dataset,
                              os.path.join(self.tmp.name, "models_gil"),
                              self.start, external=True, n_divides=2)
        thread = threading.Thread(target=count)
        thread.start()
        started = time.perf_counter()
        try:
            kinetrack.Tracker.from_config(config)
        finally:
            stop.set()
            thread.join()
        seconds = time.perf_counter() - started
        # A Python loop runs millions of times a second when it has the
        # GIL; with the GIL held by generation it would barely run.
        self.assertGreater(seconds, 0.5)
        self.assertGreater(counter[0], 100000 * seconds)


if __name__ == "__main__":
    unittest.main()
