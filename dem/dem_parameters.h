// The DEM part of a scene file: declaration of every entry and conversion to DemConfig.
#pragma once

#include "dem/dem_config.h"

namespace blastfield::io {
class ParameterRegistry;
}

namespace blastfield::dem {

constexpr int max_face_loads = 4;

void declare_parameters(io::ParameterRegistry& prm);
// Throws io::InputError for values that are individually fine but wrong together.
DemConfig read_config(const io::ParameterRegistry& prm);

}  // namespace blastfield::dem
