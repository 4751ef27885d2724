// The block DEM as a part of a scene.
#include <cmath>
#include <cstdio>
#include <ostream>

#include "coupling/part.h"
#include "dem/dem_model.h"
#include "dem/dem_parameters.h"
#include "io/input_error.h"
#include "io/parameters.h"
#include "io/vtu.h"

namespace blastfield::coupling {

namespace {

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}

std::string vec_str(const std::array<double, 3>& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", p[0], p[1], p[2]);
  return buf;
}

class DemPart : public Part {
 public:
  DemPart(const io::ParameterRegistry& prm, MPI_Comm comm)
      : comm_(comm), model_(dem::read_config(prm), comm), end_time_(prm.get_double("End time")) {}

  std::string kind() const override { return "dem"; }
  double time_step() const override { return model_.time_step(); }
  double critical_time_step() const override { return model_.critical_time_step(); }
  std::string time_step_parameter() const override { return "Time step/Time step"; }
  void request_energy() override { model_.request_energy(); }
  void step() override { model_.step(); }
  double time() const override { return model_.time(); }
  unsigned long steps() const override { return model_.steps(); }
  io::EnergyRow energy() const override { return model_.energy(); }
  bool has_non_finite() const override { return model_.has_non_finite(); }
  dem::DemModel* dem_model() override { return &model_; }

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
  double sample_time() const override { return model_.time() - 0.5 * model_.time_step(); }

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
        .set("n_contacts", d.n_contacts())
        .set("n_lp_points", d.n_lp_points())
        .set("n_fem_dofs", 0)
        .set("steps", d.steps())
        .set("dt_s", d.time_step())
        .set("dt_critical_s", d.critical_time_step())
        .set("block_steps_per_s",
             wall_seconds > 0 ? double(d.n_blocks()) * double(d.steps()) / wall_seconds : 0.0)
        .set("n_broken_lp_points", broken)
        .set("finest_block_m", d.finest_block_size());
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
};

}  // namespace

std::unique_ptr<Part> make_dem_part(const io::ParameterRegistry& prm, MPI_Comm comm) {
  return std::make_unique<DemPart>(prm, comm);
}

}  // namespace blastfield::coupling
