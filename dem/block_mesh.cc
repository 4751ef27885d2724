#include "dem/block_mesh.h"

#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/tria.h>

#include <cmath>
#include <map>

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

}  // namespace

BlockMesh build_block_mesh(const DemConfig& config) {
  dealii::Triangulation<3> tria;
  const std::vector<unsigned> reps(config.subdivisions.begin(), config.subdivisions.end());
  const Point<3> lo(config.domain_min[0], config.domain_min[1], config.domain_min[2]);
  const Point<3> hi(config.domain_max[0], config.domain_max[1], config.domain_max[2]);
  dealii::GridGenerator::subdivided_hyper_rectangle(tria, reps, lo, hi, /*colorize=*/true);

  BlockMesh mesh;
  const std::size_t n = tria.n_active_cells();
  mesh.centre.resize(n);
  mesh.half.resize(n);
  mesh.level.resize(n);
  for (const auto& cell : tria.active_cell_iterators()) {
    const auto idx = cell->active_cell_index();
    const Box b = bounding_box(cell, 8);
    for (int d = 0; d < 3; ++d) {
      mesh.centre[idx][d] = 0.5 * (b.lo[d] + b.hi[d]);
      mesh.half[idx][d] = 0.5 * (b.hi[d] - b.lo[d]);
    }
    mesh.level[idx] = cell->level();
  }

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

  for (const auto& cell : tria.active_cell_iterators()) {
    const int i = int(cell->active_cell_index());
    for (unsigned f = 0; f < 6; ++f) {
      const int axis = int(f / 2);
      const double sign = (f % 2) ? 1.0 : -1.0;
      const auto face = cell->face(f);
      const Box fb = bounding_box(face, 4);
      if (cell->at_boundary(f)) {
        const int side = int(face->boundary_id());
        const SideType type = config.sides[side];
        if (type == SideType::fixed) {
          mesh.faces.push_back(make_face(i, -1, axis, sign, fb, mesh.centre[i], mesh.centre[i],
                                         mesh.half[i][axis]));
        } else if (type == SideType::periodic) {
          if (side % 2) periodic_max[axis][key(fb, axis)] = i;
        } else {
          BoundaryFace bf{};
          bf.block = i;
          bf.side = side;
          for (int d = 0; d < 3; ++d) {
            bf.centre[d] = 0.5 * (fb.lo[d] + fb.hi[d]) - mesh.centre[i][d];
            bf.normal[d] = d == axis ? sign : 0;
            bf.extent[d] = 0.5 * (fb.hi[d] - fb.lo[d]);
          }
          bf.area = 4 * bf.extent[(axis + 1) % 3] * bf.extent[(axis + 2) % 3];
          mesh.boundary.push_back(bf);
        }
        continue;
      }
      const auto nb = cell->neighbor(f);
      if (nb->has_children()) {
        // A big face touching four small faces: one contact per small face (paper fig. 3, 4).
        for (unsigned sf = 0; sf < face->n_children(); ++sf) {
          const auto child = cell->neighbor_child_on_subface(f, sf);
          const int j = int(child->active_cell_index());
          const Box cb = bounding_box(face->child(sf), 4);
          mesh.faces.push_back(make_face(i, j, axis, sign, cb, mesh.centre[i], mesh.centre[j],
                                         mesh.half[i][axis] + mesh.half[j][axis]));
        }
      } else if (nb->level() == cell->level() && int(nb->active_cell_index()) > i) {
        const int j = int(nb->active_cell_index());
        mesh.faces.push_back(make_face(i, j, axis, sign, fb, mesh.centre[i], mesh.centre[j],
                                       mesh.half[i][axis] + mesh.half[j][axis]));
      }
      // A coarser neighbour: the contact is made from its side.
    }
  }

  for (const auto& cell : tria.active_cell_iterators()) {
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
      const int i = it->second, j = int(cell->active_cell_index());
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

}  // namespace blastfield::dem
