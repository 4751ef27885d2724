#include "coupling/interface.h"

#include <chrono>
#include <cmath>

#include "coupling/part.h"
#include "dem/dem_model.h"
#include "fem/fem_config.h"
#include "fem/fem_model.h"

namespace blastfield::coupling {

namespace {
using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}
}  // namespace

fem::PointTies far_field_ties(const dem::DemModel& dem) {
  fem::PointTies ties;
  for (const auto& p : dem.tie_points()) {
    ties.position.push_back(p.position);
    std::array<double, 9> k{};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        k[3 * a + b] = p.kn * p.normal[a] * p.normal[b] +
                       p.ks * ((a == b ? 1.0 : 0.0) - p.normal[a] * p.normal[b]);
    ties.stiffness.push_back(k);
    ties.static_force.push_back(p.force);
  }
  return ties;
}

Interface::Interface(Part& dem, fem::FemModel& fem, MPI_Comm comm)
    : dem_part_(dem), dem_(*dem.dem_model()), fem_(fem), comm_(comm) {
  n_points_ = dem_.n_tie_points();
  for (const auto& f : fem_.config().ties.static_force) f0_.insert(f0_.end(), f.begin(), f.end());
  w_.assign(3 * n_points_, 0.0);
  w_window_ = w_;
  force_ = w_;
  choose_substeps();
}

void Interface::choose_substeps() {
  const double dt = fem_.time_step();
  m_ = unsigned(std::max(1.0, std::ceil(dt / dem_.automatic_time_step() * (1 - 1e-12))));
  dem_.set_time_step(dt / m_);
}

void Interface::advance(bool energy) {
  const double dt = fem_.time_step(), t_end = fem_.time() + dt, dt_sub = dt / m_;
  if (dem_.time_step() != dt_sub) dem_.set_time_step(dt_sub);
  w_window_ = w_;
  // 1. The DEM's first substep: the ties' forces at t_n.
  auto t0 = Clock::now();
  if (energy) dem_.request_energy();
  dem_part_.step();
  if (energy) dem_row_ = dem_.energy(), dem_tie_work_ = dem_.tie_work();
  wall_dem_ += seconds_since(t0);
  t0 = Clock::now();
  force_ = dem_.tie_forces();
  MPI_Allreduce(MPI_IN_PLACE, force_.data(), int(force_.size()), MPI_DOUBLE, MPI_SUM, comm_);
  fem_.set_tie_forces(force_);
  wall_ += seconds_since(t0);
  // 2. The far field's step.
  t0 = Clock::now();
  fem_.step();
  wall_fem_ += seconds_since(t0);
  // 3. Its velocity at the tie points drives the DEM through the rest of the window.
  t0 = Clock::now();
  const auto v = fem_.tie_velocities();
  for (std::size_t k = 0; k < v.size(); ++k) w_[k] += dt * v[k];
  dem_.set_tie_velocities(v);
  wall_ += seconds_since(t0);
  // The DEM ends the window at t_n+1 whatever its step does inside (a split can shorten it).
  t0 = Clock::now();
  while (dem_.time() < t_end - 1e-6 * dt_sub) {
    if (dem_.time() + dem_.time_step() > t_end + 1e-9 * dt_sub)
      dem_.set_time_step(t_end - dem_.time());
    dem_part_.step();
  }
  wall_dem_ += seconds_since(t0);
  if (dem_.automatic_time_step() < dt_sub * (1 - 1e-12)) choose_substeps();
}

double Interface::static_force_work() const {
  double s = 0;
  for (std::size_t k = 0; k < f0_.size(); ++k) s += f0_[k] * w_window_[k];
  return s;
}

double Interface::energy_into_far_field() const { return fem_.tie_work(); }

double Interface::subcycling_work() const {
  return dem_tie_work_ - fem_.tie_work();
}

}  // namespace blastfield::coupling
