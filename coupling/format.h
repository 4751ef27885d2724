// Numbers and points as the scene's messages and `check` print them (one place for the format).
#pragma once

#include <array>
#include <cstdio>
#include <string>

namespace blastfield::coupling {

inline std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

inline std::string vec_str(const std::array<double, 3>& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", p[0], p[1], p[2]);
  return buf;
}

}  // namespace blastfield::coupling
