#include "dem/polyhedron.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>

namespace blastfield::dem {

namespace {

// integral of x x^T over the simplex with vertices p (relative to any origin), times 1 / measure:
// (sum p_i p_i^T + s s^T) / ((d + 1)(d + 2)) for a d-simplex, s = sum p_i.
void add_simplex_second(const V3* p, int n_vertices, double measure, Mat3& m) {
  V3 s{0, 0, 0};
  for (int k = 0; k < n_vertices; ++k) s = s + p[k];
  const double f = measure / (n_vertices == 4 ? 20.0 : 12.0);
  const double sv[3] = {s.x, s.y, s.z};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) {
      double sum = sv[a] * sv[b];
      for (int k = 0; k < n_vertices; ++k) sum += (&p[k].x)[a] * (&p[k].x)[b];
      m[3 * a + b] += f * sum;
    }
}

// m (about some origin) moved to the centroid at d from it: m - measure d d^T.
Mat3 about_centroid(const Mat3& m, double measure, V3 d) {
  const double dv[3] = {d.x, d.y, d.z};
  Mat3 out;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) out[3 * a + b] = m[3 * a + b] - measure * dv[a] * dv[b];
  return out;
}

// The plane dot(n, x) = d with n made unit, and the round-off band about it for these points:
// relative to their size and to the plane's offset.
struct Plane {
  V3 n;
  double d, band;
};
Plane unit_plane(V3 n, double d, const std::vector<V3>& points) {
  const double nn = std::sqrt(dot(n, n));
  Plane p{(1 / nn) * n, d / nn, 0};
  double size = 0;
  for (const V3& v : points) size = std::max(size, std::fabs(dot(p.n, v)));
  p.band = 1e-12 * std::max(size, std::fabs(p.d)) + 1e-300;
  return p;
}

}  // namespace

PolygonMoments polygon_moments(const std::vector<V3>& loop) {
  PolygonMoments pm;
  if (loop.size() < 3) return pm;
  // Fan from the vertex mean; the summed cross products give the area vector.
  V3 r{0, 0, 0};
  for (const V3& p : loop) r = r + p;
  r = (1.0 / loop.size()) * r;
  V3 area_vector{0, 0, 0};
  for (std::size_t k = 0; k < loop.size(); ++k)
    area_vector = area_vector + cross(loop[k] - r, loop[(k + 1) % loop.size()] - r);
  const double twice_area = std::sqrt(dot(area_vector, area_vector));
  if (twice_area == 0) return pm;
  pm.normal = (1 / twice_area) * area_vector;
  pm.area = 0.5 * twice_area;
  V3 c{0, 0, 0};
  Mat3 m{};
  for (std::size_t k = 0; k < loop.size(); ++k) {
    const V3 p[3] = {{0, 0, 0}, loop[k] - r, loop[(k + 1) % loop.size()] - r};
    const double a = 0.5 * dot(cross(p[1], p[2]), pm.normal);
    c = c + (a / 3) * (p[1] + p[2]);
    add_simplex_second(p, 3, a, m);
  }
  const V3 d = (1 / pm.area) * c;
  pm.centroid = r + d;
  pm.second = about_centroid(m, pm.area, d);
  return pm;
}

std::vector<V3> clip_polygon(const std::vector<V3>& loop, V3 normal, double offset) {
  const Plane plane = unit_plane(normal, offset, loop);
  const V3 n = plane.n;
  const double d = plane.d, band = plane.band;
  std::vector<double> s(loop.size());
  bool any_out = false, any_in = false;
  for (std::size_t k = 0; k < loop.size(); ++k) {
    s[k] = dot(n, loop[k]) - d;
    any_out = any_out || s[k] > band;
    any_in = any_in || s[k] < -band;
  }
  if (!any_out) return loop;
  if (!any_in) return {};
  std::vector<V3> out;
  const std::size_t m = loop.size();
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t l = (k + 1) % m;
    if (s[k] <= band) out.push_back(loop[k]);
    if ((s[k] < -band && s[l] > band) || (s[k] > band && s[l] < -band)) {
      const double t = s[k] / (s[k] - s[l]);
      out.push_back(loop[k] + t * (loop[l] - loop[k]));
    }
  }
  if (out.size() < 3) return {};
  return out;
}

void ConvexPolyhedron::add_face(const std::vector<int>& loop, int tag) {
  if (loop_start_.empty()) loop_start_.push_back(0);
  loops_.insert(loops_.end(), loop.begin(), loop.end());
  loop_start_.push_back(int(loops_.size()));
  tags_.push_back(tag);
}

void ConvexPolyhedron::set_faces(const std::vector<std::pair<std::vector<V3>, int>>& faces) {
  clear();
  std::vector<int> loop;
  for (const auto& [polygon, tag] : faces) {
    loop.clear();
    for (const V3& p : polygon) {
      int id = -1;
      for (std::size_t k = 0; k < vertices_.size() && id < 0; ++k)
        if (vertices_[k].x == p.x && vertices_[k].y == p.y && vertices_[k].z == p.z) id = int(k);
      if (id < 0) id = int(vertices_.size()), vertices_.push_back(p);
      loop.push_back(id);
    }
    if (loop.size() >= 3) add_face(loop, tag);
  }
  if (tags_.empty()) clear();
  vertices_.shrink_to_fit(), loops_.shrink_to_fit(), loop_start_.shrink_to_fit(), tags_.shrink_to_fit();
}

ConvexPolyhedron ConvexPolyhedron::box(V3 lo, V3 hi, const std::array<int, 6>& tags) {
  ConvexPolyhedron p;
  for (int k = 0; k < 8; ++k)
    p.vertices_.push_back({k & 1 ? hi.x : lo.x, k & 2 ? hi.y : lo.y, k & 4 ? hi.z : lo.z});
  // Vertex k has bits (x, y, z); each loop counter-clockwise seen from outside.
  const std::vector<int> loops[6] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                     {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  for (int f = 0; f < 6; ++f) p.add_face(loops[f], tags[f]);
  return p;
}

bool ConvexPolyhedron::clip(V3 n, double d, int tag) {
  if (empty()) return false;
  const Plane plane = unit_plane(n, d, vertices_);
  n = plane.n, d = plane.d;
  const double band = plane.band;
  std::vector<double> s(vertices_.size());
  std::vector<signed char> side(vertices_.size());  // -1 inside, 0 on, +1 outside
  bool any_out = false, any_in = false;
  for (std::size_t k = 0; k < vertices_.size(); ++k) {
    s[k] = dot(n, vertices_[k]) - d;
    side[k] = s[k] > band ? 1 : s[k] < -band ? -1 : 0;
    any_out = any_out || side[k] > 0;
    any_in = any_in || side[k] < 0;
  }
  if (!any_out) return false;
  if (!any_in) {  // nothing (or only a face or an edge) is left
    clear();
    return true;
  }
  // One new vertex per crossed edge, computed from the edge's ordered ends so that the two faces
  // that share the edge get the same point.
  std::map<std::pair<int, int>, int> crossing;
  auto crossing_vertex = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    const auto it = crossing.find(key);
    if (it != crossing.end()) return it->second;
    const int lo = key.first, hi = key.second;
    const double t = s[lo] / (s[lo] - s[hi]);
    vertices_.push_back(vertices_[lo] + t * (vertices_[hi] - vertices_[lo]));
    s.push_back(0), side.push_back(0);
    const int id = static_cast<int>(vertices_.size()) - 1;
    crossing.emplace(key, id);
    return id;
  };
  std::vector<std::vector<int>> kept;
  std::vector<int> kept_tags;
  for (std::size_t f = 0; f < n_faces(); ++f) {
    const Loop loop = face_loop(f);
    std::vector<int> out;
    const std::size_t m = loop.size();
    for (std::size_t k = 0; k < m; ++k) {
      const int a = loop[k], b = loop[(k + 1) % m];
      if (side[a] <= 0) out.push_back(a);
      if ((side[a] < 0 && side[b] > 0) || (side[a] > 0 && side[b] < 0))
        out.push_back(crossing_vertex(a, b));
    }
    if (out.size() >= 3) kept.push_back(std::move(out)), kept_tags.push_back(tags_[f]);
  }
  // The cut face: the crossings and the vertices on the plane, ordered counter-clockwise about
  // the outward normal n.
  std::vector<int> cap;
  for (std::size_t k = 0; k < vertices_.size(); ++k)
    if (side[k] == 0) cap.push_back(static_cast<int>(k));
  if (cap.size() >= 3) {
    V3 c{0, 0, 0};
    for (int k : cap) c = c + vertices_[k];
    c = (1.0 / cap.size()) * c;
    const V3 helper = std::fabs(n.x) < 0.9 ? V3{1, 0, 0} : V3{0, 1, 0};
    V3 u = cross(n, helper);
    u = (1 / std::sqrt(dot(u, u))) * u;
    const V3 w = cross(n, u);
    std::vector<std::pair<double, int>> by_angle;
    for (int k : cap) {
      const V3 r = vertices_[k] - c;
      by_angle.push_back({std::atan2(dot(r, w), dot(r, u)), k});
    }
    std::sort(by_angle.begin(), by_angle.end());
    std::vector<int> loop;
    for (const auto& [angle, k] : by_angle) loop.push_back(k);
    kept.push_back(std::move(loop)), kept_tags.push_back(tag);
  }
  // Drop the vertices cut away and number the rest again.
  std::vector<int> renumber(vertices_.size(), -1);
  std::vector<V3> vs;
  for (auto& loop : kept)
    for (int& k : loop) {
      if (renumber[k] < 0) renumber[k] = static_cast<int>(vs.size()), vs.push_back(vertices_[k]);
      k = renumber[k];
    }
  clear();
  vertices_ = std::move(vs);
  for (std::size_t f = 0; f < kept.size(); ++f) add_face(kept[f], kept_tags[f]);
  return true;
}

std::vector<V3> ConvexPolyhedron::face_polygon(std::size_t f) const {
  std::vector<V3> p;
  for (int k : face_loop(f)) p.push_back(vertices_[k]);
  return p;
}

ConvexPolyhedron::Moments ConvexPolyhedron::moments() const {
  Moments mo{0, {0, 0, 0}, {}};
  if (empty()) return mo;
  V3 r{0, 0, 0};
  for (const V3& v : vertices_) r = r + v;
  r = (1.0 / vertices_.size()) * r;
  // Tetrahedra (r, v0, v_k, v_k+1) over each face's fan.
  V3 c{0, 0, 0};
  Mat3 m{};
  for (std::size_t f = 0; f < n_faces(); ++f) {
    const Loop loop = face_loop(f);
    for (std::size_t k = 1; k + 1 < loop.size(); ++k) {
      const V3 p[4] = {{0, 0, 0}, vertices_[loop[0]] - r, vertices_[loop[k]] - r,
                       vertices_[loop[k + 1]] - r};
      const double vol = dot(p[1], cross(p[2], p[3])) / 6;
      mo.volume += vol;
      c = c + (vol / 4) * (p[1] + p[2] + p[3]);
      add_simplex_second(p, 4, vol, m);
    }
  }
  const V3 dc = (1 / mo.volume) * c;
  mo.centroid = r + dc;
  mo.second = about_centroid(m, mo.volume, dc);
  return mo;
}

double ConvexPolyhedron::volume() const { return moments().volume; }
V3 ConvexPolyhedron::centroid() const { return moments().centroid; }

Mat3 ConvexPolyhedron::inertia() const {
  const Moments mo = moments();
  const double trace = mo.second[0] + mo.second[4] + mo.second[8];
  Mat3 I{};
  for (int k = 0; k < 9; ++k) I[k] = -mo.second[k];
  for (int a = 0; a < 3; ++a) I[4 * a] += trace;
  return I;
}

double ConvexPolyhedron::radius_about(V3 p) const {
  double r2 = 0;
  for (const V3& v : vertices_) r2 = std::max(r2, dot(v - p, v - p));
  return std::sqrt(r2);
}

double ConvexPolyhedron::depth(V3 p) const {
  double d = 1e300;
  for (std::size_t f = 0; f < n_faces(); ++f) {
    const PolygonMoments pm = polygon_moments(face_polygon(f));
    if (pm.area > 0) d = std::min(d, dot(pm.normal, pm.centroid - p));
  }
  return empty() ? -1e300 : d;
}

bool ConvexPolyhedron::contains(V3 p, double tol) const { return !empty() && depth(p) >= -tol; }

}  // namespace blastfield::dem
