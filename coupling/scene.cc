#include "coupling/format.h"
#include "coupling/scene.h"

#include <sys/stat.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include "coupling/coupled_scene.h"
#include "coupling/interface.h"
#include "coupling/part.h"
#include "coupling/scene_input.h"
#include "dem/dem_model.h"
#include "fem/fem_model.h"
#include "dem/dem_parameters.h"
#include "fem/fem_parameters.h"
#include "io/input_error.h"
#include "io/json.h"
#include "io/machine.h"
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


}  // namespace

void declare_scene_parameters(io::ParameterRegistry& prm) {
  prm.declare_string("Scene name", "scene",
                     "Name of the scene; outputs go to output/<Scene name>/ unless "
                     "Output/Directory is set.");
  prm.declare_selection("Model", "dem", {"dem", "fem", "coupled"},
                        "Which parts run: dem (the block DEM alone; sections Blocks, Rock, ...), "
                        "fem (the far field alone; section Far field), or coupled (the DEM box "
                        "inside the far field, tied at its faces, one staggered explicit scheme).");
  prm.declare_double("End time", 1e-3, 0, 1e6, "s", "Simulated time of the run.");
  prm.declare_string("Output/Directory", "", "Output folder; empty: output/<Scene name>.");
  prm.declare_string("Output/Stations file", "",
                     "Receivers, one per line: name x y z [m]; relative paths are taken from the "
                     "scene file's folder. Empty: no receivers.");
  prm.declare_double("Output/Receiver interval", 0, 0, 1e6, "s",
                     "Sampling interval of receiver velocities (samples interpolated to exact "
                     "multiples of it); 0: the first step's length.");
  prm.declare_double("Output/Energy interval", 0, 0, 1e6, "s",
                     "Interval of energy ledger rows; 0: End time / 500.");
  prm.declare_double("Output/Snapshot interval", 0, 0, 1e6, "s",
                     "Interval of ParaView snapshots; 0: first and last step only.");
  prm.declare_bool("Output/Write snapshots", true, "Write ParaView snapshots at all.");
  prm.declare_double("Output/Progress interval", 5, 0, 1e6, "s (wall clock)",
                     "How often a progress line is printed; 0: never.");
  dem::declare_parameters(prm);
  fem::declare_parameters(prm);
  declare_coupled_parameters(prm);
}

Scene::Scene(const io::ParameterRegistry& prm, MPI_Comm comm, const std::string& output_override)
    : prm_(prm), comm_(comm) {
  MPI_Comm_rank(comm, &rank_);
  MPI_Comm_size(comm, &n_ranks_);
  SceneInput in = read_scene_input(prm, output_override);
  name_ = in.name;
  model_ = in.model;
  output_dir_ = in.output_dir;
  end_time_ = in.end_time;
  snapshot_interval_ = in.snapshot_interval;
  energy_interval_ = in.energy_interval;
  receiver_interval_ = in.receiver_interval;
  progress_interval_ = in.progress_interval;
  write_snapshots_ = in.write_snapshots;
  if (in.dem) parts_.push_back(make_dem_part(*in.dem, end_time_, comm));
  if (in.fem) {
    // A coupled far field is tied to the DEM's faces as built.
    if (in.dem) in.fem->ties = far_field_ties(*parts_[0]->dem_model());
    parts_.push_back(make_fem_part(*in.fem, end_time_, comm));
    if (in.coupled_fem_time_step > 0)
      parts_[1]->fem_model()->set_time_step_unchecked(in.coupled_fem_time_step);
  }
  if (in.dem && in.fem)
    interface_ = std::make_unique<Interface>(*parts_[0], *parts_[1]->fem_model(), comm);
  for (auto& p : parts_) (p->kind() == "dem" ? dem_part_ : fem_part_) = p.get();

  // Receivers: in the DEM where a block holds them, else in the far field.
  receivers_ = std::move(in.receivers);
  std::vector<io::Station> in_dem, in_fem;
  for (const auto& r : receivers_) {
    const bool dem_holds = dem_part_ && (!fem_part_ || dem_part_->dem_model()->locate(r.position) >= 0);
    auto& list = dem_holds ? in_dem : in_fem;
    receiver_home_.emplace_back(dem_holds ? dem_part_ : fem_part_, list.size());
    list.push_back(r);
  }
  if (dem_part_) dem_part_->set_receivers(in_dem);
  if (fem_part_ && dem_part_) {
    // In a coupled scene the far field is its box minus the DEM's: a receiver in neither part
    // is named in those terms.
    const auto& fc = fem_part_->fem_model()->config();
    const auto& dc = dem_part_->dem_model()->config();
    for (const auto& r : in_fem)
      for (int k = 0; k < 3; ++k)
        if (r.position[k] < fc.domain_min[k] || r.position[k] > fc.domain_max[k])
          throw io::InputError("Output/Stations file", r.name + " at " + vec_str(r.position) + " m",
                               "every receiver must lie in the DEM box " + vec_str(dc.domain_min) +
                                   " - " + vec_str(dc.domain_max) + " m or in the far field " +
                                   vec_str(fc.domain_min) + " - " + vec_str(fc.domain_max) +
                                   " m (far-field mesh)",
                               "Move it, or enlarge Far field/Domain min, max.");
    fem_part_->set_receivers(in_fem);
  } else if (fem_part_) {
    fem_part_->set_receivers(in_fem);
  }
  receiver_velocity_.resize(receivers_.size());
  receiver_dt_ = receiver_interval_ > 0 ? receiver_interval_ : time_step();
}

Scene::~Scene() = default;

dem::DemModel* Scene::dem() { return dem_part_ ? dem_part_->dem_model() : nullptr; }

void Scene::step(bool energy) {
  if (interface_) {
    interface_->advance(energy);
  } else {
    const auto t0 = Clock::now();
    parts_[0]->step();
    (dem_part_ ? wall_dem_ : wall_fem_) += seconds_since(t0);
  }
  ++n_steps_;
}

// A coupled scene's clock is the far field's: its windows end where the DEM's substeps do.
double Scene::time() const { return (fem_part_ ? fem_part_ : dem_part_)->time(); }
double Scene::time_step() const { return (fem_part_ ? fem_part_ : dem_part_)->time_step(); }
double Scene::last_step() const { return (fem_part_ ? fem_part_ : dem_part_)->last_step(); }
double Scene::sample_time() const { return (fem_part_ ? fem_part_ : dem_part_)->sample_time(); }

std::vector<std::array<double, 3>> Scene::receiver_velocities() const {
  std::vector<std::array<double, 3>> out(receivers_.size());
  std::vector<std::array<double, 3>> dv, fv;
  if (dem_part_) dv = dem_part_->receiver_velocities();
  if (fem_part_) fv = fem_part_->receiver_velocities();
  for (std::size_t r = 0; r < receivers_.size(); ++r)
    out[r] = receiver_home_[r].first == dem_part_ ? dv[receiver_home_[r].second]
                                                  : fv[receiver_home_[r].second];
  return out;
}

void Scene::log(const std::string& line) const {
  if (rank_ != 0) return;
  std::cout << line << std::endl;
  if (log_file_) *log_file_ << line << std::endl;
}

void Scene::warn(const std::string& kind, const std::string& text) {
  warnings_.push_back({kind, text});
  log(warnings_.back().said());
}

void add_notice(std::ostream& out, std::vector<Notice>& notices, Notice n) {
  out << n.kind << std::string(n.kind.size() < 17 ? 17 - n.kind.size() : 1, ' ') << n.text << "\n";
  notices.push_back(std::move(n));
}

void Scene::describe(std::ostream& out, std::vector<Notice>* kept) const {
  std::vector<Notice> notices;
  std::ostringstream text;
  text << "scene            " << name_ << "\n"
       << "model            " << model_ << "\n"
       << "ranks            " << n_ranks_ << "\n";
  for (const auto& p : parts_) {
    if (parts_.size() > 1) text << "---- " << (p->kind() == "dem" ? "near field (DEM)" : "far field (FEM)") << "\n";
    p->describe(text, notices);
  }
  if (interface_) {
    const auto* d = dem_part_->dem_model();
    const auto* f = fem_part_->fem_model();
    text << "---- interface\n"
         << "tie points       " << interface_->n_points() << " (4 per DEM face on the far field; "
         << "springs of the joint law, block centre to face: K = 2 x a joint's)\n"
         << "steps            far field " << fmt("%.6g", f->time_step()) << " s (critical "
         << fmt("%.6g", f->critical_time_step()) << " s with the ties), DEM "
         << fmt("%.6g", d->time_step()) << " s (critical " << fmt("%.6g", d->critical_time_step())
         << " s): " << interface_->substeps() << " DEM substeps per far-field step\n"
         << "end time         " << fmt("%.6g", end_time_) << " s ("
         << (unsigned long)std::ceil(end_time_ / f->time_step() - 1e-9) << " far-field steps)\n";
    const auto& dc = d->config();
    if (dc.contact_damping_ratio > 0 && f->config().damping_ratio == 0) {
      // The joints damp, the far field does not: the rock differs across the interface.
      const double L = (dc.domain_max[0] - dc.domain_min[0]) / dc.subdivisions[0];
      const double beta = dc.joint_damping_time(L);
      const double xi = dc.contact_damping_ratio;
      add_notice(text, notices,
                 {"note", "the joints damp (Contact damping ratio " + fmt("%.3g", xi) +
                              "), the far field does not: beyond the interface the waves keep "
                              "what the blocks would damp. The joints act on long waves as a "
                              "viscosity beta mu with beta = " + fmt("%.4g", beta) + " s for the " +
                              fmt("%.3g", L) +
                              " m blocks at the interface; for the same rock in the far field "
                              "set Far field/Damping/Damping ratio = " + fmt("%.3g", xi) +
                              ", Frequency 1 = 1e-6, Frequency 2 = " +
                              fmt("%.4g", xi / (M_PI * beta) - 1e-6) +
                              " (Rayleigh damping, which also damps the volumetric part; "
                              "docs/theory/coupling.md)"});
    }
    if (f->time_step() > f->critical_time_step())
      add_notice(text, notices,
                 {"warning", "the far-field step " + fmt("%.6g", f->time_step()) +
                                 " s exceeds the critical step with the ties " +
                                 fmt("%.6g", f->critical_time_step()) +
                                 " s: the run is likely to go unstable. Set 'Far field/Time "
                                 "step/Time step' to 0 (automatic) or below the critical step"});
  }
  text << "output           " << output_dir_ << "\n";
  if (rank_ == 0) out << text.str();
  if (kept) *kept = std::move(notices);
}

void Scene::write_inputs() const {
  if (rank_ != 0) return;
  std::ofstream(output_dir_ + "/original.prm") << prm_.original_text();
  std::ofstream prm_out(output_dir_ + "/parameters.prm");
  prm_.write_prm(prm_out);
  std::ofstream json_out(output_dir_ + "/parameters.json");
  prm_.write_json(json_out);
}

void Scene::sample_receivers(bool last) {
  // Samples at t0 + k receiver_dt_, interpolated between the steps around them.
  const double t = sample_time();
  const bool due = receiver_time_.empty() || t >= next_sample_ * (1 - 1e-12) - 1e-300;
  const bool due_next = t + time_step() >= next_sample_ * (1 - 1e-12);
  if (!due && !due_next && !last) return;
  const auto v = receiver_velocities();
  if (receiver_time_.empty()) {
    receiver_time_.push_back(t);
    for (std::size_t r = 0; r < receivers_.size(); ++r) receiver_velocity_[r].push_back(v[r]);
    next_sample_ = t + receiver_dt_;
  } else {
    while (t >= next_sample_ * (1 - 1e-12) && previous_time_ >= 0) {
      const double w = t > previous_time_ ? (next_sample_ - previous_time_) / (t - previous_time_) : 1;
      const double wc = std::min(1.0, std::max(0.0, w));
      receiver_time_.push_back(next_sample_);
      for (std::size_t r = 0; r < receivers_.size(); ++r) {
        std::array<double, 3> s;
        for (int k = 0; k < 3; ++k) s[k] = (1 - wc) * previous_velocity_[r][k] + wc * v[r][k];
        receiver_velocity_[r].push_back(s);
      }
      next_sample_ = receiver_time_.front() + double(receiver_time_.size()) * receiver_dt_;
    }
  }
  previous_time_ = t;
  previous_velocity_ = v;
}

void Scene::record_energy() {
  io::EnergyRow row;
  for (const auto& p : parts_)
    row += interface_ && p.get() == dem_part_ ? interface_->dem_energy() : p->energy();
  if (interface_) {
    row.interface += interface_->static_force_work();
    row.subcycling += interface_->subcycling_work();
  }
  const double t = time() - last_step();
  if (energy_.empty()) energy_.push_back({t, row, 0});
  const io::EnergyRow& first = energy_.front().row;
  // Relative to the whole energy content (stored elastic energy included, as for a
  // prestressed geostatic state), the usual convention of explicit codes.
  const double scale = std::fabs(row.kinetic) + std::fabs(row.elastic) +
                       std::fabs(row.interface) + row.dissipated() + std::fabs(row.external) +
                       std::fabs(first.kinetic);
  energy_scale_ = std::max(energy_scale_, scale);
  const double imbalance = std::fabs(row.total() - first.total());
  const double err = energy_scale_ > 0 ? imbalance / energy_scale_ : 0;
  max_imbalance_ = std::max(max_imbalance_, imbalance);
  max_balance_error_ = energy_scale_ > 0 ? max_imbalance_ / energy_scale_ : 0;
  if (energy_.size() > 1 || energy_.back().time != t) energy_.push_back({t, row, err});
}

std::string Scene::time_step_advice() const {
  std::ostringstream m;
  for (const auto& p : parts_) {
    const std::string key = p->time_step_parameter();
    const std::string factor = key.substr(0, key.rfind('/')) + "/Safety factor";
    m << (p.get() == parts_.front().get() ? "" : "; ") << (parts_.size() > 1 ? p->kind() + ": " : "")
      << "the time step " << fmt("%.6g", p->time_step()) << " s against a critical step of "
      << fmt("%.6g", p->critical_time_step()) << " s: reduce '" << key
      << "' (or set it to 0 for automatic) or '" << factor << "'";
  }
  return m.str() + ".";
}

void Scene::check_stability() const {
  const auto& e = energy_.back();
  const auto& first = energy_.front().row;
  bool finite = std::isfinite(e.row.total());
  for (const auto& p : parts_) finite = finite && !p->has_non_finite();
  const double grown = e.row.elastic - first.elastic + e.row.interface - first.interface +
                       std::fabs(e.row.kinetic);
  const double supplied =
      std::fabs(e.row.external) + std::fabs(first.kinetic) + e.row.dissipated();
  if (finite && grown <= 10 * supplied + 1e-9 * std::fabs(first.elastic + first.interface) + 1e-30)
    return;
  std::ostringstream m;
  m << "the run went unstable at t = " << fmt("%.6g", e.time) << " s (step " << steps() << "): ";
  if (!finite)
    m << "velocities became NaN or infinite";
  else
    m << "the elastic and kinetic energy grew to " << fmt("%.4g", grown)
      << " J while loads supplied only " << fmt("%.4g", supplied) << " J";
  m << ". " << time_step_advice();
  throw UnstableRun(m.str());
}

void Scene::write_snapshot() {
  if (!write_snapshots_) return;
  const auto t0 = Clock::now();
  char stem[64];
  std::string file;
  for (const auto& p : parts_) {
    std::snprintf(stem, sizeof stem, "%s_%05zu", p->kind() == "dem" ? "blocks" : "field",
                  snapshots_.size() / parts_.size());
    file = p->write_snapshot(output_dir_ + "/snapshots", stem);
    snapshots_.emplace_back(time(), "snapshots/" + file);
    if (rank_ != 0) continue;
    // One collection per part.
    std::vector<std::pair<double, std::string>> mine;
    for (std::size_t k = 0; k < snapshots_.size(); ++k)
      if (snapshots_[k].second.find(p->kind() == "dem" ? "/blocks_" : "/field_") != std::string::npos)
        mine.push_back(snapshots_[k]);
    io::write_pvd(output_dir_ + "/" + p->snapshot_collection(), mine);
  }
  wall_output_ += seconds_since(t0);
}

void Scene::write_results(const std::string& status, double wall_seconds) const {
  io::ReceiverHistory h;
  std::vector<std::array<double, 3>> charges;
  for (const auto& p : parts_)
    for (const auto& c : p->charge_positions()) charges.push_back(c);
  for (const auto& r : receivers_) {
    h.names.push_back(r.name);
    h.structures.push_back(r.structure);
    h.positions.push_back(r.position);
    double nearest = -1;
    for (const auto& c : charges) {
      const double dist = std::sqrt((r.position[0] - c[0]) * (r.position[0] - c[0]) +
                                    (r.position[1] - c[1]) * (r.position[1] - c[1]) +
                                    (r.position[2] - c[2]) * (r.position[2] - c[2]));
      nearest = nearest < 0 ? dist : std::min(nearest, dist);
    }
    h.distance_to_charge.push_back(nearest);
  }
  h.time = receiver_time_;
  h.velocity = receiver_velocity_;
  for (const auto& p : parts_) p->finish(output_dir_);
  double peak_memory = io::peak_resident_bytes();  // of the rank that holds the most
  MPI_Allreduce(MPI_IN_PLACE, &peak_memory, 1, MPI_DOUBLE, MPI_MAX, comm_);
  io::Json s = io::Json::object();
  s.set("scene", name_).set("status", status).set("model", model_).set("n_ranks", n_ranks_);
  s.set("charges", io::Json::array());
  // The scene's own figures; each part adds its own.
  s.set("steps", steps()).set("dt_s", (dem_part_ ? dem_part_ : fem_part_)->time_step());
  const double wall_interface = interface_ ? interface_->wall_seconds() : 0.0;
  const double wall_dem = interface_ ? interface_->wall_seconds_dem() : wall_dem_;
  const double wall_fem = interface_ ? interface_->wall_seconds_fem() : wall_fem_;
  for (const auto& p : parts_) p->add_figures(s, p.get() == dem_part_ ? wall_dem : wall_fem);
  if (interface_) {
    s.set("dem_substeps_per_fem_step", interface_->substeps())
        .set("n_tie_points", interface_->n_points())
        .set("energy_into_far_field_J", interface_->energy_into_far_field());
  }
  if (rank_ != 0) return;

  std::ostringstream params;
  prm_.write_json(params);
  io::write_receivers_h5(output_dir_ + "/receivers.h5", h, params.str(), name_);
  io::write_receivers_csv(output_dir_ + "/receivers.csv", h);

  std::ofstream e(output_dir_ + "/energy.csv");
  e << "# blastfield energy ledger, J. kinetic_J: 1/2 v(n-1/2).M.v(n+1/2) (the leapfrog's "
       "conserved kinetic term); elastic_J: stored in joint springs (DEM) or strain energy (FEM);\n"
       "# interface_J: stored in the ties between the DEM and the far field, plus the work of "
       "their t = 0 forces on the far field's motion (coupled scenes);\n"
       "# damping_J, friction_J, breakage_J: dissipated by damping, by sliding on joints, by "
       "joints breaking; boundary_J: absorbed by viscous (Lysmer) boundaries;\n"
       "# splitting_J: the springs' energy before minus after blocks split by themselves (the "
       "re-meshing; either sign);\n"
       "# subcycling_J: removed by the multi-rate interface, the ties' work as the DEM's "
       "substeps see it minus as the far field's steps see it (0 at one substep per step);\n"
       "# external_J: work of loads, gravity and boundary tractions; balance_error: |total - "
       "total(0)| / (energy scale),\n# total = kinetic+elastic+interface+dissipated+absorbed+"
       "subcycling-external.\n";
  e << "time_s,kinetic_J,elastic_J,damping_J,friction_J,breakage_J,boundary_J,external_J,"
       "splitting_J,interface_J,subcycling_J,balance_error\n";
  for (const auto& sample : energy_) {
    char buf[480];
    std::snprintf(buf, sizeof buf,
                  "%.9g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.12g,%.3e\n",
                  sample.time,
                  sample.row.kinetic, sample.row.elastic, sample.row.damping, sample.row.friction,
                  sample.row.breakage, sample.row.boundary, sample.row.external,
                  sample.row.splitting, sample.row.interface, sample.row.subcycling,
                  sample.balance_error);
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
      .set("external_J", last.external)
      .set("interface_J", last.interface)
      .set("subcycling_J", last.subcycling);
  io::Json parts = io::Json::object();
  if (dem_part_) parts.set("dem", wall_dem);
  if (fem_part_) parts.set("fem", wall_fem);
  if (interface_) parts.set("interface", wall_interface);
  parts.set("output", wall_output_);
  s.set("end_time_s", end_time_)
      .set("simulated_time_s", time())
      .set("wall_seconds", wall_seconds)
      .set("wall_seconds_by_part", parts)
      .set("peak_memory_mib", peak_memory / (1 << 20))
      .set("energy", energy)
      .set("energy_balance_error", max_balance_error_)
      .set("n_receivers", receivers_.size());
  io::Json warnings = io::Json::array();
  for (const auto& w : warnings_) warnings.push(w.said());
  s.set("warnings", warnings);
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
    describe(d, &warnings_);  // check's warnings and notes, for summary.json
    log(d.str());
  }
  write_inputs();
  write_snapshot();
  std::string status = "completed";
  int code = 0;
  auto last_progress = Clock::now();
  // Outputs on simulated time, not on step counts: self-splitting blocks can shorten the step.
  double next_energy = 0, next_snapshot = snapshot_interval_;
  const double end = end_time_ * (1 - 1e-12);
  try {
    while (time() < end) {
      const bool last = time() + time_step() >= end;
      const bool energy_step = n_steps_ == 0 || time() + time_step() >= next_energy || last;
      if (energy_step)
        for (auto& p : parts_) p->request_energy();
      step(energy_step);
      sample_receivers(last);
      if (energy_step) {
        record_energy();
        check_stability();
        // The row just taken is for the step that passed next_energy: aim past the time now.
        while (next_energy <= time() * (1 + 1e-12)) next_energy += energy_interval_;
      }
      if (snapshot_interval_ > 0 && time() >= next_snapshot * (1 - 1e-12) && !last) {
        write_snapshot();
        while (next_snapshot <= time() * (1 + 1e-12)) next_snapshot += snapshot_interval_;
      }
      if (progress_interval_ > 0 && seconds_since(last_progress) > progress_interval_) {
        last_progress = Clock::now();
        const double el = seconds_since(t_start), frac = std::min(1.0, time() / end_time_);
        char buf[200];
        std::snprintf(buf, sizeof buf,
                      "t = %.4g s of %.4g s (%.0f%%), step %lu, %.3g steps/s, ETA %.0f s, "
                      "memory %.2f GiB",
                      time(), end_time_, 100 * frac, steps(), double(steps()) / el,
                      el * (1 - frac) / frac, io::resident_bytes() / (1ull << 30));
        std::string line = buf;
        // Self-splitting runs grow: how many blocks there are now (a split zone's memory).
        if (dem_part_ && dem_part_->dem_model()->config().splitting.enabled)
          line += ", " + std::to_string(dem_part_->dem_model()->n_blocks()) + " blocks";
        log(line);
      }
    }
  } catch (const UnstableRun& e) {
    status = "unstable";
    code = 3;
    log(std::string("error: ") + e.what());
  } catch (const io::InputError& e) {
    // Something the scene asked for turned out impossible during the run (a split that would
    // reach the interface): stop with what was written so far, as for an unstable run.
    status = "stopped";
    code = 2;
    log(std::string("error: ") + e.what());
  }
  write_snapshot();
  if (interface_) {
    // The DEM box must hold the breakage: beyond it the far field carries intact rock.
    const std::size_t at_ties = dem_part_->dem_model()->n_broken_points(true);
    if (at_ties > 0)
      warn("warning", std::to_string(at_ties) +
                          " lp points broke on the joints of the blocks tied to the far field: the "
                          "breakage reached the interface, and the far field carries intact rock "
                          "where blocks would have broken. Enlarge the DEM box (Blocks/Domain "
                          "min, max).");
  }
  write_results(status, seconds_since(t_start));
  char buf[200];
  std::snprintf(buf, sizeof buf, "%s: %lu steps in %.2f s wall; energy balance error %.2e",
                status.c_str(), steps(), seconds_since(t_start), max_balance_error_);
  log(buf);
  log("results in " + output_dir_);
  return code;
}

}  // namespace blastfield::coupling
