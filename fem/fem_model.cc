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
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/full_matrix.h>
#include <deal.II/lac/la_parallel_vector.h>
#include <deal.II/lac/petsc_precondition.h>
#include <deal.II/lac/petsc_solver.h>
#include <deal.II/lac/petsc_sparse_matrix.h>
#include <deal.II/lac/petsc_vector.h>
#include <deal.II/lac/solver_control.h>
#include <deal.II/lac/sparsity_tools.h>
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

// A PETSc CG + BoomerAMG solver for one assembled SPD matrix.
struct PetscSolve {
  PETScWrappers::MPI::SparseMatrix A;
  PETScWrappers::PreconditionBoomerAMG amg;
  PETScWrappers::MPI::Vector x, b;
  double built_for = -1;  // the time step the matrix was assembled for (Newmark)

  void init_preconditioner() {
    PETScWrappers::PreconditionBoomerAMG::AdditionalData data;
    data.symmetric_operator = true;
    data.strong_threshold = 0.5;  // 3-D
    amg.initialize(A, data);
  }
  // x = A^-1 b, both as distributed::Vector in the same (contiguous owned) layout; x is the
  // initial guess on entry. Returns the iterations.
  unsigned solve(const Vector& rhs, Vector& sol, double rel_tol, MPI_Comm comm) {
    const unsigned n = rhs.locally_owned_size();
    PetscScalar* p;
    VecGetArray(b, &p);
    for (unsigned i = 0; i < n; ++i) p[i] = rhs.local_element(i);
    VecRestoreArray(b, &p);
    VecGetArray(x, &p);
    for (unsigned i = 0; i < n; ++i) p[i] = sol.local_element(i);
    VecRestoreArray(x, &p);
    const double bn = b.l2_norm();
    if (bn == 0) {
      sol = 0;
      return 0;
    }
    // Stop on the true (unpreconditioned) residual ||b - A x|| <= rel_tol ||b||.
    PetscOptionsSetValue(nullptr, "-blastfield_fem_ksp_norm_type", "unpreconditioned");
    SolverControl control(10000, rel_tol * bn);
    PETScWrappers::SolverCG cg(control, comm);
    cg.set_prefix("blastfield_fem_");
    cg.solve(A, x, b, amg);
    const PetscScalar* q;
    VecGetArrayRead(x, &q);
    for (unsigned i = 0; i < n; ++i) sol.local_element(i) = q[i];
    VecRestoreArrayRead(x, &q);
    return control.last_step();
  }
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
    Eigen::Vector3d f_prev = Eigen::Vector3d::Zero();  // last step's dashpot force, for the ledger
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

  std::vector<unsigned char> component;  // owned dof -> 0, 1, 2
  bool book_initial = false;             // book the initial energy at the next step
  // Rayleigh ledger of the central difference (this rank): the previous step's v(n-1/2).M.v(n+1/2)
  // and v(n+1/2).K beta v(n-1/2), for pairing the damping forces as the sources are paired.
  double damp_mass_prev = 0, damp_stiff_prev = 0;

  // Newmark (average acceleration): vn, an = v, a at t_n; `v` holds (u(n+1) - u(n))/dt, the
  // mid-step velocity, for receivers and PPV (the same contract as the central difference).
  std::unique_ptr<PetscSolve> nm;
  Vector vn, an, up, vp, rhs, fo, fnew;
  bool have_a = false;
  unsigned last_iters = 0;
  unsigned long total_iters = 0;

  // Geostatic pre-stress.
  bool prestressed = false;  // u starts from u0 and f_static acts
  Vector u0, f_static;
  unsigned geo_iters = 0;

  void assemble_operator(const AffineConstraints<double>& cons, double cm, double ck, double cc,
                         PETScWrappers::MPI::SparseMatrix& A) const;
  void add_sources(double time, Vector& f) const;
  void add_dashpots(const Vector& x, Vector& y, double scale) const;
  double local_dot(const Vector& a, const Vector& b) const {
    double s = 0;
    for (unsigned i = 0; i < owned.n_elements(); ++i) s += a.local_element(i) * b.local_element(i);
    return s;
  }
  void step_newmark();
  void solve_geostatic();
  void update_ppv();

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
  bool newmark() const { return cfg.integrator == Integrator::newmark; }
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
  K.vmult(r, u);
  // Pre-stress: r <- K u - f_static; the energies are those of w = u - u0, and el0 = u0.r
  // below turns u.r into w.r.
  double el0 = 0;
  if (prestressed) {
    r -= f_static;
    el0 = local_dot(u0, r);
  }
  if (beta_r > 0) {
    // r = K (u + beta v(n-1/2)); elastic energy from K u separately.
    for (unsigned i = 0; i < n_owned; ++i) el_stiff += u.local_element(i) * r.local_element(i);
    el_stiff -= el0;
    tmp.equ(beta_r, v);
    K.vmult(kv, tmp);
  }
  // External forces f_ext(t_n): r <- K u - f_ext.
  // Work of the sources over the step from n-1 to n, paired as the leapfrog's kinetic term
  // 1/2 v(n-1/2).M.v(n+1/2) needs it: 1/2 dt v(n-1/2).(f(n-1) + f(n)).
  double ext_step = 0, ext_u = 0;
  for (const auto& s : sources) {
    const double h = s.history.value(t);
    const double h_prev = n_steps > 0 ? s.history.value(t - dt) : h;
    if (h == 0 && h_prev == 0) continue;
    for (const auto& [i, g] : s.entries) {
      r.local_element(i) -= h * g;
      ext_step += 0.5 * (h + h_prev) * g * v.local_element(i);
      ext_u += h * g * (u.local_element(i) - (prestressed ? u0.local_element(i) : 0.0));
    }
  }
  if (prestressed) el0 = local_dot(u0, r);
  double damp_stiff = 0;
  if (beta_r > 0) {
    // kv = K (beta v): dissipation ~ v.beta K v, then add into r.
    for (unsigned i = 0; i < n_owned; ++i) {
      damp_stiff += v.local_element(i) * kv.local_element(i);
      r.local_element(i) += kv.local_element(i);
    }
  }
  // Dashpot nodes: v(n+1/2) = P (Q v(n-1/2) - dt r).
  // Rayleigh work, paired as the leapfrog's kinetic term 1/2 v(n-1/2).M.v(n+1/2) needs it (as
  // the sources and dashpots are): 1/2 dt v(n-1/2).(f_d(n-1) + f_d(n)), with the mass part
  // f_d(n) = -alpha M (v(n-1/2) + v(n+1/2))/2 (time-centred) and the stiffness part
  // f_d(n) = -beta K v(n-1/2) (lagged); vv = v(n-1/2).M.v(n-1/2). The first step (or the first
  // after set_initial_state) takes f_d(n-1) = f_d(n), as the sources do.
  const bool first = n_steps == 0 || book_initial;
  double kin = 0, bnd = 0, damp = 0, el = 0, vv = 0;
  for (auto& d : dash) {
    Eigen::Vector3d vo, f;
    for (unsigned c = 0; c < 3; ++c) vo[c] = v.local_element(d.idx[c]), f[c] = -r.local_element(d.idx[c]);
    d.v_new = d.P * (d.Q * vo + dt * f);
    kin += d.m * vo.dot(d.v_new);
    const Eigen::Vector3d vm = 0.5 * (vo + d.v_new);
    // Dashpot force at n is -C vm; its work from n-1 to n is 1/2 dt v(n-1/2).(f(n-1) + f(n)).
    const Eigen::Vector3d f_dash = -(d.C * vm);
    bnd -= 0.5 * dt * vo.dot(d.f_prev + f_dash);
    d.f_prev = f_dash;
    vv += d.m * vo.squaredNorm();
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
      vv += mi * vo * vo;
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
  // el summed u.(K u - f_ext [+ beta K v]); restore 1/2 u.K.u.
  elastic = beta_r > 0 ? 0.5 * el_stiff : 0.5 * (el - el0 + ext_u);
  kinetic = 0.5 * kin;
  if (alpha_r > 0) damp = 0.25 * dt * alpha_r * (kin + 2 * vv + (first ? kin : damp_mass_prev));
  if (beta_r > 0) {
    damp += 0.5 * dt * (damp_stiff + (first ? damp_stiff : damp_stiff_prev));
    damp_stiff_prev = 0;  // v(n+1/2).K beta v(n-1/2), for the next step
    for (unsigned i = 0; i < n_owned; ++i) damp_stiff_prev += v.local_element(i) * kv.local_element(i);
  }
  damp_mass_prev = kin;
  // The initial state (set_initial_state) is booked as the energy that balances its first step.
  if (book_initial) external += kinetic + elastic + damp + bnd - dt * ext_step, book_initial = false;
  boundary += bnd;
  damping += damp;
  external += dt * ext_step;
  update_ppv();
  t += dt;
  ++n_steps;
}

void FemModel::Impl::update_ppv() {
  for (std::size_t k = 0; k < surface_nodes.size(); ++k) {
    const auto& n = surface_nodes[k];
    const double a = v.local_element(n[0]), b = v.local_element(n[1]), c = v.local_element(n[2]);
    surface_ppv[k] = std::max(surface_ppv[k], std::sqrt(a * a + b * b + c * c));
  }
}

// A = cm M + ck K + cc C_dash (M the Gauss-Lobatto lumped mass, K on Gauss-Lobatto points as the
// matrix-free operator, C_dash the Lysmer dashpots as in the explicit scheme), condensed with
// `cons` (constrained rows get a diagonal entry).
void FemModel::Impl::assemble_operator(const AffineConstraints<double>& cons, double cm, double ck,
                                       double cc, PETScWrappers::MPI::SparseMatrix& A) const {
  DynamicSparsityPattern dsp(relevant);
  DoFTools::make_sparsity_pattern(dof, dsp, cons, false);
  SparsityTools::distribute_sparsity_pattern(dsp, owned, comm, relevant);
  A.reinit(owned, owned, dsp, comm);
  const unsigned p = cfg.degree, dpc = fe->n_dofs_per_cell();
  FEValues<3> fv(*mapping, *fe, QGaussLobatto<3>(p + 1),
                 update_values | update_gradients | update_JxW_values);
  FEFaceValues<3> ff(*mapping, *fe, QGaussLobatto<2>(p + 1),
                     update_values | update_normal_vectors | update_JxW_values);
  FullMatrix<double> cmat(dpc, dpc);
  std::vector<types::global_dof_index> dofs(dpc);
  std::vector<unsigned> comp(dpc);
  for (unsigned i = 0; i < dpc; ++i) comp[i] = fe->system_to_component_index(i).first;
  std::vector<Tensor<1, 3>> grad(dpc);
  std::vector<double> val(dpc);
  for (const auto& cell : dof.active_cell_iterators()) {
    if (!cell->is_locally_owned()) continue;
    fv.reinit(cell);
    cmat = 0;
    const unsigned ci = cell->active_cell_index();
    const double l = cell_lambda[ci], mu = cell_mu[ci], rho = cell_rho[ci];
    for (unsigned q = 0; q < fv.n_quadrature_points; ++q) {
      const double w = fv.JxW(q);
      for (unsigned i = 0; i < dpc; ++i) {
        grad[i] = fv.shape_grad_component(i, q, comp[i]);
        val[i] = fv.shape_value_component(i, q, comp[i]);
      }
      for (unsigned i = 0; i < dpc; ++i) {
        const unsigned a = comp[i];
        for (unsigned j = 0; j < dpc; ++j) {
          const unsigned b = comp[j];
          double kij = l * grad[i][a] * grad[j][b] + mu * grad[i][b] * grad[j][a];
          if (a == b) kij += mu * (grad[i] * grad[j]);
          double mij = a == b ? rho * val[i] * val[j] : 0.0;
          cmat(i, j) += (ck * kij + cm * mij) * w;
        }
      }
    }
    if (cc != 0 && cell->at_boundary())
      for (unsigned f = 0; f < GeometryInfo<3>::faces_per_cell; ++f) {
        if (!cell->face(f)->at_boundary() ||
            boundary_type(cell->face(f)->boundary_id()) != BoundaryType::absorbing)
          continue;
        ff.reinit(cell, f);
        const double cp = cell_cp[ci], cs = cell_cs[ci];
        for (unsigned q = 0; q < ff.n_quadrature_points; ++q) {
          const Tensor<1, 3> n = ff.normal_vector(q);
          for (unsigned i = 0; i < dpc; ++i) {
            if (!fe->has_support_on_face(i, f)) continue;
            const double Ni = ff.shape_value_component(i, q, comp[i]);
            if (std::abs(Ni) < 1e-12) continue;
            for (unsigned j = 0; j < dpc; ++j) {
              if (!fe->has_support_on_face(j, f)) continue;
              const double Nj = ff.shape_value_component(j, q, comp[j]);
              if (std::abs(Nj) < 1e-12) continue;
              const unsigned a = comp[i], b = comp[j];
              cmat(i, j) += cc * Ni * Nj * ff.JxW(q) * rho *
                            (cp * n[a] * n[b] + cs * ((a == b ? 1.0 : 0.0) - n[a] * n[b]));
            }
          }
        }
      }
    cell->get_dof_indices(dofs);
    cons.distribute_local_to_global(cmat, dofs, A);
  }
  A.compress(VectorOperation::add);
}

void FemModel::Impl::add_sources(double time, Vector& f) const {
  for (const auto& s : sources) {
    const double h = s.history.value(time);
    if (h == 0) continue;
    for (const auto& [i, g] : s.entries) f.local_element(i) += h * g;
  }
}

void FemModel::Impl::add_dashpots(const Vector& x, Vector& y, double scale) const {
  for (const auto& d : dash) {
    Eigen::Vector3d xv;
    for (unsigned c = 0; c < 3; ++c) xv[c] = x.local_element(d.idx[c]);
    const Eigen::Vector3d cx = d.C * xv;
    for (unsigned c = 0; c < 3; ++c) y.local_element(d.idx[c]) += scale * cx[c];
  }
}

// Average acceleration: M a(n+1) + C v(n+1) + K u(n+1) = f(n+1) with
// u(n+1) = u(n) + dt v(n) + dt^2/4 (a(n) + a(n+1)), v(n+1) = v(n) + dt/2 (a(n) + a(n+1)),
// C = alpha M + beta_R K + C_dash. Exact discrete balance: Delta(1/2 v.M.v + 1/2 u.K.u) =
// dt vbar.(fbar - C vbar), vbar = (v(n) + v(n+1))/2.
void FemModel::Impl::step_newmark() {
  const unsigned n_owned = owned.n_elements();
  const double gam = 0.5, bet = 0.25;
  const double al = cfg.rayleigh_alpha(), br = cfg.rayleigh_beta();
  if (!nm) {
    nm = std::make_unique<PetscSolve>();
    for (auto* x : {&vn, &an, &up, &vp, &rhs, &fo, &fnew}) x->reinit(u);
    vn = v;
    have_a = false;
  }
  if (nm->built_for != dt) {
    assemble_operator(constraints, 1 + gam * dt * al, bet * dt * dt + gam * dt * br, gam * dt,
                      nm->A);
    nm->x.reinit(owned, comm), nm->b.reinit(owned, comm);
    nm->init_preconditioner();
    nm->built_for = dt;
  }
  // Forces at t_n (dynamic sources, plus the constant pre-stress loads).
  fo = 0;
  add_sources(t, fo);
  if (!have_a) {
    // a(n) = M^-1 (f - K (u + beta_R v) - alpha M v - C_dash v); the initial energy.
    tmp.equ(br, vn);
    tmp += u;
    K.vmult(r, tmp);
    rhs = fo;
    if (prestressed) rhs += f_static;
    rhs -= r;
    add_dashpots(vn, rhs, -1);
    for (unsigned i = 0; i < n_owned; ++i)
      an.local_element(i) = free_dof[i] ? rhs.local_element(i) / mass.local_element(i) -
                                              al * vn.local_element(i)
                                        : 0.0;
    have_a = true;
    if (book_initial) {
      tmp = u;
      if (prestressed) tmp -= u0;
      K.vmult(r, tmp);
      double e = 0.5 * local_dot(tmp, r);
      for (unsigned i = 0; i < n_owned; ++i)
        e += 0.5 * mass.local_element(i) * vn.local_element(i) * vn.local_element(i);
      external += e;
      book_initial = false;
    }
  }
  // Predictors and the right-hand side.
  for (unsigned i = 0; i < n_owned; ++i) {
    const double ui = u.local_element(i), vi = vn.local_element(i), ai = an.local_element(i);
    up.local_element(i) = ui + dt * vi + dt * dt * (0.5 - bet) * ai;
    vp.local_element(i) = vi + dt * (1 - gam) * ai;
  }
  tmp.equ(br, vp);
  tmp += up;
  K.vmult(r, tmp);
  fnew = 0;
  add_sources(t + dt, fnew);
  for (unsigned i = 0; i < n_owned; ++i)
    rhs.local_element(i) =
        free_dof[i] ? fnew.local_element(i) + (prestressed ? f_static.local_element(i) : 0.0) -
                          r.local_element(i) - al * mass.local_element(i) * vp.local_element(i)
                    : 0.0;
  add_dashpots(vp, rhs, -1);
  Vector& a_new = tmp;
  a_new = an;
  last_iters = nm->solve(rhs, a_new, cfg.solver_tolerance, comm);
  total_iters += last_iters;
  // Update; vbar into v.
  double bnd = 0, damp = 0, ext = 0, kin = 0;
  for (unsigned i = 0; i < n_owned; ++i) {
    const double ai = a_new.local_element(i);
    const double un = up.local_element(i) + bet * dt * dt * ai;
    const double vnew = vp.local_element(i) + gam * dt * ai;
    const double vbar = 0.5 * (vn.local_element(i) + vnew);
    ext += dt * vbar * 0.5 * (fo.local_element(i) + fnew.local_element(i));
    damp += dt * al * mass.local_element(i) * vbar * vbar;
    kin += 0.5 * mass.local_element(i) * vnew * vnew;
    v.local_element(i) = vbar;
    u.local_element(i) = un;
    vn.local_element(i) = vnew;
    an.local_element(i) = ai;
  }
  // Dashpot and stiffness-damping dissipation of vbar.
  for (const auto& d : dash) {
    Eigen::Vector3d vb;
    for (unsigned c = 0; c < 3; ++c) vb[c] = v.local_element(d.idx[c]);
    bnd += dt * vb.dot(d.C * vb);
  }
  if (br > 0) {
    K.vmult(r, v);
    damp += dt * br * local_dot(v, r);
  }
  // Elastic energy 1/2 w.K.w, w = u - u0.
  tmp = u;
  if (prestressed) tmp -= u0;
  K.vmult(r, tmp);
  elastic = 0.5 * local_dot(tmp, r);
  kinetic = kin;
  boundary += bnd;
  damping += damp;
  external += ext;
  update_ppv();
  t += dt;
  ++n_steps;
}

// Static gravity load with the absorbing faces supported (box: rollers, fixed bottom).
void FemModel::Impl::solve_geostatic() {
  const unsigned n_owned = owned.n_elements();
  AffineConstraints<double> sc(relevant);
  DoFTools::make_hanging_node_constraints(dof, sc);
  for (const auto id : tria.get_boundary_ids()) {
    const BoundaryType bt = boundary_type(id);
    bool all = bt == BoundaryType::fixed, normal = false;
    if (cfg.mesh == MeshKind::box && id < 6) {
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

FemModel::FemModel(const FemConfig& config, MPI_Comm comm)
    : impl_(std::make_unique<Impl>(config, comm)) {
  auto& m = *impl_;
  m.make_mesh();
  m.set_up_materials();
  m.set_up_dofs();
  m.set_up_mass_and_boundaries();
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

namespace {
// One .vtu piece per rank and, on rank 0, the .pvtu record that joins them.
template <int patch_dim>
void write_pieces(const DataOutInterface<patch_dim, 3>& out, const std::string& dir,
                  const std::string& stem, int rank, int n_ranks) {
  std::ofstream f(dir + "/" + stem + "." + std::to_string(rank) + ".vtu");
  out.write_vtu(f);
  if (rank != 0) return;
  std::vector<std::string> pieces;
  for (int r = 0; r < n_ranks; ++r) pieces.push_back(stem + "." + std::to_string(r) + ".vtu");
  std::ofstream pf(dir + "/" + stem + ".pvtu");
  out.write_pvtu_record(pf, pieces);
}
}  // namespace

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
    write_pieces(out, dir, stem, m.rank, m.n_ranks);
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
  write_pieces(out, dir, "surface_ppv", m.rank, m.n_ranks);
  m.tmp.zero_out_ghost_values();
  m.tmp = 0;
}

double FemModel::memory_bytes() const {
  const auto& m = *impl_;
  double bytes = m.K.memory_consumption() + 5.0 * m.u.memory_consumption() +
                 2.0 * m.a_coef.size() * sizeof(double) + m.dof.memory_consumption() +
                 m.tria.memory_consumption() + m.constraints.memory_consumption() +
                 m.dash.size() * sizeof(Impl::DashNode) +
                 (m.nm ? m.nm->A.memory_consumption() + 7.0 * m.u.memory_consumption() : 0.0);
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
          << " m, " << lambda / (h_min / p) << " .. " << lambda / (h_max / p)
          << " points per wavelength in the smallest .. largest cells (node spacing; "
          << "aim for >= 5 at p >= 2)\n";
    }
    if (unbounded)
      out << "  a source history has unbounded frequency content (step/table): the mesh "
             "resolves up to ~"
          << cs_min / (5 * h_max / p) << " Hz at 5 points per S wavelength\n";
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
