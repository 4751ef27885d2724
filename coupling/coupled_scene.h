// A coupled scene as configs of its two parts: the DEM box (section Blocks) in a hole of the far
// field's box (section Far field), meshed by the far field as a tensor grid whose cells on the
// interface are the coarse blocks and grow outwards. The DEM's sides inside the far field are
// tied to it (SideType::coupled); a side on the far field's outer boundary keeps its own type
// (the free top, typically). One rock for both parts: the far field's base material is Rock's.
#pragma once

#include "dem/dem_config.h"
#include "fem/fem_config.h"

namespace blastfield::io {
class ParameterRegistry;
}

namespace blastfield::coupling {

void declare_coupled_parameters(io::ParameterRegistry& prm);

struct CoupledConfigs {
  dem::DemConfig dem;
  fem::FemConfig fem;  // ties still empty: they come from the built DEM (far_field_ties)
  // Far field/Time step as given (0: automatic). A coupled scene takes it even above the
  // critical step with the ties (check warns; the run stops unstable, exit code 3): the bound
  // is an upper bound of the coupled pair's, and where it fails is worth seeing.
  double fem_time_step = 0;
};

// Throws io::InputError for a scene that cannot be coupled as written (the DEM box outside the
// far field, a far-field mesh other than a box, a side that cannot face the far field, ...).
CoupledConfigs read_coupled_configs(const io::ParameterRegistry& prm);

}  // namespace blastfield::coupling
