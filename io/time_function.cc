#include "io/time_function.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <fstream>
#include <sstream>

#include "io/input_error.h"
#include "io/number.h"
#include "io/parameters.h"
#include "io/text_file.h"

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
  const auto lines = read_text_lines(filename, parameter, "the table file");
  std::vector<std::pair<double, double>> out;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const auto words = words_of(lines[i]);
    if (words.empty()) continue;
    const std::string where = filename + ", line " + std::to_string(i + 1);
    if (words.size() != 2)
      throw InputError(parameter, where + ": '" + lines[i] + "'",
                       "each line must hold 'time value' (" + std::to_string(words.size()) +
                           " words here; a header line starts with #)",
                       "Fix that line of the table.");
    double first = 0;
    if (out.empty() && !parse_real(words[0], first).empty())
      throw InputError(parameter, where + ": '" + lines[i] + "'",
                       "the first row is not 'time value' numbers; a header line must start "
                       "with #",
                       "Put # before the column names.");
    const double t = number_in_file(words[0], parameter, where, "time");
    const double v = number_in_file(words[1], parameter, where, "value");
    if (!out.empty() && t <= out.back().first)
      throw InputError(parameter, where, "the times must increase strictly (" + words[0] +
                                             " follows " + std::to_string(out.back().first) + ")",
                       "Fix that line of the table.");
    out.emplace_back(t, v);
  }
  if (out.size() < 2)
    throw InputError(parameter, filename, "a table needs at least two rows 'time value'", "");
  return out;
}

void declare_history(ParameterRegistry& prm, const std::string& s, const std::string& unit,
                     const std::vector<std::string>& types, const std::string& default_type,
                     bool with_start_time) {
  const double big = std::numeric_limits<double>::max();
  std::string doc = "Time history:";
  const bool ricker = std::count(types.begin(), types.end(), "ricker") > 0;
  for (const auto& t : types)
    doc += t == "none"          ? " none (no source);"
           : t == "step"        ? " step A;"
           : t == "exponential" ? " exponential A e^(-eta1 t);"
           : t == "duvall"      ? " duvall A (e^(-eta1 t) - e^(-eta2 t)) (paper eq. 23);"
           : t == "hann"        ? " hann A (1 - cos(2 pi t/T))/2 for t < T;"
           : t == "ramp"        ? " ramp A min(1, t/T);"
           : t == "ricker"      ? " ricker A (1 - 2a^2) e^(-a^2), a = pi f (t - 1.5/f);"
                                : " table: A times the tabulated value;";
  doc += with_start_time ? " t counted from the start time." : " t counted from the event.";
  prm.declare_selection(s + "History", default_type, types, doc);
  prm.declare_double(s + "Amplitude", 0, -1e15, 1e15, unit, "Amplitude A.");
  if (with_start_time)
    prm.declare_double(s + "Start time", 0, 0, big, "s", "Time at which the history starts.");
  prm.declare_double(s + "Decay rate", 0, 0, big, "1/s", "eta1 (exponential, duvall).");
  prm.declare_double(s + "Second decay rate", 0, 0, big, "1/s", "eta2 > eta1 (duvall).");
  prm.declare_double(s + "Duration", 0, 0, big, "s", "T (hann pulse length, ramp rise time).");
  if (ricker) prm.declare_double(s + "Peak frequency", 0, 0, big, "Hz", "f of the Ricker wavelet.");
  prm.declare_string(s + "Table file", "", "Two columns 'time value' (table history).");
}

TimeFunction read_history(const ParameterRegistry& prm, const std::string& s) {
  TimeFunction h;
  const std::string type = prm.get(s + "History");
  h.type = time_function_type(type);
  h.amplitude = prm.get_double(s + "Amplitude");
  if (prm.is_declared(s + "Start time")) h.start_time = prm.get_double(s + "Start time");
  h.decay1 = prm.get_double(s + "Decay rate");
  h.decay2 = prm.get_double(s + "Second decay rate");
  h.duration = prm.get_double(s + "Duration");
  if (prm.is_declared(s + "Peak frequency")) h.frequency = prm.get_double(s + "Peak frequency");
  using T = TimeFunction::Type;
  if ((h.type == T::exponential || h.type == T::duvall) && !(h.decay1 > 0))
    throw InputError(s + "Decay rate", prm.get(s + "Decay rate"),
                     "must be > 0 for History = " + type,
                     "For a 0.1 ms Duvall rise use for example 2558 and 25584 1/s.");
  if (h.type == T::duvall && !(h.decay2 > h.decay1))
    throw InputError(s + "Second decay rate", prm.get(s + "Second decay rate"),
                     "must exceed Decay rate (" + prm.get(s + "Decay rate") +
                         ") for History = duvall",
                     "For a 0.1 ms rise use for example 2558 and 25584 1/s.");
  if (h.type == T::hann && !(h.duration > 0))
    throw InputError(s + "Duration", prm.get(s + "Duration"), "must be > 0 for History = hann",
                     "Set the pulse length in s.");
  if (h.type == T::ricker && !(h.frequency > 0))
    throw InputError(s + "Peak frequency", prm.get(s + "Peak frequency"),
                     "must be > 0 for History = ricker", "Set the wavelet's peak frequency.");
  if (h.type == T::table) {
    const std::string file = prm.get_path(s + "Table file");
    if (file.empty())
      throw InputError(s + "Table file", "", "a file name is needed for History = table", "");
    h.table = read_time_table(file, s + "Table file");
  }
  return h;
}

}  // namespace blastfield::io
