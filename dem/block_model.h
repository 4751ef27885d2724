// The DEM state as flat structure-of-arrays, set up once from the block mesh: blocks (rigid boxes),
// face contacts with 4 lp points each (paper fig. 1, 3: a big face touching four small ones gives
// four contacts, one per small face), and the block faces on the domain boundary.
// Vectors are stored xyz-interleaved (x[3 b + k]); rotations as quaternions q = (w, x, y, z) and
// the matching rotation matrix R (row-major, body -> world).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace blastfield::dem {

struct Blocks {
  std::size_t n = 0;
  std::vector<double> x, x0;  // centroid now and at t = 0, m
  std::vector<double> v;      // velocity at the last half step, m/s
  std::vector<double> L;      // angular momentum (world frame) at the last half step, kg m^2/s
  std::vector<double> w;      // angular velocity (world) at the last half step, rad/s
  std::vector<double> q, R;   // orientation
  std::vector<double> mass, inertia;  // kg; principal moments in the body frame, kg m^2
  // Polyhedral blocks (empty for boxes): the body frame is the world's at t = 0, where their
  // inertia tensor is not diagonal; I^-1 and I^-1/2 there, 9 per block (row-major), 1/(kg m^2).
  std::vector<double> inertia_tensor, inv_inertia, inv_sqrt_inertia;
  std::vector<double> half;           // half edge lengths in the body frame, m
  std::vector<int> level;             // refinement level (0: coarse)
  std::vector<double> dashpot;        // boundary dashpot coefficient per world axis, N s/m
  std::vector<double> static_force, static_moment;  // constant boundary tractions (earth pressure)
  std::vector<double> f, m;           // force and moment accumulators, N and N m
  std::vector<double> f_ext_prev, m_ext_prev, f_visc_prev, m_visc_prev;  // last step, for the ledger
  std::vector<int> broken_points;     // broken lp points on the block's contacts (output)
};

// One face contact: block i and block j (j = -1: a rigid wall). The lp points are
// c + s_a a + s_b b (s = +-1) relative to each centroid in its body frame; a and b are the same
// vectors in both body frames at t = 0 (all blocks start unrotated).
struct Contacts {
  std::size_t n = 0;
  std::vector<int> i, j;
  std::vector<double> ci, cj, a, b;  // 3 per contact, body frames
  std::vector<double> ni, nj;        // outward face normals in the body frames (nj: world for walls)
  // The same geometry compactly, for the hot loop: blocks are boxes that start unrotated, so
  // n_i = sign e_axis, a = a_len e_(axis+1), b = b_len e_(axis+2) in both body frames, and
  // rotating them is picking a column of R.
  std::vector<std::uint8_t> axis;
  std::vector<double> sign, a_len, b_len;
  // Polygon faces (Voronoi blocks): normals along any direction, ni and nj (body frames; world
  // at t = 0, so a and b are still the same in both), a and b along the polygon's principal axes
  // of area; axis, sign, a_len and b_len are then unused.
  bool polygons = false;
  std::vector<double> kn, ks;        // spring stiffness per lp point K A_s, N/m
  std::vector<double> area;          // lp area A_s, m^2
  std::vector<double> damping;       // viscous coefficient per lp point, N s/m
  // Per lp point (4 per contact): normal relative displacement (positive: opening) measured from
  // the force-free state, shear force acting on j (world), broken flag.
  std::vector<double> delta, fs;
  std::vector<double> fd;  // joint damping force of the last step (only with joint damping)
  std::vector<std::uint8_t> broken;
  // Plastic slip of a softening joint face (m; one per contact), see Strength::softening.
  std::vector<double> slip;
  // With contact detection: a broken joint whose blocks have moved apart is released for good;
  // contact detection then handles the pair (empty without it).
  std::vector<std::uint8_t> released;
  // Walls on a coupled side: the tie face number t (lp points 4 t + k of DemModel's tie points),
  // -1 for every other contact.
  std::vector<int> tie;
};

// I^-1 m and I^-1/2 m in block b's body frame.
inline std::array<double, 3> times_inverse_inertia(const Blocks& B, std::size_t b,
                                                   const std::array<double, 3>& m, bool sqrt) {
  if (B.inv_inertia.empty()) {
    std::array<double, 3> r;
    for (int d = 0; d < 3; ++d)
      r[d] = sqrt ? m[d] / std::sqrt(B.inertia[3 * b + d]) : m[d] / B.inertia[3 * b + d];
    return r;
  }
  const double* A = sqrt ? &B.inv_sqrt_inertia[9 * b] : &B.inv_inertia[9 * b];
  return {A[0] * m[0] + A[1] * m[1] + A[2] * m[2], A[3] * m[0] + A[4] * m[1] + A[5] * m[2],
          A[6] * m[0] + A[7] * m[1] + A[8] * m[2]};
}

struct BoundaryFace {
  int block;
  int side;                       // 0..5: xmin, xmax, ymin, ymax, zmin, zmax; 6: cavity
  std::array<double, 3> centre;   // offset from the centroid, body frame, m
  std::array<double, 3> normal;   // outward, body frame
  std::array<double, 3> extent;   // half extents of the face (0 along the normal), m
  double area;                    // m^2
  // A polygon face (Voronoi blocks): its 4 lp points are centre +- a +- b, which carry the
  // polygon's second moment of area (extent is then that of the rectangle of the same moments).
  bool polygon = false;
  std::array<double, 3> a{}, b{};
};

struct Strength {
  double cohesion = 0;        // Pa
  double tensile = 0;         // Pa
  double tan_friction = 0;    // intact
  double tan_residual = 0;    // broken
  // Cohesion softening: c(s) = c (1 - softening s) for a joint's plastic slip s, 1/m; 0 for
  // brittle joints (softening = c / (2 G_f), so that the integral of c ds is G_f).
  double softening = 0;
  // Share of the cohesion a joint keeps after the plastic slip s (1 for brittle joints).
  double cohesion_left(double s) const {
    return softening > 0 ? std::max(0.0, 1 - softening * s) : 1.0;
  }
};

}  // namespace blastfield::dem
