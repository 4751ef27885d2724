// Point ties of the far field (a coupled interface, coupling/): the interpolation G from the
// nodes to fixed points on the mesh (the face shape functions of the cell that holds each
// point) and its transpose. Velocities go out through G, forces come back through G^T with
// the same shape values and the same constraint handling (distribute / distribute_local_to_
// global), so that the two maps are exact transposes and the tie's work is the same on both
// sides of the interface.
#include <deal.II/base/bounding_box.h>
#include <deal.II/numerics/rtree.h>

#include "fem/fem_model_impl.h"
#include "fem/exact_sums.h"

namespace blastfield::fem {

std::vector<std::optional<std::pair<Triangulation<3>::active_cell_iterator, Point<3>>>>
FemModel::Impl::locate(const std::vector<Point<3>>& points) const {
  // The cells this rank knows in an R-tree of their bounding boxes, so that each point costs a
  // few candidates. deal.II's search from a hint falls back to every cell for a point on
  // another rank's part: 5 minutes for the default scene's 3584 tie points on 2 ranks.
  using Cell = Triangulation<3>::active_cell_iterator;
  std::vector<Cell> known;
  std::vector<std::pair<BoundingBox<3>, unsigned>> boxes;
  for (const auto& cell : tria.active_cell_iterators()) {
    if (cell->is_artificial()) continue;
    auto corners = cell->bounding_box().get_boundary_points();
    // A margin of a tenth of the cell for the curved cells of a higher-order mapping.
    const double margin = 0.1 * corners.first.distance(corners.second);
    for (int d = 0; d < 3; ++d) corners.first[d] -= margin, corners.second[d] += margin;
    boxes.emplace_back(BoundingBox<3>(corners), unsigned(known.size()));
    known.push_back(cell);
  }
  const auto tree = pack_rtree(boxes);
  std::vector<std::optional<std::pair<Cell, Point<3>>>> found(points.size());
  std::vector<std::pair<BoundingBox<3>, unsigned>> hits;
  for (std::size_t k = 0; k < points.size(); ++k) {
    hits.clear();
    tree.query(boost::geometry::index::intersects(points[k]), std::back_inserter(hits));
    for (const auto& hit : hits) {
      const Cell& cell = known[hit.second];
      Point<3> ref;
      try {
        ref = mapping->transform_real_to_unit_cell(cell, points[k]);
      } catch (...) {
        continue;
      }
      // A box's vertices moved by up to vertex_grid / 2 onto their grid (adopt_box_mesh): a
      // point on a side given in the input may lie that far outside.
      const double tol = 1e-10 + vertex_grid / cell->minimum_vertex_distance();
      if (!GeometryInfo<3>::is_inside_unit_cell(ref, tol)) continue;
      if (!found[k] || cell->id() < found[k]->first->id()) found[k] = std::make_pair(cell, ref);
    }
  }
  return found;
}

void FemModel::Impl::set_up_ties() {
  const auto& pts = cfg.ties.position;
  ties.clear();
  tie_dofs.clear();
  if (pts.empty()) return;
  std::vector<Point<3>> points;
  for (const auto& p : pts) points.emplace_back(p[0], p[1], p[2]);
  const auto where = locate(points);
  const unsigned dpc = fe->n_dofs_per_cell();
  std::vector<int> claimed(pts.size(), 0);
  for (unsigned k = 0; k < pts.size(); ++k) {
    if (!where[k] || !where[k]->first->is_locally_owned()) continue;
    const auto& found = *where[k];
    claimed[k] = 1;
    Tie t;
    t.index = k;
    t.dofs.resize(dpc);
    const typename DoFHandler<3>::active_cell_iterator cell(&tria, found.first->level(),
                                                           found.first->index(), &dof);
    cell->get_dof_indices(t.dofs);
    const Point<3> ref = GeometryInfo<3>::project_to_unit_cell(found.second);
    FEValues<3> fv(*mapping, *fe, Quadrature<3>(std::vector<Point<3>>{ref}), update_values);
    fv.reinit(cell);
    const auto& part = *u.get_partitioner();
    for (unsigned i = 0; i < dpc; ++i) {
      const unsigned c = fe->system_to_component_index(i).first;
      const double shape = fv.shape_value_component(i, 0, c);  // N_i at the point
      if (shape == 0) continue;
      Tie::Entry e{c, part.global_to_local(t.dofs[i]), shape, {}};
      if (const auto* entries = constraints.get_constraint_entries(t.dofs[i]))
        for (const auto& [g2, w] : *entries) e.masters.emplace_back(part.global_to_local(g2), w);
      t.entries.push_back(std::move(e));
    }
    ties.push_back(std::move(t));
  }
  // Every point in exactly one cell of one rank.
  MPI_Allreduce(MPI_IN_PLACE, claimed.data(), int(claimed.size()), MPI_INT, MPI_SUM, comm);
  for (unsigned k = 0; k < pts.size(); ++k)
    if (claimed[k] != 1)
      throw io::InputError("Far field/Domain min", point_str(Point<3>(pts[k][0], pts[k][1], pts[k][2])),
                           "every interface point must lie on exactly one far-field cell (found on " +
                               std::to_string(claimed[k]) + ")",
                           "The DEM box must lie inside the far field's domain, its faces on "
                           "far-field faces.");
  tie_force.reinit(u);
  // The owned dofs a tie force can reach: its cell's, and those its constrained dofs hang on
  // (marked with positive flags, so nothing cancels).
  tie_force = 0;
  for (const auto& t : ties)
    for (const auto g : t.dofs) {
      tie_force(g) = 1;
      if (const auto* entries = constraints.get_constraint_entries(g))
        for (const auto& [g2, w] : *entries) tie_force(g2) = 1;
    }
  tie_force.compress(VectorOperation::add);
  for (unsigned i = 0; i < owned.n_elements(); ++i)
    if (tie_force.local_element(i) != 0) tie_dofs.push_back(i);
  tie_force = 0;
}

std::vector<double> FemModel::Impl::values_at_ties(Vector& x) const {
  std::vector<double> out(3 * cfg.ties.position.size(), 0.0);
  constraints.distribute(x);
  x.update_ghost_values();
  // (the dofs with N_i = 0 add nothing; the others are read by their local index)
  for (const auto& t : ties)
    for (const auto& e : t.entries) out[3 * t.index + e.component] += e.shape * x.local_element(e.local);
  x.zero_out_ghost_values();
  // Each point has one owner: the sum is the owner's value exactly.
  MPI_Allreduce(MPI_IN_PLACE, out.data(), int(out.size()), MPI_DOUBLE, MPI_SUM, comm);
  return out;
}

void FemModel::Impl::spread_from_ties(const std::vector<double>& f, Vector& y,
                                      bool zero_ties_only) const {
  // The owned entries a tie force reaches are tie_dofs; ghost entries are zero after a compress.
  if (zero_ties_only)
    for (const unsigned i : tie_dofs) y.local_element(i) = 0;
  else
    y = 0;
  // Summed exactly (exact_sums.h): f is the same on every rank, so is the grid from its largest
  // entry (a node gets at most a few tens of points' shares, |N| <= 1.25 for Q2).
  double largest = 0;
  for (const double x : f) largest = std::max(largest, std::abs(x));
  const double grid = largest > 0 ? exact_sum_grid(1.25 * largest, 5) : 1.0;
  // As distribute_local_to_global does it: a dof's share to the dof, or, if it is constrained,
  // weight x share to each master (the weights are short binary fractions: still exact).
  for (const auto& t : ties)
    for (const auto& e : t.entries) {
      const double share = on_grid(e.shape * f[3 * t.index + e.component], grid);
      if (e.masters.empty())
        y.local_element(e.local) += share;
      else
        for (const auto& [m, w] : e.masters) y.local_element(m) += share * w;
    }
  y.compress(VectorOperation::add);
}

void FemModel::Impl::add_tie_stiffness(Vector& x, Vector& y, double factor) const {
  if (cfg.ties.position.empty()) return;
  const auto ux = values_at_ties(x);
  std::vector<double> f(ux.size(), 0.0);
  for (std::size_t k = 0; k < cfg.ties.position.size(); ++k) {
    const auto& K = cfg.ties.stiffness[k];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) f[3 * k + a] += factor * K[3 * a + b] * ux[3 * k + b];
  }
  Vector g(y);
  spread_from_ties(f, g);
  y += g;
}

std::vector<double> FemModel::tie_velocities() const {
  return impl_->values_at_ties(impl_->v);
}

std::vector<double> FemModel::tie_displacements() const {
  auto& m = *impl_;
  if (!m.prestressed) return m.values_at_ties(m.u);
  m.tmp = m.u;
  m.tmp -= m.u0;
  auto out = m.values_at_ties(m.tmp);
  m.tmp = 0;
  return out;
}

void FemModel::set_tie_forces(const std::vector<double>& f) {
  auto& m = *impl_;
  // The forces at t = 0 belong to the far field's static state: in the constant loads of a
  // geostatic pre-stress, or (without one) in the static state the far field's perturbation
  // is measured from (linear elasticity: superposition). Either way the step sees f - f(0).
  std::vector<double> df = f;
  for (std::size_t k = 0; k < m.cfg.ties.static_force.size(); ++k)
      for (int c = 0; c < 3; ++c) df[3 * k + c] -= m.cfg.ties.static_force[k][c];
  m.spread_from_ties(df, m.tie_force, true);  // only the last forces' entries to clear
  m.has_tie_force = true;
}

double FemModel::tie_work() const {
  io::ExactSum w = impl_->tie_work;
  io::ExactSum::sum_over_ranks({&w}, impl_->comm);
  return w.value();
}

std::size_t FemModel::n_tie_points() const { return impl_->cfg.ties.position.size(); }

}  // namespace blastfield::fem
