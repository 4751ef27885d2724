// One simulated part of a scene (the block DEM, or the far field) as the time loop sees it:
// step, energy ledger, receivers, snapshots, figures for summary.json. The scene drives parts
// through this interface and never needs to know which model is behind it.
#pragma once

#include <mpi.h>

#include <array>
#include <iosfwd>
#include <memory>
#include <string>
#include <vector>

#include "io/energy.h"
#include "io/json.h"
#include "io/stations.h"

namespace blastfield::io {
class ParameterRegistry;
}
namespace blastfield::dem {
class DemModel;
struct DemConfig;
}
namespace blastfield::fem {
class FemModel;
struct FemConfig;
}

namespace blastfield::coupling {

// A warning or note of a scene's set-up: printed by `check` as its own line, kept in
// summary.json's `warnings` ("warning: text").
struct Notice {
  std::string kind;  // "warning" or "note"
  std::string text;
  std::string said() const { return kind + ": " + text; }  // as the log and summary.json say it
};
// Prints n as `check`'s line ("warning          text") and keeps it.
void add_notice(std::ostream& out, std::vector<Notice>& notices, Notice n);

class Part {
 public:
  virtual ~Part() = default;
  virtual std::string kind() const = 0;  // "dem" or "fem"
  virtual double time_step() const = 0;
  // The length of the step just taken; differs from time_step() when the step changes.
  virtual double last_step() const { return time_step(); }
  virtual double critical_time_step() const = 0;
  virtual std::string time_step_parameter() const = 0;  // what the user changes if unstable
  virtual void request_energy() {}
  virtual void step() = 0;  // collective
  virtual double time() const = 0;
  virtual unsigned long steps() const = 0;
  virtual io::EnergyRow energy() const = 0;  // collective
  virtual bool has_non_finite() const = 0;   // collective
  // Throws io::InputError for a receiver outside the part.
  virtual void set_receivers(const std::vector<io::Station>& stations) = 0;
  // Velocity of every receiver (m/s) at time sample_time(); collective, the same on all ranks.
  virtual std::vector<std::array<double, 3>> receiver_velocities() const = 0;
  virtual double sample_time() const = 0;
  // Writes a ParaView snapshot; returns the .pvtu name relative to `dir`. Collective.
  virtual std::string write_snapshot(const std::string& dir, const std::string& stem) const = 0;
  virtual std::string snapshot_collection() const = 0;  // e.g. "blocks.pvd"
  // What `check` prints (collective; rank 0's text is printed), its warnings and notes also
  // kept in `notices` (for summary.json's `warnings`).
  virtual void describe(std::ostream& out, std::vector<Notice>& notices) const = 0;
  // Adds this part's own figures (and only those) to summary.json. Collective.
  virtual void add_figures(io::Json& summary, double wall_seconds) const = 0;
  virtual void finish(const std::string& dir) const {}  // collective; final fields
  // The model behind the part, for the interface of a coupled scene and for tests.
  virtual dem::DemModel* dem_model() { return nullptr; }
  virtual fem::FemModel* fem_model() { return nullptr; }
  // Charge centres (m), for receivers' distance to the nearest charge.
  virtual std::vector<std::array<double, 3>> charge_positions() const { return {}; }
};

// The parts as the scene's parameters describe them (a coupled scene adjusts the configs first:
// coupling/coupled_scene.h).
std::unique_ptr<Part> make_dem_part(const dem::DemConfig& config, double end_time, MPI_Comm comm);
std::unique_ptr<Part> make_fem_part(const fem::FemConfig& config, double end_time, MPI_Comm comm);

}  // namespace blastfield::coupling
