// The block DEM as a part of a scene.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <ostream>

#include "coupling/format.h"
#include "coupling/part.h"
#include "dem/dem_model.h"
#include "dem/dem_parameters.h"
#include "io/input_error.h"
#include "io/parameters.h"
#include "io/vtu.h"

namespace blastfield::coupling {

namespace {

class DemPart : public Part {
 public:
  DemPart(const dem::DemConfig& config, double end_time, MPI_Comm comm)
      : comm_(comm), model_(config, comm), end_time_(end_time) {}

  std::string kind() const override { return "dem"; }
  double time_step() const override { return model_.time_step(); }
  double last_step() const override { return model_.last_step(); }
  double critical_time_step() const override { return model_.critical_time_step(); }
  std::string time_step_parameter() const override { return "Time step/Time step"; }
  void request_energy() override { model_.request_energy(); }
  void step() override {
    model_.step();
    if (model_.topology_version() != topology_version_) {  // blocks split: find receivers again
      topology_version_ = model_.topology_version();
      for (auto& r : receivers_) r.block = model_.locate(r.station.position);
    }
    if (model_.has_charge()) {
      // The pressure acted during the step just taken, at its start time.
      cavity_.push_back({model_.time() - model_.last_step(), model_.cavity_volume(),
                         model_.cavity_pressure()});
      peak_pressure_ = std::max(peak_pressure_, model_.cavity_pressure());
    }
  }
  double time() const override { return model_.time(); }
  unsigned long steps() const override { return model_.steps(); }
  io::EnergyRow energy() const override { return model_.energy(); }
  bool has_non_finite() const override { return model_.has_non_finite(); }
  dem::DemModel* dem_model() override { return &model_; }
  std::vector<std::array<double, 3>> charge_positions() const override {
    if (!model_.has_charge()) return {};
    const auto& q = model_.config().charge;
    if (!q.column) return {q.position};
    return {{0.5 * (q.position[0] + q.end[0]), 0.5 * (q.position[1] + q.end[1]),
             0.5 * (q.position[2] + q.end[2])}};
  }

  void finish(const std::string& dir) const override {
    int rank = 0;
    MPI_Comm_rank(comm_, &rank);
    if (!model_.has_charge()) return;
    const auto surface = model_.surface_blocks();  // collective
    if (rank != 0) return;
    {
      const auto axis = charge_positions().front();
      std::ofstream out(dir + "/surface.csv");
      out << "# top-surface blocks at the end: start centre, horizontal distance to the charge, "
             "displacement, velocity, top area, all joints broken\n"
             "x0_m,y0_m,z0_m,r_m,ux_m,uy_m,uz_m,vx_m_s,vy_m_s,vz_m_s,area_m2,free\n";
      for (const auto& b : surface) {
        char buf[320];
        std::snprintf(buf, sizeof buf, "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d\n",
                      b.x0[0], b.x0[1], b.x0[2], std::hypot(b.x0[0] - axis[0], b.x0[1] - axis[1]),
                      b.u[0], b.u[1], b.u[2], b.v[0], b.v[1], b.v[2], b.area, int(b.free));
        out << buf;
      }
    }
    std::ofstream out(dir + "/cavity.csv");
    out << "# charge cavity: volume from the current positions of its faces, gas pressure "
           "(eq. 19-22, or the prescribed history) acting during the step from time_s\n"
           "time_s,volume_m3,pressure_Pa\n";
    for (const auto& c : cavity_) {
      char buf[96];
      std::snprintf(buf, sizeof buf, "%.9g,%.9g,%.9g\n", c[0], c[1], c[2]);
      out << buf;
    }
  }

  void set_receivers(const std::vector<io::Station>& stations) override {
    const auto& cfg = model_.config();
    for (const auto& s : stations) {
      const int b = model_.locate(s.position);
      if (b < 0)
        throw io::InputError("Output/Stations file",
                             "receiver '" + s.name + "' at " + vec_str(s.position) + " m",
                             "every receiver must lie inside the block domain " +
                                 vec_str(cfg.domain_min) + " - " + vec_str(cfg.domain_max) + " m",
                             "Move the receiver into the domain or remove it.");
      receivers_.push_back({s, b});
    }
  }

  std::vector<std::array<double, 3>> receiver_velocities() const override {
    std::vector<double> flat(3 * receivers_.size(), 0.0);
    for (std::size_t r = 0; r < receivers_.size(); ++r)
      if (model_.owns(receivers_[r].block)) {
        const auto v = model_.point_velocity(receivers_[r].block, receivers_[r].station.position);
        for (int k = 0; k < 3; ++k) flat[3 * r + k] = v[k];
      }
    int n_ranks = 1;
    MPI_Comm_size(comm_, &n_ranks);
    if (n_ranks > 1)
      MPI_Allreduce(MPI_IN_PLACE, flat.data(), int(flat.size()), MPI_DOUBLE, MPI_SUM, comm_);
    std::vector<std::array<double, 3>> out(receivers_.size());
    for (std::size_t r = 0; r < receivers_.size(); ++r)
      out[r] = {flat[3 * r], flat[3 * r + 1], flat[3 * r + 2]};
    return out;
  }
  // Block velocities are those of the half step just taken.
  double sample_time() const override { return model_.time() - 0.5 * model_.last_step(); }

  std::string write_snapshot(const std::string& dir, const std::string& stem) const override {
    int rank = 0, n_ranks = 1;
    MPI_Comm_rank(comm_, &rank);
    MPI_Comm_size(comm_, &n_ranks);
    io::HexCells cells;
    model_.fill_snapshot(cells);
    return io::write_hex_cells(dir, stem, cells, rank, n_ranks);
  }
  std::string snapshot_collection() const override { return "blocks.pvd"; }

  void describe(std::ostream& out) const override {
    const auto& d = model_;
    const auto& cfg = d.config();
    const double dt = d.time_step();
    const unsigned long steps = (unsigned long)std::ceil(end_time_ / dt - 1e-9);
    out << "blocks           " << d.n_blocks() << " (" << cfg.subdivisions[0] << " x "
        << cfg.subdivisions[1] << " x " << cfg.subdivisions[2] << " coarse)\n"
        << "finest block     " << fmt("%.6g", d.finest_block_size()) << " m\n"
        << "contacts         " << d.n_contacts() << " (" << d.n_lp_points() << " lp points)\n"
        << "wave speeds      c_p " << fmt("%.1f", d.lattice_p_wave_speed()) << " m/s, c_s "
        << fmt("%.1f", d.lattice_s_wave_speed()) << " m/s (block lattice, along the axes)\n"
        << "critical step    " << fmt("%.6g", d.critical_time_step()) << " s\n"
        << "time step        " << fmt("%.6g", dt) << " s ("
        << fmt("%.3f", dt / d.critical_time_step()) << " of critical)\n"
        << "end time         " << fmt("%.6g", end_time_) << " s (" << steps << " steps)\n"
        << "memory estimate  " << fmt("%.1f", d.memory_bytes() / 1048576.0) << " MiB per rank\n"
        << "receivers        " << receivers_.size() << "\n";
    for (const auto& r : receivers_)
      out << "  " << r.station.name << " at " << vec_str(r.station.position) << " m in block "
          << r.block << "\n";
    if (d.has_charge()) {
      const auto* g = d.gas();
      const auto& q = cfg.charge;
      out << "charge           " << fmt("%.6g", q.explosive.mass) << " kg at "
          << vec_str(q.position) << " m, fires at " << fmt("%.6g", q.detonation_time) << " s; "
          << d.n_charge_blocks() << " blocks removed\n"
          << "  gas            P0 " << fmt("%.4g", g->initial_pressure()) << " Pa (eq. 21), Pk "
          << fmt("%.4g", g->transition_pressure()) << " Pa (eq. 22), V0 "
          << fmt("%.4g", g->charge_volume()) << " m^3\n"
          << "  cavity         " << fmt("%.4g", d.charge_cavity_volume()) << " m^3 ("
          << fmt("%.3g", d.charge_cavity_volume() / g->charge_volume()) << " x the charge); "
          << (q.charge_equivalent ? "the gas starts at P0 in the charge volume"
              : q.blocks_are_charge
                  ? "the charge blocks are the explosive: " +
                        fmt("%.4g", g->mass()) + " kg, not " +
                        fmt("%.4g", q.explosive.mass) + " kg"
                  : "gas pressure when it fills it " +
                        fmt("%.4g", g->pressure(d.charge_cavity_volume())) + " Pa")
          << "\n"
          << "  gas spring     omega " << fmt("%.4g", d.gas_frequency())
          << " rad/s: critical step from the gas alone " << fmt("%.4g", 2 / d.gas_frequency())
          << " s\n";
      if (!q.charge_equivalent && d.charge_cavity_volume() < 0.5 * g->charge_volume())
        out << "note             the cavity is smaller than the charge: refine less around "
               "it (or use a smaller charge); the gas starts compressed above P0\n";
    }
    if (cfg.geostatic && cfg.gravity > 0)
      for (int side = 0; side < 4; ++side)
        if (cfg.sides[side] == dem::SideType::free)
          out << "note             side " << dem::side_names[side]
              << " is free: the geostatic lateral stress there is not balanced and the rock "
                 "will move\n";
  }

  void add_figures(io::Json& s, double wall_seconds) const override {
    const auto& d = model_;
    const std::size_t broken = d.n_broken_points();
    s.set("n_blocks", d.n_blocks())
        .set("n_block_splits", d.topology_version())
        .set("n_contacts", d.n_contacts())
        .set("n_lp_points", d.n_lp_points())
        .set("dem_steps", d.steps())
        .set("dt_dem_s", d.time_step())
        .set("dt_dem_critical_s", d.critical_time_step())
        .set("block_steps_per_s",
             wall_seconds > 0 ? double(d.n_blocks()) * double(d.steps()) / wall_seconds : 0.0)
        .set("n_broken_lp_points", broken)
        .set("n_broken_lp_points_at_interface", d.n_tie_points() > 0 ? d.n_broken_points(true) : 0)
        .set("finest_block_m", d.finest_block_size());
    io::Json charges = io::Json::array();
    if (d.has_charge()) {
      const auto& q = d.config().charge;
      io::Json c = io::Json::object();
      c.set("position_m", std::vector<double>(q.position.begin(), q.position.end()))
          .set("mass_kg", q.explosive.mass)
          // the explosive the gas law holds (more than mass_kg with Gas volume = charge blocks)
          .set("gas_mass_kg", d.gas()->mass())
          .set("fire_time_s", q.detonation_time)
          .set("cavity_volume_m3", d.charge_cavity_volume());
      charges.push(c);
      s.set("peak_cavity_pressure_pa", peak_pressure_);
      const auto surface = d.surface_blocks();
      const auto crater =
          dem::measure_crater(surface, q.position, d.config().domain_max[2], q.crater_uplift);
      s.set("crater_radius_m", crater.radius)
          .set("crater_reach_m", crater.reach)
          .set("crater_uplift_threshold_m", crater.threshold)
          .set("crater_blocks", crater.blocks)
          .set("burden_m", crater.burden)
          .set("peak_surface_uplift_m", crater.peak_uplift);
      // Surface blocks broken free (all joints broken): a damage measure, not the crater: with
      // no-tension joints the reflected wave frees surface blocks far outside it.
      double free_area = 0;
      for (const auto& b : surface)
        if (b.free) free_area += b.area;
      s.set("broken_free_surface_radius_m", std::sqrt(free_area / M_PI));
    }
    s.set("charges", charges);
  }

 private:
  struct Receiver {
    io::Station station;
    int block;
  };
  MPI_Comm comm_;
  dem::DemModel model_;
  double end_time_;
  std::vector<Receiver> receivers_;
  std::vector<std::array<double, 3>> cavity_;  // time, volume, pressure
  unsigned topology_version_ = 0;
  double peak_pressure_ = 0;
};

}  // namespace

std::unique_ptr<Part> make_dem_part(const dem::DemConfig& config, double end_time, MPI_Comm comm) {
  return std::make_unique<DemPart>(config, end_time, comm);
}

}  // namespace blastfield::coupling
