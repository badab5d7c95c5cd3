// SPDX-License-Identifier: MIT
#include "cao_mesh.h"

#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/io/binary_file.h>

#include <fstream>

#include <regex>
#include <sstream>

namespace kinetrack::testing {
namespace fs = std::filesystem;
namespace {

// Tokens of a .cao file without comments.
std::vector<std::string> Tokens(const std::string &text) {
  std::vector<std::string> tokens;
  std::istringstream lines(text);
  std::string line;
  while (std::getline(lines, line)) {
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line.resize(hash);
    std::istringstream words(line);
    std::string word;
    while (words >> word) tokens.push_back(word);
  }
  return tokens;
}

// Ear clipping in the polygon's best-fit plane.
void Triangulate(const std::vector<Eigen::Vector3f> &vertices,
                 const std::vector<int> &polygon,
                 std::vector<std::array<int, 3>> *triangles) {
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();  // Newell's method
  for (size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector3f &a = vertices[polygon[i]],
                          &b = vertices[polygon[(i + 1) % polygon.size()]];
    normal += Eigen::Vector3f((a.y() - b.y()) * (a.z() + b.z()),
                              (a.z() - b.z()) * (a.x() + b.x()),
                              (a.x() - b.x()) * (a.y() + b.y()));
  }
  normal.normalize();
  const Eigen::Vector3f x = normal.unitOrthogonal(), y = normal.cross(x);
  auto flat = [&](int index) {
    return Eigen::Vector2f(vertices[index].dot(x), vertices[index].dot(y));
  };
  std::vector<int> remaining = polygon;
  auto cross = [](const Eigen::Vector2f &a, const Eigen::Vector2f &b,
                  const Eigen::Vector2f &c) {
    return (b.x() - a.x()) * (c.y() - a.y()) -
           (b.y() - a.y()) * (c.x() - a.x());
  };
  int guard = 0;
  while (remaining.size() > 3 && guard++ < 1000) {
    const size_t n = remaining.size();
    bool clipped = false;
    for (size_t i = 0; i < n && !clipped; ++i) {
      const int ia = remaining[(i + n - 1) % n], ib = remaining[i],
                ic = remaining[(i + 1) % n];
      const Eigen::Vector2f a = flat(ia), b = flat(ib), c = flat(ic);
      if (cross(a, b, c) <= 0.0f) continue;  // reflex corner
      bool contains = false;
      for (int other : remaining) {
        if (other == ia || other == ib || other == ic) continue;
        const Eigen::Vector2f p = flat(other);
        contains |=
            cross(a, b, p) > 0 && cross(b, c, p) > 0 && cross(c, a, p) > 0;
      }
      if (contains) continue;
      triangles->push_back({ia, ib, ic});
      remaining.erase(remaining.begin() + static_cast<long>(i));
      clipped = true;
    }
    if (!clipped) break;  // degenerate polygon: fall back to a fan below
  }
  for (size_t i = 1; i + 1 < remaining.size(); ++i)
    triangles->push_back({remaining[0], remaining[i], remaining[i + 1]});
}

void ReadInto(const fs::path &path, Mesh *mesh) {
  const std::string text = ReadFileToString(path);
  // load("part.cao") lines come first.
  static const std::regex load(R"(load\(\s*\"([^\"]+)\"\s*\))");
  for (std::sregex_iterator it(text.begin(), text.end(), load), end; it != end;
       ++it)
    ReadInto(path.parent_path() / (*it)[1].str(), mesh);
  std::string body = std::regex_replace(text, load, "");
  std::vector<std::string> tokens = Tokens(body);
  size_t i = 0;
  auto next = [&]() -> const std::string & {
    if (i >= tokens.size()) throw Error("unexpected end of .cao file", path);
    return tokens[i++];
  };
  auto next_int = [&]() {
    try {
      return std::stoi(next());
    } catch (const std::logic_error &) {
      throw Error("expected an integer", path);
    }
  };
  if (next() != "V1") throw Error("not a .cao V1 file", path);
  const int first = static_cast<int>(mesh->vertices.size());
  const int n_points = next_int();
  for (int p = 0; p < n_points; ++p) {
    const float a = std::stof(next()), b = std::stof(next()),
                c = std::stof(next());
    mesh->vertices.emplace_back(a, b, c);
  }
  const int n_segments = next_int();
  for (int s = 0; s < n_segments; ++s) {
    next();
    next();
  }
  const int n_face_segments = next_int();
  for (int f = 0; f < n_face_segments; ++f) {
    const int n = next_int();
    for (int k = 0; k < n; ++k) next();
  }
  const int n_faces = next_int();
  for (int f = 0; f < n_faces; ++f) {
    const int n = next_int();
    std::vector<int> polygon;
    for (int k = 0; k < n; ++k) polygon.push_back(first + next_int());
    while (i < tokens.size() && tokens[i].find('=') != std::string::npos)
      ++i;  // name=...
    Triangulate(mesh->vertices, polygon, &mesh->triangles);
  }
}

}  // namespace

Mesh ReadCaoMesh(const fs::path &path) {
  Mesh mesh;
  ReadInto(path, &mesh);
  if (mesh.triangles.empty()) throw Error(".cao model has no faces", path);
  mesh.ComputeNormals();
  return mesh;
}

Intrinsics CastelColorIntrinsics() {
  return {615.1674804688f, 615.1675415039f, 312.1889953613f, 243.4373779297f,
          640, 480};
}

Intrinsics CastelDepthIntrinsics() {
  return {476.0536193848f, 476.0534973145f, 311.4845581055f, 246.2832336426f,
          640, 480};
}

cv::Mat ReadVispDepth(const fs::path &path) {
  const std::string bytes = ReadFileToString(path);
  BinaryReader reader(bytes, path);
  const uint32_t height = reader.Read<uint32_t>(),
                 width = reader.Read<uint32_t>();
  cv::Mat depth(static_cast<int>(height), static_cast<int>(width), CV_16UC1);
  for (uint32_t v = 0; v < height; ++v)
    for (uint32_t u = 0; u < width; ++u)
      depth.at<uint16_t>(v, u) = reader.Read<uint16_t>();
  return depth;
}

Eigen::Matrix4f ReadMatrix(const fs::path &path) {
  std::ifstream in(path);
  Eigen::Matrix4f m;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) in >> m(r, c);
  if (!in) throw Error("expected 16 numbers", path);
  return m;
}

Transform3fA CastelStartPose() {
  std::ifstream in(kCastel / "chateau.0.pos");
  Eigen::Matrix<float, 6, 1> pose_vector;
  for (int i = 0; i < 6; ++i) in >> pose_vector(i);
  if (!in) throw Error("expected 6 numbers", kCastel / "chateau.0.pos");
  Transform3fA pose = Transform3fA::Identity();
  pose.translation() = pose_vector.head<3>();
  pose.linear() = ExpSO3<float>(pose_vector.tail<3>());
  return pose;
}

}  // namespace kinetrack::testing
