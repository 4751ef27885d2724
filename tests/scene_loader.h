// Test helper: loads a shipped scene file through the same parameter path as the command line
// (so tests run the scenes users run), with --set style overrides to shrink it.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "coupling/scene.h"
#include "dem/dem_model.h"
#include "dem/dem_parameters.h"
#include "io/parameters.h"

namespace blastfield::testing {

inline std::unique_ptr<io::ParameterRegistry> load_scene(const std::string& relative,
                                                         const std::vector<std::string>& sets = {}) {
  auto prm = std::make_unique<io::ParameterRegistry>();
  coupling::declare_scene_parameters(*prm);
  prm->parse_file(std::string(BLASTFIELD_SOURCE_DIR) + "/" + relative);
  for (const auto& s : sets) prm->set_assignment(s);
  return prm;
}

inline std::unique_ptr<dem::DemModel> load_dem(const std::string& relative,
                                               const std::vector<std::string>& sets = {}) {
  auto prm = load_scene(relative, sets);
  return std::make_unique<dem::DemModel>(dem::read_config(*prm), MPI_COMM_WORLD);
}

}  // namespace blastfield::testing
