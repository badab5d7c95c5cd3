// SPDX-License-Identifier: MIT
#include "dataset_internal.h"

#include <kinetrack/core/error.h>
#include <kinetrack/core/lie.h>
#include <kinetrack/io/binary_file.h>

#include <algorithm>
#include <cmath>
#include <sstream>

namespace fs = std::filesystem;

namespace kinetrack::internal {

std::vector<std::array<float, 12>> ReadTwelveNumberLines(const fs::path &path,
                                                         int header_lines,
                                                         const char *layout) {
  std::istringstream in(ReadFileToString(path));
  std::string line;
  int line_number = 0;
  for (; line_number < header_lines && std::getline(in, line); ++line_number) {
  }
  std::vector<std::array<float, 12>> rows;
  while (std::getline(in, line)) {
    ++line_number;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::istringstream numbers(line);
    std::array<float, 12> v;
    for (float &value : v)
      if (!(numbers >> value) || !std::isfinite(value))
        throw Error("expected 12 finite numbers (" + std::string(layout) +
                        ") on line " + std::to_string(line_number),
                    path);
    rows.push_back(v);
  }
  if (rows.empty()) throw Error("the pose file holds no poses", path);
  return rows;
}

Eigen::Matrix3f CheckedRotation(const Eigen::Matrix3f &rotation,
                                const fs::path &path,
                                const std::string &where) {
  if (!((rotation.transpose() * rotation - Eigen::Matrix3f::Identity())
            .cwiseAbs()
            .maxCoeff() <= 1e-3f) ||
      rotation.determinant() < 0.0f)
    throw Error(where +
                    " is not a rotation (not orthonormal with "
                    "determinant 1)",
                path);
  // Twice, as the poses were read before this helper (PoseFromMatrix, then
  // Orthonormalize): the write-configs test checks that a truth written to
  // a metafile and read back (reading orthonormalizes) tracks bit for bit.
  return Orthonormalize(Orthonormalize(rotation));
}

void LinkOrCopyFile(const fs::path &from, const fs::path &to) {
  std::error_code error;
  fs::create_hard_link(from, to, error);
  if (!error) return;
  error.clear();
  fs::copy_file(from, to, fs::copy_options::overwrite_existing, error);
  if (error) throw Error("could not write the file: " + error.message(), to);
}

float MeshDiameter(const std::vector<Eigen::Vector3f> &vertices) {
  const size_t stride = std::max<size_t>(1, vertices.size() / 3000);
  float diameter = 0.0f;
  for (size_t i = 0; i < vertices.size(); i += stride)
    for (size_t j = i + stride; j < vertices.size(); j += stride)
      diameter = std::max(diameter, (vertices[i] - vertices[j]).norm());
  return diameter;
}

}  // namespace kinetrack::internal
