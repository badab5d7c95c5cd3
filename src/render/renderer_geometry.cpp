// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/render/renderer_geometry.h>

#include <algorithm>

namespace kinetrack {

void RendererGeometry::AddBody(const Body &body) {
  if (HasBody(body.name()))
    throw Error("renderer geometry '" + name_ +
                "' already holds a body named '" + body.name() + "'");
  if (bodies_.size() >= 255)
    throw Error("renderer geometry '" + name_ +
                "' holds 255 bodies, the most it can");
  bodies_.push_back(&body);
  ++revision_;
}

bool RendererGeometry::RemoveBody(const std::string &body_name) {
  const auto it =
      std::find_if(bodies_.begin(), bodies_.end(),
                   [&](const Body *b) { return b->name() == body_name; });
  if (it == bodies_.end()) return false;
  bodies_.erase(it);
  ++revision_;
  return true;
}

bool RendererGeometry::HasBody(const std::string &body_name) const {
  return std::any_of(bodies_.begin(), bodies_.end(),
                     [&](const Body *b) { return b->name() == body_name; });
}

bool RendererGeometry::HasBody(const Body &body) const {
  return SlotOf(body) >= 0;
}

int RendererGeometry::SlotOf(const Body &body) const {
  for (size_t i = 0; i < bodies_.size(); ++i)
    if (bodies_[i] == &body) return static_cast<int>(i);
  return -1;
}

}  // namespace kinetrack
