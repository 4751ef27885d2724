// The block DEM as a part of a scene.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <ostream>

#include "coupling/format.h"
#include "coupling/part.h"
#include "dem/charge_schedule.h"
#include "dem/block_model.h"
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
      // The pressures acted during the step just taken, at its start time.
      const std::size_t n = model_.n_charges();
      peak_pressure_.resize(n, 0.0);
      cavity_.push_back(model_.time() - model_.last_step());
      for (std::size_t k = 0; k < n; ++k) {
        cavity_.push_back(model_.cavity_volume(k));
        cavity_.push_back(model_.cavity_pressure(k));
        peak_pressure_[k] = std::max(peak_pressure_[k], model_.cavity_pressure(k));
      }
    }
  }
  double time() const override { return model_.time(); }
  unsigned long steps() const override { return model_.steps(); }
  io::EnergyRow energy() const override { return model_.energy(); }
  bool has_non_finite() const override { return model_.has_non_finite(); }
  dem::DemModel* dem_model() override { return &model_; }
  std::vector<std::array<double, 3>> charge_positions() const override {
    std::vector<std::array<double, 3>> out;  // the charges that fire
    for (const auto& q : model_.config().charges)
      if (q.fires) out.push_back(q.centre());
    return out;
  }

  void finish(const std::string& dir) const override {
    int rank = 0;
    MPI_Comm_rank(comm_, &rank);
    if (!model_.has_charge()) return;
    const auto surface = model_.surface_blocks();  // collective
    if (rank != 0) return;
    const auto centres = charge_positions();
    {
      std::ofstream out(dir + "/surface.csv");
      out << "# top-surface blocks at the end: start centre, horizontal distance to the nearest "
             "charge, displacement, velocity, top area, all joints broken, largest speed of the "
             "top-face centre during the run (PPV)\n"
             "x0_m,y0_m,z0_m,r_m,ux_m,uy_m,uz_m,vx_m_s,vy_m_s,vz_m_s,area_m2,free,ppv_m_s\n";
      for (const auto& b : surface) {
        double r = 1e300;
        for (const auto& c : centres) r = std::min(r, std::hypot(b.x0[0] - c[0], b.x0[1] - c[1]));
        char buf[320];
        std::snprintf(buf, sizeof buf,
                      "%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%d,%.9g\n", b.x0[0],
                      b.x0[1], b.x0[2], r, b.u[0], b.u[1], b.u[2], b.v[0], b.v[1], b.v[2], b.area,
                      int(b.free), b.peak_speed);
        out << buf;
      }
    }
    // One charge: time_s,volume_m3,pressure_Pa; several: a volume and a pressure per charge.
    const auto& charges = model_.config().charges;
    std::ofstream out(dir + "/cavity.csv");
    out << "# charge cavities: volume from the current positions of their faces, gas pressure "
           "(eq. 19-22, or the prescribed history) acting during the step from time_s\ntime_s";
    for (const auto& q : charges)
      out << (charges.size() == 1 ? ",volume_m3,pressure_Pa"
                                  : ",volume_m3_" + q.name + ",pressure_Pa_" + q.name);
    out << "\n";
    const std::size_t row = 1 + 2 * charges.size();
    for (std::size_t r = 0; r + row <= cavity_.size(); r += row) {
      char buf[32];
      for (std::size_t k = 0; k < row; ++k) {
        std::snprintf(buf, sizeof buf, k ? ",%.9g" : "%.9g", cavity_[r + k]);
        out << buf;
      }
      out << "\n";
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

  void describe(std::ostream& out, std::vector<Notice>& notices) const override {
    const auto& d = model_;
    const auto& cfg = d.config();
    const double dt = d.time_step();
    const unsigned long steps = (unsigned long)std::ceil(end_time_ / dt - 1e-9);
    out << "blocks           " << d.n_blocks() << " (" << cfg.subdivisions[0] << " x "
        << cfg.subdivisions[1] << " x " << cfg.subdivisions[2] << " coarse)\n"
        << "finest block     " << fmt("%.6g", d.finest_block_size()) << " m\n"
        << "contacts         " << d.n_contacts() << " (" << d.n_lp_points() << " lp points)\n"
        << "wave speeds      c_p " << fmt("%.1f", d.lattice_p_wave_speed()) << " m/s, c_s "
        << fmt("%.1f", d.lattice_s_wave_speed())
        << (cfg.rock.isotropic ? " m/s (isotropic rock: in every direction)\n"
                               : " m/s (block lattice, along the axes)\n")
        << "critical step    " << fmt("%.6g", d.critical_time_step()) << " s\n"
        << "time step        " << fmt("%.6g", dt) << " s ("
        << fmt("%.3f", dt / d.critical_time_step()) << " of critical)\n"
        << "end time         " << fmt("%.6g", end_time_) << " s (" << steps << " steps)\n"
        << "memory estimate  " << fmt("%.1f", d.memory_bytes() / 1048576.0) << " MiB per rank\n"
        << "receivers        " << receivers_.size() << "\n";
    // A receiver in a block records that rigid block's motion at its point: for a passing
    // wave, the motion of the block's centre, up to half a block from the point.
    const dem::Blocks& B = d.blocks();
    for (const auto& r : receivers_) {
      const std::size_t b = std::size_t(r.block);
      out << "  " << r.station.name << " at " << vec_str(r.station.position) << " m in block "
          << r.block << " (" << fmt("%.6g", 2 * B.half[3 * b]) << " m, centre "
          << vec_str(std::array<double, 3>{B.x0[3 * b], B.x0[3 * b + 1], B.x0[3 * b + 2]}) << ")\n";
    }
    const std::size_t n_shown = cfg.charges.size() <= 12 ? cfg.charges.size() : 10;
    for (std::size_t k = 0; k < n_shown; ++k) {
      const auto* g = d.gas(k);
      const auto& q = cfg.charges[k];
      const double cavity_per_charge = d.charge_cavity_volume(k) / g->charge_volume();
      out << "charge " << q.name << (q.name.size() < 9 ? std::string(9 - q.name.size(), ' ') : " ")
          << fmt("%.6g", q.explosive.mass) << " kg "
          << (q.column ? "column " + vec_str(q.position) + " - " + vec_str(q.end) + " m"
                       : "at " + vec_str(q.position) + " m")
          << (q.fires ? ", fires at " + fmt("%.6g", 1e3 * q.detonation_time) + " ms"
                      : ", does not fire (Charge/Fire only)")
          << (q.column ? (q.along_column ? " from " + vec_str(q.position) + " at " +
                                               fmt("%.6g", q.explosive.detonation_velocity) + " m/s"
                                         : " (whole column at once)")
                       : "")
          << "; " << d.n_charge_blocks(k) << " blocks removed\n"
          << "  gas            P0 " << fmt("%.4g", g->initial_pressure()) << " Pa (eq. 21), Pk "
          << fmt("%.4g", g->transition_pressure()) << " Pa (eq. 22), V0 "
          << fmt("%.4g", g->charge_volume()) << " m^3\n"
          << "  cavity         " << fmt("%.4g", d.charge_cavity_volume(k)) << " m^3 ("
          << fmt("%.3g", cavity_per_charge) << " x the charge); "
          << (q.charge_equivalent ? "the gas starts at P0 in the charge volume"
              : q.blocks_are_charge
                  ? "the charge blocks are the explosive: " +
                        fmt("%.4g", g->mass()) + " kg, not " +
                        fmt("%.4g", q.explosive.mass) + " kg"
                  : "gas pressure when it fills it " +
                        fmt("%.4g", g->pressure(d.charge_cavity_volume(k))) + " Pa")
          << "\n";
      if (!q.column)  // measured for point cavities only
        out << "  wall blocks    " << fmt("%.4g", d.cavity_wall_block(k)) << " m, "
            << fmt("%.3g", d.cavity_sphere_radius(k) / d.cavity_wall_block(k))
            << " per radius of the sphere of its volume (" << fmt("%.4g", d.cavity_sphere_radius(k))
            << " m): in elastic rock its far field is about "
            << fmt("%.2g", 100 * d.cavity_source_excess(k))
            << "% above that sphere's (h / 2a; refine around the charge to lower it)\n";
      if (q.charge_equivalent && !q.prescribed && cavity_per_charge > 2)
        add_notice(out, notices,
                   {"note", "the cavity is " + fmt("%.3g", cavity_per_charge) +
                                " x the charge: the gas pushes on a wall larger than the charge's, "
                                "and the waves are too strong (coupled_breaking: 7.8 x the charge "
                                "gave 2.1 x the PPV at 10 m of a cavity of the charge's size, 62 x "
                                "gave 3.7 x; docs/theory/coupling.md). Refine around the charge "
                                "until the cavity holds about its volume"});
      if (!q.charge_equivalent && cavity_per_charge < 0.5)
        add_notice(out, notices,
                   {"note", "the cavity is smaller than the charge: refine less around it (or "
                            "use a smaller charge); the gas starts compressed above P0"});
    }
    if (n_shown < cfg.charges.size())
      out << "charges          ... and " << cfg.charges.size() - n_shown << " more (summary.json)\n";
    if (d.has_charge()) {
      out << "gas spring       omega " << fmt("%.4g", d.gas_frequency())
          << " rad/s: critical step from the gas alone " << fmt("%.4g", 2 / d.gas_frequency())
          << " s\n";
      const auto delays = dem::charge_per_delay(cfg.charges);
      double total = 0;
      for (const auto& q : cfg.charges) total += q.explosive.mass;
      out << "charge per delay " << delays.size() << " firing times, " << fmt("%.6g", total)
          << " kg in all\n";
      for (std::size_t k = 0; k < delays.size() && k < 12; ++k) {
        std::string names;
        for (std::size_t n = 0; n < delays[k].names.size() && n < 6; ++n)
          names += (n ? " " : "") + delays[k].names[n];
        if (delays[k].names.size() > 6) names += " ...";
        out << "  " << fmt("%8.6g", 1e3 * delays[k].time) << " ms  " << fmt("%.6g", delays[k].mass)
            << " kg (" << names << ")\n";
      }
      if (delays.size() > 12) out << "  ... and " << delays.size() - 12 << " more\n";
      out << "max charge/delay " << fmt("%.6g", dem::max_charge_per_delay(cfg.charges))
          << " kg (within any " << fmt("%.3g", 1e3 * dem::delay_window_s)
          << " ms, USBM RI 8507 / OSM): Q of the scaled distances\n";
    }
    if (const auto* cd = d.contact_detection())
      out << "new contacts     on: restitution " << fmt("%.3g", cfg.contact_detection.restitution)
          << " (damping ratio " << fmt("%.3g", cd->damping_ratio()) << "), stiffness "
          << fmt("%.3g", cfg.contact_detection.stiffness_factor) << " x the joints', margin "
          << fmt("%.3g", cd->margin()) << " m; a joint is released once its blocks are apart\n";
    if (cfg.geostatic && cfg.gravity > 0)
      for (int side = 0; side < 4; ++side)
        if (cfg.sides[side] == dem::SideType::free)
          add_notice(out, notices,
                     {"note", std::string("side ") + dem::side_names[side] +
                                  " is free: the geostatic lateral stress there is not balanced "
                                  "and the rock will move"});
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
    if (const auto* cd = d.contact_detection()) {
      io::Json c = io::Json::object();
      c.set("restitution", d.config().contact_detection.restitution)
          .set("damping_ratio", cd->damping_ratio())
          .set("stiffness_factor", d.config().contact_detection.stiffness_factor)
          .set("margin_m", cd->margin())
          .set("n_loose_blocks", cd->n_loose_blocks())
          .set("n_touching_pairs", cd->n_touching_total())
          .set("n_candidate_rebuilds", cd->n_rebuilds());
      const auto overlaps = cd->initial_overlaps();  // collective
      c.set("n_pairs_first_seen_overlapping", overlaps.first)
          .set("deepest_first_overlap_m", overlaps.second);
      s.set("contact_detection", c);
    }
    io::Json charges = io::Json::array();
    const auto& cfg = d.config();
    const std::vector<double> reach = d.broken_reach();  // collective
    for (std::size_t k = 0; k < cfg.charges.size(); ++k) {
      const auto& q = cfg.charges[k];
      io::Json c = io::Json::object();
      c.set("name", q.name)
          .set("shape", q.column ? "column" : "point")
          .set("position_m", std::vector<double>(q.position.begin(), q.position.end()));
      if (q.column) c.set("end_m", std::vector<double>(q.end.begin(), q.end.end()));
      c.set("cavity_wall_block_m", d.cavity_wall_block(k));
      if (!q.column)  // what the blocks on its wall add to its elastic far field (h / 2a)
        c.set("cavity_source_error_estimate", d.cavity_source_excess(k));
      c.set("mass_kg", q.explosive.mass)
          // the explosive the gas law holds (more than mass_kg with Gas volume = charge blocks)
          .set("gas_mass_kg", d.gas(k)->mass())
          .set("fire_time_s", q.detonation_time)
          .set("fires", q.fires)
          .set("cavity_volume_m3", d.charge_cavity_volume(k))
          .set("peak_cavity_pressure_pa", k < peak_pressure_.size() ? peak_pressure_[k] : 0.0)
          // how far from it joints broke (in a run with several firing charges, from any)
          .set("broken_reach_m", reach[k]);
      charges.push(c);
    }
    if (d.has_charge()) {
      double peak = 0;
      for (double p : peak_pressure_) peak = std::max(peak, p);
      s.set("peak_cavity_pressure_pa", peak);
      io::Json delays = io::Json::array();
      for (const auto& g : dem::charge_per_delay(cfg.charges)) {
        io::Json j = io::Json::object();
        io::Json names = io::Json::array();
        for (const auto& n : g.names) names.push(n);
        j.set("fire_time_s", g.time).set("mass_kg", g.mass).set("charges", names);
        delays.push(j);
      }
      s.set("charge_per_delay", delays)
          .set("max_charge_per_delay_kg", dem::max_charge_per_delay(cfg.charges))
          .set("delay_window_s", dem::delay_window_s);
    }
    if (cfg.charges.size() == 1) {
      // The crater of a single charge (with several, craters merge: not measured).
      const auto& q = cfg.charges.front();
      const auto surface = d.surface_blocks();
      const auto crater = dem::measure_crater(surface, q.position, cfg.domain_max[2], q.crater_uplift);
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
  std::vector<double> cavity_;  // per step: time, then volume and pressure of each charge
  unsigned topology_version_ = 0;
  std::vector<double> peak_pressure_;  // per charge, Pa
};

}  // namespace

std::unique_ptr<Part> make_dem_part(const dem::DemConfig& config, double end_time, MPI_Comm comm) {
  return std::make_unique<DemPart>(config, end_time, comm);
}

}  // namespace blastfield::coupling
