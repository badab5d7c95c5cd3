// SPDX-License-Identifier: MIT
// kinetrack record and kinetrack calibrate: the cameras of a configuration
// to disk, and intrinsics from views of a calibration board.
#include <kinetrack/camera/calibrate.h>
#include <kinetrack/camera/video_camera.h>
#include <kinetrack/config/generator.h>
#include <kinetrack/core/error.h>
#include <kinetrack/io/image_io.h>

#include <algorithm>
#include <cstdio>
#include <opencv2/videoio.hpp>

#include "cli_common.h"
#include "commands.h"

namespace kinetrack::cli {
namespace fs = std::filesystem;

int RunRecord(const RecordArguments &arguments) {
  GeneratorOptions options;
  options.headless = true;
  options.cameras_only = true;
  auto configured = GenerateConfiguredTracker(arguments.config, options);
  // Ctrl-C ends the recording gracefully from here on; before, it ends the
  // process at once (nothing is written yet).
  InstallInterruptHandler();
  std::vector<Camera *> cameras;
  std::string names;
  for (const auto &camera : configured->cameras()) {
    cameras.push_back(camera.get());
    names += (names.empty() ? "" : ", ") + camera->name();
  }
  if (cameras.empty())
    throw Error("the configuration has no camera to record", arguments.config);
  const int n_frames =
      RecordCameras(cameras, arguments.output, arguments.frames,
                    [] { return InterruptRequested().load(); });
  std::printf("recorded %d frames of %s into %s%s\n", n_frames, names.c_str(),
              arguments.output.string().c_str(),
              InterruptRequested() ? " (interrupted)" : "");
  for (Camera *camera : cameras)
    if (auto *video = dynamic_cast<VideoColorCamera *>(camera)) {
      const FrameGrabberCounts counts = video->counts();
      std::printf("  %s: %lld frames captured, %lld dropped, %.1f fps\n",
                  camera->name().c_str(),
                  static_cast<long long>(counts.captured),
                  static_cast<long long>(counts.dropped), counts.capture_rate);
    }
  std::printf("replay: kinetrack track %s --replay %s\n",
              arguments.config.string().c_str(),
              arguments.output.string().c_str());
  return 0;
}

namespace {

bool IsImageFile(const fs::path &path) {
  std::string extension = path.extension().string();
  std::transform(extension.begin(), extension.end(), extension.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  for (const char *known : {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff",
                            ".ppm", ".pgm", ".webp"})
    if (extension == known) return true;
  return false;
}

}  // namespace

int RunCalibrate(const CalibrateArguments &arguments) {
  InstallInterruptHandler();
  CalibrationBoard board;
  board.kind = ParseBoardKind(arguments.board);
  board.squares_x = arguments.squares_x;
  board.squares_y = arguments.squares_y;
  board.square_size = arguments.square_size;
  board.marker_size = arguments.marker_size;
  board.dictionary = arguments.dictionary;
  board.Validate();
  std::error_code error;
  if (fs::exists(arguments.output, error) && !arguments.overwrite)
    throw Error("exists; choose another file or pass --overwrite",
                arguments.output);
  if (arguments.output.extension() != ".yaml" &&
      arguments.output.extension() != ".yml")
    throw Error("the calibration file must end in .yaml or .yml",
                arguments.output);
  if (!arguments.save_board.empty()) {
    WriteImage(arguments.save_board, board.Draw(arguments.board_pixels));
    std::printf("board image: %s\n", arguments.save_board.string().c_str());
    if (arguments.source.empty() && arguments.device < 0) return 0;
  }

  // The views: every image of a folder, or every n-th frame of a video or
  // a live camera.
  std::vector<std::pair<std::string, cv::Mat>> images;
  if (arguments.device < 0 && fs::is_directory(arguments.source, error)) {
    std::vector<fs::path> files;
    for (const auto &entry : fs::directory_iterator(arguments.source))
      if (entry.is_regular_file() && IsImageFile(entry.path()))
        files.push_back(entry.path());
    std::sort(files.begin(), files.end());
    for (const fs::path &file : files)
      images.emplace_back(file.filename().string(), ReadImage(file));
    if (images.empty())
      throw Error("no images (png, jpg, bmp, tif, ppm) in the folder",
                  arguments.source);
  } else {
    cv::VideoCapture capture;
    if (arguments.device >= 0) {
      capture.open(arguments.device);
    } else {
      if (!fs::is_regular_file(arguments.source, error))
        throw Error("neither a folder of images nor a video file",
                    arguments.source);
      capture.open(arguments.source.string());
    }
    if (!capture.isOpened())
      throw Error(arguments.device >= 0
                      ? "could not open device " + std::to_string(arguments.device)
                      : std::string("could not open the video"),
                  arguments.source);
    cv::Mat frame;
    for (int n = 0; capture.read(frame) && !InterruptRequested(); ++n) {
      if (n % arguments.every == 0)
        images.emplace_back("frame " + std::to_string(n), frame.clone());
      if (arguments.max_views > 0 &&
          static_cast<int>(images.size()) >= 4 * arguments.max_views)
        break;
    }
  }
  const cv::Size size = images.front().second.size();
  std::vector<CalibrationView> views;
  std::vector<std::string> without_board;
  ProgressBar bar("detecting the board");
  for (size_t n = 0; n < images.size(); ++n) {
    const auto &[name, image] = images[n];
    if (image.size() != size)
      throw Error(name + " is " + std::to_string(image.cols) + "x" +
                      std::to_string(image.rows) + ", the first view " +
                      std::to_string(size.width) + "x" +
                      std::to_string(size.height) +
                      "; all views must come from one camera at one size",
                  arguments.source);
    CalibrationView view;
    view.name = name;
    if (DetectBoard(board, image, &view))
      views.push_back(std::move(view));
    else
      without_board.push_back(name);
    bar.Update(static_cast<int>(n + 1), static_cast<int>(images.size()));
    if (arguments.max_views > 0 &&
        static_cast<int>(views.size()) >= arguments.max_views)
      break;
  }
  std::printf("board found in %zu of %zu views\n", views.size(),
              views.size() + without_board.size());
  if (!without_board.empty() && without_board.size() <= 20)
    for (const std::string &name : without_board)
      std::printf("  no board: %s\n", name.c_str());
  const CalibrationResult result = Calibrate(views, size);
  const CameraCalibration &c = result.calibration;
  std::printf("RMS reprojection error %.3f px\n", c.rms_reprojection_error);
  std::printf("f_u %.3f  f_v %.3f  pp_x %.3f  pp_y %.3f  (%dx%d)\n",
              c.intrinsics.f_u, c.intrinsics.f_v, c.intrinsics.pp_x,
              c.intrinsics.pp_y, c.intrinsics.width, c.intrinsics.height);
  std::printf("distortion_coefficients (k1 k2 p1 p2 k3):");
  for (double k : c.distortion_coefficients) std::printf(" %.5f", k);
  std::printf("\n");
  for (const CalibrationView &view : result.views)
    std::printf("  %-24s %.3f px%s\n", view.name.c_str(), view.rms_error,
                std::find(result.outliers.begin(), result.outliers.end(),
                          view.name) != result.outliers.end()
                    ? "  <- outlier: remove it and calibrate again"
                    : "");
  WriteCameraCalibration(c, arguments.output);
  std::printf("calibration: %s (use it as calibration_path in a camera's "
              "metafile)\n",
              arguments.output.string().c_str());
  return 0;
}

}  // namespace kinetrack::cli
