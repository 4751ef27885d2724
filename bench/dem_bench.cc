// ./blastfield bench: throughput figures printed as one JSON object (and written to bench.json).
// Speed is measured here, never asserted in a test. Each figure is the median of 5 timed runs
// on this machine, measured in the same process so that ratios compare like with like.
#include <mpi.h>

#include <deal.II/base/mpi.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <string>
#include <iostream>
#include <vector>

#include "bench/fem_bench.h"
#include "dem/dem_model.h"
#include "io/json.h"

namespace {

using namespace blastfield;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// A uniform block scene: the paper's rock, geostatic, viscous sides, a pressure pulse on top.
dem::DemConfig uniform_scene(unsigned nx, unsigned ny, unsigned nz) {
  dem::DemConfig c;
  c.domain_min = {0, 0, 0};
  c.domain_max = {double(nx), double(ny), double(nz)};
  c.subdivisions = {nx, ny, nz};
  c.rock.tensile_strength = 1e6;
  dem::FaceLoad load;
  load.side = 5;
  load.region_min = {nx / 2.0 - 2, ny / 2.0 - 2, -1e9};
  load.region_max = {nx / 2.0 + 2, ny / 2.0 + 2, 1e9};
  load.history.type = dem::TimeFunction::Type::duvall;
  load.history.amplitude = 70e6;
  load.history.decay1 = 2558;
  load.history.decay2 = 25584;
  c.loads.push_back(load);
  return c;
}

struct Figures {
  double block_steps_per_s, lp_updates_per_s;
  std::size_t blocks, contacts;
};

Figures measure(const dem::DemConfig& config, int steps, int repeats) {
  dem::DemModel model(config, MPI_COMM_WORLD);
  for (int s = 0; s < 5; ++s) model.step();  // warm-up
  std::vector<double> seconds;
  for (int r = 0; r < repeats; ++r) {
    MPI_Barrier(MPI_COMM_WORLD);
    const auto t0 = std::chrono::steady_clock::now();
    for (int s = 0; s < steps; ++s) model.step();
    MPI_Barrier(MPI_COMM_WORLD);
    seconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  const double t = median(seconds);
  return {double(model.n_blocks()) * steps / t, double(model.n_lp_points()) * steps / t,
          model.n_blocks(), model.n_contacts()};
}

// The cost ratio of two scenes of the same size, timed alternately (a, b, a, b, ...) so that
// the shared machine's load changes hit both alike: the median of the per-pair ratios of
// b's block-steps per second to a's.
double alternating_ratio(const dem::DemConfig& a, const dem::DemConfig& b, int steps, int repeats) {
  dem::DemModel ma(a, MPI_COMM_WORLD), mb(b, MPI_COMM_WORLD);
  for (int s = 0; s < 5; ++s) ma.step(), mb.step();
  auto time = [&](dem::DemModel& m) {
    MPI_Barrier(MPI_COMM_WORLD);
    const auto t0 = std::chrono::steady_clock::now();
    for (int s = 0; s < steps; ++s) m.step();
    MPI_Barrier(MPI_COMM_WORLD);
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  std::vector<double> ratios;
  for (int r = 0; r < 2 * repeats + 1; ++r) {
    const double ta = time(ma), tb = time(mb);
    ratios.push_back(ta / tb);
  }
  return median(ratios);
}

}  // namespace

int main(int argc, char** argv) {
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  int rank = 0, n_ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &n_ranks);
  // Options: --dem-only; for profiling runs --size NX NY NZ, --steps S, --repeats R.
  bool fem = true;
  unsigned size[3] = {50, 50, 40};
  int steps = 40, repeats = 5;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--size" && a + 3 < argc)
      for (int d = 0; d < 3; ++d) size[d] = unsigned(std::stoul(argv[++a]));
    else if (arg == "--steps" && a + 1 < argc)
      steps = std::stoi(argv[++a]);
    else if (arg == "--repeats" && a + 1 < argc)
      repeats = std::stoi(argv[++a]);
    else if (arg == "--dem-only")
      fem = false;
  }
  const auto uniform = measure(uniform_scene(size[0], size[1], size[2]), steps, repeats);
  // The same domain with three refinement levels around its centre: mixed-size contacts.
  dem::DemConfig refined_config = uniform_scene(size[0], size[1], size[2]);
  dem::Refinement::Zone zone;
  zone.shape = dem::Refinement::Shape::sphere;
  zone.centre = {size[0] / 2.0, size[1] / 2.0, size[2] / 2.0};
  refined_config.refinement.zones = {zone};
  refined_config.refinement.radii = {8, 5, 3};
  const auto refined = measure(refined_config, steps, repeats);
  // The uniform scene with the isotropic rock (Rock/Elasticity = isotropic): the volumetric
  // coupling's cost per step, as a ratio measured in the same run.
  dem::DemConfig isotropic_config = uniform_scene(size[0], size[1], size[2]);
  isotropic_config.rock.isotropic = true;
  const auto isotropic = measure(isotropic_config, steps, repeats);
  // The same domain as Voronoi cells (Blocks/Geometry = voronoi): about 7.6 polygon joints per
  // block instead of 3, each turned by the block's rotation in full.
  dem::DemConfig voronoi_config = isotropic_config;
  voronoi_config.geometry = dem::DemConfig::Geometry::voronoi;
  voronoi_config.voronoi_jitter = 1;
  const auto voronoi = measure(voronoi_config, steps, repeats);
  // The uniform scene with contact detection on and no block apart: what the broad phase
  // costs a step while nothing has come loose (one reduction of four numbers per step),
  // timed alternately with the scene without it.
  dem::DemConfig detection_config = uniform_scene(size[0], size[1], size[2]);
  detection_config.contact_detection.enabled = true;
  const double detection_idle =
      alternating_ratio(uniform_scene(size[0], size[1], size[2]), detection_config, steps, repeats);
  io::Json out = io::Json::object();
  out.set("machine_note", "medians of 5 timed runs; the machine is shared, so compare ratios "
                          "measured in the same run")
      .set("n_ranks", n_ranks)
      .set("dem_uniform_blocks", uniform.blocks)
      .set("dem_uniform_contacts", uniform.contacts)
      .set("dem_block_steps_per_s_per_core", uniform.block_steps_per_s / n_ranks)
      .set("dem_lp_point_updates_per_s_per_core", uniform.lp_updates_per_s / n_ranks)
      .set("dem_refined_blocks", refined.blocks)
      .set("dem_refined_contacts", refined.contacts)
      .set("dem_refined_block_steps_per_s_per_core", refined.block_steps_per_s / n_ranks)
      .set("dem_refined_over_uniform", refined.block_steps_per_s / uniform.block_steps_per_s)
      .set("dem_isotropic_block_steps_per_s_per_core", isotropic.block_steps_per_s / n_ranks)
      .set("dem_isotropic_over_lattice", isotropic.block_steps_per_s / uniform.block_steps_per_s)
      .set("dem_voronoi_contacts", voronoi.contacts)
      .set("dem_voronoi_block_steps_per_s_per_core", voronoi.block_steps_per_s / n_ranks)
      .set("dem_voronoi_over_isotropic_boxes", voronoi.block_steps_per_s / isotropic.block_steps_per_s)
      .set("dem_contact_detection_idle_over_off", detection_idle);
  if (fem) out.set("fem", fem_bench_figures(MPI_COMM_WORLD));
  if (rank == 0) {
    const std::string text = out.dump();
    std::cout << text;
    std::ofstream("bench_np" + std::to_string(n_ranks) + ".json") << text;
  }
  return 0;
}
