// The law of a new contact (issue 11): two blocks (or a block and a fixed side) that were not
// joined at the start and now touch. What the narrow phase (dem/box_contact.h) finds, up to 4
// points along one normal, is pushed apart by normal penalty springs at the points; one shear
// spring at their centroid carries Coulomb friction with the broken joints' angle; no cohesion,
// no tension. Each point has a quarter of the pair's springs, as a joint face's 4 lp points do,
// so a face contact is as stiff as the pair's spring and an edge or corner contact softer, and a
// point that appears or goes carries no force at that moment (depth 0): no jump.
// The normal dashpot acts with the springs and the sum is cut at zero, so the contact never
// pulls: its damping ratio is the one for which such a contact ends with the chosen restitution
// (Schwager and Poeschel, Granular Matter 9 (2007) 465; docs/theory/dem.md 13c).
// Like the joint law it is a unit of its own; the kinematics and the assembly to the centroids
// stay with the caller (dem/contact_detection.cc).
#pragma once

#include <algorithm>
#include <cmath>

#include "dem/vec3.h"

namespace blastfield::dem {

// Restitution of a linear spring-dashpot contact whose force is cut at zero, for the damping
// ratio xi in [0, 1): e = exp(-xi/sqrt(1-xi^2) (pi - atan2(2 xi sqrt(1-xi^2), 1 - 2 xi^2))). The
// contact ends when k x + c x' = 0, before the spring is back at zero length.
inline double no_tension_restitution(double xi) {
  const double pi = 3.14159265358979323846;
  const double s = std::sqrt(1 - xi * xi);
  return std::exp(-xi / s * (pi - std::atan2(2 * xi * s, 1 - 2 * xi * xi)));
}

// Its inverse by bisection (e decreases in xi from 1 to exp(-2) = 0.135 at xi -> 1).
inline double damping_ratio_for_restitution(double e) {
  if (e >= 1) return 0;
  double lo = 0, hi = 1 - 1e-12;
  for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
    const double mid = 0.5 * (lo + hi);
    (no_tension_restitution(mid) > e ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// A pair's springs, set when the pair becomes a candidate.
struct ContactSprings {
  double kn, ks;        // normal and shear stiffness of the whole pair, N/m
  double cn;            // normal dashpot of the whole pair, N s/m
  double tan_friction;  // the broken joints' friction
};

// What the law keeps between steps: the shear force on B (world), N.
struct ContactShear {
  V3 fs{0, 0, 0};
};

struct ContactMotion {
  V3 n;                    // unit normal from A towards B
  int n_points;            // 0..4
  double depth[4];         // penetration at each point, m
  double vn[4];            // normal velocity of B's material point relative to A's there, m/s
  V3 du_t;                 // relative displacement at the centroid over the step, tangential, m
  double twist;            // dt x the pair's mean spin about n, rad
  // The dashpot's force jumps to c v at the onset, which falls inside the step: in the pair's
  // first step in contact, its share of the kick is the part of the kick's interval after the
  // onset (the onset interpolated from the depth and the approach speed), else 1.
  double onset[4] = {1, 1, 1, 1};
};

struct ContactResponse {
  double fn[4] = {0, 0, 0, 0};     // normal force on B at each point (>= 0), N
  double fdash[4] = {0, 0, 0, 0};  // of it, the part that is not the springs' (dashpot, cut), N
  V3 fs{0, 0, 0};                  // shear force on B at the centroid, N
  double elastic = 0;              // energy in the springs at the end of the step, J
  double friction = 0;             // energy the shear spring lost to sliding in the step, J
};

inline ContactResponse contact_law(const ContactSprings& k, const ContactMotion& m,
                                   ContactShear& state) {
  ContactResponse r;
  if (m.n_points == 0) {
    // Parted: what the shear spring still held is gone (friction brings it to zero as the
    // normal force falls, so this is round-off unless the geometry jumped).
    r.friction = dot(state.fs, state.fs) / (2 * k.ks);
    state.fs = {0, 0, 0};
    return r;
  }
  const double kp = 0.25 * k.kn, cp = 0.25 * k.cn;
  double fn_springs = 0;
  for (int p = 0; p < m.n_points; ++p) {
    const double spring = kp * m.depth[p];
    r.fn[p] = std::max(0.0, spring - m.onset[p] * cp * m.vn[p]);
    r.fdash[p] = r.fn[p] - spring;
    fn_springs += spring;
    r.elastic += spring * m.depth[p] / 2;
  }
  // The shear force turns with the pair and is brought back into the new tangent plane (both
  // rotations keep its magnitude), then the spring takes the step's tangential displacement.
  const V3 n = m.n;
  V3 fs = state.fs;
  const double m0 = dot(fs, fs);
  if (m0 > 0) {
    fs = fs + m.twist * cross(n, fs);
    fs = fs - dot(fs, n) * n;
    const double m1 = dot(fs, fs);
    if (m1 > 0) fs = std::sqrt(m0 / m1) * fs;
  }
  V3 fs_new = fs - k.ks * m.du_t;
  const double limit = k.tan_friction * fn_springs;
  const double s2 = dot(fs_new, fs_new);
  if (s2 > limit * limit) fs_new = (s2 > 0 ? limit / std::sqrt(s2) : 0.0) * fs_new;
  // Energy that left the shear spring without doing work on the blocks (the trapezoid of its
  // force over the step's displacement, against the change of what it holds).
  const double e_old = m0 / (2 * k.ks), e_new = dot(fs_new, fs_new) / (2 * k.ks);
  r.friction = -0.5 * dot(fs + fs_new, m.du_t) - (e_new - e_old);
  r.elastic += e_new;
  r.fs = fs_new;
  state.fs = fs_new;
  return r;
}

}  // namespace blastfield::dem
