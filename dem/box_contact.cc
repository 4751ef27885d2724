// Box-box contact by the separating-axis test, face clipping and edge-edge closest points, and
// box-wall contact by corner depths (see box_contact.h). Notation: A[i], B[j] the box axes in
// world, Rab[i][j] = A[i].B[j], d = b.centre - a.centre, pa[i] = A[i].d, pb[j] = B[j].d. The
// projected radius of a box on a unit axis L is sum_k h_k |axis_k . L|, so every overlap is
// a sum of half extents times |Rab| entries minus the projected centre distance.
#include "dem/box_contact.h"

#include <cmath>

namespace blastfield::dem {

namespace {

// Edge pairs with |A[i] x B[j]|^2 below this are skipped: their axis direction is dominated by
// round-off, and near-parallel edges are already bounded by the face axes.
constexpr double kParallel2 = 1e-12;
// Edge axes must beat the best face axis by this factor (ODE's fudge): steadier face contacts.
constexpr double kEdgePreference = 0.95;
// Sutherland-Hodgman on a convex quadrilateral gives at most 8 vertices; the room above that
// absorbs round-off on degenerate (edge-on) incident faces, and the clip stops adding at the cap.
constexpr int kMaxPoly = 16;

inline V3 column(const double* R, int i) { return {R[i], R[3 + i], R[6 + i]}; }

// Twice the area of the convex hull of q0..q3 seen along n. The hull is the quadrilateral of one
// of the 3 cyclic orders, or (a point inside the other three's triangle) one of 4 triangles: every
// other candidate is smaller, so the hull's area is the largest of the 7.
double hull_area2(V3 q0, V3 q1, V3 q2, V3 q3, V3 n) {
  auto quad = [n](V3 p0, V3 p1, V3 p2, V3 p3) {
    return std::fabs(dot(cross(p2 - p0, p3 - p1), n));  // shoelace via the diagonals
  };
  auto tri = [n](V3 p0, V3 p1, V3 p2) { return std::fabs(dot(cross(p1 - p0, p2 - p0), n)); };
  double s = quad(q0, q1, q2, q3);
  s = std::fmax(s, quad(q0, q2, q1, q3));
  s = std::fmax(s, quad(q0, q1, q3, q2));
  s = std::fmax(s, tri(q0, q1, q2));
  s = std::fmax(s, tri(q0, q1, q3));
  s = std::fmax(s, tri(q0, q2, q3));
  s = std::fmax(s, tri(q1, q2, q3));
  return s;
}

// Writes pts[0..m) to out, reduced to 4 if m > 4: the deepest point and the 3 that with it span
// the largest hull area seen along n (exhaustive: at most C(15,3) = 455 triples, 35 for the usual
// 8). Ties keep the first, so the result depends only on the input order.
void reduce_to_four(const ContactPoint* pts, int m, V3 n, BoxContact& out) {
  if (m <= 4) {
    for (int k = 0; k < m; ++k) out.points[k] = pts[k];
    out.n_points = m;
    return;
  }
  int deepest = 0;
  for (int k = 1; k < m; ++k)
    if (pts[k].depth > pts[deepest].depth) deepest = k;
  int other[kMaxPoly];
  int n_other = 0;
  for (int k = 0; k < m; ++k)
    if (k != deepest) other[n_other++] = k;
  const V3 p0 = pts[deepest].p;
  double best = -1;
  int bi = other[0], bj = other[1], bk = other[2];
  for (int i = 0; i < n_other; ++i)
    for (int j = i + 1; j < n_other; ++j)
      for (int k = j + 1; k < n_other; ++k) {
        const double s = hull_area2(p0, pts[other[i]].p, pts[other[j]].p, pts[other[k]].p, n);
        if (s > best) best = s, bi = other[i], bj = other[j], bk = other[k];
      }
  out.points[0] = pts[deepest];
  out.points[1] = pts[bi];
  out.points[2] = pts[bj];
  out.points[3] = pts[bk];
  out.n_points = 4;
}

// One Sutherland-Hodgman step: keeps the part of polygon in[0..n) (points (x, y, height) in the
// reference face frame) with sign * coordinate <= lim. A vertex on the line is kept and no
// intersection is made for it, so exact alignment (resting stacks) gives no duplicate points.
int clip_side(const V3* in, int n, bool along_y, double sign, double lim, V3* out) {
  int m = 0;
  for (int k = 0; k < n; ++k) {
    const V3 P = in[k], Q = in[k + 1 == n ? 0 : k + 1];
    const double dp = sign * (along_y ? P.y : P.x) - lim;
    const double dq = sign * (along_y ? Q.y : Q.x) - lim;
    if (dp <= 0 && m < kMaxPoly) out[m++] = P;
    if (((dp < 0 && dq > 0) || (dp > 0 && dq < 0)) && m < kMaxPoly)
      out[m++] = P + (dp / (dp - dq)) * (Q - P);
  }
  return m;
}

// Edge contact on axis A[i] x B[j] with unit normal n (a towards b): the edge of a furthest along
// n and the edge of b furthest along -n, one point midway between their closest points.
void edge_contact(const Box& a, const double* ha, int i, const Box& b, const double* hb, int j,
                  V3 n, double overlap, BoxContact& out) {
  V3 ea = a.centre, eb = b.centre;
  for (int k = 0; k < 3; ++k) {
    if (k != i) {
      const V3 Ak = column(a.R, k);
      ea = ea + (dot(Ak, n) >= 0 ? ha[k] : -ha[k]) * Ak;
    }
    if (k != j) {
      const V3 Bk = column(b.R, k);
      eb = eb + (dot(Bk, n) > 0 ? -hb[k] : hb[k]) * Bk;
    }
  }
  // Closest points of the lines ea + s u and eb + t v, then clamped to the edges: the SAT overlap
  // makes them cross within the edges up to round-off, the clamp only guards degenerate input.
  const V3 u = column(a.R, i), v = column(b.R, j), w = ea - eb;
  const double uv = dot(u, v), uw = dot(u, w), vw = dot(v, w);
  const double den = 1 - uv * uv;  // >= kParallel2 up to round-off, as parallel pairs are skipped
  double s = 0, t = 0;
  if (den > 0.5 * kParallel2) s = (uv * vw - uw) / den, t = (vw - uv * uw) / den;
  s = std::fmin(std::fmax(s, -ha[i]), ha[i]);
  t = std::fmin(std::fmax(t, -hb[j]), hb[j]);
  out.kind = ContactKind::edge;
  out.n = n;
  out.depth = overlap;
  out.n_points = 1;
  out.points[0] = {0.5 * ((ea + s * u) + (eb + t * v)), overlap};
}

// Face contact: ref's face ir with outward normal nr (towards inc) is the reference face; the face
// of inc most anti-parallel to nr is clipped against its side planes. Writes the points (reduced
// to 4) and returns their number, 0 if nothing of the incident face is below the reference plane.
int face_contact(const Box& ref, const double* hr, int ir, V3 nr, const Box& inc, const double* hi,
                 V3 n, BoxContact& out) {
  const int i1 = ir == 2 ? 0 : ir + 1, i2 = ir == 0 ? 2 : ir - 1;
  const V3 u = column(ref.R, i1), w = column(ref.R, i2);
  const V3 cf = ref.centre + hr[ir] * nr;
  int k = 0;
  double best = -1, sk = 0;
  for (int m = 0; m < 3; ++m) {
    const double c = dot(column(inc.R, m), nr);
    if (std::fabs(c) > best) best = std::fabs(c), k = m, sk = c;
  }
  const int k1 = k == 2 ? 0 : k + 1, k2 = k == 0 ? 2 : k - 1;
  const V3 ci = inc.centre + (sk > 0 ? -hi[k] : hi[k]) * column(inc.R, k) - cf;
  const V3 e1 = hi[k1] * column(inc.R, k1), e2 = hi[k2] * column(inc.R, k2);
  // Reference frame coordinates (along u, along w, height above the reference plane).
  const V3 c{dot(ci, u), dot(ci, w), dot(ci, nr)};
  const V3 f1{dot(e1, u), dot(e1, w), dot(e1, nr)}, f2{dot(e2, u), dot(e2, w), dot(e2, nr)};
  V3 poly[kMaxPoly], tmp[kMaxPoly];
  poly[0] = c + f1 + f2, poly[1] = c - f1 + f2, poly[2] = c - f1 - f2, poly[3] = c + f1 - f2;
  int np = 4;
  np = clip_side(poly, np, false, 1, hr[i1], tmp);
  np = clip_side(tmp, np, false, -1, hr[i1], poly);
  np = clip_side(poly, np, true, 1, hr[i2], tmp);
  np = clip_side(tmp, np, true, -1, hr[i2], poly);
  ContactPoint pts[kMaxPoly];
  int m = 0;
  for (int q = 0; q < np; ++q) {
    const double h = poly[q].z;
    if (!(h < 0)) continue;
    // Half way from the incident surface (height h) to the reference plane.
    pts[m++] = {cf + poly[q].x * u + poly[q].y * w + (0.5 * h) * nr, -h};
  }
  reduce_to_four(pts, m, n, out);
  return m;
}

}  // namespace

bool box_box_contact(const Box& a, const Box& b, BoxContact& out) {
  out = BoxContact{};
  const double ha[3] = {a.half.x, a.half.y, a.half.z}, hb[3] = {b.half.x, b.half.y, b.half.z};
  const V3 d = b.centre - a.centre;
  const V3 A[3] = {column(a.R, 0), column(a.R, 1), column(a.R, 2)};
  const V3 B[3] = {column(b.R, 0), column(b.R, 1), column(b.R, 2)};
  double Rab[3][3], Q[3][3], pa[3], pb[3];
  for (int i = 0; i < 3; ++i) {
    pa[i] = dot(A[i], d), pb[i] = dot(B[i], d);
    for (int j = 0; j < 3; ++j) Rab[i][j] = dot(A[i], B[j]), Q[i][j] = std::fabs(Rab[i][j]);
  }

  // Face axes; strict < keeps the first on ties (a before b), deterministic for exact stacks.
  double best_face = HUGE_VAL;
  int face_box = 0, face_axis = 0;
  for (int i = 0; i < 3; ++i) {
    const double s = ha[i] + hb[0] * Q[i][0] + hb[1] * Q[i][1] + hb[2] * Q[i][2] - std::fabs(pa[i]);
    if (!(s > 0)) return false;
    if (s < best_face) best_face = s, face_box = 0, face_axis = i;
  }
  for (int j = 0; j < 3; ++j) {
    const double s = hb[j] + ha[0] * Q[0][j] + ha[1] * Q[1][j] + ha[2] * Q[2][j] - std::fabs(pb[j]);
    if (!(s > 0)) return false;
    if (s < best_face) best_face = s, face_box = 1, face_axis = j;
  }

  // Edge axes L = A[i] x B[j]. In a's frame L has components L[i1] = -Rab[i2][j] and
  // L[i2] = Rab[i1][j]; B[k].L = A[i].(B[j] x B[k]) = +-Rab[i][the third index].
  double best_edge = HUGE_VAL;
  int edge_i = -1, edge_j = -1;
  for (int i = 0; i < 3; ++i) {
    const int i1 = i == 2 ? 0 : i + 1, i2 = i == 0 ? 2 : i - 1;
    for (int j = 0; j < 3; ++j) {
      const int j1 = j == 2 ? 0 : j + 1, j2 = j == 0 ? 2 : j - 1;
      const double len2 = Rab[i1][j] * Rab[i1][j] + Rab[i2][j] * Rab[i2][j];
      if (len2 < kParallel2) continue;
      const double r =
          ha[i1] * Q[i2][j] + ha[i2] * Q[i1][j] + hb[j1] * Q[i][j2] + hb[j2] * Q[i][j1];
      const double num = r - std::fabs(pa[i2] * Rab[i1][j] - pa[i1] * Rab[i2][j]);
      if (!(num > 0)) return false;
      const double s = num / std::sqrt(len2);
      if (s < best_edge) best_edge = s, edge_i = i, edge_j = j;
    }
  }

  auto do_edge = [&]() {
    V3 n = cross(A[edge_i], B[edge_j]);
    n = (dot(n, d) < 0 ? -1 : 1) / std::sqrt(dot(n, n)) * n;
    edge_contact(a, ha, edge_i, b, hb, edge_j, n, best_edge, out);
    return true;
  };
  if (edge_i >= 0 && best_edge < kEdgePreference * best_face) return do_edge();

  out.kind = ContactKind::face;
  out.depth = best_face;
  int m;
  if (face_box == 0) {
    out.n = (pa[face_axis] < 0 ? -1 : 1) * A[face_axis];
    m = face_contact(a, ha, face_axis, out.n, b, hb, out.n, out);
  } else {
    out.n = (pb[face_axis] < 0 ? -1 : 1) * B[face_axis];
    m = face_contact(b, hb, face_axis, -1 * out.n, a, ha, out.n, out);
  }
  if (m > 0) return true;
  // Nothing of the incident face lies below the reference plane within the reference face (the
  // incident box touches it across a side edge): the best edge axis describes that contact.
  if (edge_i >= 0) return do_edge();
  // Unreachable for orthonormal R (6 of the 9 edge pairs are never parallel); a last resort.
  out.n_points = 1;
  out.points[0] = {0.5 * (a.centre + b.centre), best_face};
  return true;
}

bool box_wall_contact(const Box& box, V3 wall_point, V3 n_out, BoxContact& out) {
  out = BoxContact{};
  const V3 e[3] = {box.half.x * column(box.R, 0), box.half.y * column(box.R, 1),
                   box.half.z * column(box.R, 2)};
  const double hc = dot(box.centre - wall_point, n_out);
  const double he[3] = {dot(e[0], n_out), dot(e[1], n_out), dot(e[2], n_out)};
  if (!(hc - std::fabs(he[0]) - std::fabs(he[1]) - std::fabs(he[2]) < 0)) return false;
  ContactPoint pts[8];
  int m = 0;
  double deepest = 0;
  for (int c = 0; c < 8; ++c) {
    const double s0 = c & 1 ? 1 : -1, s1 = c & 2 ? 1 : -1, s2 = c & 4 ? 1 : -1;
    const double h = hc + s0 * he[0] + s1 * he[1] + s2 * he[2];
    if (!(h < 0)) continue;
    const V3 corner = box.centre + s0 * e[0] + s1 * e[1] + s2 * e[2];
    pts[m++] = {corner + (-0.5 * h) * n_out, -h};
    deepest = std::fmax(deepest, -h);
  }
  out.kind = ContactKind::face;
  out.n = n_out;
  out.depth = deepest;
  reduce_to_four(pts, m, n_out, out);
  return true;
}

}  // namespace blastfield::dem
