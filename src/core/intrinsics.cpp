// SPDX-License-Identifier: MIT
#include <kinetrack/core/error.h>
#include <kinetrack/core/intrinsics.h>

#include <cmath>
#include <sstream>

namespace kinetrack {

void Intrinsics::Validate() const {
  auto fail = [](const std::string &what) {
    throw Error("invalid intrinsics: " + what, {}, "intrinsics");
  };
  if (!(std::isfinite(f_u) && std::isfinite(f_v) && std::isfinite(pp_x) &&
        std::isfinite(pp_y)))
    fail("f_u, f_v, pp_x and pp_y must be finite numbers");
  if (f_u <= 0.0f || f_v <= 0.0f)
    fail("f_u and f_v must be > 0 (got " + std::to_string(f_u) + ", " +
         std::to_string(f_v) + ")");
  if (width <= 0 || height <= 0)
    fail("width and height must be > 0 (got " + std::to_string(width) + "x" +
         std::to_string(height) + ")");
}

bool Intrinsics::operator==(const Intrinsics &other) const {
  return f_u == other.f_u && f_v == other.f_v && pp_x == other.pp_x &&
         pp_y == other.pp_y && width == other.width && height == other.height;
}

std::string Intrinsics::ToString() const {
  std::ostringstream out;
  out << "{f_u: " << f_u << ", f_v: " << f_v << ", pp_x: " << pp_x
      << ", pp_y: " << pp_y << ", width: " << width << ", height: " << height
      << "}";
  return out.str();
}

}  // namespace kinetrack
