#include "fem/fem_model_impl.h"

#include "fem/exact_sums.h"
#include "fem/graded_mesh.h"

namespace blastfield::fem {

std::string point_str(const Point<3>& p) {
  std::ostringstream s;
  s << "(" << p[0] << ", " << p[1] << ", " << p[2] << ")";
  return s.str();
}

// Every vertex of a box mesh onto box_vertex_grid (graded_mesh.h), then into tria.
void FemModel::Impl::adopt_box_mesh(Triangulation<3>& serial) {
  double largest = 0;
  for (const auto& cell : serial.active_cell_iterators()) largest = std::max(largest, cell->diameter());
  vertex_grid = box_vertex_grid(largest);
  // (A vertex shared by several cells is met several times: on_grid leaves it where it is.)
  for (const auto& cell : serial.active_cell_iterators())
    for (const unsigned v : cell->vertex_indices()) {
      Point<3>& x = cell->vertex(v);
      for (int d = 0; d < 3; ++d) x[d] = on_grid(x[d], vertex_grid);
    }
  tria.copy_triangulation(serial);
}

void FemModel::Impl::make_mesh_with_hole() {
  std::vector<std::vector<double>> spacing(3);
  std::array<std::size_t, 3> first{}, last{};  // the hole's cell range per axis
  for (int d = 0; d < 3; ++d) spacing[d] = hole_axis_spacing(cfg, d, first[d], last[d]);
  Table<3, types::material_id> ids(spacing[0].size(), spacing[1].size(), spacing[2].size());
  for (unsigned i = 0; i < spacing[0].size(); ++i)
    for (unsigned j = 0; j < spacing[1].size(); ++j)
      for (unsigned k = 0; k < spacing[2].size(); ++k) {
        const bool inside = i >= first[0] && i < last[0] && j >= first[1] && j < last[1] &&
                            k >= first[2] && k < last[2];
        ids[i][j][k] = inside ? numbers::invalid_material_id : 0;
      }
  Triangulation<3> serial;
  GridGenerator::subdivided_hyper_rectangle(
      serial, spacing, Point<3>(cfg.domain_min[0], cfg.domain_min[1], cfg.domain_min[2]), ids);
  // Outer sides 0..5 as for a box, the hole's faces hole_boundary_id.
  for (const auto& cell : serial.active_cell_iterators())
    for (unsigned f = 0; f < GeometryInfo<3>::faces_per_cell; ++f) {
      if (!cell->face(f)->at_boundary()) continue;
      const Point<3> c = cell->face(f)->center();
      types::boundary_id id = hole_boundary_id;
      for (int d = 0; d < 3; ++d) {
        const double tol = 1e-9 * (cfg.domain_max[d] - cfg.domain_min[d]);
        if (std::abs(c[d] - cfg.domain_min[d]) < tol) id = 2 * d;
        if (std::abs(c[d] - cfg.domain_max[d]) < tol) id = 2 * d + 1;
      }
      cell->face(f)->set_boundary_id(id);
    }
  adopt_box_mesh(serial);
}

void FemModel::Impl::make_mesh() {
  switch (cfg.mesh) {
    case MeshKind::box: {
      if (cfg.hole.enabled) {
        make_mesh_with_hole();
        break;
      }
      std::vector<unsigned> reps(cfg.subdivisions.begin(), cfg.subdivisions.end());
      Triangulation<3> serial;
      GridGenerator::subdivided_hyper_rectangle(
          serial, reps, Point<3>(cfg.domain_min[0], cfg.domain_min[1], cfg.domain_min[2]),
          Point<3>(cfg.domain_max[0], cfg.domain_max[1], cfg.domain_max[2]), true);
      // colorize numbers the cells by octant too; a box has one material (layers go by depth).
      for (const auto& cell : serial.active_cell_iterators()) cell->set_material_id(0);
      adopt_box_mesh(serial);
      break;
    }
    case MeshKind::shell: {
      const Point<3> c(cfg.cavity_centre[0], cfg.cavity_centre[1], cfg.cavity_centre[2]);
      GridGenerator::concentric_hyper_shells(tria, c, cfg.cavity_radius, cfg.outer_radius,
                                             cfg.n_shells, cfg.shell_skewness,
                                             cfg.cells_per_shell, true);
      break;
    }
    case MeshKind::gmsh: {
      std::ifstream in(cfg.mesh_file);
      if (!in)
        throw io::InputError("Far field/Mesh file", cfg.mesh_file, "the file must exist", "");
      GridIn<3> grid_in;
      grid_in.attach_triangulation(tria);
      try {
        grid_in.read_msh(in);
      } catch (const std::exception& e) {
        throw io::InputError("Far field/Mesh file", cfg.mesh_file,
                             "a readable gmsh .msh file of hexahedra",
                             "Mesh with hexahedra only (e.g. Recombine + subdivision algorithm).");
      }
      break;
    }
  }
  if (cfg.global_refinements > 0) tria.refine_global(cfg.global_refinements);
}

void FemModel::Impl::set_up_materials() {
  const unsigned n = tria.n_active_cells();
  cell_lambda.assign(n, 0), cell_mu.assign(n, 0), cell_rho.assign(n, 0);
  cell_cp.assign(n, 0), cell_cs.assign(n, 0);
  for (const auto& cell : tria.active_cell_iterators()) {
    if (cell->is_artificial()) continue;
    const Material* m = &cfg.material;
    const double z = cell->center()[2];
    for (const auto& layer : cfg.layers)
      if (layer.material_id >= 0 ? int(cell->material_id()) == layer.material_id
                                 : (z >= layer.bottom && z < layer.top))
        m = &layer.material;
    const unsigned i = cell->active_cell_index();
    cell_lambda[i] = m->lambda(), cell_mu[i] = m->mu(), cell_rho[i] = m->density;
    cell_cp[i] = m->p_wave_speed(), cell_cs[i] = m->s_wave_speed();
  }
}

void FemModel::Impl::set_up_dofs() {
  const unsigned p = cfg.degree;
  fe = std::make_unique<FESystem<3>>(FE_Q<3>(QGaussLobatto<1>(p + 1)), 3);
  mapping = std::make_unique<MappingQ<3>>(cfg.mesh == MeshKind::box ? 1 : std::max(2u, p));
  dof.reinit(tria);
  dof.distribute_dofs(*fe);
  owned = dof.locally_owned_dofs();
  DoFTools::extract_locally_relevant_dofs(dof, relevant);
  constraints.reinit(relevant);
  DoFTools::make_hanging_node_constraints(dof, constraints);
  std::set<types::boundary_id> ids;
  for (const auto id : tria.get_boundary_ids()) {
    if (boundary_type(id) == BoundaryType::fixed)
      VectorTools::interpolate_boundary_values(*mapping, dof, id, Functions::ZeroFunction<3>(3),
                                               constraints);
    if (boundary_type(id) == BoundaryType::roller && cfg.mesh == MeshKind::box) {
      ComponentMask mask(3, false);
      mask.set(id / 2, true);  // box side id 2d, 2d+1 is normal to axis d
      VectorTools::interpolate_boundary_values(*mapping, dof, id, Functions::ZeroFunction<3>(3),
                                               constraints, mask);
    }
  }
  constraints.close();
  K.reinit(*mapping, dof, constraints, p, cell_lambda, cell_mu);
  K.initialize_dof_vector(u);
  v.reinit(u), r.reinit(u), tmp.reinit(u), mass.reinit(u);
  if (cfg.rayleigh_beta() > 0) kv.reinit(u), ku.reinit(u);
}

void FemModel::Impl::set_up_mass_and_boundaries() {
  const unsigned p = cfg.degree;
  const unsigned dpc = fe->n_dofs_per_cell();
  const unsigned n_owned = owned.n_elements();
  std::vector<types::global_dof_index> dofs(dpc);

  // Lumped mass: Gauss-Lobatto quadrature on the Gauss-Lobatto support points.
  {
    // Summed exactly (exact_sums.h: the same on any partition): a first pass finds the largest
    // cell contribution, the second assembles them on the grid that holds it.
    FEValues<3> fv(*mapping, *fe, QGaussLobatto<3>(p + 1), update_values | update_JxW_values);
    dealii::Vector<double> cm(dpc);
    double largest = 0, grid = 0;
    for (const bool assemble : {false, true}) {
      for (const auto& cell : dof.active_cell_iterators()) {
        if (!cell->is_locally_owned()) continue;
        fv.reinit(cell);
        cell->get_dof_indices(dofs);
        const double rho = cell_rho[cell->active_cell_index()];
        for (unsigned i = 0; i < dpc; ++i) {
          const unsigned c = fe->system_to_component_index(i).first;
          double s = 0;
          for (unsigned q = 0; q < fv.n_quadrature_points; ++q)
            s += fv.shape_value_component(i, q, c) * fv.JxW(q);
          cm[i] = rho * s;
          largest = std::max(largest, std::abs(cm[i]));
          if (assemble) cm[i] = on_grid(cm[i], grid);
        }
        if (assemble) constraints.distribute_local_to_global(cm, dofs, mass);
      }
      grid = exact_sum_grid(Utilities::MPI::max(largest, comm), 4);
    }
    mass.compress(VectorOperation::add);
  }
  free_dof.assign(n_owned, 0);
  for (unsigned i = 0; i < n_owned; ++i)
    free_dof[i] = mass.local_element(i) > 0 && !constraints.is_constrained(owned.nth_index_in_set(i));

  // Dashpots (3 rows of the nodal 3x3 block, assembled into three vectors) and surface nodes.
  std::array<Vector, 3> C;
  for (auto& c : C) c.reinit(u);
  std::vector<unsigned char> on_surface(n_owned, 0);
  for (const auto id : tria.get_boundary_ids())
    if (is_surface(id)) surface_ids.push_back(id);
  {
    // Summed exactly on a grid from a bound of every contribution (a node's share of one
    // cell's absorbing faces, at most 3 faces of area <= diameter^2, |N| <= 1 at the
    // Gauss-Lobatto nodes), the same on all ranks.
    double bound = 0;
    for (const auto& cell : dof.active_cell_iterators())
      if (cell->is_locally_owned()) {
        const unsigned ci = cell->active_cell_index();
        bound = std::max(bound, 3 * cell_rho[ci] * std::max(cell_cp[ci], cell_cs[ci]) *
                                    cell->diameter() * cell->diameter());
      }
    const double dash_grid = exact_sum_grid(Utilities::MPI::max(bound, comm), 4);
    FEFaceValues<3> fv(*mapping, *fe, QGaussLobatto<2>(p + 1),
                       update_values | update_normal_vectors | update_JxW_values);
    std::array<dealii::Vector<double>, 3> cv;
    for (auto& c : cv) c.reinit(dpc);
    for (const auto& cell : dof.active_cell_iterators()) {
      if (!cell->is_locally_owned() || !cell->at_boundary()) continue;
      cell->get_dof_indices(dofs);
      const unsigned ci = cell->active_cell_index();
      const double rho = cell_rho[ci], cp = cell_cp[ci], cs = cell_cs[ci];
      bool any = false;
      for (auto& c : cv) c = 0;
      for (unsigned f = 0; f < GeometryInfo<3>::faces_per_cell; ++f) {
        if (!cell->face(f)->at_boundary()) continue;
        const auto id = cell->face(f)->boundary_id();
        if (is_surface(id))
          for (unsigned i = 0; i < dpc; ++i)
            if (fe->has_support_on_face(i, f) && owned.is_element(dofs[i]))
              on_surface[local(dofs[i])] = 1;
        if (boundary_type(id) != BoundaryType::absorbing) continue;
        any = true;
        fv.reinit(cell, f);
        for (unsigned q = 0; q < fv.n_quadrature_points; ++q) {
          const Tensor<1, 3> n = fv.normal_vector(q);
          for (unsigned i = 0; i < dpc; ++i) {
            if (!fe->has_support_on_face(i, f)) continue;
            const unsigned c = fe->system_to_component_index(i).first;
            const double N = fv.shape_value_component(i, q, c);
            if (std::abs(N) < 1e-12) continue;
            for (unsigned k = 0; k < 3; ++k)
              cv[k][i] += N * fv.JxW(q) * rho *
                          (cp * n[c] * n[k] + cs * ((c == k ? 1.0 : 0.0) - n[c] * n[k]));
          }
        }
      }
      if (any)
        for (unsigned k = 0; k < 3; ++k) {
          for (unsigned i = 0; i < dpc; ++i) cv[k][i] = on_grid(cv[k][i], dash_grid);
          constraints.distribute_local_to_global(cv[k], dofs, C[k]);
        }
    }
    for (auto& c : C) c.compress(VectorOperation::add);
  }

  // Nodes (component triples) of owned dofs.
  std::vector<unsigned char> seen(n_owned, 0);
  component.assign(n_owned, 0);
  const unsigned n_base = fe->base_element(0).n_dofs_per_cell();
  for (const auto& cell : dof.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    cell->get_dof_indices(dofs);
    for (unsigned j = 0; j < n_base; ++j) {
      const auto g0 = dofs[fe->component_to_system_index(0, j)];
      if (!owned.is_element(g0)) continue;
      const unsigned l0 = local(g0);
      if (seen[l0]) continue;
      seen[l0] = 1;
      std::array<unsigned, 3> idx;
      for (unsigned c = 0; c < 3; ++c) idx[c] = local(dofs[fe->component_to_system_index(c, j)]);
      for (unsigned c = 0; c < 3; ++c) component[idx[c]] = c;
      if (on_surface[l0]) surface_nodes.push_back(idx);
      if (!free_dof[idx[0]] && !free_dof[idx[1]] && !free_dof[idx[2]]) continue;
      DashNode d;
      d.idx = idx;
      double norm = 0;
      for (unsigned c = 0; c < 3; ++c)
        for (unsigned k = 0; k < 3; ++k) {
          d.C(c, k) = free_dof[idx[c]] && free_dof[idx[k]] ? C[k].local_element(idx[c]) : 0.0;
          norm += std::abs(d.C(c, k));
        }
      if (norm == 0) continue;
      d.C = 0.5 * (d.C + d.C.transpose()).eval();
      for (unsigned c = 0; c < 3; ++c) d.m = std::max(d.m, mass.local_element(idx[c]));
      dash.push_back(d);
    }
  }
  surface_ppv.assign(surface_nodes.size(), 0.0);
}

void FemModel::Impl::set_up_sources() {
  const unsigned dpc = fe->n_dofs_per_cell();
  std::vector<types::global_dof_index> dofs(dpc);
  auto extract = [&](Source& s) {
    tmp.compress(VectorOperation::add);
    for (unsigned i = 0; i < owned.n_elements(); ++i)
      if (tmp.local_element(i) != 0) s.entries.emplace_back(i, tmp.local_element(i));
    tmp = 0;
  };
  tmp = 0;
  std::vector<Point<3>> points;
  for (const auto& pf : cfg.point_forces)
    points.emplace_back(pf.position[0], pf.position[1], pf.position[2]);
  const auto where = locate(points);
  for (std::size_t k = 0; k < cfg.point_forces.size(); ++k) {
    const auto& pf = cfg.point_forces[k];
    const bool mine = where[k] && where[k]->first->is_locally_owned();
    if (Utilities::MPI::sum(mine ? 1 : 0, comm) == 0)
      throw io::InputError("Far field/Point force " + std::to_string(k + 1) + "/Position",
                           point_str(points[k]), "the point must lie inside the far-field mesh", "");
    if (mine) {
      const Point<3> ref = GeometryInfo<3>::project_to_unit_cell(where[k]->second);
      FEValues<3> fv(*mapping, *fe, Quadrature<3>(std::vector<Point<3>>{ref}), update_values);
      const DoFHandler<3>::active_cell_iterator cell(&tria, where[k]->first->level(),
                                                     where[k]->first->index(), &dof);
      fv.reinit(cell);
      cell->get_dof_indices(dofs);
      dealii::Vector<double> cf(dpc);
      for (unsigned i = 0; i < dpc; ++i) {
        const unsigned c = fe->system_to_component_index(i).first;
        cf[i] = pf.direction[c] * fv.shape_value_component(i, 0, c);
      }
      constraints.distribute_local_to_global(cf, dofs, tmp);
    }
    Source s;
    s.history = pf.history;
    extract(s);
    sources.push_back(s);
  }
  // Pressures on a boundary: the cavity (shell id 0, a cavity box's hole faces) and the face
  // load (box side).
  std::vector<std::pair<types::boundary_id, TimeFunction>> loads;
  if (cfg.cavity_pressure.type != TimeFunction::Type::none)
    loads.emplace_back(cfg.mesh == MeshKind::shell ? 0 : hole_boundary_id, cfg.cavity_pressure);
  if (cfg.face_load_side >= 0 && cfg.face_load.type != TimeFunction::Type::none)
    loads.emplace_back(cfg.face_load_side, cfg.face_load);
  for (const auto& [load_id, history] : loads) {
    FEFaceValues<3> fv(*mapping, *fe, QGaussLobatto<2>(cfg.degree + 1),
                       update_values | update_normal_vectors | update_JxW_values);
    dealii::Vector<double> cf(dpc);
    for (const auto& cell : dof.active_cell_iterators()) {
      if (!cell->is_locally_owned() || !cell->at_boundary()) continue;
      bool any = false;
      cf = 0;
      for (unsigned f = 0; f < GeometryInfo<3>::faces_per_cell; ++f) {
        if (!cell->face(f)->at_boundary() || cell->face(f)->boundary_id() != load_id) continue;
        any = true;
        fv.reinit(cell, f);
        for (unsigned q = 0; q < fv.n_quadrature_points; ++q)
          for (unsigned i = 0; i < dpc; ++i) {
            const unsigned c = fe->system_to_component_index(i).first;
            // Pressure p > 0 pushes on the material: traction -p n (n: outward normal).
            cf[i] -= fv.shape_value_component(i, q, c) * fv.normal_vector(q)[c] * fv.JxW(q);
          }
      }
      if (any) {
        cell->get_dof_indices(dofs);
        constraints.distribute_local_to_global(cf, dofs, tmp);
      }
    }
    Source s;
    s.history = history;
    extract(s);
    sources.push_back(s);
  }
}

void FemModel::Impl::compute_critical_time_step() {
  // Lanczos on D K D, D = M^-1/2 on free dofs (0 elsewhere); the largest Ritz value plus its
  // residual bound gives omega_max^2 from above.
  const unsigned n_owned = owned.n_elements();
  std::vector<double> D(n_owned, 0.0);
  for (unsigned i = 0; i < n_owned; ++i)
    if (free_dof[i]) D[i] = 1 / std::sqrt(mass.local_element(i));
  Vector q(u), q_prev(u), w(u);
  // The start vector from each dof's place and component, not its number: p4est numbers dofs
  // by the partition, and a Lanczos estimate 60 steps in still depends on where it started, so
  // the critical step (and every result) would change with the number of ranks.
  std::map<types::global_dof_index, Point<3>> support;
  DoFTools::map_dofs_to_support_points(*mapping, dof, support);
  for (unsigned i = 0; i < n_owned; ++i) {
    const Point<3>& x = support[owned.nth_index_in_set(i)];
    const double g = x[0] * 12.9898 + x[1] * 78.233 + x[2] * 37.719 + 1.618 * component[i];
    q.local_element(i) = free_dof[i] ? 0.5 + std::fmod(std::sin(g + 1.0) * 43758.5453, 0.5) : 0;
  }
  q /= q.l2_norm();
  q_prev = 0;
  const unsigned m_max = 60;
  std::vector<double> alpha, beta;
  double beta_prev = 0;
  for (unsigned j = 0; j < m_max; ++j) {
    for (unsigned i = 0; i < n_owned; ++i) tmp.local_element(i) = D[i] * q.local_element(i);
    K.vmult(w, tmp);
    add_tie_stiffness(tmp, w, cfg.ties.stiffness_factor);
    for (unsigned i = 0; i < n_owned; ++i) w.local_element(i) *= D[i];
    const double a = w * q;
    w.add(-a, q, -beta_prev, q_prev);
    const double b = w.l2_norm();
    alpha.push_back(a), beta.push_back(b);
    if (!(b > 1e-14 * std::abs(a))) break;
    q_prev = q;
    q.equ(1 / b, w);
    beta_prev = b;
  }
  const unsigned m = alpha.size();
  Eigen::VectorXd dg(m), sd(std::max(1u, m - 1));
  for (unsigned j = 0; j < m; ++j) dg[j] = alpha[j];
  for (unsigned j = 0; j + 1 < m; ++j) sd[j] = beta[j];
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es;
  es.computeFromTridiagonal(dg, sd.head(m - 1), Eigen::ComputeEigenvectors);
  const double theta = es.eigenvalues()[m - 1];
  const double resid = std::abs(beta[m - 1] * es.eigenvectors()(m - 1, m - 1));
  omega_max = std::sqrt(theta + resid);
  dt_crit = 2 / omega_max;
  const double xi = cfg.rayleigh_beta() * omega_max / 2;
  dt_crit *= std::sqrt(1 + xi * xi) - xi;
  // Lanczos' dot products are sums over the partition: their last bits differ between rank
  // counts. Rounded down to 24 bits, the step (and so every step after it) is the same on any.
  int e;
  const double f = std::frexp(dt_crit, &e);
  dt_crit = std::ldexp(std::floor(std::ldexp(f, 24)), e - 24);
  u = 0, tmp = 0;
}

void FemModel::Impl::update_coefficients() {
  const unsigned n_owned = owned.n_elements();
  const double ah = cfg.rayleigh_alpha() * dt / 2;
  a_coef.assign(n_owned, 0), b_coef.assign(n_owned, 0);
  for (unsigned i = 0; i < n_owned; ++i)
    if (free_dof[i]) {
      a_coef[i] = (1 - ah) / (1 + ah);
      b_coef[i] = dt / (mass.local_element(i) * (1 + ah));
    }
  for (auto& d : dash) {
    for (unsigned c = 0; c < 3; ++c) a_coef[d.idx[c]] = b_coef[d.idx[c]] = 0;
    d.P = (d.m * (1 + ah) * Eigen::Matrix3d::Identity() + 0.5 * dt * d.C).inverse();
    d.Q = d.m * (1 - ah) * Eigen::Matrix3d::Identity() - 0.5 * dt * d.C;
  }
}

// The cells' edge lengths, wave speeds and the frequency whose S wavelength spans 5 node
// spacings (h / p, h the longest edge) in the coarsest and the finest cell for its own c_s.
void FemModel::Impl::measure_cells() {
  const unsigned p = cfg.degree;
  CellFigures c{1e300, 0, 0, 1e300, 1e300, 0};
  for (const auto& cell : tria.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    // Edge length of the cell: the shortest / longest of its 12 edges.
    double longest = 0;
    for (unsigned e = 0; e < GeometryInfo<3>::lines_per_cell; ++e) {
      const double l = cell->line(e)->diameter();
      c.h_min = std::min(c.h_min, l), c.h_max = std::max(c.h_max, l);
      longest = std::max(longest, l);
    }
    const double cs = cell_cs[cell->active_cell_index()];
    c.cp_max = std::max(c.cp_max, cell_cp[cell->active_cell_index()]);
    c.cs_min = std::min(c.cs_min, cs);
    c.f_coarsest = std::min(c.f_coarsest, cs * p / (5 * longest));
    c.f_finest = std::max(c.f_finest, cs * p / (5 * longest));
  }
  c.h_min = Utilities::MPI::min(c.h_min, comm), c.h_max = Utilities::MPI::max(c.h_max, comm);
  c.cp_max = Utilities::MPI::max(c.cp_max, comm), c.cs_min = Utilities::MPI::min(c.cs_min, comm);
  c.f_coarsest = Utilities::MPI::min(c.f_coarsest, comm);
  c.f_finest = Utilities::MPI::max(c.f_finest, comm);
  cells = c;
}

FemModel::FemModel(const FemConfig& config, MPI_Comm comm)
    : impl_(std::make_unique<Impl>(config, comm)) {
  auto& m = *impl_;
  m.make_mesh();
  m.set_up_materials();
  m.measure_cells();
  m.set_up_dofs();
  m.set_up_mass_and_boundaries();
  m.set_up_ties();
  m.set_up_sources();
  m.compute_critical_time_step();
  if (config.geostatic) m.solve_geostatic();
  if (config.time_step > 0)
    set_time_step(config.time_step);
  else if (m.newmark())
    set_time_step(config.implicit_step_factor * m.dt_crit);
  else
    set_time_step(config.safety_factor * m.dt_crit);
}

FemModel::~FemModel() = default;

std::size_t FemModel::n_dofs() const { return impl_->dof.n_dofs(); }
std::size_t FemModel::n_cells() const { return impl_->tria.n_global_active_cells(); }
double FemModel::critical_time_step() const { return impl_->dt_crit; }
double FemModel::time_step() const { return impl_->dt; }
double FemModel::time() const { return impl_->t; }
unsigned long FemModel::steps() const { return impl_->n_steps; }
const FemConfig& FemModel::config() const { return impl_->cfg; }
std::array<double, 2> FemModel::carried_frequencies() const {
  return {impl_->cells.f_coarsest, impl_->cells.f_finest};
}

void FemModel::set_time_step(double dt) {
  if (!(dt > 0) || (dt > impl_->dt_crit && !impl_->newmark())) {
    std::ostringstream a;
    a << "must be > 0 and at most the critical far-field step " << impl_->dt_crit << " s";
    char value[32];
    std::snprintf(value, sizeof value, "%.6g", dt);
    throw io::InputError("Far field/Time step/Time step", value, a.str(),
                         "Leave it 0 (automatic) or lower it.");
  }
  set_time_step_unchecked(dt);
}

void FemModel::set_time_step_unchecked(double dt) {
  impl_->dt = dt;
  impl_->update_coefficients();
}

void FemModel::step() {
  if (impl_->newmark())
    impl_->step_newmark();
  else
    impl_->step();
}

bool FemModel::implicit() const { return impl_->newmark(); }
unsigned FemModel::last_solver_iterations() const { return impl_->last_iters; }
unsigned long FemModel::total_solver_iterations() const { return impl_->total_iters; }
unsigned FemModel::geostatic_iterations() const { return impl_->geo_iters; }

void FemModel::set_initial_state(const StateFunction& f) {
  auto& m = *impl_;
  const unsigned dpc = m.fe->n_dofs_per_cell();
  FEValues<3> fv(*m.mapping, *m.fe, Quadrature<3>(m.fe->get_unit_support_points()),
                 update_quadrature_points);
  std::vector<types::global_dof_index> dofs(dpc);
  m.u = 0, m.v = 0;
  m.ku_step = ~0ul;  // u is set anew: the next step forms K u itself
  const double tv = m.newmark() ? m.t : m.t - 0.5 * m.dt;
  for (const auto& cell : m.dof.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    cell->get_dof_indices(dofs);
    for (unsigned i = 0; i < dpc; ++i) {
      if (!m.owned.is_element(dofs[i])) continue;
      const unsigned l = m.local(dofs[i]);
      if (!m.free_dof[l]) continue;
      const unsigned c = m.fe->system_to_component_index(i).first;
      const Point<3> x = fv.quadrature_point(i);
      std::array<double, 3> uu, vv, dummy;
      f({x[0], x[1], x[2]}, m.t, uu, dummy);
      f({x[0], x[1], x[2]}, tv, dummy, vv);
      m.u.local_element(l) = uu[c] + (m.prestressed ? m.u0.local_element(l) : 0.0);
      m.v.local_element(l) = vv[c];
    }
  }
  if (m.nm) m.vn = m.v;
  m.have_a = false;
  m.book_initial = true;
}

std::array<double, 2> FemModel::displacement_l2_error(const StateFunction& exact) const {
  auto& m = *impl_;
  m.constraints.distribute(m.u);
  m.u.update_ghost_values();
  FEValues<3> fv(*m.mapping, *m.fe, QGauss<3>(m.cfg.degree + 2),
                 update_values | update_quadrature_points | update_JxW_values);
  std::vector<dealii::Vector<double>> vals(fv.n_quadrature_points, dealii::Vector<double>(3));
  double e2 = 0, n2 = 0;
  for (const auto& cell : m.dof.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    fv.get_function_values(m.u, vals);
    for (unsigned q = 0; q < fv.n_quadrature_points; ++q) {
      const Point<3> x = fv.quadrature_point(q);
      std::array<double, 3> ue, ve;
      exact({x[0], x[1], x[2]}, m.t, ue, ve);
      for (unsigned c = 0; c < 3; ++c) {
        const double uh = vals[q][c] - 0.0;
        e2 += (uh - ue[c]) * (uh - ue[c]) * fv.JxW(q);
        n2 += ue[c] * ue[c] * fv.JxW(q);
      }
    }
  }
  m.u.zero_out_ghost_values();
  return {std::sqrt(Utilities::MPI::sum(e2, m.comm)), std::sqrt(Utilities::MPI::sum(n2, m.comm))};
}


io::EnergyRow FemModel::energy() const {
  const auto& m = *impl_;
  io::EnergyRow e;
  if (m.nm) {  // Newmark: plain sums (its solves differ between partitions in the last bits anyway)
    double local[5] = {m.kinetic, m.elastic, m.damping, m.boundary, m.external}, global[5];
    MPI_Allreduce(local, global, 5, MPI_DOUBLE, MPI_SUM, m.comm);
    e.kinetic = global[0], e.elastic = global[1], e.damping = global[2], e.boundary = global[3];
    e.external = global[4];
    return e;
  }
  if (!m.row_ready && m.n_steps > 0)
    throw std::logic_error("FemModel::energy: the last step was not an energy step (call "
                           "request_energy() before it)");
  io::ExactSum s[5] = {m.kinetic_x, m.elastic_x, m.damping_this_rank(), m.boundary_x, m.external_x};
  io::ExactSum::sum_over_ranks({&s[0], &s[1], &s[2], &s[3], &s[4]}, m.comm);
  e.kinetic = s[0].value(), e.elastic = s[1].value(), e.damping = s[2].value();
  e.boundary = s[3].value(), e.external = s[4].value();
  return e;
}

void FemModel::request_energy() { impl_->energy_step = true; }

bool FemModel::has_non_finite() const {
  const auto& m = *impl_;
  int bad = 0;
  for (unsigned i = 0; i < m.owned.n_elements() && !bad; ++i)
    bad = !std::isfinite(m.u.local_element(i)) || !std::isfinite(m.v.local_element(i));
  return Utilities::MPI::max(bad, m.comm) != 0;
}

void FemModel::set_receivers(const std::vector<io::Station>& stations) {
  auto& m = *impl_;
  m.receiver_points.clear();
  for (const auto& s : stations)
    m.receiver_points.emplace_back(s.position[0], s.position[1], s.position[2]);
  m.rpe = std::make_unique<Utilities::MPI::RemotePointEvaluation<3>>(1e-8);
  m.rpe->reinit(m.receiver_points, m.tria, *m.mapping);
  if (!m.rpe->all_points_found())
    for (unsigned i = 0; i < stations.size(); ++i)
      if (!m.rpe->point_found(i))
        throw io::InputError("Output/Stations file",
                             stations[i].name + " " + point_str(m.receiver_points[i]),
                             "every receiver must lie inside the far-field mesh",
                             "Move the receiver or enlarge the mesh.");
}

std::vector<std::array<double, 3>> FemModel::Impl::evaluate(Vector& x) {
  auto& m = *this;
  std::vector<std::array<double, 3>> out;
  if (!m.rpe) return out;
  m.constraints.distribute(x);
  x.update_ghost_values();
  const auto vals = VectorTools::point_values<3>(*m.rpe, m.dof, x);
  x.zero_out_ghost_values();
  for (const auto& t : vals) out.push_back({t[0], t[1], t[2]});
  return out;
}

std::vector<std::array<double, 3>> FemModel::receiver_velocities() const {
  return impl_->evaluate(impl_->v);
}
std::vector<std::array<double, 3>> FemModel::receiver_displacements() const {
  return impl_->evaluate(impl_->u);
}
std::vector<std::array<double, 3>> FemModel::receiver_locations() const {
  // Values are interpolated at the given points (no snapping to nodes): location error 0.
  std::vector<std::array<double, 3>> out;
  for (const auto& p : impl_->receiver_points) out.push_back({p[0], p[1], p[2]});
  return out;
}

double FemModel::memory_bytes() const {
  const auto& m = *impl_;
  double bytes = m.K.memory_consumption() + 5.0 * m.u.memory_consumption() +
                 (2.0 * m.a_coef.size() + m.damp_work.size()) * sizeof(double) +
                 m.dof.memory_consumption() +
                 m.tria.memory_consumption() + m.constraints.memory_consumption() +
                 m.dash.size() * sizeof(Impl::DashNode) +
                 (m.nm ? m.nm->A.memory_consumption() + 7.0 * m.u.memory_consumption() : 0.0);
  return Utilities::MPI::sum(bytes, m.comm);
}

void FemModel::describe(std::ostream& out) const {
  const auto& m = *impl_;
  const unsigned p = m.cfg.degree;
  const auto& [h_min, h_max, cp_max, cs_min, f_lo, f_hi] = m.cells;
  double f_max = 0;
  bool unbounded = false;
  for (const auto& s : m.sources) {
    const double f = s.history.max_frequency();
    if (f == 0) unbounded = true;
    f_max = std::max(f_max, f);
  }
  const double mem = memory_bytes();
  out << "far field: " << m.tria.n_global_active_cells() << " cells, " << m.dof.n_dofs()
      << " DoFs, FE_Q(" << p << ") on Gauss-Lobatto points, " << m.n_ranks << " rank(s)\n"
      << "  cell edges " << h_min << " .. " << h_max << " m, node spacing ~" << h_max / p
      << " m; c_p max " << cp_max << " m/s, c_s min " << cs_min << " m/s\n";
  // Waves from elsewhere (a coupled scene's DEM, an initial state): what the cells carry.
  if (m.sources.empty())
    out << "  carries up to ~" << f_lo << " Hz at 5 nodes per S wavelength in its coarsest cells, ~"
        << f_hi << " Hz in its finest (content above is delayed and damped by the mesh)\n";
  if (!m.sources.empty()) {
    if (f_max > 0) {
      const double lambda = cs_min / f_max;
      out << "  source content up to ~" << f_max << " Hz: shortest S wavelength " << lambda
          << " m, " << lambda / (h_min / p) << " .. " << lambda / (h_max / p)
          << " points per wavelength in the smallest .. largest cells (node spacing; "
          << "aim for >= 5 at p >= 2)\n";
    }
    if (unbounded)
      out << "  a source history has unbounded frequency content (step/table): the mesh "
             "resolves up to ~"
          << f_lo << " Hz at 5 points per S wavelength in its coarsest cells\n";
  }
  if (m.newmark())
    out << "  integrator: implicit Newmark (average acceleration), PETSc CG + BoomerAMG, dt = "
        << m.dt / m.dt_crit << " x the explicit critical step\n";
  if (m.cfg.geostatic)
    out << "  geostatic pre-stress: static solve in " << m.geo_iters << " CG iterations"
        << (m.prestressed ? ", the run starts from it at rest\n" : "\n");
  out << "  dt " << m.dt << " s, critical dt " << m.dt_crit << " s (omega_max " << m.omega_max
      << " rad/s; dashpots and mass damping time-centred), " << m.dash.size()
      << " dashpot nodes on rank 0\n"
      << "  memory ~" << mem / 1048576 << " MiB\n";
}


}  // namespace blastfield::fem
