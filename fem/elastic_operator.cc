#include "fem/elastic_operator.h"

#include <deal.II/base/mpi.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/fe/mapping.h>
#include <deal.II/matrix_free/fe_evaluation.h>
#include <deal.II/matrix_free/matrix_free.h>

#include <stdexcept>

#include "fem/exact_sums.h"

namespace blastfield::fem {

using namespace dealii;

struct ElasticOperator::Impl {
  MatrixFree<3, double> mf;
  unsigned degree = 1;
  // Per cell batch (no SIMD in Debian's deal.II, but stay general).
  std::vector<VectorizedArray<double>> lambda, mu;
  bool with_lambda = true;  // false for one vmult: K_mu
  // The cell contributions go on a grid (exact_sums.h) so that dst does not depend on the
  // partition. One grid per operator form (K, K_mu: their sizes differ), from the largest
  // contribution of the last product; 0 before the first.
  double grid[2] = {0, 0};
  double current_grid = 0;  // the one this product uses
  mutable double largest = 0;  // this rank's largest |contribution| in this product

  // The cell's contributions onto current_grid; largest keeps the largest |value| seen.
  void round_to_grid(VectorizedArray<double>* d, unsigned n, unsigned lanes) const {
    const double g = current_grid;
    if constexpr (VectorizedArray<double>::size() == 1) {
      double* x = &d[0][0];  // contiguous: a loop the compiler vectorizes
      double big = 0;
      for (unsigned i = 0; i < n; ++i) {
        const double a = std::abs(x[i]);
        big = a > big ? a : big;
        x[i] = on_grid(x[i], g);
      }
      largest = std::max(largest, big);
    } else {
      for (unsigned i = 0; i < n; ++i)
        for (unsigned v = 0; v < lanes; ++v) {
          largest = std::max(largest, std::abs(d[i][v]));
          d[i][v] = on_grid(d[i][v], g);
        }
    }
  }

  template <int p>
  void apply(const MatrixFree<3, double>& data, Vector& dst, const Vector& src,
             const std::pair<unsigned, unsigned>& range) const {
    FEEvaluation<3, p, p + 1, 3, double> phi(data);
    for (unsigned cell = range.first; cell < range.second; ++cell) {
      phi.reinit(cell);
      phi.read_dof_values(src);
      phi.evaluate(EvaluationFlags::gradients);
      const VectorizedArray<double> l = with_lambda ? lambda[cell] : VectorizedArray<double>(0.),
                                    m2 = 2.0 * mu[cell];
      for (unsigned q = 0; q < phi.n_q_points; ++q) {
        const SymmetricTensor<2, 3, VectorizedArray<double>> e = phi.get_symmetric_gradient(q);
        SymmetricTensor<2, 3, VectorizedArray<double>> s = m2 * e;
        const VectorizedArray<double> tr = l * trace(e);
        for (unsigned d = 0; d < 3; ++d) s[d][d] += tr;
        phi.submit_symmetric_gradient(s, q);
      }
      phi.integrate(EvaluationFlags::gradients);
      round_to_grid(phi.begin_dof_values(), phi.dofs_per_cell,
                    data.n_active_entries_per_cell_batch(cell));
      phi.distribute_local_to_global(dst);
    }
  }
};

ElasticOperator::ElasticOperator() : impl_(std::make_unique<Impl>()) {}
ElasticOperator::~ElasticOperator() = default;

void ElasticOperator::reinit(const Mapping<3, 3>& mapping, const DoFHandler<3, 3>& dof_handler,
                             const AffineConstraints<double>& constraints, unsigned degree,
                             const std::vector<double>& lambda, const std::vector<double>& mu) {
  if (degree < 1 || degree > 4) throw std::invalid_argument("ElasticOperator: degree 1..4");
  impl_->degree = degree;
  typename MatrixFree<3, double>::AdditionalData data;
  data.tasks_parallel_scheme = MatrixFree<3, double>::AdditionalData::none;
  data.mapping_update_flags = update_gradients | update_JxW_values;
  impl_->mf.reinit(mapping, dof_handler, constraints, QGaussLobatto<1>(degree + 1), data);
  const unsigned n_batches = impl_->mf.n_cell_batches();
  impl_->lambda.assign(n_batches, VectorizedArray<double>(0.));
  impl_->mu.assign(n_batches, VectorizedArray<double>(0.));
  for (unsigned b = 0; b < n_batches; ++b)
    for (unsigned v = 0; v < impl_->mf.n_active_entries_per_cell_batch(b); ++v) {
      const auto cell = impl_->mf.get_cell_iterator(b, v);
      impl_->lambda[b][v] = lambda[cell->active_cell_index()];
      impl_->mu[b][v] = mu[cell->active_cell_index()];
    }
}

void ElasticOperator::initialize_dof_vector(Vector& v) const { impl_->mf.initialize_dof_vector(v); }

void ElasticOperator::vmult(Vector& dst, const Vector& src, bool with_lambda) const {
  Impl& m = *impl_;
  m.with_lambda = with_lambda;
  double& grid = m.grid[with_lambda ? 0 : 1];
  // Up to 2^3 terms per entry (8 cells at a vertex), and
  // 4 x headroom for growth since the grid was set. A product whose contributions outgrew its
  // grid is done again on a coarser one; a grid much coarser than needed (contributions that
  // fell) is refined for the next product. Both decisions use the global largest contribution,
  // so every rank takes them alike. (The first product is a probe: its grid is unknown.)
  for (;;) {
    m.current_grid = grid > 0 ? grid : 1.0;
    m.largest = 0;
    apply_once(dst, src);
    const double largest = Utilities::MPI::max(m.largest, dst.get_mpi_communicator());
    if (largest == 0) break;
    const double need = exact_sum_grid(largest, 3);
    const bool exact = grid >= need;
    if (!exact || grid > 64 * need) grid = 4 * need;
    if (exact) break;
  }
  m.with_lambda = true;
}

void ElasticOperator::apply_once(Vector& dst, const Vector& src) const {
  switch (impl_->degree) {
    case 1:
      impl_->mf.cell_loop(&Impl::apply<1>, impl_.get(), dst, src, true);
      break;
    case 2:
      impl_->mf.cell_loop(&Impl::apply<2>, impl_.get(), dst, src, true);
      break;
    case 3:
      impl_->mf.cell_loop(&Impl::apply<3>, impl_.get(), dst, src, true);
      break;
    case 4:
      impl_->mf.cell_loop(&Impl::apply<4>, impl_.get(), dst, src, true);
      break;
  }
}

std::size_t ElasticOperator::memory_consumption() const {
  return impl_->mf.memory_consumption() + 2 * impl_->lambda.size() * sizeof(double);
}

}  // namespace blastfield::fem
