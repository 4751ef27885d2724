// Box-box and box-wall contact (dem/box_contact.h). Each test states its reference: a closed form
// from the geometry (overlap, corner positions, clipped rectangle), a brute-force maximum (point
// reduction), or an invariance (swap of the bodies, rigid motion of the scene).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "dem/box_contact.h"

namespace {

using namespace blastfield::dem;

struct Rot {
  double R[9];
};

Rot identity() { return {{1, 0, 0, 0, 1, 0, 0, 0, 1}}; }

Rot axis_angle(V3 axis, double angle) {
  const double s = std::sin(0.5 * angle) / std::sqrt(dot(axis, axis));
  const double q[4] = {std::cos(0.5 * angle), s * axis.x, s * axis.y, s * axis.z};
  Rot r;
  quaternion_to_matrix(q, r.R);
  return r;
}

Rot random_rotation(std::mt19937& g) {
  std::normal_distribution<double> N(0, 1);
  double q[4] = {N(g), N(g), N(g), N(g)};
  const double s = 1 / std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  for (double& c : q) c *= s;
  Rot r;
  quaternion_to_matrix(q, r.R);
  return r;
}

Rot mul(const Rot& a, const Rot& b) {
  Rot r;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      r.R[3 * i + j] =
          a.R[3 * i] * b.R[j] + a.R[3 * i + 1] * b.R[3 + j] + a.R[3 * i + 2] * b.R[6 + j];
  return r;
}

V3 col(const Rot& r, int i) { return {r.R[i], r.R[3 + i], r.R[6 + i]}; }
double norm(V3 v) { return std::sqrt(dot(v, v)); }
double dist(V3 a, V3 b) { return norm(a - b); }

// Twice the area of the polygon q[0..m) (cyclic order) seen along n.
double polygon_area2(const V3* q, int m, V3 n) {
  V3 s{0, 0, 0};
  for (int k = 0; k < m; ++k) s = s + cross(q[k], q[(k + 1) % m]);
  return std::fabs(dot(s, n));
}

// Area of the contact points seen along the normal, after sorting them by angle about their
// centroid (an independent construction from the code's hull-of-four rule).
double contact_area(const BoxContact& c) {
  V3 m{0, 0, 0};
  for (int k = 0; k < c.n_points; ++k) m = m + (1.0 / c.n_points) * c.points[k].p;
  V3 t = std::fabs(c.n.x) < 0.9 ? V3{1, 0, 0} : V3{0, 1, 0};
  t = (1 / norm(cross(c.n, t))) * cross(c.n, t);
  const V3 s = cross(c.n, t);
  V3 q[4];
  double ang[4];
  int idx[4] = {0, 1, 2, 3};
  for (int k = 0; k < c.n_points; ++k) {
    q[k] = c.points[k].p;
    ang[k] = std::atan2(dot(q[k] - m, s), dot(q[k] - m, t));
  }
  for (int k = 1; k < c.n_points; ++k)  // insertion sort of at most 4
    for (int j = k; j > 0 && ang[idx[j]] < ang[idx[j - 1]]; --j) std::swap(idx[j], idx[j - 1]);
  V3 o[4];
  for (int k = 0; k < c.n_points; ++k) o[k] = q[idx[k]];
  return 0.5 * polygon_area2(o, c.n_points, c.n);
}

// Largest error of a one-to-one match of the expected points to the contact's points (position and
// depth), or infinity if the counts differ or a point has no partner.
double match_error(const ContactPoint* expected, int m, const BoxContact& c) {
  if (m != c.n_points) return HUGE_VAL;
  bool used[4] = {false, false, false, false};
  double worst = 0;
  for (int i = 0; i < m; ++i) {
    int best = -1;
    double e = HUGE_VAL;
    for (int j = 0; j < m; ++j) {
      if (used[j]) continue;
      const double ej = std::fmax(dist(expected[i].p, c.points[j].p),
                                  std::fabs(expected[i].depth - c.points[j].depth));
      if (ej < e) e = ej, best = j;
    }
    if (best < 0) return HUGE_VAL;
    used[best] = true;
    worst = std::fmax(worst, e);
  }
  return worst;
}

bool finite(const BoxContact& c) {
  bool ok = std::isfinite(c.n.x) && std::isfinite(c.n.y) && std::isfinite(c.n.z) &&
            std::isfinite(c.depth);
  for (int k = 0; k < c.n_points; ++k)
    ok = ok && std::isfinite(c.points[k].p.x) && std::isfinite(c.points[k].p.y) &&
         std::isfinite(c.points[k].p.z) && std::isfinite(c.points[k].depth);
  return ok;
}

// Distance of x outside box b (0 inside).
double outside(const Box& b, V3 x) {
  const V3 q = rotate_back(b.R, x - b.centre);
  const V3 e{std::fmax(std::fabs(q.x) - b.half.x, 0.0), std::fmax(std::fabs(q.y) - b.half.y, 0.0),
             std::fmax(std::fabs(q.z) - b.half.z, 0.0)};
  return norm(e);
}

// The 4 corners of the square |x|,|y| <= h about (cx, cy) at height z, depth depth.
void square_points(double cx, double cy, double hx, double hy, double z, double depth,
                   ContactPoint* out) {
  for (int k = 0; k < 4; ++k)
    out[k] = {{cx + (k & 1 ? hx : -hx), cy + (k & 2 ? hy : -hy), z}, depth};
}

}  // namespace

// Reference: closed form. Unit cubes, b above a by 1 - d: the overlap is the unit square
// |x|,|y| <= 0.5 with depth d; its points sit at z = 0.5 - d/2, the middle of the overlap.
TEST(DemBoxContact, FaceToFaceUnitCubes) {
  const double d = 1e-3;
  const Rot I = identity();
  const Box a{{0, 0, 0}, I.R, {0.5, 0.5, 0.5}}, b{{0, 0, 1 - d}, I.R, {0.5, 0.5, 0.5}};
  BoxContact c;
  ASSERT_TRUE(box_box_contact(a, b, c));
  EXPECT_EQ(c.kind, ContactKind::face);
  EXPECT_NEAR(dist(c.n, {0, 0, 1}), 0, 1e-12);
  EXPECT_NEAR(c.depth, d, 1e-12);
  ContactPoint ref[4];
  square_points(0, 0, 0.5, 0.5, 0.5 - 0.5 * d, d, ref);
  const double err = match_error(ref, 4, c);
  EXPECT_LE(err, 1e-12);
  std::printf("unit cubes face to face: point error %.1e, depth error %.1e\n", err,
              std::fabs(c.depth - d));
}

// Reference: closed form. A cube of side 0.25 rests on a 4 x 3 x 1 box with overlap 1e-6 (a
// resting stack), at the face centre and off centre: 4 points at the small cube's corners.
TEST(DemBoxContact, SmallCubeOnLargeFace) {
  const double d = 1e-6, h = 0.125;
  const Rot I = identity();
  double worst = 0;
  for (V3 off : {V3{0, 0, 0}, V3{1.3, -0.9, 0}}) {
    const Box big{{0, 0, 0}, I.R, {2, 1.5, 0.5}};
    const Box small{{off.x, off.y, 0.5 + h - d}, I.R, {h, h, h}};
    for (int swap = 0; swap < 2; ++swap) {
      BoxContact c;
      ASSERT_TRUE(swap ? box_box_contact(small, big, c) : box_box_contact(big, small, c));
      EXPECT_EQ(c.kind, ContactKind::face);
      EXPECT_NEAR(dist(c.n, {0, 0, swap ? -1.0 : 1.0}), 0, 1e-12);
      ContactPoint ref[4];
      square_points(off.x, off.y, h, h, 0.5 - 0.5 * d, d, ref);
      const double err = match_error(ref, 4, c);
      EXPECT_LE(err, 1e-12);
      worst = std::fmax(worst, err);
    }
  }
  std::printf("small cube on a large face, overlap 1e-6: point error %.1e\n", worst);
}

// Reference: closed form. Unit cube b offset by (0.5, 0.25) over a: the overlap is the rectangle
// [0, 0.5] x [-0.25, 0.5], area 0.375; the clipped points must be its 4 corners.
TEST(DemBoxContact, OffsetCubesClipToOverlapRectangle) {
  const double d = 1e-3;
  const Rot I = identity();
  const Box a{{0, 0, 0}, I.R, {0.5, 0.5, 0.5}}, b{{0.5, 0.25, 1 - d}, I.R, {0.5, 0.5, 0.5}};
  BoxContact c;
  ASSERT_TRUE(box_box_contact(a, b, c));
  EXPECT_EQ(c.kind, ContactKind::face);
  ASSERT_EQ(c.n_points, 4);
  ContactPoint ref[4];
  square_points(0.25, 0.125, 0.25, 0.375, 0.5 - 0.5 * d, d, ref);
  const double err = match_error(ref, 4, c);
  EXPECT_LE(err, 1e-12);
  const double area = contact_area(c);
  EXPECT_NEAR(area, 0.375, 1e-12);
  std::printf("offset cubes: point error %.1e, area error %.1e\n", err, std::fabs(area - 0.375));
}

// Reference: brute force. b rotated 45 deg about z on a: the clipped overlap is a regular octagon
// of 8 points of depth d; the 4 kept must have the largest area of any 4 octagon vertices (by
// symmetry every vertex, so the deepest too, lies on such a quadrilateral).
TEST(DemBoxContact, OctagonReducedToLargestArea) {
  const double d = 1e-3, r = 0.5 * std::sqrt(2.0) - 0.5;
  const Rot I = identity(), Rz = axis_angle({0, 0, 1}, M_PI / 4);
  const Box a{{0, 0, 0}, I.R, {0.5, 0.5, 0.5}}, b{{0, 0, 1 - d}, Rz.R, {0.5, 0.5, 0.5}};
  BoxContact c;
  ASSERT_TRUE(box_box_contact(a, b, c));
  EXPECT_EQ(c.kind, ContactKind::face);
  ASSERT_EQ(c.n_points, 4);
  const V3 oct[8] = {{0.5, -r, 0}, {0.5, r, 0},   {r, 0.5, 0},   {-r, 0.5, 0},
                     {-0.5, r, 0}, {-0.5, -r, 0}, {-r, -0.5, 0}, {r, -0.5, 0}};
  double best = 0;
  for (int i = 0; i < 8; ++i)
    for (int j = i + 1; j < 8; ++j)
      for (int k = j + 1; k < 8; ++k)
        for (int l = k + 1; l < 8; ++l) {
          const V3 q[4] = {oct[i], oct[j], oct[k], oct[l]};
          best = std::fmax(best, 0.5 * polygon_area2(q, 4, {0, 0, 1}));
        }
  double worst = 0;
  for (int k = 0; k < 4; ++k) {
    const V3 p = c.points[k].p;
    EXPECT_NEAR(c.points[k].depth, d, 1e-12);
    EXPECT_NEAR(p.z, 0.5 - 0.5 * d, 1e-12);
    double e = HUGE_VAL;  // each point is an octagon vertex
    for (const V3& v : oct) e = std::fmin(e, std::hypot(p.x - v.x, p.y - v.y));
    worst = std::fmax(worst, e);
  }
  EXPECT_LE(worst, 1e-12);
  EXPECT_NEAR(contact_area(c), best, 1e-12);
  std::printf("octagon: vertex error %.1e, area %.6f vs best %.6f\n", worst, contact_area(c), best);
}

// Reference: closed form. a (half 0.5, 0.8, 0.3) rotated 45 deg about y has its top edge along y
// at x = -0.2/sqrt2, z = 0.8/sqrt2; b (half 0.9, 0.4, 0.6) rotated 45 deg about x has its bottom
// edge along x at y = y_b + 0.2/sqrt2, z = z_b - 1.0/sqrt2. The edges cross; the overlap along z
// is 1.8/sqrt2 - z_b = d, and the point is midway between the two edges at their crossing.
TEST(DemBoxContact, EdgeEdgeCrossing) {
  const double d = 1e-3, s = std::sqrt(0.5);
  const double zb = 1.8 * s - d, yb = -0.1;
  const Rot Ra = axis_angle({0, 1, 0}, M_PI / 4), Rb = axis_angle({1, 0, 0}, M_PI / 4);
  const Box a{{0, 0, 0}, Ra.R, {0.5, 0.8, 0.3}}, b{{0.2, yb, zb}, Rb.R, {0.9, 0.4, 0.6}};
  BoxContact c;
  ASSERT_TRUE(box_box_contact(a, b, c));
  EXPECT_EQ(c.kind, ContactKind::edge);
  ASSERT_EQ(c.n_points, 1);
  EXPECT_NEAR(dist(c.n, {0, 0, 1}), 0, 1e-12);
  EXPECT_NEAR(c.depth, d, 1e-12);
  const ContactPoint ref{{-0.2 * s, yb + 0.2 * s, 0.5 * (0.8 * s + zb - 1.0 * s)}, d};
  const double err = match_error(&ref, 1, c);
  EXPECT_LE(err, 1e-12);
  std::printf("edge-edge: normal error %.1e, depth error %.1e, point error %.1e\n",
              dist(c.n, {0, 0, 1}), std::fabs(c.depth - d), err);
}

// Reference: closed form. b (cube, half 0.3) rotated about (1,-1,0)/sqrt2 by atan(sqrt2) has its
// body diagonal (1,1,1) along z, so its corner -(0.3,0.3,0.3) is lowest; lowered into a's top face
// by d it gives one point at that corner's x, y, depth d, z = top - d/2.
TEST(DemBoxContact, CornerIntoFace) {
  const double d = 1e-3, h = 0.3, top = 0.5;
  const Rot I = identity(), Rb = axis_angle({1, -1, 0}, std::atan(std::sqrt(2.0)));
  const V3 down = rotate(Rb.R, {-h, -h, -h});
  const Box a{{0, 0, 0}, I.R, {1, 1, top}};
  const Box b{{0.1, -0.2, top - down.z - d}, Rb.R, {h, h, h}};
  const V3 corner = b.centre + down;
  EXPECT_NEAR(down.z, -h * std::sqrt(3.0), 1e-15);
  BoxContact c;
  ASSERT_TRUE(box_box_contact(a, b, c));
  EXPECT_EQ(c.kind, ContactKind::face);
  EXPECT_NEAR(dist(c.n, {0, 0, 1}), 0, 1e-12);
  const ContactPoint ref{{corner.x, corner.y, top - 0.5 * d}, d};
  const double err = match_error(&ref, 1, c);
  EXPECT_LE(err, 1e-12);
  std::printf("corner into face: point and depth error %.1e\n", err);
}

// Reference: construction. For each of the 15 axis kinds, b is placed so that the supporting
// features along that axis (a vertex of one box at the centre of the other's face, or the midpoints
// of two crossing edges) are a gap g apart along it: g = +1e-3 must give false, and g = -1e-3 (the
// feature 1e-3 inside the other box) a contact on that axis with depth 1e-3.
TEST(DemBoxContact, SeparatedAlongEachOfTheFifteenAxes) {
  std::mt19937 gen(7);
  const Rot Ra = random_rotation(gen), Rb = random_rotation(gen);
  const double ha[3] = {0.5, 0.7, 0.3}, hb[3] = {0.4, 0.6, 0.8};
  const V3 ca{0.3, -0.2, 0.1};
  auto sgn = [](double x) { return x < 0 ? -1.0 : 1.0; };
  // The support point of box (R, h) in direction n, relative to its centre, skipping axis skip.
  auto support = [&](const Rot& R, const double* h, V3 n, int skip) {
    V3 v{0, 0, 0};
    for (int k = 0; k < 3; ++k)
      if (k != skip) v = v + (h[k] * sgn(dot(col(R, k), n))) * col(R, k);
    return v;
  };
  double worst = 0;
  for (int axis = 0; axis < 15; ++axis) {
    for (double g : {1e-3, -1e-3}) {
      V3 cb, n;
      if (axis < 3) {  // a's face: b's lowest vertex at the centre of a's face
        n = col(Ra, axis);
        cb = ca + ha[axis] * n + g * n - support(Rb, hb, -1 * n, -1);
      } else if (axis < 6) {  // b's face: a's vertex at the centre of b's face, n from a to b
        n = -1 * col(Rb, axis - 3);
        cb = ca + support(Ra, ha, n, -1) + hb[axis - 3] * n + g * n;
      } else {  // edges: midpoints of the supporting edges g apart along A_i x B_j
        const int i = (axis - 6) / 3, j = (axis - 6) % 3;
        n = cross(col(Ra, i), col(Rb, j));
        n = (1 / norm(n)) * n;
        cb = ca + support(Ra, ha, n, i) + g * n - support(Rb, hb, -1 * n, j);
      }
      const Box a{ca, Ra.R, {ha[0], ha[1], ha[2]}}, b{cb, Rb.R, {hb[0], hb[1], hb[2]}};
      BoxContact c;
      const bool hit = box_box_contact(a, b, c);
      if (g > 0) {
        EXPECT_FALSE(hit) << "axis " << axis;
        EXPECT_EQ(c.kind, ContactKind::none);
      } else {
        ASSERT_TRUE(hit) << "axis " << axis;
        EXPECT_EQ(c.kind, axis < 6 ? ContactKind::face : ContactKind::edge) << "axis " << axis;
        EXPECT_NEAR(dist(c.n, n), 0, 1e-12) << "axis " << axis;
        EXPECT_NEAR(c.depth, -g, 1e-12) << "axis " << axis;
        worst = std::fmax(worst, std::fmax(dist(c.n, n), std::fabs(c.depth + g)));
      }
    }
  }
  std::printf("15 axes: normal / depth error at 1e-3 overlap %.1e\n", worst);
}

// Degenerate inputs must give finite, sensible output: identical boxes at the same place (all
// axes tie, centre distance 0), the same rotated, and identical exactly aligned footprints.
TEST(DemBoxContact, DegenerateConfigurations) {
  std::mt19937 gen(3);
  const Rot I = identity(), R = random_rotation(gen);
  for (const Rot* r : {&I, &R}) {
    const Box a{{0.2, 0.1, -0.3}, r->R, {0.5, 0.5, 0.5}};
    BoxContact c;
    ASSERT_TRUE(box_box_contact(a, a, c));
    EXPECT_TRUE(finite(c));
    EXPECT_EQ(c.kind, ContactKind::face);
    EXPECT_NEAR(c.depth, 1.0, 1e-12);
    EXPECT_NEAR(norm(c.n), 1.0, 1e-12);
    EXPECT_EQ(c.n_points, 4);
    for (int k = 0; k < c.n_points; ++k) EXPECT_NEAR(c.points[k].depth, 1.0, 1e-12);
  }
  // Identical footprints stacked with overlap 1e-6 (every incident vertex on a clip line).
  const double d = 1e-6;
  const Box a{{0, 0, 0}, I.R, {0.5, 0.3, 0.2}}, b{{0, 0, 0.4 - d}, I.R, {0.5, 0.3, 0.2}};
  BoxContact c;
  ASSERT_TRUE(box_box_contact(a, b, c));
  ContactPoint ref[4];
  square_points(0, 0, 0.5, 0.3, 0.2 - 0.5 * d, d, ref);
  EXPECT_LE(match_error(ref, 4, c), 1e-12);
  // Just touching is no contact.
  const Box t{{0, 0, 0.4}, I.R, {0.5, 0.3, 0.2}};
  EXPECT_FALSE(box_box_contact(a, t, c));
}

// Reference: invariance. Over 1000 random overlapping pairs (fixed seed): swapping a and b flips
// the normal and keeps depth and points (1e-12); a random rigid motion of both boxes rotates the
// normal and points and keeps depths (1e-10). Also: finite output, unit normal, 1..4 points of
// positive depth <= the overlap, each point within depth/2 of both boxes.
TEST(DemBoxContact, SwapAndRigidMotionInvariance) {
  std::mt19937 gen(20240611);
  std::uniform_real_distribution<double> U(0, 1);
  int found = 0, kinds[3] = {0, 0, 0}, count[5] = {0, 0, 0, 0, 0};
  double swap_err = 0, motion_err = 0, inside_err = 0;
  while (found < 1000) {
    const Rot Ra = random_rotation(gen), Rb = random_rotation(gen), Rm = random_rotation(gen);
    const V3 ha{0.1 + 0.9 * U(gen), 0.1 + 0.9 * U(gen), 0.1 + 0.9 * U(gen)};
    const V3 hb{0.1 + 0.9 * U(gen), 0.1 + 0.9 * U(gen), 0.1 + 0.9 * U(gen)};
    const V3 ca{2 * U(gen) - 1, 2 * U(gen) - 1, 2 * U(gen) - 1};
    const V3 dir = rotate(random_rotation(gen).R, {1, 0, 0});
    const double reach = norm(ha) + norm(hb);
    const V3 cb = ca + (reach * U(gen)) * dir;
    const Box a{ca, Ra.R, ha}, b{cb, Rb.R, hb};
    BoxContact c;
    if (!box_box_contact(a, b, c)) continue;
    ++found;
    ASSERT_TRUE(finite(c));
    ++kinds[static_cast<int>(c.kind)];
    ASSERT_GE(c.n_points, 1);
    ASSERT_LE(c.n_points, 4);
    ++count[c.n_points];
    EXPECT_NEAR(norm(c.n), 1, 1e-12);
    for (int k = 0; k < c.n_points; ++k) {
      EXPECT_GT(c.points[k].depth, 0);
      EXPECT_LE(c.points[k].depth, c.depth + 1e-12);
      const double e = std::fmax(outside(a, c.points[k].p), outside(b, c.points[k].p)) -
                       0.5 * c.points[k].depth;
      inside_err = std::fmax(inside_err, e);
    }

    BoxContact s;
    ASSERT_TRUE(box_box_contact(b, a, s));
    EXPECT_EQ(s.kind, c.kind);
    EXPECT_NEAR(dist(s.n, -1 * c.n), 0, 1e-12);
    EXPECT_NEAR(s.depth, c.depth, 1e-12);
    const double es = match_error(c.points, c.n_points, s);
    EXPECT_LE(es, 1e-12);
    swap_err = std::fmax(swap_err, std::fmax(es, std::fmax(dist(s.n, -1 * c.n),
                                                           std::fabs(s.depth - c.depth))));

    const V3 t{10 * U(gen) - 5, 10 * U(gen) - 5, 10 * U(gen) - 5};
    const Rot Ra2 = mul(Rm, Ra), Rb2 = mul(Rm, Rb);
    const Box a2{rotate(Rm.R, ca) + t, Ra2.R, ha}, b2{rotate(Rm.R, cb) + t, Rb2.R, hb};
    BoxContact m;
    ASSERT_TRUE(box_box_contact(a2, b2, m));
    ASSERT_TRUE(finite(m));
    EXPECT_EQ(m.kind, c.kind);
    EXPECT_NEAR(dist(m.n, rotate(Rm.R, c.n)), 0, 1e-10);
    EXPECT_NEAR(m.depth, c.depth, 1e-10);
    ContactPoint moved[4];
    for (int k = 0; k < c.n_points; ++k)
      moved[k] = {rotate(Rm.R, c.points[k].p) + t, c.points[k].depth};
    const double em = match_error(moved, c.n_points, m);
    EXPECT_LE(em, 1e-10);
    motion_err = std::fmax(motion_err, std::fmax(em, std::fmax(dist(m.n, rotate(Rm.R, c.n)),
                                                               std::fabs(m.depth - c.depth))));
  }
  EXPECT_LE(inside_err, 1e-9);
  EXPECT_GT(kinds[1], 100);
  EXPECT_GT(kinds[2], 100);
  std::printf("1000 random pairs (%d face, %d edge; %d/%d/%d/%d with 1/2/3/4 points): swap error "
              "%.1e, rigid motion error %.1e, points outside a box by depth/2 + %.1e\n",
              kinds[1], kinds[2], count[1], count[2], count[3], count[4], swap_err, motion_err,
              inside_err);
}

// Reference: closed form. A unit cube tilted 10 deg about x, pushed into the wall z = 0: the
// points are the corners below z = 0 (computed here from the rotation), depth = -z of each, moved
// up by half of it. Two pushes: 2 corners below, and the whole bottom face (4 corners) below.
TEST(DemBoxContact, WallTiltedCube) {
  const double th = 10 * M_PI / 180, c10 = std::cos(th), s10 = std::sin(th);
  const Rot R = axis_angle({1, 0, 0}, th);
  double worst = 0;
  for (double zc : {0.5 * c10 + 0.5 * s10 - 0.02, 0.5 * c10 - 0.5 * s10 - 0.01}) {
    const Box box{{0.4, -1.1, zc}, R.R, {0.5, 0.5, 0.5}};
    ContactPoint ref[4];
    int m = 0;
    for (int k = 0; k < 8; ++k) {
      const V3 corner = box.centre + rotate(R.R, {k & 1 ? 0.5 : -0.5, k & 2 ? 0.5 : -0.5,
                                                  k & 4 ? 0.5 : -0.5});
      if (corner.z < 0) ref[m++] = {corner + V3{0, 0, -0.5 * corner.z}, -corner.z};
    }
    ASSERT_EQ(m, zc > 0.45 ? 2 : 4);
    BoxContact c;
    ASSERT_TRUE(box_wall_contact(box, {3, 7, 0}, {0, 0, 1}, c));
    EXPECT_EQ(c.kind, ContactKind::face);
    EXPECT_NEAR(dist(c.n, {0, 0, 1}), 0, 1e-15);
    const double err = match_error(ref, m, c);
    EXPECT_LE(err, 1e-12);
    worst = std::fmax(worst, err);
    double deepest = 0;
    for (int k = 0; k < m; ++k) deepest = std::fmax(deepest, ref[k].depth);
    EXPECT_NEAR(c.depth, deepest, 1e-12);
  }
  // Clear of the wall: no contact.
  const Box above{{0, 0, 0.5 * c10 + 0.5 * s10 + 1e-9}, R.R, {0.5, 0.5, 0.5}};
  BoxContact c;
  EXPECT_FALSE(box_wall_contact(above, {0, 0, 0}, {0, 0, 1}, c));
  std::printf("wall, tilted cube: corner / depth error %.1e\n", worst);
}

// Reference: closed form. A box face-down on the wall with uniform overlap d, in the wall's frame
// and after a random rigid motion of box and wall: 4 points at the bottom corners, depth d; and a
// box sunk entirely (8 corners below) keeps 4 points, the deepest first, spanning the full face.
TEST(DemBoxContact, WallFaceDown) {
  const double d = 1e-4;
  std::mt19937 gen(11);
  const Rot I = identity(), Rm = random_rotation(gen);
  const V3 t{1.5, -2, 0.25};
  double worst = 0;
  for (const Rot* r : {&I, &Rm}) {
    const V3 shift = r == &I ? V3{0, 0, 0} : t;
    const Box box{rotate(r->R, {1, 2, 0.3 - d}) + shift, r->R, {0.6, 0.4, 0.3}};
    BoxContact c;
    ASSERT_TRUE(box_wall_contact(box, shift, col(*r, 2), c));
    EXPECT_NEAR(dist(c.n, col(*r, 2)), 0, 1e-15);
    ContactPoint ref[4];
    square_points(1, 2, 0.6, 0.4, -0.5 * d, d, ref);
    for (ContactPoint& p : ref) p.p = rotate(r->R, p.p) + shift;
    const double err = match_error(ref, 4, c);
    EXPECT_LE(err, 1e-12);
    worst = std::fmax(worst, err);
  }
  const Box sunk{{0, 0, -1}, I.R, {0.6, 0.4, 0.3}};
  BoxContact c;
  ASSERT_TRUE(box_wall_contact(sunk, {0, 0, 0}, {0, 0, 1}, c));
  ASSERT_EQ(c.n_points, 4);
  EXPECT_NEAR(c.points[0].depth, 1.3, 1e-12);
  EXPECT_NEAR(c.depth, 1.3, 1e-12);
  EXPECT_NEAR(contact_area(c), 1.2 * 0.8, 1e-12);
  std::printf("wall, face down: corner / depth error %.1e\n", worst);
}
