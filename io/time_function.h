// Time histories shared by the DEM and the far field: face-load and cavity-pressure histories
// (step, exponential, the Duvall pulse of the paper's eq. 23, Hann, ramp, table) and point-force
// source time functions (Ricker).
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace blastfield::io {

struct TimeFunction {
  enum class Type { none, step, exponential, duvall, hann, ramp, ricker, table };
  Type type = Type::none;
  double amplitude = 0;     // N for a point force, Pa for a pressure
  double start_time = 0;    // s; zero before
  double decay1 = 0;        // 1/s: exponential rate, Duvall eta1
  double decay2 = 0;        // 1/s: Duvall eta2 (> eta1)
  double duration = 0;      // s: Hann pulse length, ramp rise time
  double frequency = 0;     // Hz: Ricker peak frequency (peak at start_time + 1.5/frequency)
  std::vector<std::pair<double, double>> table;  // (t, value), t increasing; amplitude scales

  double value(double t) const;
  // Highest frequency with significant content (Hz), for points-per-wavelength figures;
  // 0 when unbounded (step, table with jumps are taken as unbounded).
  double max_frequency() const;
};

TimeFunction::Type time_function_type(const std::string& name);

class ParameterRegistry;

// Declares a history's entries under `section` ("Load 1/" etc.): History (one of `types`,
// default `default_type`), Amplitude [unit], Start time (if `with_start_time`), Decay rate,
// Second decay rate, Duration, Peak frequency (if "ricker" is offered) and Table file.
void declare_history(ParameterRegistry& prm, const std::string& section, const std::string& unit,
                     const std::vector<std::string>& types, const std::string& default_type,
                     bool with_start_time = true);
// Reads and checks what declare_history declared; throws InputError for a bad combination.
TimeFunction read_history(const ParameterRegistry& prm, const std::string& section);

// Reads "t value" pairs; throws InputError naming `parameter` on a bad file.
std::vector<std::pair<double, double>> read_time_table(const std::string& filename,
                                                       const std::string& parameter);

}  // namespace blastfield::io
