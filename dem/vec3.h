// Minimal 3-vector arithmetic for the hot loops (plain structs, fully inlined), and the
// quaternion / rotation-matrix helpers of the block integrator.
#pragma once

#include <cmath>

namespace blastfield::dem {

struct V3 {
  double x, y, z;
};
inline V3 operator+(V3 a, V3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
inline V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
inline V3 operator*(double s, V3 a) { return {s * a.x, s * a.y, s * a.z}; }
inline double dot(V3 a, V3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
inline V3 cross(V3 a, V3 b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
inline V3 load3(const double* p) { return {p[0], p[1], p[2]}; }
inline void store3(double* p, V3 a) { p[0] = a.x, p[1] = a.y, p[2] = a.z; }
inline void add3(double* p, V3 a) { p[0] += a.x, p[1] += a.y, p[2] += a.z; }
// R row-major, body -> world.
inline V3 rotate(const double* R, V3 a) {
  return {R[0] * a.x + R[1] * a.y + R[2] * a.z, R[3] * a.x + R[4] * a.y + R[5] * a.z,
          R[6] * a.x + R[7] * a.y + R[8] * a.z};
}
inline V3 rotate_back(const double* R, V3 a) {
  return {R[0] * a.x + R[3] * a.y + R[6] * a.z, R[1] * a.x + R[4] * a.y + R[7] * a.z,
          R[2] * a.x + R[5] * a.y + R[8] * a.z};
}

// q = (w, x, y, z), unit.
inline void quaternion_to_matrix(const double* q, double* R) {
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  R[0] = 1 - 2 * (y * y + z * z), R[1] = 2 * (x * y - w * z), R[2] = 2 * (x * z + w * y);
  R[3] = 2 * (x * y + w * z), R[4] = 1 - 2 * (x * x + z * z), R[5] = 2 * (y * z - w * x);
  R[6] = 2 * (x * z - w * y), R[7] = 2 * (y * z + w * x), R[8] = 1 - 2 * (x * x + y * y);
}

// q <- exp(theta/2) * q for a world-frame rotation vector theta, renormalised.
inline void rotate_quaternion(double* q, V3 theta) {
  const double a2 = dot(theta, theta);
  if (a2 == 0) return;
  double s, c;
  if (a2 < 1e-6) {  // series of sin(x/2)/x and cos(x/2): error below 1e-20 here
    s = 0.5 - a2 / 48 + a2 * a2 / 3840;
    c = 1 - a2 / 8 + a2 * a2 / 384;
  } else {
    const double angle = std::sqrt(a2);
    s = std::sin(0.5 * angle) / angle, c = std::cos(0.5 * angle);
  }
  const double dw = c, dx = s * theta.x, dy = s * theta.y, dz = s * theta.z;
  const double w = q[0], x = q[1], y = q[2], z = q[3];
  double r[4] = {dw * w - dx * x - dy * y - dz * z, dw * x + dx * w + dy * z - dz * y,
                 dw * y - dx * z + dy * w + dz * x, dw * z + dx * y - dy * x + dz * w};
  const double norm = 1 / std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
  for (int k = 0; k < 4; ++k) q[k] = r[k] * norm;
}

}  // namespace blastfield::dem
