// The far field: explicit spectral-element elastodynamics on a p4est-distributed mesh.
// FESystem(FE_Q(GL(p+1)), 3) with Gauss-Lobatto quadrature (diagonal mass), matrix-free stiffness,
// central difference in time; Lysmer dashpots and mass-proportional damping time-centred
// (REFERENCES 4.3 scheme B, so they do not lower the step); stiffness-proportional Rayleigh
// damping lagged (scheme A, accounted for in the critical step). Sources: point forces and a
// pressure history on a spherical cavity, and a pressure on one box face. Receivers are evaluated MPI-safely.
#pragma once

#include <mpi.h>

#include <array>
#include <functional>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "fem/fem_config.h"
#include "io/energy.h"
#include "io/stations.h"

namespace blastfield::fem {

class FemModel {
 public:
  FemModel(const FemConfig& config, MPI_Comm comm);
  ~FemModel();

  std::size_t n_dofs() const;
  std::size_t n_cells() const;
  // 2/omega_max of M^-1 K (Lanczos), lowered for stiffness-proportional damping.
  double critical_time_step() const;
  double time_step() const;
  // Throws io::InputError("Far field/Time step", ...) if dt exceeds the critical step.
  void set_time_step(double dt);
  // For stability tests only: any dt > 0, no check.
  void set_time_step_unchecked(double dt);

  // One step t -> t + dt (collective).
  void step();
  double time() const;
  unsigned long steps() const;

  // Collective. kinetic = 1/2 v(n-1/2).M.v(n+1/2), elastic = 1/2 u(n).K.u(n), damping (Rayleigh),
  // boundary (dashpots) and external (sources) accumulated up to the last step, which must have
  // been an energy step (the first is; request_energy() before a step makes it one). Summed
  // exactly: the same bits on any number of ranks (central difference; Newmark: plain sums).
  io::EnergyRow energy() const;
  void request_energy();
  bool has_non_finite() const;  // collective

  // Throws io::InputError("Output/Stations file", ...) if a point is outside the mesh.
  void set_receivers(const std::vector<io::Station>& stations);
  // Velocity v(n+1/2) at each receiver; collective; the same on all ranks.
  std::vector<std::array<double, 3>> receiver_velocities() const;
  std::vector<std::array<double, 3>> receiver_displacements() const;
  std::vector<std::array<double, 3>> receiver_locations() const;

  // Point ties (FemConfig::ties, a coupled interface), each 3 values per point in the order of
  // FemConfig::ties.position, the same on all ranks. Collective.
  std::size_t n_tie_points() const;
  std::vector<double> tie_velocities() const;     // v(n+1/2) at the points, m/s
  std::vector<double> tie_displacements() const;  // u(n) (- u0 with pre-stress) at the points, m
  // The forces on the far field at the points for the next step (at its start time t_n), N.
  // The forces of t = 0 (ties.static_force) belong to the static state: the step sees f - f(0).
  void set_tie_forces(const std::vector<double>& f);
  // Work the tie forces did on the far field so far (the leapfrog's pairing), J. Collective.
  double tie_work() const;

  // <dir>/<stem>.pvtu + <stem>.<rank>.vtu; returns "<stem>.pvtu".
  std::string write_snapshot(const std::string& dir, const std::string& stem) const;
  void describe(std::ostream& out) const;  // collective; rank 0 should print
  // <dir>/surface_ppv.pvtu (+ pieces): peak |v| over the run on the free-surface faces.
  void write_surface_ppv(const std::string& dir) const;
  double memory_bytes() const;  // collective
  // The frequency whose S wavelength spans 5 node spacings in the coarsest and in the finest
  // cells, Hz: what the mesh carries with little delay and damping (the same on all ranks).
  std::array<double, 2> carried_frequencies() const;
  const FemConfig& config() const;

  // ---- Additions (implicit integration, geostatic pre-stress, verification) ----
  // A displacement and velocity field of position and time, for initial states and exact
  // solutions in verification.
  using StateFunction = std::function<void(const std::array<double, 3>& x, double t,
                                           std::array<double, 3>& u, std::array<double, 3>& v)>;
  // Collective. Interpolates u(x, t0) and the velocity (v(x, t0 - dt/2) for the central
  // difference, v(x, t0) for Newmark) at the nodes, t0 = time(); the initial energy is booked as
  // external work at the next step so that the ledger stays balanced.
  void set_initial_state(const StateFunction& f);
  // Collective. {||u_h - u||_L2, ||u||_L2} over the mesh at time(), u from `exact` (Gauss
  // quadrature with p + 2 points).
  std::array<double, 2> displacement_l2_error(const StateFunction& exact) const;
  bool implicit() const;  // Integrator::newmark
  // Newmark: CG iterations of the last solve and in total (0 for the central difference).
  unsigned last_solver_iterations() const;
  unsigned long total_solver_iterations() const;

  // Geostatic pre-stress (FemConfig::geostatic): the static solve ran in the constructor.
  struct StressSample {
    std::array<double, 3> position;
    std::array<double, 6> stress;  // xx, yy, zz, yz, xz, xy (Pa, tension positive)
  };
  // Stress of the static displacement u0 at the Gauss points (p + 1 per direction) of the
  // locally owned cells (this rank only; empty without pre-stress).
  std::vector<StressSample> initial_stress_samples() const;
  // CG iterations and the relative residual reached by the static solve (0 without).
  unsigned geostatic_iterations() const;
  // Collective. max |v| over the owned dofs, and max |u - u0| (u0 = 0 without pre-stress).
  std::array<double, 2> max_velocity_and_perturbation() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace blastfield::fem
