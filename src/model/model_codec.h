// SPDX-License-Identifier: MIT
// The compact form of sparse viewpoint models (model file format 3): depth
// offsets as one byte each, contour and surface points on a 16-bit grid,
// normals as 16-bit angles or octahedral pairs, line distances as half
// floats, the whole payload compressed with zstd. Models are quantised
// right after they are generated or imported, so a model read from its cache
// equals the one that was generated bit for bit.
#ifndef KINETRACK_SRC_MODEL_MODEL_CODEC_H_
#define KINETRACK_SRC_MODEL_MODEL_CODEC_H_

#include <kinetrack/core/types.h>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace kinetrack::internal {

/// Metres per depth-offset step: 2 mm, or more for scenes deeper than
/// 0.51 m so that 255 steps always reach the deepest offset (`depth_extent`:
/// the depth range of the model's virtual cameras).
float DepthOffsetQuantum(float depth_extent);
/// offsets[i] / quantum, rounded to the nearest step (<= 255).
void QuantizeDepthOffsets(const float *offsets, int n, float quantum,
                          uint8_t *codes);

/// A 16-bit grid per axis over the points of a model: steps are powers of
/// two and the origin a multiple of its step, so that every grid value is a
/// float and encoding a decoded point gives its code back.
struct PointGrid {
  std::array<float, 3> origin{0.0f, 0.0f, 0.0f};
  std::array<float, 3> step{1.0f, 1.0f, 1.0f};
  /// The finest grid that spans the points.
  static PointGrid Fit(const std::vector<Eigen::Vector3f> &points);
  std::array<uint16_t, 3> Encode(const Eigen::Vector3f &point) const;
  Eigen::Vector3f Decode(const std::array<uint16_t, 3> &code) const;
  /// Largest distance along one axis between a point and its grid value.
  float max_error() const;
};

/// A unit vector perpendicular to `orientation` (a region model's contour
/// normal) as its angle about `orientation`, in 65536 steps.
uint16_t EncodeInPlaneNormal(const Eigen::Vector3f &normal,
                             const Eigen::Vector3f &orientation);
Eigen::Vector3f DecodeInPlaneNormal(uint16_t code,
                                    const Eigen::Vector3f &orientation);
/// DecodeInPlaneNormal for many normals of one view (its basis once).
class InPlaneNormalDecoder {
 public:
  explicit InPlaneNormalDecoder(const Eigen::Vector3f &orientation);
  Eigen::Vector3f operator()(uint16_t code) const;

 private:
  Eigen::Vector3f a_, b_;
};
/// Any unit vector in octahedral coordinates, two 16-bit values.
std::array<uint16_t, 2> EncodeOctahedralNormal(const Eigen::Vector3f &normal);
Eigen::Vector3f DecodeOctahedralNormal(const std::array<uint16_t, 2> &code);
/// Distances as IEEE half floats; float max (no crossing) is infinity.
uint16_t EncodeDistance(float distance);
float DecodeDistance(uint16_t code);

/// zstd compression of a payload, and back (Error naming `file` if the
/// bytes are not a payload of this format).
std::string CompressPayload(const std::string &raw);
std::string DecompressPayload(const std::string &payload,
                              const std::filesystem::path &file);

}  // namespace kinetrack::internal

#endif  // KINETRACK_SRC_MODEL_MODEL_CODEC_H_
