// The far-field part of a scene file (everything under "Far field/"): declaration of every entry
// and conversion to FemConfig.
#pragma once

#include "fem/fem_config.h"

namespace blastfield::io {
class ParameterRegistry;
}

namespace blastfield::fem {

constexpr int max_point_forces = 2;
constexpr int max_layers = 4;

void declare_parameters(io::ParameterRegistry& prm);
// Throws io::InputError for values that are individually fine but wrong together.
FemConfig read_config(const io::ParameterRegistry& prm);
// Throws io::InputError when the mesh the config describes would not fit the machine's memory
// (estimated before it is built). read_config calls it; a coupled scene again once its hole is set.
void check_far_field_size(const FemConfig& c, const io::ParameterRegistry& prm);

}  // namespace blastfield::fem
