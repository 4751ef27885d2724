#include "dem/block_mesh.h"

#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/tria.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>

#include "io/input_error.h"

namespace blastfield::dem {

namespace {

using dealii::Point;

struct Box {
  std::array<double, 3> lo, hi;
};

template <typename CellOrFace>
Box bounding_box(const CellOrFace& obj, unsigned n_vertices) {
  Box b{{1e300, 1e300, 1e300}, {-1e300, -1e300, -1e300}};
  for (unsigned v = 0; v < n_vertices; ++v) {
    const Point<3> p = obj->vertex(v);
    for (int d = 0; d < 3; ++d) b.lo[d] = std::min(b.lo[d], p[d]), b.hi[d] = std::max(b.hi[d], p[d]);
  }
  return b;
}

// Contact region on the plane normal to `axis`, given as the face's bounding box.
BlockMesh::Face make_face(int i, int j, int axis, double sign, const Box& region,
                          const std::array<double, 3>& xi, const std::array<double, 3>& xj,
                          double spacing) {
  BlockMesh::Face f{};
  f.i = i, f.j = j, f.axis = axis, f.sign = sign, f.spacing = spacing;
  f.normal = {0, 0, 0};
  f.normal[axis] = sign;
  const int t1 = (axis + 1) % 3, t2 = (axis + 2) % 3;
  std::array<double, 3> centre;
  for (int d = 0; d < 3; ++d) centre[d] = 0.5 * (region.lo[d] + region.hi[d]);
  const double e1 = 0.5 * (region.hi[t1] - region.lo[t1]);
  const double e2 = 0.5 * (region.hi[t2] - region.lo[t2]);
  f.a = {0, 0, 0}, f.b = {0, 0, 0};
  f.a[t1] = 0.5 * e1;
  f.b[t2] = 0.5 * e2;
  f.area = 4 * e1 * e2;
  for (int d = 0; d < 3; ++d) {
    f.ci[d] = centre[d] - xi[d];
    f.cj[d] = j >= 0 ? centre[d] - xj[d] : 0;
  }
  return f;
}

// Distance from p to a refinement zone's core (a point, or a segment).
double distance_to_zone(const Point<3>& p, const Refinement::Zone& z) {
  const Point<3> a(z.centre[0], z.centre[1], z.centre[2]);
  if (z.shape == Refinement::Shape::sphere) return p.distance(a);
  const Point<3> b(z.end[0], z.end[1], z.end[2]);
  const dealii::Tensor<1, 3> ab = b - a;
  const double len2 = ab.norm_square();
  const double s = len2 > 0 ? std::clamp((p - a) * ab / len2, 0.0, 1.0) : 0.0;
  return p.distance(a + s * ab);
}

// Level l splits every block that reaches within radii[l-1] of any zone (eq. 4-5: 8 similar
// children). deal.II keeps neighbours within one level across faces (the paper's rule of no
// skipped levels), splitting extra blocks where needed.
void refine_around_charges(dealii::Triangulation<3>& tria, const Refinement& r) {
  if (r.zones.empty()) return;
  for (std::size_t level = 1; level <= r.radii.size(); ++level) {
    bool any = false;
    for (const auto& cell : tria.active_cell_iterators()) {
      if (cell->level() >= int(level)) continue;
      const double reach = 0.5 * cell->diameter();
      double distance = 1e300;
      for (const auto& z : r.zones) distance = std::min(distance, distance_to_zone(cell->center(), z));
      if (distance - reach < r.radii[level - 1]) {
        cell->set_refine_flag();
        any = true;
      }
    }
    if (!any) break;
    tria.execute_coarsening_and_refinement();
  }
}

// One charge's blocks: the finest active cells containing the charge point (8 at a vertex),
// or, for a column charge, the finest cells the segment passes through.
std::vector<bool> charge_cells(const dealii::Triangulation<3>& tria, const Charge& q) {
  std::vector<bool> removed(tria.n_active_cells(), false);
  const Point<3> a(q.position[0], q.position[1], q.position[2]);
  const Point<3> e = q.column ? Point<3>(q.end[0], q.end[1], q.end[2]) : a;
  const dealii::Tensor<1, 3> ae = e - a;
  const double len2 = ae.norm_square();
  // the point of the charge (segment) nearest to c
  auto nearest = [&](const Point<3>& c) {
    const double t = len2 > 0 ? std::clamp((c - a) * ae / len2, 0.0, 1.0) : 0.0;
    return a + t * ae;
  };
  // A point charge: the cells that hold its point (8 at a vertex). A column: those the segment
  // passes through over some length (not those its end points only touch on a face).
  auto touches = [&](const auto& cell) {
    const Box b = bounding_box(cell, 8);
    const double tol = 1e-9 * cell->diameter();
    if (!q.column) {
      for (int d = 0; d < 3; ++d)
        if (a[d] < b.lo[d] - tol || a[d] > b.hi[d] + tol) return false;
      return true;
    }
    double t0 = 0, t1 = 1;  // the part of the segment inside the (slightly grown) box
    for (int d = 0; d < 3; ++d) {
      const double lo = b.lo[d] - tol, hi = b.hi[d] + tol;
      if (std::abs(ae[d]) < 1e-300) {
        if (a[d] < lo || a[d] > hi) return false;
        continue;
      }
      double ta = (lo - a[d]) / ae[d], tb = (hi - a[d]) / ae[d];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta), t1 = std::min(t1, tb);
    }
    return (t1 - t0) * std::sqrt(len2) > 1e3 * tol;
  };
  int finest = -1;
  for (const auto& cell : tria.active_cell_iterators())
    if (touches(cell)) finest = std::max(finest, cell->level());
  double volume = 0;
  for (const auto& cell : tria.active_cell_iterators())
    if (cell->level() == finest && touches(cell)) {
      removed[cell->active_cell_index()] = true;
      volume += cell->measure();
    }
  if (!q.sized_to_charge) return removed;
  // Grow the cavity to the charge's own volume: add the cells nearest the charge (point or
  // segment), a whole shell of equally distant cells at a time so that the cavity keeps the
  // mesh's symmetry, while a shell brings the volume closer to the charge's.
  const double target = q.explosive.mass / q.explosive.density;
  std::vector<std::pair<double, unsigned>> by_distance;
  for (const auto& cell : tria.active_cell_iterators()) {
    if (removed[cell->active_cell_index()]) continue;
    const Point<3> c = cell->center();
    by_distance.emplace_back(c.distance(nearest(c)), cell->active_cell_index());
  }
  std::sort(by_distance.begin(), by_distance.end());
  std::vector<double> measure(tria.n_active_cells());
  for (const auto& cell : tria.active_cell_iterators())
    measure[cell->active_cell_index()] = cell->measure();
  for (std::size_t k = 0; k < by_distance.size();) {
    std::size_t end = k;
    double shell = 0;
    while (end < by_distance.size() &&
           by_distance[end].first <= by_distance[k].first * (1 + 1e-9) + 1e-12)
      shell += measure[by_distance[end++].second];
    if (volume + 0.5 * shell > target) break;
    for (; k < end; ++k) removed[by_distance[k].second] = true;
    volume += shell;
  }
  return removed;
}

// The parameter that places the charges, for messages (the Charge section's own charge is
// called 'charge'; the holes of a holes file have their names).
std::string charges_parameter(const DemConfig& config) {
  return config.charges.size() == 1 && config.charges[0].name == "charge" ? "Charge/Position"
                                                                           : "Charge/Holes file";
}

}  // namespace

namespace {
// Charge k's cells carry material id 1 + k (their children inherit it if they are ever split);
// the rock's blocks carry 0.
constexpr dealii::types::material_id rock_material = 0;

// Copies the blocks and their contacts out of the triangulation.
BlockMesh extract(const dealii::Triangulation<3>& tria, const DemConfig& config);
}  // namespace

struct BlockMeshBuilder::Impl {
  DemConfig config;
  dealii::Triangulation<3> tria;
  BlockMesh mesh;
};

BlockMeshBuilder::BlockMeshBuilder(const DemConfig& config) : impl_(std::make_unique<Impl>()) {
  auto& m = *impl_;
  m.config = config;
  const std::vector<unsigned> reps(config.subdivisions.begin(), config.subdivisions.end());
  const Point<3> lo(config.domain_min[0], config.domain_min[1], config.domain_min[2]);
  const Point<3> hi(config.domain_max[0], config.domain_max[1], config.domain_max[2]);
  dealii::GridGenerator::subdivided_hyper_rectangle(m.tria, reps, lo, hi, /*colorize=*/true);
  // colorize also numbers the cells by the octant (about the origin) of their centre; material
  // ids 1 + k mark the charges' cells here, so every block starts as 0.
  for (const auto& cell : m.tria.active_cell_iterators()) cell->set_material_id(0);
  refine_around_charges(m.tria, config.refinement);
  for (std::size_t k = 0; k < config.charges.size(); ++k) {
    const std::vector<bool> removed = charge_cells(m.tria, config.charges[k]);
    for (const auto& cell : m.tria.active_cell_iterators()) {
      if (!removed[cell->active_cell_index()]) continue;
      if (cell->material_id() != rock_material)
        throw io::InputError(charges_parameter(config), config.charges[k].name,
                             "charges '" + config.charges[cell->material_id() - 1].name +
                                 "' and '" + config.charges[k].name +
                                 "' would take the same blocks",
                             "Move them further apart, or refine more around them "
                             "(Refinement/Radii) so that each has its own blocks.");
      cell->set_material_id(dealii::types::material_id(1 + k));
    }
  }
  m.mesh = extract(m.tria, config);
}

BlockMeshBuilder::~BlockMeshBuilder() = default;

const BlockMesh& BlockMeshBuilder::mesh() const { return impl_->mesh; }

void BlockMeshBuilder::split(const std::vector<int>& blocks, std::vector<int>& origin,
                             std::vector<bool>& is_child) {
  auto& m = *impl_;
  // Remember each active cell's block (user index = block + 1; 0 for the charge's cells).
  m.tria.clear_user_data();
  std::vector<bool> flagged(m.mesh.centre.size(), false);
  for (int b : blocks) flagged.at(std::size_t(b)) = true;
  int next = 0;
  for (const auto& cell : m.tria.active_cell_iterators()) {
    if (cell->material_id() != rock_material) continue;
    const int b = next++;
    cell->set_user_index(unsigned(b + 1));
    if (flagged[std::size_t(b)]) cell->set_refine_flag();
  }
  // deal.II splits more blocks where the rule of one level across faces needs it.
  m.tria.execute_coarsening_and_refinement();
  origin.clear();
  is_child.clear();
  for (const auto& cell : m.tria.active_cell_iterators()) {
    if (cell->material_id() != rock_material) continue;
    if (cell->user_index() > 0) {
      origin.push_back(int(cell->user_index()) - 1);
      is_child.push_back(false);
    } else {
      origin.push_back(int(cell->parent()->user_index()) - 1);
      is_child.push_back(true);
    }
  }
  m.tria.clear_user_data();
  m.mesh = extract(m.tria, m.config);
}

BlockMesh build_block_mesh(const DemConfig& config) { return BlockMeshBuilder(config).mesh(); }

namespace {

BlockMesh extract(const dealii::Triangulation<3>& tria, const DemConfig& config) {
  // Block numbers: active cells in deal.II order, without the charges' cells.
  std::vector<bool> removed(tria.n_active_cells(), false);
  for (const auto& cell : tria.active_cell_iterators())
    removed[cell->active_cell_index()] = cell->material_id() != rock_material;
  std::vector<int> block(tria.n_active_cells(), -1);
  BlockMesh mesh;
  mesh.charge_volume.assign(config.charges.size(), 0.0);
  mesh.n_charge_blocks.assign(config.charges.size(), 0);
  for (const auto& cell : tria.active_cell_iterators()) {
    const auto idx = cell->active_cell_index();
    const Box b = bounding_box(cell, 8);
    std::array<double, 3> centre, half;
    for (int d = 0; d < 3; ++d) {
      centre[d] = 0.5 * (b.lo[d] + b.hi[d]);
      half[d] = 0.5 * (b.hi[d] - b.lo[d]);
    }
    if (removed[idx]) {
      const std::size_t k = cell->material_id() - 1;
      mesh.charge_volume[k] += 8 * half[0] * half[1] * half[2];
      ++mesh.n_charge_blocks[k];
      mesh.charge_blocks.push_back({centre, half, int(k)});
      continue;
    }
    block[idx] = int(mesh.centre.size());
    mesh.centre.push_back(centre);
    mesh.half.push_back(half);
    mesh.level.push_back(cell->level());
  }
  for (std::size_t k = 0; k < config.charges.size(); ++k)
    if (mesh.n_charge_blocks[k] == 0)
      throw io::InputError(charges_parameter(config), config.charges[k].name,
                           "no block contains the charge", "Move it inside the block domain.");

  // Periodic partners: faces on side 2d+1 keyed by their tangential centre.
  std::map<std::array<long long, 3>, int> periodic_max[3];
  auto key = [&](const Box& fb, int axis) {
    std::array<long long, 3> k{0, 0, 0};
    const double scale = 1e6 / std::max({config.domain_max[0] - config.domain_min[0],
                                         config.domain_max[1] - config.domain_min[1],
                                         config.domain_max[2] - config.domain_min[2]});
    for (int d = 0; d < 3; ++d)
      if (d != axis) k[d] = std::llround(0.5 * (fb.lo[d] + fb.hi[d]) * scale);
    return k;
  };
  // A face of block i on the domain boundary or on the charge cavity.
  auto boundary_face = [&](int i, int side, int axis, double sign, const Box& fb) {
    BoundaryFace bf{};
    bf.block = i;
    bf.side = side;
    for (int d = 0; d < 3; ++d) {
      bf.centre[d] = 0.5 * (fb.lo[d] + fb.hi[d]) - mesh.centre[i][d];
      bf.normal[d] = d == axis ? sign : 0;
      bf.extent[d] = d == axis ? 0 : 0.5 * (fb.hi[d] - fb.lo[d]);
    }
    bf.area = 4 * bf.extent[(axis + 1) % 3] * bf.extent[(axis + 2) % 3];
    mesh.boundary.push_back(bf);
  };

  for (const auto& cell : tria.active_cell_iterators()) {
    const int i = block[cell->active_cell_index()];
    if (i < 0) continue;  // the charge's cells: their neighbours see the cavity
    for (unsigned f = 0; f < 6; ++f) {
      const int axis = int(f / 2);
      const double sign = (f % 2) ? 1.0 : -1.0;
      const auto face = cell->face(f);
      const Box fb = bounding_box(face, 4);
      if (cell->at_boundary(f)) {
        const int side = int(face->boundary_id());
        const SideType type = config.sides[side];
        if (type == SideType::fixed || type == SideType::coupled) {
          mesh.faces.push_back(make_face(i, -1, axis, sign, fb, mesh.centre[i], mesh.centre[i],
                                         mesh.half[i][axis]));
          mesh.faces.back().tie = type == SideType::coupled;
        }
        else if (type == SideType::periodic && side % 2)
          periodic_max[axis][key(fb, axis)] = i;
        else if (type != SideType::periodic)
          boundary_face(i, side, axis, sign, fb);
        continue;
      }
      const auto nb = cell->neighbor(f);
      if (nb->has_children()) {
        // A big face touching four small faces: one contact per small face (paper fig. 3, 4).
        for (unsigned sf = 0; sf < face->n_children(); ++sf) {
          const int j = block[cell->neighbor_child_on_subface(f, sf)->active_cell_index()];
          const Box cb = bounding_box(face->child(sf), 4);
          if (j < 0) {
            const auto child = cell->neighbor_child_on_subface(f, sf);
            boundary_face(i, cavity_side + int(child->material_id()) - 1, axis, sign, cb);
            continue;
          }
          mesh.faces.push_back(make_face(i, j, axis, sign, cb, mesh.centre[i], mesh.centre[j],
                                         mesh.half[i][axis] + mesh.half[j][axis]));
        }
        continue;
      }
      const int j = block[nb->active_cell_index()];
      if (j < 0) {
        // the whole face sees the cavity
        boundary_face(i, cavity_side + int(nb->material_id()) - 1, axis, sign, fb);
      } else if (nb->level() == cell->level() && j > i) {
        mesh.faces.push_back(make_face(i, j, axis, sign, fb, mesh.centre[i], mesh.centre[j],
                                       mesh.half[i][axis] + mesh.half[j][axis]));
      }
      // A coarser neighbour: the contact is made from its side.
    }
  }

  for (const auto& cell : tria.active_cell_iterators()) {
    const int j = block[cell->active_cell_index()];
    if (j < 0) continue;
    for (unsigned f = 0; f < 6; f += 2) {
      if (!cell->at_boundary(f)) continue;
      const int side = int(cell->face(f)->boundary_id());
      if (config.sides[side] != SideType::periodic) continue;
      const int axis = side / 2;
      const Box fb = bounding_box(cell->face(f), 4);
      const auto it = periodic_max[axis].find(key(fb, axis));
      if (it == periodic_max[axis].end())
        throw io::InputError(std::string("Boundaries/") + side_names[side], "periodic",
                             "periodic sides need matching blocks on both sides",
                             "Use the same block layout on opposite sides.");
      const int i = it->second;
      // i is on the max side (outward +axis); the region is i's face, j's face is across.
      BlockMesh::Face face = make_face(i, j, axis, 1.0, fb, mesh.centre[j], mesh.centre[j],
                                       mesh.half[i][axis] + mesh.half[j][axis]);
      face.cj = face.ci;  // j's face centre relative to j
      face.ci = {0, 0, 0};
      face.ci[axis] = mesh.half[i][axis];
      for (int d = 0; d < 3; ++d)
        if (d != axis) face.ci[d] = face.cj[d] + mesh.centre[j][d] - mesh.centre[i][d];
      mesh.faces.push_back(face);
    }
  }
  return mesh;
}

}  // namespace

}  // namespace blastfield::dem
