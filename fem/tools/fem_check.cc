// blastfield-fem-check: runs a pure far-field scene (the "Far field/..." parameters plus a few
// top-level keys) to its end time and prints one JSON object: set-up figures, the energy ledger,
// stability, throughput and the receiver traces, for fem/tools/fem_verify.py. (Users run the
// same scenes with ./blastfield run; this driver adds the options the checks need.)
//
//   blastfield-fem-check scene.prm [--set 'Far field/Degree=1'] [--dt-factor F] [--bench N]
//                        [--snapshot DIR] [--quiet-traces]
//   --dt-factor F: step with F x the computed critical step, unchecked (stability tests);
//   --bench N:     time N steps (no receivers) and report DoF-steps/s per core;
//   --snapshot DIR: write the last state and the surface PPV map as VTU into DIR.
//   --p-mode THETA,LAMBDA,RELBW,ZC: start from a down-going P wave packet (no load needed):
//                  potential phi = cos(k_x x) psi(z, t), k_x = k0 sin(THETA), k0 = 2 pi/LAMBDA,
//                  psi = Re int exp(-((k - kz0)/dk)^2) exp(i (k (z - ZC) + omega(k) t)) dk,
//                  kz0 = k0 cos(THETA), dk = RELBW kz0, omega = c_p sqrt(k^2 + k_x^2); u = grad
//                  phi. With rollers at x = 0 and x = pi/k_x it is an exact plane-strain mode
//                  of the box (superposed P waves at +-THETA); THETA = 0 is a d'Alembert pulse.
//                  Prints the initial energy, the spectrum weights for the reflection
//                  reference, and (with --l2-error) the L2 error of u against the exact
//                  free-space mode at the end time.
//   --l2-error:    with --p-mode: ||u_h - u|| / ||u|| at the end time.
//   --energy-every N: also print the kinetic + elastic energy every N steps (energy_history).
//   Geostatic pre-stress (Far field/Geostatic/Pre-stress): prints the vertical stress at the
//                  Gauss points against -g int_z^top rho dz and, after the run, max |v|, |u - u0|.
#include <deal.II/base/mpi.h>
#include <mpi.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <memory>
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
// The down-going P mode of --p-mode.
struct PMode {
  double kx = 0, c = 1, zc = 0;
  std::vector<double> k, w;  // wavenumbers and quadrature weights x spectrum
  PMode(double theta, double lambda, double relbw, double zc_, double cp, double amplitude)
      : c(cp), zc(zc_) {
    const double k0 = 2 * M_PI / lambda;
    kx = k0 * std::sin(theta);
    const double kz0 = k0 * std::cos(theta), dk = relbw * kz0;
    const int n = 480;
    double lo = kz0 - 6 * dk, hi = kz0 + 6 * dk;
    if (kx > 0) lo = std::max(lo, 1e-3 * kz0);
    const double h = (hi - lo) / n;
    double sum = 0;
    for (int i = 0; i <= n; ++i) {
      const double kk = lo + i * h;
      const double a = std::exp(-std::pow((kk - kz0) / dk, 2)) * h * (i == 0 || i == n ? 0.5 : 1);
      k.push_back(kk), w.push_back(a);
      sum += a;
    }
    // scale: |u| ~ amplitude
    for (auto& x : w) x *= amplitude / (sum * k0);
  }
  double omega(double kk) const { return (kk < 0 ? -1 : 1) * c * std::sqrt(kk * kk + kx * kx); }
  void operator()(const std::array<double, 3>& x, double t, std::array<double, 3>& u,
                  std::array<double, 3>& v) const {
    double psi = 0, psi_z = 0, psi_t = 0, psi_zt = 0;
    for (std::size_t i = 0; i < k.size(); ++i) {
      const double om = omega(k[i]), ph = k[i] * (x[2] - zc) + om * t;
      const double cs = std::cos(ph) * w[i], sn = std::sin(ph) * w[i];
      psi += cs;
      psi_z += -k[i] * sn;
      psi_t += -om * sn;
      psi_zt += -k[i] * om * cs;
    }
    const double cx = std::cos(kx * x[0]), sx = std::sin(kx * x[0]);
    u = {-kx * sx * psi, 0.0, cx * psi_z};
    v = {-kx * sx * psi_t, 0.0, cx * psi_zt};
  }
};

double layered_density(const fem::FemConfig& c, double z) {
  double rho = c.material.density;
  for (const auto& l : c.layers)
    if (l.material_id < 0 && z >= l.bottom && z < l.top) rho = l.material.density;
  return rho;
}
// -g int_z^top rho dz, exactly for piecewise-constant layers.
double geostatic_szz(const fem::FemConfig& c, double z, double top) {
  std::vector<double> b = {z, top};
  for (const auto& l : c.layers)
    for (double y : {l.bottom, l.top})
      if (y > z && y < top) b.push_back(y);
  std::sort(b.begin(), b.end());
  double s = 0;
  for (std::size_t i = 0; i + 1 < b.size(); ++i)
    s += layered_density(c, 0.5 * (b[i] + b[i + 1])) * (b[i + 1] - b[i]);
  return -c.gravity * s;
}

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
    bool traces = true, l2_error = false;
    long energy_every = 0;
    std::vector<double> p_mode;
    for (int i = 1; i < argc; ++i) {
      const std::string a = argv[i];
      if (a == "--set" && i + 1 < argc) sets.push_back(argv[++i]);
      else if (a == "--dt-factor" && i + 1 < argc) dt_factor = std::stod(argv[++i]);
      else if (a == "--bench" && i + 1 < argc) bench = std::stol(argv[++i]);
      else if (a == "--snapshot" && i + 1 < argc) snapshot_dir = argv[++i];
      else if (a == "--quiet-traces") traces = false;
      else if (a == "--l2-error") l2_error = true;
      else if (a == "--energy-every" && i + 1 < argc) energy_every = std::stol(argv[++i]);
      else if (a == "--p-mode" && i + 1 < argc) {
        std::stringstream ss(argv[++i]);
        std::string item;
        while (std::getline(ss, item, ',')) p_mode.push_back(std::stod(item));
        if (p_mode.size() != 4) throw std::runtime_error("--p-mode THETA,LAMBDA,RELBW,ZC");
      }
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
    out.set("integrator", model.implicit() ? "newmark" : "explicit");
    out.set("dt_over_critical", model.time_step() / model.critical_time_step());

    if (cfg.geostatic) {
      // sigma_zz at the Gauss points against -g int_z^top rho dz.
      const double top = cfg.domain_max[2];
      double err = 0, scale = 0, pw = 0, k0num = 0, k0den = 0;
      for (const auto& s : model.initial_stress_samples()) {
        const double ref = geostatic_szz(cfg, s.position[2], top);
        err = std::max(err, std::abs(s.stress[2] - ref));
        scale = std::max(scale, std::abs(ref));
        if (std::abs(ref) > 0) pw = std::max(pw, std::abs(s.stress[2] - ref) / std::abs(ref));
        if (layered_density(cfg, s.position[2]) == cfg.material.density)
          k0num += s.stress[0], k0den += s.stress[2];
      }
      err = dealii::Utilities::MPI::max(err, MPI_COMM_WORLD);
      scale = dealii::Utilities::MPI::max(scale, MPI_COMM_WORLD);
      pw = dealii::Utilities::MPI::max(pw, MPI_COMM_WORLD);
      k0num = dealii::Utilities::MPI::sum(k0num, MPI_COMM_WORLD);
      k0den = dealii::Utilities::MPI::sum(k0den, MPI_COMM_WORLD);
      auto g = io::Json::object();
      g.set("cg_iterations", model.geostatic_iterations());
      g.set("szz_max_abs_error_Pa", err).set("szz_max_Pa", scale);
      g.set("szz_max_error_over_max", err / scale);
      g.set("szz_max_pointwise_rel_error", pw);
      g.set("mean_sxx_over_szz", k0num / k0den);
      const double nu = cfg.material.poisson_ratio;
      g.set("k0_nu_over_1_minus_nu", nu / (1 - nu));
      out.set("geostatic", g);
    }
    std::unique_ptr<PMode> mode;
    if (!p_mode.empty()) {
      mode = std::make_unique<PMode>(p_mode[0] * M_PI / 180, p_mode[1], p_mode[2], p_mode[3],
                                     cfg.material.p_wave_speed(), 1e-4);
      model.set_initial_state(std::cref(*mode));
      auto m = io::Json::object();
      m.set("theta_deg", p_mode[0]).set("lambda", p_mode[1]).set("relbw", p_mode[2]);
      m.set("kx", mode->kx).set("k", io::Json(mode->k)).set("w", io::Json(mode->w));
      m.set("box_width_times_kx_over_pi", (cfg.domain_max[0] - cfg.domain_min[0]) * mode->kx / M_PI);
      out.set("p_mode", m);
    }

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
    // Round-off floor of the instability test: 1e-12 of the static strain energy scale
    // (rho g H)^2 / (2 E) x volume when the run starts from a geostatic state.
    double floor = 1e-300;
    if (cfg.geostatic && cfg.geostatic_start) {
      double vol = 1, H = cfg.domain_max[2] - cfg.domain_min[2];
      for (int d = 0; d < 3; ++d) vol *= cfg.domain_max[d] - cfg.domain_min[d];
      const double s = cfg.material.density * cfg.gravity * H;
      floor = 1e-12 * s * s / (2 * cfg.material.youngs_modulus) * vol;
    }
    const auto t0 = std::chrono::steady_clock::now();
    double max_work = 0;
    std::vector<double> e_time, e_mech;
    if (mode && end_time < 0.5 * model.time_step()) model.step();  // books the initial energy
    while (model.time() < end_time - 0.5 * model.time_step()) {
      // The ledger is read after every 10th step (and every energy_every-th): those are energy
      // steps. So is the last (the model's end state).
      const unsigned long next = model.steps() + 1;
      if (next % 10 == 0 || (energy_every > 0 && next % energy_every == 0) ||
          model.time() + 1.5 * model.time_step() >= end_time)
        model.request_energy();
      model.step();
      if (!stations.empty() && model.time() >= next_sample - 1e-12 * end_time) {
        sample();
        next_sample = model.time() + interval;
      }
      if (energy_every > 0 && model.steps() % energy_every == 0) {
        const auto e = model.energy();
        e_time.push_back(model.time() - model.time_step());  // the ledger lags one step
        e_mech.push_back(e.kinetic + e.elastic);
      }
      if (model.steps() % 10 == 0) {
        const auto e = model.energy();
        max_work = std::max(max_work, std::abs(e.external));
        const double mech = e.kinetic + e.elastic;
        if (!std::isfinite(mech) || model.has_non_finite() || mech > 10 * max_work + floor) {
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
    const double scale = std::max({std::abs(e.external), e.kinetic + e.elastic, floor});
    out.set("energy_balance_error", std::abs(e.total()) / scale);
    if (model.implicit()) out.set("solver_iterations_total", model.total_solver_iterations());
    if (energy_every > 0)
      out.set("energy_history", io::Json::object().set("time", io::Json(e_time)).set("mechanical", io::Json(e_mech)));
    if (cfg.geostatic) {
      const auto m = model.max_velocity_and_perturbation();
      out.set("max_velocity", m[0]).set("max_perturbation", m[1]);
    }
    if (mode) {
      out.set("initial_energy", e.external);
      out.set("energy_left_fraction", (e.kinetic + e.elastic) / e.external);
      if (l2_error) {
        const auto l2 = model.displacement_l2_error(std::cref(*mode));
        out.set("l2_error", l2[0]).set("l2_norm", l2[1]).set("l2_relative_error", l2[0] / l2[1]);
      }
    }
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
