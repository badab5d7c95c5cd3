// SPDX-License-Identifier: MIT
// The tracker process. Each cycle: update cameras, update subscribers, make
// link and body poses consistent, then per kinematic structure (optimizer)
// in state detecting / starting / tracking run the Detecting step
// (detectors, refiners), the Starting step (renderers, start modalities,
// initialize shared color histograms) or the Tracking step (n_corr_iterations
// x [renderers, correspondences, n_update_iterations x (gradients and
// Hessians, optimization)], then renderers, modality results and histogram
// updates); then publishers and viewers. See docs/tracker.md.
#ifndef KINETRACK_TRACKER_TRACKER_H_
#define KINETRACK_TRACKER_TRACKER_H_

#include <kinetrack/optim/optimizer.h>
#include <kinetrack/tracker/detector.h>
#include <kinetrack/tracker/refiner.h>
#include <kinetrack/tracker/viewer.h>

#include <atomic>
#include <exception>
#include <filesystem>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

namespace kinetrack {

class Tracker;

class Publisher {
 public:
  virtual ~Publisher() = default;
  /// Called once per cycle, after the tracking step.
  virtual void UpdatePublisher(int iteration, const Tracker &tracker) = 0;
  const std::string &name() const { return name_; }

 protected:
  explicit Publisher(std::string name) : name_(std::move(name)) {}

 private:
  std::string name_;
};

class Subscriber {
 public:
  virtual ~Subscriber() = default;
  /// Called once per cycle, before detection and tracking; may change
  /// poses or the tracker's states.
  virtual void UpdateSubscriber(int iteration, Tracker &tracker) = 0;
  const std::string &name() const { return name_; }

 protected:
  explicit Subscriber(std::string name) : name_(std::move(name)) {}

 private:
  std::string name_;
};

/// M3T's Tracker keys.
struct TrackerOptions {
  /// Correspondence iterations per frame.
  int n_corr_iterations = 5;
  /// Update iterations per correspondence iteration.
  int n_update_iterations = 2;
  /// Wait for every camera's next image (recorded sequences); otherwise
  /// cycles run every cycle_duration.
  bool synchronize_cameras = true;
  /// Start tracking right after a detection.
  bool start_tracking_after_detection = false;
  int cycle_duration = 33;  ///< Ms per cycle when cameras are not synchronized.
  int visualization_time =
      0;                ///< ms modality visualizations stay (0: until a key)
  int viewer_time = 1;  ///< ms viewer windows wait for keys (0: until a key)
  /// Fraction of the last frame's root-link motion applied as a prediction
  /// before each tracking step (constant-velocity model; 0 = off, as in
  /// M3T; kinetrack extension). A start in the same iteration as a step
  /// corrects that step's pose and keeps the motion to it; other starts
  /// predict nothing until the body has moved.
  float motion_prediction = 0.0f;
  /// With motion_prediction: in directions the modalities barely inform
  /// (the turn of a near-symmetric body about its axis, a small body's
  /// depth), where the optimizer keeps the predicted pose, the velocity is
  /// kept whole instead of shrinking to the applied fraction each frame.
  /// How much is kept per direction weighs the modalities' Hessian against
  /// the optimizer's Tikhonov parameters (docs/eval.md, "Motion the
  /// modalities do not see"; kinetrack extension).
  bool hold_unobserved_motion = true;
  /// Loss detection (kinetrack extension): an optimizer whose tracking
  /// quality (Tracker::quality) stays below lost_quality_threshold for
  /// n_lost_frames frames in a row goes to state `lost`, and back to
  /// `tracking` once it reaches the threshold again. Lost optimizers keep
  /// being tracked (the object may come back near its last pose) unless
  /// `relocalize` is set. n_lost_frames 0: never lost.
  float lost_quality_threshold = 0.2f;
  /// Poor frames in a row before an optimizer goes lost (0: never).
  int n_lost_frames = 3;
  /// Lost optimizers that have detectors run them every frame (state
  /// `detecting`) until one finds the object, then start tracking again
  /// (kinetrack extension; M3T detects only when asked).
  bool relocalize = false;
  /// The step's result is the mean of the poses after its last n
  /// correspondence iterations instead of the last one (kinetrack
  /// extension; 0 or 1: the last, as M3T). Each iteration samples its
  /// correspondence lines anew at the pose it starts from, so once
  /// converged the pose jitters about the optimum by a fraction of a degree
  /// (0.4-1.0 deg and 0.5-3 mm per iteration at scale 1, docs/eval.md); the
  /// mean cuts that jitter. Averaged per link: the root link's pose and
  /// every other link's joint poses (rotations by their normalised
  /// quaternion mean, which keeps a joint's rotation axis), so joint
  /// constraints hold. -1: the iterations at which every modality of the
  /// step has reached the last entry of its scales, standard deviations and
  /// considered distances (Modality::n_scheduled_iterations), if at least
  /// two; kinetrack's evaluation preset uses -1 (with 7 iterations and the
  /// region scales 5, 2, 2, 1: the last 4).
  int n_averaged_corr_iterations = 0;
  /// Threads for the modalities of a tracking step (kinetrack extension):
  /// the modalities' correspondences, gradients and Hessians run in
  /// parallel, bit for bit the results of one thread (each modality reads
  /// shared images and renders and writes only its own state). 1: one
  /// thread, as M3T; 0: one per core. `kinetrack eval --threads N` with
  /// N > 1 tracks on one thread per sequence.
  int n_threads = 1;

  void Validate() const;
  template <typename Visitor>
  void Visit(Visitor &v) {
    v.Optional("n_corr_iterations", &n_corr_iterations);
    v.Optional("n_update_iterations", &n_update_iterations);
    v.Optional("synchronize_cameras", &synchronize_cameras);
    v.Optional("start_tracking_after_detection",
               &start_tracking_after_detection);
    v.Optional("cycle_duration", &cycle_duration);
    v.Optional("visualization_time", &visualization_time);
    v.Optional("viewer_time", &viewer_time);
    v.Optional("motion_prediction", &motion_prediction);
    v.Optional("hold_unobserved_motion", &hold_unobserved_motion);
    v.Optional("lost_quality_threshold", &lost_quality_threshold);
    v.Optional("n_lost_frames", &n_lost_frames);
    v.Optional("relocalize", &relocalize);
    v.Optional("n_averaged_corr_iterations", &n_averaged_corr_iterations);
    v.Optional("n_threads", &n_threads);
  }
};

/// Everything a tracker drives (non-owning).
struct TrackerComponents {
  std::vector<Optimizer *> optimizers;
  std::vector<Detector *> detectors;
  std::vector<Refiner *> refiners;
  std::vector<Publisher *> publishers;
  std::vector<Subscriber *> subscribers;
  std::vector<Viewer *> viewers;
};

enum class TrackingState { kIdle, kDetecting, kStarting, kTracking, kLost };
const char *TrackingStateName(TrackingState state);

/// Time spent in each phase of one cycle, milliseconds.
struct CycleTimings {
  double cameras = 0, subscribers = 0, detection = 0, starting = 0;
  double rendering = 0, correspondences = 0, optimization = 0, results = 0;
  double publishers = 0, viewers = 0, total = 0;
};

struct CycleReport {
  int iteration = 0;
  bool images_available = true;  ///< false: a camera ran out of images
  CycleTimings timings;
  int n_rejected_steps = 0;    ///< optimizer steps that were rejected
  std::string last_rejection;  ///< "<optimizer>: <reason>" of the last one
};

/// Why RunTrackerProcess returned.
enum class StopReason { kQuit, kEndOfSequence, kFrameLimit };

class Tracker {
 public:
  using Options = TrackerOptions;
  /// Throws Error for duplicate or unknown components (a detector of an
  /// optimizer the tracker does not run, ...).
  Tracker(std::string name, const TrackerComponents &components,
          const Options &options = {});
  ~Tracker();
  Tracker(const Tracker &) = delete;
  Tracker &operator=(const Tracker &) = delete;
  static std::unique_ptr<Tracker> FromMetafile(
      const std::string &name, const std::filesystem::path &path,
      const TrackerComponents &components);

  /// Runs cycles until quit, the end of a recorded sequence or `max_cycles`
  /// (< 0: unlimited). Detection and/or tracking start for the named
  /// optimizers (all if empty) first.
  StopReason RunTrackerProcess(
      bool execute_detection, bool start_tracking,
      const std::vector<std::string> &optimizer_names = {},
      int max_cycles = -1);
  /// Safe to call from another thread or a signal handler.
  void QuitTrackerProcess() { quit_ = true; }
  bool quit_requested() const { return quit_; }

  /// State changes; names select optimizers (all if empty). Unknown names
  /// throw Error naming them.
  /// Detection, followed by tracking if start_tracking_after_detection is set.
  void ExecuteDetection(const std::vector<std::string> &optimizer_names = {});
  /// Detection followed by tracking (key x), whatever the option says.
  void ExecuteDetectionAndStartTracking(
      const std::vector<std::string> &optimizer_names = {});
  void StartTracking(const std::vector<std::string> &optimizer_names = {});
  void StopTracking(const std::vector<std::string> &optimizer_names = {});
  /// Keys of the viewer windows: t start, s stop, d detect, x detect and
  /// start, q quit (also upper case). Returns false for other keys.
  bool HandleKey(int key);

  // One cycle, step by step (RunTrackerProcess calls these in order).
  /// false if a camera has no new image (end of a recorded sequence).
  bool UpdateCameras();
  void UpdateSubscribers(int iteration);
  void CalculateConsistentPoses();
  /// With `relocalize`: lost optimizers that have detectors go to
  /// detecting (and start tracking once detected).
  void StartRelocalization();
  void ExecuteDetectingStep(int iteration);
  void ExecuteStartingStep(int iteration);
  void ExecuteTrackingStep(int iteration);
  void UpdatePublishers(int iteration);
  void UpdateViewers(int iteration);
  /// All of the above once, with timings.
  CycleReport RunCycle(int iteration);

  TrackingState state(const Optimizer &optimizer) const;
  TrackingState state(const std::string &optimizer_name) const;
  /// Tracking quality of the optimizer's last tracking step in [0, 1]: the
  /// lowest over its bodies of the mean quality of each body's modalities
  /// (Modality::quality); -1 before any step or without evidence.
  float quality(const Optimizer &optimizer) const;
  /// The same per body of the optimizer (body name, quality; -1 for a body
  /// without evidence in the last step).
  std::vector<std::pair<std::string, float>> body_qualities(
      const Optimizer &optimizer) const;
  /// Times the optimizer went lost, and times relocalisation restarted it.
  int n_losses(const Optimizer &optimizer) const;
  int n_recoveries(const Optimizer &optimizer) const;
  const std::string &name() const { return name_; }
  const Options &options() const { return options_; }
  const TrackerComponents &components() const { return components_; }
  Optimizer *optimizer(const std::string &name) const;
  const CycleReport &last_report() const { return report_; }
  /// The optimizer's last optimization step (the last update iteration of
  /// its last tracking step); nullptr before its first.
  const OptimizationSummary *last_summary(const Optimizer &optimizer) const;
  /// One line on the last cycle: its number and time, then per optimizer
  /// its state, quality and last step, e.g. "cycle 12, 1.21 ms; body:
  /// tracking, quality 0.84, step accepted: 0.12 deg, 0.4 mm, ...".
  std::string BriefReport() const;
  /// Cameras of all modalities, deduplicated.
  const std::vector<Camera *> &cameras() const { return cameras_; }

 private:
  std::vector<Optimizer *> Select(const std::vector<std::string> &names) const;
  std::vector<Optimizer *> InState(TrackingState state) const;
  /// Appends the optimizers in `state` to `optimizers`.
  void AppendInState(TrackingState state,
                     std::vector<Optimizer *> *optimizers) const;
  void SetState(const std::vector<Optimizer *> &optimizers,
                TrackingState state);
  void WaitForKeys(int milliseconds);

  std::string name_;
  TrackerComponents components_;
  Options options_;
  std::map<const Optimizer *, TrackingState> states_;
  struct MotionHistory {
    Transform3fA last_link2world_pose = Transform3fA::Identity();
    Transform3fA previous_link2world_pose = Transform3fA::Identity();
    Vector6f velocity = Vector6f::Zero();  ///< log of the last motion
    /// The part of velocity the last prediction applied (0: none).
    Vector6f applied = Vector6f::Zero();
    int n_poses = 0;
    /// Iteration of the tracking step that recorded last_link2world_pose
    /// while the optimizer was tracking (not lost); -1 otherwise.
    int last_tracked_iteration = -1;
  };
  std::map<const Optimizer *, MotionHistory> motion_;
  struct QualityHistory {
    float quality = -1.0f;
    std::vector<std::pair<std::string, float>> bodies;
    std::vector<QualityMean> means;  // per body, as in `bodies`
    int n_poor_frames = 0;
    int n_losses = 0;
    int n_recoveries = 0;
    bool relocalizing = false;
  };
  std::map<const Optimizer *, QualityHistory> quality_;
  std::map<const Optimizer *, OptimizationSummary> summaries_;
  void UpdateQuality(const std::vector<Optimizer *> &tracking);
  void PredictMotion(const std::vector<Optimizer *> &tracking);
  void RecordMotion(const std::vector<Optimizer *> &tracking, int iteration);
  /// Sets the motion history of an optimizer that starts at `iteration`.
  void RestartMotion(const Optimizer *optimizer, int iteration);
  std::set<const Optimizer *> start_after_detection_;
  /// What a tracking step works on, kept between frames so that a step
  /// allocates nothing once the tracker has run.
  struct StepScratch {
    std::vector<Optimizer *> optimizers;
    std::vector<Modality *> modalities;
    std::vector<Renderer *> correspondence_renderers, results_renderers;
    std::vector<ColorHistograms *> shared_histograms;
    std::vector<std::exception_ptr> modality_errors;  // of parallel phases
    // Sums of the averaged iterations' poses: per optimizer and link, the
    // root's link2world (or a link's joint2parent) and body2joint poses.
    struct PoseSum {
      Eigen::Vector4f quaternion = Eigen::Vector4f::Zero();
      Eigen::Vector4f reference = Eigen::Vector4f::Zero();
      Eigen::Vector3f translation = Eigen::Vector3f::Zero();
      void Add(const Transform3fA &pose);
      Transform3fA Mean(int n) const;
    };
    std::vector<PoseSum> pose_sums;
  } step_;
  void AddToPoseSums(const std::vector<Optimizer *> &tracking);
  void SetMeanPoses(const std::vector<Optimizer *> &tracking, int n);
  /// Threads besides the caller's that run modalities (n_threads != 1).
  class WorkerPool;
  std::unique_ptr<WorkerPool> pool_;
  /// call(m) for every modality: on the pool where there is one, else in
  /// order; the first modality's exception (in list order) is rethrown.
  template <typename Call>
  void ForEachModality(const std::vector<Modality *> &modalities, Call call);
  std::vector<Camera *> cameras_;
  std::atomic<bool> quit_{false};
  CycleReport report_;
};

}  // namespace kinetrack

#endif  // KINETRACK_TRACKER_TRACKER_H_
