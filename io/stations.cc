#include "io/stations.h"

#include <set>

#include "io/input_error.h"
#include "io/text_file.h"

namespace blastfield::io {

std::vector<Station> read_stations(const std::string& filename, const std::string& parameter) {
  const auto lines = read_text_lines(filename, parameter, "the stations file");
  std::vector<Station> out;
  std::set<std::string> names;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const auto words = words_of(lines[i]);
    if (words.empty()) continue;
    const std::string where = filename + ", line " + std::to_string(i + 1);
    if (words.size() != 4 && words.size() != 5)
      throw InputError(parameter, where + ": '" + lines[i] + "'",
                       "each line must be 'name x y z' with x, y, z in metres, optionally "
                       "followed by the structure there (" +
                           std::to_string(words.size()) + " words here)",
                       "Fix that line of the stations file.");
    Station s;
    s.name = words[0];
    for (int k = 0; k < 3; ++k)
      s.position[k] = number_in_file(words[k + 1], parameter, where, std::string(1, char('x' + k)));
    if (words.size() == 5) s.structure = words[4];
    if (!names.insert(s.name).second)
      throw InputError(parameter, where,
                       "receiver names must be unique; '" + s.name + "' appears twice",
                       "Rename one of them.");
    out.push_back(s);
  }
  if (out.empty())
    throw InputError(parameter, filename, "a stations file must list at least one receiver",
                     "Add lines 'name x y z', or leave the parameter empty for no receivers.");
  return out;
}

}  // namespace blastfield::io
