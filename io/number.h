// What a number is, for every number the program reads: scene values, --set, vectors and lists,
// stations files, time tables and the mesh files' checks. One rule, so that a value accepted in
// one place is accepted everywhere and means the same.
//
// A real number is written in decimal: an optional sign, digits with at most one decimal point
// (at least one digit), and an optional exponent (e or E, an optional sign, digits). Blanks
// around it are ignored. It must be finite and representable as a normal double: magnitude 0 or
// within [2.3e-308, 1.7e308]. Refused, each with its own reason: hexadecimal (0x1p-3), nan, inf,
// a sign alone, a comma (neither a decimal comma nor a thousands separator), trailing characters
// (10m), blanks inside (1 000), overflow (1e400) and numbers too small to be told from 0 (1e-320).
// A whole number is an optional sign and digits only (no decimal point, no exponent).
#pragma once

#include <string>

namespace blastfield::io {

// Returns "" and sets value when text is a real number; otherwise says what is wrong with it
// (a phrase that follows "the value is ...", e.g. "a hexadecimal number").
std::string parse_real(const std::string& text, double& value);
std::string parse_whole(const std::string& text, long& value);

}  // namespace blastfield::io
