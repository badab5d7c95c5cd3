# SPDX-License-Identifier: MIT
"""kinetrack: 6DoF tracking of rigid and articulated objects in colour and
depth images, driven from Python.

Trackers are built from M3T-format configuration files
(:meth:`Tracker.from_config`) or wired in Python with the same class and key
names (:class:`Config`); both go through the generator `kinetrack track`
uses. Images are pushed as numpy arrays into the configuration's
``ExternalColorCamera`` / ``ExternalDepthCamera`` entries. :func:`synth`
renders RBOT-style datasets, :func:`evaluate` / :func:`eval` run the RBOT
protocol, :mod:`kinetrack.dask` spreads evaluations over a Dask cluster.
See docs/python.md.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import tempfile
import weakref
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _kinetrack
from ._kinetrack import Error, read_image

__all__ = [
    "Error", "Tracker", "StepReport", "Config", "EvaluationResult",
    "synth", "evaluate", "evaluate_rtb", "eval", "study", "read_image",
    "config_schema",
]

PathLike = Union[str, "os.PathLike[str]"]


@dataclasses.dataclass
class StepReport:
    """What one tracking cycle did.

    Attributes:
      iteration: the cycle's number (0 for the first step).
      images_available: False when a camera had no image (a recording ended).
      timings_ms: milliseconds per phase (cameras, detection, starting,
        rendering, correspondences, optimization, results, publishers,
        viewers, total).
      states: optimizer name -> "idle", "detecting", "starting", "tracking"
        or "lost".
      quality: optimizer name -> tracking quality in [0, 1] (-1: no
        evidence yet).
      body_quality: body name -> quality in [0, 1] (-1: no evidence).
      n_rejected_steps: optimizer steps rejected in this cycle.
      last_rejection: why the last one was rejected ("" if none).
      steps: optimizer name -> its last optimization step in one line
        ("step accepted: 0.12 deg, 0.4 mm, predicted improvement 3.1", or
        the status and reason of a step not taken).
      brief_report: the whole cycle in one line (Tracker::BriefReport).
    """

    iteration: int
    images_available: bool
    timings_ms: Dict[str, float]
    states: Dict[str, str]
    quality: Dict[str, float]
    body_quality: Dict[str, float]
    n_rejected_steps: int
    last_rejection: str
    steps: Dict[str, str]
    brief_report: str


def _names(names: Union[None, str, Iterable[str]]) -> List[str]:
    if names is None:
        return []
    if isinstance(names, str):
        return [names]
    return list(names)


class Tracker:
    """A tracker generated from a configuration (M3T's YAML format).

    Build one with :meth:`from_config`. Drive it step by step
    (:meth:`start`, :meth:`detect`, :meth:`step`, :meth:`stop`) or with
    :meth:`run`, which does what ``kinetrack track`` does. Poses are 4x4
    float64 numpy arrays (``body2world_pose``, ``link2world_pose``).
    """

    def __init__(self, config: Union[PathLike, "Config"], *,
                 headless: bool = True, strict: bool = False,
                 replay: Optional[PathLike] = None):
        """Same as :meth:`from_config`."""
        self._directory = None
        if isinstance(config, Config):
            self._directory = tempfile.mkdtemp(prefix="kinetrack_config_")
            weakref.finalize(self, shutil.rmtree, self._directory, True)
            config = config.write(self._directory)
        self._core = _kinetrack._Tracker(
            os.fspath(config), headless, strict,
            os.fspath(replay) if replay is not None else "")

    @classmethod
    def from_config(cls, config: Union[PathLike, "Config"], *,
                    headless: bool = True, strict: bool = False,
                    replay: Optional[PathLike] = None) -> "Tracker":
        """Builds the tracker a configuration file (or a :class:`Config`)
        describes, loading or generating its models (the GIL is released
        meanwhile).

        Args:
          config: the main YAML file, or a Config wired in Python.
          headless: never open windows (the default; viewers save or do
            nothing).
          strict: every key that nothing reads is an error, not a warning.
          replay: a folder written by ``kinetrack record``; every camera is
            replaced by its recording.

        Raises:
          kinetrack.Error: for any problem of the configuration, naming the
            file, the entry and the key.
        """
        return cls(config, headless=headless, strict=strict, replay=replay)

    # State changes --------------------------------------------------------
    def start(self, optimizers: Union[None, str, Iterable[str]] = None) -> None:
        """Starts tracking the named optimizers (all if None) from their
        current poses (key t)."""
        self._core.control("start", _names(optimizers))

    def stop(self, optimizers: Union[None, str, Iterable[str]] = None) -> None:
        """Stops tracking (key s)."""
        self._core.control("stop", _names(optimizers))

    def detect(self, optimizers: Union[None, str, Iterable[str]] = None) -> None:
        """Runs the detectors at the next step (key d); tracking follows if
        the tracker's start_tracking_after_detection is set."""
        self._core.control("detect", _names(optimizers))

    def detect_and_start(
            self, optimizers: Union[None, str, Iterable[str]] = None) -> None:
        """Detection followed by tracking (key x)."""
        self._core.control("detect_and_start", _names(optimizers))

    # Cycles ---------------------------------------------------------------
    def step(self) -> StepReport:
        """Runs one cycle (cameras, detection, starting, tracking,
        publishers, viewers) with the GIL released.

        Raises:
          kinetrack.Error: when an external camera has never received an
            image.
        """
        report = StepReport(**self._core.step())
        if not report.images_available:
            for name in self.cameras:
                info = self._core.camera_info(name)
                if info["external"] and info["n_images"] == 0:
                    raise Error(
                        f"camera '{name}' has no image yet: push one with "
                        f"push_{info['kind']}() before step()")
        return report

    def run(self, frames: int = -1) -> List[StepReport]:
        """Does what ``kinetrack track`` does: starts tracking (detection
        first if the configuration has detectors), then runs cycles until a
        recorded camera ends or ``frames`` cycles ran (< 0: no limit).
        Returns the reports of the cycles that had images."""
        if self._core.has_detectors():
            self.detect_and_start()
        else:
            self.start()
        reports = []
        while frames < 0 or len(reports) < frames:
            report = StepReport(**self._core.step())
            if not report.images_available:
                break
            reports.append(report)
        return reports

    # Images ---------------------------------------------------------------
    def push_color(self, camera: str, image: np.ndarray, *, order: str) -> None:
        """Gives an ExternalColorCamera its next image.

        Args:
          camera: the camera's name in the configuration.
          image: H x W x 3 uint8, H and W the camera's intrinsics. A
            C-contiguous BGR array is used without a copy: do not write into
            it until the next push.
          order: "bgr" (OpenCV's order) or "rgb" (PIL, imageio, matplotlib),
            always named.

        Raises:
          ValueError: a wrong shape, dtype or order, or a camera that is not
            external, naming the camera and the expected layout.
        """
        self._core.push_color(camera, np.asarray(image), order)

    def push_depth(self, camera: str, image: np.ndarray) -> None:
        """Gives an ExternalDepthCamera its next image: H x W uint16 in units
        of the camera's depth_scale (used without a copy when contiguous) or
        float32 metres (converted; NaN, inf and <= 0 are missing depth).

        Raises:
          ValueError: a wrong shape or dtype, naming the camera and layout.
        """
        self._core.push_depth(camera, np.asarray(image))

    def image(self, camera: str) -> np.ndarray:
        """The camera's current image as a read-only array without a copy:
        H x W x 3 uint8 BGR for colour, H x W uint16 for depth."""
        return self._core.image(camera)

    def camera_info(self, camera: str) -> Dict[str, Any]:
        """kind ("color"/"depth"), external, intrinsics (M3T's keys),
        camera2world_pose, n_images and, for depth, depth_scale."""
        return self._core.camera_info(camera)

    # Poses and states -----------------------------------------------------
    def body2world_pose(self, body: str) -> np.ndarray:
        """The body's pose in the world frame (4x4 float64)."""
        return self._core.body2world_pose(body)

    def set_body2world_pose(self, body: str, pose: np.ndarray) -> None:
        """Moves the body (and its link, so the next step starts there).

        Raises:
          ValueError: unless pose is a rigid 4x4 transform.
        """
        self._core.set_body2world_pose(body, pose)

    def link2world_pose(self, link: str) -> np.ndarray:
        """The link's frame in the world (its body's pose if it has one)."""
        return self._core.link2world_pose(link)

    def set_link2world_pose(self, link: str, pose: np.ndarray) -> None:
        """Moves the link; poses below it in its kinematic tree follow."""
        self._core.set_link2world_pose(link, pose)

    def state(self, optimizer: str) -> str:
        """"idle", "detecting", "starting", "tracking" or "lost"."""
        return self._core.state(optimizer)

    def quality(self, optimizer: str) -> float:
        """Tracking quality of the last step in [0, 1] (-1: no evidence)."""
        return self._core.quality(optimizer)

    @property
    def name(self) -> str:
        return self._core.name()

    @property
    def cameras(self) -> List[str]:
        return self._core.camera_names()

    @property
    def bodies(self) -> List[str]:
        return self._core.body_names()

    @property
    def optimizers(self) -> List[str]:
        return self._core.optimizer_names()

    @property
    def links(self) -> List[str]:
        return self._core.link_names()

    @property
    def warnings(self) -> List[str]:
        """What the configuration check reported without failing."""
        return self._core.warnings()


# Configurations wired in Python ------------------------------------------

_schema_cache: Optional[Dict[str, Dict[str, Any]]] = None


def config_schema() -> Dict[str, Dict[str, Any]]:
    """Every configuration class: its entry keys (references, "name",
    "metafile_path") and metafile keys, as ``kinetrack schema`` prints."""
    global _schema_cache
    if _schema_cache is None:
        _schema_cache = {c["name"]: c for c in _kinetrack.config_schema()}
    return _schema_cache


def _yaml_string(text: str) -> str:
    escaped = text.replace("\\", "\\\\").replace('"', '\\"')
    return '"' + escaped + '"'


def _is_path_key(key: str) -> bool:
    return key.endswith("_path") or key.endswith("_directory")


def _yaml_value(key: str, value: Any, indent: str) -> str:
    """A value in OpenCV FileStorage YAML, as M3T writes it."""
    if isinstance(value, (bool, np.bool_)):
        return "1" if value else "0"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        text = repr(float(value))
        if text in ("nan", "inf", "-inf"):
            raise ValueError(f"key '{key}': {text} is not a valid value")
        return text
    if isinstance(value, os.PathLike) or (
            isinstance(value, str) and _is_path_key(key)
            and value != "INFER_FROM_NAME" and value != ""):
        return _yaml_string(os.path.abspath(os.fspath(value)))
    if isinstance(value, str):
        return _yaml_string(value)
    if isinstance(value, dict):
        inner = indent + "  "
        return "\n" + "".join(
            f"{inner}{k}: {_yaml_value(k, v, inner)}\n"
            for k, v in value.items()).rstrip("\n")
    array = np.asarray(value) if not isinstance(value, (list, tuple)) or (
        key.endswith("_pose") or key == "intrinsics_matrix") else None
    if array is not None and array.ndim == 2:
        data = ", ".join(repr(float(x)) for x in array.reshape(-1))
        return (f"!!opencv-matrix\n{indent}  rows: {array.shape[0]}\n"
                f"{indent}  cols: {array.shape[1]}\n{indent}  dt: d\n"
                f"{indent}  data: [ {data} ]")
    if isinstance(value, (list, tuple, np.ndarray)):
        return "[ " + ", ".join(
            _yaml_value(key, v, indent) for v in list(value)) + " ]"
    raise TypeError(f"key '{key}': cannot write a {type(value).__name__}")


def metafile_text(keys: Dict[str, Any]) -> str:
    """Keyword options as the text of an M3T metafile (OpenCV YAML)."""
    lines = ["%YAML:1.2"]
    for key, value in keys.items():
        lines.append(f"{key}: {_yaml_value(key, value, '')}")
    return "\n".join(lines) + "\n"


class Config:
    """A tracker configuration wired in Python with the configuration
    file's class and key names, written as M3T-format files and built by
    the same generator (so it behaves exactly like the YAML it writes).

    Each class of ``kinetrack schema`` is a method taking the entry's name
    and keyword options: references to other entries (``body="mug"``) and
    metafile keys (``n_lines_max=200``), told apart by the schema::

        config = kinetrack.Config()
        config.ExternalColorCamera("camera", intrinsics=dict(
            f_u=600.0, f_v=600.0, pp_x=320.0, pp_y=240.0,
            width=640, height=480))
        config.Body("mug", geometry_path="mug.obj", geometry_unit_in_meter=1.0)
        ...
        tracker = kinetrack.Tracker.from_config(config)

    Relative paths (keys ending in _path or _directory) are relative to the
    current directory. :meth:`write` saves the files.
    """

    def __init__(self) -> None:
        self._entries: List[Tuple[str, str, Dict[str, Any], Dict[str, Any]]] = []

    def add(self, class_name: str, name: str, **keys: Any) -> str:
        """Adds an entry of `class_name`; returns its name.

        Raises:
          ValueError: an unknown class, or a key the class does not have
            (listing the valid ones).
        """
        schema = config_schema()
        if class_name not in schema:
            raise ValueError(
                f"unknown configuration class '{class_name}' (classes: "
                + ", ".join(sorted(schema)) + ")")
        spec = schema[class_name]
        entry_keys = set(spec["entry_keys"]) - {"name"}
        metafile_keys = set(spec["metafile_keys"])
        refs: Dict[str, Any] = {}
        meta: Dict[str, Any] = {}
        for key, value in keys.items():
            if key in entry_keys:
                refs[key] = value
            elif key in metafile_keys:
                if spec["metafile"] == "none":
                    raise ValueError(f"{class_name} '{name}': has no metafile")
                meta[key] = value
            else:
                valid = sorted((entry_keys | metafile_keys))
                raise ValueError(
                    f"{class_name} '{name}': unknown key '{key}' (valid: "
                    + ", ".join(valid) + ")")
        if "metafile_path" in refs and meta:
            raise ValueError(
                f"{class_name} '{name}': give metafile_path or metafile keys, "
                "not both")
        if any(n == name and c == class_name for c, n, _, _ in self._entries):
            raise ValueError(f"another {class_name} is named '{name}'")
        self._entries.append((class_name, name, refs, meta))
        return name

    def __getattr__(self, class_name: str):
        if class_name.startswith("_") or class_name not in config_schema():
            raise AttributeError(class_name)

        def add_entry(name: str, **keys: Any) -> str:
            return self.add(class_name, name, **keys)

        add_entry.__name__ = class_name
        add_entry.__doc__ = (f"Adds a {class_name} entry (keys: "
                             + ", ".join(config_schema()[class_name]["entry_keys"]
                                         + config_schema()[class_name]["metafile_keys"])
                             + ").")
        return add_entry

    def write(self, directory: PathLike) -> str:
        """Writes config.yaml and one metafile per entry into `directory`
        (created if needed; existing files of the same names are replaced,
        nothing else is touched). Returns the path of config.yaml."""
        directory = os.path.abspath(os.fspath(directory))
        os.makedirs(directory, exist_ok=True)
        schema = config_schema()
        blocks: Dict[str, List[str]] = {}
        for class_name, name, refs, meta in self._entries:
            lines = [f"  - name: {_yaml_string(name)}"]
            if schema[class_name]["metafile"] != "none" and (
                    meta or schema[class_name]["metafile"] == "required") \
                    and "metafile_path" not in refs:
                file_name = f"{class_name}_{name}.yaml"
                with open(os.path.join(directory, file_name), "w") as f:
                    f.write(metafile_text(meta))
                lines.append(f"    metafile_path: {_yaml_string(file_name)}")
            for key, value in refs.items():
                if key == "metafile_path" or _is_path_key(key):
                    value = os.path.abspath(os.fspath(value))
                lines.append(f"    {key}: {_ref_value(key, value)}")
            blocks.setdefault(class_name, []).extend(lines)
        text = "%YAML:1.2\n# Written by kinetrack.Config (Python).\n"
        for class_name, lines in blocks.items():
            text += f"\n{class_name}:\n" + "\n".join(lines) + "\n"
        path = os.path.join(directory, "config.yaml")
        with open(path, "w") as f:
            f.write(text)
        return path


def _ref_value(key: str, value: Any) -> str:
    if isinstance(value, dict):
        return "{ " + ", ".join(
            f"{k}: {_ref_value(k, v)}" for k, v in value.items()) + " }"
    if isinstance(value, (list, tuple)):
        return "[ " + ", ".join(_ref_value(key, v) for v in value) + " ]"
    if isinstance(value, (bool, np.bool_)):
        return "1" if value else "0"
    if isinstance(value, (int, float, np.integer, np.floating)):
        return repr(value)
    return _yaml_string(os.fspath(value))


# Datasets and evaluations --------------------------------------------------

def synth(output: PathLike, objects: Sequence[str], *, objects_dir: PathLike,
          variants: Optional[Sequence[str]] = None, occluder: str = "wood_toy",
          frames: int = 300, seed: int = 1, speed: float = 1.0,
          bursts: float = 0.0, distance_per_diameter: float = 3.0,
          min_distance: float = 0.35, max_distance: float = 1.5,
          video_backgrounds: bool = False, depth: bool = True,
          supersampling: int = 3) -> str:
    """Renders RBOT-style sequences with ground truth (``kinetrack synth``;
    the same options). The GIL is released. Returns the dataset folder."""
    _kinetrack._synth(os.fspath(output), dict(
        objects_dir=os.fspath(objects_dir), objects=list(objects),
        variants=list(variants) if variants else None, occluder=occluder,
        frames=frames, seed=seed, speed=speed, bursts=bursts,
        distance_per_diameter=distance_per_diameter,
        min_distance=min_distance, max_distance=max_distance,
        video_backgrounds=video_backgrounds, depth=depth,
        supersampling=supersampling))
    return os.fspath(output)


def _number(text: str) -> Any:
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


class EvaluationResult:
    """The result of an evaluation (or of a shard of one): the CSV's rows,
    per-frame errors, success rates. Picklable losslessly (Dask ships it
    between processes); :meth:`merge` joins the parts of one evaluation."""

    def __init__(self, part: "_kinetrack._EvaluationPart"):
        self._part = part

    def rows(self) -> List[Dict[str, Any]]:
        """One dict per sequence with the columns of results.csv (numbers as
        int or float): ``pandas.DataFrame(result.rows())``."""
        columns = self._part.columns()
        return [{c: _number(v) for c, v in zip(columns, row)}
                for row in self._part.rows()]

    def frames(self) -> List[Dict[str, Any]]:
        """Per sequence: object, variant and numpy arrays over its tracked
        frames (frame, translation_error_m, rotation_error_rad, success,
        milliseconds, quality, flagged_lost)."""
        return self._part.frames()

    def success_rate(self, object: str = "", variant: str = "") -> float:
        """Frame-weighted success over the matching sequences (all if
        empty)."""
        return self._part.success_rate(object, variant)

    def table(self) -> str:
        """The success table ``kinetrack eval`` prints."""
        return self._part.table()

    @property
    def settings(self) -> str:
        return self._part.settings()

    @property
    def all_sequences(self) -> List[str]:
        """"object/variant" of every sequence of the whole evaluation."""
        return self._part.all_sequences()

    def write(self, out: PathLike) -> None:
        """Writes results.csv, results.json, plots/ and part.kteval, exactly
        as ``kinetrack eval --out`` does."""
        self._part.write(os.fspath(out))

    @staticmethod
    def merge(parts: Sequence["EvaluationResult"],
              sources: Optional[Sequence[str]] = None) -> "EvaluationResult":
        """Joins parts of one evaluation (shards, or per-sequence parts) in
        the evaluation's order. Raises kinetrack.Error for a missing,
        duplicated or foreign part."""
        sources = list(sources) if sources else [
            f"part {i + 1}" for i in range(len(parts))]
        return EvaluationResult(_kinetrack._EvaluationPart.merge(
            [p._part for p in parts], sources))

    def __getstate__(self):
        return {"part": self._part.serialize()}

    def __setstate__(self, state):
        self._part = _kinetrack._EvaluationPart.parse(state["part"], "pickle")

    def __repr__(self) -> str:
        return (f"EvaluationResult({len(self.rows())} sequences, "
                f"success {100 * self.success_rate():.1f}%)")


class _OptionsFiles:
    """Dicts of parameters written as metafiles for the evaluation."""

    def __init__(self) -> None:
        self.directory: Optional[str] = None

    def path(self, key: str, value: Any) -> Optional[str]:
        if value is None or isinstance(value, (str, os.PathLike)):
            return os.fspath(value) if value is not None else None
        if not isinstance(value, dict):
            raise TypeError(f"{key}: a metafile path or a dict of its keys")
        if self.directory is None:
            self.directory = tempfile.mkdtemp(prefix="kinetrack_eval_")
        path = os.path.join(self.directory, key + ".yaml")
        with open(path, "w") as f:
            f.write(metafile_text(value))
        return path

    def close(self) -> None:
        if self.directory:
            shutil.rmtree(self.directory, ignore_errors=True)


def _settings(files: "_OptionsFiles", options: Dict[str, Any],
              models: Optional[PathLike], **settings: Any) -> Dict[str, Any]:
    """The settings dict both evaluators take: ``settings`` as given, the
    model folder as a path, and each of ``options`` (a metafile path, a dict
    of its keys or None) as a metafile path that ``files`` keeps."""
    settings["models"] = os.fspath(models) if models is not None else None
    for key, value in options.items():
        settings[key] = files.path(key, value)
    return settings


def evaluate(dataset: PathLike, *, objects: Optional[Sequence[str]] = None,
             variants: Optional[Sequence[str]] = None,
             preset: str = "kinetrack", modalities: str = "region",
             model_occlusions: bool = False, measure_occlusions: bool = True,
             region_checking: bool = True, silhouette_checking: bool = False,
             reset_on_failure: bool = True, free_occluder: bool = False,
             cold_start: bool = False, detect_every: int = 0,
             detector: str = "color",
             threads: int = 1, frames: int = -1, n_corr_iterations: int = 0,
             n_update_iterations: int = 0, n_divides: int = 0,
             motion_prediction: float = -1.0,
             region_options: Union[None, PathLike, Dict[str, Any]] = None,
             depth_options: Union[None, PathLike, Dict[str, Any]] = None,
             texture_options: Union[None, PathLike, Dict[str, Any]] = None,
             optimizer_options: Union[None, PathLike, Dict[str, Any]] = None,
             tracker_options: Union[None, PathLike, Dict[str, Any]] = None,
             model_options: Union[None, PathLike, Dict[str, Any]] = None,
             detector_options: Union[None, PathLike, Dict[str, Any]] = None,
             models: Optional[PathLike] = None,
             init_poses: Optional[PathLike] = None,
             shard: Tuple[int, int] = (1, 1),
             out: Optional[PathLike] = None) -> EvaluationResult:
    """Runs the RBOT protocol on an RBOT-layout dataset, as ``kinetrack
    eval`` with the same settings (each keyword is the flag of the same
    name; measure_occlusions, region_checking and reset_on_failure are the
    positive forms of --no-...). The *_options take a metafile path or a
    dict of its keys (M3T's names); keys left out keep the preset's values.
    shard=(K, N) evaluates every N-th sequence from the K-th. detect_every=N
    measures detection from no pose on every N-th frame instead of tracking
    (each frame of the result is one detection, its quality the detector's
    score of its best candidate; detector "color" or "depth", with
    detector_options its keys, e.g. ``{"min_quality": 0.5}``). init_poses
    (BOP layout): a BOP results CSV whose poses in each scene's first image
    start the sequences instead of the truth. The GIL is released while it
    runs.

    Raises:
      kinetrack.Error: a missing sequence, mesh or file, a bad option.
    """
    files = _OptionsFiles()
    try:
        settings = _settings(
            files,
            dict(region_options=region_options, depth_options=depth_options,
                 texture_options=texture_options,
                 optimizer_options=optimizer_options,
                 tracker_options=tracker_options,
                 detector_options=detector_options,
                 model_options=model_options),
            models, preset=preset, modalities=modalities,
            model_occlusions=model_occlusions,
            measure_occlusions=measure_occlusions,
            region_checking=region_checking,
            silhouette_checking=silhouette_checking,
            reset_on_failure=reset_on_failure, free_occluder=free_occluder,
            cold_start=cold_start, detect_every=detect_every,
            detector=detector,
            threads=threads, frames=frames,
            n_corr_iterations=n_corr_iterations,
            n_update_iterations=n_update_iterations, n_divides=n_divides,
            motion_prediction=motion_prediction,
            init_poses=(os.fspath(init_poses) if init_poses is not None
                        else None),
            shard=tuple(shard))
        part = _kinetrack._evaluate(
            os.fspath(dataset), list(objects or []), list(variants or []),
            settings)
    finally:
        files.close()
    result = EvaluationResult(part)
    if out is not None:
        result.write(out)
    return result


def evaluate_rtb(dataset: PathLike, *, objects: Optional[Sequence[str]] = None,
                 variants: Optional[Sequence[str]] = None,
                 config: str = "combined", preset: str = "kinetrack",
                 modalities: str = "region_depth",
                 model_occlusions: bool = False,
                 measure_occlusions: bool = True, region_checking: bool = True,
                 silhouette_checking: bool = False, threads: int = 1,
                 frames: int = -1, n_corr_iterations: int = 0,
                 n_update_iterations: int = 0, n_divides: int = 0,
                 motion_prediction: float = -1.0,
                 region_options: Union[None, PathLike, Dict[str, Any]] = None,
                 depth_options: Union[None, PathLike, Dict[str, Any]] = None,
                 optimizer_options: Union[None, PathLike, Dict[str, Any]] = None,
                 tracker_options: Union[None, PathLike, Dict[str, Any]] = None,
                 model_options: Union[None, PathLike, Dict[str, Any]] = None,
                 models: Optional[PathLike] = None,
                 out: Optional[PathLike] = None) -> Dict[str, Any]:
    """Runs RTB's protocol (M3T's Robot Tracking Benchmark, docs/eval.md) on
    an RTB-layout dataset, as ``kinetrack eval`` does with the same
    settings: each object's own configuration (``config``: combined,
    independent, projected or constrained) tracked from the first frame's
    truth without restarts, every frame scored by RTB's ADD and ADD-S score.
    ``variants`` name difficulties and depth sensors (e.g. ``["test_hard",
    "depth_stereo"]``); ``preset="m3t-rtb"`` is M3T's RTB evaluator. Returns
    ``{"summary": [...], "sequences": [...]}``: M3T's table rows (name,
    frames, add_auc, adds_auc, ms_per_frame) and per sequence its title,
    parts and per-frame arrays (frame, add_score, adds_score, mean_add_m,
    milliseconds). With ``out``, results.json and rtb_results.csv are
    written there. The GIL is released while it runs.

    Raises:
      kinetrack.Error: a bad file of the dataset, a missing configuration,
      a bad option.
    """
    files = _OptionsFiles()
    try:
        settings = _settings(
            files,
            dict(region_options=region_options, depth_options=depth_options,
                 optimizer_options=optimizer_options,
                 tracker_options=tracker_options,
                 model_options=model_options),
            models, preset=preset, modalities=modalities,
            model_occlusions=model_occlusions,
            measure_occlusions=measure_occlusions,
            region_checking=region_checking,
            silhouette_checking=silhouette_checking,
            threads=threads, frames=frames,
            n_corr_iterations=n_corr_iterations,
            n_update_iterations=n_update_iterations, n_divides=n_divides,
            motion_prediction=motion_prediction)
        return _kinetrack._evaluate_rtb(
            os.fspath(dataset), list(objects or []), list(variants or []),
            config, settings, os.fspath(out) if out is not None else "")
    finally:
        files.close()


def eval(dataset: PathLike, **settings: Any) -> List[Dict[str, Any]]:  # noqa: A001
    """:func:`evaluate`, returning the rows of results.csv as a list of
    dicts (one per sequence): ``pandas.DataFrame(kinetrack.eval(...))``."""
    return evaluate(dataset, **settings).rows()


def study(grid: PathLike, *, out: PathLike, client: Any = None,
          threads: Optional[int] = None) -> List[Dict[str, Any]]:
    """A parameter study, as ``kinetrack study GRID.yaml --out OUT``: every
    combination of the grid's values is evaluated, locally or on a Dask
    ``client`` (one task per setting and sequence; workers need the dataset
    and `out` at the same paths). Writes out/study.csv, study.md, study.png
    and out/setting_<i>/ (each setting's results, as ``kinetrack eval``).

    Returns one dict per setting: "setting", the swept keys
    ("RegionModality.n_lines_max", ...), frames, success_rate, mean_ms,
    median_ms.

    Raises:
      kinetrack.Error: a bad grid file, or a setting whose value the
        evaluation rejects (before any evaluation runs).
    """
    out = os.path.abspath(os.fspath(out))
    plan = _kinetrack._StudyPlan(os.fspath(grid), out)
    settings = [plan.settings(i) for i in range(plan.n_settings())]
    if threads is not None:
        for s in settings:
            s["threads"] = threads
    dataset = plan.dataset()
    objects = plan.objects() or None
    variants = plan.variants() or None
    if client is not None:
        from . import dask as _dask
        results = _dask.evaluate(dataset, settings, client, objects=objects,
                                 variants=variants)
    else:
        results = [evaluate(dataset, objects=objects, variants=variants, **s)
                   for s in settings]
    for index, result in enumerate(results):
        result.write(os.path.join(out, f"setting_{index}"))
    plan.write_report([r._part for r in results], out)
    rows = []
    for index, result in enumerate(results):
        row: Dict[str, Any] = {"setting": index}
        for name, value in plan.values(index):
            row[name] = _number(value.strip('"'))
        row["frames"] = sum(len(f["frame"]) for f in result.frames())
        row["success_rate"] = result.success_rate()
        row["mean_ms"] = result._part.mean_ms()
        row["median_ms"] = result._part.median_ms()
        rows.append(row)
    return rows
