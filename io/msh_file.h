// A gmsh .msh file checked line by line before deal.II reads it, so that a truncated, binary,
// empty or malformed mesh gives the user the file and the line, not deal.II's message (or worse).
// ASCII formats 2.2 and 4.1, the two that deal.II's GridIn::read_msh reads.
#pragma once

#include <string>

namespace blastfield::io {

struct MshSummary {
  int version_major = 0;
  long n_nodes = 0, n_elements = 0, n_hexahedra = 0;
};

// Throws InputError (parameter named) for anything deal.II could not read: a missing section or
// $End tag, a count that does not match, a number in a wrong form, an element whose node does
// not exist, an element type deal.II does not read, no hexahedron at all, a binary file.
MshSummary check_msh_file(const std::string& filename, const std::string& parameter);

}  // namespace blastfield::io
