// Number formatting for the world area's error messages (setup code only; allocates).
#pragma once

#include <cstdio>
#include <string>

#include <forcesense/config.hpp>

namespace forcesense::detail {

// A double in "%.3g" form, short enough for a message and exact enough to act on.
inline std::string world_number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return std::string(buf);
}

}  // namespace forcesense::detail
