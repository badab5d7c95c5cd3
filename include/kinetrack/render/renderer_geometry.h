// SPDX-License-Identifier: MIT
// The set of bodies that renderers draw.
#ifndef KINETRACK_RENDER_RENDERER_GEOMETRY_H_
#define KINETRACK_RENDER_RENDERER_GEOMETRY_H_

#include <kinetrack/geometry/body.h>

#include <cstdint>
#include <string>
#include <vector>

namespace kinetrack {

/// Holds non-owning references to bodies (which must outlive it). Renderers
/// read the bodies' current poses whenever they render. Bodies can be added
/// and removed at run time; `revision()` changes each time, so backends that
/// cache geometry (OpenGL buffers) know to refresh it.
class RendererGeometry {
 public:
  explicit RendererGeometry(std::string name) : name_(std::move(name)) {}
  RendererGeometry(const RendererGeometry &) = delete;
  RendererGeometry &operator=(const RendererGeometry &) = delete;

  /// Throws Error if a body of the same name is already part of it.
  void AddBody(const Body &body);
  /// Returns false if no body has that name.
  bool RemoveBody(const std::string &body_name);
  bool HasBody(const std::string &body_name) const;
  bool HasBody(const Body &body) const;

  const std::string &name() const { return name_; }
  const std::vector<const Body *> &bodies() const { return bodies_; }
  /// Position of the body in bodies(), or -1.
  int SlotOf(const Body &body) const;
  uint64_t revision() const { return revision_; }

 private:
  std::string name_;
  std::vector<const Body *> bodies_;
  uint64_t revision_ = 0;
};

}  // namespace kinetrack

#endif  // KINETRACK_RENDER_RENDERER_GEOMETRY_H_
