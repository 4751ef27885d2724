#include "dem/voronoi.h"

#include <algorithm>
#include <cmath>

namespace blastfield::dem {

namespace {

// Seeds bucketed on a grid over the container's bounding box, about one seed per bucket.
struct SeedGrid {
  V3 lo{0, 0, 0};
  double h = 1;
  int n[3] = {1, 1, 1};
  std::vector<int> start, seeds;  // bucket b holds seeds[start[b] .. start[b + 1])

  SeedGrid(const std::vector<V3>& points, V3 box_lo, V3 box_hi) : lo(box_lo) {
    const V3 e = box_hi - box_lo;
    const double volume = std::max(e.x, 1e-300) * std::max(e.y, 1e-300) * std::max(e.z, 1e-300);
    h = std::cbrt(volume / std::max<std::size_t>(points.size(), 1));
    h = std::max({h, e.x / 256, e.y / 256, e.z / 256});
    for (int a = 0; a < 3; ++a) n[a] = std::max(1, static_cast<int>(std::ceil((&e.x)[a] / h)));
    std::vector<int> bucket(points.size());
    start.assign(static_cast<std::size_t>(n[0]) * n[1] * n[2] + 1, 0);
    for (std::size_t k = 0; k < points.size(); ++k) {
      bucket[k] = index(cell(points[k]));
      ++start[bucket[k] + 1];
    }
    for (std::size_t b = 1; b < start.size(); ++b) start[b] += start[b - 1];
    seeds.resize(points.size());
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (std::size_t k = 0; k < points.size(); ++k) seeds[fill[bucket[k]]++] = static_cast<int>(k);
  }
  std::array<int, 3> cell(V3 p) const {
    std::array<int, 3> c;
    for (int a = 0; a < 3; ++a)
      c[a] = std::clamp(static_cast<int>(std::floor(((&p.x)[a] - (&lo.x)[a]) / h)), 0, n[a] - 1);
    return c;
  }
  int index(const std::array<int, 3>& c) const { return (c[2] * n[1] + c[1]) * n[0] + c[0]; }
};

}  // namespace

std::vector<ConvexPolyhedron> voronoi_cells(const std::vector<V3>& seeds,
                                            const ConvexPolyhedron& container, int first_tag) {
  std::vector<ConvexPolyhedron> cells(seeds.size());
  if (container.empty() || seeds.empty()) return cells;
  V3 lo = container.vertices()[0], hi = lo;
  for (const V3& v : container.vertices())
    for (int a = 0; a < 3; ++a)
      (&lo.x)[a] = std::min((&lo.x)[a], (&v.x)[a]), (&hi.x)[a] = std::max((&hi.x)[a], (&v.x)[a]);
  const SeedGrid grid(seeds, lo, hi);
  const double tol = 1e-12 * std::sqrt(dot(hi - lo, hi - lo));
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    const V3 p = seeds[i];
    if (!container.contains(p, tol)) continue;
    ConvexPolyhedron cell = container;
    const auto c = grid.cell(p);
    // Ring r holds the buckets at Chebyshev distance r; seeds beyond ring r are at least r h
    // away, and a seed at distance D cuts the cell only if D / 2 is below its radius.
    for (int r = 0;; ++r) {
      if (r > 0 && (r - 1) * grid.h > 2 * cell.radius_about(p)) break;
      bool any_bucket = false;
      for (int z = c[2] - r; z <= c[2] + r; ++z) {
        if (z < 0 || z >= grid.n[2]) continue;
        for (int y = c[1] - r; y <= c[1] + r; ++y) {
          if (y < 0 || y >= grid.n[1]) continue;
          for (int x = c[0] - r; x <= c[0] + r; ++x) {
            if (x < 0 || x >= grid.n[0]) continue;
            if (std::max({std::abs(x - c[0]), std::abs(y - c[1]), std::abs(z - c[2])}) != r)
              continue;  // inside the ring: done before
            any_bucket = true;
            const int b = grid.index({x, y, z});
            for (int k = grid.start[b]; k < grid.start[b + 1]; ++k) {
              const int j = grid.seeds[k];
              if (static_cast<std::size_t>(j) == i) continue;
              // The bisector: dot(q - p, x) <= (|q|^2 - |p|^2) / 2.
              const V3 q = seeds[j];
              cell.clip(q - p, 0.5 * (dot(q, q) - dot(p, p)), first_tag + j);
            }
          }
        }
      }
      if (!any_bucket) break;  // the grid is exhausted
    }
    cells[i] = cell;  // a copy: it holds no spare capacity (a fine zone keeps millions)
  }
  return cells;
}

std::vector<VoronoiFace> shared_faces(const std::vector<ConvexPolyhedron>& cells, int first_tag,
                                      double min_area) {
  std::vector<VoronoiFace> faces;
  const int n = static_cast<int>(cells.size());
  for (int i = 0; i < n; ++i)
    for (std::size_t f = 0; f < cells[i].n_faces(); ++f) {
      const int j = cells[i].face_tag(f) - first_tag;
      if (j <= i || j >= n) continue;
      VoronoiFace vf{i, j, cells[i].face_polygon(f), {}};
      vf.moments = polygon_moments(vf.polygon);
      if (vf.moments.area > min_area) faces.push_back(std::move(vf));
    }
  return faces;
}

}  // namespace blastfield::dem
