// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/core/logging.h>
#include <kinetrack/core/stopwatch.h>
#include <kinetrack/core/text.h>
#include <kinetrack/io/metafile.h>
#include <kinetrack/modality/color_histograms.h>
#include <kinetrack/tracker/tracker.h>

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <exception>
#include <mutex>
#include <opencv2/highgui.hpp>
#include <set>
#include <system_error>
#include <thread>

namespace kinetrack {

const char *TrackingStateName(TrackingState state) {
  switch (state) {
    case TrackingState::kIdle:
      return "idle";
    case TrackingState::kDetecting:
      return "detecting";
    case TrackingState::kStarting:
      return "starting";
    case TrackingState::kTracking:
      return "tracking";
    case TrackingState::kLost:
      return "lost";
  }
  return "unknown";
}

void TrackerOptions::Validate() const {
  if (n_corr_iterations < 1 || n_corr_iterations > 100)
    throw Error("must be in 1..100, got " + std::to_string(n_corr_iterations),
                {}, "n_corr_iterations");
  if (n_update_iterations < 1 || n_update_iterations > 100)
    throw Error("must be in 1..100, got " + std::to_string(n_update_iterations),
                {}, "n_update_iterations");
  if (cycle_duration < 0) throw Error("must be >= 0 ms", {}, "cycle_duration");
  if (visualization_time < 0)
    throw Error("must be >= 0 ms", {}, "visualization_time");
  if (viewer_time < 0) throw Error("must be >= 0 ms", {}, "viewer_time");
  if (!(motion_prediction >= 0.0f && motion_prediction <= 1.0f))
    throw Error("must be in [0, 1], got " + std::to_string(motion_prediction),
                {}, "motion_prediction");
  if (!(lost_quality_threshold >= 0.0f && lost_quality_threshold <= 1.0f))
    throw Error(
        "must be in [0, 1], got " + std::to_string(lost_quality_threshold), {},
        "lost_quality_threshold");
  if (n_lost_frames < 0)
    throw Error(
        "must be >= 0 (0: never lost), got " + std::to_string(n_lost_frames),
        {}, "n_lost_frames");
  if (n_averaged_corr_iterations < -1 ||
      n_averaged_corr_iterations > n_corr_iterations)
    throw Error(
        "must be -1 (the iterations at the modalities' last scale), "
        "0 (off) or up to n_corr_iterations (" +
            std::to_string(n_corr_iterations) + "), got " +
            std::to_string(n_averaged_corr_iterations),
        {}, "n_averaged_corr_iterations");
  if (n_threads < 0 || n_threads > 256)
    throw Error(
        "must be in 0..256 (0: one per core), got " + std::to_string(n_threads),
        {}, "n_threads");
}

// A fork-join pool for one phase of a step: Run(n, job) calls job(i) for
// i in [0, n) on the caller and the workers and returns once every worker
// is done with it. Every worker takes part in every phase (it waits for
// no other), so no worker is still in one phase when the next is set up.
// A phase lasts tens of microseconds, so workers spin for a while after
// each (the next phase of the frame comes soon), then sleep until woken.
class Tracker::WorkerPool {
 public:
  explicit WorkerPool(int n_workers) : n_workers_(n_workers) {
    try {
      for (int i = 0; i < n_workers; ++i)
        threads_.emplace_back([this] { WorkerLoop(); });
    } catch (const std::system_error &error) {
      Stop();  // the threads started so far
      throw Error(std::string("n_threads: cannot start ") +
                      std::to_string(n_workers) + " worker threads (" +
                      error.what() + ")",
                  {}, "n_threads");
    }
  }
  ~WorkerPool() { Stop(); }
  template <typename Job>
  void Run(int n, Job &job) {
    n_ = n;
    context_ = &job;
    invoke_ = [](void *context, int i) { (*static_cast<Job *>(context))(i); };
    next_.store(0, std::memory_order_relaxed);
    finished_.store(0, std::memory_order_relaxed);
    {
      std::lock_guard<std::mutex> lock(mutex_);
      generation_.fetch_add(1, std::memory_order_release);
    }
    wake_.notify_all();
    Work();
    // Each worker has to have seen this job before the next may start.
    const auto wait_start = std::chrono::steady_clock::now();
    for (int spins = 1; finished_.load(std::memory_order_acquire) < n_workers_;
         ++spins)
      Spin(spins, wait_start);
  }

 private:
  void Stop() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
      generation_.fetch_add(1, std::memory_order_release);
    }
    wake_.notify_all();
    for (std::thread &thread : threads_) thread.join();
    threads_.clear();
  }
  // One turn of a wait loop that began at `start`: a pause, and once the
  // wait has lasted 5 us, the core is offered to other threads every 16
  // turns. Where the pool's threads share a core (a busy or pinned
  // machine), a thread that only spun would hold it for its whole time
  // slice while the thread it waits for cannot run (tracking_bench, region
  // + depth on 2 threads pinned to one core: 10 ms per frame instead of 1);
  // on free cores most waits end within the 5 us.
  static void Spin(int spins, std::chrono::steady_clock::time_point start) {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
    if (spins % 16 == 0 &&
        std::chrono::steady_clock::now() - start > std::chrono::microseconds(5))
      std::this_thread::yield();
  }
  void Work() {
    for (int i; (i = next_.fetch_add(1, std::memory_order_relaxed)) < n_;)
      invoke_(context_, i);
  }
  void WorkerLoop() {
    uint64_t seen = 0;
    for (;;) {
      uint64_t generation = generation_.load(std::memory_order_acquire);
      const auto spin_start = std::chrono::steady_clock::now();
      for (int spins = 1; generation == seen; ++spins) {
        Spin(spins, spin_start);
        generation = generation_.load(std::memory_order_acquire);
        if (spins % 64 == 0 && std::chrono::steady_clock::now() - spin_start >
                                   std::chrono::microseconds(200))
          break;
      }
      if (generation == seen) {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] {
          return generation_.load(std::memory_order_acquire) != seen;
        });
        generation = generation_.load(std::memory_order_acquire);
      }
      seen = generation;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (stop_) return;
      }
      Work();
      finished_.fetch_add(1, std::memory_order_release);
    }
  }

  const int n_workers_;
  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::atomic<uint64_t> generation_{0};
  std::atomic<int> next_{0}, finished_{0};
  int n_ = 0;  // written before generation_ is raised, read after
  void *context_ = nullptr;
  void (*invoke_)(void *, int) = nullptr;
  bool stop_ = false;  // guarded by mutex_
};

template <typename Call>
void Tracker::ForEachModality(const std::vector<Modality *> &modalities,
                              Call call) {
  if (!pool_ || modalities.size() < 2) {
    for (Modality *m : modalities) call(m);
    return;
  }
  // An exception ends the step as in the serial loop: the first
  // modality's (in list order) is rethrown once all have run.
  std::vector<std::exception_ptr> &errors = step_.modality_errors;
  errors.assign(modalities.size(), nullptr);
  auto job = [&](int i) {
    try {
      call(modalities[i]);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  };
  pool_->Run(static_cast<int>(modalities.size()), job);
  for (const std::exception_ptr &error : errors)
    if (error) std::rethrow_exception(error);
}

Tracker::~Tracker() = default;

Tracker::Tracker(std::string name, const TrackerComponents &components,
                 const Options &options)
    : name_(std::move(name)), components_(components), options_(options) {
  options_.Validate();
  const int n_threads =
      options_.n_threads == 0
          ? static_cast<int>(std::max(1u, std::thread::hardware_concurrency()))
          : options_.n_threads;
  if (n_threads > 1) pool_ = std::make_unique<WorkerPool>(n_threads - 1);
  const std::string who = "tracker '" + name_ + "'";
  std::set<std::string> names;
  for (const Optimizer *optimizer : components_.optimizers) {
    if (!names.insert(optimizer->name()).second)
      throw Error(who + ": optimizer '" + optimizer->name() +
                  "' is listed twice");
    states_[optimizer] = TrackingState::kIdle;
  }
  auto known = [&](const Optimizer &optimizer) {
    return states_.count(&optimizer) > 0;
  };
  for (const Detector *detector : components_.detectors)
    if (!known(detector->optimizer()))
      throw Error(who + ": detector '" + detector->name() +
                  "' sets optimizer '" + detector->optimizer().name() +
                  "', which the tracker does not run");
  for (const Refiner *refiner : components_.refiners)
    for (const Optimizer *optimizer : refiner->optimizers())
      if (!known(*optimizer))
        throw Error(who + ": refiner '" + refiner->name() +
                    "' refines optimizer '" + optimizer->name() +
                    "', which the tracker does not run");
  // The tracker drives every camera its modalities read; modalities hold
  // read-only views of them, the tracker updates them.
  for (const Optimizer *optimizer : components_.optimizers)
    for (const Modality *modality : optimizer->modalities())
      for (const Camera *camera : modality->cameras())
        if (std::find(cameras_.begin(), cameras_.end(), camera) ==
            cameras_.end())
          cameras_.push_back(const_cast<Camera *>(camera));
}

std::unique_ptr<Tracker> Tracker::FromMetafile(
    const std::string &name, const std::filesystem::path &path,
    const TrackerComponents &components) {
  return std::make_unique<Tracker>(
      name, components, ReadOptionsFromMetafile<Options>(path, name));
}

Optimizer *Tracker::optimizer(const std::string &name) const {
  for (Optimizer *optimizer : components_.optimizers)
    if (optimizer->name() == name) return optimizer;
  return nullptr;
}

std::vector<Optimizer *> Tracker::Select(
    const std::vector<std::string> &names) const {
  if (names.empty()) return components_.optimizers;
  std::vector<Optimizer *> selected;
  std::vector<std::string> known;
  for (const Optimizer *o : components_.optimizers) known.push_back(o->name());
  for (const std::string &name : names) {
    Optimizer *found = optimizer(name);
    if (!found)
      throw Error("tracker '" + name_ + "' has no optimizer named '" + name +
                  "'" + DidYouMean(name, known) + "; it has: " + Join(known));
    selected.push_back(found);
  }
  return selected;
}

std::vector<Optimizer *> Tracker::InState(TrackingState state) const {
  std::vector<Optimizer *> result;
  AppendInState(state, &result);
  return result;
}

void Tracker::AppendInState(TrackingState state,
                            std::vector<Optimizer *> *optimizers) const {
  for (Optimizer *optimizer : components_.optimizers)
    if (states_.at(optimizer) == state) optimizers->push_back(optimizer);
}

void Tracker::SetState(const std::vector<Optimizer *> &optimizers,
                       TrackingState state) {
  for (Optimizer *optimizer : optimizers) states_[optimizer] = state;
}

TrackingState Tracker::state(const Optimizer &optimizer) const {
  const auto it = states_.find(&optimizer);
  if (it == states_.end())
    throw Error("tracker '" + name_ + "' does not run optimizer '" +
                optimizer.name() + "'");
  return it->second;
}

TrackingState Tracker::state(const std::string &optimizer_name) const {
  return state(*Select({optimizer_name}).front());
}

void Tracker::ExecuteDetection(const std::vector<std::string> &names) {
  const std::vector<Optimizer *> selected = Select(names);
  SetState(selected, TrackingState::kDetecting);
  for (const Optimizer *optimizer : selected) {
    if (options_.start_tracking_after_detection)
      start_after_detection_.insert(optimizer);
    else
      start_after_detection_.erase(optimizer);
  }
}

void Tracker::ExecuteDetectionAndStartTracking(
    const std::vector<std::string> &names) {
  const std::vector<Optimizer *> selected = Select(names);
  SetState(selected, TrackingState::kDetecting);
  for (const Optimizer *optimizer : selected)
    start_after_detection_.insert(optimizer);
}

void Tracker::StartTracking(const std::vector<std::string> &names) {
  SetState(Select(names), TrackingState::kStarting);
}

void Tracker::StopTracking(const std::vector<std::string> &names) {
  SetState(Select(names), TrackingState::kIdle);
}

bool Tracker::HandleKey(int key) {
  switch (key) {
    case 't':
    case 'T':
      StartTracking();
      return true;
    case 's':
    case 'S':
      StopTracking();
      return true;
    case 'd':
    case 'D':
      ExecuteDetection();
      return true;
    case 'x':
    case 'X':
      ExecuteDetectionAndStartTracking();
      return true;
    case 'q':
    case 'Q':
      QuitTrackerProcess();
      return true;
    default:
      return false;
  }
}

bool Tracker::UpdateCameras() {
  // A camera delivers its first image when it is built; the first cycle uses
  // it. Live cameras are paired by capture time (UpdateCameraImages).
  return UpdateCameraImages(
      cameras_, options_.synchronize_cameras, [&](const Camera &camera) {
        return camera.n_images() == 1 && report_.iteration == 0 &&
               !camera.image().empty();
      });
}

void Tracker::UpdateSubscribers(int iteration) {
  for (Subscriber *subscriber : components_.subscribers)
    subscriber->UpdateSubscriber(iteration, *this);
}

void Tracker::CalculateConsistentPoses() {
  for (Optimizer *optimizer : components_.optimizers)
    optimizer->CalculateConsistentPoses();
}

void Tracker::ExecuteDetectingStep(int /*iteration*/) {
  const std::vector<Optimizer *> detecting = InState(TrackingState::kDetecting);
  if (detecting.empty()) return;
  std::vector<Optimizer *> detected;
  for (Optimizer *optimizer : detecting) {
    bool found = false;
    for (Detector *detector : components_.detectors)
      if (&detector->optimizer() == optimizer) found |= detector->DetectPoses();
    if (found) detected.push_back(optimizer);
  }
  for (Refiner *refiner : components_.refiners) {
    std::vector<Optimizer *> refined;
    for (Optimizer *optimizer : detected)
      if (refiner->Refines(*optimizer)) refined.push_back(optimizer);
    if (!refined.empty()) refiner->RefinePoses(refined);
  }
  for (Optimizer *optimizer : detected)
    states_[optimizer] = start_after_detection_.count(optimizer)
                             ? TrackingState::kStarting
                             : TrackingState::kIdle;
}

void Tracker::ExecuteStartingStep(int iteration) {
  const std::vector<Optimizer *> starting = InState(TrackingState::kStarting);
  if (starting.empty()) return;
  std::vector<Renderer *> renderers;
  std::set<ColorHistograms *> shared;
  for (Optimizer *optimizer : starting) {
    optimizer->CalculateConsistentPoses();
    for (Modality *m : optimizer->modalities()) {
      for (Renderer *r : m->start_modality_renderers()) renderers.push_back(r);
      if (m->shared_color_histograms())
        shared.insert(m->shared_color_histograms());
    }
  }
  // Starting sets up histograms and keyframes: exact renders.
  StartRenderers(renderers, /*force=*/true);
  for (ColorHistograms *h : shared) h->ClearMemory();
  for (Optimizer *optimizer : starting)
    for (Modality *m : optimizer->modalities()) m->StartModality(iteration, 0);
  for (ColorHistograms *h : shared) h->InitializeHistograms();
  for (Optimizer *optimizer : starting) {
    QualityHistory &quality = quality_[optimizer];
    if (quality.relocalizing) ++quality.n_recoveries;
    quality.relocalizing = false;
    quality.n_poor_frames = 0;
    quality.quality = -1.0f;
    RestartMotion(optimizer, iteration);
  }
  SetState(starting, TrackingState::kTracking);
}

namespace {
// Motion prediction gates, per frame: about twice the fastest burst motion
// of the hardest dev sets (16 deg and 40 mm for a 17 cm body, docs/eval.md).
constexpr float kMaxPredictedRotation = 0.6f;
constexpr float kMaxPredictedTranslationRatio = 0.5f;
}  // namespace

void Tracker::PredictMotion(const std::vector<Optimizer *> &tracking) {
  if (options_.motion_prediction <= 0.0f) return;
  for (Optimizer *optimizer : tracking) {
    MotionHistory &history = motion_[optimizer];
    history.applied.setZero();
    if (history.n_poses < 2) continue;
    // Gate: a last motion no tracked object makes in one frame is taken for
    // a bad step (a jump to a wrong pose), not extrapolated.
    if (history.velocity.head<3>().norm() > kMaxPredictedRotation) continue;
    const Body *body = optimizer->root_link().body();
    if (body &&
        history.velocity.tail<3>().norm() >
            kMaxPredictedTranslationRatio * body->maximum_body_diameter())
      continue;
    // Constant velocity: the body-frame rotation and the world-frame
    // translation of the last frame, scaled.
    history.applied = options_.motion_prediction * history.velocity;
    Transform3fA predicted = history.last_link2world_pose;
    predicted.linear() = Orthonormalize(
        Eigen::Matrix3f(predicted.linear() *
                        ExpSO3(Eigen::Vector3f(history.applied.head<3>()))));
    predicted.translation() += history.applied.tail<3>();
    optimizer->SetRootLinkPose(predicted);
  }
}

namespace {
// The log of the motion from `from` to `to`: the body-frame rotation and the
// world-frame translation, as PredictMotion applies them.
Vector6f MotionBetween(const Transform3fA &from, const Transform3fA &to) {
  Vector6f motion;
  motion.head<3>() =
      LogSO3(Eigen::Matrix3f(from.linear().transpose() * to.linear()));
  motion.tail<3>() = to.translation() - from.translation();
  return motion;
}

// Of `unapplied` (the part of the last velocity the prediction left out,
// body-frame rotation and world-frame translation), the part in directions
// the step's modalities did not inform. The optimizer's Tikhonov terms P
// keep the pose at the predicted start against the modalities' information
// H = -sum of their Hessians (body frame); a step's motion has information
// H and the velocity before it P, so the kept velocity is (H + P)^-1 P u:
// all of u where H << P, none where H >> P.
Vector6f UnobservedMotion(const Optimizer &optimizer,
                          const Transform3fA &link2world_pose,
                          Vector6f unapplied) {
  Matrix6f information = Matrix6f::Zero();
  for (const Modality *m : optimizer.root_link().modalities())
    information -= m->hessian();
  Matrix6f prior = Matrix6f::Zero();
  for (int k = 0; k < 3; ++k) {
    prior(k, k) = optimizer.options().tikhonov_parameter_rotation;
    prior(k + 3, k + 3) = optimizer.options().tikhonov_parameter_translation;
  }
  const Eigen::Matrix3f rotation = link2world_pose.linear();
  unapplied.tail<3>() = rotation.transpose() * unapplied.tail<3>();
  Vector6f kept = (information + prior).ldlt().solve(prior * unapplied);
  kept.tail<3>() = rotation * kept.tail<3>();
  return kept.allFinite() ? kept : Vector6f::Zero();
}
}  // namespace

void Tracker::RecordMotion(const std::vector<Optimizer *> &tracking,
                           int iteration) {
  for (Optimizer *optimizer : tracking) {
    MotionHistory &history = motion_[optimizer];
    const Transform3fA pose = optimizer->root_link().link2world_pose();
    if (history.n_poses >= 1) {
      const Vector6f previous = history.velocity;
      history.velocity = MotionBetween(history.last_link2world_pose, pose);
      if (options_.hold_unobserved_motion &&
          history.applied.squaredNorm() > 0.0f)
        history.velocity +=
            UnobservedMotion(*optimizer, pose, previous - history.applied);
    }
    history.previous_link2world_pose = history.last_link2world_pose;
    history.last_link2world_pose = pose;
    history.n_poses = std::min(history.n_poses + 1, 2);
    history.last_tracked_iteration =
        states_[optimizer] == TrackingState::kTracking ? iteration : -1;
  }
}

void Tracker::RestartMotion(const Optimizer *optimizer, int iteration) {
  MotionHistory &history = motion_[optimizer];
  const Transform3fA pose = optimizer->root_link().link2world_pose();
  // A start in the same iteration as a tracking step that was not lost
  // corrects that step's pose (the RBOT protocol's restart at the true pose
  // after a failed frame, or a user's correction): the body kept moving, so
  // the motion from the frame before to the corrected pose is this frame's
  // velocity. Any other start (the first, after a loss or a detection, in a
  // later iteration) knows no motion.
  if (history.n_poses >= 2 && history.last_tracked_iteration == iteration) {
    history.velocity = MotionBetween(history.previous_link2world_pose, pose);
    history.last_link2world_pose = pose;
    return;
  }
  history = MotionHistory{};
  history.last_link2world_pose = pose;
  history.n_poses = 1;
}

void Tracker::StepScratch::PoseSum::Add(const Transform3fA &pose) {
  Eigen::Vector4f q = Eigen::Quaternionf(pose.linear()).coeffs();
  // q and -q are one rotation: each is added on the first one's side.
  if (reference.isZero()) reference = q;
  if (q.dot(reference) < 0.0f) q = -q;
  quaternion += q;
  translation += pose.translation();
}

Transform3fA Tracker::StepScratch::PoseSum::Mean(int n) const {
  Transform3fA pose = Transform3fA::Identity();
  Eigen::Quaternionf q;
  q.coeffs() = quaternion.normalized();
  pose.linear() = q.toRotationMatrix();
  pose.translation() = translation / static_cast<float>(n);
  return pose;
}

// Two sums per link: the root's link2world pose (for the other links their
// joint2parent pose), and the body2joint pose, which joint motion moves
// only where it is not fixed (fixed ones, and the root's, are not summed
// and keep their exact values).
void Tracker::AddToPoseSums(const std::vector<Optimizer *> &tracking) {
  size_t i = 0;
  for (const Optimizer *optimizer : tracking) {
    for (int l = 0; l < optimizer->n_links(); ++l, i += 2) {
      const Link &link = optimizer->link(l);
      step_.pose_sums[i].Add(l == 0 ? link.link2world_pose()
                                    : link.joint2parent_pose());
      if (l > 0 && !link.options().fixed_body2joint_pose)
        step_.pose_sums[i + 1].Add(link.body2joint_pose());
    }
  }
}

void Tracker::SetMeanPoses(const std::vector<Optimizer *> &tracking, int n) {
  size_t i = 0;
  for (Optimizer *optimizer : tracking) {
    const size_t root = i;
    i += 2;
    for (int l = 1; l < optimizer->n_links(); ++l, i += 2) {
      Link &link = optimizer->link(l);
      link.set_joint2parent_pose(step_.pose_sums[i].Mean(n));
      if (!link.options().fixed_body2joint_pose)
        link.set_body2joint_pose(step_.pose_sums[i + 1].Mean(n));
    }
    // The root last: it propagates the joint poses set above.
    optimizer->SetRootLinkPose(step_.pose_sums[root].Mean(n),
                               /*reset_joint_poses=*/false);
    optimizer->CalculateConsistentPoses();
  }
}

void Tracker::ExecuteTrackingStep(int iteration) {
  std::vector<Optimizer *> &tracking = step_.optimizers;
  tracking.clear();
  AppendInState(TrackingState::kTracking, &tracking);
  AppendInState(TrackingState::kLost, &tracking);
  if (tracking.empty()) return;
  std::vector<Modality *> &modalities = step_.modalities;
  std::vector<Renderer *> &correspondence_renderers =
      step_.correspondence_renderers;
  std::vector<Renderer *> &results_renderers = step_.results_renderers;
  std::vector<ColorHistograms *> &shared = step_.shared_histograms;
  modalities.clear();
  correspondence_renderers.clear();
  results_renderers.clear();
  shared.clear();
  for (Optimizer *optimizer : tracking)
    for (Modality *m : optimizer->modalities()) {
      modalities.push_back(m);
      for (Renderer *r : m->correspondence_renderers())
        correspondence_renderers.push_back(r);
      for (Renderer *r : m->results_renderers()) results_renderers.push_back(r);
      ColorHistograms *histograms = m->shared_color_histograms();
      if (histograms &&
          std::find(shared.begin(), shared.end(), histograms) == shared.end())
        shared.push_back(histograms);
    }
  CycleTimings &t = report_.timings;
  PredictMotion(tracking);
  // The iterations whose poses are averaged (docs of
  // n_averaged_corr_iterations): from first_averaged on.
  int first_averaged = options_.n_corr_iterations;
  if (options_.n_averaged_corr_iterations > 1) {
    first_averaged =
        options_.n_corr_iterations - options_.n_averaged_corr_iterations;
  } else if (options_.n_averaged_corr_iterations < 0) {
    int first_final = 0;
    for (const Modality *m : modalities)
      first_final = std::max(first_final, m->n_scheduled_iterations() - 1);
    if (options_.n_corr_iterations - first_final >= 2)
      first_averaged = first_final;
  }
  if (first_averaged < options_.n_corr_iterations) {
    size_t n_sums = 0;
    for (const Optimizer *optimizer : tracking)
      n_sums += 2 * optimizer->n_links();
    step_.pose_sums.assign(n_sums, StepScratch::PoseSum{});
  }
  for (int corr = 0; corr < options_.n_corr_iterations; ++corr) {
    const int corr_save_index = iteration * options_.n_corr_iterations + corr;
    for (Optimizer *optimizer : tracking) optimizer->CalculateConsistentPoses();
    Stopwatch start;
    StartRenderers(correspondence_renderers);
    t.rendering += start.ms();
    start.Restart();
    ForEachModality(modalities, [&](Modality *m) {
      m->CalculateCorrespondences(iteration, corr);
    });
    t.correspondences += start.ms();
    for (Modality *m : modalities) m->VisualizeCorrespondences(corr_save_index);
    for (int update = 0; update < options_.n_update_iterations; ++update) {
      start.Restart();
      ForEachModality(modalities, [&](Modality *m) {
        m->CalculateGradientAndHessian(iteration, corr, update);
      });
      for (Optimizer *optimizer : tracking) {
        OptimizationSummary &summary = summaries_[optimizer];
        summary = optimizer->CalculateOptimization();
        if (!summary.step_accepted) {
          ++report_.n_rejected_steps;
          report_.last_rejection = optimizer->name() + ": " + summary.reason;
        }
      }
      t.optimization += start.ms();
      for (Modality *m : modalities)
        m->VisualizeOptimization(
            corr_save_index * options_.n_update_iterations + update);
    }
    if (corr >= first_averaged) AddToPoseSums(tracking);
  }
  if (first_averaged < options_.n_corr_iterations)
    SetMeanPoses(tracking, options_.n_corr_iterations - first_averaged);
  Stopwatch start;
  StartRenderers(results_renderers);
  t.rendering += start.ms();
  start.Restart();
  for (ColorHistograms *h : shared) h->ClearMemory();
  for (Modality *m : modalities) m->CalculateResults(iteration);
  for (ColorHistograms *h : shared) h->UpdateHistograms();
  t.results += start.ms();
  UpdateQuality(tracking);
  RecordMotion(tracking, iteration);
  for (Modality *m : modalities) m->VisualizeResults(iteration);
}

void Tracker::UpdateQuality(const std::vector<Optimizer *> &tracking) {
  for (Optimizer *optimizer : tracking) {
    QualityHistory &history = quality_[optimizer];
    // Each body's QualityMean over its modalities, then the weakest body.
    // The entries persist across frames (no allocation once every body was
    // seen); a body without evidence this frame reads -1.
    auto &bodies = history.bodies;
    auto &means = history.means;
    for (QualityMean &mean : means) mean.Clear();
    for (const Modality *m : optimizer->modalities()) {
      if (m->quality() < 0.0f) continue;  // bodies appear with evidence
      size_t i = 0;
      while (i < bodies.size() && bodies[i].first != m->body().name()) ++i;
      if (i == bodies.size()) {
        bodies.emplace_back(m->body().name(), -1.0f);
        means.emplace_back();
      }
      means[i].Add(*m);
    }
    float quality = -1.0f;
    for (size_t i = 0; i < bodies.size(); ++i) {
      bodies[i].second = means[i].value();
      if (bodies[i].second < 0.0f) continue;
      quality = quality < 0.0f ? bodies[i].second
                               : std::min(quality, bodies[i].second);
    }
    history.quality = quality;
    if (options_.n_lost_frames == 0 || quality < 0.0f) continue;
    const bool poor = quality < options_.lost_quality_threshold;
    history.n_poor_frames = poor ? history.n_poor_frames + 1 : 0;
    TrackingState &state = states_[optimizer];
    if (state == TrackingState::kTracking &&
        history.n_poor_frames >= options_.n_lost_frames) {
      state = TrackingState::kLost;
      ++history.n_losses;
    } else if (state == TrackingState::kLost && !poor) {
      state = TrackingState::kTracking;
    }
  }
}

// Lost optimizers with detectors detect again, then start tracking.
void Tracker::StartRelocalization() {
  if (!options_.relocalize) return;
  for (Optimizer *optimizer : InState(TrackingState::kLost)) {
    const bool has_detector = std::any_of(
        components_.detectors.begin(), components_.detectors.end(),
        [&](const Detector *d) { return &d->optimizer() == optimizer; });
    if (!has_detector) continue;
    states_[optimizer] = TrackingState::kDetecting;
    start_after_detection_.insert(optimizer);
    quality_[optimizer].relocalizing = true;
  }
}

float Tracker::quality(const Optimizer &optimizer) const {
  const auto it = quality_.find(&optimizer);
  return it == quality_.end() ? -1.0f : it->second.quality;
}

std::vector<std::pair<std::string, float>> Tracker::body_qualities(
    const Optimizer &optimizer) const {
  const auto it = quality_.find(&optimizer);
  return it == quality_.end() ? std::vector<std::pair<std::string, float>>{}
                              : it->second.bodies;
}

int Tracker::n_losses(const Optimizer &optimizer) const {
  const auto it = quality_.find(&optimizer);
  return it == quality_.end() ? 0 : it->second.n_losses;
}

int Tracker::n_recoveries(const Optimizer &optimizer) const {
  const auto it = quality_.find(&optimizer);
  return it == quality_.end() ? 0 : it->second.n_recoveries;
}

void Tracker::UpdatePublishers(int iteration) {
  for (Publisher *publisher : components_.publishers)
    publisher->UpdatePublisher(iteration, *this);
}

void Tracker::WaitForKeys(int milliseconds) {
  const int key = cv::waitKey(milliseconds);
  if (key >= 0) HandleKey(key);
}

void Tracker::UpdateViewers(int iteration) {
  bool windows = false;
  for (Viewer *viewer : components_.viewers) {
    viewer->UpdateViewer(iteration);
    windows |= viewer->shows_window();
  }
  if (windows) WaitForKeys(options_.viewer_time);
}

const OptimizationSummary *Tracker::last_summary(
    const Optimizer &optimizer) const {
  const auto it = summaries_.find(&optimizer);
  return it == summaries_.end() ? nullptr : &it->second;
}

std::string Tracker::BriefReport() const {
  char head[64];
  std::snprintf(head, sizeof(head), "cycle %d, %.3g ms", report_.iteration,
                report_.timings.total);
  std::string text = head;
  for (const Optimizer *optimizer : components_.optimizers) {
    text +=
        "; " + optimizer->name() + ": " + TrackingStateName(state(*optimizer));
    const float q = quality(*optimizer);
    if (q >= 0.0f) {
      char quality_text[32];
      std::snprintf(quality_text, sizeof(quality_text), ", quality %.2f", q);
      text += quality_text;
    }
    if (const OptimizationSummary *summary = last_summary(*optimizer))
      text += ", " + summary->BriefReport();
  }
  if (report_.n_rejected_steps > 0)
    text +=
        "; " + std::to_string(report_.n_rejected_steps) + " steps not taken";
  return text;
}

CycleReport Tracker::RunCycle(int iteration) {
  report_ = CycleReport{};
  report_.iteration = iteration;
  CycleTimings &t = report_.timings;
  Stopwatch cycle_start;
  Stopwatch start;
  report_.images_available = UpdateCameras();
  t.cameras = start.ms();
  if (!report_.images_available) {
    t.total = cycle_start.ms();
    return report_;
  }
  start.Restart();
  UpdateSubscribers(iteration);
  t.subscribers = start.ms();
  CalculateConsistentPoses();
  start.Restart();
  StartRelocalization();
  ExecuteDetectingStep(iteration);
  t.detection = start.ms();
  start.Restart();
  ExecuteStartingStep(iteration);
  t.starting = start.ms();
  ExecuteTrackingStep(iteration);
  start.Restart();
  UpdatePublishers(iteration);
  t.publishers = start.ms();
  start.Restart();
  UpdateViewers(iteration);
  t.viewers = start.ms();
  t.total = cycle_start.ms();
  return report_;
}

StopReason Tracker::RunTrackerProcess(
    bool execute_detection, bool start_tracking,
    const std::vector<std::string> &optimizer_names, int max_cycles) {
  quit_ = false;
  if (execute_detection &&
      (start_tracking || options_.start_tracking_after_detection)) {
    ExecuteDetectionAndStartTracking(optimizer_names);
  } else if (execute_detection) {
    ExecuteDetection(optimizer_names);
  } else if (start_tracking) {
    StartTracking(optimizer_names);
  }
  for (int iteration = 0; max_cycles < 0 || iteration < max_cycles;
       ++iteration) {
    const auto cycle_start = std::chrono::steady_clock::now();
    const CycleReport report = RunCycle(iteration);
    if (!report.images_available) return StopReason::kEndOfSequence;
    if (quit_) return StopReason::kQuit;
    if (!options_.synchronize_cameras) {
      const auto end =
          cycle_start + std::chrono::milliseconds(options_.cycle_duration);
      std::this_thread::sleep_until(end);
    }
  }
  return StopReason::kFrameLimit;
}

}  // namespace kinetrack
