// Plain description of a far-field model, filled from the scene by fem::read_config.
#pragma once

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "io/time_function.h"

namespace blastfield::fem {

using io::TimeFunction;

enum class MeshKind { box, shell, gmsh };
enum class BoundaryType { free, absorbing, fixed, roller };
enum class Integrator { central_difference, newmark };

inline constexpr const char* side_names[6] = {"xmin", "xmax", "ymin", "ymax", "zmin", "zmax"};

struct Material {
  double density = 2600;
  double youngs_modulus = 50e9;
  double poisson_ratio = 0.25;
  double lambda() const {
    return youngs_modulus * poisson_ratio / ((1 + poisson_ratio) * (1 - 2 * poisson_ratio));
  }
  double mu() const { return youngs_modulus / (2 * (1 + poisson_ratio)); }
  double p_wave_speed() const;
  double s_wave_speed() const;
};

// A layer replaces the base material in the cells whose centre has bottom <= z < top, or (when
// material_id >= 0) in the cells of that material id (gmsh physical volume).
struct Layer {
  double bottom = -std::numeric_limits<double>::max();
  double top = std::numeric_limits<double>::max();
  int material_id = -1;
  Material material;
};

struct PointForce {
  std::array<double, 3> position{};
  std::array<double, 3> direction{0, 0, -1};  // normalised
  TimeFunction history;                        // amplitude in N
};

// A box hole in a box mesh (the DEM's place in a coupled scene): the cells inside it are removed,
// its faces get boundary id hole_boundary_id. The mesh is a tensor grid: in the hole's span each
// axis has the hole's own cells (so that far-field faces match the coarse blocks), outside it
// cells grow by `growth` per cell from that size up to `max_cell`.
struct Hole {
  bool enabled = false;
  std::array<double, 3> min{0, 0, 0}, max{0, 0, 0};  // m
  std::array<unsigned, 3> cells{1, 1, 1};            // across the hole
  double growth = 1.3;
  double max_cell = 10;  // m
};
inline constexpr unsigned hole_boundary_id = 6;

// Point ties (a coupled interface): springs from far-field points to something outside the
// far field. The far field needs their stiffness for its critical step (Lanczos on
// K + stiffness_factor G^T k G, G the interpolation at the points: a bound for the tied pair)
// and their forces at t = 0 for its geostatic state; their forces during the run come in per
// step (FemModel::set_tie_forces).
struct PointTies {
  std::vector<std::array<double, 3>> position;      // m
  std::vector<std::array<double, 9>> stiffness;     // 3x3 per point, row-major, N/m
  std::vector<std::array<double, 3>> static_force;  // on the far field at t = 0, N
  double stiffness_factor = 2;
};

struct FemConfig {
  MeshKind mesh = MeshKind::box;
  // Box.
  std::array<double, 3> domain_min{0, 0, 0}, domain_max{1, 1, 1};
  std::array<unsigned, 3> subdivisions{1, 1, 1};
  Hole hole;
  PointTies ties;
  // Shell around a spherical cavity: boundary 0 is the cavity, 1 the outer sphere.
  std::array<double, 3> cavity_centre{0, 0, 0};
  double cavity_radius = 1, outer_radius = 10;
  unsigned n_shells = 8;
  double shell_skewness = 0.1;
  unsigned cells_per_shell = 96;
  // gmsh.
  std::string mesh_file;
  double mesh_file_hexahedra = 0;  // counted when the file is checked
  unsigned global_refinements = 0;

  unsigned degree = 2;
  // Snapshots sample each cell at every node (p subdivisions) or at its corners only (1): about
  // 3 x faster and 4 x smaller files for p = 2, drawn trilinear on the cells.
  bool snapshot_at_vertices = false;

  // Box sides (ids 0..5 = xmin..zmax), shell outer sphere (id 1); for gmsh the ids listed.
  std::array<BoundaryType, 6> sides{BoundaryType::absorbing, BoundaryType::absorbing,
                                    BoundaryType::absorbing, BoundaryType::absorbing,
                                    BoundaryType::absorbing, BoundaryType::free};
  BoundaryType outer = BoundaryType::absorbing;
  std::vector<unsigned> absorbing_ids, fixed_ids;  // gmsh

  Material material;
  std::vector<Layer> layers;

  // Rayleigh damping: ratio at two frequencies (0: none).
  double damping_ratio = 0, damping_f1 = 1, damping_f2 = 100;
  double rayleigh_alpha() const;  // mass-proportional, 1/s
  double rayleigh_beta() const;   // stiffness-proportional, s
  // The stiffness part beta K, or beta K_mu: the 2 mu strain only (no lambda), the shear
  // viscosity beta mu of the DEM's joint dashpots at long waves (docs/theory/coupling.md).
  bool damping_mu_only = false;

  std::vector<PointForce> point_forces;
  TimeFunction cavity_pressure;  // shell or cavity box: pressure (compression positive) on it
  int face_load_side = -1;       // box meshes: side 0..5 carrying face_load (-1: none)
  TimeFunction face_load;        // pressure (positive pushes into the body) on that side

  double time_step = 0;     // 0: safety factor x critical
  double safety_factor = 0.9;
  // newmark: average acceleration (beta 1/4, gamma 1/2), unconditionally stable; each step solves
  // (M + gamma dt C + beta dt^2 K) a = r with PETSc CG + BoomerAMG. Automatic step:
  // implicit_step_factor x the explicit critical step.
  Integrator integrator = Integrator::central_difference;
  double implicit_step_factor = 10;
  double solver_tolerance = 1e-12;  // relative residual of the implicit and static solves

  // Geostatic pre-stress: a static solve K u0 = f_gravity (gravity along -z) with the absorbing
  // sides of a box held by rollers (absorbing zmin fixed; absorbing faces of shell/gmsh meshes
  // fixed), giving the initial stress. With geostatic_start the run starts from u0 with gravity
  // and the static support reactions as constant loads, i.e. at rest; the ledger then books the
  // perturbation only (elastic = 1/2 (u - u0) K (u - u0), no work of the constant loads).
  bool geostatic = false;
  double gravity = 9.81;
  bool geostatic_start = true;
  bool surface_ppv = true;
};

}  // namespace blastfield::fem
