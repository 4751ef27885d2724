// blastfield-fem-check: runs a pure far-field scene (the "Far field/..." parameters plus a few
// top-level keys) to its end time and prints one JSON object: set-up figures, the energy ledger,
// stability, throughput and the receiver traces. For verification until the scene driver routes
// Model = fem.
//
//   blastfield-fem-check scene.prm [--set 'Far field/Degree=1'] [--dt-factor F] [--bench N]
//                        [--snapshot DIR] [--quiet-traces]
//   --dt-factor F: step with F x the computed critical step, unchecked (stability tests);
//   --bench N:     time N steps (no receivers) and report DoF-steps/s per core;
//   --snapshot DIR: write the last state and the surface PPV map as VTU into DIR.
#include <deal.II/base/mpi.h>
#include <mpi.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "fem/fem_model.h"
#include "fem/fem_parameters.h"
#include "io/input_error.h"
#include "io/json.h"
#include "io/parameters.h"
#include "io/stations.h"

using namespace blastfield;

namespace {
io::Json vec3(const std::array<double, 3>& a) {
  return io::Json(std::vector<double>{a[0], a[1], a[2]});
}
io::Json energy_json(const io::EnergyRow& e) {
  auto j = io::Json::object();
  j.set("kinetic", e.kinetic).set("elastic", e.elastic).set("damping", e.damping);
  j.set("boundary", e.boundary).set("external", e.external).set("total", e.total());
  return j;
}
}  // namespace

int main(int argc, char** argv) {
  // deal.II's MPI set-up also silences p4est's log output.
  dealii::Utilities::MPI::MPI_InitFinalize mpi(argc, argv, 1);
  int rank = 0, n_ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &n_ranks);
  int rc = 0;
  try {
    io::ParameterRegistry prm;
    prm.declare_string("Scene name", "scene", "Name of the scene.");
    prm.declare_selection("Model", "fem", {"dem", "fem"}, "Which parts run (this tool: fem).");
    prm.declare_double("End time", 1e-3, 0, 1e6, "s", "Simulated time of the run.");
    prm.declare_string("Output/Directory", "", "Output folder.");
    prm.declare_string("Output/Stations file", "", "Receivers: name x y z per line.");
    prm.declare_double("Output/Receiver interval", 0, 0, 1e6, "s",
                       "Sampling interval of receiver velocities; 0: every step.");
    prm.declare_double("Output/Snapshot interval", 0, 0, 1e6, "s", "Unused by this tool.");
    prm.declare_bool("Output/Write snapshots", false, "Unused by this tool (see --snapshot).");
    fem::declare_parameters(prm);

    std::string scene, snapshot_dir;
    std::vector<std::string> sets;
    double dt_factor = 0;
    long bench = 0;
    bool traces = true;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--set" && i + 1 < argc) sets.push_back(argv[++i]);
      else if (a == "--dt-factor" && i + 1 < argc) dt_factor = std::stod(argv[++i]);
      else if (a == "--bench" && i + 1 < argc) bench = std::stol(argv[++i]);
      else if (a == "--snapshot" && i + 1 < argc) snapshot_dir = argv[++i];
      else if (a == "--quiet-traces") traces = false;
      else scene = a;
    }
    if (scene.empty()) {
      if (rank == 0) std::cerr << "usage: blastfield-fem-check scene.prm [options]\n";
      return 2;
    }
    prm.parse_file(scene);
    for (const auto& s : sets) prm.set_assignment(s);
    const fem::FemConfig cfg = fem::read_config(prm);

    const auto t_setup = std::chrono::steady_clock::now();
    fem::FemModel model(cfg, MPI_COMM_WORLD);
    const double setup_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t_setup).count();
    if (dt_factor > 0) model.set_time_step_unchecked(dt_factor * model.critical_time_step());
    std::ostringstream desc;
    model.describe(desc);
    if (rank == 0) std::cerr << desc.str();

    auto out = io::Json::object();
    out.set("scene", prm.get("Scene name")).set("n_ranks", n_ranks);
    out.set("n_fem_dofs", (unsigned long)model.n_dofs()).set("n_cells", (unsigned long)model.n_cells());
    out.set("degree", cfg.degree).set("dt_fem_s", model.time_step());
    out.set("dt_critical_s", model.critical_time_step());
    out.set("setup_seconds", setup_s).set("memory_bytes", model.memory_bytes());

    if (bench > 0) {
      std::vector<double> walls;
      for (int rep = 0; rep < 5; ++rep) {
        MPI_Barrier(MPI_COMM_WORLD);
        const auto t0 = std::chrono::steady_clock::now();
        for (long s = 0; s < bench; ++s) model.step();
        MPI_Barrier(MPI_COMM_WORLD);
        walls.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      }
      std::sort(walls.begin(), walls.end());
      const double med = walls[walls.size() / 2];
      out.set("bench_steps", bench).set("bench_wall_seconds_median", med);
      out.set("bench_wall_seconds_all", io::Json(walls));
      out.set("dof_steps_per_s_per_core", double(model.n_dofs()) * bench / med / n_ranks);
      if (rank == 0) std::cout << out.dump() << "\n";
      return 0;
    }

    std::vector<io::Station> stations;
    const std::string sfile = prm.get_path("Output/Stations file");
    if (!sfile.empty()) stations = io::read_stations(sfile, "Output/Stations file");
    model.set_receivers(stations);

    const double end_time = prm.get_double("End time");
    const double interval = prm.get_double("Output/Receiver interval");
    std::vector<double> times;
    std::vector<std::vector<std::array<double, 3>>> vel(stations.size());
    double next_sample = 0;
    auto sample = [&]() {
      const auto v = model.receiver_velocities();
      times.push_back(model.time());
      for (std::size_t k = 0; k < v.size(); ++k) vel[k].push_back(v[k]);
    };
    bool stable = true;
    std::string message;
    const auto t0 = std::chrono::steady_clock::now();
    double max_work = 0;
    while (model.time() < end_time - 0.5 * model.time_step()) {
      model.step();
      if (!stations.empty() && model.time() >= next_sample - 1e-12 * end_time) {
        sample();
        next_sample = model.time() + interval;
      }
      if (model.steps() % 10 == 0) {
        const auto e = model.energy();
        max_work = std::max(max_work, std::abs(e.external));
        const double mech = e.kinetic + e.elastic;
        if (!std::isfinite(mech) || model.has_non_finite() || mech > 10 * max_work + 1e-300) {
          stable = false;
          std::ostringstream m;
          m << "far field unstable at step " << model.steps() << " (t = " << model.time()
            << " s): kinetic + elastic energy " << mech << " J exceeds 10 x the work done on "
            << "the model (" << max_work << " J); dt = " << model.time_step() << " s = "
            << model.time_step() / model.critical_time_step() << " x the critical step";
          message = m.str();
          break;
        }
      }
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const auto e = model.energy();
    out.set("steps", model.steps()).set("end_time_s", model.time()).set("wall_seconds", wall);
    out.set("dof_steps_per_s_per_core", double(model.n_dofs()) * model.steps() / wall / n_ranks);
    out.set("stable", stable).set("message", message);
    out.set("energy", energy_json(e));
    const double scale = std::max({std::abs(e.external), e.kinetic + e.elastic, 1e-300});
    out.set("energy_balance_error", std::abs(e.total()) / scale);
    if (!snapshot_dir.empty()) {
      out.set("snapshot", model.write_snapshot(snapshot_dir, prm.get("Scene name")));
      model.write_surface_ppv(snapshot_dir);
    }
    auto recs = io::Json::array();
    const auto locs = model.receiver_locations();
    for (std::size_t k = 0; k < stations.size(); ++k) {
      auto r = io::Json::object();
      r.set("name", stations[k].name).set("position", vec3(locs[k]));
      double ppv = 0;
      std::vector<double> vx, vy, vz;
      for (const auto& x : vel[k]) {
        ppv = std::max(ppv, std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]));
        vx.push_back(x[0]), vy.push_back(x[1]), vz.push_back(x[2]);
      }
      r.set("ppv", ppv);
      if (traces) r.set("vx", io::Json(vx)).set("vy", io::Json(vy)).set("vz", io::Json(vz));
      recs.push(r);
    }
    if (traces) out.set("time", io::Json(times));
    out.set("receivers", recs);
    if (rank == 0) std::cout << out.dump() << "\n";
    if (!stable) {
      if (rank == 0) std::cerr << "error: " << message << "\n";
      rc = 3;
    }
  } catch (const io::InputError& e) {
    if (rank == 0) std::cerr << "input error: " << e.what() << "\n";
    rc = 2;
  } catch (const std::exception& e) {
    if (rank == 0) std::cerr << "error: " << e.what() << "\n";
    rc = 1;
  }
  return rc;
}
