// Scene input: a registry of every parameter (path, default, unit, range, documentation) on top of
// deal.II's ParameterHandler, which stores the values and prints parameters.prm / parameters.json.
// The registry parses .prm files itself so that every error names the file, line, parameter,
// value and allowed range in the user's terms (deal.II's own messages point into its sources).
#pragma once

#include <array>
#include <iosfwd>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <deal.II/base/parameter_handler.h>

namespace blastfield::io {

class ParameterRegistry {
 public:
  ParameterRegistry();

  // Paths use '/' between sections: "Rock/Density". Ranges are inclusive.
  void declare_double(const std::string& path, double default_value, double min, double max,
                      const std::string& unit, const std::string& doc);
  void declare_int(const std::string& path, long default_value, long min, long max,
                   const std::string& doc);
  void declare_bool(const std::string& path, bool default_value, const std::string& doc);
  void declare_selection(const std::string& path, const std::string& default_value,
                         const std::vector<std::string>& options, const std::string& doc);
  void declare_string(const std::string& path, const std::string& default_value,
                      const std::string& doc);
  // A comma-separated list of exactly n numbers, each within [min, max].
  void declare_vector(const std::string& path, const std::string& default_value, unsigned n,
                      double min, double max, const std::string& unit, const std::string& doc);

  // Reads a .prm file (subsection/end/set/include, '#' comments, '\' continuation lines).
  // Throws InputError naming file and line for anything wrong.
  void parse_file(const std::string& filename);
  // Text read as if from the file source_name (its folder is the base of relative paths).
  void parse_text(const std::string& text, const std::string& source_name);
  // "Section/Sub/Key=value", as given to --set.
  void set_assignment(const std::string& assignment);
  void set(const std::string& path, const std::string& value, const std::string& where = "");

  double get_double(const std::string& path) const;
  long get_int(const std::string& path) const;
  bool get_bool(const std::string& path) const;
  std::string get(const std::string& path) const;
  std::array<double, 3> get_vector3(const std::string& path) const;
  std::vector<double> get_vector(const std::string& path) const;
  bool is_declared(const std::string& path) const { return entries_.count(path) > 0; }
  // Every declared path, in declaration order.
  const std::vector<std::string>& declared() const { return order_; }
  // Back to the state after the declarations: every value at its default, nothing read.
  void reset();
  bool was_set(const std::string& path) const;  // given in the input, not left at its default
  // A file name parameter, resolved against the directory of the scene file when relative
  // (and found there); "" stays "".
  std::string get_path(const std::string& path) const;

  void write_prm(std::ostream& out) const;
  void write_json(std::ostream& out) const;
  // Human-readable table for `blastfield params`.
  void write_documentation(std::ostream& out) const;
  // The original input text as read (files and --set lines), for original.prm.
  const std::string& original_text() const { return original_; }

  // For error messages of checks done after parsing: "a number in [0, 1] (unit s)" etc.
  std::string allowed(const std::string& path) const;

 private:
  enum class Kind { real, integer, boolean, selection, text, vector };
  struct Entry {
    std::string path, default_value, unit, doc;
    Kind kind = Kind::text;
    double min = 0, max = 0;
    unsigned n = 0;
    std::vector<std::string> options;
  };
  void declare(Entry e, const dealii::Patterns::PatternBase& pattern);
  std::string check_value(const Entry& e, const std::string& value) const;  // "" if fine
  std::string suggestion(const std::string& path) const;
  const Entry& entry(const std::string& path) const;
  void parse_stream(std::istream& in, const std::string& source_name, int depth);

  mutable dealii::ParameterHandler prm_;
  std::map<std::string, Entry> entries_;
  std::vector<std::string> order_;
  std::map<std::string, bool> set_;
  std::string original_;
  std::string base_directory_;
};

// Splits "a, b, c" into trimmed pieces.
std::vector<std::string> split_list(const std::string& text, char sep = ',');
std::string trim(const std::string& s);
// The part of a line before its first '#' (input files' comment character).
std::string strip_comment(const std::string& line);

}  // namespace blastfield::io
