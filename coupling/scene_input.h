// What a scene file says, read and checked, before anything is built: the scene's own values,
// each part's config and the receivers. Scene builds from it; the input fuzzer
// (tests/fuzz_input.cc) drives the whole input path through it without building a mesh.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "dem/dem_config.h"
#include "fem/fem_config.h"
#include "io/stations.h"

namespace blastfield::io {
class ParameterRegistry;
}

namespace blastfield::coupling {

struct SceneInput {
  std::string name, model, output_dir;
  double end_time = 0;
  double snapshot_interval = 0, energy_interval = 0, receiver_interval = 0;
  double progress_interval = 5;
  bool write_snapshots = true;
  std::optional<dem::DemConfig> dem;  // Model = dem or coupled
  std::optional<fem::FemConfig> fem;  // Model = fem or coupled (coupled: ties still empty)
  double coupled_fem_time_step = 0;   // coupled: Far field/Time step as given (0: automatic)
  std::vector<io::Station> receivers;
};

// Throws io::InputError for anything wrong in the scene's values; nothing else for any input.
// output_override (--output) replaces Output/Directory when not empty.
SceneInput read_scene_input(const io::ParameterRegistry& prm, const std::string& output_override);

}  // namespace blastfield::coupling
