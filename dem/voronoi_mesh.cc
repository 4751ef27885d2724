#include "dem/voronoi_mesh.h"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

#include "dem/voronoi.h"
#include "io/input_error.h"

namespace blastfield::dem {

namespace {

std::array<double, 3> to_array(V3 v) { return {v.x, v.y, v.z}; }
V3 to_v3(const std::array<double, 3>& a) { return {a[0], a[1], a[2]}; }

// Uniform in [-1, 1) from the 53 high bits of a 64-bit Mersenne twister: the same numbers on
// every platform (std::uniform_real_distribution is not specified that tightly).
// Candidates per seed of the best-candidate sampling; Lloyd's iterations of a split's children.
constexpr int kCandidates = 16;
constexpr int kLloyd = 4;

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

VoronoiMeshBuilder::VoronoiMeshBuilder(const BlockMesh& boxes, const DemConfig& config)
    : config_(config), rng_(config.voronoi_seed) {
  for (int side = 0; side < 6; ++side)
    if (config.sides[side] == SideType::periodic)
      throw io::InputError(std::string("Boundaries/") + side_names[side], "periodic",
                           "Voronoi blocks have no periodic sides",
                           "Use Blocks/Geometry = boxes, or another boundary type.");
  // Seeds: one in each box block, the best of kCandidates uniform points in the box shrunk to
  // the jitter (Mitchell's best candidate: the one farthest from the seeds already placed in
  // the blocks around), so that the cells have no lattice's rows and no slivers; the charges'
  // seeds are their blocks' centres, placed first.
  const std::size_t n_rock = boxes.centre.size();
  std::vector<std::vector<int>> around(n_rock);  // face neighbours, then their neighbours
  {
    std::vector<std::vector<int>> next_to(n_rock);
    for (const auto& f : boxes.faces)
      if (f.j >= 0) next_to[f.i].push_back(f.j), next_to[f.j].push_back(f.i);
    for (std::size_t k = 0; k < n_rock; ++k) {
      std::vector<int> ring = next_to[k];
      for (int j : next_to[k]) ring.insert(ring.end(), next_to[j].begin(), next_to[j].end());
      std::sort(ring.begin(), ring.end());
      ring.erase(std::unique(ring.begin(), ring.end()), ring.end());
      around[k] = std::move(ring);
    }
  }
  std::vector<V3> seeds(n_rock);
  std::vector<char> placed(n_rock, 0);
  std::vector<V3> charge_seeds;
  for (const auto& cb : boxes.charge_blocks) charge_seeds.push_back(to_v3(cb.centre));
  for (std::size_t k = 0; k < n_rock; ++k) {
    const V3 c = to_v3(boxes.centre[k]);
    double best = -1;
    for (int t = 0; t < kCandidates; ++t) {
      V3 p = c;
      for (int d = 0; d < 3; ++d)
        (&p.x)[d] += config.voronoi_jitter * boxes.half[k][d] * symmetric_unit(rng_);
      double nearest = 1e300;
      for (int j : around[k])
        if (placed[j] && j != int(k)) nearest = std::min(nearest, dot(seeds[j] - p, seeds[j] - p));
      for (const V3& q : charge_seeds)
        if (dot(q - c, q - c) < 16 * dot(to_v3(boxes.half[k]), to_v3(boxes.half[k])))
          nearest = std::min(nearest, dot(q - p, q - p));
      if (nearest > best) best = nearest, seeds[k] = p;
    }
    placed[k] = 1;
    cells_.push_back({{}, seeds[k], boxes.level[k], -1, -1});
  }
  for (const auto& cb : boxes.charge_blocks) {
    seeds.push_back(to_v3(cb.centre));
    cells_.push_back({{}, to_v3(cb.centre), 0, cb.charge, -1});
  }
  // Box side s is tagged -1 - s; cell j is tagged j.
  const auto container = ConvexPolyhedron::box(to_v3(config.domain_min), to_v3(config.domain_max),
                                               {-1, -2, -3, -4, -5, -6});
  std::vector<ConvexPolyhedron> shapes = voronoi_cells(seeds, container, 0);
  for (std::size_t k = 0; k < cells_.size(); ++k) {
    if (shapes[k].empty())
      throw io::InputError("Blocks/Voronoi jitter", std::to_string(config.voronoi_jitter),
                           "every seed must keep a cell", "Use a jitter below 0.5.");
    cells_[k].shape = std::move(shapes[k]);
  }
  number_blocks();
}

void VoronoiMeshBuilder::number_blocks() {
  block_cell_.clear();
  for (std::size_t k = 0; k < cells_.size(); ++k)
    if (cells_[k].charge < 0) block_cell_.push_back(int(k));
}

BlockMesh VoronoiMeshBuilder::mesh() const {
  const DemConfig& config = config_;
  BlockMesh mesh;
  mesh.charge_volume.assign(config.charges.size(), 0.0);
  mesh.n_charge_blocks.assign(config.charges.size(), 0);
  std::vector<int> cell_block(cells_.size(), -1);
  double h_min = 1e300;
  std::size_t n_faces = 0;  // an upper bound of the contacts, to reserve them
  for (std::size_t k = 0; k < cells_.size(); ++k) {
    const Cell& cell = cells_[k];
    for (std::size_t f = 0; f < cell.shape.n_faces(); ++f)
      n_faces += cell.shape.face_tag(f) < 0 || cell.shape.face_tag(f) > int(k);
    if (cell.charge >= 0) {
      mesh.charge_volume[cell.charge] += cell.shape.volume();
      ++mesh.n_charge_blocks[cell.charge];
      mesh.charge_blocks.push_back({to_array(cell.seed), {0, 0, 0}, cell.charge});
      continue;
    }
    const V3 c = cell.shape.centroid();
    const double volume = cell.shape.volume(), h = std::cbrt(volume);
    h_min = std::min(h_min, h);
    cell_block[k] = int(mesh.centre.size());
    mesh.centre.push_back(to_array(c));
    mesh.half.push_back({h / 2, h / 2, h / 2});
    mesh.level.push_back(cell.level);
    mesh.volume.push_back(volume);
    mesh.unit_inertia.push_back(cell.shape.inertia());
  }
  mesh.faces.reserve(n_faces);
  // Faces smaller than this are round-off slivers at nearly shared vertices: no contact.
  const double min_area = 1e-8 * h_min * h_min;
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
  for (int k = 0; k < int(cells_.size()); ++k) {
    const ConvexPolyhedron& shape = cells_[k].shape;
    for (std::size_t f = 0; f < shape.n_faces(); ++f) {
      const int tag = shape.face_tag(f);
      if (tag >= 0 && tag <= k) continue;  // made from the other cell, or not a joint
      const PolygonMoments pm = polygon_moments(shape.face_polygon(f));
      if (!(pm.area > min_area)) continue;
      const int bi = cell_block[k];
      if (tag < 0) {  // a side of the domain: walls (fixed, coupled), free or viscous faces
        if (bi < 0) continue;
        const int side = -1 - tag;
        const SideType type = config.sides[side];
        if (type == SideType::fixed || type == SideType::coupled) {
          const double spacing = dot(pm.centroid - to_v3(mesh.centre[bi]), pm.normal);
          mesh.faces.push_back(contact_face(bi, -1, pm, spacing));
          mesh.faces.back().tie = type == SideType::coupled;
        } else {
          boundary_face(bi, side, pm);
        }
        continue;
      }
      const int bj = cell_block[tag];
      if (bi < 0 && bj < 0) continue;  // inside a cavity
      if (bi < 0 || bj < 0) {          // the rock's face on a cavity, outward from the rock
        PolygonMoments rock = pm;
        if (bi < 0) rock.normal = -1.0 * rock.normal;
        boundary_face(bi >= 0 ? bi : bj, cavity_side + cells_[bi >= 0 ? tag : k].charge, rock);
        continue;
      }
      const double spacing = dot(to_v3(mesh.centre[bj]) - to_v3(mesh.centre[bi]), pm.normal);
      if (!(spacing > 0))
        throw io::InputError("Blocks/Voronoi jitter", std::to_string(config.voronoi_jitter),
                             "two neighbouring cells' centroids lie on the wrong sides of their "
                             "face",
                             "Use a smaller jitter.");
      mesh.faces.push_back(contact_face(bi, bj, pm, spacing));
    }
  }
  return mesh;
}

void VoronoiMeshBuilder::split(const std::vector<int>& blocks, std::vector<int>& origin,
                               std::vector<bool>& is_child) {
  const std::size_t n_old = cells_.size();
  for (std::size_t k = 0; k < n_old; ++k) cells_[k].origin_block = -1;
  for (std::size_t b = 0; b < block_cell_.size(); ++b) cells_[block_cell_[b]].origin_block = int(b);
  std::vector<char> splits(n_old, 0);
  for (int b : blocks) splits[block_cell_.at(std::size_t(b))] = 1;
  // Each split cell's children, in its place in the cell order; they tag each other with
  // kNewTag - their new index until every tag is renumbered below (old tags are old indices).
  constexpr int kNewTag = -1000;
  std::vector<Cell> next;
  std::vector<int> first_new(n_old, -1), n_new(n_old, 0);
  std::vector<std::vector<V3>> kid_seeds(n_old);
  for (std::size_t k = 0; k < n_old; ++k) {
    const Cell& cell = cells_[k];
    first_new[k] = int(next.size());
    if (splits[k]) {
      // 8 seeds by best candidate inside the cell: each the farthest of kCandidates uniform
      // points from the seeds before it and (twice) from the cell's faces, the distance that
      // the mirror image of a seed across a face would have.
      V3 lo = cell.shape.vertices()[0], hi = lo;
      for (const V3& v : cell.shape.vertices())
        for (int d = 0; d < 3; ++d)
          (&lo.x)[d] = std::min((&lo.x)[d], (&v.x)[d]), (&hi.x)[d] = std::max((&hi.x)[d], (&v.x)[d]);
      std::vector<V3> seeds;
      for (int child = 0; child < 8; ++child) {
        double best = -1;
        V3 chosen{0, 0, 0};
        for (int t = 0, tries = 0; t < kCandidates && tries < 100 * kCandidates; ++tries) {
          V3 p;
          for (int d = 0; d < 3; ++d)
            (&p.x)[d] = 0.5 * ((&lo.x)[d] + (&hi.x)[d]) +
                        0.5 * ((&hi.x)[d] - (&lo.x)[d]) * symmetric_unit(rng_);
          const double inside = cell.shape.depth(p);
          if (!(inside > 0)) continue;
          ++t;
          double nearest = 4 * inside * inside;
          for (const V3& q : seeds) nearest = std::min(nearest, dot(q - p, q - p));
          if (nearest > best) best = nearest, chosen = p;
        }
        if (best > 0) seeds.push_back(chosen);
      }
      // Lloyd's iterations: each seed to its cell's centroid, so that the children come out of
      // nearly one size (a small child would set a shorter critical step for the whole run,
      // and every change of the step costs the leapfrog's ledger a little).
      constexpr int kSibling = std::numeric_limits<int>::min();
      for (int iteration = 0; iteration < kLloyd && seeds.size() >= 2; ++iteration) {
        const auto trial = voronoi_cells(seeds, cell.shape, kSibling);
        for (std::size_t j = 0; j < seeds.size(); ++j)
          if (!trial[j].empty()) seeds[j] = trial[j].centroid();
      }
      if (seeds.size() >= 2) {
        // Siblings tag each other kSibling + j here (far below every other tag).
        const auto kids = voronoi_cells(seeds, cell.shape, kSibling);
        bool all = true;
        for (const auto& kid : kids) all = all && !kid.empty();
        if (all) {
          for (std::size_t j = 0; j < kids.size(); ++j) {
            std::vector<std::pair<std::vector<V3>, int>> faces;
            for (std::size_t f = 0; f < kids[j].n_faces(); ++f) {
              int tag = kids[j].face_tag(f);
              if (tag < kSibling + 8) tag = kNewTag - (first_new[k] + (tag - kSibling));
              faces.push_back({kids[j].face_polygon(f), tag});
            }
            ConvexPolyhedron shape;
            shape.set_faces(faces);
            next.push_back({std::move(shape), seeds[j], cell.level + 1, -1, cell.origin_block});
          }
          n_new[k] = int(kids.size());
          kid_seeds[k] = seeds;
          continue;
        }
      }
      splits[k] = 0;  // too thin a cell for two seeds: it stays whole
    }
    next.push_back(std::move(cells_[k]));  // not read again: moved, not copied
    n_new[k] = 1;
  }
  // Every face tagged with an old cell: renumbered, or cut into the pieces of its children.
  // A cell with no split neighbour keeps its geometry and only takes the new numbers.
  auto renumbered = [&](int tag) {
    return tag <= kNewTag ? kNewTag - tag : tag < 0 ? tag : first_new[tag];
  };
  for (Cell& cell : next) {
    bool beside_split = false;
    for (std::size_t f = 0; f < cell.shape.n_faces(); ++f) {
      const int tag = cell.shape.face_tag(f);
      beside_split = beside_split || (tag >= 0 && splits[tag]);
    }
    if (!beside_split) {
      for (std::size_t f = 0; f < cell.shape.n_faces(); ++f)
        cell.shape.set_face_tag(f, renumbered(cell.shape.face_tag(f)));
      continue;
    }
    std::vector<std::pair<std::vector<V3>, int>> faces;
    for (std::size_t f = 0; f < cell.shape.n_faces(); ++f) {
      const int tag = cell.shape.face_tag(f);
      std::vector<V3> polygon = cell.shape.face_polygon(f);
      if (tag < 0 || !splits[tag]) {
        faces.push_back({polygon, renumbered(tag)});
      } else {
        // The part of the face nearest each child's seed.
        const auto& s = kid_seeds[tag];
        for (std::size_t a = 0; a < s.size(); ++a) {
          std::vector<V3> piece = polygon;
          for (std::size_t b = 0; b < s.size() && !piece.empty(); ++b)
            if (b != a) piece = clip_polygon(piece, s[b] - s[a], 0.5 * (dot(s[b], s[b]) - dot(s[a], s[a])));
          if (!piece.empty()) faces.push_back({piece, first_new[tag] + int(a)});
        }
      }
    }
    cell.shape.set_faces(faces);
  }
  cells_ = std::move(next);
  origin.clear(), is_child.clear();
  for (std::size_t k = 0; k < n_old; ++k) {
    if (cells_[first_new[k]].charge >= 0) continue;
    for (int j = 0; j < n_new[k]; ++j) {
      origin.push_back(cells_[first_new[k] + j].origin_block);
      is_child.push_back(splits[k] != 0);
    }
  }
  number_blocks();
}

}  // namespace blastfield::dem
