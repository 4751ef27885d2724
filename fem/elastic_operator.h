// The matrix-free isotropic elasticity operator K (MatrixFree/FEEvaluation, the step-48 pattern)
// on FESystem(FE_Q(GL(p+1)), 3) with Gauss-Lobatto quadrature. The only translation unit of fem/
// that includes deal.II's matrix-free headers.
#pragma once

#include <deal.II/base/types.h>
#include <deal.II/lac/affine_constraints.h>
#include <deal.II/lac/la_parallel_vector.h>

#include <memory>
#include <vector>

namespace dealii {
template <int dim, int spacedim>
class DoFHandler;
template <int dim, int spacedim>
class Mapping;
}  // namespace dealii

namespace blastfield::fem {

class ElasticOperator {
 public:
  using Vector = dealii::LinearAlgebra::distributed::Vector<double>;
  ElasticOperator();
  ~ElasticOperator();
  // lambda, mu indexed by active_cell_index().
  void reinit(const dealii::Mapping<3, 3>& mapping, const dealii::DoFHandler<3, 3>& dof_handler,
              const dealii::AffineConstraints<double>& constraints, unsigned degree,
              const std::vector<double>& lambda, const std::vector<double>& mu);
  void initialize_dof_vector(Vector& v) const;
  // dst = K src (dst is overwritten; constrained entries of dst are zero). With_lambda false:
  // K_mu, the same operator with lambda = 0 (the stress 2 mu eps alone). The cell contributions
  // are summed exactly (exact_sums.h), so dst is the same on any partition. Collective.
  void vmult(Vector& dst, const Vector& src, bool with_lambda = true) const;
  std::size_t memory_consumption() const;

 private:
  void apply_once(Vector& dst, const Vector& src) const;  // one cell loop on the current grid
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace blastfield::fem
