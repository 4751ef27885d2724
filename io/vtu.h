// ParaView output for things that are not deal.II fields: a set of hexahedra (DEM blocks) with
// cell data, one .vtu piece per rank, a .pvtu that joins them, and a .pvd time collection.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

namespace blastfield::io {

struct HexCells {
  std::vector<std::array<double, 3>> points;  // 8 per cell, VTK hexahedron order
  struct Field {
    std::string name;
    int components;             // 1 or 3
    std::vector<double> values;  // components per cell
  };
  std::vector<Field> fields;
  std::size_t n_cells() const { return points.size() / 8; }
};

// Writes <stem>.<rank>.vtu; rank 0 also writes <stem>.pvtu naming n_ranks pieces.
// Returns the file name that a .pvd should reference (the .pvtu), relative to `directory`.
std::string write_hex_cells(const std::string& directory, const std::string& stem,
                            const HexCells& cells, int rank, int n_ranks);

// A .pvd file listing (time, file) pairs; rewritten whole each time so that it is always valid.
void write_pvd(const std::string& filename,
               const std::vector<std::pair<double, std::string>>& entries);

}  // namespace blastfield::io
