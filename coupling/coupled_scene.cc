#include "coupling/format.h"
#include "coupling/coupled_scene.h"

#include <cmath>
#include <cstdio>

#include "dem/dem_parameters.h"
#include "fem/fem_parameters.h"
#include "io/input_error.h"
#include "io/parameters.h"

namespace blastfield::coupling {

void declare_coupled_parameters(io::ParameterRegistry& prm) {
  prm.declare_double("Interface/Stiffness factor", 1, 0.05, 20, "",
                     "Coupled scenes: the ties' stiffness as a multiple of a spring from the block "
                     "centre to the face (2 x a joint's). 1 lets a wave cross without reflection "
                     "(measured); other values are for studying that choice.");
  prm.declare_bool("Interface/Breakable", false,
                   "Coupled scenes: the ties between the DEM and the far field obey the joints' "
                   "strength (Rock section) like any joint; false: they stay intact.");
}

CoupledConfigs read_coupled_configs(const io::ParameterRegistry& prm) {
  CoupledConfigs c{dem::read_config(prm), fem::read_config(prm), 0};
  c.fem_time_step = c.fem.time_step;
  c.fem.time_step = 0;
  dem::DemConfig& d = c.dem;
  fem::FemConfig& f = c.fem;
  if (!prm.was_set("Blocks/Domain max") || !prm.was_set("Far field/Domain max"))
    throw io::InputError("Model", "coupled",
                         "a coupled scene needs both the DEM box (Blocks/Domain min, max, "
                         "Subdivisions) and the far field's box (Far field/Domain min, max)",
                         "Add the missing section, or set Model = dem or fem.");
  if (f.mesh != fem::MeshKind::box)
    throw io::InputError("Far field/Mesh", prm.get("Far field/Mesh"),
                         "box: a coupled scene meshes the far field itself, as a box with the "
                         "DEM's box as a hole",
                         "Set Far field/Mesh = box.");
  for (int k = 0; k < 3; ++k) {
    const double tol = 1e-9 * (f.domain_max[k] - f.domain_min[k]);
    if (d.domain_min[k] < f.domain_min[k] - tol || d.domain_max[k] > f.domain_max[k] + tol)
      throw io::InputError("Blocks/Domain min",
                           vec_str(d.domain_min) + " .. " + vec_str(d.domain_max) + " m",
                           "the DEM box must lie inside the far field's domain " +
                               vec_str(f.domain_min) + " .. " + vec_str(f.domain_max) + " m",
                           "Move or shrink the DEM box, or enlarge Far field/Domain min, max.");
  }
  // Sides inside the far field are tied to it; a side on its outer boundary keeps its type.
  for (int s = 0; s < 6; ++s) {
    const int k = s / 2;
    const double tol = 1e-9 * (f.domain_max[k] - f.domain_min[k]);
    const bool outer = s % 2 ? std::fabs(d.domain_max[k] - f.domain_max[k]) < tol
                             : std::fabs(d.domain_min[k] - f.domain_min[k]) < tol;
    if (!outer) {
      if (d.sides[s] == dem::SideType::periodic)
        throw io::InputError(std::string("Boundaries/") + dem::side_names[s], "periodic",
                             "a DEM side inside the far field is tied to it and cannot be "
                             "periodic",
                             "Remove the setting, or put the DEM box against that far-field side.");
      d.sides[s] = dem::SideType::coupled;
    }
  }
  if (f.hole.enabled || f.cavity_pressure.type != io::TimeFunction::Type::none)
    throw io::InputError("Far field/Cavity box min", prm.get("Far field/Cavity box min"),
                         "a coupled scene's far field has the DEM box as its hole: no cavity of "
                         "its own, no cavity pressure",
                         "Put the cavity in the DEM (section Charge), or set Model = fem.");
  d.ties_breakable = prm.get_bool("Interface/Breakable");
  d.tie_stiffness_factor = prm.get_double("Interface/Stiffness factor");
  f.hole.enabled = true;
  f.hole.min = d.domain_min, f.hole.max = d.domain_max, f.hole.cells = d.subdivisions;
  for (int k = 0; k < 3; ++k) {
    const double h = (d.domain_max[k] - d.domain_min[k]) / d.subdivisions[k];
    if (!(f.hole.max_cell >= h))
      throw io::InputError("Far field/Maximum cell size", prm.get("Far field/Maximum cell size"),
                           "at least the coarse block size " + std::to_string(h) + " m",
                           "The far field's cells start at the coarse block size on the "
                           "interface and grow outwards.");
    for (const double gap : {d.domain_min[k] - f.domain_min[k], f.domain_max[k] - d.domain_max[k]})
      if (gap > 1e-9 * h && gap < 0.999 * h)
        throw io::InputError("Far field/Domain min",
                             vec_str(f.domain_min) + " .. " + vec_str(f.domain_max) + " m",
                             "every far-field side at least one coarse block (" +
                                 std::to_string(h) + " m) from the DEM box, or on it",
                             "Enlarge the far field's domain.");
  }
  // One rock for both parts (layers of the far field still apply) and one gravity.
  f.material.density = d.rock.density;
  f.material.youngs_modulus = d.rock.youngs_modulus;
  f.material.poisson_ratio = d.rock.poisson_ratio;
  // The far field moves as the perturbation of its geostatic state (linear elasticity), the
  // DEM's geostatic tie forces being part of that state: a scene at rest stays at rest with no
  // static solve. Far field/Geostatic/Pre-stress still computes the pre-stress (with the ties'
  // forces as loads) for the stress output, at the cost of an assembled matrix and AMG.
  f.gravity = d.gravity;
  f.geostatic = f.geostatic && d.gravity > 0;
  f.geostatic_start = true;
  fem::check_far_field_size(f, prm);  // now with the DEM's box as its hole
  return c;
}

}  // namespace blastfield::coupling
