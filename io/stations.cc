#include "io/stations.h"

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>

#include "io/input_error.h"
#include "io/parameters.h"

namespace blastfield::io {

std::vector<Station> read_stations(const std::string& filename, const std::string& parameter) {
  std::ifstream in(filename);
  if (!in)
    throw InputError(parameter, filename, "the stations file must exist and be readable",
                     "A relative path is looked up in the scene file's folder first, then in "
                     "the folder you run from; leave it empty for no receivers.");
  std::vector<Station> out;
  std::set<std::string> names;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    line = strip_comment(line);
    if (trim(line).empty()) continue;
    std::istringstream words(line);
    Station s;
    std::string extra;
    if (!(words >> s.name >> s.position[0] >> s.position[1] >> s.position[2]) || (words >> extra) ||
        !std::isfinite(s.position[0] + s.position[1] + s.position[2]))
      throw InputError(parameter, filename + ", line " + std::to_string(lineno) + ": '" +
                                      trim(line) + "'",
                       "each line must be 'name x y z' with x, y, z in metres",
                       "Fix that line of the stations file.");
    if (!names.insert(s.name).second)
      throw InputError(parameter, filename + ", line " + std::to_string(lineno),
                       "receiver names must be unique; '" + s.name + "' appears twice",
                       "Rename one of them.");
    out.push_back(s);
  }
  return out;
}

}  // namespace blastfield::io
