#include "dem/dem_parameters.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "dem/holes_file.h"
#include "io/input_error.h"
#include "io/machine.h"
#include "io/number.h"
#include "io/parameters.h"

namespace blastfield::dem {

namespace {
constexpr double big = std::numeric_limits<double>::max();
const std::vector<std::string> load_histories = {"step", "exponential", "duvall",
                                                 "hann", "ramp",        "table"};

std::string to_string(const std::array<double, 3>& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", v[0], v[1], v[2]);
  return buf;
}
// The explosive and the gas model every charge of the scene shares, from the Charge section.
Charge charge_model(const io::ParameterRegistry& prm) {
  Charge q;
  q.explosive.mass = prm.get_double("Charge/Mass");
  q.explosive.density = prm.get_double("Charge/Density");
  q.explosive.detonation_velocity = prm.get_double("Charge/Detonation velocity");
  q.explosive.heat_of_explosion = prm.get_double("Charge/Heat of explosion");
  q.explosive.gamma = prm.get_double("Charge/First exponent");
  q.explosive.gamma2 = prm.get_double("Charge/Second exponent");
  q.crater_uplift = prm.get_double("Charge/Crater uplift");
  q.sized_to_charge = prm.get("Charge/Charge blocks") == "charge volume";
  q.prescribed = prm.get("Charge/Pressure model") == "history";
  q.charge_equivalent = prm.get("Charge/Gas volume") == "charge plus expansion";
  q.blocks_are_charge = prm.get("Charge/Gas volume") == "charge blocks";
  q.along_column = prm.get("Charge/Initiation") == "from position";
  if (q.prescribed) q.history = io::read_history(prm, "Charge/");
  return q;
}

// The scene's charges: one from the Charge section, or the holes of its holes file.
std::vector<Charge> read_charges(const io::ParameterRegistry& prm, const DemConfig& c) {
  const bool enabled = prm.get_bool("Charge/Enabled");
  const std::string holes = prm.get_path("Charge/Holes file");
  if (!enabled) {
    if (!holes.empty())
      throw io::InputError("Charge/Enabled", "false",
                           "a holes file places charges only when Charge/Enabled = true",
                           "Set Charge/Enabled = true, or leave Charge/Holes file empty.");
    return {};
  }
  const Charge model = charge_model(prm);
  std::vector<Charge> charges;
  if (holes.empty()) {
    Charge q = model;
    q.column = prm.get("Charge/Shape") == "column";
    q.position = prm.get_vector3("Charge/Position");
    q.end = prm.get_vector3("Charge/End");
    q.detonation_time = prm.get_double("Charge/Detonation time");
    charges.push_back(q);
  } else {
    for (const char* key : {"Charge/Shape", "Charge/Position", "Charge/End", "Charge/Mass",
                            "Charge/Detonation time"})
      if (prm.was_set(key))
        throw io::InputError(key, prm.get(key),
                             "with a holes file every hole gives its own geometry, mass and "
                             "delay, so this value would be ignored",
                             "Remove it from the scene, or leave Charge/Holes file empty.");
    charges = read_holes_file(holes, "Charge/Holes file", model);
  }
  const std::string only = prm.get("Charge/Fire only");
  if (only == "none") {
    for (auto& q : charges) q.fires = false;
  } else if (!only.empty()) {
    std::string names;
    bool found = false;
    for (auto& q : charges) {
      q.fires = q.name == only;
      found = found || q.fires;
      names += (names.empty() ? "" : ", ") + q.name;
    }
    if (!found)
      throw io::InputError("Charge/Fire only", only, "the name of one of the scene's charges (" +
                                                         (names.size() > 200 ? names.substr(0, 200) + " ..." : names) + ")",
                           "Use a hole name of the holes file, or leave it empty.");
  }
  const std::string where = holes.empty() ? "Charge/Position" : "Charge/Holes file";
  for (const auto& q : charges) {
    ExplosiveGas check(q.explosive, "Charge/");  // throws if eq. 22 has no solution
    for (const auto* p : {&q.position, &q.end}) {
      if (p == &q.end && !q.column) continue;
      for (int d = 0; d < 3; ++d)
        if ((*p)[d] <= c.domain_min[d] || (*p)[d] >= c.domain_max[d])
          throw io::InputError(where,
                               (holes.empty() ? prm.get(p == &q.end ? "Charge/End" : "Charge/Position")
                                              : "hole " + q.name + " at " + to_string(*p) + " m"),
                               "every charge must lie inside the block domain " +
                                   to_string(c.domain_min) + " - " + to_string(c.domain_max) + " m",
                               "Move it inside Blocks/Domain min - max.");
    }
  }
  return charges;
}
}  // namespace

double Rock::p_wave_speed() const { return std::sqrt((lambda() + 2 * mu()) / density); }
double Rock::s_wave_speed() const { return std::sqrt(mu() / density); }

double DemConfig::joint_damping_time(double L) const {
  // Per lp point k_n = K_n A / 4 (A = L^2) and m_eff = rho L^3 / 2. A face's 4 dashpots c act
  // like its springs, whose long-wave constants are C11 = K_n L and C44 = K_s L / 2: D11 =
  // 4 c L / A, D44 = 2 c L / A, D12 = 0, the viscous stress 2 mu_v de/dt with mu_v = 2 c L / A.
  const double modulus = rock.isotropic ? 2 * rock.mu() : rock.lambda() + 2 * rock.mu();
  const double Kn = manual_stiffness ? normal_stiffness : modulus / L;  // Pa/m
  const double k_n = Kn * L * L / 4, m_eff = rock.density * L * L * L / 2;
  const double c = 2 * contact_damping_ratio * std::sqrt(k_n * m_eff);
  return 2 * c * L / (L * L) / rock.mu();
}

void declare_parameters(io::ParameterRegistry& prm) {
  prm.declare_vector("Blocks/Domain min", "0,0,0", 3, -1e7, 1e7, "m",
                     "Lower corner of the block domain (x, y, z; z points up).");
  prm.declare_vector("Blocks/Domain max", "1,1,1", 3, -1e7, 1e7, "m",
                     "Upper corner of the block domain.");
  prm.declare_vector("Blocks/Subdivisions", "1,1,1", 3, 1, 100000, "",
                     "Number of coarse blocks along x, y, z (whole numbers). Blocks need not be "
                     "cubes (the paper's Table 1 uses 0.2 x 0.2 x 0.4 m).");
  prm.declare_selection("Blocks/Geometry", "boxes", {"boxes", "voronoi"},
                        "'boxes': the paper's rigid boxes on an octree (Subdivisions, "
                        "Refinement). 'voronoi': Voronoi cells, one per box of that octree, its "
                        "seed the best of 16 random points in the box (the one farthest from its "
                        "neighbours' seeds), so that no joint plane runs on through many blocks; "
                        "a split cell becomes the cells of 8 such seeds inside it "
                        "(docs/theory/dem.md section 13d). Needs Rock/Elasticity = isotropic.");
  prm.declare_double("Blocks/Voronoi jitter", 1, 0, 1, "",
                     "Where the Voronoi seeds' candidates are drawn: the box shrunk about its "
                     "centre to this fraction along each axis (1: anywhere in the box; 0: the "
                     "centres, i.e. the boxes again up to round-off).");
  prm.declare_int("Blocks/Voronoi seed", 1, 0, 2147483647,
                      "Seed of the random numbers that move the Voronoi seeds: the same seed "
                      "gives the same blocks on any machine and any number of ranks.");
  prm.declare_selection("Blocks/Stiffness calibration", "wave speed", {"wave speed", "manual"},
                        "'wave speed': K_n = (lambda+2mu)/L and K_s = 2mu/L from the rock and "
                        "the centroid distance L across each joint (half a block at a fixed "
                        "wall), so that P and S waves along the "
                        "block axes travel at the rock's speeds (docs/theory/dem.md). "
                        "'manual': the two stiffnesses below.");
  prm.declare_double("Blocks/Normal stiffness", 0, 0, big, "Pa/m",
                     "Joint normal stiffness K_n per unit area (eq. 1), used when calibration "
                     "is manual.");
  prm.declare_double("Blocks/Shear stiffness", 0, 0, big, "Pa/m",
                     "Joint shear stiffness K_s per unit area (eq. 1), used when calibration "
                     "is manual.");

  prm.declare_selection("Refinement/Shape", "none", {"none", "sphere", "cylinder", "around charges"},
                        "Smaller blocks around a charge (paper fig. 6): none; sphere around "
                        "Centre; cylinder around the segment Centre - End (a column charge); "
                        "around charges: a sphere around each point charge and a cylinder "
                        "around each column (the holes of Charge/Holes file), Centre and End "
                        "unused.");
  prm.declare_vector("Refinement/Centre", "0,0,0", 3, -1e7, 1e7, "m",
                     "Centre of the refinement (the charge position).");
  prm.declare_vector("Refinement/End", "0,0,0", 3, -1e7, 1e7, "m",
                     "Other end of the axis segment of a cylinder refinement.");
  prm.declare_string("Refinement/Radii", "",
                     "Comma-separated radii [m], one per refinement level, decreasing: level l "
                     "splits every block reaching within the l-th radius into 8 (eq. 4-5). "
                     "Neighbours never differ by more than one level.");
  prm.declare_bool("Self splitting/Enabled", false,
                   "Blocks split by themselves during the run (eq. 4-5): a block with a joint "
                   "face loaded to the strength fraction below splits into 8.");
  prm.declare_selection("Self splitting/Criterion", "joints", {"joints", "block stress"},
                        "When a block splits. 'joints' (the paper): one of its joint faces is "
                        "loaded to the strength fraction of its Mohr-Coulomb strength (or of the "
                        "tensile strength), so splitting follows the block axes. 'block stress': "
                        "its mean stress (joints, gas, volumetric part) reaches the strength "
                        "fraction of the rock's Mohr-Coulomb strength on the worst plane through "
                        "it, (s1 - s3)/2 = c cos(phi) - (s1 + s3)/2 sin(phi), or s1 the tensile "
                        "strength: the same in every direction (docs/theory/dem.md 12a).");
  prm.declare_double("Self splitting/Strength fraction", 0.8, 1e-3, 1, "",
                     "Share of the Mohr-Coulomb shear strength c A + F_n tan(phi), or of the "
                     "tensile strength, at which a joint face makes its blocks split.");
  prm.declare_int("Self splitting/Maximum level", 4, 0, 12,
                  "Blocks at this refinement level or finer do not split further.");
  prm.declare_int("Self splitting/Check interval", 10, 1, 100000,
                  "Steps between two checks of the splitting criterion.");
  prm.declare_bool("Charge/Enabled", false,
                   "Place a charge (paper section 3), or the charges of the holes file.");
  prm.declare_string("Charge/Holes file", "",
                     "A production blast: a CSV file of holes (docs/user_guide.md, section "
                     "Production blasts), a header line naming the columns hole, x_m, y_m, z_m, "
                     "mass_kg, delay_ms and optionally depth_m, stemming_m, charge_length_m, "
                     "primer (bottom | top). A line without depth_m is a point charge at x, y, z; "
                     "with it, a vertical hole collared there, charged from the bottom up, firing "
                     "at its delay from its primer along the column at the detonation velocity. "
                     "Every hole uses this section's explosive and gas model; Shape, Position, "
                     "End, Mass and Detonation time are then given per hole and must not be set "
                     "here. Empty: one charge from this section.");
  prm.declare_selection("Charge/Shape", "point", {"point", "column"},
                        "point: the 8 smallest blocks around Position form the charge; column: "
                        "the smallest blocks along the segment Position - End.");
  prm.declare_string("Charge/Fire only", "",
                     "The name of the one charge that fires (a hole of the holes file; the "
                     "section's own charge is called 'charge'); the others stay empty cavities "
                     "in the same mesh. For the delay design by superposition (./blastfield "
                     "delays): one run per hole, and 'none' for the scene at rest. Empty: every "
                     "charge fires.");
  prm.declare_selection("Charge/Initiation", "from position", {"from position", "whole column"},
                        "How a column charge fires: from position, a detonation front runs from "
                        "Position (the primer) to End at the detonation velocity and the gas "
                        "loads each cavity face once the front has passed it; whole column, all "
                        "at once at the detonation time (the paper's simplification).");
  prm.declare_vector("Charge/Position", "0,0,0", 3, -1e7, 1e7, "m",
                     "Charge centre (a point charge sits best on a vertex of the finest "
                     "blocks, usually the refinement centre).");
  prm.declare_vector("Charge/End", "0,0,0", 3, -1e7, 1e7, "m", "Other end of a column charge.");
  prm.declare_double("Charge/Mass", 1, 1e-9, 1e9, "kg", "Explosive mass W.");
  prm.declare_double("Charge/Density", 1000, 1, 5000, "kg/m^3", "Explosive density rho_e.");
  prm.declare_double("Charge/Detonation velocity", 4000, 100, 12000, "m/s", "D (eq. 21).");
  prm.declare_double("Charge/Heat of explosion", 4.18e6, 1e4, 2e7, "J/kg",
                     "Q_w (eq. 22); the paper: 3688 kJ/kg for ammonium nitrate explosives, "
                     "4180 kJ/kg in its examples.");
  prm.declare_double("Charge/First exponent", 3, 1.01, 10, "", "gamma of eq. 19 (paper: 3).");
  prm.declare_double("Charge/Second exponent", 4.0 / 3.0, 1.01, 10, "",
                     "gamma' of eq. 20 (paper: 4/3).");
  prm.declare_double("Charge/Detonation time", 0, 0, big, "s", "When the charge fires.");
  prm.declare_selection("Charge/Charge blocks", "smallest", {"smallest", "charge volume"},
                        "Which blocks the charge replaces: 'smallest', the finest blocks at the "
                        "charge point (8 at a vertex; the finest along a column charge), as the "
                        "paper does; 'charge volume', those grown by the nearest blocks, a shell "
                        "at a time, until the cavity holds about the charge's own volume "
                        "(mass / density), so that the gas pushes on a wall of the charge's size.");
  prm.declare_double("Charge/Crater uplift", 0.02, 1e-4, 1, "",
                     "Crater criterion: the crater is the part of the top surface lifted by at "
                     "least this fraction of the burden (the charge's depth) at the end of the "
                     "run; summary.json gives the radius of the circle of that area "
                     "(docs/paper_reproduction.md, standard crater).");
  prm.declare_selection("Charge/Pressure model", "adiabatic gas", {"adiabatic gas", "history"},
                        "adiabatic gas: the two-stage adiabat (eq. 19-22) on the current cavity "
                        "volume; history: a prescribed cavity pressure (below), for comparison.");
  prm.declare_selection("Charge/Gas volume", "cavity",
                        {"cavity", "charge plus expansion", "charge blocks"},
                        "cavity: the gas fills the cavity of the removed blocks (a decoupled "
                        "charge expands adiabatically to fill it first); charge plus expansion: "
                        "the gas volume is the charge volume W/rho_e plus the growth of the "
                        "cavity, i.e. the charge blocks stand for the charge (the paper adjusts "
                        "the refinement until they match it); charge blocks: the charge blocks "
                        "are the explosive, whatever Mass says: the gas fills them at P0 and "
                        "holds rho_e times their volume (the paper's section 3 read literally; "
                        "for comparison only: coarse blocks hold far more explosive than Mass).");
  // Prescribed cavity pressure after detonation (Pressure model = history).
  io::declare_history(prm, "Charge/", "Pa", load_histories, "duvall", /*with_start_time=*/false);
  prm.declare_double("Rock/Density", 2400, 1, 30000, "kg/m^3", "Rock density.");
  prm.declare_double("Rock/Young's modulus", 18e9, 1e3, 1e13, "Pa", "Young's modulus E.");
  prm.declare_double("Rock/Poisson's ratio", 0.25, 0, 0.49, "", "Poisson's ratio nu.");
  prm.declare_selection("Rock/Elasticity", "lattice", {"lattice", "isotropic"},
                        "How intact rock deforms. 'lattice': the paper's face springs, "
                        "K_n = (lambda+2mu)/L and K_s = 2mu/L; P and S waves travel at the rock's "
                        "speeds along the block axes only, with no Poisson effect (C12 = 0), so "
                        "waves are up to twice as strong along the axes as along the diagonals. "
                        "'isotropic': K_n = 2mu/L, and each intact block carries the volumetric "
                        "stress lambda x its volumetric strain, so that intact rock is the "
                        "isotropic elastic solid for any Poisson's ratio in every direction; a "
                        "block with a broken joint drops that stress (docs/theory/dem.md 13b). "
                        "Needs Blocks/Stiffness calibration = wave speed.");
  prm.declare_double("Rock/Cohesion", 4.16e6, 0, big, "Pa",
                     "Joint cohesion c of the Mohr-Coulomb criterion (eq. 17).");
  prm.declare_double("Rock/Friction angle", 30, 0, 89, "degrees",
                     "Joint friction angle phi of intact joints (eq. 17).");
  prm.declare_double("Rock/Tensile strength", 0, 0, big, "Pa",
                     "Joint tensile strength; a joint face whose net normal force pulls beyond "
                     "it times the face area breaks (eq. 18 with a strength; 0 is the paper's "
                     "no-tension joint).");
  prm.declare_double("Rock/Residual friction angle", 30, 0, 89, "degrees",
                     "Friction angle of broken joints, which carry friction only.");
  prm.declare_double("Rock/Shear fracture energy", 0, 0, big, "J/m^2",
                     "G_f of a joint failing in shear. 0: brittle, as the paper: a joint at its "
                     "Mohr-Coulomb strength breaks at once, releasing what its springs hold "
                     "(c^2 h / 2G per unit area for blocks of size h, so finer blocks break "
                     "more cheaply). > 0: past its strength the joint slides while its "
                     "cohesion falls linearly with the slip, to zero after a slip 2 G_f / c; "
                     "breaking a unit area then costs G_f whatever the block size "
                     "(docs/theory/dem.md, section 6).");

  prm.declare_double("Damping/Mass damping", 0, 0, big, "1/s",
                     "Mass-proportional damping alpha: c_m = alpha m (eq. 2, 3); applied "
                     "time-centred, so it does not lower the stable time step.");
  prm.declare_double("Damping/Contact damping ratio", 0, 0, 1, "",
                     "Viscous damping c_k of each joint spring as a fraction of its critical "
                     "damping (eq. 2, 3), on the lagged velocity, so it lowers the critical step "
                     "(by about sqrt(1+xi^2)-xi for the stiffest mode). Mass damping does not.");

  prm.declare_bool("Contact detection/Enabled", false,
                   "Blocks that have come apart meet new neighbours (docs/theory/dem.md 13c): once "
                   "a broken joint's blocks have moved apart (by half the thinner block, or slid "
                   "past by a face) the joint is released, and every box or fixed side a loose "
                   "block touches is found (a cell grid, updated for the blocks that move) and "
                   "pushes back through normal springs at the contact points (corners, clipped "
                   "face, edge crossing), a shear spring with the residual friction angle, no "
                   "cohesion, no tension. false: the paper's joints only.");
  prm.declare_double("Contact detection/Restitution", 0.5, 0.15, 1, "",
                     "Normal coefficient of restitution e of an impact: the contact's dashpot "
                     "is set so that a linear contact that carries no tension ends with e times "
                     "its approach speed (1: no damping).");
  prm.declare_double("Contact detection/Stiffness factor", 0.1, 1e-4, 10, "",
                     "Normal and shear contact stiffness as a multiple of the joint stiffness "
                     "across a face of the smaller block (K_n h^2 and K_s h^2). Softer contacts "
                     "penetrate deeper; stiffer ones may lower the time step, which is computed "
                     "again from the contacts of every step.");
  prm.declare_double("Contact detection/Margin", 0.1, 0.01, 1, "",
                     "Skin of the broad phase as a fraction of the finest block size: pairs "
                     "within it are checked every step, and the candidate list is rebuilt once a "
                     "block has moved half of it.");

  prm.declare_double("Gravity/Acceleration", 9.81, 0, 100, "m/s^2",
                     "Gravitational acceleration, acting along -z.");
  prm.declare_bool("Gravity/Geostatic initial state", true,
                   "Start in equilibrium: joint forces set to sigma_v = rho g depth and "
                   "sigma_h = K0 sigma_v (depth below the top of the domain).");
  prm.declare_double("Gravity/Lateral pressure coefficient", 1.0 / 3.0, 0, 10, "",
                     "K0 = sigma_h / sigma_v of the initial state and of the lateral earth "
                     "pressure; nu/(1-nu) = 1/3 for nu = 0.25.");

  for (int s = 0; s < 6; ++s)
    prm.declare_selection(std::string("Boundaries/") + side_names[s],
                          s == 4 ? "fixed" : (s == 5 ? "free" : "viscous"),
                          {"free", "fixed", "viscous", "periodic"},
                          "Condition on this side of the domain: free surface; fixed (joint "
                          "springs to a rigid wall); viscous non-reflecting dashpots rho c_p v_n, "
                          "rho c_s v_s (eq. 16, time-centred); periodic (joined to the opposite "
                          "side, which must be periodic too).");
  prm.declare_bool("Boundaries/Lateral earth pressure", true,
                   "Apply the static lateral pressure K0 rho g depth on the viscous x and y "
                   "sides, and the static vertical stress rho g depth on a viscous bottom, so "
                   "that the geostatic state holds there (with gravity > 0; independent of "
                   "the geostatic initial state).");

  prm.declare_vector("Initial state/Velocity", "0,0,0", 3, -1e5, 1e5, "m/s",
                     "Initial velocity of every block (for verification scenes).");
  prm.declare_vector("Initial state/Angular velocity", "0,0,0", 3, -1e6, 1e6, "rad/s",
                     "Initial angular velocity of every block (for verification scenes).");

  for (int l = 1; l <= max_face_loads; ++l) {
    const std::string s = "Load " + std::to_string(l) + "/";
    prm.declare_selection(s + "Faces", "none",
                          {"none", "xmin", "xmax", "ymin", "ymax", "zmin", "zmax"},
                          "Domain side whose block faces carry this load; 'none': no load.");
    prm.declare_vector(s + "Region min", "-1e7,-1e7,-1e7", 3, -1e7, 1e7, "m",
                       "Only faces whose centre lies in this box carry the load (lower corner).");
    prm.declare_vector(s + "Region max", "1e7,1e7,1e7", 3, -1e7, 1e7, "m",
                       "Upper corner of the load region.");
    prm.declare_selection(s + "Kind", "pressure", {"pressure", "traction"},
                          "pressure: normal to the face, pushing into the block; traction: "
                          "along Direction.");
    prm.declare_vector(s + "Direction", "1,0,0", 3, -1, 1, "",
                       "Direction of a traction load (normalised).");
    io::declare_history(prm, s, "Pa", load_histories, "step");
  }

  prm.declare_double("Time step/Time step", 0, 0, big, "s",
                     "DEM time step; 0: the safety factor times the critical step.");
  prm.declare_double("Time step/Safety factor", 0.8, 1e-3, 1, "",
                     "Fraction of the critical time step used when the time step is automatic.");
}

DemConfig read_config(const io::ParameterRegistry& prm) {
  DemConfig c;
  c.domain_min = prm.get_vector3("Blocks/Domain min");
  c.domain_max = prm.get_vector3("Blocks/Domain max");
  for (int d = 0; d < 3; ++d)
    if (!(c.domain_max[d] > c.domain_min[d]))
      throw io::InputError("Blocks/Domain max", prm.get("Blocks/Domain max"),
                           "each coordinate must exceed Blocks/Domain min " +
                               to_string(c.domain_min),
                           "Swap or correct the corners.");
  const auto sub = prm.get_vector3("Blocks/Subdivisions");
  for (int d = 0; d < 3; ++d) {
    if (sub[d] != std::floor(sub[d]))
      throw io::InputError("Blocks/Subdivisions", prm.get("Blocks/Subdivisions"),
                           "three whole numbers >= 1", "For example 16,16,16.");
    c.subdivisions[d] = unsigned(sub[d]);
  }
  const double n_blocks = sub[0] * sub[1] * sub[2];
  // `check` reports about 1.5 kB per block (with its contacts) once built; the set-up peaks
  // at about twice that. Refinement adds blocks later; this refuses what cannot fit at all.
  const std::string too_big = io::memory_problem(3000 * n_blocks);
  if (n_blocks > 5e7 || !too_big.empty())
    throw io::InputError("Blocks/Subdivisions", prm.get("Blocks/Subdivisions"),
                         "at most 5e7 coarse blocks, and as many as the memory holds" +
                             (too_big.empty() ? std::string() : ": these need " + too_big),
                         "Use fewer, larger blocks.");

  const std::string shape = prm.get("Refinement/Shape");
  for (const auto& item : io::split_list(prm.get("Refinement/Radii"))) {
    double r = 0;
    const double last = c.refinement.radii.empty() ? 1e300 : c.refinement.radii.back();
    if (!io::parse_real(item, r).empty() || !(r > 0) || !(r < last))
      throw io::InputError("Refinement/Radii", prm.get("Refinement/Radii"),
                           "a comma-separated list of positive, strictly decreasing radii in m",
                           "For example: 3, 1.5, 0.75 (three levels).");
    c.refinement.radii.push_back(r);
  }
  if (c.refinement.radii.size() > 12)
    throw io::InputError("Refinement/Radii", prm.get("Refinement/Radii"),
                         "at most 12 refinement levels", "Use fewer levels.");
  if (shape != "none" && c.refinement.radii.empty())
    throw io::InputError("Refinement/Radii", "", "at least one radius when Shape is " + shape,
                         "For example: 2, 1.");
  c.splitting.enabled = prm.get_bool("Self splitting/Enabled");
  c.splitting.criterion = prm.get("Self splitting/Criterion") == "block stress"
                              ? SelfSplitting::Criterion::block_stress
                              : SelfSplitting::Criterion::joints;
  c.splitting.strength_fraction = prm.get_double("Self splitting/Strength fraction");
  c.splitting.max_level = int(prm.get_int("Self splitting/Maximum level"));
  c.splitting.check_interval = int(prm.get_int("Self splitting/Check interval"));
  c.charges = read_charges(prm, c);
  if (shape == "sphere" || shape == "cylinder") {
    Refinement::Zone z;
    z.shape = shape == "sphere" ? Refinement::Shape::sphere : Refinement::Shape::cylinder;
    z.centre = prm.get_vector3("Refinement/Centre");
    z.end = prm.get_vector3("Refinement/End");
    c.refinement.zones.push_back(z);
  } else if (shape == "around charges") {
    if (c.charges.empty())
      throw io::InputError("Refinement/Shape", shape, "refinement around charges needs a charge",
                           "Set Charge/Enabled = true, or choose another shape.");
    for (const auto& q : c.charges) {
      Refinement::Zone z;
      z.shape = q.column ? Refinement::Shape::cylinder : Refinement::Shape::sphere;
      z.centre = q.position;
      z.end = q.column ? q.end : q.position;
      c.refinement.zones.push_back(z);
    }
  }
  c.rock.density = prm.get_double("Rock/Density");
  c.rock.youngs_modulus = prm.get_double("Rock/Young's modulus");
  c.rock.poisson_ratio = prm.get_double("Rock/Poisson's ratio");
  c.rock.cohesion = prm.get_double("Rock/Cohesion");
  c.rock.friction_angle = prm.get_double("Rock/Friction angle");
  c.rock.tensile_strength = prm.get_double("Rock/Tensile strength");
  c.rock.residual_friction_angle = prm.get_double("Rock/Residual friction angle");
  c.rock.shear_fracture_energy = prm.get_double("Rock/Shear fracture energy");
  c.rock.isotropic = prm.get("Rock/Elasticity") == "isotropic";

  c.manual_stiffness = prm.get("Blocks/Stiffness calibration") == "manual";
  c.geometry = prm.get("Blocks/Geometry") == "voronoi" ? DemConfig::Geometry::voronoi
                                                       : DemConfig::Geometry::boxes;
  c.voronoi_jitter = prm.get_double("Blocks/Voronoi jitter");
  c.voronoi_seed = unsigned(prm.get_int("Blocks/Voronoi seed"));
  c.normal_stiffness = prm.get_double("Blocks/Normal stiffness");
  c.shear_stiffness = prm.get_double("Blocks/Shear stiffness");
  if (c.manual_stiffness && !(c.normal_stiffness > 0))
    throw io::InputError("Blocks/Normal stiffness", prm.get("Blocks/Normal stiffness"),
                         "must be > 0 when Stiffness calibration = manual",
                         "Set it, or use Stiffness calibration = wave speed.");
  if (c.manual_stiffness && !(c.shear_stiffness > 0))
    throw io::InputError("Blocks/Shear stiffness", prm.get("Blocks/Shear stiffness"),
                         "must be > 0 when Stiffness calibration = manual",
                         "Set it, or use Stiffness calibration = wave speed.");
  if (c.geometry == DemConfig::Geometry::voronoi && !c.rock.isotropic)
    throw io::InputError("Blocks/Geometry", "voronoi",
                         "Voronoi blocks need the volumetric stress of Rock/Elasticity = isotropic "
                         "(their face springs alone have no Poisson coupling either)",
                         "Set Rock/Elasticity = isotropic, or use Geometry = boxes.");
  if (c.manual_stiffness && c.rock.isotropic)
    throw io::InputError("Rock/Elasticity", "isotropic",
                         "sets the joint stiffness from the rock, so it cannot be combined with "
                         "Blocks/Stiffness calibration = manual",
                         "Use Stiffness calibration = wave speed, or Elasticity = lattice.");

  c.contact_detection.enabled = prm.get_bool("Contact detection/Enabled");
  c.contact_detection.restitution = prm.get_double("Contact detection/Restitution");
  c.contact_detection.stiffness_factor = prm.get_double("Contact detection/Stiffness factor");
  c.contact_detection.margin = prm.get_double("Contact detection/Margin");

  c.mass_damping = prm.get_double("Damping/Mass damping");
  c.contact_damping_ratio = prm.get_double("Damping/Contact damping ratio");
  c.gravity = prm.get_double("Gravity/Acceleration");
  c.geostatic = prm.get_bool("Gravity/Geostatic initial state");
  c.lateral_pressure_coefficient = prm.get_double("Gravity/Lateral pressure coefficient");

  for (int s = 0; s < 6; ++s) {
    const std::string v = prm.get(std::string("Boundaries/") + side_names[s]);
    c.sides[s] = v == "free"    ? SideType::free
                 : v == "fixed" ? SideType::fixed
                 : v == "viscous" ? SideType::viscous
                                  : SideType::periodic;
  }
  for (int d = 0; d < 3; ++d)
    if ((c.sides[2 * d] == SideType::periodic) != (c.sides[2 * d + 1] == SideType::periodic))
      throw io::InputError(std::string("Boundaries/") + side_names[2 * d + 1],
                           prm.get(std::string("Boundaries/") + side_names[2 * d + 1]),
                           std::string("a periodic side needs its opposite side periodic too (") +
                               side_names[2 * d] + " is " +
                               prm.get(std::string("Boundaries/") + side_names[2 * d]) + ")",
                           "Make both sides periodic or neither.");
  for (int s = 0; s < 6 && c.contact_detection.enabled; ++s)
    if (c.sides[s] == SideType::periodic)
      throw io::InputError(std::string("Boundaries/") + side_names[s], "periodic",
                           "contact detection does not look across periodic sides",
                           "Use free, fixed or viscous sides, or set Contact detection/Enabled "
                           "= false.");
  c.lateral_earth_pressure = prm.get_bool("Boundaries/Lateral earth pressure");
  c.initial_velocity = prm.get_vector3("Initial state/Velocity");
  c.initial_angular_velocity = prm.get_vector3("Initial state/Angular velocity");

  for (int l = 1; l <= max_face_loads; ++l) {
    const std::string s = "Load " + std::to_string(l) + "/";
    const std::string faces = prm.get(s + "Faces");
    if (faces == "none") continue;
    FaceLoad load;
    for (int k = 0; k < 6; ++k)
      if (faces == side_names[k]) load.side = k;
    load.region_min = prm.get_vector3(s + "Region min");
    load.region_max = prm.get_vector3(s + "Region max");
    load.traction = prm.get(s + "Kind") == "traction";
    load.direction = prm.get_vector3(s + "Direction");
    const double len = std::sqrt(load.direction[0] * load.direction[0] +
                                 load.direction[1] * load.direction[1] +
                                 load.direction[2] * load.direction[2]);
    if (load.traction && !(len > 0))
      throw io::InputError(s + "Direction", prm.get(s + "Direction"),
                           "a traction needs a non-zero direction", "For example 1,0,0.");
    if (len > 0)
      for (auto& d : load.direction) d /= len;
    load.history = io::read_history(prm, s);
    c.loads.push_back(load);
  }

  c.time_step = prm.get_double("Time step/Time step");
  c.safety_factor = prm.get_double("Time step/Safety factor");
  // What Voronoi blocks do not have yet (docs/theory/dem.md section 13d).
  if (c.geometry == DemConfig::Geometry::voronoi) {
    if (c.contact_detection.enabled)
      throw io::InputError("Contact detection/Enabled", "true",
                           "contact detection knows box blocks only",
                           "Use Blocks/Geometry = boxes with contact detection.");
  }
  return c;
}

}  // namespace blastfield::dem
