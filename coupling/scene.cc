#include "coupling/scene.h"

#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "coupling/part.h"
#include "dem/dem_parameters.h"
#include "fem/fem_parameters.h"
#include "io/input_error.h"
#include "io/json.h"
#include "io/parameters.h"
#include "io/receiver_output.h"
#include "io/vtu.h"

namespace blastfield::coupling {

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void make_directories(const std::string& path) {
  std::string cur;
  for (std::size_t i = 0; i < path.size(); ++i) {
    cur += path[i];
    if (path[i] == '/' || i + 1 == path.size()) mkdir(cur.c_str(), 0755);
  }
}

std::string fmt(const char* f, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v);
  return buf;
}


}  // namespace

void declare_scene_parameters(io::ParameterRegistry& prm) {
  prm.declare_string("Scene name", "scene",
                     "Name of the scene; outputs go to output/<Scene name>/ unless "
                     "Output/Directory is set.");
  prm.declare_selection("Model", "dem", {"dem", "fem"},
                        "Which parts run: dem (the block DEM alone; sections Blocks, Rock, ...) or "
                        "fem (the far field alone; section Far field). Coupled scenes follow.");
  prm.declare_double("End time", 1e-3, 0, 1e6, "s", "Simulated time of the run.");
  prm.declare_string("Output/Directory", "", "Output folder; empty: output/<Scene name>.");
  prm.declare_string("Output/Stations file", "",
                     "Receivers, one per line: name x y z [m]; relative paths are taken from the "
                     "scene file's folder. Empty: no receivers.");
  prm.declare_double("Output/Receiver interval", 0, 0, 1e6, "s",
                     "Sampling interval of receiver velocities; 0: every step.");
  prm.declare_double("Output/Energy interval", 0, 0, 1e6, "s",
                     "Interval of energy ledger rows; 0: End time / 500.");
  prm.declare_double("Output/Snapshot interval", 0, 0, 1e6, "s",
                     "Interval of ParaView snapshots; 0: first and last step only.");
  prm.declare_bool("Output/Write snapshots", true, "Write ParaView snapshots at all.");
  prm.declare_double("Output/Progress interval", 5, 0, 1e6, "s (wall clock)",
                     "How often a progress line is printed; 0: never.");
  dem::declare_parameters(prm);
  fem::declare_parameters(prm);
}

Scene::Scene(const io::ParameterRegistry& prm, MPI_Comm comm, const std::string& output_override)
    : prm_(prm), comm_(comm) {
  MPI_Comm_rank(comm, &rank_);
  MPI_Comm_size(comm, &n_ranks_);
  name_ = prm.get("Scene name");
  if (name_.empty() || name_.find('/') != std::string::npos)
    throw io::InputError("Scene name", name_, "a non-empty name without '/'",
                         "It names the output folder.");
  output_dir_ = !output_override.empty()         ? output_override
                : !prm.get("Output/Directory").empty() ? prm.get("Output/Directory")
                                                 : "output/" + name_;
  end_time_ = prm.get_double("End time");
  snapshot_interval_ = prm.get_double("Output/Snapshot interval");
  energy_interval_ = prm.get_double("Output/Energy interval");
  if (energy_interval_ <= 0) energy_interval_ = end_time_ / 500;
  receiver_interval_ = prm.get_double("Output/Receiver interval");
  progress_interval_ = prm.get_double("Output/Progress interval");
  write_snapshots_ = prm.get_bool("Output/Write snapshots");

  part_ = prm.get("Model") == "fem" ? make_fem_part(prm, comm) : make_dem_part(prm, comm);
  const std::string stations = prm.get_path("Output/Stations file");
  if (!stations.empty()) receivers_ = io::read_stations(stations, "Output/Stations file");
  part_->set_receivers(receivers_);
  receiver_velocity_.resize(receivers_.size());
}

Scene::~Scene() = default;

dem::DemModel* Scene::dem() { return part_->dem_model(); }

void Scene::log(const std::string& line) const {
  if (rank_ != 0) return;
  std::cout << line << std::endl;
  if (log_file_) *log_file_ << line << std::endl;
}

void Scene::describe(std::ostream& out) const {
  std::ostringstream text;
  text << "scene            " << name_ << "\n"
       << "model            " << part_->kind() << "\n"
       << "ranks            " << n_ranks_ << "\n";
  part_->describe(text);
  text << "output           " << output_dir_ << "\n";
  if (rank_ == 0) out << text.str();
}

void Scene::write_inputs() const {
  if (rank_ != 0) return;
  std::ofstream(output_dir_ + "/original.prm") << prm_.original_text();
  std::ofstream prm_out(output_dir_ + "/parameters.prm");
  prm_.write_prm(prm_out);
  std::ofstream json_out(output_dir_ + "/parameters.json");
  prm_.write_json(json_out);
}

void Scene::sample_receivers() {
  receiver_time_.push_back(part_->sample_time());
  const auto v = part_->receiver_velocities();
  for (std::size_t r = 0; r < receivers_.size(); ++r) receiver_velocity_[r].push_back(v[r]);
}

void Scene::record_energy() {
  const io::EnergyRow row = part_->energy();
  const double t = part_->time() - part_->last_step();
  if (energy_.empty()) energy_.push_back({t, row, 0});
  const io::EnergyRow& first = energy_.front().row;
  // Relative to the whole energy content (stored elastic energy included, as for a
  // prestressed geostatic state), the usual convention of explicit codes.
  const double scale = std::fabs(row.kinetic) + std::fabs(row.elastic) + row.dissipated() +
                       std::fabs(row.external) + std::fabs(first.kinetic);
  energy_scale_ = std::max(energy_scale_, scale);
  // Relative to the largest energy in play so far (the usual convention of explicit codes).
  const double imbalance = std::fabs(row.total() - first.total());
  const double err = energy_scale_ > 0 ? imbalance / energy_scale_ : 0;
  max_imbalance_ = std::max(max_imbalance_, imbalance);
  max_balance_error_ = energy_scale_ > 0 ? max_imbalance_ / energy_scale_ : 0;
  if (energy_.size() > 1 || energy_.back().time != t) energy_.push_back({t, row, err});
}

void Scene::check_stability() const {
  const auto& e = energy_.back();
  const auto& first = energy_.front().row;
  const bool finite = std::isfinite(e.row.total()) && !part_->has_non_finite();
  const double grown = e.row.elastic - first.elastic + std::fabs(e.row.kinetic);
  const double supplied =
      std::fabs(e.row.external) + std::fabs(first.kinetic) + e.row.dissipated();
  if (finite && grown <= 10 * supplied + 1e-9 * std::fabs(first.elastic) + 1e-30) return;
  std::ostringstream m;
  m << "the run went unstable at t = " << fmt("%.6g", e.time) << " s (step " << part_->steps()
    << "): ";
  if (!finite)
    m << "velocities became NaN or infinite";
  else
    m << "the elastic and kinetic energy grew to " << fmt("%.4g", grown)
      << " J while loads supplied only " << fmt("%.4g", supplied) << " J";
  const std::string key = part_->time_step_parameter();
  const std::string factor = key.substr(0, key.rfind('/')) + "/Safety factor";
  m << ". The time step " << fmt("%.6g", part_->time_step()) << " s against a critical step of "
    << fmt("%.6g", part_->critical_time_step()) << " s: reduce '" << key
    << "' (or set it to 0 for automatic) or '" << factor << "'.";
  throw UnstableRun(m.str());
}

void Scene::write_snapshot() {
  if (!write_snapshots_) return;
  const auto t0 = Clock::now();
  char stem[64];
  std::snprintf(stem, sizeof stem, "%s_%05zu", part_->kind() == "dem" ? "blocks" : "field",
                snapshots_.size());
  const std::string file = part_->write_snapshot(output_dir_ + "/snapshots", stem);
  snapshots_.emplace_back(part_->time(), "snapshots/" + file);
  if (rank_ == 0) io::write_pvd(output_dir_ + "/" + part_->snapshot_collection(), snapshots_);
  wall_output_ += seconds_since(t0);
}

void Scene::write_results(const std::string& status, double wall_seconds) const {
  io::ReceiverHistory h;
  for (const auto& r : receivers_) {
    h.names.push_back(r.name);
    h.positions.push_back(r.position);
    double nearest = -1;
    for (const auto& c : part_->charge_positions()) {
      const double dist = std::sqrt((r.position[0] - c[0]) * (r.position[0] - c[0]) +
                                    (r.position[1] - c[1]) * (r.position[1] - c[1]) +
                                    (r.position[2] - c[2]) * (r.position[2] - c[2]));
      nearest = nearest < 0 ? dist : std::min(nearest, dist);
    }
    h.distance_to_charge.push_back(nearest);
  }
  h.time = receiver_time_;
  h.velocity = receiver_velocity_;
  part_->finish(output_dir_);
  io::Json s = io::Json::object();
  s.set("scene", name_).set("status", status).set("model", part_->kind()).set("n_ranks", n_ranks_);
  part_->add_figures(s, wall_part_);
  if (rank_ != 0) return;

  std::ostringstream params;
  prm_.write_json(params);
  io::write_receivers_h5(output_dir_ + "/receivers.h5", h, params.str(), name_);
  io::write_receivers_csv(output_dir_ + "/receivers.csv", h);

  std::ofstream e(output_dir_ + "/energy.csv");
  e << "# blastfield energy ledger, J. kinetic_J: 1/2 v(n-1/2).M.v(n+1/2) (the leapfrog's "
       "conserved kinetic term); elastic_J: stored in joint springs (DEM) or strain energy (FEM);\n"
       "# damping_J, friction_J, breakage_J: dissipated by damping, by sliding on joints, by "
       "joints breaking; boundary_J: absorbed by viscous (Lysmer) boundaries;\n"
       "# splitting_J: the springs' energy before minus after blocks split by themselves (the "
       "re-meshing; either sign);\n"
       "# external_J: work of loads, gravity and boundary tractions; balance_error: |total - "
       "total(0)| / (energy scale), total = kinetic+elastic+dissipated+absorbed-external.\n";
  e << "time_s,kinetic_J,elastic_J,damping_J,friction_J,breakage_J,boundary_J,external_J,"
       "splitting_J,balance_error\n";
  for (const auto& sample : energy_) {
    char buf[400];
    std::snprintf(buf, sizeof buf, "%.9g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.3e\n",
                  sample.time, sample.row.kinetic, sample.row.elastic, sample.row.damping,
                  sample.row.friction, sample.row.breakage, sample.row.boundary,
                  sample.row.external, sample.row.splitting, sample.balance_error);
    e << buf;
  }

  const io::EnergyRow last = energy_.empty() ? io::EnergyRow{} : energy_.back().row;
  io::Json energy = io::Json::object();
  energy.set("time_s", energy_.empty() ? 0.0 : energy_.back().time)
      .set("kinetic_J", last.kinetic)
      .set("elastic_J", last.elastic)
      .set("damping_J", last.damping)
      .set("friction_J", last.friction)
      .set("breakage_J", last.breakage)
      .set("splitting_J", last.splitting)
      .set("boundary_J", last.boundary)
      .set("external_J", last.external);
  io::Json parts = io::Json::object();
  const bool is_dem = part_->kind() == "dem";
  parts.set("dem", is_dem ? wall_part_ : 0.0)
      .set("fem", is_dem ? 0.0 : wall_part_)
      .set("interface", 0.0)
      .set("output", wall_output_);
  s.set("end_time_s", end_time_)
      .set("simulated_time_s", part_->time())
      .set("wall_seconds", wall_seconds)
      .set("wall_seconds_by_part", parts)
      .set("energy", energy)
      .set("energy_balance_error", max_balance_error_)
      .set("n_receivers", receivers_.size());
  std::ofstream(output_dir_ + "/summary.json") << s.dump();
}

int Scene::run() {
  const auto t_start = Clock::now();
  if (rank_ == 0) {
    make_directories(output_dir_ + "/snapshots");
    log_file_ = std::make_unique<std::ofstream>(output_dir_ + "/log.txt");
  }
  MPI_Barrier(comm_);
  {
    std::ostringstream d;
    describe(d);
    log(d.str());
  }
  write_inputs();
  auto& d = *part_;
  const double dt = d.time_step();
  const unsigned long every_energy = std::max(1ul, (unsigned long)std::llround(energy_interval_ / dt));
  const unsigned long every_receiver =
      std::max(1ul, (unsigned long)std::llround(receiver_interval_ / dt));
  const unsigned long every_snapshot =
      snapshot_interval_ > 0 ? std::max(1ul, (unsigned long)std::llround(snapshot_interval_ / dt))
                             : 0;
  write_snapshot();
  std::string status = "completed";
  int code = 0;
  auto last_progress = Clock::now();
  try {
    // By time, not by a step count: self-splitting blocks can shorten the step.
    for (unsigned long s = 0; d.time() < end_time_ * (1 - 1e-12); ++s) {
      const bool last = d.time() + d.time_step() >= end_time_ * (1 - 1e-12);
      const bool energy_step = s == 0 || (s + 1) % every_energy == 0 || last;
      if (energy_step) d.request_energy();
      const auto t0 = Clock::now();
      d.step();
      wall_part_ += seconds_since(t0);
      if (s % every_receiver == 0) sample_receivers();
      if (energy_step) {
        record_energy();
        check_stability();
      }
      if (every_snapshot && (s + 1) % every_snapshot == 0 && !last) write_snapshot();
      if (progress_interval_ > 0 && seconds_since(last_progress) > progress_interval_) {
        last_progress = Clock::now();
        const double el = seconds_since(t_start), frac = std::min(1.0, d.time() / end_time_);
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      "t = %.4g s of %.4g s (%.0f%%), step %lu, %.3g steps/s, ETA %.0f s",
                      d.time(), end_time_, 100 * frac, s + 1, double(s + 1) / el,
                      el * (1 - frac) / frac);
        log(buf);
      }
    }
  } catch (const UnstableRun& e) {
    status = "unstable";
    code = 3;
    log(std::string("error: ") + e.what());
  }
  write_snapshot();
  write_results(status, seconds_since(t_start));
  char buf[200];
  std::snprintf(buf, sizeof buf, "%s: %lu steps in %.2f s wall; energy balance error %.2e",
                status.c_str(), d.steps(), seconds_since(t_start), max_balance_error_);
  log(buf);
  log("results in " + output_dir_);
  return code;
}

}  // namespace blastfield::coupling
