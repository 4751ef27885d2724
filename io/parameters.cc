#include "io/parameters.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <cstdlib>
#include <iomanip>
#include <sstream>

#include "io/input_error.h"
#include "io/number.h"
#include "io/text_file.h"

namespace blastfield::io {

namespace {

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : path) {
    if (c == '/') {
      parts.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(trim(cur));
  return parts;
}

std::string join_path(const std::vector<std::string>& sections, const std::string& key) {
  std::string p;
  for (const auto& s : sections) p += s + "/";
  return p + key;
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const bool same = std::tolower(a[i - 1]) == std::tolower(b[j - 1]);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (same ? 0 : 1)});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string format_number(double v) {
  if (v >= std::numeric_limits<double>::max()) return "inf";
  if (v <= -std::numeric_limits<double>::max()) return "-inf";
  std::ostringstream s;
  s << std::setprecision(6) << v;
  return s.str();
}

// A scene or included file as one text (16 MB at most: scenes are short).
std::string read_text(const std::string& filename, const std::string& parameter,
                      const std::string& what) {
  std::string text;
  for (const auto& line : read_text_lines(filename, parameter, what, std::size_t(16) << 20))
    text += line + "\n";
  return text;
}

}  // namespace

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

std::string strip_comment(const std::string& line) { return line.substr(0, line.find('#')); }

std::vector<std::string> split_list(const std::string& text, char sep) {
  std::vector<std::string> out;
  if (trim(text).empty()) return out;
  std::string cur;
  std::istringstream in(text);
  while (std::getline(in, cur, sep)) out.push_back(trim(cur));
  return out;
}

ParameterRegistry::ParameterRegistry() = default;

namespace {
template <typename E, typename K>
E make_entry(const std::string& path, const std::string& def, const std::string& unit,
             const std::string& doc, K kind, double min = 0, double max = 0, unsigned n = 0) {
  E e;
  e.path = path, e.default_value = def, e.unit = unit, e.doc = doc, e.kind = kind;
  e.min = min, e.max = max, e.n = n;
  return e;
}
}  // namespace

void ParameterRegistry::declare(Entry e, const dealii::Patterns::PatternBase& pattern) {
  const auto parts = split_path(e.path);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) prm_.enter_subsection(parts[i]);
  std::string doc = e.doc;
  if (!e.unit.empty()) doc += " [" + e.unit + "]";
  prm_.declare_entry(parts.back(), e.default_value, pattern, doc);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) prm_.leave_subsection();
  if (!entries_.count(e.path)) order_.push_back(e.path);
  entries_[e.path] = std::move(e);
}

void ParameterRegistry::declare_double(const std::string& path, double def, double min,
                                       double max, const std::string& unit,
                                       const std::string& doc) {
  auto e = make_entry<Entry>(path, format_number(def), unit, doc, Kind::real, min, max);
  // The shortest text that reads back as the same double: 0.8, not 0.80000000000000004.
  for (int digits = 6; digits <= 17; ++digits) {
    if (def == std::floor(def) && std::fabs(def) < 1e15) {  // whole numbers in full: 18000000000
      std::ostringstream s;
      s << std::fixed << std::setprecision(0) << def;
      e.default_value = s.str();
      break;
    }
    std::ostringstream s;
    s << std::setprecision(digits) << def;
    e.default_value = s.str();
    if (std::strtod(e.default_value.c_str(), nullptr) == def) break;
  }
  declare(std::move(e), dealii::Patterns::Double(min, max));
}

void ParameterRegistry::declare_int(const std::string& path, long def, long min, long max,
                                    const std::string& doc) {
  // deal.II stores whole numbers as int: the registry's range is the one its pattern checks.
  const long lo = std::max<long>(min, INT32_MIN), hi = std::min<long>(max, INT32_MAX);
  auto e = make_entry<Entry>(path, std::to_string(def), "", doc, Kind::integer, double(lo), double(hi));
  declare(std::move(e), dealii::Patterns::Integer(int(lo), int(hi)));
}

void ParameterRegistry::declare_bool(const std::string& path, bool def, const std::string& doc) {
  auto e = make_entry<Entry>(path, def ? "true" : "false", "", doc, Kind::boolean);
  declare(std::move(e), dealii::Patterns::Bool());
}

void ParameterRegistry::declare_selection(const std::string& path, const std::string& def,
                                          const std::vector<std::string>& options,
                                          const std::string& doc) {
  auto e = make_entry<Entry>(path, def, "", doc, Kind::selection);
  e.options = options;
  std::string sel;
  for (const auto& o : options) sel += (sel.empty() ? "" : "|") + o;
  declare(std::move(e), dealii::Patterns::Selection(sel));
}

void ParameterRegistry::declare_string(const std::string& path, const std::string& def,
                                       const std::string& doc) {
  declare(make_entry<Entry>(path, def, "", doc, Kind::text), dealii::Patterns::Anything());
}

void ParameterRegistry::declare_vector(const std::string& path, const std::string& def,
                                       unsigned n, double min, double max,
                                       const std::string& unit, const std::string& doc) {
  auto e = make_entry<Entry>(path, def, unit, doc, Kind::vector, min, max, n);
  declare(std::move(e), dealii::Patterns::List(dealii::Patterns::Double(min, max), n, n));
}

std::string ParameterRegistry::allowed(const std::string& path) const {
  const Entry& e = entry(path);
  const std::string unit = e.unit.empty() ? "" : " " + e.unit;
  switch (e.kind) {
    case Kind::real:
      return "a number in [" + format_number(e.min) + ", " + format_number(e.max) + "]" + unit;
    case Kind::integer:
      return "a whole number in [" + format_number(e.min) + ", " + format_number(e.max) + "]";
    case Kind::boolean:
      return "true or false";
    case Kind::selection: {
      std::string s = "one of: ";
      for (std::size_t i = 0; i < e.options.size(); ++i) s += (i ? ", " : "") + e.options[i];
      return s;
    }
    case Kind::vector:
      return std::to_string(e.n) + " comma-separated numbers, each in [" + format_number(e.min) +
             ", " + format_number(e.max) + "]" + unit;
    case Kind::text:
      return "any text";
  }
  return "";
}

std::string ParameterRegistry::check_value(const Entry& e, const std::string& raw) const {
  const std::string v = trim(raw);
  const std::string allowed_text = "allowed is " + allowed(e.path);
  // A number that is not one says why first: "the value is a hexadecimal number: ...".
  const auto real_problem = [&](const std::string& item, const std::string& what) -> std::string {
    double d = 0;
    const std::string why = parse_real(item, d);
    if (!why.empty()) return what + " is " + why + "; " + allowed_text;
    if (d < e.min || d > e.max) return allowed_text;
    return "";
  };
  switch (e.kind) {
    case Kind::real:
      return real_problem(v, "the value");
    case Kind::integer: {
      long n = 0;
      const std::string why = parse_whole(v, n);
      if (!why.empty()) return "the value is " + why + "; " + allowed_text;
      return (double(n) < e.min || double(n) > e.max) ? allowed_text : "";
    }
    case Kind::boolean:
      return (v == "true" || v == "false") ? "" : allowed_text;
    case Kind::selection:
      return std::count(e.options.begin(), e.options.end(), v) ? "" : allowed_text;
    case Kind::vector: {
      const auto items = split_list(v);
      if (items.size() != e.n)
        return std::to_string(items.size()) + " number" + (items.size() == 1 ? "" : "s") +
               " given; " + allowed_text;
      for (std::size_t i = 0; i < items.size(); ++i) {
        const std::string p = real_problem(items[i], "number " + std::to_string(i + 1) + " ('" +
                                                         items[i] + "')");
        if (!p.empty()) return p;
      }
      return "";
    }
    case Kind::text:
      return "";
  }
  return "";
}

std::string ParameterRegistry::suggestion(const std::string& path) const {
  std::string best;
  std::size_t best_d = std::string::npos;
  for (const auto& p : order_) {
    const std::size_t d = edit_distance(p, path);
    if (d < best_d) best_d = d, best = p;
  }
  if (best.empty() || best_d > std::max<std::size_t>(3, path.size() / 3)) {
    // Maybe the key exists in another section.
    const std::string key = split_path(path).back();
    for (const auto& p : order_)
      if (split_path(p).back() == key) return "Did you mean '" + p + "'?";
    return "Run './blastfield params' for the list of parameters.";
  }
  return "Did you mean '" + best + "'?";
}

const ParameterRegistry::Entry& ParameterRegistry::entry(const std::string& path) const {
  auto it = entries_.find(path);
  if (it == entries_.end())
    throw std::logic_error("blastfield: parameter '" + path + "' used but never declared");
  return it->second;
}

void ParameterRegistry::set(const std::string& path, const std::string& value,
                            const std::string& where) {
  auto it = entries_.find(path);
  if (it == entries_.end())
    throw InputError(path, value, "this parameter does not exist", suggestion(path), where);
  const std::string problem = check_value(it->second, value);
  if (!problem.empty())
    throw InputError(path, trim(value), problem,
                     "Change the value in the scene file or the --set option.", where);
  const auto parts = split_path(path);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) prm_.enter_subsection(parts[i]);
  // The registry's rule and deal.II's pattern agree by construction (tested); should they ever
  // differ, the user still gets the registry's message, never deal.II's.
  std::string refused;
  try {
    prm_.set(parts.back(), trim(value));
  } catch (const std::exception& ex) {
    refused = ex.what();
  }
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) prm_.leave_subsection();
  if (!refused.empty())
    throw InputError(path, trim(value), "allowed is " + allowed(path),
                     "Change the value in the scene file or the --set option.", where);
  set_[path] = true;
}

bool ParameterRegistry::was_set(const std::string& path) const { return set_.count(path) > 0; }

void ParameterRegistry::parse_file(const std::string& filename) {
  std::istringstream in(read_text(filename, "scene file", "the scene file"));
  const auto slash = filename.find_last_of('/');
  if (base_directory_.empty())
    base_directory_ = slash == std::string::npos ? "." : filename.substr(0, slash);
  parse_stream(in, filename, 0);
}

std::string ParameterRegistry::get_path(const std::string& path) const {
  const std::string v = get(path);
  if (v.empty() || v[0] == '/' || base_directory_.empty()) return v;
  const std::string candidate = base_directory_ + "/" + v;
  std::ifstream probe(candidate);
  return probe ? candidate : v;
}

void ParameterRegistry::reset() {
  for (const auto& [path, given] : set_) {  // only what was set differs from its default
    const auto parts = split_path(path);
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) prm_.enter_subsection(parts[i]);
    prm_.set(parts.back(), entries_.at(path).default_value);
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) prm_.leave_subsection();
  }
  set_.clear();
  original_.clear();
  base_directory_.clear();
}

void ParameterRegistry::parse_text(const std::string& text, const std::string& source_name) {
  const auto slash = source_name.find_last_of('/');
  if (base_directory_.empty() && slash != std::string::npos)
    base_directory_ = source_name.substr(0, slash);
  std::istringstream in(text);
  parse_stream(in, source_name, 0);
}

void ParameterRegistry::parse_stream(std::istream& in, const std::string& source, int depth) {
  if (depth > 8)
    throw InputError("include", source, "includes may nest at most 8 deep",
                     "Check for a file that includes itself.");
  std::vector<std::string> sections;
  std::string line, logical;
  int lineno = 0, start_line = 0;
  std::ostringstream copy;
  while (std::getline(in, line)) {
    ++lineno;
    copy << line << "\n";
    if (logical.empty()) start_line = lineno;
    std::string stripped = trim(strip_comment(line));
    if (!stripped.empty() && stripped.back() == '\\') {
      logical += stripped.substr(0, stripped.size() - 1) + " ";
      continue;
    }
    logical += stripped;
    const std::string text = trim(logical);
    logical.clear();
    if (text.empty()) continue;
    const std::string where = source + ", line " + std::to_string(start_line);
    std::istringstream words(text);
    std::string keyword;
    words >> keyword;
    std::string rest = trim(text.substr(keyword.size()));
    if (keyword == "subsection") {
      if (rest.empty())
        throw InputError("subsection", "", "a section name is required", "", where);
      sections.push_back(rest);
      const std::string prefix = join_path(sections, "");
      bool known = false;
      for (const auto& p : order_)
        if (p.compare(0, prefix.size(), prefix) == 0) known = true;
      if (!known) {
        std::string path = prefix.substr(0, prefix.size() - 1);
        throw InputError(path, rest, "this section does not exist", suggestion(path), where);
      }
    } else if (keyword == "end") {
      if (sections.empty())
        throw InputError("end", "", "'end' closes a subsection, but none is open",
                         "Remove the extra 'end'.", where);
      sections.pop_back();
    } else if (keyword == "set") {
      const auto eq = rest.find('=');
      if (eq == std::string::npos)
        throw InputError(rest, "", "a 'set' line has the form 'set Name = value'", "", where);
      const std::string key = trim(rest.substr(0, eq));
      set(join_path(sections, key), rest.substr(eq + 1), where);
    } else if (keyword == "include") {
      std::string inc_name = rest;
      const auto slash = source.find_last_of('/');
      if (!rest.empty() && rest[0] != '/' && slash != std::string::npos)
        inc_name = source.substr(0, slash + 1) + rest;
      std::istringstream inc(read_text(inc_name, "include", "the included file (" + where + ")"));
      parse_stream(inc, inc_name, depth + 1);
    } else {
      throw InputError(keyword, text, "a line must start with subsection, end, set or include",
                       "", where);
    }
  }
  if (!sections.empty())
    throw InputError(join_path(sections, ""), "", "this subsection is never closed",
                     "Add 'end' for each 'subsection'.", source + ", end of file");
  original_ += "# from " + source + "\n" + copy.str();
}

void ParameterRegistry::set_assignment(const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos)
    throw InputError("--set", assignment, "the form is --set \"Section/Key=value\"",
                     "For example --set \"Rock/Density=2600\".");
  set(trim(assignment.substr(0, eq)), assignment.substr(eq + 1), "--set");
  original_ += "# --set " + assignment + "\n";
}

std::string ParameterRegistry::get(const std::string& path) const {
  entry(path);
  const auto parts = split_path(path);
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) prm_.enter_subsection(parts[i]);
  std::string v = prm_.get(parts.back());
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) prm_.leave_subsection();
  return v;
}

double ParameterRegistry::get_double(const std::string& path) const {
  double v = 0;
  if (!parse_real(get(path), v).empty())
    throw std::logic_error("parameter '" + path + "' holds '" + get(path) + "', not a number");
  return v;
}
long ParameterRegistry::get_int(const std::string& path) const {
  long v = 0;
  if (!parse_whole(get(path), v).empty())
    throw std::logic_error("parameter '" + path + "' holds '" + get(path) + "', not a whole number");
  return v;
}
bool ParameterRegistry::get_bool(const std::string& path) const { return get(path) == "true"; }

std::vector<double> ParameterRegistry::get_vector(const std::string& path) const {
  std::vector<double> out;
  for (const auto& s : split_list(get(path))) {
    double v = 0;
    if (!parse_real(s, v).empty())
      throw std::logic_error("parameter '" + path + "' holds '" + get(path) + "', not numbers");
    out.push_back(v);
  }
  return out;
}

std::array<double, 3> ParameterRegistry::get_vector3(const std::string& path) const {
  const auto v = get_vector(path);
  if (v.size() != 3) throw std::logic_error("parameter '" + path + "' is not a 3-vector");
  return {v[0], v[1], v[2]};
}

void ParameterRegistry::write_prm(std::ostream& out) const {
  prm_.print_parameters(out, dealii::ParameterHandler::PRM);
}

void ParameterRegistry::write_json(std::ostream& out) const {
  prm_.print_parameters(out, dealii::ParameterHandler::JSON);
}

void ParameterRegistry::write_documentation(std::ostream& out) const {
  std::string last_section = "\x01";
  for (const auto& p : order_) {
    const Entry& e = entries_.at(p);
    const auto parts = split_path(p);
    std::string section;
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) section += (i ? "/" : "") + parts[i];
    if (section != last_section) {
      out << "\n[" << (section.empty() ? "(top level)" : section) << "]\n";
      last_section = section;
    }
    out << "  " << parts.back() << " = " << e.default_value;
    if (!e.unit.empty()) out << "   [" << e.unit << "]";
    out << "\n      allowed: " << allowed(p) << "\n      " << e.doc << "\n";
  }
}

}  // namespace blastfield::io
