// One row of the energy ledger (J). DEM and FEM each fill one; the coupled scheme adds them.
// Balance: kinetic + elastic + interface + damping + friction + breakage + splitting + boundary
// + subcycling - external = constant.
#pragma once

#include <cmath>

namespace blastfield::io {

// A ledger's running sum of many small terms (the work over 10^6 steps): Neumaier's compensated
// summation, so that its round-off stays that of a few additions instead of growing with the
// number of steps.
struct RunningSum {
  double sum = 0, carry = 0;
  void add(double x) {
    const double t = sum + x;
    carry += std::fabs(sum) >= std::fabs(x) ? (sum - t) + x : (x - t) + sum;
    sum = t;
  }
  double value() const { return sum + carry; }
};

struct EnergyRow {
  double kinetic = 0;    // 1/2 v_(n-1/2) M v_(n+1/2): the quantity the leapfrog conserves
  double elastic = 0;    // stored in springs / strain energy
  double damping = 0;    // dissipated by mass and contact damping
  double friction = 0;   // dissipated by sliding on joints
  double breakage = 0;   // elastic energy lost when joints break
  // What the springs' energy changes when blocks split by themselves (before - after; the
  // re-meshing, not the rock: it can have either sign).
  double splitting = 0;
  double boundary = 0;   // absorbed by viscous (non-reflecting) boundaries
  double external = 0;   // work of loads, gravity and boundary tractions
  // Stored in the springs that tie the DEM to the far field (coupled scenes), with the work of
  // their forces at t = 0 on the far field's motion (the far field books its perturbation from
  // the geostatic state only, so this keeps the sum whole).
  double interface = 0;
  // Removed by the multi-rate interface (coupled scenes with m > 1 DEM substeps per far-field
  // step): the ties' work on the far field as the DEM's substeps see it minus as the far field's
  // step sees it. No explicit scheme of this kind makes it zero (docs/theory/coupling.md 6); 0
  // at m = 1, where the two steps are one leapfrog.
  double subcycling = 0;

  // Everything the system has lost or re-meshed away, as a magnitude: the scale of the energy
  // in play beside kinetic, elastic and external.
  double dissipated() const {
    return damping + friction + breakage + std::fabs(splitting) + boundary + std::fabs(subcycling);
  }
  double total() const {
    return kinetic + elastic + interface + damping + friction + breakage + splitting + boundary +
           subcycling - external;
  }
  EnergyRow& operator+=(const EnergyRow& o) {
    kinetic += o.kinetic, elastic += o.elastic, damping += o.damping, friction += o.friction;
    breakage += o.breakage, splitting += o.splitting, boundary += o.boundary, external += o.external;
    interface += o.interface, subcycling += o.subcycling;
    return *this;
  }
};

}  // namespace blastfield::io
