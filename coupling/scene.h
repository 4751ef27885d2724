// A scene: what a parameter file describes as a whole (which parts run, for how long, what is
// recorded), and the run of it: time loop, energy ledger, receivers, snapshots, summary.json.
// This is the only place that sees both dem/ and fem/ (through coupling/part.h).
#pragma once

#include <mpi.h>

#include <array>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "io/energy.h"
#include "io/stations.h"

namespace blastfield::io {
class ParameterRegistry;
}
namespace blastfield::dem {
class DemModel;
}
namespace blastfield::coupling {
class Part;
struct Notice;
}

namespace blastfield::coupling {

void declare_scene_parameters(io::ParameterRegistry& prm);

// Thrown when a run goes unstable; the message says what was seen and what to change.
struct UnstableRun : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class Interface;

class Scene {
 public:
  // Builds every part (and the interface of a coupled scene); throws io::InputError for
  // anything wrong, before any step is taken.
  Scene(const io::ParameterRegistry& prm, MPI_Comm comm, const std::string& output_override);
  ~Scene();

  // What `blastfield check` prints; its warnings and notes also into `notices`.
  void describe(std::ostream& out, std::vector<Notice>* notices = nullptr) const;
  // Runs to the end time and writes every output. Returns 0, or 3 if the run went unstable
  // (outputs written so far are kept and the summary says so).
  int run();

  const std::string& output_directory() const { return output_dir_; }
  dem::DemModel* dem();  // the block model, if the scene has one

 private:
  // The scene's step: the one part's step, or one window of the coupled scheme.
  void step(bool energy);
  double time() const;
  double time_step() const;   // of the next step
  double last_step() const;   // of the step just taken
  unsigned long steps() const { return n_steps_; }
  double sample_time() const;  // of the velocities the parts report now
  std::vector<std::array<double, 3>> receiver_velocities() const;  // collective
  void log(const std::string& line) const;
  // A warning or note of the run: logged, and kept for summary.json's `warnings`.
  void warn(const std::string& kind, const std::string& text);
  void write_inputs() const;
  void sample_receivers(bool last);
  void record_energy();
  void write_snapshot();
  void write_results(const std::string& status, double wall_seconds) const;
  void check_stability() const;
  std::string time_step_advice() const;

  const io::ParameterRegistry& prm_;
  MPI_Comm comm_;
  int rank_ = 0, n_ranks_ = 1;
  std::string name_, model_, output_dir_;
  double end_time_ = 0;
  double snapshot_interval_ = 0, energy_interval_ = 0, receiver_interval_ = 0;
  double progress_interval_ = 5;
  bool write_snapshots_ = true;
  // The parts (DEM first), and the interface between them in a coupled scene.
  std::vector<std::unique_ptr<Part>> parts_;
  Part* dem_part_ = nullptr;
  Part* fem_part_ = nullptr;
  std::unique_ptr<Interface> interface_;
  unsigned long n_steps_ = 0;
  // Receivers: where each lies (part, index among that part's receivers).
  std::vector<io::Station> receivers_;
  std::vector<std::pair<Part*, std::size_t>> receiver_home_;
  // Samples on simulated time: every receiver_dt_ from the first sample, linearly interpolated
  // between the steps around each sample time (so a changing step leaves them even).
  double receiver_dt_ = 0, next_sample_ = 0;
  double previous_time_ = -1;
  std::vector<std::array<double, 3>> previous_velocity_;
  std::vector<double> receiver_time_;
  std::vector<std::vector<std::array<double, 3>>> receiver_velocity_;
  struct EnergySample {
    double time;
    io::EnergyRow row;
    double balance_error;
  };
  std::vector<EnergySample> energy_;
  double energy_scale_ = 0, max_imbalance_ = 0, max_balance_error_ = 0;
  std::vector<std::pair<double, std::string>> snapshots_;
  double wall_dem_ = 0, wall_fem_ = 0, wall_output_ = 0;
  mutable std::unique_ptr<std::ofstream> log_file_;
  // What `check` warned or noted (its `warning` and `note` lines) and what the run warned
  // about on its way, in order (rank 0).
  std::vector<Notice> warnings_;
};

}  // namespace blastfield::coupling
