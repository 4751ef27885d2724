// ParaView output for things that are not deal.II fields: a set of hexahedra (DEM blocks) with
// cell data, one .vtu piece per rank, a .pvtu that joins them, and a .pvd time collection.
#pragma once

#include <array>
#include <string>
#include <utility>
#include <vector>

namespace blastfield::io {

struct HexCells {
  std::vector<std::array<double, 3>> points;  // 8 per cell, VTK hexahedron order (or see below)
  struct Field {
    std::string name;
    int components;             // 1 or 3
    std::vector<double> values;  // components per cell
  };
  std::vector<Field> fields;
  // Polyhedral cells (VTK_POLYHEDRON) in place of hexahedra when not empty: per cell the number
  // of its points (the next ones in points) and its faces in VTK's form, n_faces and then per
  // face n_points and the cell's own point numbers (0 ..), counter-clockwise seen from outside.
  std::vector<int> polyhedron_points;
  std::vector<std::vector<long>> polyhedron_faces;
  std::size_t n_cells() const {
    return polyhedron_points.empty() ? points.size() / 8 : polyhedron_points.size();
  }
};

// Writes <stem>.<rank>.vtu; rank 0 also writes <stem>.pvtu naming n_ranks pieces.
// Returns the file name that a .pvd should reference (the .pvtu), relative to `directory`.
std::string write_hex_cells(const std::string& directory, const std::string& stem,
                            const HexCells& cells, int rank, int n_ranks);

// A .pvd file listing (time, file) pairs; rewritten whole each time so that it is always valid.
void write_pvd(const std::string& filename,
               const std::vector<std::pair<double, std::string>>& entries);

}  // namespace blastfield::io
