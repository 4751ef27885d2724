#include "io/number.h"

#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>

namespace blastfield::io {

namespace {

std::string trimmed(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  return s.substr(b, s.find_last_not_of(" \t\r\n") - b + 1);
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool is_digit(char c) { return c >= '0' && c <= '9'; }

// Why t (trimmed, non-empty) is not a decimal number; "" when it is one.
std::string syntax_problem(const std::string& t) {
  const std::string l = lower(t);
  const std::string unsigned_l = (l[0] == '+' || l[0] == '-') ? l.substr(1) : l;
  if (unsigned_l.rfind("nan", 0) == 0) return "not a number (nan): a finite number is needed";
  if (unsigned_l.rfind("inf", 0) == 0) return "infinite: a finite number is needed";
  if (unsigned_l.rfind("0x", 0) == 0)
    return "a hexadecimal number: write it in decimal (0x1p-3 is 0.125)";
  if (t.find(',') != std::string::npos)
    return "written with a comma: a comma is neither a decimal point nor a thousands separator "
           "here (write 2.5 or 1000)";
  if (t.find_first_of(" \t") != std::string::npos)
    return "written with blanks inside: write one number without spaces (1000, not 1 000)";
  std::size_t i = 0;
  if (t[i] == '+' || t[i] == '-') ++i;
  if (i == t.size()) return "a sign alone: a number needs digits";
  std::size_t digits = 0;
  while (i < t.size() && is_digit(t[i])) ++i, ++digits;
  if (i < t.size() && t[i] == '.') {
    ++i;
    while (i < t.size() && is_digit(t[i])) ++i, ++digits;
  }
  if (digits == 0) return "not a number: a number needs digits, as in 2.5 or 1e-3";
  if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
    std::size_t j = i + 1;
    if (j < t.size() && (t[j] == '+' || t[j] == '-')) ++j;
    std::size_t exp_digits = 0;
    while (j < t.size() && is_digit(t[j])) ++j, ++exp_digits;
    if (exp_digits == 0) return "an exponent without digits: write 1e-3, not 1e";
    i = j;
  }
  if (i < t.size())
    return "followed by '" + t.substr(i) +
           "': give the number alone, without a unit (units are fixed, see ./blastfield params)";
  return "";
}

}  // namespace

std::string parse_real(const std::string& text, double& value) {
  const std::string t = trimmed(text);
  if (t.empty()) return "empty: a number is needed";
  const std::string problem = syntax_problem(t);
  if (!problem.empty()) return problem;
  errno = 0;
  const double v = std::strtod(t.c_str(), nullptr);
  if (errno == ERANGE || !std::isfinite(v) || (v != 0 && std::fabs(v) < 2.2250738585072014e-308)) {
    if (std::fabs(v) > 1 || !std::isfinite(v))
      return "too large: the largest number allowed is 1.7e308";
    return "too small to be told from 0 (below 2.2e-308 in magnitude): write 0 or a larger "
           "number";
  }
  value = v;
  return "";
}

std::string parse_whole(const std::string& text, long& value) {
  const std::string t = trimmed(text);
  if (t.empty()) return "empty: a whole number is needed";
  std::string problem = syntax_problem(t);
  if (!problem.empty()) return problem;
  if (t.find_first_of(".eE") != std::string::npos)
    return "not a whole number: write digits only (12, not 12.0 or 1.2e1)";
  errno = 0;
  const long v = std::strtol(t.c_str(), nullptr, 10);
  if (errno == ERANGE) return "too large for a whole number (at most 9.2e18 in magnitude)";
  value = v;
  return "";
}

}  // namespace blastfield::io
