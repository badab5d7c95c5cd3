// SPDX-License-Identifier: MIT
// Helpers the dataset readers share (not installed).
#ifndef KINETRACK_SRC_EVAL_DATASET_INTERNAL_H_
#define KINETRACK_SRC_EVAL_DATASET_INTERNAL_H_

#include <kinetrack/core/types.h>

#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace kinetrack::internal {

/// The lines of a text pose file after `header_lines` lines, 12 finite
/// numbers each (blank lines skipped); `layout` says what the numbers are
/// in the message naming the file and line of a bad one.
std::vector<std::array<float, 12>> ReadTwelveNumberLines(
    const std::filesystem::path &path, int header_lines, const char *layout);

/// `rotation`, made exactly orthonormal, if it is a rotation to 1e-3 (the
/// precision of text files); else Error naming the file and `where`.
Eigen::Matrix3f CheckedRotation(const Eigen::Matrix3f &rotation,
                                const std::filesystem::path &path,
                                const std::string &where);

/// `to` as a hard link to `from`, or a copy where the file system does not
/// link; Error naming `to` if neither works.
void LinkOrCopyFile(const std::filesystem::path &from,
                    const std::filesystem::path &to);

/// The largest distance of two of the vertices (over at most 3000 evenly
/// strided ones), in the mesh's units.
float MeshDiameter(const std::vector<Eigen::Vector3f> &vertices);

}  // namespace kinetrack::internal

#endif  // KINETRACK_SRC_EVAL_DATASET_INTERNAL_H_
