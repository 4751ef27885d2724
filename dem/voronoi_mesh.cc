#include "dem/voronoi_mesh.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>

#include "dem/voronoi.h"
#include "io/input_error.h"

namespace blastfield::dem {

namespace {

std::array<double, 3> to_array(V3 v) { return {v.x, v.y, v.z}; }
V3 to_v3(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

// Uniform in [-1, 1) from the 53 high bits of a 64-bit Mersenne twister: the same numbers on
// every platform (std::uniform_real_distribution is not specified that tightly).
double symmetric_unit(std::mt19937_64& rng) {
  return 2 * (static_cast<double>(rng() >> 11) * 0x1.0p-53) - 1;
}

}  // namespace

void equivalent_lp_axes(double area, const Mat3& second, std::array<double, 3>& a,
                        std::array<double, 3>& b) {
  Eigen::Matrix3d J;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) J(r, c) = 0.5 * (second[3 * r + c] + second[3 * c + r]);
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(J);
  // The two largest eigenvalues are in the plane (the third is zero, along the normal).
  for (int k = 0; k < 3; ++k) {
    a[k] = std::sqrt(std::max(0.0, eig.eigenvalues()(2)) / area) * eig.eigenvectors()(k, 2);
    b[k] = std::sqrt(std::max(0.0, eig.eigenvalues()(1)) / area) * eig.eigenvectors()(k, 1);
  }
}

BlockMesh voronoi_block_mesh(const BlockMesh& boxes, const DemConfig& config) {
  for (int side = 0; side < 6; ++side)
    if (config.sides[side] == SideType::periodic)
      throw io::InputError(std::string("Boundaries/") + side_names[side], "periodic",
                           "Voronoi blocks have no periodic sides",
                           "Use Blocks/Geometry = boxes, or another boundary type.");
  // Seeds: the box blocks' centres moved by up to jitter x their half sizes, then the charges'
  // blocks, unmoved.
  std::mt19937_64 rng(config.voronoi_seed);
  std::vector<V3> seeds;
  const std::size_t n_rock = boxes.centre.size();
  for (std::size_t k = 0; k < n_rock; ++k) {
    V3 s = to_v3(boxes.centre[k]);
    for (int d = 0; d < 3; ++d) (&s.x)[d] += config.voronoi_jitter * boxes.half[k][d] * symmetric_unit(rng);
    seeds.push_back(s);
  }
  for (const auto& cb : boxes.charge_blocks) seeds.push_back(to_v3(cb.centre));
  const V3 lo = to_v3(config.domain_min), hi = to_v3(config.domain_max);
  // Box side s is tagged -1 - s; cell j is tagged j.
  const auto container = ConvexPolyhedron::box(lo, hi, {-1, -2, -3, -4, -5, -6});
  const std::vector<ConvexPolyhedron> cells = voronoi_cells(seeds, container, 0);

  BlockMesh mesh;
  mesh.charge_volume.assign(config.charges.size(), 0.0);
  mesh.n_charge_blocks.assign(config.charges.size(), 0);
  mesh.charge_blocks = boxes.charge_blocks;
  double h_min = 1e300;
  for (std::size_t k = 0; k < n_rock; ++k) {
    if (cells[k].empty())
      throw io::InputError("Blocks/Voronoi jitter", std::to_string(config.voronoi_jitter),
                           "every seed must keep a cell", "Use a jitter below 0.5.");
    const V3 c = cells[k].centroid();
    const double h = std::cbrt(cells[k].volume());
    h_min = std::min(h_min, h);
    mesh.centre.push_back(to_array(c));
    mesh.half.push_back({h / 2, h / 2, h / 2});
    mesh.level.push_back(boxes.level[k]);
    mesh.shape.push_back(cells[k].shifted(c));
  }
  for (std::size_t k = n_rock; k < seeds.size(); ++k) {
    const int q = boxes.charge_blocks[k - n_rock].charge;
    mesh.charge_volume[q] += cells[k].volume();
    ++mesh.n_charge_blocks[q];
  }
  // Faces smaller than this are round-off slivers at nearly shared vertices: no contact.
  const double min_area = 1e-8 * h_min * h_min;
  auto charge_of = [&](int cell) {
    return cell >= int(n_rock) ? boxes.charge_blocks[cell - n_rock].charge : -1;
  };
  auto boundary_face = [&](int i, int side, const PolygonMoments& pm) {
    BoundaryFace bf{};
    bf.block = i;
    bf.side = side;
    bf.polygon = true;
    bf.area = pm.area;
    for (int d = 0; d < 3; ++d) {
      bf.centre[d] = (&pm.centroid.x)[d] - mesh.centre[i][d];
      bf.normal[d] = (&pm.normal.x)[d];
      bf.extent[d] = std::sqrt(3 * std::max(0.0, pm.second[4 * d]) / pm.area);
    }
    equivalent_lp_axes(pm.area, pm.second, bf.a, bf.b);
    mesh.boundary.push_back(bf);
  };
  auto contact_face = [&](int i, int j, const PolygonMoments& pm, double spacing) {
    BlockMesh::Face f{};
    f.i = i, f.j = j, f.axis = -1, f.sign = 0, f.spacing = spacing, f.area = pm.area;
    for (int d = 0; d < 3; ++d) {
      f.normal[d] = (&pm.normal.x)[d];
      f.ci[d] = (&pm.centroid.x)[d] - mesh.centre[i][d];
      f.cj[d] = j >= 0 ? (&pm.centroid.x)[d] - mesh.centre[j][d] : 0.0;
    }
    equivalent_lp_axes(pm.area, pm.second, f.a, f.b);
    return f;
  };
  for (const VoronoiFace& vf : shared_faces(cells, 0, min_area)) {
    const int qi = charge_of(vf.i), qj = charge_of(vf.j);
    if (qi >= 0 && qj >= 0) continue;  // inside a cavity
    if (qi >= 0 || qj >= 0) {          // the rock's face on a cavity, outward from the rock
      PolygonMoments pm = vf.moments;
      if (qj < 0) pm.normal = -1.0 * pm.normal;
      boundary_face(qi >= 0 ? vf.j : vf.i, cavity_side + std::max(qi, qj), pm);
      continue;
    }
    const V3 d = to_v3(mesh.centre[vf.j]) - to_v3(mesh.centre[vf.i]);
    const double spacing = dot(d, vf.moments.normal);
    if (!(spacing > 0))
      throw io::InputError("Blocks/Voronoi jitter", std::to_string(config.voronoi_jitter),
                           "two neighbouring cells' centroids lie on the wrong sides of their face",
                           "Use a smaller jitter.");
    mesh.faces.push_back(contact_face(vf.i, vf.j, vf.moments, spacing));
  }
  // The domain's sides: walls (fixed, coupled) and free or viscous faces.
  for (std::size_t i = 0; i < n_rock; ++i)
    for (std::size_t f = 0; f < cells[i].faces().size(); ++f) {
      const int tag = cells[i].faces()[f].tag;
      if (tag >= 0) continue;
      const int side = -1 - tag;
      const PolygonMoments pm = polygon_moments(cells[i].face_polygon(f));
      if (!(pm.area > min_area)) continue;
      const SideType type = config.sides[side];
      if (type == SideType::fixed || type == SideType::coupled) {
        const double spacing = dot(pm.centroid - to_v3(mesh.centre[i]), pm.normal);
        mesh.faces.push_back(contact_face(int(i), -1, pm, spacing));
        mesh.faces.back().tie = type == SideType::coupled;
      } else {
        boundary_face(int(i), side, pm);
      }
    }
  return mesh;
}

}  // namespace blastfield::dem
