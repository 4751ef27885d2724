// Receivers ("stations") are read from a plain text file, one per line: name x y z (metres) and
// optionally the structure there (a word: the report checks it against its standards), '#'
// starts a comment. The same file serves DEM, FEM and coupled scenes (SPECFEM's STATIONS idea).
#pragma once

#include <array>
#include <string>
#include <vector>

namespace blastfield::io {

struct Station {
  std::string name;
  std::array<double, 3> position;
  std::string structure;  // optional 5th word: what stands there (house, dam, ...), for reports
};

// Throws InputError (parameter named by `parameter`) for a missing file or a malformed line.
std::vector<Station> read_stations(const std::string& filename, const std::string& parameter);

}  // namespace blastfield::io
