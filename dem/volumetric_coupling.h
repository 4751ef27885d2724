// The isotropic rock (Rock/Elasticity = isotropic): the paper's face springs have no Poisson
// coupling (C12 = 0, docs/theory/dem.md section 13). Here every intact block also carries the
// volumetric stress lambda theta of its own volumetric strain theta, measured by the normal
// openings of its joints:
//   theta_b = sum over b's faces of the area-weighted mean of delta / L along each axis,
//   W = sum_b lambda V_b theta_b^2 / 2,
// with the normal springs set to 2 mu / L. The force is exactly -dW/du: at each lp point of a
// face a normal tension P = a_i w_i + a_j w_j (a_b = lambda V_b theta_b, w_b the face's weight in
// theta_b), equal and opposite on the two blocks. Long waves then see C11 = lambda + 2 mu,
// C12 = lambda, C44 = mu: the isotropic solid (section 13b). A block with a broken joint drops its
// volumetric stress for good (its W is booked as breakage, never created), so a fully broken block
// is the rigid block of the lattice again.
#pragma once

#include <cstdint>
#include <vector>

#include "dem/block_mesh.h"
#include "dem/block_model.h"
#include "dem/partition.h"
#include "dem/tiled_sum.h"

namespace blastfield::dem {

class VolumetricCoupling {
 public:
  // Weights of the local contacts (`local`: their indices in mesh.faces) from the whole mesh.
  VolumetricCoupling(const BlockMesh& mesh, const std::vector<int>& local, double lambda);

  // The blocks' strains now become theta_b = target[b] (all blocks, global numbering), and
  // block b carries its volumetric stress only if active[b] != 0 and none of its joints is
  // broken. Called at the start (targets 0: the geostatic state is the springs') and after a
  // split (each block keeps its parent's strain, so W and the stresses go on).
  void set_reference(const Contacts& C, const Partition& P, const std::vector<double>& target,
                     const std::vector<double>& active);

  // theta and a of the owned blocks from the lp openings now, a of the ghost blocks by exchange
  // (collective). Adds to `released` the energy of the owned blocks that lost their volumetric
  // stress in this step (a joint of theirs broke), J.
  void update(const Contacts& C, const Partition& P, TiledSum& released);

  // Normal tension per lp point of contact c (local index), N: positive pulls j towards i.
  double tension(std::size_t c) const {
    const double ti = a_[i_[c]] * w_i_[c];
    return j_[c] >= 0 ? ti + a_[j_[c]] * w_j_[c] : ti;
  }
  // Adds the stored energy of the owned blocks to e, J.
  void add_energy(const Partition& P, TiledSum& e) const;
  // Per block (all, global numbering; owned ones valid): the strain and whether it is carried.
  const std::vector<double>& strain() const { return theta_; }
  const std::vector<double>& active() const { return active_; }

  // An upper bound of lambda_max(M^-1/2 K_vol M^-1/2) (Gershgorin on the scaled stiffness, exact
  // for the uniform lattice), 1/s^2; Weyl's inequality adds it to the springs' bound. A block
  // tied to the far field counts twice (its strain shares the tie's opening with the far field,
  // as the tie springs do). The same bits on any number of ranks. Collective.
  double stiffness_bound(const Blocks& B, const Contacts& C, const Partition& P) const;
  // What a tie's lp point (local contact c, a tie) adds to the far field's step bound through its
  // block's strain: the diagonal lambda V w_p sum_q w_q (q: the block's tie lp points) that
  // dominates the rank-one lambda V w w^T, N/m.
  double tie_normal_stiffness(std::size_t c) const {
    return active_[i_[c]] != 0 ? lambda_ * volume_[i_[c]] * w_i_[c] * tie_weights_[i_[c]] : 0.0;
  }

 private:
  double lambda_;
  std::vector<int> i_, j_;            // per local contact
  std::vector<double> w_i_, w_j_;     // weight of one lp point's opening in theta_i, theta_j, 1/m
  std::vector<double> volume_;        // per block, m^3
  std::vector<double> tie_weights_;   // per block: sum of its tie lp points' weights, 1/m
  std::vector<double> theta_ref_;     // per block: sum w delta at zero volumetric strain
  std::vector<double> theta_, a_;     // per block: strain, lambda V theta (0 if not carried)
  std::vector<double> active_;        // per block: 1 while it carries its volumetric stress
  std::vector<double> sum_;           // scratch, per block
  std::vector<std::uint8_t> broken_;  // scratch, per block
  void sum_openings(const Contacts& C, const Partition& P);
  // The weights of a Voronoi mesh's polygon faces (the divergence theorem per block).
  void polygon_weights(const BlockMesh& mesh, const std::vector<int>& local);
};

}  // namespace blastfield::dem
