// Voronoi cells of seeds inside a convex container (docs/theory/dem.md section 13d): the block
// geometry whose joints are not on three planes. Each cell is the container clipped by the
// bisector planes of its seed and the other seeds; a face between cells i and j is tagged
// first_tag + j, and the container's faces keep their own tags (a domain side, or a split
// parent's neighbours). A seed far from cell i cannot cut it (beyond twice the cell's radius
// about its seed), so a bucket grid finds the candidates ring by ring: O(n) for seeds of
// bounded grading.
#pragma once

#include <vector>

#include "dem/polyhedron.h"
#include "dem/vec3.h"

namespace blastfield::dem {

// The cells in seed order (seeds outside the container give empty cells).
std::vector<ConvexPolyhedron> voronoi_cells(const std::vector<V3>& seeds,
                                            const ConvexPolyhedron& container, int first_tag);

// A face shared by cells i < j: its polygon as cell i sees it (counter-clockwise about the
// normal from i towards j), and its moments.
struct VoronoiFace {
  int i, j;
  std::vector<V3> polygon;
  PolygonMoments moments;
};
// The faces between cells (tags first_tag + j, j > i) of area above min_area.
std::vector<VoronoiFace> shared_faces(const std::vector<ConvexPolyhedron>& cells, int first_tag,
                                      double min_area);

}  // namespace blastfield::dem
