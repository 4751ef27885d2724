// The one kind of error a user can cause with input: it names the parameter, the value that was
// given, what is allowed, and what to change. The program prints it and exits with code 2.
#pragma once

#include <stdexcept>
#include <string>

namespace blastfield::io {

class InputError : public std::runtime_error {
 public:
  InputError(const std::string& parameter, const std::string& value, const std::string& allowed,
             const std::string& hint, const std::string& where = "")
      : std::runtime_error(compose(parameter, value, allowed, hint, where)),
        parameter_(parameter) {}

  const std::string& parameter() const { return parameter_; }

 private:
  static std::string compose(const std::string& parameter, const std::string& value,
                             const std::string& allowed, const std::string& hint,
                             const std::string& where) {
    std::string m = where.empty() ? "" : where + ": ";
    m += "parameter '" + parameter + "' = '" + printable(value) + "': " + allowed + ".";
    if (!hint.empty()) m += " " + hint;
    return m;
  }
  std::string parameter_;

 public:
  // A value as it can be shown on a terminal: control and non-ASCII bytes (a binary file) as
  // \xHH, and at most 120 characters of it.
  static std::string printable(const std::string& value) {
    static const char* hex = "0123456789abcdef";
    std::string out;
    for (const char ch : value) {
      const auto c = static_cast<unsigned char>(ch);
      if (out.size() >= 120) return out + "...";
      if (c >= 32 && c < 127) {
        out += ch;
      } else {
        out += "\\x";
        out += hex[c >> 4];
        out += hex[c & 15];
      }
    }
    return out;
  }
};

}  // namespace blastfield::io
