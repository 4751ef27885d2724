#include "bench/fem_bench.h"

#include <deal.II/base/quadrature_lib.h>
#include <deal.II/distributed/tria.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/fe/fe_system.h>
#include <deal.II/fe/mapping_q.h>
#include <deal.II/grid/grid_generator.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/la_parallel_vector.h>
#include <deal.II/matrix_free/fe_evaluation.h>
#include <deal.II/matrix_free/matrix_free.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <vector>

#include "fem/elastic_operator.h"
#include "fem/fem_model.h"

namespace blastfield {

namespace {

using namespace dealii;
using Vec = LinearAlgebra::distributed::Vector<double>;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Wall seconds of `steps` calls of f, median of 5 repeats after one warm-up call.
template <class F>
double time_median(MPI_Comm comm, unsigned steps, F&& f) {
  f();
  std::vector<double> walls;
  for (int rep = 0; rep < 5; ++rep) {
    MPI_Barrier(comm);
    const double t0 = now();
    for (unsigned s = 0; s < steps; ++s) f();
    MPI_Barrier(comm);
    walls.push_back(now() - t0);
  }
  return median(walls);
}

// The plain deal.II matrix-free elasticity operator: FE_Q(p)^3, QGauss(p + 1), lambda and mu
// constant, dst = K src through FEEvaluation (symmetric gradients), as in the tutorials.
template <int p>
struct PlainElasticity {
  MatrixFree<3, double> mf;
  double lambda, mu;
  void local(const MatrixFree<3, double>& data, Vec& dst, const Vec& src,
             const std::pair<unsigned, unsigned>& range) const {
    FEEvaluation<3, p, p + 1, 3, double> phi(data);
    const VectorizedArray<double> l = lambda, m2 = 2 * mu;
    for (unsigned cell = range.first; cell < range.second; ++cell) {
      phi.reinit(cell);
      phi.gather_evaluate(src, EvaluationFlags::gradients);
      for (unsigned q = 0; q < phi.n_q_points; ++q) {
        const auto e = phi.get_symmetric_gradient(q);
        auto s = m2 * e;
        const auto tr = l * trace(e);
        for (unsigned d = 0; d < 3; ++d) s[d][d] += tr;
        phi.submit_symmetric_gradient(s, q);
      }
      phi.integrate_scatter(EvaluationFlags::gradients, dst);
    }
  }
  void vmult(Vec& dst, const Vec& src) const { mf.cell_loop(&PlainElasticity::local, this, dst, src, true); }
};

template <int p>
io::Json plain_baseline(MPI_Comm comm, unsigned n, unsigned steps, double& rate_out) {
  parallel::distributed::Triangulation<3> tria(comm);
  GridGenerator::subdivided_hyper_rectangle(tria, {n, n, n}, Point<3>(0, 0, 0), Point<3>(n, n, n));
  const FE_Q<3> fe_q(p);
  FESystem<3> fe(fe_q, 3);
  DoFHandler<3> dof(tria);
  dof.distribute_dofs(fe);
  AffineConstraints<double> constraints;
  constraints.close();
  MappingQ<3> mapping(1);
  PlainElasticity<p> op;
  const fem::Material mat;
  op.lambda = mat.lambda(), op.mu = mat.mu();
  typename MatrixFree<3, double>::AdditionalData data;
  data.tasks_parallel_scheme = MatrixFree<3, double>::AdditionalData::none;
  data.mapping_update_flags = update_gradients | update_JxW_values;
  op.mf.reinit(mapping, dof, constraints, QGauss<1>(p + 1), data);
  Vec src, dst;
  op.mf.initialize_dof_vector(src);
  op.mf.initialize_dof_vector(dst);
  for (unsigned i = 0; i < src.locally_owned_size(); ++i) src.local_element(i) = 1e-6 * std::sin(0.37 * i);
  const double wall = time_median(comm, steps, [&] { op.vmult(dst, src); });
  int n_ranks = 1;
  MPI_Comm_size(comm, &n_ranks);
  rate_out = double(dof.n_dofs()) * steps / wall / n_ranks;
  io::Json j = io::Json::object();
  j.set("what", "plain deal.II matrix-free elasticity vmult: FE_Q(p)^3, QGauss(p+1), FEEvaluation");
  j.set("n_dofs", (unsigned long)dof.n_dofs()).set("vmults", steps).set("wall_seconds_median", wall);
  j.set("dof_vmults_per_s_per_core", rate_out);
  return j;
}

}  // namespace

io::Json fem_bench_figures(MPI_Comm comm) {
  int n_ranks = 1;
  MPI_Comm_size(comm, &n_ranks);
  const double t_start = now();
  io::Json out = io::Json::object();
  out.set("what", "far field: whole explicit step (matrix-free K u, central-difference update, "
                  "time-centred dashpots on 5 sides, energy ledger, PPV) vs a plain deal.II "
                  "matrix-free elasticity vmult; box meshes >= 1e6 DoFs; medians of 5");
  out.set("n_ranks", n_ranks);
  auto degrees = io::Json::array();
  for (unsigned p : {1u, 2u}) {
    // p = 1: 69^3 cells -> 70^3 x 3 = 1.03e6 DoFs; p = 2: 35^3 cells -> 71^3 x 3 = 1.07e6.
    const unsigned n = p == 1 ? 69 : 35;
    const unsigned steps = 20;
    fem::FemConfig c;
    c.mesh = fem::MeshKind::box;
    c.domain_min = {0, 0, 0};
    c.domain_max = {double(n), double(n), double(n)};
    c.subdivisions = {n, n, n};
    c.degree = p;
    const double t0 = now();
    fem::FemModel model(c, comm);
    const double setup = now() - t0;
    // A non-zero state so that the dashpots and updates do real work.
    model.set_initial_state([](const std::array<double, 3>& x, double, std::array<double, 3>& u,
                               std::array<double, 3>& v) {
      u = {1e-6 * std::sin(0.3 * x[0]), 1e-6 * std::cos(0.2 * x[1]), 1e-6 * std::sin(0.1 * x[2])};
      v = {1e-3 * std::cos(0.3 * x[2]), 0, 1e-3 * std::sin(0.2 * x[0])};
    });
    const double wall = time_median(comm, steps, [&] { model.step(); });
    const double rate = double(model.n_dofs()) * steps / wall / n_ranks;

    double base_rate = 0;
    io::Json base = p == 1 ? plain_baseline<1>(comm, n, steps, base_rate)
                           : plain_baseline<2>(comm, n, steps, base_rate);
    io::Json d = io::Json::object();
    d.set("degree", p).set("cells", (unsigned long)model.n_cells());
    d.set("n_dofs", (unsigned long)model.n_dofs()).set("setup_seconds", setup);
    d.set("steps", steps).set("wall_seconds_median", wall);
    d.set("dof_steps_per_s_per_core", rate);
    d.set("baseline", base);
    d.set("step_over_baseline_vmult", rate / base_rate);
    degrees.push(d);
  }
  out.set("degrees", degrees);
  out.set("total_seconds", now() - t_start);
  return out;
}

}  // namespace blastfield
