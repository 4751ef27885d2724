#include "io/time_function.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "io/input_error.h"

namespace blastfield::io {

double TimeFunction::value(double t) const {
  const double s = t - start_time;
  if (type == Type::none || s < 0) return 0;
  switch (type) {
    case Type::none:
      return 0;
    case Type::step:
      return amplitude;
    case Type::exponential:
      return amplitude * std::exp(-decay1 * s);
    case Type::duvall:
      return amplitude * (std::exp(-decay1 * s) - std::exp(-decay2 * s));
    case Type::hann:
      return s < duration ? amplitude * 0.5 * (1 - std::cos(2 * M_PI * s / duration)) : 0;
    case Type::ramp:
      return duration > 0 ? amplitude * std::min(1.0, s / duration) : amplitude;
    case Type::ricker: {
      const double a = M_PI * frequency * (s - 1.5 / frequency);
      return amplitude * (1 - 2 * a * a) * std::exp(-a * a);
    }
    case Type::table: {
      if (table.empty()) return 0;
      if (s <= table.front().first) return amplitude * table.front().second;
      if (s >= table.back().first) return amplitude * table.back().second;
      std::size_t lo = 0, hi = table.size() - 1;
      while (hi - lo > 1) {
        const std::size_t mid = (lo + hi) / 2;
        (table[mid].first <= s ? lo : hi) = mid;
      }
      const auto& a = table[lo];
      const auto& b = table[hi];
      return amplitude * (a.second + (b.second - a.second) * (s - a.first) / (b.first - a.first));
    }
  }
  return 0;
}

double TimeFunction::max_frequency() const {
  switch (type) {
    case Type::ricker:
      return 2.5 * frequency;
    case Type::hann:
      return duration > 0 ? 2.0 / duration : 0;
    case Type::exponential:
      return decay1 / (2 * M_PI) * 10;
    case Type::duvall:
      return decay2 / (2 * M_PI) * 3;
    case Type::ramp:
      return duration > 0 ? 2.0 / duration : 0;
    default:
      return 0;
  }
}

TimeFunction::Type time_function_type(const std::string& name) {
  if (name == "step") return TimeFunction::Type::step;
  if (name == "exponential") return TimeFunction::Type::exponential;
  if (name == "duvall") return TimeFunction::Type::duvall;
  if (name == "hann") return TimeFunction::Type::hann;
  if (name == "ramp") return TimeFunction::Type::ramp;
  if (name == "ricker") return TimeFunction::Type::ricker;
  if (name == "table") return TimeFunction::Type::table;
  return TimeFunction::Type::none;
}

std::vector<std::pair<double, double>> read_time_table(const std::string& filename,
                                                       const std::string& parameter) {
  std::ifstream in(filename);
  if (!in)
    throw InputError(parameter, filename, "the table file must exist",
                         "Give a file with two columns: time [s] and value.");
  std::vector<std::pair<double, double>> out;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    const auto hash = line.find('#');
    if (hash != std::string::npos) line = line.substr(0, hash);
    std::istringstream w(line);
    double t, v;
    if (!(w >> t)) continue;
    if (!(w >> v) || !std::isfinite(t) || !std::isfinite(v) ||
        (!out.empty() && t <= out.back().first))
      throw InputError(parameter, filename + ", line " + std::to_string(lineno),
                           "each line must hold 'time value' with strictly increasing time",
                           "Fix that line of the table.");
    out.emplace_back(t, v);
  }
  if (out.size() < 2)
    throw InputError(parameter, filename, "a table needs at least two rows", "");
  return out;
}

}  // namespace blastfield::io
