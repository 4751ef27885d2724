#include "dem/volumetric_coupling.h"

#include <mpi.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>

#include "dem/vec3.h"

namespace blastfield::dem {

VolumetricCoupling::VolumetricCoupling(const BlockMesh& mesh, const std::vector<int>& local,
                                       double lambda)
    : lambda_(lambda) {
  const std::size_t nb = mesh.centre.size();
  // Joint area of every block per axis (both sides): the weights make theta the area-weighted
  // mean of delta / L over the faces normal to each axis, so that a free or cavity face (no
  // joint) leaves the strain along its normal to the opposite face.
  std::vector<std::array<double, 3>> joint_area(nb, {0, 0, 0});
  for (const auto& f : mesh.faces) {
    if (f.axis < 0) continue;  // a polygon face: polygon_weights
    joint_area[f.i][f.axis] += f.area;
    if (f.j >= 0) joint_area[f.j][f.axis] += f.area;
  }
  const std::size_t n = local.size();
  i_.resize(n), j_.resize(n), w_i_.assign(n, 0.0), w_j_.assign(n, 0.0);
  for (std::size_t c = 0; c < n; ++c) {
    const auto& f = mesh.faces[local[c]];
    i_[c] = f.i, j_[c] = f.j;
    if (f.axis < 0) continue;
    const double per_lp = f.area / 4 / f.spacing;
    w_i_[c] = per_lp / joint_area[f.i][f.axis];
    if (f.j >= 0) w_j_[c] = per_lp / joint_area[f.j][f.axis];
  }
  tie_weights_.assign(nb, 0.0);
  if (mesh.polyhedral()) {
    polygon_weights(mesh, local);
  } else {
    for (const auto& f : mesh.faces)
      if (f.tie) tie_weights_[f.i] += f.area / f.spacing / joint_area[f.i][f.axis];  // 4 lp points
  }
  volume_.resize(nb);
  for (std::size_t b = 0; b < nb; ++b)
    volume_[b] = mesh.polyhedral() ? mesh.volume[b]
                                   : 8 * mesh.half[b][0] * mesh.half[b][1] * mesh.half[b][2];
  theta_ref_.assign(nb, 0.0), theta_.assign(nb, 0.0), a_.assign(nb, 0.0);
  active_.assign(nb, 0.0), sum_.assign(nb, 0.0), broken_.assign(nb, 0);
}

void VolumetricCoupling::polygon_weights(const BlockMesh& mesh, const std::vector<int>& local) {
  // theta_b from the divergence theorem, V tr(eps) = integral of u . n over b's boundary: a joint
  // c of area A_c contributes A_c delta_c / 2 (half its opening is b's), a wall A_c delta_c
  // (the wall does not move), a free face nothing. The volume that divides it, V'_b =
  // (1/3) sum_c A_c L_c / s_c (s_c = 2 for joints, 1 at walls; L_c the spacing along n_c), makes
  // theta_b exactly 3 e under any uniform dilatation e (delta_c = e L_c); a deviatoric strain adds
  // eps : M_b with the cell's fabric M_b, which is zero on average over random cells. (The least
  // squares strain of each cell's openings would be exact for every uniform strain, but its
  // shear components are so weakly measured by the openings that the weights of 3% of the cells
  // reach 100 x these, and the critical step falls with them.)
  const std::size_t nb = mesh.centre.size();
  std::vector<double> v_eff(nb, 0.0);
  for (const auto& f : mesh.faces) {
    const double s = f.j >= 0 ? 2.0 : 1.0;
    v_eff[f.i] += f.area * f.spacing / s / 3;
    if (f.j >= 0) v_eff[f.j] += f.area * f.spacing / s / 3;
  }
  // The openings are summed per face over its 4 lp points: a quarter per point.
  for (std::size_t c = 0; c < local.size(); ++c) {
    const auto& f = mesh.faces[local[c]];
    const double s = f.j >= 0 ? 2.0 : 1.0;
    w_i_[c] = 0.25 * f.area / (s * v_eff[f.i]);
    if (f.j >= 0) w_j_[c] = 0.25 * f.area / (s * v_eff[f.j]);
  }
  for (const auto& f : mesh.faces)
    if (f.tie) tie_weights_[f.i] += f.area / v_eff[f.i];
}

// sum_ = sum w delta and broken_ for the owned blocks, in global contact order (the same bits on
// any number of ranks: every contact of an owned block is local).
void VolumetricCoupling::sum_openings(const Contacts& C, const Partition& P) {
  const int b0 = P.begin(), b1 = P.end();
  std::fill(sum_.begin() + b0, sum_.begin() + b1, 0.0);
  std::fill(broken_.begin() + b0, broken_.begin() + b1, std::uint8_t(0));
  for (std::size_t c = 0; c < C.n; ++c) {
    const double* d = &C.delta[4 * c];
    const double s = (d[0] + d[1]) + (d[2] + d[3]);
    const bool br = C.broken[4 * c] != 0;
    const int i = i_[c], j = j_[c];
    if (P.owns(i)) sum_[i] += w_i_[c] * s, broken_[i] |= br;
    if (j >= 0 && P.owns(j)) sum_[j] += w_j_[c] * s, broken_[j] |= br;
  }
}

void VolumetricCoupling::set_reference(const Contacts& C, const Partition& P,
                                       const std::vector<double>& target,
                                       const std::vector<double>& active) {
  sum_openings(C, P);
  std::fill(a_.begin(), a_.end(), 0.0);
  for (int b = P.begin(); b < P.end(); ++b) {
    theta_[b] = target[b];
    theta_ref_[b] = sum_[b] - target[b];
    active_[b] = active[b] != 0 && !broken_[b] ? 1.0 : 0.0;
    a_[b] = active_[b] != 0 ? lambda_ * volume_[b] * theta_[b] : 0.0;
  }
  P.exchange({{&a_, 1}});
}

void VolumetricCoupling::update(const Contacts& C, const Partition& P, TiledSum& released) {
  sum_openings(C, P);
  for (int b = P.begin(); b < P.end(); ++b) {
    const double theta = sum_[b] - theta_ref_[b];
    if (active_[b] != 0 && broken_[b]) {
      // A joint of b broke: b stops carrying its volumetric stress, and what it held is
      // dissipated with the joint (never released into motion). The leapfrog's kinetic term
      // 1/2 v(n-1/2).M.v(n+1/2) pairs the drift x_(n-1) -> x_n with the mean of the forces at
      // both ends, and the one at x_n no longer has b's: the energy that leaves is
      // W(n-1) + 1/2 dx . grad W(n-1) = lambda V theta(n-1) theta(n) / 2 (theta is linear in x).
      active_[b] = 0;
      released.add(b, 0.5 * lambda_ * volume_[b] * theta_[b] * theta);
    }
    theta_[b] = theta;
    a_[b] = active_[b] != 0 ? lambda_ * volume_[b] * theta : 0.0;
  }
  P.exchange({{&a_, 1}});
}

void VolumetricCoupling::add_energy(const Partition& P, TiledSum& e) const {
  for (int b = P.begin(); b < P.end(); ++b) e.add(b, 0.5 * a_[b] * theta_[b]);
}

double VolumetricCoupling::stiffness_bound(const Blocks& B, const Contacts& C,
                                           const Partition& P) const {
  // K_vol = sum_b lambda V_b g_b g_b^T with theta_b = g_b . q (q: translations and rotations of
  // the blocks around b). Gershgorin on S K_vol S (S = M^-1/2): row r is at most
  // sum_b lambda V_b |S g_b|_r |S g_b|_1. Each g_b is taken in the body frames of its blocks
  // (their inertias are principal there). A row's terms come from blocks owned by different
  // ranks: summed as fixed-point integers (rounded up) they give the same bits on any number
  // of ranks, and the bound stays an upper bound.
  const std::size_t nb = B.n;
  std::vector<std::vector<std::size_t>> of(nb);
  for (std::size_t c = 0; c < C.n; ++c) {
    if (P.owns(i_[c])) of[i_[c]].push_back(c);
    if (j_[c] >= 0 && P.owns(j_[c])) of[j_[c]].push_back(c);
  }
  // The terms lambda V_b |S g_b|_r |S g_b|_1 of the owned blocks b, to `add(row, term)`.
  auto for_each_term = [&](auto&& add) {
    for (int b = P.begin(); b < P.end(); ++b) {
      if (active_[b] == 0) continue;
      // g_b: theta_b gains w (4 lp points) x the normal opening at the face centre,
      // n . (u_j + phi_j x c_j - u_i - phi_i x c_i), n from i to j.
      std::map<int, std::array<double, 6>> g;
      bool tied = false;
      for (const std::size_t c : of[b]) {
        const double w = 4 * (i_[c] == b ? w_i_[c] : w_j_[c]);
        tied |= C.tie[c] >= 0;
        auto add_block = [&](int blk, const V3& n, const V3& r) {  // body frame of blk
          auto& e = g.try_emplace(blk, std::array<double, 6>{0, 0, 0, 0, 0, 0}).first->second;
          const V3 m = cross(r, n);
          const double v[6] = {n.x, n.y, n.z, m.x, m.y, m.z};
          for (int d = 0; d < 6; ++d) e[d] += w * v[d];
        };
        add_block(i_[c], -1.0 * load3(&C.ni[3 * c]), load3(&C.ci[3 * c]));
        if (j_[c] >= 0) add_block(j_[c], -1.0 * load3(&C.nj[3 * c]), load3(&C.cj[3 * c]));
      }
      double l1 = 0;
      for (auto& [blk, e] : g) {
        if (!B.inv_sqrt_inertia.empty()) {  // a polyhedral block: S = I^-1/2 of its full tensor
          const auto r = times_inverse_inertia(B, std::size_t(blk), {e[3], e[4], e[5]}, true);
          for (int d = 0; d < 3; ++d) e[d] = std::fabs(e[d]) / std::sqrt(B.mass[blk]);
          for (int d = 0; d < 3; ++d) e[3 + d] = std::fabs(r[d]);
          for (int d = 0; d < 6; ++d) l1 += e[d];
          continue;
        }
        const double s[6] = {B.mass[blk], B.mass[blk], B.mass[blk], B.inertia[3 * blk],
                             B.inertia[3 * blk + 1], B.inertia[3 * blk + 2]};
        for (int d = 0; d < 6; ++d) e[d] = std::fabs(e[d]) / std::sqrt(s[d]);
        for (int d = 0; d < 6; ++d) l1 += e[d];
      }
      const double lv = (tied ? 2 : 1) * lambda_ * volume_[b];
      for (const auto& [blk, e] : g)
        for (int d = 0; d < 6; ++d)
          if (e[d] > 0) add(6 * std::size_t(blk) + d, lv * e[d] * l1);
    }
  };
  double largest = 0;
  for_each_term([&](std::size_t, double t) { largest = std::max(largest, t); });
  MPI_Allreduce(MPI_IN_PLACE, &largest, 1, MPI_DOUBLE, MPI_MAX, P.comm());
  if (!(largest > 0)) return 0.0;
  // Units of largest / 2^40: a row of up to 2^23 terms fits in 63 bits.
  const double unit = std::ldexp(largest, -40);
  std::vector<long long> rows(6 * nb, 0);
  for_each_term([&](std::size_t r, double t) { rows[r] += (long long)std::ceil(t / unit); });
  MPI_Allreduce(MPI_IN_PLACE, rows.data(), int(rows.size()), MPI_LONG_LONG, MPI_SUM, P.comm());
  return double(*std::max_element(rows.begin(), rows.end())) * unit;
}

}  // namespace blastfield::dem
