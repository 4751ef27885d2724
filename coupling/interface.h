// The interface of a coupled scene and the staggered explicit scheme that advances both parts
// (DESIGN.md, coupling). Each lp point of a DEM face on a coupled side is tied to the far-field
// point at the same place by the joint law (dem::DemModel's tie points, a wall contact whose
// wall moves with the far field); the far field sees the ties through the face shape functions
// of the cell that holds each point (fem::FemModel's point ties, G and G^T).
//
// One far-field step is a window [t_n, t_n+1]:
//   1. the DEM's first substep computes the tie forces at t_n (the tie springs advanced by the
//      far field's velocity of the window before) and takes its step;
//   2. the far field steps with those forces at t_n: v(n+1/2), u(n+1);
//   3. the far field's v(n+1/2) at the tie points drives the DEM's other m - 1 substeps (constant
//      over the window: the far field's own drift, so the two sides' displacements agree).
// At m = 1 this is one leapfrog of the whole system and conserves its discrete energy.
#pragma once

#include <mpi.h>

#include <array>
#include <iosfwd>
#include <vector>

#include "io/energy.h"

namespace blastfield::dem {
class DemModel;
}
namespace blastfield::fem {
class FemModel;
struct PointTies;
}  // namespace blastfield::fem

namespace blastfield::coupling {

class Part;

// The far field's view of the DEM's ties: points, 3x3 stiffness kn n n^T + ks (1 - n n^T), and
// the forces at t = 0 (collective: reads the DEM's tie points on every rank).
fem::PointTies far_field_ties(const dem::DemModel& dem);

class Interface {
 public:
  // The DEM's step is set to dt_fem / m (m the smallest whole number that keeps the DEM
  // within its own automatic step).
  // `dem` is the DEM part (its step keeps the part's own records: cavity, receivers' blocks).
  Interface(Part& dem, fem::FemModel& fem, MPI_Comm comm);

  // One window; collective. With `energy`, the DEM's ledger row is taken at t_n, after its
  // first substep (where the far field's row of this step stands too).
  void advance(bool energy);
  const io::EnergyRow& dem_energy() const { return dem_row_; }
  unsigned substeps() const { return m_; }
  std::size_t n_points() const { return n_points_; }
  // Interface term of the ledger at the start of the last window: the ties' stored energy is
  // in the DEM's row; this adds the work of their t = 0 forces on the far field's perturbation
  // (sum f0 . w), which the far field's perturbation ledger leaves out. J.
  double static_force_work() const;
  // Work the tie forces did on the far field so far: the energy that crossed the interface, J.
  double energy_into_far_field() const;
  // Subcycling term of the ledger at the start of the last window: the ties' work on the far
  // field as the DEM's substeps saw it minus as the far field's steps saw it (both less the
  // forces at t = 0), J. What the multi-rate scheme removed; 0 at m = 1 (one leapfrog).
  double subcycling_work() const;
  double wall_seconds() const { return wall_; }  // the exchanges and their bookkeeping
  double wall_seconds_dem() const { return wall_dem_; }
  double wall_seconds_fem() const { return wall_fem_; }

 private:
  void choose_substeps();
  Part& dem_part_;
  dem::DemModel& dem_;
  fem::FemModel& fem_;
  MPI_Comm comm_;
  std::size_t n_points_ = 0;
  unsigned m_ = 1;
  std::vector<double> f0_;        // tie forces on the far field at t = 0, 3 per point
  std::vector<double> w_;         // far-field displacement (perturbation) at the points now
  std::vector<double> w_window_;  // ... at the start of the last window (for the ledger)
  std::vector<double> force_;     // the tie forces of the last window's start, all points
  double wall_ = 0, wall_dem_ = 0, wall_fem_ = 0;
  io::EnergyRow dem_row_;
  double dem_tie_work_ = 0;  // dem::DemModel::tie_work() where dem_row_ was taken
};

}  // namespace blastfield::coupling
