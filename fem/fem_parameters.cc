#include "fem/fem_parameters.h"

#include <cmath>
#include <iomanip>
#include <sstream>
#include <limits>

#include "fem/graded_mesh.h"
#include "io/input_error.h"
#include "io/machine.h"
#include "io/msh_file.h"
#include "io/number.h"
#include "io/parameters.h"

namespace blastfield::fem {

namespace {
constexpr double big = std::numeric_limits<double>::max();
const std::string F = "Far field/";

std::string to_string(const std::array<double, 3>& v) {
  return std::to_string(v[0]) + "," + std::to_string(v[1]) + "," + std::to_string(v[2]);
}

BoundaryType boundary_type(const std::string& v) {
  return v == "free"     ? BoundaryType::free
         : v == "fixed"  ? BoundaryType::fixed
         : v == "roller" ? BoundaryType::roller
                         : BoundaryType::absorbing;
}

const std::vector<std::string> histories = {"none",  "step",  "exponential", "duvall",
                                            "hann",  "ramp",  "ricker",      "table"};

void declare_material(io::ParameterRegistry& prm, const std::string& s) {
  prm.declare_double(s + "Density", 2600, 1, 30000, "kg/m^3", "Density rho.");
  prm.declare_double(s + "Young's modulus", 50e9, 1e3, 1e13, "Pa", "Young's modulus E.");
  prm.declare_double(s + "Poisson's ratio", 0.25, 0, 0.49, "", "Poisson's ratio nu.");
}

Material read_material(const io::ParameterRegistry& prm, const std::string& s) {
  Material m;
  m.density = prm.get_double(s + "Density");
  m.youngs_modulus = prm.get_double(s + "Young's modulus");
  m.poisson_ratio = prm.get_double(s + "Poisson's ratio");
  return m;
}

std::vector<unsigned> read_ids(const io::ParameterRegistry& prm, const std::string& path) {
  std::vector<unsigned> ids;
  for (const auto& piece : io::split_list(prm.get(path))) {
    if (piece.empty()) continue;
    long v = 0;
    if (!io::parse_whole(piece, v).empty() || v < 0 || v > 255)
      throw io::InputError(path, prm.get(path), "a comma-separated list of boundary ids 0..255",
                           "For example 1, 2, 3.");
    ids.push_back(unsigned(v));
  }
  return ids;
}
}  // namespace

double Material::p_wave_speed() const { return std::sqrt((lambda() + 2 * mu()) / density); }
double Material::s_wave_speed() const { return std::sqrt(mu() / density); }

double FemConfig::rayleigh_alpha() const {
  const double w1 = 2 * M_PI * damping_f1, w2 = 2 * M_PI * damping_f2;
  return 2 * damping_ratio * w1 * w2 / (w1 + w2);
}
double FemConfig::rayleigh_beta() const {
  const double w1 = 2 * M_PI * damping_f1, w2 = 2 * M_PI * damping_f2;
  return 2 * damping_ratio / (w1 + w2);
}

void declare_parameters(io::ParameterRegistry& prm) {
  prm.declare_selection(F + "Mesh", "box", {"box", "shell", "gmsh"},
                        "box: a rectangular box (sides xmin..zmax); shell: a spherical shell "
                        "around a cavity that carries the cavity pressure; gmsh: a .msh file.");
  prm.declare_vector(F + "Domain min", "0,0,0", 3, -1e7, 1e7, "m",
                     "Lower corner of the box (x, y, z; z points up).");
  prm.declare_vector(F + "Domain max", "1,1,1", 3, -1e7, 1e7, "m", "Upper corner of the box.");
  prm.declare_vector(F + "Subdivisions", "1,1,1", 3, 1, 100000, "",
                     "Number of coarse cells along x, y, z (whole numbers).");
  prm.declare_vector(F + "Cavity centre", "0,0,0", 3, -1e7, 1e7, "m",
                     "Centre of the spherical cavity (shell mesh).");
  prm.declare_double(F + "Cavity radius", 1, 1e-6, 1e7, "m", "Radius a of the cavity.");
  prm.declare_double(F + "Outer radius", 10, 1e-6, 1e7, "m", "Outer radius of the shell mesh.");
  prm.declare_int(F + "Shells", 8, 1, 10000,
                  "Number of concentric cell layers of the coarse shell mesh.");
  prm.declare_double(F + "Shell skewness", 0.1, 0, 10, "",
                     "Grading of the layers toward the cavity (deal.II concentric_hyper_shells; "
                     "0: uniform radial size).");
  prm.declare_selection(F + "Cells per shell", "96", {"6", "12", "24", "48", "96", "192"},
                        "Cells of each coarse layer around the sphere.");
  prm.declare_vector(F + "Cavity box min", "0,0,0", 3, -1e7, 1e7, "m",
                     "Mesh = box: lower corner of a box-shaped cavity (a hole in the mesh whose "
                     "faces carry the Cavity pressure); equal corners: no cavity.");
  prm.declare_vector(F + "Cavity box max", "0,0,0", 3, -1e7, 1e7, "m",
                     "Mesh = box: upper corner of the box-shaped cavity.");
  prm.declare_double(F + "Growth factor", 1.3, 1, 2, "",
                     "Graded box meshes (a coupled scene's far field, a box with a cavity): cells "
                     "grow by this factor per cell from the hole (the coarse blocks, or the "
                     "cavity's cells) outwards.");
  prm.declare_double(F + "Maximum cell size", 8, 1e-3, 1e6, "m",
                     "Graded box meshes: the largest cell edge the growth reaches. Aim for >= 5 "
                     "nodes (p + 1 per cell) per shortest S wavelength you want to resolve.");
  prm.declare_string(F + "Mesh file", "", "gmsh .msh file (Mesh = gmsh); relative to the scene.");
  prm.declare_int(F + "Global refinements", 0, 0, 12, "Uniform refinements of the coarse mesh.");
  prm.declare_int(F + "Degree", 2, 1, 4,
                  "Polynomial degree p of FE_Q on Gauss-Lobatto points (spectral elements: "
                  "diagonal mass from Gauss-Lobatto quadrature).");
  prm.declare_selection(F + "Snapshot points", "nodes", {"nodes", "vertices"},
                        "Where snapshots sample the far field: 'nodes', every node of each cell "
                        "(p subdivisions per cell edge); 'vertices', the cell corners only, drawn "
                        "trilinear (for p = 2 about 3 x faster to write and 4 x smaller).");

  for (int s = 0; s < 6; ++s)
    prm.declare_selection(F + "Boundaries/" + side_names[s], s == 5 ? "free" : "absorbing",
                          {"free", "absorbing", "fixed", "roller"},
                          "Condition on this side of a box: free surface; absorbing Lysmer "
                          "dashpots rho c_p v_n, rho c_s v_t (time-centred); fixed; roller "
                          "(normal displacement zero: a symmetry plane).");
  prm.declare_selection(F + "Boundaries/Outer", "absorbing", {"free", "absorbing", "fixed"},
                        "Condition on the outer sphere of a shell mesh.");
  prm.declare_string(F + "Boundaries/Absorbing ids", "",
                     "gmsh meshes: boundary ids (physical surface tags) with dashpots.");
  prm.declare_string(F + "Boundaries/Fixed ids", "", "gmsh meshes: fixed boundary ids.");

  declare_material(prm, F + "Rock/");
  for (int l = 1; l <= max_layers; ++l) {
    const std::string s = F + "Layer " + std::to_string(l) + "/";
    prm.declare_bool(s + "Enabled", false, "Use this layer.");
    prm.declare_double(s + "Bottom", -1e7, -1e7, 1e7, "m", "Cells with centre z >= Bottom...");
    prm.declare_double(s + "Top", 1e7, -1e7, 1e7, "m", "...and z < Top take this material.");
    prm.declare_int(s + "Material id", -1, -1, 255,
                    "If >= 0: the cells of this material id instead of the z range.");
    declare_material(prm, s);
  }

  prm.declare_double(F + "Damping/Damping ratio", 0, 0, 1, "",
                     "Rayleigh damping ratio xi reached at the two frequencies below "
                     "(C = alpha M + beta K). The mass part is time-centred; the stiffness "
                     "part lowers the stable step (REFERENCES 4.3).");
  prm.declare_double(F + "Damping/Frequency 1", 1, 1e-6, 1e9, "Hz", "Lower frequency.");
  prm.declare_double(F + "Damping/Frequency 2", 100, 1e-6, 1e9, "Hz", "Upper frequency.");
  prm.declare_selection(F + "Damping/Stiffness part", "lambda and mu", {"lambda and mu", "mu only"},
                        "What the stiffness part beta K damps: 'lambda and mu', the whole elastic "
                        "stress (Rayleigh); 'mu only', the 2 mu strain alone, a viscosity beta mu "
                        "with none for the volume: how the DEM's joint dashpots damp long waves "
                        "(P waves by 2 mu / (lambda + 2 mu) of Rayleigh's). Explicit integrator.");

  for (int k = 1; k <= max_point_forces; ++k) {
    const std::string s = F + "Point force " + std::to_string(k) + "/";
    prm.declare_vector(s + "Position", "0,0,0", 3, -1e7, 1e7, "m", "Where the force acts.");
    prm.declare_vector(s + "Direction", "0,0,-1", 3, -1, 1, "", "Direction (normalised).");
    io::declare_history(prm, s, "N", histories, "none");
  }
  io::declare_history(prm, F + "Cavity pressure/", "Pa", histories, "none");
  prm.declare_selection(F + "Face load/Side", "none",
                        {"none", "xmin", "xmax", "ymin", "ymax", "zmin", "zmax"},
                        "Box side carrying a uniform pressure (positive pushes into the body) "
                        "with the history below; 'none': no face load.");
  io::declare_history(prm, F + "Face load/", "Pa", histories, "none");

  prm.declare_selection(F + "Time step/Integrator", "explicit", {"explicit", "newmark"},
                        "explicit: central difference with lumped mass (conditionally stable); "
                        "newmark: implicit average acceleration (beta 1/4, gamma 1/2, "
                        "unconditionally stable, energy-conserving), one PETSc CG + BoomerAMG "
                        "solve of M + gamma dt C + beta dt^2 K per step.");
  prm.declare_double(F + "Time step/Implicit step factor", 10, 1e-3, 1e6, "",
                     "newmark with an automatic step: the step is this factor times the "
                     "explicit critical step.");
  prm.declare_double(F + "Time step/Solver tolerance", 1e-12, 1e-16, 1e-2, "",
                     "Relative residual at which the implicit (newmark) and the geostatic "
                     "solves stop.");
  prm.declare_bool(F + "Geostatic/Pre-stress", false,
                   "Solve the static gravity load first (box: absorbing sides on rollers, "
                   "absorbing bottom fixed; other meshes: absorbing faces fixed) for the "
                   "initial stress.");
  prm.declare_double(F + "Geostatic/Gravity", 9.81, 0, 100, "m/s^2",
                     "Gravitational acceleration (along -z) of the geostatic solve.");
  prm.declare_bool(F + "Geostatic/Start from equilibrium", true,
                   "Start the run from the static displacement, with gravity and the static "
                   "support reactions as constant loads, so that the model is at rest; "
                   "energies are then those of the perturbation.");
  prm.declare_double(F + "Time step/Time step", 0, 0, big, "s",
                     "Far-field time step; 0: the safety factor times the critical step.");
  prm.declare_double(F + "Time step/Safety factor", 0.9, 1e-3, 1, "",
                     "Fraction of the computed critical time step used when the step is "
                     "automatic.");
  prm.declare_bool(F + "Output/Surface PPV", true,
                   "Track the peak |v| at every free-surface node for the PPV map.");
}

void check_far_field_size(const FemConfig& c, const io::ParameterRegistry& prm) {
  const double coarse = coarse_cells(c, c.mesh_file_hexahedra);
  const double cells = coarse * std::pow(8.0, c.global_refinements);
  // Continuous Q_p: about p^3 nodes per cell, 3 DoFs each. `check` reports some 130 bytes per
  // DoF once built; the set-up (mesh, DoF numbering, Lanczos) peaks at about 3 times that.
  const double dofs = 3 * cells * std::pow(double(c.degree), 3);
  const std::string problem = io::memory_problem(400 * dofs);
  if (problem.empty()) return;
  // The refinements are named when the coarse mesh alone would fit.
  const bool coarse_fits = io::memory_problem(400 * 3 * coarse * std::pow(double(c.degree), 3)).empty();
  const std::string key = c.global_refinements > 0 && coarse_fits ? "Global refinements"
                          : c.hole.enabled       ? "Maximum cell size"
                          : c.mesh == MeshKind::box   ? "Subdivisions"
                          : c.mesh == MeshKind::shell ? "Shells"
                                                      : "Mesh file";
  std::ostringstream what;
  what << std::setprecision(3) << "the far field would have about " << cells << " cells and "
       << dofs << " DoFs: " << problem;
  throw io::InputError(F + key, prm.get(F + key), what.str(),
                       "Use fewer or larger cells (Subdivisions, Maximum cell size, Global "
                       "refinements), a lower Degree, or a smaller domain.");
}

FemConfig read_config(const io::ParameterRegistry& prm) {
  FemConfig c;
  const std::string mesh = prm.get(F + "Mesh");
  c.mesh = mesh == "box" ? MeshKind::box : mesh == "shell" ? MeshKind::shell : MeshKind::gmsh;
  c.domain_min = prm.get_vector3(F + "Domain min");
  c.domain_max = prm.get_vector3(F + "Domain max");
  for (int d = 0; d < 3; ++d)
    if (c.mesh == MeshKind::box && !(c.domain_max[d] > c.domain_min[d]))
      throw io::InputError(F + "Domain max", to_string(c.domain_max),
                           "each coordinate must exceed Far field/Domain min (" +
                               to_string(c.domain_min) + ")",
                           "Swap or correct the corners.");
  const auto sub = prm.get_vector3(F + "Subdivisions");
  for (int d = 0; d < 3; ++d) {
    if (sub[d] != std::floor(sub[d]))
      throw io::InputError(F + "Subdivisions", prm.get(F + "Subdivisions"),
                           "three whole numbers >= 1", "For example 16,16,16.");
    c.subdivisions[d] = unsigned(sub[d]);
  }
  c.cavity_centre = prm.get_vector3(F + "Cavity centre");
  c.cavity_radius = prm.get_double(F + "Cavity radius");
  c.outer_radius = prm.get_double(F + "Outer radius");
  if (c.mesh == MeshKind::shell && !(c.outer_radius > c.cavity_radius))
    throw io::InputError(F + "Outer radius", prm.get(F + "Outer radius"),
                         "must exceed Far field/Cavity radius (" + prm.get(F + "Cavity radius") +
                             ")",
                         "");
  c.n_shells = unsigned(prm.get_int(F + "Shells"));
  c.shell_skewness = prm.get_double(F + "Shell skewness");
  long cells_per_shell = 0;
  io::parse_whole(prm.get(F + "Cells per shell"), cells_per_shell);  // one of the selection's
  c.cells_per_shell = unsigned(cells_per_shell);
  c.mesh_file = prm.get_path(F + "Mesh file");
  if (c.mesh == MeshKind::gmsh && c.mesh_file.empty())
    throw io::InputError(F + "Mesh file", "", "a .msh file is needed for Mesh = gmsh", "");
  if (c.mesh == MeshKind::gmsh)
    c.mesh_file_hexahedra = double(io::check_msh_file(c.mesh_file, F + "Mesh file").n_hexahedra);
  c.global_refinements = unsigned(prm.get_int(F + "Global refinements"));
  c.degree = unsigned(prm.get_int(F + "Degree"));
  c.snapshot_at_vertices = prm.get(F + "Snapshot points") == "vertices";

  for (int s = 0; s < 6; ++s) c.sides[s] = boundary_type(prm.get(F + "Boundaries/" + side_names[s]));
  c.outer = boundary_type(prm.get(F + "Boundaries/Outer"));
  c.absorbing_ids = read_ids(prm, F + "Boundaries/Absorbing ids");
  c.fixed_ids = read_ids(prm, F + "Boundaries/Fixed ids");

  c.material = read_material(prm, F + "Rock/");
  for (int l = 1; l <= max_layers; ++l) {
    const std::string s = F + "Layer " + std::to_string(l) + "/";
    if (!prm.get_bool(s + "Enabled")) continue;
    Layer layer;
    layer.bottom = prm.get_double(s + "Bottom");
    layer.top = prm.get_double(s + "Top");
    layer.material_id = int(prm.get_int(s + "Material id"));
    if (layer.material_id < 0 && !(layer.top > layer.bottom))
      throw io::InputError(s + "Top", prm.get(s + "Top"),
                           "must exceed " + s + "Bottom (" + prm.get(s + "Bottom") + ")", "");
    layer.material = read_material(prm, s);
    c.layers.push_back(layer);
  }

  c.damping_ratio = prm.get_double(F + "Damping/Damping ratio");
  c.damping_f1 = prm.get_double(F + "Damping/Frequency 1");
  c.damping_f2 = prm.get_double(F + "Damping/Frequency 2");
  c.damping_mu_only = prm.get(F + "Damping/Stiffness part") == "mu only";
  if (c.damping_ratio > 0 && !(c.damping_f2 > c.damping_f1))
    throw io::InputError(F + "Damping/Frequency 2", prm.get(F + "Damping/Frequency 2"),
                         "must exceed Frequency 1 (" + prm.get(F + "Damping/Frequency 1") + ")",
                         "");

  for (int k = 1; k <= max_point_forces; ++k) {
    const std::string s = F + "Point force " + std::to_string(k) + "/";
    PointForce f;
    f.history = io::read_history(prm, s);
    if (f.history.type == TimeFunction::Type::none) continue;
    f.position = prm.get_vector3(s + "Position");
    f.direction = prm.get_vector3(s + "Direction");
    const double len = std::sqrt(f.direction[0] * f.direction[0] + f.direction[1] * f.direction[1] +
                                 f.direction[2] * f.direction[2]);
    if (!(len > 0))
      throw io::InputError(s + "Direction", prm.get(s + "Direction"), "a non-zero vector", "");
    for (auto& x : f.direction) x /= len;
    c.point_forces.push_back(f);
  }
  c.hole.growth = prm.get_double(F + "Growth factor");
  c.hole.max_cell = prm.get_double(F + "Maximum cell size");
  // A box-shaped cavity: the graded box mesh around a hole, one cell across it per box cell.
  const auto cmin = prm.get_vector3(F + "Cavity box min"), cmax = prm.get_vector3(F + "Cavity box max");
  if (cmin != cmax) {
    const std::string where = to_string(cmin) + " .. " + to_string(cmax) + " m";
    if (c.mesh != MeshKind::box)
      throw io::InputError(F + "Cavity box min", where, "a cavity box needs Far field/Mesh = box",
                           "Set Mesh = box, or a spherical cavity with Mesh = shell.");
    for (int d = 0; d < 3; ++d) {
      const double h = (c.domain_max[d] - c.domain_min[d]) / c.subdivisions[d];
      if (!(cmax[d] > cmin[d]) || cmin[d] < c.domain_min[d] + h || cmax[d] > c.domain_max[d] - h)
        throw io::InputError(F + "Cavity box min", where,
                             "Cavity box max must exceed Cavity box min in every coordinate, and "
                             "the cavity must lie inside the box at least one cell (" +
                                 std::to_string(h) + " m) from each side",
                             "Correct the corners, or enlarge Far field/Domain min, max.");
      c.hole.cells[d] = unsigned(std::max(1.0, std::round((cmax[d] - cmin[d]) / h)));
      if (c.hole.max_cell < (cmax[d] - cmin[d]) / c.hole.cells[d])
        throw io::InputError(F + "Maximum cell size", prm.get(F + "Maximum cell size"),
                             "at least the cavity's cell size", "Enlarge it.");
    }
    c.hole.enabled = true;
    c.hole.min = cmin, c.hole.max = cmax;
  }
  c.cavity_pressure = io::read_history(prm, F + "Cavity pressure/");
  if (c.cavity_pressure.type != TimeFunction::Type::none && c.mesh != MeshKind::shell &&
      !c.hole.enabled)
    throw io::InputError(F + "Cavity pressure/History", prm.get(F + "Cavity pressure/History"),
                         "a cavity pressure needs a cavity: Far field/Mesh = shell, or a box with "
                         "Far field/Cavity box min, max",
                         "Add the cavity, or set History = none.");

  const std::string side = prm.get(F + "Face load/Side");
  for (int k = 0; k < 6; ++k)
    if (side == side_names[k]) c.face_load_side = k;
  if (c.face_load_side >= 0) {
    if (c.mesh != MeshKind::box)
      throw io::InputError(F + "Face load/Side", side, "a face load needs Far field/Mesh = box",
                           "");
    c.face_load = io::read_history(prm, F + "Face load/");
  }
  c.time_step = prm.get_double(F + "Time step/Time step");
  c.safety_factor = prm.get_double(F + "Time step/Safety factor");
  c.integrator = prm.get(F + "Time step/Integrator") == "newmark" ? Integrator::newmark
                                                                  : Integrator::central_difference;
  if (c.damping_mu_only && c.integrator == Integrator::newmark)
    throw io::InputError(F + "Damping/Stiffness part", "mu only",
                         "the explicit integrator (Newmark assembles beta K whole)",
                         "Set Far field/Time step/Integrator = explicit, or Stiffness part = "
                         "lambda and mu.");
  c.implicit_step_factor = prm.get_double(F + "Time step/Implicit step factor");
  c.solver_tolerance = prm.get_double(F + "Time step/Solver tolerance");
  c.geostatic = prm.get_bool(F + "Geostatic/Pre-stress");
  c.gravity = prm.get_double(F + "Geostatic/Gravity");
  c.geostatic_start = prm.get_bool(F + "Geostatic/Start from equilibrium");
  c.surface_ppv = prm.get_bool(F + "Output/Surface PPV");
  check_far_field_size(c, prm);
  return c;
}

}  // namespace blastfield::fem
