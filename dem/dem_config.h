// Everything a DEM scene says, as plain data (SI units). Filled from the parameter file by
// dem/dem_parameters.cc; the solver never reads parameters itself.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "dem/explosive_gas.h"
#include "io/time_function.h"

namespace blastfield::dem {

using io::TimeFunction;

struct Rock {
  double density = 2400;          // kg/m^3
  double youngs_modulus = 18e9;   // Pa
  double poisson_ratio = 0.25;    // -
  double cohesion = 4.16e6;       // Pa
  double friction_angle = 30;     // degrees
  double tensile_strength = 0;    // Pa
  double residual_friction_angle = 30;  // degrees, on broken joints
  double shear_fracture_energy = 0;     // J/m^2; 0: brittle joints (the paper)
  // Rock/Elasticity: false, the paper's lattice of face springs (C12 = 0); true, the isotropic
  // rock: normal springs 2 mu / L and the blocks' volumetric coupling (dem/volumetric_coupling.h).
  bool isotropic = false;
  double lambda() const {
    return youngs_modulus * poisson_ratio / ((1 + poisson_ratio) * (1 - 2 * poisson_ratio));
  }
  double mu() const { return youngs_modulus / (2 * (1 + poisson_ratio)); }
  double p_wave_speed() const;   // m/s
  double s_wave_speed() const;   // m/s
};

// Domain sides, in the order xmin, xmax, ymin, ymax, zmin, zmax.
// coupled: the side is tied to the far field (set by coupling/, not a user choice): springs
// from its blocks to a wall that moves with the far field (DemModel's tie points).
enum class SideType { free, fixed, viscous, periodic, coupled };
constexpr const char* side_names[6] = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};

struct FaceLoad {
  int side = -1;  // 0..5: faces of blocks on that domain side
  std::array<double, 3> region_min{-1e300, -1e300, -1e300}, region_max{1e300, 1e300, 1e300};
  bool traction = false;                 // false: pressure along the inward normal
  std::array<double, 3> direction{1, 0, 0};  // unit vector, for traction
  TimeFunction history;                  // Pa
};

// Smaller blocks around the charges (paper fig. 6): level l refines every block that reaches
// within radii[l-1] of any zone's core, a point (sphere) or the segment centre-end (cylinder).
struct Refinement {
  enum class Shape { none, sphere, cylinder };
  struct Zone {
    Shape shape = Shape::sphere;
    std::array<double, 3> centre{0, 0, 0}, end{0, 0, 0};  // m
  };
  std::vector<Zone> zones;    // none: no refinement
  std::vector<double> radii;  // m, one per level, decreasing, shared by all zones
};

// A charge (paper section 3): the smallest blocks at its position (8 at a grid vertex for a
// point charge; those along the segment for a column charge) leave the system and their cavity
// fills with detonation gas at the detonation time. A column fires from `position` (the primer)
// towards `end` at the detonation velocity: a cavity face is loaded once the front passes it.
struct Charge {
  std::string name = "charge";  // the hole's name in a holes file
  bool column = false;
  bool along_column = true;  // column: the front runs from position to end; false: all at once
  std::array<double, 3> position{0, 0, 0}, end{0, 0, 0};  // m
  ExplosiveProperties explosive;
  double detonation_time = 0;  // s: when the primer fires (a hole's delay)
  bool fires = true;           // false: the hole stays an empty cavity (Charge/Fire only)
  bool prescribed = false;     // true: cavity pressure from `history` instead of the gas law
  // Gas volume: false (default) the cavity's own volume, a decoupled charge expanding to fill
  // it first; true: the charge volume plus the cavity's expansion since detonation (the
  // charge blocks stand for the charge, as the paper sizes them).
  bool charge_equivalent = false;
  // Gas volume = charge blocks: the charge blocks are the explosive, whatever Mass says: the gas
  // fills them at P0 and holds rho_e V_blocks of explosive (section 3 read literally).
  bool blocks_are_charge = false;
  TimeFunction history;        // Pa, time measured from detonation
  // Charge blocks: false, the finest blocks at the charge point (8 at a vertex: the paper's
  // rule); true, grown by the nearest blocks until the cavity holds about the charge's volume.
  bool sized_to_charge = false;
  double crater_uplift = 0.02;  // crater criterion: uplift / burden that counts (dem/crater.h)

  // Where the charge is for distances: its centre, the middle of a column.
  std::array<double, 3> centre() const {
    if (!column) return position;
    return {0.5 * (position[0] + end[0]), 0.5 * (position[1] + end[1]),
            0.5 * (position[2] + end[2])};
  }
  // When the detonation front reaches the point of the charge nearest to p, s.
  double fire_time_at(const std::array<double, 3>& p) const {
    if (!fires) return 1e300;
    if (!column || !along_column) return detonation_time;
    double ab2 = 0, ap_ab = 0;
    for (int d = 0; d < 3; ++d) {
      ab2 += (end[d] - position[d]) * (end[d] - position[d]);
      ap_ab += (p[d] - position[d]) * (end[d] - position[d]);
    }
    const double s = ab2 > 0 ? std::min(std::max(ap_ab / ab2, 0.0), 1.0) : 0.0;
    return detonation_time + s * std::sqrt(ab2) / explosive.detonation_velocity;
  }
};

// Blocks that split by themselves during the run (issue 3): a block whose joint faces reach
// `strength_fraction` of their Mohr-Coulomb (or tensile) strength splits into 8, up to
// `max_level`, checked every `check_interval` steps.
struct SelfSplitting {
  bool enabled = false;
  // joints: a block splits when one of its joint faces nears its strength (the paper);
  // block stress: when its mean stress nears the rock's Mohr-Coulomb strength on the worst
  // plane through it (what a joint of any orientation would carry), whatever its faces' axes.
  enum class Criterion { joints, block_stress };
  Criterion criterion = Criterion::joints;
  double strength_fraction = 0.8;
  int max_level = 4;
  int check_interval = 10;
};

// Contacts between blocks that were not joined at the start (issue 11, docs/theory/dem.md 13c):
// once a broken joint's blocks have moved apart, the pair is handed to contact detection, which
// finds every box (or fixed side) a loose block touches and applies the contact law
// (dem/contact_law.h): normal penalty springs, a no-tension dashpot set from the restitution
// coefficient, and one Coulomb shear spring with the broken joints' friction.
struct ContactDetectionConfig {
  bool enabled = false;
  double restitution = 0.5;      // normal coefficient of restitution of an impact, -
  double stiffness_factor = 0.1;  // x the joint stiffness of the smaller block's face, -
  double margin = 0.1;           // of the finest block size: the broad phase's skin, -
};

struct DemConfig {
  std::array<double, 3> domain_min{0, 0, 0}, domain_max{1, 1, 1};  // m
  std::array<unsigned, 3> subdivisions{1, 1, 1};
  // Boxes (the paper's octree) or the Voronoi cells of its blocks' jittered centres
  // (dem/voronoi_mesh.h); the seed of the jitter's random numbers.
  enum class Geometry { boxes, voronoi };
  Geometry geometry = Geometry::boxes;
  double voronoi_jitter = 1;  // the box the seed's candidates come from, shrunk to this, [0, 1]
  unsigned voronoi_seed = 1;
  Refinement refinement;
  std::vector<Charge> charges;  // empty: no charge
  SelfSplitting splitting;
  Rock rock;
  bool manual_stiffness = false;
  double normal_stiffness = 0, shear_stiffness = 0;  // Pa/m, when manual

  double mass_damping = 0;           // 1/s (c_m = alpha m, eq. 2)
  double contact_damping_ratio = 0;  // fraction of critical, per lp spring (c_k, eq. 2)
  // The joints' dashpots (c = 2 xi sqrt(k_n m_eff), on normal and shear motion alike) act on long
  // waves through cubes of size L as the viscous stress 2 mu_v de/dt with mu_v = beta mu, no
  // volumetric part; this beta, s (docs/theory/coupling.md, section 7: a coupled far field that
  // carries the same rock takes it as its Rayleigh beta).
  double joint_damping_time(double L) const;

  double gravity = 9.81;             // m/s^2 along gravity_direction
  // Unit vector; -z for every scene file (the geostatic state assumes it). Tests tilt it to
  // make an inclined plane of an unrotated base.
  std::array<double, 3> gravity_direction{0, 0, -1};
  bool geostatic = true;
  double lateral_pressure_coefficient = 1.0 / 3.0;  // K0
  std::array<SideType, 6> sides{SideType::viscous, SideType::viscous, SideType::viscous,
                                SideType::viscous, SideType::fixed,   SideType::free};
  bool lateral_earth_pressure = true;

  std::array<double, 3> initial_velocity{0, 0, 0};          // m/s
  std::array<double, 3> initial_angular_velocity{0, 0, 0};  // rad/s

  std::vector<FaceLoad> loads;
  ContactDetectionConfig contact_detection;

  bool ties_breakable = false;  // coupled sides: the ties obey the joints' strength (else intact)
  double tie_stiffness_factor = 1;  // coupled sides: x the block-centre-to-face spring

  double time_step = 0;       // s; 0: safety_factor x critical
  double safety_factor = 0.8;
};

}  // namespace blastfield::dem
