// Load histories p(t) for face loads (and later FEM sources): step, exponential decay, the
// Duvall pulse (paper eq. 23), a Hann (raised-cosine) pulse, a linear ramp, or a table.
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace blastfield::dem {

struct TimeFunction {
  enum class Type { step, exponential, duvall, hann, ramp, table };
  Type type = Type::step;
  double amplitude = 0;     // value units (Pa for pressure)
  double start_time = 0;    // s; zero before
  double decay1 = 0;        // 1/s: exponential rate, Duvall eta1
  double decay2 = 0;        // 1/s: Duvall eta2 (> eta1)
  double duration = 0;      // s: Hann pulse length, ramp rise time
  std::vector<std::pair<double, double>> table;  // (t, value), t increasing; amplitude scales

  double value(double t) const;
};

TimeFunction::Type time_function_type(const std::string& name);

// Reads "t value" pairs; throws InputError naming `parameter` on a bad file.
std::vector<std::pair<double, double>> read_time_table(const std::string& filename,
                                                       const std::string& parameter);

}  // namespace blastfield::dem
