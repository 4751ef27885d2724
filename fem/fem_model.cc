#include "fem/fem_model.h"

#include <deal.II/base/index_set.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/mpi_remote_point_evaluation.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/fe_values.h>
#include <deal.II/fe/mapping_q.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/grid/grid_in.h>
#include <deal.II/grid/grid_tools.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/la_parallel_vector.h>
#include <deal.II/numerics/data_out.h>
#include <deal.II/numerics/data_out_faces.h>
#include <deal.II/numerics/data_postprocessor.h>
#include <deal.II/numerics/vector_tools_boundary.h>
#include <deal.II/numerics/vector_tools_evaluate.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <ostream>
#include <sstream>

#include "fem/elastic_operator.h"
#include "io/input_error.h"

namespace blastfield::fem {

using namespace dealii;
using Vector = LinearAlgebra::distributed::Vector<double>;

namespace {

std::string point_str(const Point<3>& p) {
  std::ostringstream s;
  s << "(" << p[0] << ", " << p[1] << ", " << p[2] << ")";
  return s.str();
}

class StressPostprocessor : public DataPostprocessor<3> {
 public:
  StressPostprocessor(const std::vector<double>& lambda, const std::vector<double>& mu)
      : lambda_(lambda), mu_(mu) {}
  void evaluate_vector_field(const DataPostprocessorInputs::Vector<3>& in,
                             std::vector<dealii::Vector<double>>& out) const override {
    const auto cell = in.template get_cell<3>();
    const double l = lambda_[cell->active_cell_index()], m = mu_[cell->active_cell_index()];
    for (unsigned q = 0; q < in.solution_gradients.size(); ++q) {
      double e[3][3];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
          e[i][j] = 0.5 * (in.solution_gradients[q][i][j] + in.solution_gradients[q][j][i]);
      const double tr = e[0][0] + e[1][1] + e[2][2];
      double s[3][3];
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) s[i][j] = 2 * m * e[i][j] + (i == j ? l * tr : 0.0);
      const double mean = (s[0][0] + s[1][1] + s[2][2]) / 3;
      double j2 = 0;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
          const double d = s[i][j] - (i == j ? mean : 0.0);
          j2 += 0.5 * d * d;
        }
      out[q](0) = mean;
      out[q](1) = std::sqrt(3 * j2);
    }
  }
  std::vector<std::string> get_names() const override {
    return {"mean_stress", "von_mises_stress"};
  }
  std::vector<DataComponentInterpretation::DataComponentInterpretation>
  get_data_component_interpretation() const override {
    return {DataComponentInterpretation::component_is_scalar,
            DataComponentInterpretation::component_is_scalar};
  }
  UpdateFlags get_needed_update_flags() const override { return update_gradients; }

 private:
  const std::vector<double>& lambda_;
  const std::vector<double>& mu_;
};

class FirstComponent : public DataPostprocessorScalar<3> {
 public:
  explicit FirstComponent(const std::string& name) : DataPostprocessorScalar<3>(name, update_values) {}
  void evaluate_vector_field(const DataPostprocessorInputs::Vector<3>& in,
                             std::vector<dealii::Vector<double>>& out) const override {
    for (unsigned q = 0; q < in.solution_values.size(); ++q) out[q](0) = in.solution_values[q](0);
  }
};

// DataOutFaces restricted to the boundary faces (of owned cells) with the given ids.
class SelectedFaces : public DataOutFaces<3> {
 public:
  explicit SelectedFaces(std::vector<types::boundary_id> ids) : DataOutFaces<3>(true), ids_(ids) {}
  FaceDescriptor first_face() override { return next_after(this->triangulation->begin_active(), 0); }
  FaceDescriptor next_face(const FaceDescriptor& f) override {
    return next_after(f.first, f.second + 1);
  }

 private:
  FaceDescriptor next_after(cell_iterator cell, unsigned face) {
    for (; cell != this->triangulation->end(); ++cell, face = 0) {
      if (!cell->is_active() || !cell->is_locally_owned()) continue;
      for (; face < GeometryInfo<3>::faces_per_cell; ++face)
        if (cell->face(face)->at_boundary() &&
            std::find(ids_.begin(), ids_.end(), cell->face(face)->boundary_id()) != ids_.end())
          return FaceDescriptor(cell, face);
    }
    return FaceDescriptor();
  }
  std::vector<types::boundary_id> ids_;
};

}  // namespace

struct FemModel::Impl {
  FemConfig cfg;
  MPI_Comm comm;
  int rank = 0, n_ranks = 1;
  parallel::distributed::Triangulation<3> tria;
  std::unique_ptr<MappingQ<3>> mapping;
  std::unique_ptr<FESystem<3>> fe;
  DoFHandler<3> dof;
  AffineConstraints<double> constraints;
  IndexSet owned, relevant;
  ElasticOperator K;
  std::vector<double> cell_lambda, cell_mu, cell_rho, cell_cp, cell_cs;

  mutable Vector u, v, r, tmp, mass, kv;
  std::vector<double> a_coef, b_coef;  // per owned dof
  std::vector<unsigned char> free_dof;  // owned, unconstrained, with mass

  struct DashNode {
    std::array<unsigned, 3> idx;
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero(), P = Eigen::Matrix3d::Zero(),
                    Q = Eigen::Matrix3d::Zero();
    double m = 0;
    Eigen::Vector3d v_new = Eigen::Vector3d::Zero();
  };
  std::vector<DashNode> dash;
  struct Source {
    TimeFunction history;
    std::vector<std::pair<unsigned, double>> entries;  // local index, force per unit history
  };
  std::vector<Source> sources;
  std::vector<std::array<unsigned, 3>> surface_nodes;
  std::vector<double> surface_ppv;
  std::vector<types::boundary_id> surface_ids;

  double dt = 0, dt_crit = 0, omega_max = 0, t = 0;
  unsigned long n_steps = 0;
  double kinetic = 0, elastic = 0, damping = 0, boundary = 0, external = 0;  // this rank

  std::unique_ptr<Utilities::MPI::RemotePointEvaluation<3>> rpe;
  std::vector<Point<3>> receiver_points;

  Impl(const FemConfig& c, MPI_Comm cm)
      : cfg(c), comm(cm), tria(cm, Triangulation<3>::smoothing_on_refinement) {
    rank = Utilities::MPI::this_mpi_process(comm);
    n_ranks = Utilities::MPI::n_mpi_processes(comm);
  }

  BoundaryType boundary_type(types::boundary_id id) const {
    switch (cfg.mesh) {
      case MeshKind::box:
        return id < 6 ? cfg.sides[id] : BoundaryType::free;
      case MeshKind::shell:
        return id == 1 ? cfg.outer : BoundaryType::free;
      case MeshKind::gmsh:
        if (std::count(cfg.absorbing_ids.begin(), cfg.absorbing_ids.end(), id))
          return BoundaryType::absorbing;
        if (std::count(cfg.fixed_ids.begin(), cfg.fixed_ids.end(), id)) return BoundaryType::fixed;
        return BoundaryType::free;
    }
    return BoundaryType::free;
  }
  bool is_surface(types::boundary_id id) const {
    if (cfg.mesh == MeshKind::shell) return false;
    return boundary_type(id) == BoundaryType::free;
  }

  void make_mesh();
  void set_up_materials();
  void set_up_dofs();
  void set_up_mass_and_boundaries();
  void set_up_sources();
  void compute_critical_time_step();
  void update_coefficients();
  void step();
  std::vector<std::array<double, 3>> evaluate(Vector& x);
  unsigned local(types::global_dof_index g) const {
    return unsigned(owned.index_within_set(g));
  }
};

void FemModel::Impl::make_mesh() {
  switch (cfg.mesh) {
    case MeshKind::box: {
      std::vector<unsigned> reps(cfg.subdivisions.begin(), cfg.subdivisions.end());
      GridGenerator::subdivided_hyper_rectangle(
          tria, reps, Point<3>(cfg.domain_min[0], cfg.domain_min[1], cfg.domain_min[2]),
          Point<3>(cfg.domain_max[0], cfg.domain_max[1], cfg.domain_max[2]), true);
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
  if (cfg.rayleigh_beta() > 0) kv.reinit(u);
}

void FemModel::Impl::set_up_mass_and_boundaries() {
  const unsigned p = cfg.degree;
  const unsigned dpc = fe->n_dofs_per_cell();
  const unsigned n_owned = owned.n_elements();
  std::vector<types::global_dof_index> dofs(dpc);

  // Lumped mass: Gauss-Lobatto quadrature on the Gauss-Lobatto support points.
  {
    FEValues<3> fv(*mapping, *fe, QGaussLobatto<3>(p + 1), update_values | update_JxW_values);
    dealii::Vector<double> cm(dpc);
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
      }
      constraints.distribute_local_to_global(cm, dofs, mass);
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
        for (unsigned k = 0; k < 3; ++k) constraints.distribute_local_to_global(cv[k], dofs, C[k]);
    }
    for (auto& c : C) c.compress(VectorOperation::add);
  }

  // Nodes (component triples) of owned dofs.
  std::vector<unsigned char> seen(n_owned, 0);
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
  for (std::size_t k = 0; k < cfg.point_forces.size(); ++k) {
    const auto& pf = cfg.point_forces[k];
    const Point<3> x(pf.position[0], pf.position[1], pf.position[2]);
    std::pair<DoFHandler<3>::active_cell_iterator, Point<3>> found;
    bool mine = false;
    try {
      found = GridTools::find_active_cell_around_point(*mapping, dof, x);
      mine = found.first.state() == IteratorState::valid && found.first->is_locally_owned();
    } catch (...) {
      mine = false;
    }
    const int chosen = Utilities::MPI::min(mine ? rank : n_ranks, comm);
    if (chosen == n_ranks)
      throw io::InputError("Far field/Point force " + std::to_string(k + 1) + "/Position",
                           point_str(x), "the point must lie inside the far-field mesh", "");
    if (chosen == rank) {
      const Point<3> ref = GeometryInfo<3>::project_to_unit_cell(found.second);
      FEValues<3> fv(*mapping, *fe, Quadrature<3>(std::vector<Point<3>>{ref}), update_values);
      fv.reinit(found.first);
      found.first->get_dof_indices(dofs);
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
  // Pressures on a boundary: the cavity (shell id 0) and the face load (box side).
  std::vector<std::pair<types::boundary_id, TimeFunction>> loads;
  if (cfg.cavity_pressure.type != TimeFunction::Type::none) loads.emplace_back(0, cfg.cavity_pressure);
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
  for (unsigned i = 0; i < n_owned; ++i) {
    const double g = double(owned.nth_index_in_set(i));
    q.local_element(i) = free_dof[i] ? 0.5 + std::fmod(std::sin(g * 12.9898 + 1.0) * 43758.5453, 0.5) : 0;
  }
  q /= q.l2_norm();
  q_prev = 0;
  const unsigned m_max = 60;
  std::vector<double> alpha, beta;
  double beta_prev = 0;
  for (unsigned j = 0; j < m_max; ++j) {
    for (unsigned i = 0; i < n_owned; ++i) tmp.local_element(i) = D[i] * q.local_element(i);
    K.vmult(w, tmp);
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

void FemModel::Impl::step() {
  const unsigned n_owned = owned.n_elements();
  const double beta_r = cfg.rayleigh_beta(), alpha_r = cfg.rayleigh_alpha();
  double el_stiff = 0;
  if (beta_r > 0) {
    // r = K (u + beta v(n-1/2)); elastic energy from K u separately.
    K.vmult(r, u);
    for (unsigned i = 0; i < n_owned; ++i) el_stiff += u.local_element(i) * r.local_element(i);
    tmp.equ(beta_r, v);
    K.vmult(kv, tmp);
  } else {
    K.vmult(r, u);
  }
  // External forces f_ext(t_n): r <- K u - f_ext.
  double ext_old = 0, ext_u = 0;
  for (const auto& s : sources) {
    const double h = s.history.value(t);
    if (h == 0) continue;
    for (const auto& [i, g] : s.entries) {
      r.local_element(i) -= h * g;
      ext_old += h * g * v.local_element(i);
      ext_u += h * g * u.local_element(i);
    }
  }
  double damp_stiff = 0;
  if (beta_r > 0) {
    // kv = K (beta v): dissipation ~ v.beta K v, then add into r.
    for (unsigned i = 0; i < n_owned; ++i) {
      damp_stiff += v.local_element(i) * kv.local_element(i);
      r.local_element(i) += kv.local_element(i);
    }
  }
  // Dashpot nodes: v(n+1/2) = P (Q v(n-1/2) - dt r).
  double kin = 0, bnd = 0, damp = 0, el = 0;
  for (auto& d : dash) {
    Eigen::Vector3d vo, f;
    for (unsigned c = 0; c < 3; ++c) vo[c] = v.local_element(d.idx[c]), f[c] = -r.local_element(d.idx[c]);
    d.v_new = d.P * (d.Q * vo + dt * f);
    kin += d.m * vo.dot(d.v_new);
    const Eigen::Vector3d vm = 0.5 * (vo + d.v_new);
    bnd += dt * vm.dot(d.C * vm);
    damp += dt * alpha_r * d.m * vm.squaredNorm();
  }
  // Everything else: v(n+1/2) = a v(n-1/2) - b r, u(n+1) = u(n) + dt v(n+1/2).
  double* __restrict up = u.begin();
  double* __restrict vp = v.begin();
  const double* __restrict rp = r.begin();
  const double* __restrict mp = mass.begin();
  const double* __restrict ap = a_coef.data();
  const double* __restrict bp = b_coef.data();
  const double h = dt;
  if (alpha_r > 0) {
    for (unsigned i = 0; i < n_owned; ++i) {
      const double vo = vp[i], vn = ap[i] * vo - bp[i] * rp[i];
      const double mi = ap[i] != 0 ? mp[i] : 0;
      kin += mi * vo * vn;
      damp += h * alpha_r * mi * 0.25 * (vo + vn) * (vo + vn);
      el += up[i] * rp[i];
      up[i] += h * vn;
      vp[i] = vn;
    }
  } else {
    for (unsigned i = 0; i < n_owned; ++i) {
      const double vo = vp[i], vn = ap[i] * vo - bp[i] * rp[i];
      kin += (ap[i] != 0 ? mp[i] : 0.0) * vo * vn;
      el += up[i] * rp[i];
      up[i] += h * vn;
      vp[i] = vn;
    }
  }
  for (const auto& d : dash)
    for (unsigned c = 0; c < 3; ++c) {
      v.local_element(d.idx[c]) = d.v_new[c];
      u.local_element(d.idx[c]) += dt * d.v_new[c];
    }
  double ext_new = 0;
  for (const auto& s : sources) {
    const double hv = s.history.value(t);
    if (hv == 0) continue;
    for (const auto& [i, g] : s.entries) ext_new += hv * g * v.local_element(i);
  }
  // el summed u.(K u - f_ext [+ beta K v]); restore 1/2 u.K.u.
  elastic = beta_r > 0 ? 0.5 * el_stiff : 0.5 * (el + ext_u);
  kinetic = 0.5 * kin;
  boundary += bnd;
  damping += damp + dt * damp_stiff;
  external += dt * 0.5 * (ext_old + ext_new);
  for (std::size_t k = 0; k < surface_nodes.size(); ++k) {
    const auto& n = surface_nodes[k];
    const double a = v.local_element(n[0]), b = v.local_element(n[1]), c = v.local_element(n[2]);
    surface_ppv[k] = std::max(surface_ppv[k], std::sqrt(a * a + b * b + c * c));
  }
  t += dt;
  ++n_steps;
}

FemModel::FemModel(const FemConfig& config, MPI_Comm comm)
    : impl_(std::make_unique<Impl>(config, comm)) {
  auto& m = *impl_;
  m.make_mesh();
  m.set_up_materials();
  m.set_up_dofs();
  m.set_up_mass_and_boundaries();
  m.set_up_sources();
  m.compute_critical_time_step();
  if (config.time_step > 0)
    set_time_step(config.time_step);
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

void FemModel::set_time_step(double dt) {
  if (!(dt > 0) || dt > impl_->dt_crit) {
    std::ostringstream a;
    a << "must be > 0 and at most the critical far-field step " << impl_->dt_crit << " s";
    throw io::InputError("Far field/Time step/Time step", std::to_string(dt), a.str(),
                         "Leave it 0 (automatic) or lower it.");
  }
  set_time_step_unchecked(dt);
}

void FemModel::set_time_step_unchecked(double dt) {
  impl_->dt = dt;
  impl_->update_coefficients();
}

void FemModel::step() { impl_->step(); }

io::EnergyRow FemModel::energy() const {
  const auto& m = *impl_;
  double local[5] = {m.kinetic, m.elastic, m.damping, m.boundary, m.external}, global[5];
  MPI_Allreduce(local, global, 5, MPI_DOUBLE, MPI_SUM, m.comm);
  io::EnergyRow e;
  e.kinetic = global[0], e.elastic = global[1], e.damping = global[2], e.boundary = global[3];
  e.external = global[4];
  return e;
}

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

std::string FemModel::write_snapshot(const std::string& dir, const std::string& stem) const {
  auto& m = *impl_;
  m.constraints.distribute(m.u);
  m.constraints.distribute(m.v);
  m.u.update_ghost_values();
  m.v.update_ghost_values();
  StressPostprocessor stress(m.cell_lambda, m.cell_mu);
  {
    DataOut<3> out;
    out.attach_dof_handler(m.dof);
    const std::vector<DataComponentInterpretation::DataComponentInterpretation> vec(
        3, DataComponentInterpretation::component_is_part_of_vector);
    out.add_data_vector(m.u, std::vector<std::string>(3, "displacement"),
                        DataOut<3>::type_dof_data, vec);
    out.add_data_vector(m.v, std::vector<std::string>(3, "velocity"), DataOut<3>::type_dof_data,
                        vec);
    out.add_data_vector(m.u, stress);
    out.build_patches(*m.mapping, m.cfg.degree);
    std::ofstream f(dir + "/" + stem + "." + std::to_string(m.rank) + ".vtu");
    out.write_vtu(f);
    if (m.rank == 0) {
      std::vector<std::string> pieces;
      for (int r = 0; r < m.n_ranks; ++r) pieces.push_back(stem + "." + std::to_string(r) + ".vtu");
      std::ofstream pf(dir + "/" + stem + ".pvtu");
      out.write_pvtu_record(pf, pieces);
    }
  }
  m.u.zero_out_ghost_values();
  m.v.zero_out_ghost_values();
  return stem + ".pvtu";
}

void FemModel::write_surface_ppv(const std::string& dir) const {
  auto& m = *impl_;
  m.tmp = 0;
  for (std::size_t k = 0; k < m.surface_nodes.size(); ++k)
    for (unsigned c = 0; c < 3; ++c) m.tmp.local_element(m.surface_nodes[k][c]) = m.surface_ppv[k];
  m.tmp.update_ghost_values();
  FirstComponent ppv("ppv");
  SelectedFaces out(m.surface_ids);
  out.attach_dof_handler(m.dof);
  out.add_data_vector(m.tmp, ppv);
  out.build_patches(*m.mapping, m.cfg.degree);
  const std::string stem = "surface_ppv";
  std::ofstream f(dir + "/" + stem + "." + std::to_string(m.rank) + ".vtu");
  out.write_vtu(f);
  if (m.rank == 0) {
    std::vector<std::string> pieces;
    for (int r = 0; r < m.n_ranks; ++r) pieces.push_back(stem + "." + std::to_string(r) + ".vtu");
    std::ofstream pf(dir + "/" + stem + ".pvtu");
    out.write_pvtu_record(pf, pieces);
  }
  m.tmp.zero_out_ghost_values();
  m.tmp = 0;
}

double FemModel::memory_bytes() const {
  const auto& m = *impl_;
  double bytes = m.K.memory_consumption() + 5.0 * m.u.memory_consumption() +
                 2.0 * m.a_coef.size() * sizeof(double) + m.dof.memory_consumption() +
                 m.tria.memory_consumption() + m.constraints.memory_consumption() +
                 m.dash.size() * sizeof(Impl::DashNode);
  return Utilities::MPI::sum(bytes, m.comm);
}

void FemModel::describe(std::ostream& out) const {
  const auto& m = *impl_;
  double h_min = 1e300, h_max = 0, cp_max = 0, cs_min = 1e300;
  for (const auto& cell : m.tria.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    // Edge length of the cell: the shortest / longest of its 12 edges.
    for (unsigned e = 0; e < GeometryInfo<3>::lines_per_cell; ++e) {
      const double l = cell->line(e)->diameter();
      h_min = std::min(h_min, l), h_max = std::max(h_max, l);
    }
    cp_max = std::max(cp_max, m.cell_cp[cell->active_cell_index()]);
    cs_min = std::min(cs_min, m.cell_cs[cell->active_cell_index()]);
  }
  h_min = Utilities::MPI::min(h_min, m.comm), h_max = Utilities::MPI::max(h_max, m.comm);
  cp_max = Utilities::MPI::max(cp_max, m.comm), cs_min = Utilities::MPI::min(cs_min, m.comm);
  double f_max = 0;
  bool unbounded = false;
  for (const auto& s : m.sources) {
    const double f = s.history.max_frequency();
    if (f == 0) unbounded = true;
    f_max = std::max(f_max, f);
  }
  const double mem = memory_bytes();
  const unsigned p = m.cfg.degree;
  out << "far field: " << m.tria.n_global_active_cells() << " cells, " << m.dof.n_dofs()
      << " DoFs, FE_Q(" << p << ") on Gauss-Lobatto points, " << m.n_ranks << " rank(s)\n"
      << "  cell edges " << h_min << " .. " << h_max << " m, node spacing ~" << h_max / p
      << " m; c_p max " << cp_max << " m/s, c_s min " << cs_min << " m/s\n";
  if (!m.sources.empty()) {
    if (f_max > 0) {
      const double lambda = cs_min / f_max;
      out << "  source content up to ~" << f_max << " Hz: shortest S wavelength " << lambda
          << " m, " << lambda / (h_max / p) << " points per wavelength (node spacing; "
          << "aim for >= 5 at p >= 2)\n";
    }
    if (unbounded)
      out << "  a source history has unbounded frequency content (step/table): the mesh "
             "resolves up to ~"
          << cs_min / (5 * h_max / p) << " Hz at 5 points per S wavelength\n";
  }
  out << "  dt " << m.dt << " s, critical dt " << m.dt_crit << " s (omega_max " << m.omega_max
      << " rad/s; dashpots and mass damping time-centred), " << m.dash.size()
      << " dashpot nodes on rank 0\n"
      << "  memory ~" << mem / 1048576 << " MiB\n";
}

}  // namespace blastfield::fem
