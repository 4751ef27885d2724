// The deal.II far field as a part of a scene.
#include <cmath>
#include <cstdio>
#include <ostream>

#include "coupling/part.h"
#include "fem/fem_model.h"
#include "fem/fem_parameters.h"
#include "io/parameters.h"

namespace blastfield::coupling {

namespace {

class FemPart : public Part {
 public:
  FemPart(const fem::FemConfig& config, double end_time, MPI_Comm comm)
      : model_(config, comm), end_time_(end_time) {}

  std::string kind() const override { return "fem"; }
  double time_step() const override { return model_.time_step(); }
  double critical_time_step() const override { return model_.critical_time_step(); }
  std::string time_step_parameter() const override { return "Far field/Time step/Time step"; }
  void step() override { model_.step(); }
  double time() const override { return model_.time(); }
  unsigned long steps() const override { return model_.steps(); }
  io::EnergyRow energy() const override { return model_.energy(); }
  void request_energy() override { model_.request_energy(); }
  fem::FemModel* fem_model() override { return &model_; }
  bool has_non_finite() const override { return model_.has_non_finite(); }
  void set_receivers(const std::vector<io::Station>& stations) override {
    model_.set_receivers(stations);
    stations_ = stations;
  }
  std::vector<std::array<double, 3>> receiver_velocities() const override {
    return model_.receiver_velocities();
  }
  // v(n+1/2), like the DEM.
  double sample_time() const override { return model_.time() - 0.5 * model_.time_step(); }
  std::string write_snapshot(const std::string& dir, const std::string& stem) const override {
    return model_.write_snapshot(dir, stem);
  }
  std::string snapshot_collection() const override { return "field.pvd"; }
  void describe(std::ostream& out, std::vector<Notice>&) const override {
    model_.describe(out);
    const double dt = model_.time_step();
    char buf[160];
    std::snprintf(buf, sizeof buf, "end time         %.6g s (%lu steps)\n", end_time_,
                  (unsigned long)std::ceil(end_time_ / dt - 1e-9));
    out << buf;
    // Each receiver where it was found in the mesh (values are interpolated at the point).
    const auto found = model_.receiver_locations();
    out << "receivers        " << stations_.size() << "\n";
    for (std::size_t r = 0; r < stations_.size(); ++r) {
      const auto& p = stations_[r].position;
      const double err = std::sqrt((found[r][0] - p[0]) * (found[r][0] - p[0]) +
                                   (found[r][1] - p[1]) * (found[r][1] - p[1]) +
                                   (found[r][2] - p[2]) * (found[r][2] - p[2]));
      std::snprintf(buf, sizeof buf, "  %s at (%g, %g, %g) m, located %.3g m from it\n",
                    stations_[r].name.c_str(), found[r][0], found[r][1], found[r][2], err);
      out << buf;
    }
  }
  void add_figures(io::Json& s, double wall_seconds) const override {
    s.set("n_fem_dofs", model_.n_dofs())
        .set("n_fem_cells", model_.n_cells())
        .set("fem_steps", model_.steps())
        .set("dt_fem_s", model_.time_step())
        .set("dt_fem_critical_s", model_.critical_time_step())
        .set("fem_carried_frequency_hz",
             io::Json(std::vector<double>{model_.carried_frequencies()[0],
                                          model_.carried_frequencies()[1]}))
        .set("dof_steps_per_s", wall_seconds > 0 ? double(model_.n_dofs()) *
                                                       double(model_.steps()) / wall_seconds
                                                 : 0.0);
  }
  void finish(const std::string& dir) const override {
    if (model_.config().surface_ppv) model_.write_surface_ppv(dir);
  }

 private:
  fem::FemModel model_;
  double end_time_;
  std::vector<io::Station> stations_;
};

}  // namespace

std::unique_ptr<Part> make_fem_part(const fem::FemConfig& config, double end_time, MPI_Comm comm) {
  return std::make_unique<FemPart>(config, end_time, comm);
}

}  // namespace blastfield::coupling
