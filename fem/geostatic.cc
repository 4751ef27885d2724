// Geostatic pre-stress of the far field: the static solve under gravity (and the loads of a
// coupled interface), the initial stress it gives, and the perturbation measure.
#include "fem/fem_model_impl.h"

namespace blastfield::fem {

// Static gravity load with the absorbing faces supported (box: rollers, fixed bottom).
void FemModel::Impl::solve_geostatic() {
  const unsigned n_owned = owned.n_elements();
  AffineConstraints<double> sc(relevant);
  DoFTools::make_hanging_node_constraints(dof, sc);
  for (const auto id : tria.get_boundary_ids()) {
    const BoundaryType bt = boundary_type(id);
    bool all = bt == BoundaryType::fixed, normal = false;
    if (cfg.mesh == MeshKind::box && id < 6) {  // (also with a hole: id 6 is free)
      if (bt == BoundaryType::roller) normal = true;
      if (bt == BoundaryType::absorbing) (id == 4 ? all : normal) = true;
    } else if (bt == BoundaryType::absorbing) {
      all = true;
    }
    if (all)
      VectorTools::interpolate_boundary_values(*mapping, dof, id, Functions::ZeroFunction<3>(3),
                                               sc);
    else if (normal) {
      ComponentMask mask(3, false);
      mask.set(id / 2, true);
      VectorTools::interpolate_boundary_values(*mapping, dof, id, Functions::ZeroFunction<3>(3),
                                               sc, mask);
    }
  }
  sc.close();
  PetscSolve ps;
  assemble_operator(sc, 0, 1, 0, ps.A);
  ps.x.reinit(owned, comm), ps.b.reinit(owned, comm);
  ps.init_preconditioner();
  // Gravity: f_i = int N_i rho g_z = m_i g_z (Gauss-Lobatto, the lumped mass) on z components.
  Vector fg(u);
  fg = 0;
  for (unsigned i = 0; i < n_owned; ++i)
    if (component[i] == 2 && free_dof[i] && !sc.is_constrained(owned.nth_index_in_set(i)))
      fg.local_element(i) = -cfg.gravity * mass.local_element(i);
  // The forces of a coupled interface at t = 0 (the DEM's geostatic joint forces on the hole).
  if (!cfg.ties.static_force.empty()) {
    std::vector<double> f0;
    for (const auto& f : cfg.ties.static_force) f0.insert(f0.end(), f.begin(), f.end());
    spread_from_ties(f0, tmp);
    for (unsigned i = 0; i < n_owned; ++i)
      if (!sc.is_constrained(owned.nth_index_in_set(i))) fg.local_element(i) += tmp.local_element(i);
    tmp = 0;
  }
  u0.reinit(u);
  u0 = 0;
  geo_iters = ps.solve(fg, u0, cfg.solver_tolerance, comm);
  sc.distribute(u0);
  if (!cfg.geostatic_start) return;
  // Constant loads: gravity where the static problem was free, the static support reactions
  // K u0 where the dynamic problem is free but the static one was supported.
  f_static.reinit(u);
  K.vmult(r, u0);
  for (unsigned i = 0; i < n_owned; ++i)
    f_static.local_element(i) = !free_dof[i]                                   ? 0.0
                                : sc.is_constrained(owned.nth_index_in_set(i)) ? r.local_element(i)
                                                                               : fg.local_element(i);
  u = u0;
  prestressed = true;
  r = 0;
}


std::vector<FemModel::StressSample> FemModel::initial_stress_samples() const {
  auto& m = *impl_;
  std::vector<StressSample> out;
  if (m.u0.size() == 0) return out;
  m.u0.update_ghost_values();
  FEValues<3> fv(*m.mapping, *m.fe, QGauss<3>(m.cfg.degree + 1),
                 update_gradients | update_quadrature_points);
  std::vector<std::vector<Tensor<1, 3>>> grads(fv.n_quadrature_points,
                                               std::vector<Tensor<1, 3>>(3));
  for (const auto& cell : m.dof.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    fv.get_function_gradients(m.u0, grads);
    const double l = m.cell_lambda[cell->active_cell_index()];
    const double mu = m.cell_mu[cell->active_cell_index()];
    for (unsigned q = 0; q < fv.n_quadrature_points; ++q) {
      double e[3][3];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) e[i][j] = 0.5 * (grads[q][i][j] + grads[q][j][i]);
      const double tr = e[0][0] + e[1][1] + e[2][2];
      StressSample s;
      const Point<3> x = fv.quadrature_point(q);
      s.position = {x[0], x[1], x[2]};
      s.stress = {2 * mu * e[0][0] + l * tr, 2 * mu * e[1][1] + l * tr, 2 * mu * e[2][2] + l * tr,
                  2 * mu * e[1][2],          2 * mu * e[0][2],          2 * mu * e[0][1]};
      out.push_back(s);
    }
  }
  m.u0.zero_out_ghost_values();
  return out;
}

std::array<double, 2> FemModel::max_velocity_and_perturbation() const {
  const auto& m = *impl_;
  double vmax = 0, wmax = 0;
  for (unsigned i = 0; i < m.owned.n_elements(); ++i) {
    vmax = std::max(vmax, std::abs(m.v.local_element(i)));
    wmax = std::max(wmax, std::abs(m.u.local_element(i) -
                                   (m.u0.size() ? m.u0.local_element(i) : 0.0)));
  }
  return {Utilities::MPI::max(vmax, m.comm), Utilities::MPI::max(wmax, m.comm)};
}


}  // namespace blastfield::fem
