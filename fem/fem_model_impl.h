// Private to fem/: the state of a far-field model (FemModel::Impl) shared by the files that
// implement it: set-up and receivers (fem_model.cc), the central-difference step
// (central_difference.cc), the implicit Newmark step (newmark.cc), the geostatic pre-stress
// (geostatic.cc), ParaView output (fem_output.cc) and the point ties of a coupled interface
// (far_field_interface.cc). Not included outside fem/.
#pragma once

#include "fem/fem_model.h"

#include <deal.II/base/index_set.h>
#include <deal.II/base/mpi.h>
#include <deal.II/base/mpi_remote_point_evaluation.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>

#include <map>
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
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>

#include "fem/elastic_operator.h"
#include "io/exact_sum.h"
#include "io/input_error.h"

namespace blastfield::fem {

using namespace dealii;
using Vector = LinearAlgebra::distributed::Vector<double>;

std::string point_str(const Point<3>& p);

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

struct FemModel::Impl {
  FemConfig cfg;
  MPI_Comm comm;
  int rank = 0, n_ranks = 1;
  parallel::distributed::Triangulation<3> tria;
  double vertex_grid = 0;  // box meshes: their vertices' binary grid (graded_mesh.h), m; else 0
  std::unique_ptr<MappingQ<3>> mapping;
  std::unique_ptr<FESystem<3>> fe;
  DoFHandler<3> dof;
  AffineConstraints<double> constraints;
  IndexSet owned, relevant;
  ElasticOperator K;
  std::vector<double> cell_lambda, cell_mu, cell_rho, cell_cp, cell_cs;
  struct CellFigures {
    double h_min, h_max, cp_max, cs_min;  // edges (m), wave speeds (m/s)
    double f_coarsest, f_finest;          // Hz at 5 nodes per S wavelength
  } cells{};                              // over all ranks (measure_cells)

  mutable Vector u, v, r, tmp, mass, kv;
  // K u of the last step (stiffness damping), so that the next step gets K u and beta K v from
  // one product K (u + beta v): ku_step is the step it belongs to, ku_dt that step's length.
  mutable Vector ku;
  unsigned long ku_step = ~0ul;
  double ku_dt = 0;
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
  double kinetic = 0, elastic = 0, damping = 0, boundary = 0, external = 0;  // Newmark, this rank
  // The central difference's ledger (this rank), summed exactly (io/exact_sum.h), so that its
  // rows are the same bits on any number of ranks: the dof numbering itself depends on the
  // partition. Boundary, external and tie work go in term by term as they come. The Rayleigh
  // damping's work is kept per dof (damp_work, since t = 0) and summed at a row; each step
  // already adds the share of the next step's trapezoid that its own velocities fix
  // (damp_ahead: that share of the last energy step, taken off at the row). Kinetic and elastic
  // energy are summed on energy steps only (request_energy).
  bool energy_step = true;  // sum the row's terms during the next step
  bool row_ready = false;   // the last step did
  io::ExactSum kinetic_x, elastic_x, damp_ahead_x, boundary_x, external_x;
  std::vector<double> damp_work;  // per owned dof, J (with Rayleigh damping)
  io::ExactSum damping_this_rank() const;  // the damping work to the last energy step

  std::unique_ptr<Utilities::MPI::RemotePointEvaluation<3>> rpe;
  std::vector<Point<3>> receiver_points;

  std::vector<unsigned char> component;  // owned dof -> 0, 1, 2
  bool book_initial = false;             // book the initial energy at the next step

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

  // Point ties (far_field_interface.cc). Each tie point lies in exactly one locally owned cell
  // of exactly one rank; `index` is its place in cfg.ties.
  struct Tie {
    unsigned index;
    std::vector<types::global_dof_index> dofs;  // of its cell
    // The dofs with N_i != 0 (a point on a face: a third of the cell's), each with its
    // component, its local index in the vectors (owned or ghost) and, if it is constrained, its
    // masters (local index, weight) in the constraint's order: G and G^T without looking up
    // global indices or constraints every step.
    struct Entry {
      unsigned component, local;
      double shape;
      std::vector<std::pair<unsigned, double>> masters;  // empty: not constrained
    };
    std::vector<Entry> entries;
  };
  std::vector<Tie> ties;
  Vector tie_force;  // G^T (f - f(t = 0)): this step's tie forces on the nodes
  std::vector<unsigned> tie_dofs;  // owned dofs (local index) that tie forces can reach
  bool has_tie_force = false;
  // This rank's work of the tie forces on the far field, J, and the share of the next step's
  // trapezoid 1/2 dt v(n+1/2).F(n) that this step fixes.
  io::ExactSum tie_work, tie_ahead;
  void set_up_ties();
  // For each point, the cell that holds it among the cells this rank knows (owned and ghost),
  // and the point in that cell's unit cell. Of several, the one with the smallest id: every
  // rank that knows them makes the same choice, so a point is claimed by one owner; std::
  // nullopt where no known cell holds the point (far_field_interface.cc).
  std::vector<std::optional<std::pair<Triangulation<3>::active_cell_iterator, Point<3>>>> locate(
      const std::vector<Point<3>>& points) const;
  // y += factor G^T k G x (x is distributed and ghosted here).
  void add_tie_stiffness(Vector& x, Vector& y, double factor) const;
  // Values of x at the tie points (3 per point, every point, the same on all ranks).
  std::vector<double> values_at_ties(Vector& x) const;
  // f (3 per point) onto the nodes: y = G^T f (y is zeroed first; with zero_ties_only, only at
  // tie_dofs: for a y that held nothing else, such as tie_force).
  void spread_from_ties(const std::vector<double>& f, Vector& y, bool zero_ties_only = false) const;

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
    if (cfg.hole.enabled && id == hole_boundary_id) return false;  // the tie surface
    return boundary_type(id) == BoundaryType::free;
  }

  void make_mesh();
  void make_mesh_with_hole();
  void adopt_box_mesh(Triangulation<3>& serial);
  void measure_cells();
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

}  // namespace blastfield::fem
