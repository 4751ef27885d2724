// Contact detection for rigid boxes: box against box and box against a rigid wall (a half-space).
// Box-box uses the separating-axis test over the 15 candidate axes of two boxes (the 3 face
// normals of each and the 9 cross products of their edge directions). If no axis separates
// them, the axis of least overlap is the contact normal. A face axis gives a face contact: the
// incident face of the other box is clipped against the reference face's side planes and every
// clipped vertex below the reference plane is a point. An edge axis gives one point where the
// two edges cross. This is the scheme of ODE's dBoxBox and Bullet's btBoxBoxDetector, written
// here with fixed-size buffers so that it can run for every near pair at every step.
//
// A manifold of more than 4 points is reduced to 4: its deepest point, plus the 3 others that
// with it span the quadrilateral of largest area (their convex hull in the contact plane). This
// keeps both the largest penetration and the lever arms of the contact patch.
#pragma once

#include "dem/vec3.h"

namespace blastfield::dem {

// A box: centre (world), rotation body->world (row-major 3x3, columns are the box axes), half
// extents along the box axes.
struct Box {
  V3 centre;
  const double* R;
  V3 half;
};

// One contact point: a world point (the same point is used for the force on both bodies: midway
// between the two surfaces) and its penetration depth along the normal (> 0).
struct ContactPoint {
  V3 p;
  double depth;
};

enum class ContactKind : int { none = 0, face = 1, edge = 2 };

// The contact of two bodies: unit normal from a towards b, at most 4 points.
struct BoxContact {
  ContactKind kind = ContactKind::none;
  V3 n{0, 0, 0};
  int n_points = 0;
  ContactPoint points[4];
  double depth = 0;  // the separating-axis overlap along n (>= every point's depth up to round-off)
};

// Box against box. Returns false (kind none) if the boxes are separated or just touch. Face axes
// win over edge axes unless an edge axis's overlap is below 0.95 x the best face overlap (as ODE,
// for steadier resting contact); edge pairs closer to parallel than 1e-6 rad are skipped (their
// axis is ill-conditioned and the face axes bound it). Face contact: kind face, 1 to 4 points, each
// at the clipped incident point moved half its depth towards the reference face. Edge contact:
// kind edge, one point midway between the closest points of the two edges, depth = the overlap.
bool box_box_contact(const Box& a, const Box& b, BoxContact& out);

// Box against the wall {x : dot(x - wall_point, n_out) <= 0}, n_out the wall's outward unit normal
// (towards the box). The wall plays a and the box b, so n = n_out. Every corner below the wall
// surface is a point (reduced to 4 by the rule above), depth = how far it is below, p = the corner
// moved by depth/2 towards the surface; kind face (the wall is the reference face), depth = the
// deepest corner's. Returns false (kind none) if no corner is below.
bool box_wall_contact(const Box& box, V3 wall_point, V3 n_out, BoxContact& out);

}  // namespace blastfield::dem
