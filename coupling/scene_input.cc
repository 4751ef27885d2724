#include "coupling/scene_input.h"

#include "coupling/coupled_scene.h"
#include "dem/dem_parameters.h"
#include "fem/fem_parameters.h"
#include "io/input_error.h"
#include "io/parameters.h"

namespace blastfield::coupling {

SceneInput read_scene_input(const io::ParameterRegistry& prm, const std::string& output_override) {
  SceneInput in;
  in.name = prm.get("Scene name");
  if (in.name.empty() || in.name.find('/') != std::string::npos)
    throw io::InputError("Scene name", in.name, "a non-empty name without '/'",
                         "It names the output folder.");
  in.output_dir = !output_override.empty()               ? output_override
                  : !prm.get("Output/Directory").empty() ? prm.get("Output/Directory")
                                                         : "output/" + in.name;
  in.end_time = prm.get_double("End time");
  in.snapshot_interval = prm.get_double("Output/Snapshot interval");
  in.energy_interval = prm.get_double("Output/Energy interval");
  if (in.energy_interval <= 0) in.energy_interval = in.end_time / 500;
  in.receiver_interval = prm.get_double("Output/Receiver interval");
  in.progress_interval = prm.get_double("Output/Progress interval");
  in.write_snapshots = prm.get_bool("Output/Write snapshots");
  in.model = prm.get("Model");
  if (in.model == "coupled") {
    auto configs = read_coupled_configs(prm);
    in.dem = std::move(configs.dem);
    in.fem = std::move(configs.fem);
    in.coupled_fem_time_step = configs.fem_time_step;
  } else if (in.model == "fem") {
    in.fem = fem::read_config(prm);
  } else {
    in.dem = dem::read_config(prm);
  }
  const std::string stations = prm.get_path("Output/Stations file");
  if (!stations.empty()) in.receivers = io::read_stations(stations, "Output/Stations file");
  return in;
}

}  // namespace blastfield::coupling
