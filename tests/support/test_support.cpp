// SPDX-License-Identifier: MIT
#include "test_support.h"

#include <fcntl.h>
#include <kinetrack/core/lie.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

namespace kinetrack::testing {

namespace {
// Prints a failed test's figures after it (the passing ones stay quiet).
class FigureListener : public ::testing::EmptyTestEventListener {
 public:
  /// Keeps a figure; returns its number within the current test.
  int Add(std::string text) {
    figures_.push_back(std::move(text));
    return static_cast<int>(figures_.size());
  }
  void OnTestEnd(const ::testing::TestInfo &info) override {
    if (info.result() && info.result()->Failed() && !print_always())
      for (const std::string &text : figures_)
        std::printf("figure: %s\n", text.c_str());
    figures_.clear();
  }
  static bool print_always() {
    const char *value = std::getenv("KINETRACK_TEST_FIGURES");
    return value && std::string(value) == "1";
  }

 private:
  std::vector<std::string> figures_;
};

FigureListener &Figures() {
  static FigureListener *listener = [] {
    auto *created = new FigureListener;  // owned by GoogleTest
    ::testing::UnitTest::GetInstance()->listeners().Append(created);
    return created;
  }();
  return *listener;
}
}  // namespace

void Figure(const char *format, ...) {
  char buffer[2048];
  va_list arguments;
  va_start(arguments, format);
  std::vsnprintf(buffer, sizeof(buffer), format, arguments);
  va_end(arguments);
  std::string text(buffer);
  while (!text.empty() && text.back() == '\n') text.pop_back();
  if (FigureListener::print_always()) std::printf("figure: %s\n", text.c_str());
  const int number = Figures().Add(text);
  ::testing::Test::RecordProperty("figure_" + std::to_string(number), text);
}
namespace fs = std::filesystem;

fs::path CreateTestDir() {
  const auto *info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name =
      info ? std::string(info->test_suite_name()) + "." + info->name() : "test";
  for (char &c : name)
    if (c == '/') c = '_';
  const fs::path dir = fs::current_path() / "test_tmp" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void WriteTextFile(const fs::path &path, const std::string &text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
}

void WriteBoxObj(const fs::path &path, float size_x, float size_y,
                 float size_z) {
  const float x = size_x / 2, y = size_y / 2, z = size_z / 2;
  std::ostringstream out;
  const float corners[8][3] = {{-x, -y, -z}, {x, -y, -z}, {x, y, -z},
                               {-x, y, -z},  {-x, -y, z}, {x, -y, z},
                               {x, y, z},    {-x, y, z}};
  for (const auto &c : corners)
    out << "v " << c[0] << " " << c[1] << " " << c[2] << "\n";
  // Quads, counterclockwise seen from outside.
  out << "f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";
  WriteTextFile(path, out.str());
}

std::string PoseYaml(const Transform3fA &pose) {
  std::ostringstream out;
  out.precision(9);
  out << "!!opencv-matrix\n  rows: 4\n  cols: 4\n  dt: d\n  data: [";
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      out << (r || c ? ", " : " ") << pose.matrix()(r, c);
  out << " ]\n";
  return out.str();
}

::testing::AssertionResult PosesNear(const Transform3fA &expected,
                                     const Transform3fA &actual,
                                     float max_rotation_rad,
                                     float max_translation) {
  const float rotation = RotationDifference(expected, actual);
  const float translation = TranslationDifference(expected, actual);
  if (rotation <= max_rotation_rad && translation <= max_translation)
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "rotation error " << rotation << " rad (max " << max_rotation_rad
         << "), translation error " << translation << " (max "
         << max_translation << ")";
}

std::string ReadFileToStringForTest(const fs::path &path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream content;
  content << in.rdbuf();
  return content.str();
}

void ReplaceInFile(const fs::path &file, const std::string &from,
                   const std::string &to) {
  std::string text = ReadFileToStringForTest(file);
  const size_t at = text.find(from);
  ASSERT_NE(at, std::string::npos) << from << " not in " << file;
  text.replace(at, from.size(), to);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << text;
  ASSERT_TRUE(out.good()) << file;
}

fs::path ObjectsDir() {
  if (const char *env = std::getenv("KINETRACK_OBJECTS_DIR")) return env;
  return fs::path(KINETRACK_TEST_OBJECTS_DIR);
}

fs::path ObjectMesh(const std::string &name) {
  return ObjectsDir() / name / (name + ".obj");
}

std::unique_ptr<Body> ObjectBody(const std::string &name) {
  Body::Options options;
  options.geometry_path = ObjectMesh(name);
  return std::make_unique<Body>(name, options);
}

LensDistorter::LensDistorter(const Intrinsics &k,
                             const std::vector<double> &coefficients)
    : map_x_(k.height, k.width, CV_32FC1), map_y_(k.height, k.width, CV_32FC1) {
  std::vector<cv::Point2f> distorted_pixels, ideal_pixels;
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) distorted_pixels.emplace_back(u, v);
  const cv::Matx33d camera_matrix(k.f_u, 0, k.pp_x, 0, k.f_v, k.pp_y, 0, 0, 1);
  cv::undistortPoints(distorted_pixels, ideal_pixels, camera_matrix,
                      coefficients, cv::noArray(), camera_matrix);
  for (int v = 0; v < k.height; ++v)
    for (int u = 0; u < k.width; ++u) {
      map_x_.at<float>(v, u) = ideal_pixels[v * k.width + u].x;
      map_y_.at<float>(v, u) = ideal_pixels[v * k.width + u].y;
    }
}

cv::Mat LensDistorter::Apply(const cv::Mat &ideal) const {
  cv::Mat distorted;
  cv::remap(ideal, distorted, map_x_, map_y_, cv::INTER_LINEAR);
  return distorted;
}

void WithFileLock(const std::filesystem::path &path,
                  const std::function<void()> &generate) {
  std::filesystem::create_directories(path.parent_path());
  const std::string lock_path = path.string() + ".lock";
  const int fd = ::open(lock_path.c_str(), O_CREAT | O_RDWR, 0644);
  if (fd < 0) throw std::runtime_error("cannot open " + lock_path);
  ::flock(fd, LOCK_EX);
  try {
    generate();
  } catch (...) {
    ::flock(fd, LOCK_UN);
    ::close(fd);
    throw;
  }
  ::flock(fd, LOCK_UN);
  ::close(fd);
}

}  // namespace kinetrack::testing
