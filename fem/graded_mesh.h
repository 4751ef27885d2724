// The graded tensor grid of a box with a hole (a coupled scene's far field, a cavity box): the
// cell sizes along one axis, and the size of the whole mesh before it is built (so that a scene
// too large for the machine is refused in the user's terms instead of exhausting its memory).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "fem/fem_config.h"

namespace blastfield::fem {

// Cells from `first` growing by `growth` per cell up to `largest`, scaled to fill `length`.
inline std::vector<double> graded_cells(double length, double first, double growth,
                                        double largest) {
  std::vector<double> cells;
  if (length <= 0) return cells;
  double sum = 0, h = first;
  // (At most 1e7 cells: a longer axis is refused by check_far_field_size before any mesh.)
  while (sum < length * (1 - 1e-12) && cells.size() < 10000000) {
    cells.push_back(h);
    sum += h;
    h = std::min(largest, h * growth);
  }
  // The last cell overshoots by less than one cell: scale the others' share into the rest.
  const double over = sum - length;
  if (cells.size() > 1 && over > 0.5 * cells.back()) {
    sum -= cells.back();
    cells.pop_back();
  }
  for (auto& c : cells) c *= length / sum;
  return cells;
}

// Cells along axis d of a box with a hole: graded below, the hole's own, graded above.
inline std::vector<double> hole_axis_spacing(const FemConfig& cfg, int d, std::size_t& first,
                                             std::size_t& last) {
  const Hole& hole = cfg.hole;
  const double h = (hole.max[d] - hole.min[d]) / hole.cells[d];
  auto spacing = graded_cells(hole.min[d] - cfg.domain_min[d], h, hole.growth, hole.max_cell);
  std::reverse(spacing.begin(), spacing.end());
  first = spacing.size();
  for (unsigned k = 0; k < hole.cells[d]; ++k) spacing.push_back(h);
  last = spacing.size();
  const auto above = graded_cells(cfg.domain_max[d] - hole.max[d], h, hole.growth, hole.max_cell);
  spacing.insert(spacing.end(), above.begin(), above.end());
  return spacing;
}

// The binary grid a box mesh's vertices lie on, so that the geometry MatrixFree gives a cell
// does not depend on the partition. MatrixFree keeps one copy of the geometry for cells whose
// Jacobians agree to 1e4 x 1024 eps of the first cell's diameter, the copy of the first such
// cell it meets, and which cell that is depends on the partition. A graded grid's cumulative
// sums leave cells of one nominal size a few ulps apart: they got one cell's geometry or
// another's, and the far field on 2 ranks parted from one rank's in the last bits (docs/theory/
// fem.md section 4.2). With every vertex a multiple of q, 16 x that tolerance or more, cells of
// one size are bitwise alike and cells of different sizes differ by q or more. Vertices move by
// at most q/2, about 4e-8 of the largest cell's diameter.
inline double box_vertex_grid(double largest_cell_diameter) {
  const double merge_tolerance =
      1e4 * 1024 * std::numeric_limits<double>::epsilon() * largest_cell_diameter;
  return std::ldexp(1.0, std::ilogb(16 * merge_tolerance) + 1);
}

// Active cells of the mesh the config describes (before refinement multiplies them by 8 each),
// for the box with or without a hole, and the shell; gmsh meshes count their hexahedra.
inline double coarse_cells(const FemConfig& cfg, double gmsh_hexahedra) {
  switch (cfg.mesh) {
    case MeshKind::box: {
      if (!cfg.hole.enabled)
        return double(cfg.subdivisions[0]) * cfg.subdivisions[1] * cfg.subdivisions[2];
      double all = 1, hole = 1;
      for (int d = 0; d < 3; ++d) {
        std::size_t first = 0, last = 0;
        all *= double(hole_axis_spacing(cfg, d, first, last).size());
        hole *= double(cfg.hole.cells[d]);
      }
      return all - hole;
    }
    case MeshKind::shell:
      return double(cfg.cells_per_shell) * cfg.n_shells;
    case MeshKind::gmsh:
      return gmsh_hexahedra;
  }
  return 0;
}

}  // namespace blastfield::fem
