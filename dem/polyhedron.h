// Convex polyhedra: the shape of a block that is not a box (a Voronoi cell, docs/theory/dem.md
// section 13d). A face is a loop of vertex indices, counter-clockwise seen from outside, with a
// tag that says what lies beyond it (a neighbour, a domain side; the caller's numbering). Clipping
// by a plane keeps the part behind it and tags the new face; the moments (volume, centroid,
// inertia; a face's area, centroid, second moment) are exact sums over tetrahedra and triangles.
#pragma once

#include <array>
#include <vector>

#include "dem/vec3.h"

namespace blastfield::dem {

using Mat3 = std::array<double, 9>;  // row-major

// Area, centroid, unit normal (from the loop's orientation) and in-plane second moment
// J = integral of (x - c)(x - c)^T dA of a planar convex polygon.
struct PolygonMoments {
  double area = 0;
  V3 centroid{0, 0, 0}, normal{0, 0, 0};
  Mat3 second{};
};
PolygonMoments polygon_moments(const std::vector<V3>& loop);
// The part of a planar convex polygon with dot(n, x) <= d (the loop's orientation kept; empty if
// nothing is left), with the same round-off band as ConvexPolyhedron::clip.
std::vector<V3> clip_polygon(const std::vector<V3>& loop, V3 n, double d);

class ConvexPolyhedron {
 public:
  // Face f's loop of vertex indices (a view into the polyhedron's storage).
  struct Loop {
    const int *first, *last;
    const int* begin() const { return first; }
    const int* end() const { return last; }
    std::size_t size() const { return std::size_t(last - first); }
    int operator[](std::size_t k) const { return first[k]; }
  };
  ConvexPolyhedron() = default;
  // The box [lo, hi] with the tags of its faces xmin, xmax, ymin, ymax, zmin, zmax.
  static ConvexPolyhedron box(V3 lo, V3 hi, const std::array<int, 6>& tags);

  // Keeps {x : dot(n, x) <= d} (n need not be unit); the cut face gets `tag`. Vertices within a
  // round-off band of the plane count as on it, so a plane through a vertex or a face cuts
  // nothing there. Returns false if nothing was cut away.
  bool clip(V3 n, double d, int tag);
  bool empty() const { return tags_.empty(); }

  const std::vector<V3>& vertices() const { return vertices_; }
  std::size_t n_faces() const { return tags_.size(); }
  Loop face_loop(std::size_t f) const {
    return {loops_.data() + loop_start_[f], loops_.data() + loop_start_[f + 1]};
  }
  int face_tag(std::size_t f) const { return tags_[f]; }
  void set_face_tag(std::size_t f, int tag) { tags_[f] = tag; }
  std::vector<V3> face_polygon(std::size_t f) const;

  double volume() const;
  V3 centroid() const;
  // Inertia tensor about the centroid for unit density, m^5.
  Mat3 inertia() const;
  // Largest distance from p to a vertex, m.
  double radius_about(V3 p) const;
  // The faces given anew as polygons with their tags (coplanar pieces of one face may stand
  // side by side: the moments are the same); vertices at the same point are merged.
  void set_faces(const std::vector<std::pair<std::vector<V3>, int>>& faces);
  // Distance from p to the boundary, positive inside (the nearest face plane), m.
  double depth(V3 p) const;
  // p lies inside or within tol of the boundary.
  bool contains(V3 p, double tol) const;

 private:
  // Flat, so that a cell is four allocations, not one per face: a fine split zone holds
  // millions of cells. Face f is loops_[loop_start_[f] .. loop_start_[f + 1]) with tag tags_[f].
  std::vector<V3> vertices_;
  std::vector<int> loop_start_, loops_, tags_;
  void add_face(const std::vector<int>& loop, int tag);
  void clear() { vertices_.clear(), loop_start_.clear(), loops_.clear(), tags_.clear(); }
  struct Moments {
    double volume;
    V3 centroid;
    Mat3 second;  // integral of (x - centroid)(x - centroid)^T dV
  };
  Moments moments() const;
};

}  // namespace blastfield::dem
